"""The friction path of the FE driver stops on its Newton-step budget (no dolfinx needed).

A fake set of attempts stands in for the discrete problem: the frictionless wall solves,
every friction step fails after a given number of Newton steps.  The path must then give
up once its steps exceed ``PATH_NEWTON_STEPS`` instead of halving its step forty times.
"""

import numpy as np
import pytest

pytest.importorskip("ufl")
from fem_hopper.fem import continuation  # noqa: E402


class _FailingFriction:
    def __init__(self, steps_per_attempt, solvable_up_to=0.0):
        self.u = type("U", (), {})()
        self.u.x = type("X", (), {})()
        self.u.x.array = np.zeros(3)
        self.path, self.iterations, self.settings = [], 0, {"max_iterations": 50}
        self.steps, self.solvable_up_to = steps_per_attempt, solvable_up_to

    def run(self, mu_w, snes_type, start, **overrides):
        return self.globalised(mu_w, snes_type, start)

    def globalised(self, mu_w, snes_type, start):
        self.iterations += self.steps
        ok = mu_w <= self.solvable_up_to
        self.path.append({"mu_w": mu_w, "converged": ok})
        return ok, (2 if ok else -5)


@pytest.mark.parametrize("steps", [20, 70])
def test_friction_path_stops_on_its_newton_budget(steps):
    attempts = _FailingFriction(steps, solvable_up_to=0.05)
    ok, reason = continuation.solve_with_continuation(attempts, 0.3, "newtonls", True, np.zeros(3))
    assert not ok and reason == -5
    # it stops at the first failure past the budget
    assert continuation.PATH_NEWTON_STEPS < attempts.iterations <= continuation.PATH_NEWTON_STEPS + steps
    assert len(attempts.path) <= 41


def test_friction_path_arrives_when_each_step_solves():
    attempts = _FailingFriction(5, solvable_up_to=1.0)
    ok, _ = continuation.solve_with_continuation(attempts, 0.3, "newtonls", True, np.zeros(3),
                                                 guess_is_close=False)
    assert ok and attempts.path[-1]["mu_w"] == pytest.approx(0.3)
