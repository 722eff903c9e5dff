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
linearised exactly by complex-step differentiation through the material functions, so
Newton converges quadratically.  After every update ``Trr, Tpp`` are re-solved
pointwise on the passive branch (nonlinear elimination).  ``Vr`` follows by
integrating the odd Chebyshev series of ``(log |Vr|)'`` exactly.

Where Newton from the built-in guess fails, :func:`solve_radial` hands over to the
continuation of :mod:`.existence`, which also decides that no solution exists.
"""

import functools
import math
import time

import numpy as np
from numpy.polynomial import chebyshev as cheb
from scipy.linalg.lapack import dgesv
from scipy.optimize import minimize_scalar

from ..errors import ConvergenceError, InputError, NotPhysicalError
from .relations import (check_inputs, passive_closure, passive_ratio, physical_reason, solver_relations,
                        track_closure)
from .result import FIELDS, RadialSolution, chebyshev_vandermonde

__all__ = ["RadialSolution", "solve_radial", "estimate_accuracy", "DEFAULT_N", "MAX_N",
           "DEFAULT_TARGET_ERROR"]

#: Collocation nodes in (0, theta_w] used first when ``n`` is not given (for
#: ``theta_w <= 30 deg``; wider cones start proportionally finer).
DEFAULT_N = 20
#: Largest grid of the adaptive solves (and of the continuation).
MAX_N = 320
#: Default target of the accuracy estimates (relative errors of P, v and wall stress).
DEFAULT_TARGET_ERROR = 1e-10
#: An adaptive solve whose estimates stay above this (and the target) at MAX_N fails.
_ACCEPTABLE_ERROR = 1e-8
ESTIMATOR = "doubled-grid"


# ---------------------------------------------------------------------------------
# Chebyshev collocation with parity on [-theta_w, theta_w]
# ---------------------------------------------------------------------------------
class _ParityGrid:
    """Chebyshev-Lobatto points ``x_j = cos(j pi / M)``, ``M = 2n - 1``, in x = theta/theta_w.

    The ``n`` points with ``x > 0`` (``j = 0`` is the wall) carry the unknowns; even and
    odd fields are extended to the mirrored points by parity.  All matrices act on
    half-grid values and are for the unit interval (divide derivatives by theta_w).
    """

    def __init__(self, n):
        if n < 3:
            raise InputError(f"radial n = {n}: need at least 3 collocation nodes")
        self.n = n
        M = 2 * n - 1
        j = np.arange(M + 1)
        x = np.cos(np.pi * j / M)
        c = np.where((j == 0) | (j == M), 2.0, 1.0) * (-1.0) ** j
        dX = x[:, None] - x[None, :]
        D = np.outer(c, 1.0 / c) / (dX + np.eye(M + 1))
        D -= np.diag(D.sum(axis=1))
        half = j[:n]  # node j of the half grid is mirrored at M - j
        self.x = x[:n]
        self.D_even = D[:n, half] + D[:n, M - half]
        self.D_odd = D[:n, half] - D[:n, M - half]
        # Values on the full grid -> Chebyshev coefficients (degree M): the inverse of the
        # Lobatto Vandermonde matrix is a cosine transform,
        # a_k = 2 / (M w_k) sum_j f_j cos(j k pi / M) / w_j with w = 2 at both ends.
        w = np.where((j == 0) | (j == M), 2.0, 1.0)
        Vinv = 2.0 / M * np.cos(np.pi * np.outer(j, j) / M) / np.outer(w, w)
        self.C_even = Vinv[:, half] + Vinv[:, M - half]
        self.C_odd = Vinv[:, half] - Vinv[:, M - half]
        # integration from 0 of the odd interpolant, at the half grid: a fixed matrix
        # (once per grid instead of a chebint and chebval per solve)
        self.I_odd = cheb.chebval(self.x, cheb.chebint(self.C_odd, lbnd=0.0, axis=0)).T

    def integrate_odd(self, values):
        """Exact integral from 0 of the odd interpolant of half-grid ``values``, at the half grid."""
        return self.I_odd @ values


@functools.lru_cache(maxsize=32)
def grid(n):
    """The (cached) parity grid of ``n`` nodes."""
    return _ParityGrid(n)


# ---------------------------------------------------------------------------------
# The collocated system and Newton
# ---------------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _perturbations(n, h):
    """``1j h`` on field ``k`` of the ``k``-th of four side-by-side copies of ``(4, n)`` nodal values."""
    P = np.zeros((4, 4 * n), dtype=complex)
    for k in range(4):
        P[k, k * n:(k + 1) * n] = 1j * h
    P.flags.writeable = False
    return P


def _relations_and_gradients(material, U):
    """Relations and their pointwise derivatives in the four fields (complex step).

    Args:
        U: array ``(4, n)`` of ``Trr, Trt, Ttt, Tpp`` at the nodes.

    Returns:
        ``(F, G)``: ``F`` of shape ``(2, n)`` (flow, yield), ``G`` of shape ``(2, 4, n)``.
    """
    h = 1e-30
    n = U.shape[1]
    # The four perturbations side by side: one evaluation of the material functions.
    Fc = np.array(solver_relations(material, *(np.tile(U, (1, 4)) + _perturbations(n, h))))
    return Fc[:, :n].real, Fc.imag.reshape(2, 4, n) / h


class _System:
    """Residual and exact Jacobian of the collocated stress equations for one ``(n, mu_w)``."""

    def __init__(self, material, theta_w, mu_w, n):
        self.material = material
        self.theta_w = theta_w
        self.mu_w = mu_w
        self.g = g = grid(n)
        self.n = n
        th = theta_w * g.x
        cot = 1.0 / np.tan(th)
        j = np.arange(n)
        # Momentum (14) on all nodes (rows :n); (15) on the interior nodes, the wall
        # condition at j = 0 (row n); columns: the blocks of Trr, Trt, Ttt, Tpp.
        L = np.zeros((2 * n, 4 * n))
        L[j, j] = 3.0
        L[:n, n:2 * n] = g.D_odd / theta_w
        L[j, n + j] += cot
        L[j, 2 * n + j] = -1.0
        L[j, 3 * n + j] = -1.0
        L[n + j, n + j] = 4.0
        L[n:, 2 * n:3 * n] = g.D_even / theta_w
        L[n + j, 2 * n + j] += cot
        L[n + j, 3 * n + j] = -cot
        L[n] = 0.0
        L[n, n] = 1.0
        L[n, 2 * n] = mu_w
        self.linear = L
        # The blocks the Schur complement of newton_step combines (Trr and Tpp twice:
        # they multiply the eliminated derivatives in Trt and in Ttt).
        self._L_mid = L[:, n:3 * n]
        self._L_rr, self._L_pp = L[:, :n], L[:, 3 * n:]
        self._L_rr2, self._L_pp2 = np.hstack([self._L_rr] * 2), np.hstack([self._L_pp] * 2)
        rhs_t = np.sin(th)
        rhs_t[0] = 0.0
        self.rhs = np.concatenate([-np.cos(th), rhs_t])

    def newton_step(self, u, relations=None):
        """The Newton update ``du`` solving ``J du = -R(u)``.

        The algebraic rows are pointwise, so their 2x2 blocks in ``(Trr, Tpp)`` are
        eliminated node by node (exactly: a Schur complement) and only a ``2n x 2n``
        system in ``(Trt, Ttt)`` is factorised.

        Args:
            relations: ``(F, G)`` of :func:`_relations_and_gradients` at ``u`` if known
                (from the closure that produced ``u``, :func:`project`).
        """
        n = self.n
        F, G = _relations_and_gradients(self.material, u.reshape(4, n)) if relations is None else relations
        R_lin = self.linear @ u - self.rhs
        # Node-wise: A d(rr, pp) + B d(rt, tt) = -F  ->  d(rr, pp) = c + E d(rt, tt).
        a11, a12, a21, a22 = G[0, 0], G[0, 3], G[1, 0], G[1, 3]
        det_a = a11 * a22 - a12 * a21
        if not (np.isfinite(det_a).all() and det_a.all()):
            raise ConvergenceError("radial Newton: singular algebraic block")
        # Right-hand sides -F, -B_rt, -B_tt of both rows, solved together by Cramer:
        # X_rr[0] = c_rr, X_rr[1:] = E_rr (in Trt, Ttt); likewise X_pp.
        R = -np.array([F, G[:, 1], G[:, 2]]).swapaxes(0, 1)
        inv = 1.0 / det_a
        X_rr = (a22 * R[0] - a12 * R[1]) * inv
        X_pp = (a11 * R[1] - a21 * R[0]) * inv
        S = self._L_mid + self._L_rr2 * X_rr[1:].ravel() + self._L_pp2 * X_pp[1:].ravel()
        # LAPACK directly: numpy's solve wrapper costs more than this small solve.
        _, _, d, info = dgesv(S, -R_lin - self._L_rr @ X_rr[0] - self._L_pp @ X_pp[0])
        if info != 0:
            raise ConvergenceError("radial Newton: singular Jacobian")
        d2 = d.reshape(2, n)
        d_rr = X_rr[0] + (X_rr[1:] * d2).sum(axis=0)
        d_pp = X_pp[0] + (X_pp[1:] * d2).sum(axis=0)
        return np.concatenate([d_rr, d, d_pp])


def _initial_guess(material, theta_w, mu_w, x):
    """Passive state of uniform ``Ttt`` with a linear shear ratio meeting the wall condition.

    ``Ttt = K Trr0`` (``K``: axis passive ratio) and ``Trt = -mu_w x Ttt``; ``Trr, Tpp``
    solve the algebraic relations on the passive branch at every node, tracked from the
    axis state ``Trt = 0`` (:func:`~.relations.track_closure`); a node stops at its fold
    (at large friction angles the branch folds back in the shear ratio), since a guess
    with ``Trr, Tpp`` off their branch would send Newton to the other root.  The level
    ``Trr0`` comes from the axis relation ``2a + (3 - 2K) Trr = -1`` with
    ``a theta_w = -mu_w K Trr``.
    """
    K = passive_ratio(material)
    Trr0 = 1.0 / max(2 * K - 3 + 2 * mu_w * K / theta_w, 0.5)
    Ttt = K * Trr0 * np.ones_like(x)
    if mu_w == 0.0:
        return np.concatenate([Trr0 * np.ones_like(x), 0 * x, Ttt, Ttt])
    Trr, Tpp, reached = track_closure(material, (0 * x, Ttt, Trr0 + 0 * x, Ttt), -mu_w * x * Ttt, Ttt,
                                      first_step=0.25, min_step=1e-4, predict=True, loose=True)
    return np.concatenate([Trr, -reached * mu_w * x * Ttt, Ttt, Tpp])


def project(material, u, n, relations=False):
    """``u`` with ``Trr, Tpp`` re-solved from ``Trt, Ttt`` on the passive branch, or ``None``.

    With ``relations``: ``(v, (F, G))``, the relations and their derivatives at ``v``
    (:func:`_relations_and_gradients`, from the closure's last evaluation), or
    ``(None, None)``.
    """
    U = u.reshape(4, n)
    if not relations:
        Trr, Tpp, ok = passive_closure(material, U[1], U[2], U[0], U[3])
        return np.concatenate([Trr, U[1], U[2], Tpp]) if ok.all() else None
    Trr, Tpp, ok, FG = passive_closure(material, U[1], U[2], U[0], U[3], jacobian=True)
    if not ok.all():
        return None, None
    return np.concatenate([Trr, U[1], U[2], Tpp]), FG


#: Relative size below which a Newton update is taken without re-solving the relations.
_UNPROJECTED_STEP = 1e-4


def _on_passive_branch(u, n):
    """``Trr > 0``, ``Tpp > 0`` and ``Ttt > Trr`` at every node of the unknowns ``u``."""
    U = u.reshape(4, n)
    return bool((U[0] > 0).all() and (U[3] > 0).all() and (U[2] > U[0]).all())


def _newton(system, u, tol, maxit=25):
    """Newton with nonlinear elimination of the algebraic relations.

    The update is the exact Newton step of the full system; after it ``Trr, Tpp`` are
    re-solved pointwise from the new ``Trt, Ttt`` on the passive branch
    (:func:`project`), so every iterate satisfies the algebraic relations exactly and
    stays on the physical branch.  The line search then only measures the momentum and
    wall rows, which all have the units of stress and need no weighting.  Near the
    root this is Newton on the reduced system ``(Trt, Ttt)``: quadratic convergence.
    Once the update is below :data:`_UNPROJECTED_STEP` of the stresses (the quadratic
    regime) it is taken as it is, without the re-solve, if it stays on the passive
    branch and decreases the merit: the relations are then violated by the square of
    the update only (1e-16 after an update of 1e-8), which the next step removes as
    it removes the momentum residual; the re-solves there would only cost time.

    Returns ``(u, iterations)`` or raises ConvergenceError.
    """
    material, n = system.material, system.n
    u, relations = project(material, u, n, relations=True)
    if u is None:
        raise ConvergenceError("radial Newton: the initial guess has no passive closure")

    def merit(v):
        r = system.linear @ v - system.rhs
        return math.sqrt(r @ r)

    rnorm = merit(u)
    prev_step = np.inf
    for it in range(1, maxit + 1):
        du = system.newton_step(u, relations)
        if not np.isfinite(du).all():
            raise ConvergenceError("radial Newton: non-finite update")
        scale = np.abs(u).max()
        du_max = np.abs(du).max()
        # Small updates are taken whole: near the root the residual sits at rounding level
        # and a decrease test would reject exact Newton steps.
        small = du_max <= 1e-8 * scale
        step = 1.0
        v = u + du if du_max <= _UNPROJECTED_STEP * scale else None
        if v is not None:
            # Quadratic regime: the update leaves the relations violated by its square
            # only, which the next Newton step removes; no re-solve (see the docstring).
            rt = merit(v)
            if not (_on_passive_branch(v, n) and (small or rt < (1 - 1e-4) * rnorm)):
                v = None
        relations = None  # unknown at an unprojected v: the next step evaluates them
        if v is None:
            for _ in range(20):
                v, relations = project(material, u + step * du, n, relations=True)
                if v is not None:
                    rt = merit(v)
                    if small or rt < (1 - 1e-4 * step) * rnorm:
                        break
                step *= 0.5
            else:
                raise ConvergenceError("radial Newton: line search failed")
        size = np.abs(v - u).max()
        u, rnorm = v, rt
        if step == 1.0 and (size <= tol * scale or
                            (size <= 1e-8 * scale and size**2 <= tol * scale * prev_step) or
                            (size <= 1e-10 * scale and size > 0.25 * prev_step)):
            # Second test: in the quadratic regime the next correction (about
            # size^2 / prev_step) is already below tol.  Third: the rounding floor.
            return u, it
        prev_step = size if step == 1.0 else np.inf
    raise ConvergenceError(f"radial Newton: no convergence in {maxit} iterations")


def stress_tail(coef):
    """Largest of the last three Chebyshev coefficients of the stresses, relative to each field.

    The resolution test of the continuation: the velocity is left out (near the
    mass-flow limit ``Trr`` approaches ``Ttt`` and ``(log |Vr|)'`` steepens without the
    stress problem becoming hard).
    """
    return max(np.abs(coef[k][-3:]).max() / max(np.abs(coef[k]).max(), 1e-300) for k in FIELDS)


def _build_solution(material, theta_w, mu_w, system, u, info):
    g, n = system.g, system.n
    U = u.reshape(4, n)
    coef = {"T_rr": g.C_even @ U[0], "T_rt": g.C_odd @ U[1],
            "T_tt": g.C_even @ U[2], "T_pp": g.C_even @ U[3]}
    dlog = -6.0 * U[1] / (U[0] - U[2])
    coef["log_speed"] = g.C_even @ (theta_w * g.integrate_odd(dlog))
    # Trailing coefficients, relative to each stress field's size; absolute for log|Vr|,
    # whose error is the relative error of Vr.
    tail = max(stress_tail(coef), np.abs(coef["log_speed"][-3:]).max())
    info = dict(info, n=n, dofs=4 * n, chebyshev_tail=float(tail))
    return RadialSolution(material, theta_w, mu_w, coef, info)


@functools.lru_cache(maxsize=64)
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
    k = np.arange(coef.size)
    return bool(samples.min() > 0.5 * spacing * np.dot(k * k, np.abs(coef)))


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


def solve_at(material, theta_w, mu_w, n, tol, u0=None, maxit=25):
    """One Newton solve on ``n`` nodes, checked; returns ``(solution, u)``.

    Args:
        u0: starting unknowns on this grid (default: the built-in guess).

    Raises:
        ConvergenceError: Newton failed.
        NotPhysicalError: converged off the physical passive branch.
    """
    system = _System(material, theta_w, mu_w, n)
    if u0 is None:
        u0 = _initial_guess(material, theta_w, mu_w, system.g.x)
    with np.errstate(all="ignore"):  # trial states far from the root may be singular
        u, its = _newton(system, u0, tol, maxit)
        sol = _build_solution(material, theta_w, mu_w, system, u, {"newton_iterations": its})
        reason = _check_physical(sol)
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
        ref, _ = solve_at(sol.material, sol.theta_w, sol.mu_w, m, tol, u0=nodal_values(sol, m))
    except (ConvergenceError, NotPhysicalError):
        ref = None
    if ref is None:
        e = (math.inf,) * 3
    else:
        e = sol.errors_against(ref)
    acc = {"P": e[0], "v": e[1], "wall_max": e[2], "method": ESTIMATOR,
           "resolved": bool(max(e) <= target_error)}
    return acc, ref


def next_n(n, error, target):
    """Finer grid predicted from a geometric decay of ``error`` (a tail or an estimate).

    Coefficients of a profile analytic near ``[-theta_w, theta_w]`` decay geometrically,
    ``error ~ rho^(-2n)``, so ``error^(n'/n)`` reaches ``target`` at the predicted ``n'``
    (with 15 % margin); at least 1.3x, at most 3x the old grid, capped at :data:`MAX_N`.
    """
    if 0.0 < error < 1.0:
        want = 1.15 * n * math.log(target) / math.log(error)
    else:
        want = 3.0 * n
    return int(min(MAX_N, max(math.ceil(1.3 * n), min(math.ceil(want), 3 * n))))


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
            the error) up to :data:`MAX_N` until the accuracy estimates meet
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
    while adaptive and sol.info["chebyshev_tail"] > target_error and sol.info["n"] < MAX_N:
        # The tail is cheap and at or above the errors (the trailing coefficients are
        # about the size of the first neglected ones): refine by it first.
        m = next_n(sol.info["n"], sol.info["chebyshev_tail"], target_error)
        sol, _ = solve_at(material, theta_w, mu_w, m, tol, u0=nodal_values(sol, m))
        its += sol.info["newton_iterations"]
    while True:
        acc, ref = estimate_accuracy(sol, target_error, tol)
        worst = max(acc["P"], acc["v"], acc["wall_max"])
        if acc["resolved"] or not adaptive or sol.info["n"] >= MAX_N:
            break
        # Not resolved: the finer solution is the guess on the predicted grid.
        m = next_n(sol.info["n"], worst, target_error)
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
