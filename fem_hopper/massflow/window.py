"""The 2-D limit from the resolved part of the branch: ``mu_w(m)`` extrapolated to ``m = 0``.

Why not walk to the root (as the radial branch does).  Where the flow margin ``m``
(:mod:`.criterion`) falls to zero, the multiplier ``L`` at that point falls like
``exp(-c / m)``: the velocity develops a boundary layer that no fixed spectral grid
resolves.  On the p = 20 square (von Mises, delta = theta_w = 30 deg) Newton fails below
``m`` ~ 0.07 on the grid (18, 29) and ~ 0.05 on (22, 37), while on (14, 21) it walks on
to ``m`` = 1e-4 along an *unresolved* discrete branch that ends at ``mu_w`` = 0.3927,
7e-3 short of the limit.  In the window ``0.07 < m < 0.25`` the margins of the three
grids agree to 3e-4, and ``mu_w(m)`` is smooth (``dm/dmu_w`` between -3.2 and -4, no
fold).  So the limit is the value at ``m = 0`` of the quadratic ``mu_w(m)`` through the
three lowest-margin points of the window (for the cone, where the radial solver reaches
the limit, the margin vanishes linearly: ``mu_w(m)`` is regular at 0).

Locating.  Each point is one Newton solve at the ``mu_w`` that the secant of ``m(mu_w)``
through the accepted points predicts for the next target margin (:data:`TARGETS`):
a secant on the criterion, not a bisection on failures.  Along a chart curve the
previous half-angle's window states, shifted by the curve's secant, are the
predictors (``seeds``): about four solves per point.

Error estimate (:attr:`Located.error`, the sum of two parts): the fit, the spread of
the root between the quadratics through the three lowest and the three highest window
points (the secant through the two lowest when there are only three); and the grid,
the difference from the same fit on a richer grid (``richer``, solved at the same
``mu_w`` from the interpolated states), whose value is then the answer.

Branch end before the window.  At larger half-angles of the square (>= 37 deg at p = 20)
the margin's minimum leaves the wall for the interior of the corner plane and the
branch ends, Newton stagnating, with ``m`` still ~ 0.3; that end moves with the grid
(0.260 on (14, 21), 0.306 on (18, 29) at 37 deg), so it is not a located limit.  The
result is then the last converged ``mu_w``, a lower bound, with criterion
:data:`BRANCH_END`.

Bracket (:func:`approach`, :func:`direct_solves`).  Continuing from the window toward
0.99 mu_w*, each fixed grid's branch ends short of it; :func:`approach` can move onto
richer grids (:func:`polar_refinements`) where it does.  On the p = 20 square (von
Mises, 30 deg) that carries it from 0.971 mu_w* on (14, 21) to 0.975 on (17, 33), 0.984
on (24, 33) and 0.987 on (32, 33) (57 s CPU).  There ``min L / mean L`` is 1.5e-6 and
falling like
``exp(-c / m)``, below :data:`MIN_RATIO` before 0.99 mu_w*, so the bracket's 0.99 half
does not hold by :func:`deforms` (bench/results/mass_flow_bracket.md).
"""

import numpy as np

from .branch import FAILURES
from .criterion import CRITERION
from .limit import Limit

__all__ = ["TARGETS", "WINDOW", "FLOOR", "BRANCH_END", "FOLD", "MAX_RELATIVE_ERROR", "DEFORMING",
           "MIN_RATIO", "REFINE_STEP", "TREND", "FOLD_TOL", "locate_mu_w", "fold_ahead", "fit_root",
           "unresolved", "deforms", "polar_refinements", "approach", "direct_solves"]

#: Target margins of the window solves, from the first to the last.
TARGETS = (0.24, 0.17, 0.12, 0.085)
#: Window points have a margin below this.
WINDOW = 0.3
#: A solve whose margin falls below this is not trusted (its velocity layer is unresolved).
FLOOR = 0.05
#: A walk toward the window whose step falls below this has reached a branch end.
MIN_STEP = 2e-3
#: Criterion of a result that is only the end of the discrete branch (a lower bound).
BRANCH_END = "branch end: no converged solution beyond, margin still positive (a lower bound)"
#: Criterion when ``mu_w(m)`` turns back inside the window (the branch folds).
FOLD = "fold: mu_w(m) has a maximum at positive margin (the branch turns back)"


class Located(Limit):
    """A :class:`~.limit.Limit` located from the window, with its error estimate.

    Attributes (besides :class:`~.limit.Limit`'s):
        error: estimated error of ``value`` (fit + grid), None at a branch end.
        fit_error, grid_error: its parts (``grid_error`` None without a richer grid).
        coarse_value: the root on this branch's own grid.
        window: the accepted states of the window, largest margin first (the
            predictors of the next half-angle).
    """

    def record(self):
        out = super().record()
        out.update({"criterion": self.criterion, "error": self.error, "fit_error": self.fit_error,
                    "grid_error": self.grid_error, "coarse_value": self.coarse_value})
        return out


def fit_root(points):
    """``(value, fit_error, criterion)`` from window points ``[(margin, mu_w), ...]`` (>= 3).

    The quadratic ``mu_w(m)`` through the three lowest margins, at ``m = 0``; a maximum
    of that quadratic at a positive margin inside the points' range is a fold.
    """
    pts = sorted(points)
    m, mu = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
    c = np.polyfit(m[:3], mu[:3], 2)
    value, criterion = float(c[2]), CRITERION
    if c[0] < 0 and 0 < -c[1] / (2 * c[0]) < m[2]:
        value, criterion = float(np.polyval(c, -c[1] / (2 * c[0]))), FOLD
    if len(m) > 3:
        other = float(np.polyval(np.polyfit(m[-3:], mu[-3:], 2), 0.0))
    else:
        other = float(np.polyval(np.polyfit(m[:2], mu[:2], 1), 0.0))
    return value, abs(value - other), criterion


def _solve(branch, theta_w, mu, guesses):
    for g in guesses:
        try:
            return branch.solve(theta_w, mu, g)
        except FAILURES:
            continue
    return None


def _reach(branch, theta_w, chain, target, max_step, budget):
    """Solves from the end of ``chain`` (margins falling) toward ``target``.

    Each solve is at the ``mu_w`` the secant of ``m(mu_w)`` through the last two
    states predicts for the target (at most ``max_step`` on), halved after a failure.

    Returns:
        ``(new states, reached)``; not reached: a branch end (or the budget spent).
    """
    chain, new, step = list(chain), [], max_step
    while chain[-1].margin > target + 0.03:
        if branch.solves >= budget:
            return new, False
        b = chain[-1]
        a = chain[-2] if len(chain) > 1 else None
        mu = b.mu_w + step
        if a is not None:
            slope = (b.margin - a.margin) / (b.mu_w - a.mu_w)
            if slope < 0:
                mu = b.mu_w + min(step, (target - b.margin) / slope)
        # One guess per try: a failed solve costs a dozen Newton steps, and halving the
        # step is the cheaper retry.
        guess = b.u if a is None else branch.predict(a, b, (mu - b.mu_w) / (b.mu_w - a.mu_w))
        s = _solve(branch, theta_w, mu, [guess])
        if s is None or not FLOOR < s.margin < b.margin:
            step = 0.5 * (mu - b.mu_w)
            if step < MIN_STEP:
                return new, False
            continue
        chain.append(s)
        new.append(s)
        step = min(max_step, 2.0 * step)
    return new, True


def _fill(branch, theta_w, states, max_step, budget):
    """Add solves until every target of :data:`TARGETS` has a state; False at a branch end."""
    for target in TARGETS:
        states.sort(key=lambda s: -s.margin)
        if any(abs(s.margin - target) < 0.03 for s in states):
            continue
        above = [s for s in states if s.margin > target]
        below = [s for s in states if s.margin < target]
        if above and below:
            # A step that fell past this target too (margins fall fast in a wide
            # section): one solve at the interpolated mu_w between the two states
            # around it, not a second walk from the state above (which repeated the
            # same solve and left two states at one mu_w).
            a, b = above[-1], below[0]
            mu = a.mu_w + (target - a.margin) * (b.mu_w - a.mu_w) / (b.margin - a.margin)
            s = _solve(branch, theta_w, mu, [branch.predict(a, b, (mu - b.mu_w) / (b.mu_w - a.mu_w)), a.u])
            if s is not None and FLOOR < s.margin < a.margin:
                states.append(s)
            continue
        if not above:
            # Every state is already below the target: one solve back up the secant.
            a, b = states[0], states[1] if len(states) > 1 else None
            if b is None or a.margin == b.margin:
                continue
            mu = a.mu_w + (target - a.margin) * (b.mu_w - a.mu_w) / (b.margin - a.margin)
            s = _solve(branch, theta_w, mu, [a.u])
            if s is not None and s.margin > FLOOR:
                states.append(s)
            continue
        new, reached = _reach(branch, theta_w, above, target, max_step, budget)
        states.extend(new)
        if not reached:
            return False
    states.sort(key=lambda s: -s.margin)
    return True


def locate_mu_w(branch, theta_w, seeds=(), start=None, richer=None, max_solves=40, max_step=0.05):
    """Limiting wall friction at ``theta_w`` on a spectral branch, from the resolved window.

    Args:
        branch: a :class:`~.branch.SpectralBranch`.
        theta_w: half-angle (radians).
        seeds: ``[(mu_w, [unknowns, ...]), ...]`` predicted window states at this
            ``theta_w`` (from a neighbouring half-angle), each with guesses tried in turn.
        start: a converged state at this ``theta_w`` to walk from when the seeds do not
            fill the window (default: the branch's start at ``mu_w = 0``).
        richer: optional branch on a richer grid for the grid part of the error.

    Returns:
        :class:`Located`.

    Raises:
        NoSolutionError, ConvergenceError: not even the start converges.
    """
    used0 = branch.solves
    r0 = richer.solves if richer is not None else 0
    states = []
    for mu, guesses in seeds:
        s = _solve(branch, theta_w, mu, guesses)
        if s is not None and FLOOR < s.margin:
            states.append(s)
    if not states:
        states.append(start if start is not None else branch.start(theta_w, 0.0))
    ended = not _fill(branch, theta_w, states, max_step, used0 + max_solves)
    window = [s for s in states if s.margin <= WINDOW]
    path = [(s.mu_w, s.margin, s.ratio) for s in states]
    if len(window) < 3:
        last = max(states, key=lambda s: s.mu_w)
        out = Located("mu_w", last.mu_w, last, None, branch.solves - used0, path, stalled=False)
        out.criterion, out.error, out.fit_error, out.grid_error = BRANCH_END, None, None, None
        out.coarse_value, out.window, out.states = last.mu_w, window, states
        return out
    value, fit_error, criterion = fit_root([(s.margin, s.mu_w) for s in window])
    coarse, grid_error = value, None
    if richer is not None:
        fine = []
        for s in window:
            try:
                fine.append(richer.solve(theta_w, s.mu_w, richer.adopt(s)))
            except FAILURES:
                continue
        fine = [f for f in fine if FLOOR < f.margin <= WINDOW]
        if len(fine) >= 3:
            value, fit_fine, criterion = fit_root([(f.margin, f.mu_w) for f in fine])
            grid_error, fit_error = abs(value - coarse), max(fit_error, fit_fine)
    lowest = min(window, key=lambda s: s.margin)
    out = Located("mu_w", value, lowest, None, branch.solves - used0 + (richer.solves - r0 if richer else 0),
                  path, stalled=True)
    out.criterion, out.fit_error, out.grid_error, out.coarse_value = criterion, fit_error, grid_error, coarse
    out.error = fit_error + (grid_error or 0.0)
    out.window, out.states = sorted(window, key=lambda s: -s.margin), states
    out.ended = ended
    return out


#: A located limit whose estimated error exceeds this fraction of its value is not a
#: limit to report or draw, nor is one at or above the law's wall-friction bound (which
#: no section reaches): charts keep it as ``unresolved_mu_w_limit`` with the reason.
MAX_RELATIVE_ERROR = 0.05


def unresolved(material, limit):
    """Why a located limit is not one (a short reason), or None when it is."""
    from ..radial import wall_friction_bound

    bound = wall_friction_bound(material)
    if limit.value >= bound:
        return f"above the law's wall-friction bound {bound:.4g}"
    error = getattr(limit, "error", None)
    if error is not None and error > MAX_RELATIVE_ERROR * abs(limit.value):
        return f"estimated error {error:.2g} above {MAX_RELATIVE_ERROR:g} of the value"
    return None


#: A state "deforms everywhere" when its margin is at least this: the discrete branch
#: whose wall sits at ``A_rr = 0`` (wall velocity zero, margins of 1e-8 to 1e-5 either
#: side of the limit) is not, while a resolved state 1 % below a limit has a margin of
#: ~0.02 (the margin falls linearly, ``dm/dmu_w`` ~ -3 to -5).
DEFORMING = 1e-3
#: ... and when ``min L / mean L`` is at least this: where a fixed grid cannot resolve the
#: velocity layer it converges to states with a region all but rigid (1e-12 to 1e-10,
#: seen even above the law's wall-friction bound, where no mass flow exists), while
#: resolved states 1 % below a limit have 1e-4 to 0.2 in narrow sections (p = 2 and
#: p = 4 squares at 30 deg).  Not in all: ``min L / mean L`` falls like ``exp(-c / m)``
#: and resolved states fall below this before 0.99 mu_w* in the p = 20 square at 30 deg
#: (1.5e-6 at 0.987 mu_w* on (32, 33)) and in the wide cone (the radial solver at 40 deg: 1.5e-15 at 0.99 of its limit), so there the
#: bracket's 0.99 half cannot hold by this test, on any grid.
MIN_RATIO = 1e-6


def deforms(state):
    """True when ``state`` is a mass-flow solution deforming everywhere (:data:`DEFORMING`,
    :data:`MIN_RATIO`)."""
    return state.margin >= DEFORMING and state.ratio >= MIN_RATIO


#: With richer grids to go on, :func:`approach` moves to the next one when its step in
#: ``mu_w`` falls below this (Newton fails at every step: the discrete branch ends) ...
REFINE_STEP = 1e-4
#: ... or when a converged margin falls below this fraction of the secant trend: the grid
#: no longer resolves the margin's linear fall (the coarse grid's margin drops well below
#: the richer grids' at the same mu_w near its branch end).
TREND = 0.9


def polar_refinements(section, material, grid, n_thetas=(24, 32, 40, 48), max_memory_gb=None):
    """Branches on grids of more polar nodes than ``grid`` (same azimuth nodes), for
    :func:`approach`.

    The velocity layer sits at the wall in the polar direction (min L at the wall
    nodes of the corner on the p = 20 square, next to the wall in the wide cone), so
    it is ``n_theta`` that carries the approach closer (p = 20 square, von Mises,
    30 deg: (24, 33) stops at 0.984 mu_w*, (32, 33) at 0.987;
    ``bench/results/mass_flow_bracket.md``).
    """
    from .branch import SpectralBranch

    return [SpectralBranch(section, material, n, grid[1], max_memory_gb=max_memory_gb)
            for n in n_thetas if n > grid[0]]


def _adopt(branch, theta_w, states, max_iterations, tries=4):
    """The last two of ``states`` (another grid's, by ``mu_w``) that converge when
    interpolated onto ``branch`` and re-solved at their ``mu_w``, latest first
    (at most ``tries`` tried: the last state, at the coarse grid's branch end, can be
    too poor a guess for the richer grid)."""
    out = []
    for s in sorted(states, key=lambda s: -s.mu_w)[:tries]:
        try:
            got = branch.solve(theta_w, s.mu_w, branch.adopt(s), max_iterations=max_iterations)
        except FAILURES:
            continue
        if deforms(got):
            out.insert(0, got)
            if len(out) == 2:
                break
    return out


def approach(branch, limit, factor, max_solves=40, min_step=1e-5, max_iterations=30, richer=(),
             refine_step=REFINE_STEP, trail=None, until=None):
    """Continue from ``limit``'s states toward ``factor * limit.value``; the bracket's solves.

    Steps in ``mu_w`` from the last two accepted states below the target, each from the
    secant prediction of the unknowns, halved after a failure.  A converged solve is
    accepted only if it deforms everywhere (:func:`deforms`) and stays on the trend: a
    margin of at least a quarter of the one the secant of the last two states predicts
    (a long step can land on the discrete branch whose wall sits at ``A_rr = 0``; that
    is no mass-flow solution).

    Grid refinement.  With ``richer`` (branches on richer grids, in order, e.g.
    :func:`polar_refinements`) the walk moves to the next grid when its step falls
    below ``refine_step`` or a converged margin falls below :data:`TREND` of the
    trend's (that state is not accepted): the last accepted states are interpolated
    onto the next grid and re-solved at their ``mu_w`` (latest first, until two
    converge).  The last grid walks on as without refinement (to ``min_step``, the
    quarter-trend rule).  Without ``richer`` the walk is the same as before.

    Args:
        max_solves: solves on all the grids together.
        trail: optional list; every accepted state (of every grid) is appended.
        until: optional test of the accepted states (a list, oldest first): the walk
            stops when it is true (e.g. :func:`fold_ahead` has located a fold).

    Returns:
        ``(state at the target or None, last accepted state)``.
    """
    target = factor * limit.value
    states = sorted((s for s in limit.states if s.mu_w < target), key=lambda s: s.mu_w)[-2:]
    branches = [branch, *richer]
    level, current = 0, branch
    step, used0 = 0.25 * (target - states[-1].mu_w), sum(b.solves for b in branches)
    while sum(b.solves for b in branches) - used0 < max_solves:
        final = level == len(branches) - 1
        if step <= (min_step if final else refine_step):
            if final:
                break
            level, current = level + 1, branches[level + 1]
            adopted = _adopt(current, limit.theta_w, states, max_iterations)
            if not adopted:
                break
            states = adopted
            if trail is not None:
                trail.extend(adopted)
            step = max(2.0 * refine_step, 0.25 * (target - states[-1].mu_w))
            continue
        a, b = (states[-2] if len(states) > 1 else None), states[-1]
        mu = min(target, b.mu_w + step)
        predicted, guess = 0.0, b.u  # one state only: no trend yet
        if a is not None:
            predicted = b.margin + (b.margin - a.margin) / (b.mu_w - a.mu_w) * (mu - b.mu_w)
            guess = current.predict(a, b, (mu - b.mu_w) / (b.mu_w - a.mu_w))
        try:
            s = current.solve(limit.theta_w, mu, guess, max_iterations=max_iterations)
        except FAILURES:
            s = None
        if s is None or not (deforms(s) and s.margin >= 0.25 * predicted):
            step *= 0.5
            continue
        if not final and s.margin < TREND * predicted:
            step = 0.0  # off the trend: this grid no longer resolves the fall; refine
            continue
        states.append(s)
        if trail is not None:
            trail.append(s)
        if mu == target:
            return s, s
        if until is not None and until(states):
            break
        step = min(1.5 * step, target - mu)
    return None, states[-1]


#: :func:`fold_ahead` locates a fold when its last two vertex estimates agree to this
#: fraction of the value.
FOLD_TOL = 2e-3


def fold_ahead(states):
    """``(mu_w of the fold, its change over the last state)`` when the continued branch
    ``states`` (converged, any order) turns back just ahead of its last state, else None.

    Near a fold the margin goes like ``m_f + c sqrt(mu_f - mu_w)``, so ``mu_w(m)`` is a
    parabola with its vertex at the fold.  The vertex of the quadratic ``mu_w(m)``
    through each run of three consecutive states (by ``mu_w``) is one estimate; they
    converge as the states crowd toward the fold (a continuation whose steps keep
    halving there).  Located when the last two estimates agree to :data:`FOLD_TOL` of
    the value, each a maximum ahead of its own states by at most their span; the
    change between them is the returned error.  A branch that ends for any other
    reason (a Newton basin shrinking on a straight branch) has no such vertex.
    """
    pts = sorted((s.mu_w, s.margin) for s in states)[-4:]  # the last two triples decide
    if len(pts) < 4:
        return None
    vertices = [_vertex_ahead(pts[k:k + 3]) for k in (0, 1)]
    if None in vertices:
        return None
    change = abs(vertices[1] - vertices[0])
    return (vertices[1], change) if change <= FOLD_TOL * vertices[1] else None


def _vertex_ahead(triple):
    """The maximum of the quadratic ``mu_w(m)`` through three ``(mu_w, margin)`` points
    (margins falling), if it lies ahead of them by at most their span, else None."""
    (mu0, m0), (mu1, m1), (mu2, m2) = triple
    if not m0 > m1 > m2:
        return None
    coefficients = np.polyfit([m0, m1, m2], [mu0, mu1, mu2], 2)
    a, b = coefficients[:2]
    if a >= 0:
        return None
    m_v = -b / (2 * a)
    mu_v = float(np.polyval(coefficients, m_v))
    return mu_v if 0 < m_v <= m2 and mu2 <= mu_v <= mu2 + (mu2 - mu0) else None


def direct_solves(branch, limit, factor, max_iterations=30, states=None):
    """The states that direct solves at ``factor * limit.value`` converge to, each started
    from one of the window's last states or from the secant prediction through the last
    two (the bracket's other half: beyond the limit none may deform everywhere).

    ``states``: start from these instead (on ``branch``'s grid, e.g. the last accepted
    states of a refined :func:`approach`)."""
    target = factor * limit.value
    states = sorted(limit.window if states is None else states, key=lambda s: s.mu_w)
    found = []
    for a, b in zip(states[-3:], states[-2:]):
        for guess in (branch.predict(a, b, (target - b.mu_w) / (b.mu_w - a.mu_w)), b.u):
            try:
                found.append(branch.solve(limit.theta_w, target, guess, max_iterations=max_iterations))
            except FAILURES:
                continue
    return found
