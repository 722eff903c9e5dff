"""The collocated radial system: the parity Chebyshev grid, the equations and Newton.

The discretisation of :mod:`.collocation` (``docs/equations.md``, section 7.1): the
four stress fields at the ``n`` Chebyshev-Lobatto nodes in ``(0, theta_w]`` (parity
extension to ``[-theta_w, theta_w]``), the momentum equations and the wall condition
as fixed matrices, the two algebraic relations node by node with their exact
derivatives (compiled polynomials of the laws, :mod:`.polynomial`), and Newton with nonlinear elimination of ``Trr, Tpp``.
"""

import functools
import math

import numpy as np
from numpy.polynomial import chebyshev as cheb
from scipy.linalg.lapack import dgesv

from ..errors import ConvergenceError, InputError
from .closure import passive_closure
from .polynomial import relations_and_derivatives

__all__ = ["grid", "CollocatedSystem", "newton_solve", "project", "relations_and_gradients"]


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
        # (once per grid instead of a chebint and chebval per solve), evaluated as a
        # product with the Vandermonde matrix T_k(x_j) = cos(k j pi / M) (chebval on a
        # matrix of coefficients is a Python Clenshaw loop over all n^2 series: 35 s at
        # n = 1136)
        integrated = cheb.chebint(self.C_odd, lbnd=0.0, axis=0)
        V = np.cos(np.outer(np.pi * half / M, np.arange(integrated.shape[0])))
        self.I_odd = V @ integrated

    def integrate_odd(self, values):
        """Exact integral from 0 of the odd interpolant of half-grid ``values``, at the half grid."""
        return self.I_odd @ values


#: Grids and operators up to this size are cached; larger ones (the final refinement of
#: the steepest profiles and their doubled estimate grids: hundreds of MB each) are not.
CACHED_N = 640


def cached_below(limit):
    """``functools.lru_cache(32)`` for calls whose last argument ``n`` is at most ``limit``;
    larger ``n`` are computed afresh (a cache of 32 matrices of that size would hold GBs)."""
    def decorate(fn):
        cached = functools.lru_cache(maxsize=32)(fn)

        @functools.wraps(fn)
        def wrapper(*args):
            return cached(*args) if args[-1] <= limit else fn(*args)
        return wrapper
    return decorate


@cached_below(CACHED_N)
def grid(n):
    """The parity grid of ``n`` nodes (cached up to :data:`CACHED_N`)."""
    return _ParityGrid(n)


# ---------------------------------------------------------------------------------
# The collocated system and Newton
# ---------------------------------------------------------------------------------
def relations_and_gradients(material, U):
    """Relations and their pointwise derivatives in the four fields.

    Args:
        U: array ``(4, n)`` of ``Trr, Trt, Ttt, Tpp`` at the nodes.

    Returns:
        ``(F, G)``: ``F`` of shape ``(2, n)`` (flow, yield), ``G`` of shape ``(2, 4, n)``
        (:func:`~.polynomial.relations_and_derivatives`).
    """
    return relations_and_derivatives(material, U)


@cached_below(CACHED_N)
def _operators(theta_w, n):
    """The fixed matrices of one ``(theta_w, n)``, all but the wall friction entry (cached:
    a sweep in ``mu_w``, as the mass-flow charts and continuations make, builds them once).

    Returns ``(L, rhs, L_rr, L_pp, L_rr2, L_pp2)``, read-only; ``L[n, 2n]`` is 0.
    """
    g = grid(n)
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
    rhs_t = np.sin(th)
    rhs_t[0] = 0.0
    rhs = np.concatenate([-np.cos(th), rhs_t])
    # The blocks the Schur complement of newton_step combines (Trr and Tpp twice:
    # they multiply the eliminated derivatives in Trt and in Ttt); the wall row of
    # both is zero, so they do not depend on mu_w.
    L_rr, L_pp = L[:, :n].copy(), L[:, 3 * n:].copy()
    out = (L, rhs, L_rr, L_pp, np.hstack([L_rr] * 2), np.hstack([L_pp] * 2))
    for a in out:
        a.flags.writeable = False
    return out


class CollocatedSystem:
    """Residual and exact Jacobian of the collocated stress equations for one ``(n, mu_w)``."""

    def __init__(self, material, theta_w, mu_w, n):
        self.material = material
        self.theta_w = theta_w
        self.mu_w = mu_w
        self.g = grid(n)
        self.n = n
        L0, self.rhs, self._L_rr, self._L_pp, self._L_rr2, self._L_pp2 = _operators(float(theta_w), n)
        L = L0.copy()
        L[n, 2 * n] = mu_w  # the wall condition -Trt = mu_w Ttt at j = 0
        self.linear = L
        self._L_mid = L[:, n:3 * n]

    def newton_step(self, u, relations=None):
        """The Newton update ``du`` solving ``J du = -R(u)``.

        The algebraic rows are pointwise, so their 2x2 blocks in ``(Trr, Tpp)`` are
        eliminated node by node (exactly: a Schur complement) and only a ``2n x 2n``
        system in ``(Trt, Ttt)`` is factorised.

        Args:
            relations: ``(F, G)`` of :func:`relations_and_gradients` at ``u`` if known
                (from the closure that produced ``u``, :func:`project`).
        """
        n = self.n
        F, G = relations_and_gradients(self.material, u.reshape(4, n)) if relations is None else relations
        # Node-wise: A d(rr, pp) + B d(rt, tt) = -F  ->  d(rr, pp) = c + E d(rt, tt).
        a11, a12, a21, a22 = G[0, 0], G[0, 3], G[1, 0], G[1, 3]
        inv = 1.0 / (a11 * a22 - a12 * a21)  # callers ignore floating-point errors (newton_solve)
        if not np.isfinite(inv).all():
            raise ConvergenceError("radial Newton: singular algebraic block")
        # Right-hand sides -F, -B_rt, -B_tt of both rows, solved together by Cramer:
        # X_rr[0] = c_rr, X_rr[1:] = E_rr (in Trt, Ttt); likewise X_pp.
        R = np.array([F, G[:, 1], G[:, 2]]).swapaxes(0, 1)
        R *= -inv
        X_rr = a22 * R[0] - a12 * R[1]
        X_pp = a11 * R[1] - a21 * R[0]
        S = self._L_mid + self._L_rr2 * X_rr[1:].ravel()
        S += self._L_pp2 * X_pp[1:].ravel()
        b = self.rhs - self.linear @ u
        b -= self._L_rr @ X_rr[0]
        b -= self._L_pp @ X_pp[0]
        # LAPACK directly: numpy's solve wrapper costs more than this small solve.
        _, _, d, info = dgesv(S, b, overwrite_a=True, overwrite_b=True)
        if info != 0:
            raise ConvergenceError("radial Newton: singular Jacobian")
        d2 = d.reshape(2, n)
        out = np.empty(4 * n)
        out[:n] = X_rr[0] + (X_rr[1:] * d2).sum(axis=0)
        out[n:3 * n] = d
        out[3 * n:] = X_pp[0] + (X_pp[1:] * d2).sum(axis=0)
        return out


def project(material, u, n, relations=False, rtol=1e-15):
    """``u`` with ``Trr, Tpp`` re-solved from ``Trt, Ttt`` on the passive branch, or ``None``.

    With ``relations``: ``(v, (F, G))``, the relations and their derivatives at ``v``
    (:func:`relations_and_gradients`, from the closure's last evaluation), or
    ``(None, None)``.  ``rtol``: the closure's tolerance (:func:`~.closure.passive_closure`).
    """
    U = u.reshape(4, n)
    if not relations:
        Trr, Tpp, ok = passive_closure(material, U[1], U[2], U[0], U[3])
        return np.concatenate([Trr, U[1], U[2], Tpp]) if ok.all() else None
    Trr, Tpp, ok, FG = passive_closure(material, U[1], U[2], U[0], U[3], jacobian=True, rtol=rtol)
    if not ok.all():
        return None, None
    return np.concatenate([Trr, U[1], U[2], Tpp]), FG


#: Relative size below which a Newton update is taken without re-solving the relations.
_UNPROJECTED_STEP = 1e-4
#: Closure tolerance of the re-solves after a large update (above :data:`_UNPROJECTED_STEP`).
_LOOSE_CLOSURE = 1e-8


def _on_passive_branch(u, n):
    """``Trr > 0``, ``Tpp > 0`` and ``Ttt > Trr`` at every node of the unknowns ``u``."""
    U = u.reshape(4, n)
    return bool((U[0] > 0).all() and (U[3] > 0).all() and (U[2] > U[0]).all())


def newton_solve(system, u, tol, maxit=25, relations=None):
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

    Args:
        relations: ``(F, G)`` at ``u`` when ``u`` already solves the relations on the
            passive branch (the direct closure of the guess): its projection is skipped.

    Returns ``(u, iterations)`` or raises ConvergenceError.
    """
    material, n = system.material, system.n
    if relations is None:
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
            # Far from the root the closure need not be exact: the relations' residual F
            # (carried to the re-solved state by the closure's last update) is part of
            # the next Newton step, which removes it with the momentum residual.  Near
            # the root (an update the quadratic regime refused) it is solved exactly, so
            # that a step that ends the iteration leaves the relations satisfied.
            rtol = _LOOSE_CLOSURE if du_max > _UNPROJECTED_STEP * scale else 1e-15
            for _ in range(20):
                v, relations = project(material, u + step * du, n, relations=True, rtol=rtol)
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
