"""Newton on one grid and continuation from the cone to the scene.

When Newton fails from the guess the solve follows a homotopy from the cone to the
scene (the shape's ``deformation_from_cone()``: the exponent ``p`` from 2 for the
p-norm family, a blend ``C_mean + s (C - C_mean)`` for other shapes), then the tilt
from 0; steps grow on success and halve on failure, and every accepted step must stay
physical (:func:`check_physical`).
"""

import math

import numpy as np

from .. import progress
from ..errors import ConvergenceError
from .equations import spherical_tensor, wall_traction
from .newton import newton

__all__ = ["newton_at", "homotopy", "continue_to_scene", "check_physical", "far_from_cone",
           "CONTINUATION_STEPS"]

#: Newton steps of each continuation step.
CONTINUATION_STEPS = 10


def newton_at(disc, problem, u0, tol, max_iterations, factor=None, min_step=1.0 / 256):
    pts = disc.points(problem.C, problem.dC, problem.gravity)
    return newton(lambda u: disc.residual(u, problem, pts),
                  lambda u: disc.jacobian(u, problem, pts), u0, tol=tol,
                  max_iterations=max_iterations, factor=factor, min_step=min_step)


def homotopy(shape, gravity):
    """Stages ``(parameter name, target value, value(s), make(s) -> (C, dC))`` from the cone.

    ``make`` is None for the tilt, the last stage (its wall is the scene's).
    """
    g = np.asarray(gravity, dtype=float)
    tilt = math.atan2(-g[0], -g[2])
    stages = []
    deformation = shape.deformation_from_cone()
    if deformation is not None:
        stages.append(deformation)
    stages.append(("tilt_deg", math.degrees(tilt), lambda s: math.degrees(s * tilt), None))
    return stages, tilt


def continue_to_scene(disc, scene, start, tol, max_iterations, stages, tilt):
    """Adaptive continuation from the converged ``start`` through ``stages``.

    Returns ``(result, path, iterations)``.
    """
    path = []
    total = 0
    geometry = None
    res = start
    u, factor = start.u, start.factor
    for name, target, value, make in stages:
        if name == "tilt_deg" and abs(tilt) == 0.0:
            continue
        s, ds, values = 0.0, 0.125, []
        u_prev, s_prev = None, None
        while s < 1.0:
            s_new = min(1.0, s + ds)
            # Secant predictor from the last two points of the path.
            guess = u if u_prev is None else u + (s_new - s) / (s - s_prev) * (u - u_prev)
            if name == "tilt_deg":
                C, dC = geometry if geometry else (None, None)
                prob = scene.problem(C, dC, s_new * tilt)
            else:
                C, dC = make(s_new)
                prob = scene.problem(C, dC, 0.0)
            try:
                res = newton_at(disc, prob, guess, tol, min(max_iterations, CONTINUATION_STEPS),
                                 factor)
                if check_physical(disc, prob, res.u, prob.material.polynomial_factor):
                    raise ConvergenceError("left the physical branch")
            except ConvergenceError:
                ds *= 0.5
                if ds < 1.0 / 64:
                    raise ConvergenceError(
                        f"spectral: continuation in {name} stalled at {value(s):.6g} "
                        f"(target {target:.6g}); try more nodes (spectral.n_theta, spectral.n_phi)") from None
                continue
            u_prev, s_prev = u, s
            u, s = res.u, s_new
            factor = res.factor
            total += res.iterations
            values.append(round(float(value(s)), 10))
            progress.report(f"spectral: continuation {name} = {values[-1]:.6g} (target {target:.6g})")
            ds = min(1.0 - s, 1.5 * ds) if s < 1.0 else ds
        if name != "tilt_deg":
            geometry = make(1.0)
        path.append({"parameter": name, "values": values})
    return res, path, total


def check_physical(disc, problem, u, factor_fn):
    """Reason string if the discrete solution is not physical, else ``""``."""
    vals = disc.split(u)
    T = spherical_tensor(vals)
    Tarr = np.moveaxis(np.array(T, dtype=float), (0, 1), (-2, -1))
    L = vals[9] * factor_fn(T)
    ok, reason = problem.material.admissibility(Tarr, L)
    if not ok:
        return reason
    pts = disc.points(problem.C, problem.dC, problem.gravity)
    w = pts.wall
    s_r, s_N, s_t, v_t = wall_traction([v[w] for v in vals], pts.normal[0][w], pts.normal[1][w])
    if np.any(s_N <= 0):
        return "wall normal stress not compressive"
    slip = s_r * vals[6][w] + s_t * v_t
    if problem.mu_w > 0 and np.any(slip >= 0):
        return "wall friction does not oppose the slip (sign of eq. 9)"
    if np.any(vals[6] >= 0):
        return "flow is not toward the apex (V_r >= 0 somewhere)"
    return ""


def far_from_cone(shape, gravity):
    """Heuristic: a direct Newton solve from the radial guess is worth trying only near
    the cone (wall within 15% of its mean, tilt below 15 degrees)."""
    phi = np.linspace(-math.pi, math.pi, 1024, endpoint=False)
    C = shape.C(phi)
    theta_m = shape.mean_half_angle
    tilt = math.degrees(math.atan2(math.hypot(gravity[0], gravity[1]), -gravity[2]))
    return np.max(np.abs(C - theta_m)) > 0.15 * theta_m or tilt > 15.0
