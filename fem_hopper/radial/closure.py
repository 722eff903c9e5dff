"""The pointwise solution of the radial problem's two relations on the passive branch.

For given ``(Trt, Ttt)`` the flow rule and the yield condition of
:mod:`~fem_hopper.radial.relations` fix ``(Trr, Tpp)``.  This module solves them by
Newton with exact 2x2 Jacobians (complex step on floats, the compiled polynomials of
:mod:`.polynomial` on arrays), element by element (:func:`passive_closure`), and follows the root along a path from a solved
state where a direct Newton from a distant start would land on another root
(:func:`track_closure`).  The collocation solver and the shooting check share it; it
knows nothing of either method.
"""

import math

import numpy as np

from .polynomial import relations_and_derivatives
from .relations import solver_relations

__all__ = ["closure_step", "passive_closure", "track_closure"]


def closure_step(material, Trr, Trt, Ttt, Tpp, h=1e-30):
    """One Newton step ``(dTrr, dTpp)`` on the two relations for fixed ``(Trt, Ttt)``.

    The 2x2 Jacobian is exact (complex step through the material functions).  Entries
    may be floats (the shooting right-hand side) or arrays (node by node); for arrays
    both complex-step directions are evaluated side by side in one call.
    """
    if np.ndim(Trr):
        m = np.size(Trr)
        two = (lambda a: np.concatenate([np.broadcast_to(a, (m,))] * 2))
        a = solver_relations(material, np.concatenate([Trr + 1j * h, Trr]), two(Trt), two(Ttt),
                             np.concatenate([Tpp, Tpp + 1j * h]))
        return _newton_2x2(a[0][:m], a[1][:m], a[0][m:].imag, a[1][m:].imag, h)
    fa = solver_relations(material, Trr + 1j * h, Trt, Ttt, Tpp)
    fb = solver_relations(material, Trr, Trt, Ttt, Tpp + 1j * h)
    f0, f1 = fa[0].real, fa[1].real
    j11, j21, j12, j22 = fa[0].imag / h, fa[1].imag / h, fb[0].imag / h, fb[1].imag / h
    det_j = j11 * j22 - j12 * j21
    return (-f0 * j22 + f1 * j12) / det_j, (f0 * j21 - f1 * j11) / det_j


def passive_closure(material, Trt, Ttt, Trr, Tpp, maxit=30, passive=True, rtol=1e-15, jacobian=False):
    """``(Trr, Tpp)`` solving both relations for given ``(Trt, Ttt)``, on the passive branch.

    Newton (:func:`closure_step`) from ``(Trr, Tpp)``, which must be near the wanted root
    (the relations have other roots; at large friction angles they lie close).  Works
    element by element on arrays or on floats.  An element stops when its update is at
    1e-15 of the size of its stress state (``|Trr| + |Trt| + |Ttt| + |Tpp|``: at large
    friction angles ``Trr`` and ``Tpp`` are orders of magnitude below ``Ttt``), no
    longer shrinks below 1e-12 of it (the rounding floor) or, converging quadratically,
    the next update predicted from the last two is at 1e-15 of it
    (:func:`_closure_converged`).  It fails when an update
    grows and exceeds a tenth of that size (Newton has left the root's basin; smaller
    updates of a converging element need not shrink monotonically at first), when it
    has not converged in ``maxit`` steps, or when it lands off the passive branch
    ``0 < Trr < Ttt``, ``Tpp > 0``.

    Args:
        passive: require ``Trr < Ttt``; without it the root is followed on past
            ``Trr = Ttt`` (where the branch of radial solutions ends).
        rtol: the predicted next update at which the quadratic regime stops, relative
            to the stress state (a float, or an array like ``Trr``): looser for the
            intermediate points of :func:`track_closure`, which only start the next.
        jacobian: (arrays only) every evaluation also carries the derivatives in
            ``Trt`` and ``Ttt``, and the relations and all four derivatives at the result
            are returned too (what a Newton step of the collocation needs next).

    Returns:
        ``(Trr, Tpp, ok)``: the solved values where ``ok``, the starting values elsewhere;
        with ``jacobian`` also ``(F, G)``: the relations ``F`` (shape ``(2, m)``) and
        their derivatives ``G[:, k]`` in ``Trr, Trt, Ttt, Tpp`` (shape ``(2, 4, m)``) of
        the last evaluation, ``F`` carried to the result by the last update (its exact
        linearisation there: the update is below 1e-8 of the state, so ``G`` is exact to
        that order).
    """
    if not np.ndim(Trr):
        return _passive_closure_scalar(material, Trt, Ttt, Trr, Tpp, maxit, passive, rtol)
    Trr0 = np.array(Trr, dtype=float)
    Tpp0 = np.array(Tpp, dtype=float)
    shape = Trr0.shape
    X0 = np.array([Trr0.ravel(), Tpp0.ravel()])  # (Trr, Tpp) of every element
    Trt, Ttt = (np.ravel(a) if np.shape(a) == shape else np.broadcast_to(a, shape).ravel() for a in (Trt, Ttt))
    if np.ndim(rtol):
        rtol = np.broadcast_to(rtol, shape).ravel()
    X, done, (F, G), X_prev = _closure_iterations(material, Trt, Ttt, X0, maxit, rtol)
    rr, pp = X
    ok = done & (rr > 0) & (pp > 0) & ((Ttt > rr) | (not passive))
    X = np.where(ok, X, X0)
    out = X[0].reshape(shape), X[1].reshape(shape), ok.reshape(shape)
    if not jacobian:
        return out
    dX = X - X_prev
    return out + ((F + G[:, 0] * dX[0] + G[:, 3] * dX[1], G),)


def _closure_iterations(material, Trt, Ttt, X0, maxit, rtol):
    """The Newton iterations of :func:`passive_closure` on flat arrays.

    Every element is stepped each iteration (the arrays are small: the cost is per
    operation, not per element) and an element's values freeze once it has converged
    or failed.  The relations and their derivatives in all four stresses come from the
    compiled polynomials of :mod:`.polynomial` (one evaluation per iteration).

    Returns:
        ``(X, done, (F, G), X_prev)``: the final ``(Trr, Tpp)`` of shape ``(2, m)``, the
        converged elements, the last evaluation (relations ``(2, m)``, derivatives
        ``(2, 4, m)``) and the state it was made at.
    """
    m = X0.shape[1]
    S = np.empty((4, m))
    S[1], S[2] = Trt, Ttt
    fixed_scale = np.abs(Ttt) + np.abs(Trt)
    active = None  # None: every element still steps (the common case, fewer operations)
    done = np.zeros(m, dtype=bool)
    prev = np.inf
    X = X0
    with np.errstate(all="ignore"):
        for it in range(maxit):
            S[0::3] = X
            F, G = relations_and_derivatives(material, S)
            d = _newton_2x2_real(F, G)
            # Keep positive: Trr and Tpp lose at most 90 % in one update (see _keep_positive).
            floor = -0.9 * X
            low = d < floor
            if low.any():
                d *= np.minimum(*np.where(low, floor / d, 1.0))
            X_prev, X = X, X + d if active is None else np.where(active, X + d, X)
            size = np.abs(d).sum(axis=0)
            r = size / (np.abs(X).sum(axis=0) + fixed_scale)
            bad = ~np.isfinite(size)
            if it:  # an update that grows (never the first) and is large: left the basin
                bad |= (size > prev) & (r > 1e-1)
            conv = _closure_converged(r, size / prev, it == 0, rtol)
            conv &= ~bad
            prev = size  # frozen elements' entries are never read again
            if active is None:
                if conv.all():
                    return X, conv, (F, G), X_prev
                active = np.ones(m, dtype=bool)
            done |= active & conv
            active &= ~(conv | bad)
            if not active.any():
                break
    return X, done, (F, G), X_prev


def _newton_2x2_real(F, G):
    """Newton update ``(dTrr, dTpp)``, shape ``(2, m)``, of the relations ``F`` with
    derivatives ``G`` (:func:`~.polynomial.relations_and_derivatives`)."""
    a11, a12, a21, a22 = G[0, 0], G[0, 3], G[1, 0], G[1, 3]
    d = np.empty_like(F)
    d[0] = F[1] * a12 - F[0] * a22
    d[1] = F[0] * a21 - F[1] * a11
    d /= a11 * a22 - a12 * a21
    return d


def _closure_converged(r, rho, first, rtol=1e-15):
    """The stopping test of :func:`passive_closure` (floats or arrays).

    Args:
        r: the update relative to the size of the stress state.
        rho: the update relative to the previous one.
        first: whether it is the first update.
        rtol: see :func:`passive_closure`.

    Converged: the update is at 1e-15 of the stress state; or it no longer shrinks
    below 1e-12 of it (the rounding floor), or is the first update and that small (the
    next is then about its square); or, in the quadratic regime (an update below
    ``1e-8 sqrt(rtol / 1e-15)``), the next update predicted from the last two
    (``size^3 / prev^2``, since ``size ~ C prev^2``) is at ``rtol`` of the state (it
    saves the evaluation that would only confirm convergence).
    """
    if first:
        return r <= np.maximum(1e-12, rtol)
    return ((r <= 1e-15) | ((r <= 1e-12) & (rho > 0.25))
            | ((r <= 1e-8 * np.sqrt(rtol * 1e15)) & (r * rho * rho <= rtol)))


def _newton_2x2(fa0, fa1, j12h, j22h, h):
    """Newton update ``(dTrr, dTpp)`` (one array, shape ``(2, ...)``) from complex-step values.

    ``fa0, fa1``: the two relations evaluated with ``Trr + ih`` (real parts: the values,
    imaginary parts: ``h`` times the ``Trr`` derivatives); ``j12h, j22h``: ``h`` times the
    ``Tpp`` derivatives.
    """
    f0, f1 = fa0.real, fa1.real
    j11h, j21h = fa0.imag, fa1.imag
    d = np.empty((2,) + f0.shape)
    d[0] = f1 * j12h - f0 * j22h
    d[1] = f0 * j21h - f1 * j11h
    # The factors h cancel between the numerators (one) and the determinant (two).
    d *= h / (j11h * j22h - j12h * j21h)
    return d


def _keep_positive(rr, pp, d0, d1):
    """The update ``(d0, d1)`` shortened so that ``Trr`` and ``Tpp`` lose at most 90 %.

    The passive root has ``Trr, Tpp > 0``; in the steep layer of large friction angles
    ``Tpp`` is small and a full Newton step from a nearby state overshoots it into
    negative values, from where Newton wanders off.
    """
    if not np.ndim(rr):
        a = min(1.0, -0.9 * rr / d0 if d0 < -0.9 * rr else 1.0, -0.9 * pp / d1 if d1 < -0.9 * pp else 1.0)
        return a * d0, a * d1
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.minimum(np.where(d0 < -0.9 * rr, -0.9 * rr / d0, 1.0),
                       np.where(d1 < -0.9 * pp, -0.9 * pp / d1, 1.0))
    return a * d0, a * d1


def _passive_closure_scalar(material, Trt, Ttt, Trr, Tpp, maxit, passive, rtol):
    # Plain floats: the shooting right-hand side calls this thousands of times, and
    # Python arithmetic on floats is many times faster than on 0-d arrays.
    rr, pp, prev = float(Trr), float(Tpp), math.inf
    Trt, Ttt = float(Trt), float(Ttt)
    for _ in range(maxit):
        try:
            d0, d1 = _keep_positive(rr, pp, *closure_step(material, rr, Trt, Ttt, pp))
        except ZeroDivisionError:
            return Trr, Tpp, False
        rr, pp = rr + d0, pp + d1
        size, scale = abs(d0) + abs(d1), abs(rr) + abs(pp) + abs(Ttt) + abs(Trt)
        if not math.isfinite(size) or (size > prev and size > 0.1 * scale):
            return Trr, Tpp, False
        if _closure_converged(size / scale, size / prev, prev == math.inf, rtol):
            ok = 0.0 < rr and (rr < Ttt or not passive) and pp > 0.0
            return (rr, pp, True) if ok else (Trr, Tpp, False)
        prev = size
    return Trr, Tpp, False


#: ``rtol`` of the intermediate closures of :func:`track_closure` with ``loose=True``.
_LOOSE_RTOL = 1e-8


def track_closure(material, start, Trt, Ttt, first_step=1.0, min_step=1e-4, max_steps=200,
                  passive=True, predict=False, loose=False):
    """:func:`passive_closure` followed along the straight path from a solved state.

    The target ``(Trt, Ttt)`` is approached from ``start = (Trt0, Ttt0, Trr0, Tpp0)``
    (a state on the passive branch) in steps that double after each success and halve
    after each failure, element by element: at large friction angles the passive
    state is very sensitive to the shear and a direct Newton from a distant start lands
    on another root or diverges.  An element stops at the target or when its step
    falls below ``min_step`` (a fold of the relations: the branch ends there).

    Args:
        start: the solved state, floats or arrays broadcasting with ``Trt, Ttt``.
        first_step, min_step: first and smallest step, as fractions of the path.
        max_steps: cap on the closures per element.
        passive: as for :func:`passive_closure`.
        predict: start each closure from the secant through the last two accepted
            states (where both exist and it keeps ``Trr, Tpp > 0``) instead of the last
            one: fewer Newton steps per point.
        loose: solve the points before the target only to ``rtol = 1e-8`` (they only
            start the next point); the target is always solved to the full accuracy.

    Returns:
        ``(Trr, Tpp, reached)``: the closure at the fraction ``reached`` of the path
        (1 at the target) and that fraction.
    """
    Trt0, Ttt0, rr, pp = (np.array(a, dtype=float) for a in start)
    shape = np.broadcast(Trt0, Ttt0, rr, pp, np.asarray(Trt), np.asarray(Ttt)).shape
    Trt0, Ttt0, rr, pp, Trt, Ttt = (np.array(np.broadcast_to(a, shape), dtype=float)
                                    for a in (Trt0, Ttt0, rr, pp, Trt, Ttt))
    reached = np.zeros(shape)
    step = np.full(shape, float(first_step))
    active = np.ones(shape, dtype=bool)
    slope_rr, slope_pp, have_slope = np.zeros(shape), np.zeros(shape), np.zeros(shape, dtype=bool)
    for _ in range(max_steps):
        if not active.any():
            break
        s = np.where(active, np.minimum(1.0, reached + step), reached)
        start_rr, start_pp = rr, pp
        if predict:
            ds = s - reached
            guess_rr, guess_pp = rr + ds * slope_rr, pp + ds * slope_pp
            use = have_slope & (guess_rr > 0) & (guess_pp > 0)
            start_rr, start_pp = np.where(use, guess_rr, rr), np.where(use, guess_pp, pp)
        rtol = np.where(s < 1.0, _LOOSE_RTOL, 1e-15) if loose else 1e-15
        r1, p1, ok = passive_closure(material, Trt0 + s * (Trt - Trt0), Ttt0 + s * (Ttt - Ttt0),
                                     start_rr, start_pp, passive=passive, rtol=rtol)
        ok = ok & active
        if predict:
            with np.errstate(divide="ignore", invalid="ignore"):
                ds = s - reached  # positive where ok
                slope_rr = np.where(ok, (r1 - rr) / ds, slope_rr)
                slope_pp = np.where(ok, (p1 - pp) / ds, slope_pp)
            have_slope |= ok
        rr, pp = np.where(ok, r1, rr), np.where(ok, p1, pp)
        reached = np.where(ok, s, reached)
        step = np.where(ok, np.minimum(2 * step, 0.5), np.where(active, 0.5 * step, step))
        active &= (reached < 1.0) & (step >= min_step)
    return rr, pp, reached
