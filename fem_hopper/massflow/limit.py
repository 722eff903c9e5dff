"""Locate the mass-flow limit on a branch: the root of the flow margin along a path.

Used for the radial branch (cones), which follows the branch to the root; 2-D sections
use :mod:`.window` (their walk would run onto an unresolved discrete branch).

A path is a straight walk in one parameter: ``mu_w`` at fixed ``theta_w`` (the limiting
wall friction ``mu_w*``) or ``theta_w`` at fixed ``mu_w`` (the limiting half-angle
``theta_w*``).  Each step is one Newton solve from the secant prediction of the
unknowns.

Stepping.  The flow margin (:mod:`.criterion`) is smooth and falls linearly to zero at
the limit, so its predicted root (secant through the last two accepted points, or a
quadratic through three) says where the branch ends.  Each step covers the fraction
:data:`APPROACH` of the gap to that root, so the gap shrinks geometrically while every
accepted point remains a mass-flow solution.

Failures.  A step that fails (no convergence from the secant prediction nor from the
last solution, not physical, a margin that is not positive or that collapses far below
the trend, i.e. a solve that landed on the discrete branch whose wall sits at
``A_rr = 0``) halves the step.  A failure alone is not taken as the end: Newton can
fail far from it.

Stopping.  When the gap is below half the tolerance; or, on branches that may
extrapolate (the spectral one), when the predicted root has stopped moving (by less
than a quarter of the tolerance between two accepted points) within 50 tolerances of
the last point or after three failures in a row: near the limit the wall velocity
falls steeply to zero, a fixed grid does not resolve it and the solves fail before
the gap closes, while the margin's extrapolation has already converged; or when the
step falls below a quarter of the tolerance (a stall).  The answer is the predicted
root (never below the last accepted point; failures are reported, not used to clip it).
"""

import math

import numpy as np

from ..errors import ConvergenceError, NoSolutionError
from .branch import FAILURES
from .criterion import CRITERION

__all__ = ["Limit", "walk_to_limit", "mu_w_limit", "theta_w_limit", "APPROACH"]

#: Fraction of the predicted gap to the root covered by one step.
APPROACH = 0.9


class Limit:
    """A located limit.

    Attributes:
        parameter: ``"mu_w"`` or ``"theta_w"`` (radians).
        value: the limit.
        theta_w, mu_w: the fixed parameter and, for the other one, the limit.
        below: the last accepted :class:`~.branch.State` (a mass-flow solution).
        above: the first parameter value that failed, or None.
        solves: Newton solves used by the walk.
        path: ``[(value, margin, min L / mean L), ...]`` of the accepted points.
        criterion: what ends existence (:data:`~.criterion.CRITERION`).
        stalled: the discrete branch ended before its margin vanished (then ``value``
            is extrapolated from the last accepted points, a gap ``value - below``).
    """

    def __init__(self, parameter, value, below, above, solves, path, stalled=False):
        self.parameter, self.value, self.below, self.above = parameter, float(value), below, above
        self.stalled = stalled
        self.solves, self.path, self.criterion = solves, path, CRITERION
        self.theta_w = value if parameter == "theta_w" else below.theta_w
        self.mu_w = value if parameter == "mu_w" else below.mu_w

    def record(self):
        return {"parameter": self.parameter, "value": self.value, "theta_w": self.theta_w,
                "mu_w": self.mu_w, "last_accepted": getattr(self.below, self.parameter),
                "first_failed": self.above, "solves": self.solves, "criterion": self.criterion,
                "extrapolated": self.stalled, "margin_at_last": self.below.margin,
                "min_L_over_mean_L_at_last": self.below.ratio}


def _root(states, parameter):
    """Predicted root of the margin beyond the last state, or None.

    Quadratic through the last three states when it has a root ahead (the margin is
    nearly linear, so the quadratic term only corrects the extrapolation from a walk
    that stalls short of the limit), else the secant through the last two.
    """
    if len(states) < 2:
        return None
    p = [getattr(s, parameter) for s in states[-3:]]
    m = [s.margin for s in states[-3:]]
    secant = None
    slope = (m[-1] - m[-2]) / (p[-1] - p[-2])
    if slope < 0:
        secant = p[-1] - m[-1] / slope
    if len(p) == 3 and secant is not None:
        roots = np.roots(np.polyfit(np.array(p) - p[-1], m, 2))
        ahead = [r.real + p[-1] for r in roots if abs(r.imag) < 1e-14 and r.real > 0]
        if ahead and abs(min(ahead) - secant) < 0.5 * (secant - p[-1]) + 1e-12:
            return min(ahead)
    return secant


def walk_to_limit(branch, start, parameter, tol=1e-4, step=0.05, max_step=0.15, max_solves=60,
                  upper=None, extrapolate=None):
    """Walk from the mass-flow state ``start`` in ``parameter`` to where the margin vanishes.

    Args:
        branch: a :class:`~.branch.RadialBranch` or :class:`~.branch.SpectralBranch`.
        start: a converged state with a positive margin.
        parameter: ``"mu_w"`` or ``"theta_w"``.
        tol: the walk stops when the predicted gap (or the bracket) is below ``tol``.
        step, max_step: first and largest step in the parameter.
        upper: the parameter must stay below this (e.g. the wall bound, 80 deg).
        extrapolate: may stop on a converged extrapolated root (default: the branch's
            ``extrapolate``; the radial solver reaches the limit itself).

    Raises:
        ConvergenceError: the walk used ``max_solves`` solves without closing the gap.
    """
    def at(value):
        return (start.theta_w, value) if parameter == "mu_w" else (value, start.mu_w)

    states, failed, used0, roots, failures = [start], None, branch.solves, [None], 0
    if extrapolate is None:
        extrapolate = branch.extrapolate
    path = [(getattr(start, parameter), start.margin, start.ratio)]
    while branch.solves - used0 < max_solves:
        b = states[-1]
        pb = getattr(b, parameter)
        root = roots[-1]
        if root is not None and root - pb < 0.5 * tol:
            break
        previous = roots[-2] if len(roots) > 1 else None  # the prediction one accepted state back
        if (extrapolate and root is not None and previous is not None and abs(root - previous) < 0.25 * tol
                and (root - pb < 50.0 * tol or failures >= 3)):
            break  # the extrapolated root no longer moves (and the walk cannot get closer)
        if step < 0.25 * tol:
            break  # stalled: the discrete branch ends before the margin vanishes
        target = pb + (min(APPROACH * (root - pb), step) if root is not None else step)
        if upper is not None:
            target = min(target, pb + 0.5 * (upper - pb))
        guesses = [b.u]
        if len(states) > 1:
            pa = getattr(states[-2], parameter)
            guesses.insert(0, branch.predict(states[-2], b, (target - pb) / (pb - pa)))
        new = None
        for guess in guesses:  # the secant prediction, else the last solution
            try:
                new = branch.solve(*at(target), guess)
                break
            except FAILURES:
                continue
        if new is not None and len(states) > 1:
            # A Newton solve from far may land on another discrete branch, one whose wall
            # sits at A_rr = 0 (margin ~1e-8): the margin must not collapse below the trend.
            predicted = b.margin + (target - pb) * (b.margin - states[-2].margin) / (pb - pa)
            if new.margin < 0.25 * predicted:
                new = None
        if new is None or not new.margin > 0:
            # A failure is no proof of the end (Newton may fail far from it): shorten the
            # step and walk on; it does bound the limit from above when the walk stalls.
            failed = target if failed is None else min(failed, target)
            step = 0.5 * (target - pb)
            failures += 1
            continue
        failures = 0
        states.append(new)
        roots.append(_root(states, parameter))
        path.append((target, new.margin, new.ratio))
        step = min(max_step, 1.5 * step)
    else:
        settled = len(roots) > 2 and None not in roots[-2:] and abs(roots[-1] - roots[-2]) < tol
        if not settled:
            raise ConvergenceError(f"mass-flow limit in {parameter}: not located within {max_solves} "
                                   f"solves (last accepted {getattr(states[-1], parameter):.6g})")
    b = states[-1]
    pb = getattr(b, parameter)
    root = _root(states, parameter)
    above = failed if failed is not None and failed > pb else None
    # Failures do not clip the answer: a fixed-grid solve can fail (or land on the
    # branch whose wall sits at A_rr = 0) below the limit.
    value = pb if root is None else max(pb, root)
    stalled = bool(root is not None and root - pb >= 0.5 * tol)  # extrapolated beyond the last point
    limit = Limit(parameter, value, b, above, branch.solves - used0, path, stalled)
    limit.states = states  # the accepted states: starts for a neighbouring limit
    return limit


def mu_w_limit(branch, theta_w, tol=1e-4, start=None, step=None):
    """Limiting wall friction ``mu_w*`` at the half-angle ``theta_w`` (radians).

    Args:
        start: optional mass-flow state to walk from (default: the branch's solve at
            ``mu_w = 0``).
        step: first step in ``mu_w`` (default 0.05, at most the branch's ``max_step``).

    Raises:
        NoSolutionError: not even the frictionless wall gives mass flow.
    """
    if start is None:
        try:
            start = branch.start(theta_w, 0.0)
        except FAILURES as exc:
            raise NoSolutionError(f"hopper.theta_w_deg = {math.degrees(theta_w):.6g}: no mass-flow "
                                  f"solution even for a frictionless wall ({exc})") from None
    step = min(0.05 if step is None else step, branch.max_step)
    return walk_to_limit(branch, start, "mu_w", tol=tol, step=step,
                         max_step=branch.max_step)


def theta_w_limit(branch, mu_w, tol=1e-4, theta_start=math.radians(10.0), theta_max=math.radians(75.0)):
    """Limiting half-angle ``theta_w*`` (radians) at the wall friction ``mu_w``.

    The walk starts in the narrow hopper ``theta_start`` and widens it.

    Raises:
        NoSolutionError: no mass flow at ``mu_w`` even in the narrow hopper.
    """
    try:
        start = branch.start(theta_start, mu_w)
    except FAILURES as exc:
        raise NoSolutionError(f"material.mu_w = {mu_w:g}: no mass-flow solution even at theta_w = "
                              f"{math.degrees(theta_start):.3g} deg ({exc})") from None
    if not start.margin > 0:
        raise NoSolutionError(f"material.mu_w = {mu_w:g}: beyond the mass-flow limit already at "
                              f"theta_w = {math.degrees(theta_start):.3g} deg")
    return walk_to_limit(branch, start, "theta_w", tol=tol, step=math.radians(5.0),
                         max_step=math.radians(10.0), upper=theta_max)
