"""``fem-hopper converge`` solves every grid and mesh once: a reused estimate is the solver's own.

* FE: on one shared mesh, the P1 estimate computed from the P2 level (``enriched``)
  equals the one ``solve_fe`` computes with its own P2 solve;
* spectral: the chained ladder's estimate of a level (from the next level's solve)
  equals the solver's own estimate on that grid, and the reference (the finest level's
  estimate grid) carries its own estimate, flow rate included.
"""

import pytest

from fem_hopper import progress
from fem_hopper.errors import InputError
from fem_hopper.scene import load_scene, scene_from_dict
from fem_hopper.study import plan
from fem_hopper.study.measure import Sampler
from fem_hopper.study.runs import SpectralChain

from test_cli import ROOT

CONE = {"hopper": {"shape": "cone", "theta_w_deg": 30.0},
        "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3},
        "fe": {"mesh_size": 0.2, "target_error": 0.0},
        "output": {"probes": [[0.0, 0.0]]}}
KEYS = ("P", "v", "wall_max", "wall_l2", "flow_rate")


def test_fe_estimate_from_the_next_degree_is_the_solvers_own():
    from fem_hopper.fem.shared_mesh import fixed_mesh
    from fem_hopper.fem.solver import solve_scene

    progress.set_quiet(True)
    scene = scene_from_dict(CONE)
    mesh = fixed_mesh(scene, 2)
    p2 = solve_scene(plan.variant(scene, fe={"degree": 2}), mesh_data=mesh)
    p1 = plan.variant(scene, fe={"degree": 1})
    own = solve_scene(p1, mesh_data=mesh).info["accuracy"]
    reused = solve_scene(p1, mesh_data=mesh, enriched=p2).info["accuracy"]
    assert own["companion"] == "solved" and reused["companion"] == "given"
    for k in KEYS:
        # the same P2 discrete problem: the estimate's Newton stops at 1e-7, the full solve later
        assert reused[k] == pytest.approx(own[k], rel=1e-5), k
    with pytest.raises(InputError, match="companion"):
        solve_scene(plan.variant(scene, fe={"degree": 3}), mesh_data=mesh, enriched=p2)


def test_spectral_chain_estimates_are_the_solvers_own():
    from fem_hopper.spectral import solve_scene

    progress.set_quiet(True)
    scene = load_scene(f"{ROOT}/demos/square_mn.toml")
    ladder = plan.spectral_ladder(scene, 2, start=(10, 13))
    assert ladder[1].resolution == [13, 25]  # the richer grid of (10, 13)
    chain = SpectralChain(scene, Sampler(scene.section(), scene.data["output"]["wall_points"]))
    rows = []
    for level in ladder:
        sol = chain.solve_level(level)
        rows.append({"estimate": None})
        chain.keep(rows[-1], sol)
    assert rows[0]["estimate"] is not None and rows[1]["estimate"] is None
    ref, description, ref_estimate = chain.reference()
    assert "(16, 37)" in description
    assert rows[1]["estimate"] is not None and ref_estimate["flow_rate"] is not None
    own = solve_scene(ladder[0].scene(scene)).info["accuracy"]  # the solver, estimate on
    assert own["richer_grid"] == [13, 25]
    for k in ("P", "v", "wall_max", "flow_rate"):
        assert rows[0]["estimate"][k] == pytest.approx(own[k], rel=1e-6), k
    for k in ("P", "v"):  # one richer step beyond the finest level: clearly more accurate
        assert ref_estimate[k] < 0.3 * rows[1]["estimate"][k], k


def test_fe_level_from_the_coarser_level_is_the_same_solution():
    """A study starts a P2/P3 level's Newton from the coarser level's solution
    (``solve_fe(initial=...)``): the same discrete solution as from the radial guess."""
    import numpy as np

    from fem_hopper.fem.shared_mesh import fixed_mesh
    from fem_hopper.fem.solver import solve_scene

    progress.set_quiet(True)
    scene = scene_from_dict(CONE)
    coarse = solve_scene(plan.variant(scene, fe={"degree": 2}), mesh_data=fixed_mesh(scene, 2))
    fine_scene = plan.variant(scene, fe={"degree": 2, "mesh_size": 0.14})
    mesh = fixed_mesh(fine_scene, 2)
    own = solve_scene(fine_scene, mesh_data=mesh)
    started = solve_scene(fine_scene, mesh_data=mesh, initial=coarse)
    X, Y = np.array([0.0, 0.2, 0.3, 0.1]), np.array([0.0, 0.1, -0.2, 0.4])
    a, b = own.evaluate(X, Y), started.evaluate(X, Y)
    for name in ("T", "v"):
        assert np.max(np.abs(a[name] - b[name])) <= 1e-7 * np.max(np.abs(a[name])), name
    assert started.info["flow_rate"] == pytest.approx(own.info["flow_rate"], rel=1e-9)
    assert started.info["accuracy"]["P"] == pytest.approx(own.info["accuracy"]["P"], rel=1e-5)
