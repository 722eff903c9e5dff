"""Newton solves from saved states: the direct attempt, Gauss-Newton globalisation, and a
path in the wall friction (used by the driver and by the error estimate's P(k+1) solve).

Direct exact Newton first (capped at a few steps when continuation is on: from a good
guess it needs 2-4); then Gauss-Newton steps with a line search on the functional
``J`` (descent directions even where the exact Hessian is indefinite) followed by exact
Newton; then a path in ``mu_w`` from the frictionless wall, halving the step on failure.
"""

import numpy as np

__all__ = ["Attempts", "solve_with_continuation", "PATH_NEWTON_STEPS"]

_DIRECT_STEPS = 8
#: Newton steps (all attempts together) after which the friction path gives up: a path
#: that has not arrived by then is not converging (the default L-shape run is such a
#: path), and a bounded failure with its reason beats a run that seems to hang
PATH_NEWTON_STEPS = 300


class Attempts:
    """Runs Newton solves from saved states and records the path."""

    def __init__(self, problem, mu_constant, u, settings):
        self.problem, self.mu, self.u, self.settings = problem, mu_constant, u, settings
        self.path, self.iterations, self.history = [], 0, []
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

    def globalised(self, mu_w, snes_type, start):
        """Gauss-Newton descent on ``J`` to a loose tolerance, then exact Newton."""
        ok, reason = self.run(mu_w, "newtonls", start, hessian="gauss-newton", rtol=1e-4,
                              max_iterations=max(60, self.settings["max_iterations"]))
        if not ok and reason != -5:  # keep going from an unfinished descent, not from garbage
            return ok, reason
        if not np.all(np.isfinite(self.u.x.array)):
            return False, reason
        return self.run(mu_w, snes_type, self.u.x.array.copy())


def solve_with_continuation(attempts, mu_w, snes_type, continuation, guess, guess_is_close=True):
    """Direct exact Newton; then Gauss-Newton globalisation; then a friction path.

    With continuation enabled the direct attempt is capped at ``_DIRECT_STEPS`` steps:
    from a good guess exact Newton needs 2-4, and beyond that the globalised path is
    cheaper than a struggling line search.
    """
    cap = {"max_iterations": min(_DIRECT_STEPS, attempts.settings["max_iterations"])} if continuation else {}
    if guess_is_close or not continuation:
        ok, reason = attempts.run(mu_w, snes_type, guess, **cap)
        if ok or not continuation:
            return ok, reason
    ok, reason = attempts.globalised(mu_w, snes_type, guess)
    if ok:
        return ok, reason
    # friction continuation from the frictionless wall
    ok, reason = attempts.globalised(0.0, snes_type, guess)
    if not ok:
        return ok, reason
    state, done, step = attempts.u.x.array.copy(), 0.0, mu_w
    while done < mu_w:
        target = min(mu_w, done + step)
        ok, reason = attempts.globalised(target, snes_type, state)
        if ok:
            state, done = attempts.u.x.array.copy(), target
            step *= 1.5
        else:
            step *= 0.5
            if (step < 1e-3 * max(mu_w, 1e-300) or len(attempts.path) > 40
                    or attempts.iterations > PATH_NEWTON_STEPS):
                attempts.u.x.array[:] = state
                return False, reason
    return True, reason
