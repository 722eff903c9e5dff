"""Radial similarity solutions in a vertical right cone by Chebyshev collocation.

In the cone ``theta < theta_w`` the axisymmetric similarity fields are
``T~ = [[Trr, Trt, 0], [Trt, Ttt, 0], [0, 0, Tpp]]`` (spherical components) and
``V~ = (Vr, 0, 0)``, functions of the polar angle only (``docs/equations.md``, "Radial
solutions in a cone").  With ``rho g = 1``:

* the flow rule ``A_tt = A_pp`` and the yield condition (:mod:`.relations`);
* momentum (14) ``Trt' + 3 Trr + cot(theta) Trt - Ttt - Tpp = -cos(theta)`` and
  (15) ``Ttt' + 4 Trt + cot(theta) (Ttt - Tpp) = sin(theta)``;
* velocity (16) ``Vr' = -6 Trt / (Trr - Ttt) Vr``;
* ``Trt(0) = 0``, wall friction ``-Trt(theta_w) = mu_w Ttt(theta_w)``, ``Vr(0) = -1``;
* the passive branch ``Ttt > Trr``.

The fields are extended to ``[-theta_w, theta_w]`` by parity (``Trt`` odd, the others
even), which is what regularity at the pole means, and represented by Chebyshev
polynomials of ``x = theta / theta_w`` through ``2n`` Gauss-Lobatto points; the ``n``
points in ``(0, theta_w]`` carry the unknowns.  The pole is not a node, ``Trt(0) = 0``
holds by construction and the ``cot(theta)`` terms are evaluated only at nodes
``theta > 0``.  The momentum equations are linear; the two algebraic relations are
linearised exactly (derivatives of the laws' polynomials, compiled once per law and
parameter from the material functions, :mod:`.polynomial`), so Newton converges
quadratically.  After every update ``Trr, Tpp`` are re-solved
pointwise on the passive branch (nonlinear elimination).  ``Vr`` follows by
integrating the odd Chebyshev series of ``(log |Vr|)'`` exactly.

Where Newton from the built-in guess fails, :func:`solve_radial` hands over to the
continuation of :mod:`.existence`, which also decides that no solution exists.
"""

import functools
import math
import time

import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import ConvergenceError, InputError, NotPhysicalError
from .closure import passive_closure, track_closure
from .relations import check_inputs, passive_ratio, physical_reason
from .result import FIELDS, RadialSolution, chebyshev_vandermonde
from .system import CACHED_N, CollocatedSystem, cached_below, grid, newton_solve, relations_and_gradients

__all__ = ["RadialSolution", "solve_radial", "estimate_accuracy", "DEFAULT_N", "MAX_N",
           "MAX_RESOLVED_N", "DEFAULT_TARGET_ERROR"]

#: Collocation nodes in (0, theta_w] used first when ``n`` is not given (for
#: ``theta_w <= 30 deg``; wider cones start proportionally finer).
DEFAULT_N = 20
#: Largest grid of the continuation (and of its direct retry).
MAX_N = 320
#: Largest grid of an adaptive solve's final refinement, once a solution is found: at
#: large friction angles near the mass-flow limit the collocation error decays slowly
#: (Matsuoka-Nakai delta = 88 deg, theta_w = 50-60 deg: 4-6e-8 on 320 nodes, 2e-11 on
#: 540-570, ``tests/test_radial.py::test_steep_large_delta_cases_resolve``).
MAX_RESOLVED_N = 640
#: Default target of the accuracy estimates (relative errors of P, v and wall stress).
DEFAULT_TARGET_ERROR = 1e-10
#: An adaptive solve whose estimates stay above this (and the target) at MAX_RESOLVED_N fails.
_ACCEPTABLE_ERROR = 1e-8
ESTIMATOR = "doubled-grid"


#: Passive ratios ``K`` up to which Newton first starts from the guess with ``Trr, Tpp``
#: left at their axis values (:func:`_initial_guess`, ``closed=False``).  Measured on
#: both laws (250 cases to delta = 71 deg MN and 56 deg VM, K <= 40, theta_w 5-60 deg,
#: mu_w 0-0.6): the same solutions as from the closed guess to 1e-13, with
#: three fewer law evaluations; at delta = 80-85 deg MN (K >= 147) Newton from there
#: fails and takes the longer path, so the guess is closed there first.
UNCLOSED_K_MAX = 40.0


def _initial_guess(material, theta_w, mu_w, x, relations=False, closed=True):
    """Passive state of uniform ``Ttt`` with a linear shear ratio meeting the wall condition.

    ``Ttt = K Trr0`` (``K``: axis passive ratio) and ``Trt = -mu_w x Ttt``; ``Trr, Tpp``
    solve the algebraic relations on the passive branch at every node: by one closure
    from the axis values where that is the tracked root (:func:`_direct_closure`, 4-5
    law evaluations instead of 11 at delta = theta_w = 30 deg), else tracked from the
    axis state ``Trt = 0`` (:func:`~.closure.track_closure`); a node stops at its fold
    (at large friction angles the branch folds back in the shear ratio), since a guess
    with ``Trr, Tpp`` off their branch would send Newton to the other root.  The level
    ``Trr0`` comes from the axis relation ``2a + (3 - 2K) Trr = -1`` with
    ``a theta_w = -mu_w K Trr``.

    With ``closed=False`` and ``K <=`` :data:`UNCLOSED_K_MAX`, ``Trr, Tpp`` keep their
    axis values (``Trr0``, ``Ttt``) instead: the shear ratio is mild there and Newton's
    first step, re-solving the relations from its update (:func:`~.system.newton_solve`),
    reaches the same root; :func:`solve_at` falls back to the closed guess if it fails.

    With ``relations``: ``(u, FG, closed)``, ``FG`` the relations and their derivatives
    at ``u`` when the direct closure (:func:`_direct_closure`) or the unclosed start
    produced it (None otherwise), so that Newton need not evaluate them again, and
    whether ``u`` solves the relations.
    """
    u, FG, closed = _guess(material, theta_w, mu_w, x, closed)
    return (u, FG, closed) if relations else u


def _guess(material, theta_w, mu_w, x, closed=True):
    K = passive_ratio(material)
    Trr0 = 1.0 / max(2 * K - 3 + 2 * mu_w * K / theta_w, 0.5)
    Ttt = K * Trr0 * np.ones_like(x)
    if mu_w == 0.0:
        return np.concatenate([Trr0 * np.ones_like(x), 0 * x, Ttt, Ttt]), None, True
    Trt = -mu_w * x * Ttt
    if not closed and K <= UNCLOSED_K_MAX:
        U = np.array([Trr0 + 0 * x, Trt, Ttt, Ttt])
        return U.ravel(), relations_and_gradients(material, U), False
    direct = _direct_closure(material, Trt, Ttt, Trr0)
    if direct is not None:
        return np.concatenate([direct[0], Trt, Ttt, direct[1]]), direct[2], True
    Trr, Tpp, reached = track_closure(material, (0 * x, Ttt, Trr0 + 0 * x, Ttt), Trt, Ttt,
                                      first_step=0.25, min_step=1e-4, predict=True, loose=True)
    return np.concatenate([Trr, reached * Trt, Ttt, Tpp]), None, True


def _direct_closure(material, Trt, Ttt, Trr0):
    """The guess's closure by one Newton solve from the axis state, if it is the tracked one.

    Tracking from the axis (:func:`~.closure.track_closure`) costs three closures; one
    direct closure from the axis values is the same root where the shear ratio is mild,
    and two checks say when it is: every node converged on the passive branch, and the
    determinant of the relations' derivatives in ``(Trr, Tpp)`` keeps the sign it has at
    the axis state at every node (the other root lies past a fold, where it vanishes).
    Returns ``(Trr, Tpp, (F, G))`` (the relations and their derivatives there, as
    :func:`~.system.newton_solve` takes them) or None (then the caller tracks).
    """
    # the axis state (Trt = 0) rides along as one more element: one closure for both;
    # to 1e-8 only: Newton's first step takes the relations' residual F with it
    Trt1, Ttt1 = np.append(Trt, 0.0), np.append(Ttt, Ttt[-1])
    with np.errstate(all="ignore"):
        Trr, Tpp, ok, (F, G) = passive_closure(material, Trt1, Ttt1, Trr0 + 0 * Ttt1, Ttt1.copy(),
                                               jacobian=True, rtol=1e-8)
    det = G[0, 0] * G[1, 3] - G[0, 3] * G[1, 0]
    if not (ok.all() and np.all(det[:-1] * det[-1] > 0)):
        return None
    return Trr[:-1], Tpp[:-1], (F[:, :-1], G[..., :-1])


def stress_tail(coef):
    """Largest of the last three Chebyshev coefficients of the stresses, relative to each field.

    The resolution test of the continuation: the velocity is left out (near the
    mass-flow limit ``Trr`` approaches ``Ttt`` and ``(log |Vr|)'`` steepens without the
    stress problem becoming hard).
    """
    c = np.abs(np.array([coef[k] for k in FIELDS]))
    return float((c[:, -3:].max(axis=1) / np.maximum(c.max(axis=1), 1e-300)).max())


def _build_solution(material, theta_w, mu_w, system, u, info):
    g, n = system.g, system.n
    U = u.reshape(4, n)
    even = g.C_even @ U[0::2].T  # T_rr and T_tt; T_pp and log|Vr| below
    dlog = -6.0 * U[1] / (U[0] - U[2])
    last = g.C_even @ np.array([U[3], theta_w * g.integrate_odd(dlog)]).T
    coef = {"T_rr": even[:, 0], "T_rt": g.C_odd @ U[1], "T_tt": even[:, 1], "T_pp": last[:, 0],
            "log_speed": last[:, 1]}
    # Trailing coefficients, relative to each stress field's size; absolute for log|Vr|,
    # whose error is the relative error of Vr.
    tail = max(stress_tail(coef), np.abs(coef["log_speed"][-3:]).max())
    info = dict(info, n=n, dofs=4 * n, chebyshev_tail=float(tail))
    return RadialSolution(material, theta_w, mu_w, coef, info)


@cached_below(CACHED_N)
def _vandermonde(points, degree, n):
    """Fixed Chebyshev Vandermonde matrices of the solver (cached by size only).

    ``points == "nodes"``: at the ``n`` nodes of :func:`grid`; ``"samples"``: at the
    ``2n + 1`` equispaced samples of :func:`_check_physical`.
    """
    x = grid(n).x if points == "nodes" else np.linspace(0.0, 1.0, 2 * n + 1)
    V = chebyshev_vandermonde(x, degree)
    V.flags.writeable = False
    return V


def _no_sign_change(coef, samples, spacing):
    """True if the series ``coef`` in ``x`` is positive on all of ``[0, 1]``.

    Its sampled values (``spacing`` apart, both ends included) exceed the most it can
    change within half a spacing: ``|T_k'| <= k^2`` on ``[-1, 1]`` (Markov) bounds the
    slope by ``sum k^2 |c_k|``.  A sufficient test only.
    """
    return bool(samples.min() > 0.5 * spacing * np.dot(_squares(coef.size), np.abs(coef)))


@functools.lru_cache(maxsize=32)
def _squares(size):
    """``k^2`` for ``k < size`` (the Markov factors of :func:`_no_sign_change`)."""
    k = np.arange(size, dtype=float)
    k *= k
    k.flags.writeable = False
    return k


def _check_physical(sol):
    """:func:`~.relations.physical_reason` on ``2n + 1`` angles and at the smallest ``Ttt - Trr``.

    Near the mass-flow limit ``Trr`` approaches ``Ttt`` at one interior angle; a shallow
    dip past ``Ttt`` can lie between samples, so the smallest ``(Ttt - Trr) / Ttt`` is
    located on the series by :func:`scipy.optimize.minimize_scalar` (bounded, between
    the neighbours of the smallest sample) and checked too, unless the series of
    ``Ttt - Trr`` and ``Ttt`` are proved positive between the samples
    (:func:`_no_sign_change`), as they are away from the limit.
    """
    n = sol.info["n"]
    c = sol.coefficient_matrix
    f = sol.series_matrix(_vandermonde("samples", c.shape[1] - 1, n))
    reason = physical_reason(sol.material, sol.mu_w, f[0], f[1], f[2], f[3])
    if reason:
        return reason
    gap = f[2] - f[0]
    i = int(np.argmin(gap / f[2]))
    spacing = 1.0 / (2 * n)
    if 0 < i < 2 * n and not (_no_sign_change(c[2] - c[0], gap, spacing)
                                       and _no_sign_change(c[2], f[2], spacing)):
        def margin(t):
            return float((sol.series("T_tt", t) - sol.series("T_rr", t)) / sol.series("T_tt", t))

        res = minimize_scalar(margin, bounds=((i - 1) * spacing * sol.theta_w, (i + 1) * spacing * sol.theta_w),
                              method="bounded",
                              options={"xatol": 1e-12 * sol.theta_w})
        if not res.fun > 0.0:
            return "not the passive branch (T_tt <= T_rr between samples)"
    return ""


def nodal_values(sol, n):
    """The unknowns of the ``n``-node grid interpolated from ``sol`` (a guess on that grid)."""
    c = sol.coefficient_matrix
    return (c[:4] @ _vandermonde("nodes", c.shape[1] - 1, n).T).ravel()


def solve_at(material, theta_w, mu_w, n, tol, u0=None, maxit=25, near=False, check=True):
    """One Newton solve on ``n`` nodes, checked; returns ``(solution, u)``.

    Args:
        u0: starting unknowns on this grid (default: the built-in guess).
        near: ``u0`` is the interpolant of a converged solution on another grid (the
            doubled grid of :func:`estimate_accuracy`): it satisfies the relations to
            the interpolation error, so Newton starts from it with the relations
            evaluated there (one law evaluation) instead of re-solving them node by
            node first; the first Newton step removes that error with the rest.
        check: check the result on the physical passive branch (the doubled grid of an
            estimate is only compared with the checked solution: a solution off the
            branch there differs from it by its own distance, which the estimate reports).

    Raises:
        ConvergenceError: Newton failed.
        NotPhysicalError: converged off the physical passive branch.
    """
    system = CollocatedSystem(material, theta_w, mu_w, n)
    if u0 is not None:
        relations = relations_and_gradients(material, u0.reshape(4, n)) if near else None
        return _newton_checked(system, u0, relations, tol, maxit, check)
    u0, relations, closed = _initial_guess(material, theta_w, mu_w, system.g.x, relations=True,
                                           closed=False)
    if not closed:
        try:
            return _newton_checked(system, u0, relations, tol, maxit, check)
        except (ConvergenceError, NotPhysicalError):
            pass  # from the closed guess, as for larger friction angles
        u0, relations, _ = _initial_guess(material, theta_w, mu_w, system.g.x, relations=True)
    return _newton_checked(system, u0, relations, tol, maxit, check)


def _newton_checked(system, u0, relations, tol, maxit, check):
    """:func:`~.system.newton_solve` from ``u0``, the solution built and (``check``) checked."""
    material, theta_w, mu_w = system.material, system.theta_w, system.mu_w
    with np.errstate(all="ignore"):  # trial states far from the root may be singular
        u, its = newton_solve(system, u0, tol, maxit, relations=relations)
        sol = _build_solution(material, theta_w, mu_w, system, u, {"newton_iterations": its})
        reason = _check_physical(sol) if check else ""
    if reason:
        raise NotPhysicalError(f"radial: {reason}")
    return sol, u


# ---------------------------------------------------------------------------------
# Accuracy
# ---------------------------------------------------------------------------------
def estimate_accuracy(sol, target_error=DEFAULT_TARGET_ERROR, tol=1e-13):
    """Relative errors of ``sol`` estimated against the solution on twice its grid.

    The estimates are ``P``, ``v``: relative L2 errors of the mean stress and of the
    velocity over the cross-section ``x3 = 1`` (area weight of that plane, see
    :meth:`RadialSolution.errors_against`), and ``wall_max``: relative error of the
    peak wall normal stress (the cone's wall stress is constant round the wall).

    Why a solve on ``2n`` nodes, started from the interpolant of ``sol`` (one to three
    Newton steps): the collocation error decays geometrically, ``e_n ~ rho^(-2n)``, so
    the ``2n`` solution is in error by about ``e_n^2`` and ``u_n - u_2n`` is ``u_n - u``
    to a relative accuracy of about ``e_n``.  Measured effectivities (estimate / error
    against ``n = 150`` or ``320``; both laws, delta 30-88 deg, theta_w 10-60 deg,
    ``n = 6..40``): 0.99-1.01 for errors above 1e-11, 0.85-1.2 between 1e-13 and
    1e-11 (the rounding of the reference), 4.3 for a velocity error of order one
    (von Mises, theta_w = 60 deg, ``n = 6``).  The Chebyshev tail of ``sol`` alone (its
    trailing coefficients relative to the leading ones, extrapolated on their
    geometric envelope) measures the truncation of the series.  That is what
    dominates the L2 error of P, but not the other two: the wall value is a point
    value whose error is the smooth low-mode part of the collocation error (up to 250
    times the first neglected coefficient of ``T_tt`` for von Mises), and the velocity
    error is the stress error amplified by ``1 / (T_tt - T_rr)`` through eq. (16) (2
    to 26 times that of ``log |V_r|`` at delta = 60-75 deg).  Envelope fits of the
    tail were off by factors 0.01 to 250, so the tail is used only where an order of
    magnitude is enough: to tell a continuation that its grid is too coarse and to
    predict the next grid.  Near the rounding floor (errors below ~1e-14) the
    estimate is itself rounding.

    Args:
        sol: a :class:`RadialSolution`.
        target_error: ``resolved`` is true when all three estimates are at or below it.
        tol: Newton tolerance of the reference solve.

    Returns:
        ``(accuracy, reference)``: the dict ``{"P", "v", "wall_max", "method",
        "resolved"}`` and the ``2n`` solution (``None`` if it failed; the estimates are
        then infinite).
    """
    m = 2 * sol.info["n"]
    try:
        ref, _ = solve_at(sol.material, sol.theta_w, sol.mu_w, m, tol, u0=nodal_values(sol, m),
                          near=True, check=False)
    except (ConvergenceError, NotPhysicalError):
        ref = None
    if ref is None:
        e = (math.inf,) * 3
    else:
        e = sol.errors_against(ref)
    acc = {"P": e[0], "v": e[1], "wall_max": e[2], "method": ESTIMATOR,
           "resolved": bool(max(e) <= target_error)}
    return acc, ref


def next_n(n, error, target, cap=MAX_N):
    """Finer grid predicted from a geometric decay of ``error`` (a tail or an estimate).

    Coefficients of a profile analytic near ``[-theta_w, theta_w]`` decay geometrically,
    ``error ~ rho^(-2n)``, so ``error^(n'/n)`` reaches ``target`` at the predicted ``n'``
    (with 15 % margin); at least 1.3x, at most 3x the old grid, capped at ``cap``.
    """
    if 0.0 < error < 1.0:
        want = 1.15 * n * math.log(target) / math.log(error)
    else:
        want = 3.0 * n
    return int(min(cap, max(math.ceil(1.3 * n), min(math.ceil(want), 3 * n))))


def starting_n(theta_w):
    """First grid of an adaptive solve: the profiles steepen with the cone's width."""
    return max(DEFAULT_N, int(math.ceil(DEFAULT_N * (theta_w / math.radians(30.0)) ** 1.5)))


def solve_radial(material, theta_w, mu_w, n=None, tol=1e-13, target_error=DEFAULT_TARGET_ERROR):
    """Radial solution in the cone of half-angle ``theta_w`` (radians) with wall friction ``mu_w``.

    Args:
        material: a :mod:`fem_hopper.materials` material.
        theta_w: wall half-angle in radians, in ``(0, pi/2)``.
        mu_w: wall friction coefficient, ``>= 0``.
        n: collocation nodes in ``(0, theta_w]`` (polynomial degree ``2n - 1`` on
            ``[-theta_w, theta_w]``); default: :data:`DEFAULT_N` scaled with
            ``theta_w``, refined (the finer grid predicted from the geometric decay of
            the error) up to :data:`MAX_RESOLVED_N` until the accuracy estimates meet
            ``target_error``.  A continuation, if one is needed, refines its grid by the
            Chebyshev tail in either case; a given ``n`` is then solved last.
        tol: Newton stopping tolerance on the relative update.
        target_error: target of the relative error estimates (``info["accuracy"]``).

    Returns:
        :class:`RadialSolution` on the verified passive branch, with
        ``info["accuracy"]`` (:func:`estimate_accuracy`) and ``info["resolved"]``.

    Raises:
        InputError: impossible ``theta_w``, ``mu_w``, ``n`` or ``target_error``, or a
            friction angle outside the verified range.
        NoSolutionError: no radial solution (beyond the mass-flow limit, or too small a
            friction angle).
        ConvergenceError: the largest grid does not resolve the profile to
            ``max(target_error, 1e-8)`` (so close to the mass-flow limit), or a given
            ``n`` cannot represent the solution.
    """
    theta_w, mu_w = check_inputs(material, theta_w, mu_w)
    if n is not None and (isinstance(n, bool) or int(n) != n or n < 3):
        raise InputError(f"radial n = {n}: need an integer of at least 3")
    target_error = float(target_error)
    if not (0.0 < target_error < 1.0):
        raise InputError(f"radial target_error = {target_error:g}: must lie in (0, 1)")
    from .existence import solve_path  # existence builds on this module

    t0 = time.perf_counter()
    adaptive = n is None
    n = starting_n(theta_w) if adaptive else int(n)
    sol, path = solve_path(material, theta_w, mu_w, n, tol, adaptive=adaptive)
    its = sol.info["newton_iterations"]
    if sol.info["n"] != n and not adaptive:
        # The continuation refined its grid; the requested grid comes last.
        try:
            sol, _ = solve_at(material, theta_w, mu_w, n, tol, u0=nodal_values(sol, n))
        except (ConvergenceError, NotPhysicalError) as exc:
            raise ConvergenceError(
                f"radial n = {n}: too coarse for this profile (the continuation needed "
                f"n = {sol.info['n']}): {exc}") from None
        its += sol.info["newton_iterations"]
    cap = MAX_RESOLVED_N
    while adaptive and sol.info["chebyshev_tail"] > target_error and sol.info["n"] < cap:
        # The tail is cheap and at or above the errors (the trailing coefficients are
        # about the size of the first neglected ones): refine by it first.
        m = next_n(sol.info["n"], sol.info["chebyshev_tail"], target_error, cap)
        sol, _ = solve_at(material, theta_w, mu_w, m, tol, u0=nodal_values(sol, m))
        its += sol.info["newton_iterations"]
    while True:
        acc, ref = estimate_accuracy(sol, target_error, tol)
        worst = max(acc["P"], acc["v"], acc["wall_max"])
        if acc["resolved"] or not adaptive or sol.info["n"] >= cap:
            break
        # Not resolved: the finer solution is the guess on the predicted grid.
        m = next_n(sol.info["n"], worst, target_error, cap)
        sol, _ = solve_at(material, theta_w, mu_w, m, tol, u0=nodal_values(sol if ref is None else ref, m))
        its += sol.info["newton_iterations"]
    if adaptive and not worst <= max(target_error, _ACCEPTABLE_ERROR):
        raise ConvergenceError(
            f"radial: profile not resolved with n = {sol.info['n']} nodes (estimated errors "
            f"P {acc['P']:.1e}, v {acc['v']:.1e}, wall {acc['wall_max']:.1e}) for "
            f"material.mu_w = {mu_w:g}, theta_w = {math.degrees(theta_w):.6g} deg: too close "
            f"to the mass-flow limit")
    sol.info["newton_iterations"] = its
    sol.info["accuracy"] = acc
    sol.info["resolved"] = acc["resolved"]
    if path:
        sol.info["continuation"] = path
    sol.info["solve_seconds"] = time.perf_counter() - t0
    return sol
