"""The radial guess's direct closure (one Newton solve from the axis state, the speed-up
of ``fem_hopper.radial.collocation._direct_closure``) is the tracked closure's root
wherever it is taken, and hands over to tracking where the branch folds."""

import math

import numpy as np
import pytest

from fem_hopper.materials import make_material
from fem_hopper.radial import collocation as col
from fem_hopper.radial.closure import track_closure
from fem_hopper.radial.relations import passive_ratio


def _both(law, delta, theta_w_deg, mu_w, n=20):
    material = make_material(law, float(delta))
    theta_w = math.radians(theta_w_deg)
    x = col.grid(n).x
    K = passive_ratio(material)
    Trr0 = 1.0 / max(2 * K - 3 + 2 * mu_w * K / theta_w, 0.5)
    Ttt = K * Trr0 * np.ones_like(x)
    Trt = -mu_w * x * Ttt
    direct = col._direct_closure(material, Trt, Ttt, Trr0)
    tracked = track_closure(material, (0 * x, Ttt, Trr0 + 0 * x, Ttt), Trt, Ttt, first_step=0.25,
                            min_step=1e-4, predict=True, loose=True)
    return direct, tracked


@pytest.mark.parametrize("law, delta, theta_w, mu_w", [
    ("vm", 30, 30, 0.3), ("mn", 30, 30, 0.3), ("mn", 60, 45, 0.3), ("vm", 30, 60, 0.1),
    ("mn", 70, 10, 0.3)])
def test_direct_closure_is_the_tracked_root(law, delta, theta_w, mu_w):
    direct, (Trr, Tpp, reached) = _both(law, delta, theta_w, mu_w)
    assert direct is not None and np.all(reached == 1.0)
    # the guess's closure stops at 1e-8 (Newton takes the rest); another root of the
    # relations lies a finite distance away, so agreement to 1e-6 identifies the branch
    assert np.max(np.abs(direct[0] - Trr)) <= 1e-6 * np.max(np.abs(Trr))
    assert np.max(np.abs(direct[1] - Tpp)) <= 1e-6 * np.max(np.abs(Tpp))


@pytest.mark.parametrize("law, delta, theta_w, mu_w", [("vm", 10, 30, 0.3), ("mn", 30, 30, 0.6)])
def test_direct_closure_hands_over_at_a_fold(law, delta, theta_w, mu_w):
    direct, (_, _, reached) = _both(law, delta, theta_w, mu_w)
    assert reached.min() < 1.0  # the tracked branch folds before the wall's shear ratio
    assert direct is None


def test_solution_does_not_depend_on_the_guess_path(monkeypatch):
    """The default solve (direct closure) equals the solve from the tracked guess."""
    material, theta_w = make_material("mn", 30.0), math.radians(30.0)
    fast = col.solve_radial(material, theta_w, 0.3)
    monkeypatch.setattr(col, "_direct_closure", lambda *a: None)
    tracked = col.solve_radial(material, theta_w, 0.3)
    t = np.linspace(0.0, theta_w, 7)
    for name in ("T_rr", "T_rt", "T_tt", "T_pp"):
        a, b = fast.series(name, t), tracked.series(name, t)
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))
