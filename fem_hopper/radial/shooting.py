"""Independent cross-check of the radial solutions: shooting from the pole.

The check shares only the algebraic relations (:mod:`.relations`, hence
:mod:`fem_hopper.materials`) with the collocation solver and nothing of its
discretisation: ``Trt`` and ``Ttt`` are integrated from a series start next to the pole
(``Trt ~ a theta``, ``2a = -1 - 3 Trr(0) + 2 Ttt(0)``, ``Ttt(0) = K Trr(0)`` with the
passive ratio ``K``; ``docs/equations.md``, "Radial solutions in a cone") by
:func:`scipy.integrate.solve_ivp`, with ``Trr`` and ``Tpp`` solved pointwise from the
relations, and the axis stress ``Trr(0)`` is adjusted for the wall condition.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from ..errors import ConvergenceError, InputError, NotPhysicalError
from .closure import passive_closure, track_closure
from .relations import BRENTQ_RTOL, check_inputs, passive_ratio, physical_reason, reduced_tensor

__all__ = ["shoot_radial", "shooting_mass_flow_limit", "shoot_once", "Breakdown"]

#: Series start, relative to theta_w: the neglected terms are O(theta0^2).
_THETA0 = 1e-7


class Breakdown(Exception):
    """The shooting trajectory left the physical passive states."""


def shoot_once(material, theta_w, Trr0, theta_eval, rtol, K=None, max_calls=3000, velocity=True,
               dense=False, passive=True):
    """Integrate from the pole for the axis stress ``Trr0``.

    Args:
        material: the material.
        theta_w: wall half-angle (radians), the end of the integration.
        Trr0: ``Trr(0)``; ``Ttt(0) = K Trr0``.
        theta_eval: increasing angles in ``(THETA0 theta_w, theta_w]`` to sample.
        rtol: relative tolerance of DOP853 (``atol = 1e-2 rtol``).
        K: passive ratio (computed if not given).
        max_calls: cap on right-hand-side calls; a trajectory heading for a fold of the
            relations takes ever smaller steps and is stopped by it.
        velocity: also integrate ``log |Vr|`` (eq. 16); without it a trajectory may
            touch ``Trr = Ttt``, where eq. (16) is singular.
        dense: keep the dense output (``sol``).
        passive: break down where ``Trr`` reaches ``Ttt``; without it (and without
            ``velocity``) the trajectory is followed on past ``Trr = Ttt``.

    Returns:
        the :func:`~scipy.integrate.solve_ivp` result, ``y = (Trt, Ttt[, log|Vr|])``.

    Raises:
        Breakdown: the closure failed or the state left the passive branch.
    """
    K = passive_ratio(material) if K is None else K
    theta0 = _THETA0 * theta_w
    Ttt0 = K * Trr0
    a = 0.5 * (-1.0 - 3.0 * Trr0 + 2.0 * Ttt0)
    # Recent closures (Trt, Ttt, Trr, Tpp): the integrator's stages jump back and forth
    # within a step (and back after a rejected one), so each closure starts from the
    # nearest recent state, not from the last one.
    recent = [(0.0, Ttt0, Trr0, Ttt0)]
    calls = [0]

    def rhs(theta, y):
        Trt, Ttt = float(y[0]), float(y[1])
        calls[0] += 1
        if not (calls[0] < max_calls and math.isfinite(Trt) and math.isfinite(Ttt)):
            raise Breakdown
        near = min(recent, key=lambda s: abs(s[0] - Trt) + abs(s[1] - Ttt))
        Trr, Tpp = _closure_from(material, near, Trt, Ttt, passive)
        recent.append((Trt, Ttt, Trr, Tpp))
        if len(recent) > 32:
            del recent[0]
        cot = 1.0 / math.tan(theta)
        out = [-math.cos(theta) - 3 * Trr - cot * Trt + Ttt + Tpp,
               math.sin(theta) - 4 * Trt - cot * (Ttt - Tpp)]
        if velocity:
            out.append(-6 * Trt / (Trr - Ttt))
        return out

    y0 = [a * theta0, Ttt0, 0.0] if velocity else [a * theta0, Ttt0]
    return solve_ivp(rhs, (theta0, theta_w), y0, method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                     t_eval=np.clip(theta_eval, theta0, theta_w), dense_output=dense)


def _closure_from(material, state, Trt, Ttt, passive):
    """``(Trr, Tpp)`` at ``(Trt, Ttt)`` by Newton from the solved ``state``, else followed from it.

    Args:
        state: ``(Trt0, Ttt0, Trr0, Tpp0)`` on the branch.
        passive: as for :func:`~.closure.passive_closure`.

    Raises:
        Breakdown: no closure on the branch there.
    """
    Trr, Tpp, ok = passive_closure(material, Trt, Ttt, state[2], state[3], passive=passive)
    if not ok:  # in a steep layer: follow the closure from that state
        Trr, Tpp, reached = track_closure(material, state, Trt, Ttt, first_step=0.5,
                                          min_step=1.0 / 1024, passive=passive)
        if reached < 1.0:
            raise Breakdown
    return float(Trr), float(Tpp)


def _closure_along(material, Trt, Ttt, Trr0, Tpp0, passive=True):
    """``(Trr, Tpp)`` at samples ascending in theta, each closure started from its neighbour.

    Raises:
        Breakdown: no closure on the branch at some sample.
    """
    Trr, Tpp = np.empty(Trt.size), np.empty(Trt.size)
    state = (0.0, Ttt[0], Trr0, Tpp0)
    for i in range(Trt.size):
        Trr[i], Tpp[i] = _closure_from(material, state, Trt[i], Ttt[i], passive)
        state = (Trt[i], Ttt[i], Trr[i], Tpp[i])
    return Trr, Tpp


def shooting_wall_friction(material, theta_w, Trr0, rtol=1e-10, K=None):
    """Wall friction ``-Trt/Ttt`` at ``theta_w`` of the trajectory from the axis stress ``Trr0``.

    Returns:
        the ratio, or ``nan`` if the trajectory breaks down before the wall.
    """
    try:
        y = shoot_once(material, theta_w, Trr0, np.array([theta_w]), rtol, K=K)
    except Breakdown:
        return math.nan
    if y.status != 0:
        return math.nan
    return float(-y.y[0, -1] / y.y[1, -1])


def _passive_margin(material, theta_w, Trr0, K, rtol, samples=200):
    """Smallest ``(Ttt - Trr) / Ttt`` along the trajectory from ``Trr0`` (negative past the touch).

    The trajectory is followed on past ``Trr = Ttt`` (the root of the relations goes on
    smoothly there); the minimum over the samples is refined on the dense output by
    :func:`scipy.optimize.minimize_scalar` (bounded, between the neighbouring samples).
    Testing only the integrator's own stages for ``Trr < Ttt`` would miss a shallow
    dip between them.

    Returns:
        ``(margin, mu)``, ``mu`` the wall friction ``-Trt/Ttt`` at ``theta_w``.

    Raises:
        Breakdown: the trajectory has no closure somewhere.
    """
    theta = np.linspace(0.0, theta_w, samples + 1)[1:]
    y = shoot_once(material, theta_w, Trr0, theta, rtol, K=K, velocity=False, dense=True, passive=False)
    if y.status != 0:
        raise Breakdown
    Trr, Tpp = _closure_along(material, y.y[0], y.y[1], Trr0, K * Trr0, passive=False)
    ratio = (y.y[1] - Trr) / y.y[1]
    i = int(np.argmin(ratio))
    mu = float(-y.y[0, -1] / y.y[1, -1])
    if i == samples - 1:
        return float(ratio[i]), mu  # at the wall
    start = (y.y[0, i], y.y[1, i], Trr[i], Tpp[i])

    def f(t):
        Trt, Ttt = y.sol(t)
        r, _, reached = track_closure(material, start, Trt, Ttt, passive=False)
        return (Ttt - float(r)) / Ttt if reached == 1.0 else math.inf

    res = minimize_scalar(f, bounds=(theta[max(i - 1, 0)], theta[i + 1]), method="bounded",
                          options={"xatol": 1e-9 * theta_w})
    return min(float(res.fun), float(ratio[i])), mu


def shooting_mass_flow_limit(material, theta_w, Trr0_start, rtol=1e-11):
    """Mass-flow limit by shooting: the wall friction at which ``Trr`` first touches ``Ttt``.

    Along the branch of radial solutions the axis stress ``Trr(0)`` falls as ``mu_w``
    grows.  In the cases checked (Matsuoka-Nakai, large friction angles, theta_w = 30
    deg) the branch ends when the profile touches ``Trr = Ttt`` inside the cone, where
    eq. (16) is singular and the flow beyond stagnates.  The smallest ``(Ttt - Trr) /
    Ttt`` of the trajectory from the axis (:func:`_passive_margin`) is a smooth function
    of ``Trr(0)`` that changes sign there; its root is found by Brent's method and the
    wall friction of that trajectory is the limit.

    Args:
        Trr0_start: an axis stress with a physical trajectory (a radial solution below
            the limit); the search walks down from it.
        rtol: tolerance of the integrations.

    Returns:
        ``(mu_limit, Trr0_limit)``.

    Raises:
        ConvergenceError: no sign change of the margin was found below ``Trr0_start``.
    """
    K = passive_ratio(material)
    last = {}

    def margin(logc):
        g, mu = _passive_margin(material, theta_w, math.exp(logc), K, rtol)
        last[logc] = mu
        return g

    hi = math.log(Trr0_start)
    try:
        if not margin(hi) > 0.0:
            raise ConvergenceError(f"shooting: T_rr(0) = {Trr0_start:.6g} is not below the limit")
        lo, step = None, 1e-3
        for _ in range(30):  # walk down until the margin changes sign
            c = hi + math.log1p(-step)
            if margin(c) < 0.0:
                lo = c
                break
            hi, step = c, 2.0 * step
    except Breakdown:
        raise ConvergenceError("shooting: a trajectory has no closure before the touch") from None
    if lo is None:
        raise ConvergenceError("shooting: the margin keeps its sign below the starting axis stress")
    logc = brentq(margin, lo, hi, xtol=1e-13, rtol=BRENTQ_RTOL)
    if logc not in last:
        margin(logc)
    return last[logc], math.exp(logc)


def _secant(wall, c0, c1, tol, xtol):
    w0, w1 = wall(c0, tol), wall(c1, tol)
    for _ in range(60):
        if not math.isfinite(w1):
            # The integration broke down (no physical state on the way): step back.
            c1 = 0.5 * (c0 + c1)
            w1 = wall(c1, tol)
            continue
        if w1 == w0 or abs(w1) < 1e-15:
            break
        c_new = c1 - w1 * (c1 - c0) / (w1 - w0)
        c_new = min(max(c_new, 0.5 * c1), 2.0 * c1)  # keep the axis stress positive
        c0, w0, c1 = c1, w1, c_new
        w1 = wall(c1, tol)
        if abs(c1 - c0) <= xtol * abs(c1) and math.isfinite(w1):
            break
    return c1, w1


def shoot_radial(material, theta_w, mu_w, theta, rtol=1e-12, Trr0_guess=None, wall_tol=1e-10):
    """Radial solution by shooting (independent of the collocation).

    ``Trt`` and ``Ttt`` are integrated with DOP853 from ``theta0 = 1e-7 theta_w`` with the
    pole series; ``Trr`` and ``Tpp`` solve the algebraic relations at every step; the
    secant method adjusts ``Trr(0)`` until ``-Trt(theta_w) = mu_w Ttt(theta_w)``.
    At large friction angles or in wide cones the wall condition depends very steeply on
    ``Trr(0)`` and the secant needs a start ``Trr0_guess`` close to the answer.

    Args:
        material, theta_w, mu_w: as for :func:`~fem_hopper.radial.solve_radial`.
        theta: angles (radians, in ``[0, theta_w]``) at which to report.
        rtol: relative tolerance of the integrator.
        Trr0_guess: starting axis stress (default: from the axis relation with a linear
            shear profile).
        wall_tol: accepted wall residual ``(Trt + mu_w Ttt)(theta_w) / Ttt(0)``; where the
            wall condition depends steeply on ``Trr(0)`` the integration error limits
            what can be met.

    Returns:
        dict with the keys of :meth:`~fem_hopper.radial.RadialSolution.at`.

    Raises:
        ConvergenceError: the secant iteration did not meet the wall condition.
        NotPhysicalError: the result is not a physical passive state.
    """
    theta_w, mu_w = check_inputs(material, theta_w, mu_w)
    theta = np.asarray(theta, dtype=float)
    if np.any(theta < 0) or np.any(theta > theta_w * (1 + 1e-12)):
        raise InputError(f"theta must lie in [0, theta_w = {theta_w:.6g}] radians")
    K = passive_ratio(material)

    # The closure (Trr, Tpp) is tracked from sample to sample along the branch, so the
    # requested angles are joined by a dense set: from a distant neighbour the 2x2
    # Newton can land on the other root (at large friction angles the roots are close).
    flat = theta.ravel()
    samples, where = np.unique(np.concatenate([flat, np.linspace(0.0, theta_w, 129)]),
                               return_inverse=True)
    start = _THETA0 * theta_w
    theta_eval = samples[samples >= start]  # strictly increasing, past the series start
    last = {}

    def wall(Trr0, tol):
        try:
            y = shoot_once(material, theta_w, Trr0, theta_eval, tol, K=K)
        except Breakdown:
            return math.nan
        if y.status != 0:
            return math.nan
        last[Trr0] = y
        return (y.y[0, -1] + mu_w * y.y[1, -1]) / (K * Trr0)

    # A coarse secant search first: the early iterates need no 1e-12 integrations.
    c = Trr0_guess if Trr0_guess else 1.0 / max(2 * K - 3 + 2 * mu_w * K / theta_w, 0.5)
    step = 1e-4 if Trr0_guess else 0.1
    c, w1 = _secant(wall, c, (1 + step) * c, max(rtol, 1e-8), 1e-6)
    Trr0, w1 = _secant(wall, c, c * (1 + 1e-6), rtol, 1e-14)
    if not (math.isfinite(w1) and abs(w1) < wall_tol):
        raise ConvergenceError(f"shoot_radial: wall condition not met (residual {w1:.3g})")
    y = last[Trr0]  # the integration of the accepted iterate, sampled at theta_eval
    cols = np.empty((3, samples.size))
    near = samples < start
    cols[:, ~near] = y.y
    # Below the series start the fields are the series values.
    a = 0.5 * (-1.0 - 3.0 * Trr0 + 2.0 * K * Trr0)
    cols[0, near] = a * samples[near]
    cols[1, near] = K * Trr0
    cols[2, near] = 0.0
    try:
        Trr, Tpp = _closure_along(material, cols[0], cols[1], Trr0, K * Trr0)
    except Breakdown:
        raise NotPhysicalError("shoot_radial: the accepted trajectory has no passive closure") from None
    pick = where[:flat.size]  # back to the requested angles
    cols, Trr, Tpp = cols[:, pick], Trr[pick], Tpp[pick]
    out = {"T_rr": Trr, "T_rt": cols[0], "T_tt": cols[1], "T_pp": Tpp}
    out["P"] = (Trr + cols[1] + Tpp) / 3.0
    out["V_r"] = -np.exp(cols[2])
    T = reduced_tensor(Trr, cols[0], cols[1], Tpp)
    out["L"] = 2.0 * out["V_r"] / material.flow_direction(T)[0][0]
    reason = physical_reason(material, mu_w, Trr, cols[0], cols[1], Tpp)
    if reason and not (mu_w > 0 and reason.startswith("wall shear") and flat.max() < theta_w):
        raise NotPhysicalError(f"shoot_radial: {reason}")
    return {k: v.reshape(theta.shape) for k, v in out.items()}
