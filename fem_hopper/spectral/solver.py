"""Solve the discrete similarity system: initial guess, Newton, continuation, checks.

The initial guess is the radial solution (:mod:`fem_hopper.radial`) of the cone with
the shape's mean half-angle, placed at the same relative position ``theta / C(phi)``.
When Newton fails from it, the solve follows a homotopy from the cone to the scene:
the exponent ``p`` from 2 for the p-norm family, a blend ``C_mean + s (C - C_mean)``
for other shapes, then the tilt from 0; steps grow on success and halve on failure.
The path is reported in ``info["continuation"]``.
"""

import math
import time

import numpy as np

from .. import progress
from ..errors import ConvergenceError, InputError, NotPhysicalError
from .collocation import AzimuthMap, SegmentMap, WallMap
from .discretization import Discretization, Reduction
from .equations import FIELDS, spherical_tensor
from .newton import newton

__all__ = ["Problem", "solve_spectral", "check_physical", "check_shape", "default_stretch",
           "azimuth_breaks"]


class Problem:
    """Physics and geometry of one solve (a point on a continuation path)."""

    def __init__(self, material, mu_w, C, dC, gravity, stress_scale):
        self.material = material
        self.mu_w = float(mu_w)
        self.C = C
        self.dC = dC
        self.gravity = np.asarray(gravity, dtype=float)
        self.stress_scale = float(stress_scale)


def check_shape(shape, n=2048):
    """Reject outlines the mapped grid cannot represent (InputError)."""
    phi = np.linspace(-math.pi, math.pi, n, endpoint=False)
    try:
        C, dC = np.asarray(shape.C(phi), dtype=float), np.asarray(shape.dC(phi), dtype=float)
    except Exception as exc:  # a user-supplied C(phi) that cannot be evaluated
        raise InputError(f"hopper: C(phi) cannot be evaluated ({exc})") from None
    if C.shape != phi.shape or dC.shape != phi.shape:
        raise InputError("hopper: C(phi) must return one angle per azimuth")
    if not (np.all(np.isfinite(C)) and np.all(np.isfinite(dC))):
        raise InputError("hopper: C(phi) or C'(phi) is not finite: the outline is not star-shaped "
                         "about the axis")
    if C.min() <= 0.0 or C.max() >= math.radians(80.0):
        raise InputError("hopper: the wall angle C(phi) must lie in (0, 80) degrees: the outline "
                         "must be star-shaped about the axis and below 80 degrees")


def _radial_guess(disc, material, mu_w, theta_mean):
    from ..radial import solve_radial

    radial = solve_radial(material, theta_mean, mu_w)
    f = radial.at(np.clip(disc.Theta_pts * theta_mean / disc.theta_ref, 0.0, theta_mean))
    zero = np.zeros(disc.npts)
    T = [[f["T_rr"], f["T_rt"], zero], [f["T_rt"], f["T_tt"], zero], [zero, zero, f["T_pp"]]]
    A_rr = material.flow_direction_polynomial(T)[0][0]
    Vr = f["V_r"] / -f["V_r"][disc.norm_point][0]
    fields = {"Trr": f["T_rr"], "Trt": f["T_rt"], "Ttt": f["T_tt"], "Trp": zero, "Ttp": zero,
              "Tpp": f["T_pp"], "Vr": Vr, "Vt": zero, "Vp": zero, "L": 2.0 * Vr / A_rr}
    return disc.join(fields), float(radial.at(np.array([0.0]))["P"][0])


def _interpolated_guess(disc, material, sol):
    """Unknowns on ``disc`` from another (coarser) solution of the same scene."""
    theta = sol.shape.C(disc.Phi_pts) * disc.Theta_pts / disc.theta_ref
    f = sol.spherical_fields(theta, disc.Phi_pts)
    T = spherical_tensor([f[k] for k in FIELDS])
    scale = sol.velocity_scale
    fields = {k: f[k] for k in FIELDS}
    for k in ("Vr", "Vt", "Vp"):
        fields[k] = f[k] / scale
    fields["L"] = f["L"] / scale / material.polynomial_factor(T)
    norm = -fields["Vr"][disc.norm_point][0]
    for k in ("Vr", "Vt", "Vp", "L"):
        fields[k] = fields[k] / norm
    return disc.join(fields)


def _newton_at(disc, problem, u0, tol, max_iterations, factor=None, min_step=1.0 / 256):
    pts = disc.points(problem.C, problem.dC, problem.gravity)
    return newton(lambda u: disc.residual(u, problem, pts),
                  lambda u: disc.jacobian(u, problem, pts), u0, tol=tol,
                  max_iterations=max_iterations, factor=factor, min_step=min_step)


def _homotopy(shape, gravity):
    """Stages ``(parameter name, target value, make(s) -> (C, dC, gravity))`` from the cone."""
    theta_m = shape.mean_half_angle
    g = np.asarray(gravity, dtype=float)
    tilt = math.atan2(-g[0], -g[2])
    stages = []
    p = getattr(shape, "p", None)
    if p is not None and p != 2.0 and shape.name == "pnorm":
        from ..geometry.shapes import PNorm

        def make_p(s):
            sh = PNorm(shape.theta_w_deg, 2.0 + s * (p - 2.0))
            return sh.C, sh.dC
        stages.append(("p", p, lambda s: 2.0 + s * (p - 2.0), make_p))
    elif not getattr(shape, "name", "") == "cone":
        def make_blend(s):
            return (lambda phi: theta_m + s * (shape.C(phi) - theta_m),
                    lambda phi: s * shape.dC(phi))
        stages.append(("shape_blend", 1.0, lambda s: s, make_blend))
    stages.append(("tilt_deg", math.degrees(tilt), lambda s: math.degrees(s * tilt), None))
    return stages, tilt


def _continue(disc, problem_at, start, tol, max_iterations, stages, tilt):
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
        if name != "tilt_deg" and make is None:
            continue
        s, ds, values = 0.0, 0.125, []
        u_prev, s_prev = None, None
        while s < 1.0:
            s_new = min(1.0, s + ds)
            # Secant predictor from the last two points of the path.
            guess = u if u_prev is None else u + (s_new - s) / (s - s_prev) * (u - u_prev)
            if name == "tilt_deg":
                C, dC = geometry if geometry else (None, None)
                prob = problem_at(C, dC, s_new * tilt)
            else:
                C, dC = make(s_new)
                prob = problem_at(C, dC, 0.0)
            try:
                res = _newton_at(disc, prob, guess, tol, min(max_iterations, 10), factor)
                if check_physical(disc, prob, res.u, prob.material.polynomial_factor):
                    raise ConvergenceError("left the physical branch")
            except ConvergenceError:
                ds *= 0.5
                if ds < 1.0 / 64:
                    raise ConvergenceError(
                        f"spectral: continuation in {name} stalled at {value(s):.6g} "
                        f"(target {target:.6g}); try more nodes or a smaller step") from None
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
    Nt, Np = pts.normal[0][w], pts.normal[1][w]
    Trr, Trt, Ttt, Trp, Ttp, Tpp, Vr, Vt, Vp = (v[w] for v in vals[:9])
    s_r = Trt * Nt + Trp * Np
    s_th, s_ph = Ttt * Nt + Ttp * Np, Ttp * Nt + Tpp * Np
    s_N = s_th * Nt + s_ph * Np
    s_t = -Np * s_th + Nt * s_ph
    v_t = -Np * Vt + Nt * Vp
    if np.any(s_N <= 0):
        return "wall normal stress not compressive"
    slip = s_r * Vr + s_t * v_t
    if problem.mu_w > 0 and np.any(slip >= 0):
        return "wall friction does not oppose the slip (sign of eq. 9)"
    if np.any(Vr >= 0):
        return "flow is not toward the apex (V_r >= 0 somewhere)"
    return ""


def _far_from_cone(shape, gravity):
    """Heuristic: a direct Newton solve from the radial guess is worth trying only near
    the cone (wall within 15% of its mean, tilt below 15 degrees)."""
    phi = np.linspace(-math.pi, math.pi, 1024, endpoint=False)
    C = shape.C(phi)
    theta_m = shape.mean_half_angle
    tilt = math.degrees(math.atan2(math.hypot(gravity[0], gravity[1]), -gravity[2]))
    return np.max(np.abs(C - theta_m)) > 0.15 * theta_m or tilt > 15.0


def azimuth_breaks(shape):
    """Azimuths where the wall ``C(phi)`` is not analytic (curvature jumps), or None.

    The nozzle's tangent points ``+-phi_1`` (large circle / flat wall) and ``+-phi_2``
    (flat wall / small circle); there the solver uses a :class:`~.collocation.SegmentMap`.
    """
    if getattr(shape, "name", "") == "nozzle" and hasattr(shape, "phi_1") and hasattr(shape, "phi_2"):
        return [-shape.phi_1, -shape.phi_2, shape.phi_2, shape.phi_1]
    return None


def default_stretch(shape):
    """Corner clustering for the p-norm family: none for the cone, growing with ``p``."""
    p = getattr(shape, "p", None)
    if shape.name != "pnorm" or p is None or p <= 4.0:
        return 1.0
    return float(min(3.0, 1.0 + 1.5 * (p - 4.0) / 16.0))


def default_wall_stretch(shape):
    """Wall clustering of the polar nodes: only for the sharp-cornered p-norm squares."""
    p = getattr(shape, "p", None)
    if shape.name != "pnorm" or p is None or p <= 4.0:
        return 0.0
    return DEFAULT_WALL_STRETCH


DEFAULT_WALL_STRETCH = 2.0


def solve_spectral(shape, material, mu_w, gravity=(0.0, 0.0, -1.0), n_theta=26, n_phi=45,
                   tol=1e-12, max_iterations=30, continuation=True, symmetry="auto",
                   phi_stretch=0.0, theta_stretch=-1.0, initial=None, coarse_grid=True):
    """Chebyshev-Fourier collocation solution of the similarity system in a pyramidal hopper.

    Args:
        shape: a :mod:`fem_hopper.geometry.shapes` shape (``C``, ``dC``, symmetry flags).
        material: a :mod:`fem_hopper.materials` material.
        mu_w: wall friction coefficient (``>= 0``).
        gravity: unit gravity vector in the hopper frame (``rho g = 1``).
        n_theta: Chebyshev-Gauss-Radau nodes ``N`` in ``Theta``.
        n_phi: Fourier nodes ``M`` (odd) over the reduced azimuthal period.
        tol: Newton tolerance on the max-norm of the scaled residual.
        max_iterations: Newton steps per solve.
        continuation: follow a homotopy from the cone when the direct solve fails.
        symmetry: ``auto | rotation | mirror | none`` (see :class:`Reduction`).
        phi_stretch: node clustering ``kappa >= 1`` at the corners of shapes with a
            rotation order ``q >= 2`` (:class:`~.collocation.AzimuthMap`); ``0`` picks
            :func:`default_stretch`, ``1`` is plain equispaced Fourier.  For shapes
            with :func:`azimuth_breaks` (the nozzle) any value but ``1`` selects the
            :class:`~.collocation.SegmentMap` flat at the breaks.
        theta_stretch: wall clustering ``gamma >= 0`` of the polar nodes
            (:class:`~.collocation.WallMap`); negative picks :func:`default_stretch`'s
            companion :func:`default_wall_stretch`, ``0`` is plain Chebyshev.
        initial: optional solution of the same scene (e.g. on a coarser grid) to start
            Newton from, instead of the radial guess.
        coarse_grid: for large grids (> 1500 unknowns) solve first on a grid of half
            the size (with continuation if needed) and start the full grid from its
            interpolant (grid sequencing: few Newton steps on the expensive grid).

    Returns:
        :class:`~fem_hopper.spectral.solution.SpectralSolution`.

    Raises:
        InputError: bad parameters or outline; ConvergenceError: Newton (and
        continuation) failed; NotPhysicalError: converged to a non-physical state.
    """
    from .solution import SpectralSolution

    t0 = time.perf_counter()
    mu_w = float(mu_w)
    if not (math.isfinite(mu_w) and mu_w >= 0.0):
        raise InputError(f"material.mu_w = {mu_w}: wall friction must be a non-negative number")
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)) or abs(np.linalg.norm(g) - 1.0) > 1e-9:
        raise InputError("gravity must be a unit 3-vector")
    if g[2] >= 0:
        raise InputError("hopper.tilt_deg: gravity must point down the hopper axis (|tilt| < 90)")
    if int(n_theta) != n_theta or n_theta < 4:
        raise InputError(f"spectral.n_theta = {n_theta}: need an integer >= 4")
    if int(n_phi) != n_phi or n_phi < 1 or n_phi % 2 == 0:
        raise InputError(f"spectral.n_phi = {n_phi}: need an odd positive integer")
    check_shape(shape)
    reduction = Reduction.for_scene(shape, g, symmetry)
    theta_ref = float(getattr(shape, "theta_w", shape.mean_half_angle))
    kappa = default_stretch(shape) if phi_stretch == 0 else float(phi_stretch)
    if not (kappa >= 1.0 and math.isfinite(kappa)):
        raise InputError(f"spectral.phi_stretch = {phi_stretch}: must be 0 (auto) or >= 1")
    q = int(shape.rotation_order)
    phi_map = AzimuthMap(q, kappa) if (q >= 2 and kappa > 1.0) else None
    breaks = azimuth_breaks(shape)
    if breaks is not None and phi_stretch != 1.0:
        try:
            phi_map = SegmentMap(breaks, n_nodes=n_phi if reduction.period == 2.0 * math.pi else None)
        except ValueError as exc:
            raise InputError(f"spectral.n_phi = {n_phi}: {exc}") from None
    gamma = default_wall_stretch(shape) if theta_stretch < 0 else float(theta_stretch)
    if not math.isfinite(gamma):
        raise InputError(f"spectral.theta_stretch = {theta_stretch}: must be a finite number")
    disc = Discretization(n_theta, n_phi, reduction, theta_ref, phi_map, WallMap(gamma))

    u_radial, stress_scale = _radial_guess(disc, material, mu_w, shape.mean_half_angle)
    u0 = u_radial
    stages, tilt = _homotopy(shape, g)

    def problem_at(C, dC, tilt_rad):
        grav = np.array([-math.sin(tilt_rad), g[1], -math.cos(tilt_rad)])
        grav /= np.linalg.norm(grav)
        return Problem(material, mu_w, C or shape.C, dC or shape.dC, grav, stress_scale)

    target = Problem(material, mu_w, shape.C, shape.dC, g, stress_scale)
    path = []
    coarse_iterations = 0
    factor_fn = material.polynomial_factor
    n_coarse, m_coarse = max(8, disc.N // 2), max(1, (disc.M // 2) | 1)
    if (initial is None and coarse_grid and disc.unknowns > 1500
            and (n_coarse, m_coarse) != (disc.N, disc.M)):
        initial = solve_spectral(shape, material, mu_w, g, n_coarse, m_coarse, tol=tol,
                                 max_iterations=max_iterations, continuation=True,
                                 symmetry=symmetry, phi_stretch=phi_stretch, theta_stretch=gamma,
                                 coarse_grid=True)
        path.extend(initial.info["continuation"])
        coarse_iterations = initial.info["newton_iterations"]
        path.append({"parameter": "grid", "values": [[initial.info["n_theta"], initial.info["n_phi"]],
                                                     [disc.N, disc.M]]})
    if initial is not None:
        u0 = _interpolated_guess(disc, material, initial)
    try:
        if continuation and initial is None and _far_from_cone(shape, g):
            raise ConvergenceError("far from the cone: continuation first")
        # Direct attempt: short, and strict about the line search, since continuation
        # is the fallback.
        res = _newton_at(disc, target, u0, tol, min(max_iterations, 12) if continuation
                         else max_iterations, min_step=1.0 / 32 if continuation else 1.0 / 256)
        iterations = res.iterations
        reason = check_physical(disc, target, res.u, factor_fn)
        if reason and continuation:
            path.append({"parameter": "direct", "values": [f"rejected: {reason}"]})
            raise ConvergenceError(reason)
    except ConvergenceError:
        if not continuation:
            raise
        start = problem_at(lambda phi: np.full_like(np.asarray(phi, float), shape.mean_half_angle),
                           lambda phi: np.zeros_like(np.asarray(phi, float)), 0.0)
        # The homotopy starts at the cone, so from the cone's (radial) guess, also when
        # the direct attempt started from an interpolated solution.
        res0 = _newton_at(disc, start, u_radial, tol, max_iterations)
        res, steps, iterations = _continue(disc, problem_at, res0, tol, max_iterations, stages, tilt)
        iterations += res0.iterations
        path.append({"parameter": "start", "values": ["cone of mean half-angle"]})
        path.extend(steps)
        reason = check_physical(disc, target, res.u, factor_fn)
    u = res.u
    if reason:
        raise NotPhysicalError(f"spectral solution ({shape.name}, material.mu_w = {mu_w:g}): {reason}")
    residual = disc.residual(u, target, disc.points(target.C, target.dC, target.gravity))
    info = {
        "n_theta": disc.N, "n_phi": disc.M, "unknowns": disc.unknowns, "dofs": disc.unknowns,
        "normalisation_alpha": disc.alpha(u),
        "newton_iterations": iterations + coarse_iterations,
        "newton_iterations_finest": iterations, "residual_norm": float(np.max(np.abs(residual))),
        "residual_history": res.history, "continuation": path,
        "symmetry": reduction.describe(), "phi_stretch": kappa if isinstance(phi_map, AzimuthMap) else 1.0,
        "phi_breaks": [] if not isinstance(phi_map, SegmentMap) else phi_map.breaks.tolist(),
        "theta_stretch": gamma, "solve_seconds": time.perf_counter() - t0,
    }
    return SpectralSolution(material, shape, disc, u, g, mu_w, info)
