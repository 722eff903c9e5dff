"""Where radial solutions exist: continuation, the mass-flow limit, no-solution messages.

Newton from the built-in guess (:mod:`.collocation`) solves most cases directly.  When
it fails, the solution is followed from a frictionless wall in a narrower cone:
``(20 deg, 0) -> (theta_w, 0) -> (theta_w, mu_w)``.  A leg that stalls (its steps shrink
to nothing while the profile is resolved) ends the branch of radial solutions: beyond
the mass-flow limit (large ``mu_w``) and, at small friction angles, below a minimum
wall friction given by the gravity-free passive field, there is no radial solution,
and :class:`~fem_hopper.errors.NoSolutionError` says why.

The grid adapts along the way.  At large friction angles the profile develops a thin
interior layer (``T_pp`` drops by orders of magnitude across a few degrees) that
sharpens with the wall friction; on a fixed coarse grid the discrete branch then ends
long before the true one (Matsuoka-Nakai delta = 88 deg, theta_w = 30 deg: at
``mu_w = 0.245`` on 20 nodes, against ``mu_w ~ 0.96`` resolved).  So after every step
the Chebyshev tail of the stresses is checked and the grid refined when it exceeds
:data:`PATH_TAIL`, and a leg that stalls on a grid whose tail exceeds
:data:`END_TAIL` is refined and continued before any conclusion is drawn; a stall on
the largest grid with an unresolved profile is a :class:`ConvergenceError`, not an
answer about existence.
"""

import math

import numpy as np

from ..errors import ConvergenceError, NoSolutionError, NotPhysicalError
from .collocation import MAX_N, next_n, nodal_values, solve_at, starting_n, stress_tail
from .relations import check_inputs, passive_ratio, wall_friction_bound
from .shooting import Breakdown, shoot_once
from .system import project

__all__ = ["mass_flow_limit", "solve_path", "continue_path", "PATH_TAIL", "END_TAIL"]

#: Stress tail above which a continuation step refines its grid.
PATH_TAIL = 1e-8
#: Stress tail below which a stalled continuation leg is taken to end the branch.
END_TAIL = 1e-9
#: Frictionless cone from which continuation in theta_w starts when a direct solve fails.
_SAFE_THETA_W = math.radians(20.0)
#: Axis value of ``Trr`` at which gravity (of size 1) is negligible: the shooting
#: trajectory is then the gravity-free passive field to about this relative accuracy.
_GRAVITY_FREE_TRR = 1e12


class _Stall(Exception):
    """A continuation leg stalled on a grid too coarse to tell (the largest one)."""

    def __init__(self, n, tail, reached):
        super().__init__()
        self.n, self.tail, self.reached = n, tail, reached


def continue_path(material, start, end, n, tol, sol, u, min_step=1e-6):
    """Continuation along the segment ``start -> end`` of ``(theta_w, mu_w)``.

    The unknowns are nodal values in ``x = theta / theta_w``, so a solution for one
    parameter pair predicts the next: linearly (secant through the last two solutions
    on the same grid) or, after a change of grid, by the last one.  A step halves after
    each failure and grows after a success that needed few Newton steps (x2 for at
    most two, x1.5 for three), except right after a failure.  The grid is refined (to
    the size predicted from the tail's geometric decay) whenever the stress tail of an
    accepted solution exceeds :data:`PATH_TAIL`.  The walk stops at ``end``, or when the step (a
    fraction of the segment) falls below ``min_step`` on a grid that resolves the
    profile (tail below :data:`END_TAIL`): the branch of radial solutions ends there.

    Args:
        sol, u: the solution at ``start`` and its unknowns on the ``n``-node grid.

    Returns:
        ``(solution, u, s, iterations, grids)``: the last solution reached, its unknowns,
        the fraction ``s`` of the segment covered (1 at ``end``), the Newton total and
        the grids used.

    Raises:
        _Stall: the leg stalled with the profile unresolved on the largest grid.
    """
    def at(frac):
        return tuple(a + frac * (b - a) for a, b in zip(start, end))

    def refine(sol, frac, target):
        m = next_n(sol.info["n"], stress_tail(sol.coefficients), target)
        # Intermediate points only guide the walk: 1e-9 is plenty there.
        return solve_at(material, *at(frac), m, tol if frac == 1.0 else max(tol, 1e-9),
                        u0=nodal_values(sol, m))

    total, reached, step, failed = 0, 0.0, 0.25, False
    grids = [n]
    history = [(0.0, u)]  # accepted (fraction, unknowns) on the current grid
    while reached < 1.0:
        frac = min(1.0, reached + step)
        guess = history[-1][1]
        if len(history) > 1:
            (f0, u0), (f1, u1) = history[-2:]
            secant = u1 + (frac - f1) / (f1 - f0) * (u1 - u0)
            # Past a fold of the relations (in the steep layer) the extrapolated state
            # has no passive closure: then the last solution is the guess.
            if project(material, secant, n) is not None:
                guess = secant
        try:
            # From a neighbouring solution Newton needs a few steps; failing fast keeps
            # the step halving near the end of a branch cheap.
            sol_new, u_new = solve_at(material, *at(frac), n, tol if frac == 1.0 else max(tol, 1e-9),
                                      u0=guess, maxit=8)
        except (ConvergenceError, NotPhysicalError):
            step *= 0.5
            failed = True
            if step >= min_step:
                continue
            tail = stress_tail(sol.coefficients)
            if tail <= END_TAIL:
                break  # a resolved branch ends here
            if n >= MAX_N:
                raise _Stall(n, tail, reached) from None
            target, step = END_TAIL, 1.0 / 64  # the grid may be to blame: refine, walk on
        else:
            sol, u, reached = sol_new, u_new, frac
            its = sol.info["newton_iterations"]
            total += its
            history = history[-1:] + [(frac, u)]
            if not failed:  # right after a failure the step stays: it was just found too long
                step = min(step * (2.0 if its <= 2 else 1.5 if its <= 3 else 1.0), 0.5)
            failed = False
            if n >= MAX_N or stress_tail(sol.coefficients) <= PATH_TAIL:
                continue
            target = 0.01 * PATH_TAIL
        try:
            sol, u = refine(sol, reached, target)
        except (ConvergenceError, NotPhysicalError):
            if target == END_TAIL:
                raise _Stall(n, stress_tail(sol.coefficients), reached) from None
            continue  # keep walking on the coarser grid; the end test refines again
        total += sol.info["newton_iterations"]
        n = sol.info["n"]
        grids.append(n)
        history = [(reached, u)]
    return sol, u, reached, total, grids


def _gravity_free_wall_friction(material, theta_w):
    """Smallest wall friction with a radial solution, from the gravity-free passive field.

    The wall residual ``Trt(theta_w) + mu_w Ttt(theta_w)`` of the field integrated from
    the axis grows with the axis stress ``Trr(0)`` (gravity pulls ``Trt`` negative, by
    ``2a = -1 - (3 - 2K) Trr(0)``) and tends to its gravity-free value as
    ``Trr(0) -> infinity``.  Hence a radial solution needs ``mu_w > -Trt/Ttt`` of the
    gravity-free field at the wall.  This bound is positive when the axis passive
    ratio ``K = Ttt/Trr`` is below about 3/2, i.e. at small friction angles, where the
    passive state cannot carry the converging radial stress field without wall
    friction (at ``K < 3/2`` already the pole series has ``Trt' < 0`` for every axis
    stress).

    Returns:
        the bound (negative when any ``mu_w >= 0`` is fine), or ``None`` if even the
        gravity-free field leaves the passive states before reaching the wall.
    """
    try:
        # A trajectory that leaves the passive states ends at a fold of the algebraic
        # relations, where the integrator's steps shrink without bound: the call cap
        # (20x what a regular field needs at this tolerance) catches that too.
        y = shoot_once(material, theta_w, _GRAVITY_FREE_TRR, np.array([theta_w]), 1e-7, max_calls=1000)
    except Breakdown:
        return None
    if y.status != 0:
        return None
    return float(-y.y[0, -1] / y.y[1, -1])


def _too_little_friction(material, theta_w, mu_w, minimum):
    where = (f"material.delta_deg = {material.delta_deg:.6g}: no radial solution for "
             f"{material.name} in the cone theta_w = {math.degrees(theta_w):.6g} deg")
    if minimum is None:
        exc = NoSolutionError(
            f"{where} with any wall friction: the friction angle is too small for a passive "
            f"radial stress field there (even without gravity the field from the axis leaves "
            f"the passive states T_tt > T_rr before the wall; passive ratio on the axis "
            f"K = {passive_ratio(material):.4g})")
    else:
        exc = NoSolutionError(
            f"{where} and material.mu_w = {mu_w:g}: the friction angle is too small for a "
            f"passive radial stress field unless the wall friction exceeds {minimum:.4g} "
            f"(the wall shear ratio of the gravity-free passive field, at which the stress "
            f"level grows without bound; passive ratio on the axis K = "
            f"{passive_ratio(material):.4g})")
    exc.mu_w_minimum = minimum
    return exc


def _beyond_limit(material, theta_w, mu_w, limit, grids):
    exc = NoSolutionError(
        f"material.mu_w = {mu_w:g}: no radial solution for theta_w = {math.degrees(theta_w):.6g} deg "
        f"and {material.name} delta = {material.delta_deg:.6g} deg (beyond the mass-flow limit, "
        f"which is about mu_w = {limit:.4g}, found by continuation on grids up to n = {max(grids)} "
        f"nodes with the profile resolved)")
    exc.mu_w_limit = limit  # read by mass_flow_limit
    return exc


def _unresolved(material, theta_w, stall, parameter, value):
    return ConvergenceError(
        f"material.delta_deg = {material.delta_deg:.6g}: the continuation in {parameter} stalls "
        f"near {value:.4g} (theta_w = {math.degrees(theta_w):.6g} deg, {material.name}) with the "
        f"profile unresolved on n = {stall.n} nodes (Chebyshev tail {stall.tail:.1e}): no answer "
        f"about existence")


def solve_path(material, theta_w, mu_w, n, tol, adaptive=True, mu_resolution=1e-4, direct=True):
    """Newton from the guess, else continuation ``(20 deg, 0) -> (theta_w, 0) -> (theta_w, mu_w)``.

    Args:
        n: first grid.
        adaptive: also retry the direct solve on ``3n`` nodes before any continuation
            (a grid too coarse for a steep profile can make Newton fail).
        direct: try Newton from the built-in guess first (pointless at the wall bound).
        mu_resolution: the end of the ``mu_w`` leg is bracketed to about this width.

    Returns:
        ``(solution, path)`` where ``path`` lists the legs that were needed (parameter,
        range and grids).

    Raises:
        NoSolutionError: a leg stalls before its end on a resolved profile (the message
            names the parameter; ``mu_w_limit`` or ``mu_w_minimum`` carry the bound).
        ConvergenceError: a leg stalls on the largest grid with the profile unresolved.
    """
    for m in ((n, min(MAX_N, 3 * n)) if adaptive else (n,)) if direct else ():
        try:
            sol, _ = solve_at(material, theta_w, mu_w, m, tol)
            return sol, []
        except (ConvergenceError, NotPhysicalError):
            pass
    bound = wall_friction_bound(material)
    if mu_w >= bound:
        exc = NoSolutionError(
            f"material.mu_w = {mu_w:g}: no radial solution for {material.name} delta = "
            f"{material.delta_deg:.6g} deg in any cone (beyond the mass-flow limit: the wall "
            f"friction must stay below {bound:.6g}, where the wall state reaches T_rr = T_tt)")
        exc.mu_w_limit = bound
        raise exc
    minimum = _gravity_free_wall_friction(material, theta_w)
    # A gravity-free field that breaks down only proves a small friction angle the
    # culprit when K < 3/2 (shear of the wrong sign from the pole on, for every axis
    # stress); at large friction angles it may break down in the steep interior layer
    # while the field with gravity exists.
    if (minimum is not None and mu_w <= minimum) or (minimum is None and passive_ratio(material) < 1.5):
        raise _too_little_friction(material, theta_w, mu_w, minimum)
    total, path = 0, []
    for theta0 in (_SAFE_THETA_W, math.radians(5.0), math.radians(1.0)):
        theta0 = min(theta_w, theta0)
        try:
            sol, u = solve_at(material, theta0, 0.0, n, tol)
            break
        except (ConvergenceError, NotPhysicalError):
            continue
    else:
        raise NoSolutionError(
            f"hopper.theta_w_deg = {math.degrees(theta_w):.6g}: no radial solution found for a "
            f"frictionless wall even at theta_w = {math.degrees(theta0):.3g} deg "
            f"({material.name}, delta = {material.delta_deg:.6g} deg)")
    total += sol.info["newton_iterations"]
    if theta0 < theta_w:
        try:
            sol, u, reached, its, grids = continue_path(material, (theta0, 0.0), (theta_w, 0.0), n, tol,
                                                        sol, u, 1e-4)
        except _Stall as stall:
            raise _unresolved(material, theta_w, stall, "hopper.theta_w_deg",
                              math.degrees(theta0 + stall.reached * (theta_w - theta0))) from None
        total += its
        path.append({"parameter": "theta_w", "from": theta0, "to": theta_w, "grids": grids})
        if reached < 1.0:
            last = theta0 + reached * (theta_w - theta0)
            raise NoSolutionError(
                f"hopper.theta_w_deg = {math.degrees(theta_w):.6g}: no radial solution even for a "
                f"frictionless wall ({material.name}, delta = {material.delta_deg:.6g} deg); "
                f"continuation in theta_w ends near {math.degrees(last):.4g} deg")
    if mu_w > 0.0:
        try:
            sol, u, reached, its, grids = continue_path(material, (theta_w, 0.0), (theta_w, mu_w),
                                                        sol.info["n"], tol, sol, u, mu_resolution / mu_w)
        except _Stall as stall:
            raise _unresolved(material, theta_w, stall, "material.mu_w", stall.reached * mu_w) from None
        total += its
        path.append({"parameter": "mu_w", "from": 0.0, "to": mu_w, "grids": grids})
        if reached < 1.0:
            raise _beyond_limit(material, theta_w, mu_w, reached * mu_w, grids)
    sol.info["newton_iterations"] = total
    return sol, path


def mass_flow_limit(material, theta_w, n=None, resolution=1e-6, mu_max=10.0):
    """Largest wall friction with a radial solution, by continuation in ``mu_w``.

    The continuation refines its grid by the Chebyshev tail of the stresses (see
    :func:`continue_path`), so the limit is that of the resolved profile, not of a
    coarse grid's discrete branch.

    Args:
        material: the material.
        theta_w: wall half-angle in radians.
        n: first grid (default: as :func:`~fem_hopper.radial.solve_radial` starts).
        resolution: the limit is bracketed to about this width in ``mu_w``.
        mu_max: search no further (returned if radial solutions persist up to it).

    Returns:
        the last ``mu_w`` reached (a lower bound within ``resolution`` of the limit).

    Raises:
        NoSolutionError: not even the frictionless wall has a radial solution.
        ConvergenceError: the continuation stalls on the largest grid with the profile
            unresolved.
    """
    theta_w, _ = check_inputs(material, theta_w, 0.0)
    n = starting_n(theta_w) if n is None else int(n)
    # Walk up to the algebraic wall bound, so that the continuation (not the bound
    # itself) decides where the branch ends.
    mu_max = min(float(mu_max), wall_friction_bound(material) * (1 - 1e-12))
    try:
        solve_path(material, theta_w, mu_max, n, 1e-12, mu_resolution=resolution, direct=False)
    except NoSolutionError as exc:
        if getattr(exc, "mu_w_limit", None) is None:
            raise
        return exc.mu_w_limit
    return float(mu_max)
