"""Solve the discrete similarity system: grid, initial guess, Newton, continuation, checks.

Grid.  With ``n_theta`` and ``n_phi`` given the scene is solved on that grid; a
direction left open (``None``) is chosen adaptively for ``target_error`` (relative, for
``P``, ``v`` and the peak wall stress): solve at a small start grid, estimate the error
(:mod:`.accuracy`), predict from the decay rate of the expansion's tail in each
direction the ``N, M`` that meet the target, re-solve from the interpolated previous
solution, until the estimate meets the target or the next grid would exceed
``max_unknowns`` (the result then says ``resolved: false`` and why it stopped).  Every
cycle is recorded in ``info["cycles"]``.  Grids too coarse to represent the scene
(:func:`.scene.minimum_grid`) are refused.

Initial guess (``guess``, :mod:`.guesses`): the radial solution of the cone of the
shape's mean half-angle, or a state built from the material alone (``"generic"``), so
that on a cone the solve is an independent check of the radial solver.

Continuation (:mod:`.continuation`): when Newton fails from the guess, the solve
follows a homotopy from the cone to the scene; the path is reported in
``info["continuation"]``.
"""

import math
import time

import numpy as np

from .. import progress
from ..errors import ConvergenceError, InputError, NotPhysicalError
from .accuracy import accuracy_record, direction_tails
from .collocation import AzimuthMap, SegmentMap
from .equations import FIELDS, PARITY
from .continuation import check_physical, continue_to_scene, far_from_cone, homotopy, newton_at
from .guesses import generic_guess, interpolated_guess, radial_guess
from .options import DEFAULT_MAX_UNKNOWNS, DEFAULT_TARGET_ERROR, GUESSES
from .scene import Scene, check_shape

__all__ = ["solve_spectral", "check_physical", "richer_grid", "grid_unknowns"]

#: Start grid of an adaptive run (raised to the scene's minimum).
START_GRID = (12, 17)
#: Newton steps of the direct attempt before continuation.
DIRECT_STEPS = 12
#: An adaptive run stops when a cycle reduces the worst estimate by less than this factor.
STAGNATION = 0.7


def richer_grid(n_theta, n_phi, axisymmetric):
    """The grid of the error estimate: 3 more Chebyshev modes, 6 more Fourier pairs
    (or a quarter more, if that is more).

    The convergence is geometric, a fixed factor per added mode, so absolute steps keep
    the richer solution's error a fixed fraction (0.1-0.5 on the p = 20 square) of the
    estimated one (see :mod:`.accuracy`).
    """
    m = 1 if axisymmetric else n_phi + max(12, 2 * math.ceil(n_phi / 8))
    return n_theta + 3, m


# -- one grid ------------------------------------------------------------------------------------
def _solve_grid(scene, n_theta, n_phi, tol, max_iterations, continuation, initial=None,
                coarse_grid=True):
    """The :class:`~.solution.SpectralSolution` on one grid (no error estimate).

    For large grids (> 1500 unknowns) and no ``initial``, a grid of half the size is
    solved first (with continuation if needed) and the full grid starts from its
    interpolant (grid sequencing: few Newton steps on the expensive grid).
    """
    from .solution import SpectralSolution

    t0 = time.perf_counter()
    shape, material, g = scene.shape, scene.material, scene.g
    try:
        disc = scene.discretization(n_theta, n_phi)
    except ValueError as exc:
        raise InputError(f"spectral.n_phi = {n_phi}: {exc}") from None
    if scene.guess == "generic":
        u_start = generic_guess(disc, scene.problem(lambda phi: np.full_like(
            np.asarray(phi, float), shape.mean_half_angle), lambda phi: np.zeros_like(
            np.asarray(phi, float)), 0.0))
    else:
        u_start = radial_guess(disc, material, scene.radial, shape.mean_half_angle)
    u0 = u_start
    stages, tilt = homotopy(shape, g)
    target = scene.problem()
    path = []
    coarse_iterations = 0
    factor_fn = material.polynomial_factor
    n_coarse = max(scene.n_min, 8, disc.N // 2)
    m_coarse = disc.M if scene.reduction.axisymmetric else max(scene.m_min, (disc.M // 2) | 1)
    if (initial is None and coarse_grid and disc.unknowns > 1500
            and (n_coarse, m_coarse) != (disc.N, disc.M)):
        initial = _solve_grid(scene, n_coarse, m_coarse, tol, max_iterations, True)
        path.extend(initial.info["continuation"])
        coarse_iterations = initial.info["newton_iterations"]
        path.append({"parameter": "grid", "values": [[initial.info["n_theta"], initial.info["n_phi"]],
                                                     [disc.N, disc.M]]})
    if initial is not None:
        u0 = interpolated_guess(disc, material, initial)
    try:
        if continuation and initial is None and far_from_cone(shape, g):
            raise ConvergenceError("far from the cone: continuation first")
        # Direct attempt: short, and strict about the line search, since continuation
        # is the fallback.
        res = newton_at(disc, target, u0, tol, min(max_iterations, DIRECT_STEPS) if continuation
                         else max_iterations, min_step=1.0 / 32 if continuation else 1.0 / 256)
        iterations = res.iterations
        reason = check_physical(disc, target, res.u, factor_fn)
        if reason and continuation:
            path.append({"parameter": "direct", "values": [f"rejected: {reason}"]})
            raise ConvergenceError(reason)
    except ConvergenceError:
        if not continuation:
            raise
        start = scene.problem(lambda phi: np.full_like(np.asarray(phi, float), shape.mean_half_angle),
                              lambda phi: np.zeros_like(np.asarray(phi, float)), 0.0)
        # The homotopy starts at the cone, so from the cone's guess, also when the
        # direct attempt started from an interpolated solution.
        res0 = newton_at(disc, start, u_start, tol, max_iterations)
        res, steps, iterations = continue_to_scene(disc, scene, res0, tol, max_iterations, stages, tilt)
        iterations += res0.iterations
        path.append({"parameter": "start", "values": ["cone of mean half-angle"]})
        path.extend(steps)
        reason = check_physical(disc, target, res.u, factor_fn)
    u = res.u
    if reason:
        raise NotPhysicalError(
            f"spectral solution ({shape.name}, material.mu_w = {scene.mu_w:g}): {reason}")
    residual = disc.residual(u, target, disc.points(target.C, target.dC, target.gravity))
    phi_map = disc.phi_map
    info = {
        "n_theta": disc.N, "n_phi": disc.M, "unknowns": disc.unknowns, "dofs": disc.unknowns,
        "normalisation_alpha": disc.alpha(u),
        "newton_iterations": iterations + coarse_iterations,
        "newton_iterations_finest": iterations, "residual_norm": float(np.max(np.abs(residual))),
        "residual_history": res.history, "continuation": path,
        "symmetry": scene.reduction.describe(),
        "phi_stretch": scene.kappa if isinstance(phi_map, AzimuthMap) and not phi_map.identity else 1.0,
        "phi_breaks": [] if not isinstance(phi_map, SegmentMap) else phi_map.breaks.tolist(),
        "theta_stretch": scene.gamma, "guess": scene.guess,
        "solve_seconds": time.perf_counter() - t0,
    }
    return SpectralSolution(material, shape, disc, u, g, scene.mu_w, info)


# -- the grid: given, or adapted to the target -------------------------------------------------
def _check_grid(scene, n_theta, n_phi):
    if n_theta is not None and n_theta < scene.n_min:
        raise InputError(f"spectral.n_theta = {n_theta}: too few polar nodes to represent this "
                         f"hopper's polar profile; need n_theta >= {scene.n_min}")
    if n_phi is not None and not scene.reduction.axisymmetric and n_phi < scene.m_min:
        raise InputError(f"spectral.n_phi = {n_phi}: too few azimuth nodes to represent this "
                         f"hopper's wall ({scene.reduction.name} reduction, period "
                         f"{math.degrees(scene.reduction.period):g} deg); need n_phi >= {scene.m_min}")


def _unknowns(scene, n_theta, n_phi):
    """Unknowns of a grid (as counted by :class:`~.discretization.Discretization`)."""
    return grid_unknowns(scene.reduction, n_theta, n_phi)


def grid_unknowns(red, n_theta, n_phi):
    """Unknowns of the grid ``(n_theta, n_phi)`` under the symmetry reduction ``red``
    (:class:`~.discretization.PeriodReduction`), without building it."""
    if red.axisymmetric:
        cols = {1: 1, -1: 0 if not red.swirl else 1}
    elif red.parity:
        cols = {1: (n_phi + 1) // 2, -1: (n_phi - 1) // 2}
    else:
        cols = {1: n_phi, -1: n_phi}
    return n_theta * sum(cols[PARITY[f]] for f in FIELDS if cols[PARITY[f]] > 0) + 1


def _next_grid(sol, accuracy, target, fixed_theta, fixed_phi):
    """The grid predicted to meet ``target``, from the tail of ``sol``'s expansion.

    The worst estimated error is split between the directions in proportion to the
    modelled tails of ``P`` and the wall stress in each, and each share is brought to
    ``target / 2`` at the fitted decay rate of that direction (at most half as many
    modes again per cycle).
    """
    N, M = sol.info["n_theta"], sol.info["n_phi"]
    axisymmetric = sol._disc.reduction.axisymmetric
    worst = max(accuracy["P"], accuracy["v"], accuracy["wall_max"])
    tails = direction_tails(sol)
    total = sum(t["tail"] for d, t in tails.items() if not (d == "phi" and axisymmetric)) or 1.0
    add = {}
    for d, t in tails.items():
        if (d == "phi" and (axisymmetric or fixed_phi)) or (d == "theta" and fixed_theta):
            add[d] = 0
            continue
        share = worst * t["tail"] / total
        r = min(max(t["rate"], 0.2), 0.9)
        need = math.log(0.5 * target / share) / math.log(r) if share > 0.5 * target else 0.0
        limit = math.ceil(N / 2) if d == "theta" else max(1, math.ceil((M - 1) / 4))
        add[d] = int(min(max(math.ceil(need) + 1, 0), limit)) if need > 0 else 0
    if add.get("theta", 0) == 0 and add.get("phi", 0) == 0:
        if fixed_theta or (fixed_phi and not axisymmetric):
            return None  # the error is in the direction the user fixed
        # Below target in both predicted shares but not in the estimate: grow the
        # larger tail.
        d = "theta" if axisymmetric else max(("theta", "phi"), key=lambda d: tails[d]["tail"])
        add[d] = 2
    return N + add.get("theta", 0), M + 2 * add.get("phi", 0)


def solve_spectral(shape, material, mu_w, gravity=(0.0, 0.0, -1.0), n_theta=None, n_phi=None,
                   tol=1e-12, max_iterations=30, continuation=True, symmetry="auto",
                   phi_stretch=0.0, theta_stretch=-1.0, initial=None, guess="radial",
                   target_error=DEFAULT_TARGET_ERROR, max_unknowns=DEFAULT_MAX_UNKNOWNS,
                   estimate=True, wall_points=512, coarse_grid=True):
    """Chebyshev-Fourier collocation solution of the similarity system in a pyramidal hopper.

    Args:
        shape: a :mod:`fem_hopper.geometry.shapes` shape (``C``, ``dC``, symmetry flags).
        material: a :mod:`fem_hopper.materials` material.
        mu_w: wall friction coefficient (``>= 0``).
        gravity: unit gravity vector in the hopper frame (``rho g = 1``).
        n_theta: Chebyshev-Gauss-Radau nodes ``N`` in ``Theta``; None: adapted.
        n_phi: Fourier nodes ``M`` (odd) over the reduced azimuthal period; None: adapted.
        tol: Newton tolerance on the max-norm of the scaled residual.
        max_iterations: Newton steps per solve (the direct attempt before continuation
            stops at :data:`DIRECT_STEPS`, each continuation step at
            :data:`.continuation.CONTINUATION_STEPS`).
        continuation: follow a homotopy from the cone when the direct solve fails.
        symmetry: ``auto | rotation | mirror | none`` (see :class:`.discretization.PeriodReduction`).
        phi_stretch: node clustering ``kappa >= 1`` at the corners of shapes with a
            rotation order ``q >= 2`` (:class:`~.collocation.AzimuthMap`); ``0`` picks
            :func:`.scene.default_stretch`, ``1`` is plain equispaced Fourier.  For shapes
            with the shape's ``azimuth_breaks()`` (the nozzle) any value but ``1`` selects the
            :class:`~.collocation.SegmentMap` flat at the breaks.
        theta_stretch: wall clustering ``gamma >= 0`` of the polar nodes
            (:class:`~.collocation.WallMap`); negative picks :func:`default_wall_stretch`,
            ``0`` is plain Chebyshev.
        initial: optional solution of the same or a nearby scene (e.g. on a coarser
            grid, or the previous point of a sweep) to start Newton from.
        guess: ``"radial"`` or ``"generic"`` initial guess (see the module docstring).
        target_error: relative accuracy of ``P``, ``v`` and the peak wall stress that the
            adaptive choice of the open directions aims at; ``resolved`` in
            ``info["accuracy"]`` says whether the estimate meets it.
        max_unknowns: budget of an adaptive run: the largest grid it may solve (the
            estimate's richer grid included).
        estimate: compute ``info["accuracy"]`` (one solve on :func:`richer_grid`);
            needed by the adaptive choice.
        wall_points: wall samples for the peak wall stress of the estimate.
        coarse_grid: grid sequencing for large grids (see :func:`_solve_grid`).

    Returns:
        :class:`~fem_hopper.spectral.solution.SpectralSolution`.

    Raises:
        InputError: bad parameters, outline or grid; ConvergenceError: Newton (and
        continuation) failed; NotPhysicalError: converged to a non-physical state.
    """
    t0 = time.perf_counter()
    mu_w = float(mu_w)
    if not (math.isfinite(mu_w) and mu_w >= 0.0):
        raise InputError(f"material.mu_w = {mu_w}: wall friction must be a non-negative number")
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)) or abs(np.linalg.norm(g) - 1.0) > 1e-9:
        raise InputError("gravity must be a unit 3-vector")
    if g[2] >= 0:
        raise InputError("hopper.tilt_deg: gravity must point down the hopper axis (|tilt| < 90)")
    if n_theta is not None and (int(n_theta) != n_theta or n_theta < 4):
        raise InputError(f"spectral.n_theta = {n_theta}: need an integer >= 4")
    if n_phi is not None and (int(n_phi) != n_phi or n_phi < 1 or n_phi % 2 == 0):
        raise InputError(f"spectral.n_phi = {n_phi}: need an odd positive integer")
    if guess not in GUESSES:
        raise InputError(f"spectral.guess = {guess!r}: expected one of {', '.join(GUESSES)}")
    target_error = float(target_error)
    if not (0.0 < target_error < 1.0):
        raise InputError(f"spectral.target_error = {target_error}: must lie in (0, 1)")
    check_shape(shape)
    scene = Scene(shape, material, mu_w, g, symmetry, phi_stretch, theta_stretch, guess)
    adaptive = n_theta is None or (n_phi is None and not scene.reduction.axisymmetric)
    if adaptive and not estimate:
        raise InputError("spectral: choosing n_theta or n_phi for the target needs the error estimate")
    _check_grid(scene, n_theta, n_phi)
    N = int(n_theta) if n_theta is not None else max(START_GRID[0], scene.n_min)
    M = int(n_phi) if n_phi is not None else max(START_GRID[1], scene.m_min)
    if scene.reduction.axisymmetric:
        M = 1 if n_phi is None else M
    if not adaptive:  # the adaptive choice keeps to max_unknowns; a given grid must fit
        from ..massflow.memory import check_fits_process
        largest = richer_grid(N, M, scene.reduction.axisymmetric) if estimate else (N, M)
        check_fits_process(_unknowns(scene, *largest),
                           f"spectral.n_theta = {N}, spectral.n_phi = {M}"
                           + (f" (with the error estimate's grid {largest})" if estimate else ""))
    kw = dict(tol=tol, max_iterations=max_iterations, continuation=continuation)
    cycles, iterations, accuracy, stopped = [], 0, None, None
    prev, reuse = initial, None
    while True:
        t_cycle = time.perf_counter()
        if reuse is not None:
            sol, reuse = reuse, None
        else:
            sol = _solve_grid(scene, N, M, initial=prev, coarse_grid=coarse_grid, **kw)
            iterations += sol.info["newton_iterations"]
        cycle = {k: sol.info[k] for k in ("n_theta", "n_phi", "unknowns", "newton_iterations")}
        if not estimate:
            cycle["seconds"] = time.perf_counter() - t_cycle
            cycles.append(cycle)
            break
        Nr, Mr = richer_grid(N, M, scene.reduction.axisymmetric)
        progress.report(f"spectral: error estimate on the grid ({Nr}, {Mr})")
        richer = _solve_grid(scene, Nr, Mr, initial=sol, coarse_grid=False, **kw)
        iterations += richer.info["newton_iterations"]
        accuracy = accuracy_record(sol, richer, target_error, wall_points)
        cycle.update({"richer_grid": [Nr, Mr],
                      "estimate": {k: accuracy[k] for k in ("P", "v", "wall_max")},
                      "seconds": time.perf_counter() - t_cycle})
        cycles.append(cycle)
        progress.report("spectral: ({}, {}): estimated relative errors P {P:.2e}, v {v:.2e}, wall max "
                        "{wall_max:.2e}".format(N, M, **accuracy))
        if accuracy["resolved"]:
            break
        if not adaptive:
            stopped = "the grid is given (spectral.n_theta, spectral.n_phi)"
            break
        given = ("the error is in the direction given by spectral."
                 + ("n_theta" if n_theta is not None else "n_phi"))
        worst = max(accuracy[k] for k in ("P", "v", "wall_max"))
        if len(cycles) > 1 and worst > STAGNATION * max(cycles[-2]["estimate"].values()):
            stopped = "the estimate no longer decreases with the grid" + (
                f": {given}" if n_theta is not None or n_phi is not None else "")
            break
        nxt = _next_grid(sol, accuracy, target_error, n_theta is not None, n_phi is not None)
        if nxt is None:
            stopped = given
            break
        # Every cycle grows at least to the estimate's grid, whose solution is at hand.
        nxt = (nxt[0] if n_theta is not None else max(nxt[0], Nr),
               nxt[1] if (n_phi is not None or scene.reduction.axisymmetric) else max(nxt[1], Mr))
        if _unknowns(scene, *richer_grid(*nxt, scene.reduction.axisymmetric)) > max_unknowns:
            stopped = (f"the next grid {nxt} would need more than spectral.max_unknowns = "
                       f"{max_unknowns} unknowns (with the estimate's grid)")
            break
        prev = richer
        reuse = richer if nxt == (Nr, Mr) else None
        N, M = nxt
    info = dict(sol.info)
    info["newton_iterations"] = iterations
    info["cycles"] = cycles
    info["solve_seconds"] = time.perf_counter() - t0
    if accuracy is not None:
        if not accuracy["resolved"]:
            accuracy["stopped"] = stopped
            if adaptive:
                progress.warn(
                    f"spectral: accuracy target {target_error:g} not met ({stopped}): estimated "
                    "relative errors P {P:.2e}, v {v:.2e}, wall max {wall_max:.2e}".format(**accuracy))
        info["accuracy"] = accuracy
    sol.info = info
    return sol
