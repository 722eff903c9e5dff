"""The friction path of the FE driver stops on its Newton-step budget (no dolfinx needed).

A fake set of attempts stands in for the discrete problem: the frictionless wall solves,
every friction step fails after a given number of Newton steps.  The path must then give
up once its steps exceed ``PATH_NEWTON_STEPS`` instead of halving its step forty times;
it never retries a failed target from the same state; and where the plastic multiplier
of its converged states collapses (as on the default L-shape, continuation.py) it stops
at the next failure and says so.
"""

import numpy as np
import pytest

pytest.importorskip("ufl")
from fem_hopper.fem import continuation  # noqa: E402


class _FailingFriction:
    """``ratio(mu_w)``: the ``min L / mean L`` of the state converged at ``mu_w`` (None:
    not measured, as without a material)."""

    def __init__(self, steps_per_attempt, solvable_up_to=0.0, ratio=lambda mu_w: None):
        self.u = type("U", (), {})()
        self.u.x = type("X", (), {})()
        self.u.x.array = np.zeros(3)
        self.path, self.iterations, self.settings = [], 0, {"max_iterations": 50}
        self.steps, self.solvable_up_to, self.ratio = steps_per_attempt, solvable_up_to, ratio
        self.reached, self.stalled = [], None

    def run(self, mu_w, snes_type, start, **overrides):
        return self.globalised(mu_w, snes_type, start)

    def globalised(self, mu_w, snes_type, start):
        self.iterations += self.steps
        ok = mu_w <= self.solvable_up_to
        # the state an attempt starts from: the last converged one
        self.path.append({"mu_w": mu_w, "converged": ok,
                          "from": self.reached[-1][0] if self.reached else None})
        return ok, (2 if ok else -5)

    def reach(self, mu_w):
        self.reached.append((mu_w, self.ratio(mu_w)))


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


def test_friction_path_never_retries_a_failed_target_from_the_same_state():
    attempts = _FailingFriction(20, solvable_up_to=0.26)
    continuation.solve_with_continuation(attempts, 0.3, "newtonls", True, np.zeros(3),
                                         guess_is_close=False)
    failed = [(p["from"], p["mu_w"]) for p in attempts.path if not p["converged"]]
    assert len(failed) > 2 and len(set(failed)) == len(failed)


def test_friction_path_stops_where_the_plastic_multiplier_collapses():
    """Converged states down to a hundredth of the frictionless multiplier, then failures
    (the L-shape's branch end): the path stops at the first of them, and the message names
    mu_w, where the path got to and the collapse."""
    attempts = _FailingFriction(20, solvable_up_to=0.26, ratio=lambda mu_w: 0.4 * np.exp(-30 * mu_w))
    ok, _ = continuation.solve_with_continuation(attempts, 0.3, "newtonls", True, np.zeros(3),
                                                 guess_is_close=False)
    assert not ok
    # the globalised attempt, mu_w = 0, 0.15 (converged: ratio 1 % of 0.4), 0.3 (failed): stop
    assert [p["mu_w"] for p in attempts.path] == pytest.approx([0.3, 0.0, 0.15, 0.3])
    clause, collapsed = continuation.stall_message(attempts, 0.3)
    assert collapsed
    for words in ("converged up to mu_w = 0.15", "not at 0.3", "plastic multiplier collapsing",
                  "material.mu_w = 0.3", "try a smaller mu_w"):
        assert words in clause


def test_friction_path_without_collapse_is_a_plain_convergence_failure():
    attempts = _FailingFriction(20, solvable_up_to=0.26, ratio=lambda mu_w: 0.4)
    ok, _ = continuation.solve_with_continuation(attempts, 0.3, "newtonls", True, np.zeros(3))
    assert not ok and attempts.iterations > continuation.PATH_NEWTON_STEPS  # on its budget
    clause, collapsed = continuation.stall_message(attempts, 0.3)
    assert not collapsed and "converged up to mu_w = 0.2" in clause and "collapsing" not in clause
    assert "min L / mean L 0.4 at mu_w = 0, 0.4 at 0.2" in clause  # the trend, for the user
