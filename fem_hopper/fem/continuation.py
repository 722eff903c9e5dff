"""Newton solves from saved states: the direct attempt, Gauss-Newton globalisation, and a
path in the wall friction (used by the driver and by the error estimate's P(k+1) solve).

Direct exact Newton first (capped at a few steps when continuation is on: from a good
guess it needs 2-4); then Gauss-Newton steps with a line search on the functional
``J`` (descent directions even where the exact Hessian is indefinite) followed by exact
Newton; then a path in ``mu_w`` from the frictionless wall, halving the step on failure.

Where the path stalls.  Along the path the plastic multiplier of every converged state is
recorded (``min L / mean L`` at the nodes, :attr:`Attempts.reached`).  On the default
L-shape (``meshes/l_shape.dxf``, MN, delta 30, ``mu_w = 0.3``, P3, h = 0.06) it collapses
in the arm far from the axis as ``mu_w`` grows, the Newton steps per path step grow, and
no step past a friction below the target converges (the descent slides to ``L < 0``):
the fully plastic branch appears to end there (a dead zone), and under refinement it
ends earlier (as ``tests/test_fe_outline.py`` found of the far arm's multiplier), so
the section's own wall-friction limit lies below the target and is not resolved by
these meshes.  (A diagnosis of session 10, with plain L2 wall terms: ratios 0.43 at
``mu_w = 0`` down to 0.0013 at 0.225, no convergence past 0.275; neither ``newtontr``,
``corner_size = 0.01`` nor P2 at h = 0.03 or 0.02 cured it.  The refusal message prints
the ratios at ``mu_w = 0`` and at the last converged step of the run at hand.)  A path
that stalls after such a collapse (below :data:`L_COLLAPSE` times its frictionless value)
stops at its next failure and is reported as that (:func:`stall_message`), not as a
Newton failure that another SNES type or a finer mesh would cure.  That the collapse is
the section's own and not its corners' or a mesh's: with every corner of the L-shape
rounded (``hopper.corner_radius = 10`` mm) ``min L / mean L`` at ``mu_w = 0.05, 0.1,
0.12`` is 0.20, 0.059, 0.027 on 628 cells, 0.17, 0.042, 0.014 on 1374 and 0.18, 0.038,
0.0097 on 3320 (P2), and every run at 0.14 and 0.16 is refused, five by this rule and
one by its estimate's diverging P3 solve (``bench/bench_lshape_dead_zone.py``).
"""

import numpy as np

__all__ = ["Attempts", "solve_with_continuation", "stall_message", "PATH_NEWTON_STEPS",
           "L_COLLAPSE"]

_DIRECT_STEPS = 8
#: Newton steps (all attempts together) after which the friction path gives up: a path
#: that has not arrived by then is not converging (the default L-shape run is such a
#: path), and a bounded failure with its reason beats a run that seems to hang
PATH_NEWTON_STEPS = 300
#: a stalled path whose last state's ``min L / mean L`` is below this fraction of the
#: frictionless wall's has met the end of the fully plastic branch (module docstring: on
#: the L-shape, plain L2 wall terms, 0.01 and below from mu_w = 0.2 on, 0.26 at 0.15)
L_COLLAPSE = 0.1


class Attempts:
    """Runs Newton solves from saved states and records the path."""

    def __init__(self, problem, mu_constant, u, settings, material=None):
        self.problem, self.mu, self.u, self.settings = problem, mu_constant, u, settings
        self.material = material
        self.path, self.iterations, self.history = [], 0, []
        #: ``(mu_w, min L / mean L)`` of the friction path's converged states (the
        #: ratio None without a material); ``stalled``: the target it failed last
        self.reached, self.stalled = [], None
        self.timings = {"compile_seconds": 0.0, "assemble_seconds": 0.0, "solve_seconds": 0.0}

    def run(self, mu_w, snes_type, start, hessian="exact", **overrides):
        self.u.x.array[:] = start
        self.mu.value = mu_w
        problem = self.problem
        settings = dict(self.settings, **overrides)
        problem.setup(snes_type=snes_type, hessian=hessian, objective=hessian != "exact", **settings)
        ok, reason, its, seconds = problem.solve()
        for key in ("compile_seconds", "assemble_seconds"):
            self.timings[key] = problem.timings[key]
        self.timings["solve_seconds"] += seconds
        self.iterations += its
        self.history.append(problem.residual_history)
        self.path.append({"mu_w": float(mu_w), "snes_type": snes_type, "hessian": hessian,
                          "iterations": int(its), "converged": bool(ok), "reason": int(reason)})
        problem.destroy_snes()
        finite = bool(np.all(np.isfinite(self.u.x.array)))
        return ok and finite, reason

    def reach(self, mu_w):
        """Record the current state as the path's converged state at ``mu_w``."""
        ratio = None
        if self.material is not None:
            from .checks import plastic_range

            _, L_min, L_mean = plastic_range(self.material, self.u)
            ratio = L_min / L_mean if L_mean > 0 else None
        self.reached.append((float(mu_w), ratio))

    def globalised(self, mu_w, snes_type, start):
        """Gauss-Newton descent on ``J`` to a loose tolerance, then exact Newton."""
        ok, reason = self.run(mu_w, "newtonls", start, hessian="gauss-newton", rtol=1e-4,
                              max_iterations=max(60, self.settings["max_iterations"]))
        if not ok and reason != -5:  # keep going from an unfinished descent, not from garbage
            return ok, reason
        if not np.all(np.isfinite(self.u.x.array)):
            return False, reason
        history = self.history[-1]
        if not ok and len(history) > 1 and history[-1] > history[0]:
            # an unfinished descent that ends farther from a stationary point than it began
            # has left the basin (the L-shape's friction path past 0.275: 8e-4 -> 1.5e-1,
            # towards L < 0); exact Newton from there never converged (30 steps wasted)
            return False, reason
        return self.run(mu_w, snes_type, self.u.x.array.copy())


#: ``continuation`` value: direct and globalised attempts at the target only.
LOCAL = "local"


def solve_with_continuation(attempts, mu_w, snes_type, continuation, guess, guess_is_close=True):
    """Direct exact Newton; then Gauss-Newton globalisation; then a friction path.

    With continuation enabled the direct attempt is capped at ``_DIRECT_STEPS`` steps:
    from a good guess exact Newton needs 2-4, and beyond that the globalised path is
    cheaper than a struggling line search.  ``continuation = LOCAL`` stops after the
    globalised attempt at ``mu_w`` (no friction path from the frictionless wall): for
    callers that walk in ``mu_w`` themselves and halve their step on a failure (the FE
    mass-flow branch, :mod:`fem_hopper.massflow.fe_branch`).
    """
    cap = {"max_iterations": min(_DIRECT_STEPS, attempts.settings["max_iterations"])} if continuation else {}
    if guess_is_close or not continuation:
        ok, reason = attempts.run(mu_w, snes_type, guess, **cap)
        if ok or not continuation:
            return ok, reason
    ok, reason = attempts.globalised(mu_w, snes_type, guess)
    if ok or continuation == LOCAL:
        return ok, reason
    # friction continuation from the frictionless wall
    ok, reason = attempts.globalised(0.0, snes_type, guess)
    if not ok:
        return ok, reason
    attempts.reach(0.0)
    # half way first: the globalised solve at mu_w has just failed from the guess
    state, done, step = attempts.u.x.array.copy(), 0.0, 0.5 * mu_w
    while done < mu_w:
        target = min(mu_w, done + step)
        ok, reason = attempts.globalised(target, snes_type, state)
        if ok:
            state, done = attempts.u.x.array.copy(), target
            attempts.reach(target)
            step *= 1.5
        else:
            attempts.stalled = target
            # below the failed target: a step grown past it would retry it from the same
            # state, the same failure (the L-shape's path tried 0.3 twice from 0.2625)
            step = 0.5 * min(step, target - done)
            # past a collapse of the multiplier smaller steps creep towards the end of
            # the fully plastic branch and never past it (module docstring)
            if (step < 1e-3 * max(mu_w, 1e-300) or len(attempts.path) > 40
                    or attempts.iterations > PATH_NEWTON_STEPS or _collapsed(attempts.reached)):
                attempts.u.x.array[:] = state
                return False, reason
    return True, reason


def _collapsed(reached):
    """Whether the last converged state's ``min L / mean L`` (``reached``: the path's
    ``(mu_w, ratio)``) is below :data:`L_COLLAPSE` times the frictionless wall's."""
    if len(reached) < 2 or reached[0][1] is None or reached[-1][1] is None:
        return False
    return reached[-1][1] < L_COLLAPSE * reached[0][1]


def stall_message(attempts, mu_w):
    """``(clause, collapsed)``: where the friction path stopped ('' if it never started),
    and whether its plastic multiplier had collapsed there (module docstring)."""
    if not attempts.reached or attempts.stalled is None:
        return "", False
    (_, frictionless), (done, ratio) = attempts.reached[0], attempts.reached[-1]
    text = (f"; the friction path from mu_w = 0 converged up to mu_w = {done:.4g}, not at "
            f"{attempts.stalled:.4g}")
    # the multiplier's trend, collapsed or not: a fall toward a dead zone (the P2
    # L-shape's far arm, short of the collapse rule) is the user's clue that mu_w, not the
    # solver, is the matter
    trend = ("" if frictionless is None or ratio is None else
             f"(min L / mean L {frictionless:.2g} at mu_w = 0, {ratio:.2g} at {done:.4g})")
    if not _collapsed(attempts.reached):
        return text + (f" {trend}" if trend else ""), False
    return (text + f", its plastic multiplier collapsing {trend}: a region of the section "
            f"stops deforming (a dead zone) below mu_w = {attempts.stalled:.4g}, so "
            f"material.mu_w = {mu_w:g} is probably beyond this section's wall-friction "
            "limit; try a smaller mu_w"), True
