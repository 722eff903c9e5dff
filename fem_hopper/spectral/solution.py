"""The spectral solution as a :class:`~fem_hopper.solution.Solution` on the plane x3 = 1.

Fields are interpolated spectrally: barycentric Chebyshev in ``Theta`` (which also
extrapolates to the pole ``Theta = 0``, not a node) and trigonometric in ``Phi`` over
the reduced period, the mirrored half rebuilt by parity.  Spherical components are
turned into Cartesian ones with :mod:`fem_hopper.frames`; the velocity and the
multiplier are rescaled so that ``v_bar3(0, 0) = -1``.
"""

import math

import numpy as np

from ..errors import InputError
from ..frames import plane_to_sphere, spherical_basis, tensor_to_cartesian, vector_to_cartesian
from ..solution import Solution
from . import collocation as col
from .equations import FIELDS, spherical_tensor, wall_normal

__all__ = ["SpectralSolution"]


class SpectralSolution(Solution):
    """Collocation solution of :func:`~fem_hopper.spectral.solve_spectral`.

    Attributes:
        method: ``"spectral"``.
        shape: the cross-section solved for.
        velocity_scale: factor applied to the solved ``V, L`` for ``v_bar3(0, 0) = -1``.
        info: ``n_theta, n_phi, unknowns, newton_iterations, residual_norm,
            solve_seconds, continuation, symmetry``.
    """

    method = "spectral"

    def __init__(self, material, shape, disc, u, gravity, mu_w, info=None):
        super().__init__(material, info)
        self.shape = shape
        self.gravity = np.asarray(gravity, dtype=float)
        self.mu_w = float(mu_w)
        self._disc = disc
        self.u = np.asarray(u, dtype=float)
        nodes = disc.full_period(self.u)
        # Multiplier of flow_direction, not of its polynomial multiple.
        nodes["L"] = nodes["L"] * material.polynomial_factor(spherical_tensor([nodes[f] for f in FIELDS]))
        self._nodes = nodes
        self.velocity_scale = 1.0
        v3 = self.evaluate(np.zeros(1), np.zeros(1))["v"][0, 2]
        self.velocity_scale = -1.0 / v3

    # -- interpolation in the mapped coordinates -----------------------------------------
    def _weights(self, theta, phi):
        d = self._disc
        c = self.shape.C(phi)
        xt = d.theta_map.x(theta / c)
        W_theta = col.barycentric_matrix(d.x, d.w, xt)
        P = d.reduction.period
        tau = d.phi_map.tau(phi)
        tau_red = (tau + 0.5 * P) % P - 0.5 * P
        W_phi = col.trigonometric_matrix(d.M, P, tau_red)
        return xt, c, W_theta, W_phi

    def _interp(self, name, W_theta, W_phi):
        return np.sum((W_theta @ self._nodes[name]) * W_phi, axis=1)

    def spherical_fields(self, theta, phi):
        """Paper's fields ``T~, V~, L~`` (spherical components, r = 1) at ``(theta, phi)``.

        Velocity and multiplier include :attr:`velocity_scale`.
        """
        theta = np.asarray(theta, dtype=float).ravel()
        phi = np.asarray(phi, dtype=float).ravel()
        _, _, Wt, Wp = self._weights(theta, phi)
        out = {f: self._interp(f, Wt, Wp) for f in FIELDS}
        for f in ("Vr", "Vt", "Vp", "L"):
            out[f] = out[f] * self.velocity_scale
        return out

    def _check_inside(self, X, Y, theta, phi):
        outside = theta > self.shape.C(phi) * (1.0 + 1e-10)
        if np.any(outside):
            k = int(np.argmax(outside))
            raise InputError(f"point (X, Y) = ({X.flat[k]:.6g}, {Y.flat[k]:.6g}) lies outside the hopper")

    def evaluate(self, X, Y):
        X, Y = np.broadcast_arrays(np.asarray(X, dtype=float), np.asarray(Y, dtype=float))
        shape = X.shape
        r, theta, phi = (a.ravel() for a in plane_to_sphere(X, Y))
        self._check_inside(X, Y, theta, phi)
        f = self.spherical_fields(theta, phi)
        T_sph = np.moveaxis(np.array(spherical_tensor([f[k] for k in FIELDS]), dtype=float),
                            (0, 1), (-2, -1))
        v_sph = np.stack([f["Vr"], f["Vt"], f["Vp"]], axis=-1)
        return {
            "T": (r[:, None, None] * tensor_to_cartesian(T_sph, theta, phi)).reshape(shape + (3, 3)),
            "v": (r[:, None] ** -2 * vector_to_cartesian(v_sph, theta, phi)).reshape(shape + (3,)),
            "L": (r ** self.material.lambda_power * f["L"]).reshape(shape),
        }

    # -- fields for post-processing -----------------------------------------------------
    def stream_function(self, theta, phi):
        """Stream function (41) ``Psi = int_theta^C(phi) V~_phi dtheta'``, zero on the wall."""
        theta = np.asarray(theta, dtype=float).ravel()
        phi = np.asarray(phi, dtype=float).ravel()
        xt, c, _, Wp = self._weights(theta, phi)
        d = self._disc
        Q = col.chebyshev_antiderivative_matrix(d.x, xt)
        # d theta = (C / theta_ref) d Theta = C xi'(x) dx
        integrand = d.theta_map.dxi(d.x)[:, None] * self._nodes["Vp"]
        return c * np.sum((Q @ integrand) * Wp, axis=1) * self.velocity_scale

    def wall_stress(self, n_phi=361):
        """Wall normal stress ``s_N = N.T N`` along the circumference.

        Returns:
            dict with ``phi``, ``X``, ``Y`` of the wall on x3 = 1, ``normal_stress`` on
            the plane (``T_bar = r T~``) and ``normal_stress_sphere`` (r = 1).
        """
        phi = np.linspace(-math.pi, math.pi, int(n_phi))
        theta = self.shape.C(phi)
        f = self.spherical_fields(theta, phi)
        Nt, Np = wall_normal(theta, self.shape.dC(phi))
        s_N = f["Ttt"] * Nt * Nt + 2 * f["Ttp"] * Nt * Np + f["Tpp"] * Np * Np
        r = 1.0 / np.cos(theta)
        rho = np.tan(theta)
        return {"phi": phi, "X": rho * np.cos(phi), "Y": rho * np.sin(phi),
                "normal_stress": r * s_N, "normal_stress_sphere": s_N}

    def grid(self, n_theta=41, n_phi=181):
        """Fields on a polar grid covering the whole cross-section on x3 = 1.

        The grid is ``theta = s C(phi)`` for ``s`` in ``[0, 1]`` and ``phi`` in
        ``[-pi, pi]`` (both ends included, so plots close).

        Returns:
            dict of ``(n_theta, n_phi)`` arrays: ``X, Y, theta, phi``; plane fields ``P``
            (mean stress of ``T_bar``), ``V_z`` (``v_bar . e3``), ``secondary_speed``
            (``|v_bar - (v_bar . e_r) e_r|``), ``psi`` (stream function (41), zero on the
            wall), ``L``; the paper's spherical fields at r = 1 ``T_rr ... T_pp, V_r, V_t,
            V_p, L_sphere``; and ``wall`` (see :meth:`wall_stress`).
        """
        s = np.linspace(0.0, 1.0, int(n_theta))
        phi1 = np.linspace(-math.pi, math.pi, int(n_phi))
        S, PHI = np.meshgrid(s, phi1, indexing="ij")
        TH = S * self.shape.C(PHI)
        rho = np.tan(TH)
        X, Y = rho * np.cos(PHI), rho * np.sin(PHI)
        ev = self.evaluate(X, Y)
        f = self.spherical_fields(TH, PHI)
        e_r, _, _ = spherical_basis(TH, PHI)
        v = ev["v"]
        radial = np.sum(v * e_r, axis=-1)
        out = {"X": X, "Y": Y, "theta": TH, "phi": PHI,
               "P": np.trace(ev["T"], axis1=-2, axis2=-1) / 3.0,
               "V_z": v[..., 2],
               "secondary_speed": np.linalg.norm(v - radial[..., None] * e_r, axis=-1),
               "psi": self.stream_function(TH, PHI).reshape(TH.shape),
               "L": ev["L"]}
        names = {"Trr": "T_rr", "Trt": "T_rt", "Ttt": "T_tt", "Trp": "T_rp", "Ttp": "T_tp",
                 "Tpp": "T_pp", "Vr": "V_r", "Vt": "V_t", "Vp": "V_p", "L": "L_sphere"}
        for k, name in names.items():
            out[name] = f[k].reshape(TH.shape)
        out["wall"] = self.wall_stress(n_phi)
        return out
