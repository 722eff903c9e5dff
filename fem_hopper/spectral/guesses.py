"""Initial guesses of the spectral solver on a given discretisation.

``radial``: the radial solution of the cone of the shape's mean half-angle, placed at
the same relative position ``theta / C(phi)``.  ``generic``: a state built from the
material alone, so that on a cone the solve is an independent check of the radial
solver.  ``interpolated``: a coarser solution of the same scene (adaptive cycles).
"""

import numpy as np
from scipy.optimize import brentq

from .equations import FIELDS, spherical_tensor

__all__ = ["radial_guess", "generic_guess", "interpolated_guess"]


def radial_guess(disc, material, radial, theta_mean):
    f = radial.at(np.clip(disc.Theta_pts * theta_mean / disc.theta_ref, 0.0, theta_mean))
    zero = np.zeros(disc.npts)
    T = [[f["T_rr"], f["T_rt"], zero], [f["T_rt"], f["T_tt"], zero], [zero, zero, f["T_pp"]]]
    A_rr = material.flow_direction_polynomial(T)[0][0]
    Vr = f["V_r"] / -f["V_r"][disc.norm_point][0]
    fields = {"T_rr": f["T_rr"], "T_rt": f["T_rt"], "T_tt": f["T_tt"], "T_rp": zero, "T_tp": zero,
              "T_pp": f["T_pp"], "V_r": Vr, "V_t": zero, "V_p": zero, "L": 2.0 * Vr / A_rr}
    return disc.join(fields)


def _yield_amplitude(material):
    """``a`` with ``diag(1 - a, 1 + a/2, 1 + a/2)`` on the yield surface."""
    def f(a):
        return float(material.yield_function([[1.0 - a, 0.0, 0.0], [0.0, 1.0 + 0.5 * a, 0.0],
                                              [0.0, 0.0, 1.0 + 0.5 * a]]))
    if f(0.0) * f(0.999) > 0:
        return 0.5
    return brentq(f, 0.0, 0.999, xtol=1e-15)


def generic_guess(disc, problem):
    """A guess from the material alone: uniform stress at yield, parabolic ``V_r``.

    ``T = P0 diag(1 - a, 1 + a/2, 1 + a/2)`` (radial stress the minor one) with the
    Coulomb shear ``T_rt = -mu_w T_tt Theta/theta_w`` growing to the wall,
    ``V_r = -(1 - Theta^2 / (2 theta_w^2))``, no secondary flow, and ``L`` from
    ``V_rr = L A_rr``; the level ``P0`` is the one of a geometric sequence from 0.03 to
    3 (units ``rho g r``) with the smallest discrete residual.
    """
    material = problem.material
    s = disc.Theta_pts / disc.theta_ref
    a = _yield_amplitude(material)
    zero = np.zeros(disc.npts)
    pts = disc.points(problem.C, problem.dC, problem.gravity)
    best = None
    for P0 in np.geomspace(0.03, 3.0, 21):
        Ttt = np.full(disc.npts, P0 * (1.0 + 0.5 * a))
        Trr = np.full(disc.npts, P0 * (1.0 - a))
        Trt = -problem.mu_w * Ttt * s
        T = [[Trr, Trt, zero], [Trt, Ttt, zero], [zero, zero, Ttt]]
        Vr = -(1.0 - 0.5 * s * s)
        Vr = Vr / -Vr[disc.norm_point][0]
        A_rr = material.flow_direction_polynomial(T)[0][0]
        u = disc.join({"T_rr": Trr, "T_rt": Trt, "T_tt": Ttt, "T_rp": zero, "T_tp": zero, "T_pp": Ttt.copy(),
                       "V_r": Vr, "V_t": zero, "V_p": zero, "L": 2.0 * Vr / A_rr})
        norm = np.linalg.norm(disc.residual(u, problem, pts))
        if best is None or norm < best[0]:
            best = (norm, u)
    return best[1]


def interpolated_guess(disc, material, sol):
    """Unknowns on ``disc`` from another (coarser) solution of the same scene."""
    theta = sol.shape.C(disc.Phi_pts) * disc.Theta_pts / disc.theta_ref
    f = sol.spherical_fields(theta, disc.Phi_pts)
    T = spherical_tensor([f[k] for k in FIELDS])
    scale = sol.velocity_scale
    fields = {k: f[k] for k in FIELDS}
    for k in ("V_r", "V_t", "V_p"):
        fields[k] = f[k] / scale
    fields["L"] = f["L"] / scale / material.polynomial_factor(T)
    norm = -fields["V_r"][disc.norm_point][0]
    for k in ("V_r", "V_t", "V_p", "L"):
        fields[k] = fields[k] / norm
    return disc.join(fields)
