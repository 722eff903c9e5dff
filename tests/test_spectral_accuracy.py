"""The spectral solver's error estimate (``info["accuracy"]``) and its adaptive grid.

Honesty: the estimate divided by the true error lies in [1/3, 3] for P, v and the peak
wall stress, on the cone against the exact radial solution and on the paper's p = 20
square against a converged solution.  The square's finest level (20, 33) needs the
(32, 57) reference (tens of seconds per law) and is marked slow; the full table is in
``bench/bench_spectral.py`` (``bench/results/spectral.md``).
"""

import math

import pytest

from fem_hopper.geometry.shapes import Cone, PNorm
from fem_hopper.materials import make_material
from fem_hopper.radial import solve_radial
from fem_hopper.spectral import solve_spectral
from fem_hopper.spectral.accuracy import ESTIMATOR, relative_differences
from fem_hopper.spectral.discretization import Discretization, PeriodReduction

LAWS = ("vm", "mn")
THETA_W, MU_W = 30.0, 0.3
KEYS = ("P", "v", "wall_max")


def _effectivities(sol, ref, shape=None):
    true = relative_differences(sol, ref, wall_points=512, shape=shape)
    est = [sol.info["accuracy"][k] for k in KEYS]
    return [e / t for e, t in zip(est, true)], true


@pytest.mark.parametrize("law", LAWS)
def test_estimate_is_honest_on_the_cone(law):
    mat = make_material(law, delta_deg=30.0)
    exact = solve_radial(mat, math.radians(THETA_W), MU_W)
    for n in (6, 8, 10):
        sol = solve_spectral(Cone(THETA_W), mat, MU_W, n_theta=n)
        acc = sol.info["accuracy"]
        assert acc["method"] == ESTIMATOR and acc["richer_grid"] == [n + 3, 1]
        eff, true = _effectivities(sol, exact, Cone(THETA_W))
        assert all(1 / 3 <= e <= 3 for e in eff), (n, eff, true)
        assert acc["resolved"] == (max(acc[k] for k in KEYS) <= acc["target"])


# -- the p = 20 square (cached solutions, each level started from the previous one) --------------
_SQUARE = {}


def _square(law, n, m, estimate=False):
    key = (law, n, m, estimate)
    if key not in _SQUARE:
        coarser = [k for k in _SQUARE if k[0] == law and k[1] <= n and k[2] <= m]
        start = _SQUARE[max(coarser, key=lambda k: (k[1], k[2]))] if coarser else None
        _SQUARE[key] = solve_spectral(PNorm(THETA_W, 20), make_material(law, delta_deg=30.0), MU_W,
                                      n_theta=n, n_phi=m, initial=start, estimate=estimate)
    return _SQUARE[key]


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("grid, reference", [
    ((11, 17), (23, 41)),
    ((14, 23), (23, 41)),
    pytest.param((20, 33), (32, 57), marks=pytest.mark.slow),
])
def test_estimate_is_honest_on_the_square(law, grid, reference):
    """(23, 41) is within about 1e-5 of the converged solution in P and 2e-4 at the
    wall (bench), far below the errors at (11, 17) and (14, 23); (20, 33) needs (32, 57)."""
    sol = _square(law, *grid, estimate=True)
    eff, true = _effectivities(sol, _square(law, *reference))
    assert all(1 / 3 <= e <= 3 for e in eff), (grid, eff, true)
    assert not sol.info["accuracy"]["resolved"]  # coarse: far from the default 1e-6
    assert len(sol.info["cycles"]) == 1 and sol.info["cycles"][0]["n_phi"] == grid[1]


def test_adaptive_grid_meets_the_target():
    """vm square, target 1e-4: a few cycles from the start grid, each recorded, and the
    final solution is within the target of the reference."""
    sol = solve_spectral(PNorm(THETA_W, 20), make_material("vm", delta_deg=30.0), MU_W,
                         target_error=1e-4, initial=_square("vm", 11, 17))
    acc, cycles = sol.info["accuracy"], sol.info["cycles"]
    assert acc["resolved"] and max(acc[k] for k in KEYS) <= 1e-4 and "stopped" not in acc
    assert len(cycles) >= 2 and [cycles[-1]["n_theta"], cycles[-1]["n_phi"]] == \
        [sol.info["n_theta"], sol.info["n_phi"]]
    assert all(set(c) >= {"n_theta", "n_phi", "unknowns", "estimate", "seconds"} for c in cycles)
    assert all(a["unknowns"] < b["unknowns"] for a, b in zip(cycles, cycles[1:]))
    true = relative_differences(sol, _square("vm", 23, 41), wall_points=512)
    assert max(true) <= 1e-4, true


def test_adaptive_grid_stops_on_the_budget(capfd):
    sol = solve_spectral(PNorm(THETA_W, 20), make_material("mn", delta_deg=30.0), MU_W,
                         target_error=1e-8, max_unknowns=3000, initial=_square("mn", 11, 17))
    acc = sol.info["accuracy"]
    assert not acc["resolved"] and "max_unknowns = 3000" in acc["stopped"]
    assert "accuracy target 1e-08 not met" in capfd.readouterr().err


def test_given_direction_is_kept():
    """n_theta given: only the azimuth grid adapts; if the error is in the polar
    direction the run says so."""
    mat = make_material("mn", delta_deg=30.0)
    sol = solve_spectral(PNorm(THETA_W, 4), mat, MU_W, n_theta=14, target_error=1e-5)
    assert sol.info["accuracy"]["resolved"] and len(sol.info["cycles"]) >= 2
    assert all(c["n_theta"] == 14 for c in sol.info["cycles"]) and sol.info["n_theta"] == 14
    coarse = solve_spectral(PNorm(THETA_W, 4), mat, MU_W, n_theta=10, target_error=1e-5)
    assert not coarse.info["accuracy"]["resolved"]
    assert "spectral.n_theta" in coarse.info["accuracy"]["stopped"]


@pytest.mark.parametrize("shape, gravity, symmetry", [
    (PNorm(THETA_W, 20), (0.0, 0.0, -1.0), "auto"), (PNorm(THETA_W, 20), (0.0, 0.0, -1.0), "rotation"),
    (Cone(THETA_W), (0.0, 0.0, -1.0), "auto"), (Cone(THETA_W), (-0.1, 0.0, -math.sqrt(0.99)), "auto"),
])
def test_unknown_count_of_the_budget(shape, gravity, symmetry):
    from fem_hopper.spectral.scene import Scene
    from fem_hopper.spectral.solver import _unknowns
    scene = Scene(shape, make_material("mn", delta_deg=30.0), MU_W, gravity, symmetry, 0.0, -1.0,
                   "radial")
    for n, m in ((8, 11), (13, 25)):
        disc = Discretization(n, m, PeriodReduction.for_scene(shape, gravity, symmetry), scene.theta_ref)
        assert _unknowns(scene, n, m) == disc.unknowns
