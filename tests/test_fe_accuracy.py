"""Every FE result knows its own accuracy: a discrete problem fixed by the scene and the
mesh, the hierarchical error estimate against the exact radial solution, and the
adaptive loop on shapes with corners (``fem_hopper/fem/estimate.py``, ``adapt.py``).
"""

import logging
import math
import os

import numpy as np
import pytest

pytest.importorskip("dolfinx")

from fem_hopper.fem import estimate, forms, solve_fe  # noqa: E402
from fem_hopper.geometry.shapes import Cone, PNorm  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import solve_radial  # noqa: E402

logging.getLogger("ffcx").setLevel(logging.WARNING)
logging.getLogger("UFL").setLevel(logging.WARNING)

THETA_W, MU_W, DELTA = 30.0, 0.3, 30.0
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROBES = np.array([[0.0, 0.0], [0.2, 0.1], [-0.3, 0.2], [0.1, -0.4], [0.45, 0.0]])


def _fields(sol, pts=PROBES):
    f = sol.evaluate(pts[:, 0], pts[:, 1])
    return np.trace(f["T"], axis1=-2, axis2=-1) / 3, f["v"]


@pytest.mark.parametrize("shape", [Cone(THETA_W), PNorm(THETA_W, 8)], ids=["cone", "pnorm8"])
def test_result_does_not_depend_on_the_guess_scale(shape):
    """The flux target is canonical (mean v3 = -1 over the mesh), so the guess's velocity
    scale (0.25x, 1x, 4x) changes the Newton path, not the answer (to 1e-9)."""
    mat = make_material("mn", DELTA)
    out = [_fields(solve_fe(shape, mat, MU_W, degree=2, mesh_size=0.2, symmetry="auto",
                            estimate=False, guess_scale=s)) for s in (1.0, 0.25, 4.0)]
    for P, v in out[1:]:
        assert np.max(np.abs(P - out[0][0])) <= 1e-9 * np.max(np.abs(out[0][0]))
        assert np.max(np.abs(v - out[0][1])) <= 1e-9


@pytest.mark.parametrize("shape", [Cone(THETA_W), PNorm(THETA_W, 8)], ids=["cone", "pnorm8"])
def test_chord_steps_reach_the_exact_newton_answer(shape, monkeypatch):
    """Newton steps that reuse the last factorised Hessian (fem/problem.py: chord steps)
    save factorisations and converge to the state exact Newton reaches (to 1e-9)."""
    from fem_hopper.fem import problem

    mat = make_material("mn", DELTA)

    def run():
        sol = solve_fe(shape, mat, MU_W, degree=2, mesh_size=0.2, symmetry="auto",
                       estimate=False)
        return sol.info["cycles"][-1]["hessians"], _fields(sol)

    chords, (P, v) = run()
    monkeypatch.setattr(problem, "REUSE_AFTER_FRESH", 0.0)
    exact, (P_exact, v_exact) = run()
    assert exact["reused"] == 0 and chords["reused"] >= 2
    assert chords["factorised"] < exact["factorised"]
    assert np.max(np.abs(P - P_exact)) <= 1e-9 * np.max(np.abs(P_exact))
    assert np.max(np.abs(v - v_exact)) <= 1e-9


def test_newton_that_fails_with_chord_steps_is_retried_with_fresh_hessians(monkeypatch):
    """Chord steps forced at every step after the first (thresholds no step can miss) do
    not converge within the cone's capped direct attempt; the solve is then run again with
    a fresh Hessian at every step (fem/problem.py) and reaches exact Newton's answer."""
    from fem_hopper.fem import problem

    mat = make_material("mn", DELTA)

    def run():
        sol = solve_fe(Cone(THETA_W), mat, MU_W, degree=2, mesh_size=0.2, symmetry="auto",
                       estimate=False)
        return sol.info["cycles"][-1]["hessians"], sol.info["continuation"], _fields(sol)

    monkeypatch.setattr(problem, "REUSE_AFTER_FRESH", 0.0)
    _, _, (P_exact, v_exact) = run()
    monkeypatch.setattr(problem, "REUSE_AFTER_FRESH", 1e3)
    monkeypatch.setattr(problem, "REUSE_AFTER_CHORD", 1e3)
    hessians, path, (P, v) = run()
    assert hessians["retried"] == 1 and hessians["reused"] >= 5
    assert path == []  # the direct attempt, not the globalised fallback
    assert np.max(np.abs(P - P_exact)) <= 1e-9 * np.max(np.abs(P_exact))
    assert np.max(np.abs(v - v_exact)) <= 1e-9


def test_friction_is_finite_where_the_wall_does_not_slip():
    """At a stagnant wall point (v = 0) the smoothed slip direction is 0, not NaN: the
    friction residual and its derivative are finite, so Newton can pass through it."""
    import dolfinx
    import ufl

    from fem_hopper import compat
    from fem_hopper.fem.solution import columns_from_fields
    from fem_hopper.geometry.mesh import build_mesh
    from fem_hopper.geometry.outline import outline_from_shape

    mat = make_material("vm", DELTA)
    md = build_mesh(outline_from_shape(Cone(THETA_W)), mesh_size=0.2, order=1)
    V = compat.function_space(md.mesh, compat.lagrange_element(md.mesh, 1, shape=(forms.N_FIELDS,)))
    u = dolfinx.fem.Function(V)
    radial = solve_radial(mat, math.radians(THETA_W), MU_W)

    def stagnant(x):
        f = radial.evaluate(0.0 * x[0], 0.0 * x[1])
        return columns_from_fields(mat, f["T"], 0.0 * f["v"], f["L"])

    u.interpolate(stagnant)
    T, v, _ = forms.split(u)
    x, n = ufl.SpatialCoordinate(md.mesh), ufl.FacetNormal(md.mesh)
    _, fric = forms.wall_residuals(T, v, x, n, MU_W)
    ds = ufl.Measure("ds", domain=md.mesh)
    value = compat.assemble_scalar(compat.form(ufl.inner(fric, fric) * ds), md.mesh.comm)
    w = ufl.TestFunction(V)
    grad = compat.form(ufl.derivative(0.5 * ufl.inner(fric, fric) * ds, u, w))
    vec = compat.assemble_vector(compat.create_vector(grad), grad)
    assert np.isfinite(value) and value > 0  # the stress has shear at the wall; v has no slip
    assert np.all(np.isfinite(vec.getArray()))


def test_slip_regularisation_does_not_change_the_answer(monkeypatch):
    """Square p = 20 (corners where the slip is smallest): dividing the smoothing speed
    eps by 10 changes P and v by < 1e-7 (the law changes by O(eps^2/|v_T|^2))."""
    mat = make_material("mn", DELTA)
    shape = PNorm(THETA_W, 20)
    kwargs = dict(degree=2, mesh_size=0.15, symmetry="auto", estimate=False)
    P0, v0 = _fields(solve_fe(shape, mat, MU_W, **kwargs))
    monkeypatch.setattr(forms, "SLIP_REGULARISATION", forms.SLIP_REGULARISATION / 10)
    P1, v1 = _fields(solve_fe(shape, mat, MU_W, **kwargs))
    assert np.max(np.abs(P1 / P0 - 1)) <= 1e-7
    assert np.max(np.abs(v1 - v0)) <= 1e-7


def test_adaptive_run_meets_its_target_on_the_cone():
    """Cone, P3 from a coarse mesh (h = 0.2: errors 2e-4 to 4e-4), target 1e-4: the loop
    refines until the estimate is met, lists its cycles, and the true error against the
    radial solution is within 2x the target."""
    mat = make_material("vm", DELTA)
    sol = solve_fe(Cone(THETA_W), mat, MU_W, degree=3, mesh_size=0.2, symmetry="auto",
                   target_error=1e-4, wall_target_error=1e-3)
    acc = sol.info["accuracy"]
    assert acc["resolved"] and len(sol.info["cycles"]) >= 2
    assert max(acc["P"], acc["v"]) <= 1e-4
    # the record that says "resolved" is the full estimate's, not a marking-only one
    assert acc["estimate_solve"]["fraction"] == estimate.CHORD_FRACTION
    exact = solve_radial(mat, math.radians(THETA_W), MU_W)
    eP, ev = sol.errors_against(lambda X, Y: exact.evaluate(X, Y, clamp=True))
    assert max(eP, ev) <= 2e-4
    dofs = [c["dofs"] for c in sol.info["cycles"]]
    assert dofs == sorted(dofs)


def test_degree_four_meets_a_tight_target_on_the_cone():
    """MN cone, P4 (cubic geometry) from h = 0.2, the issue's tight target 1e-6: the loop
    refines until the estimate is met, and the true error against the radial solution is
    within the issue's 2e-6.  Measured: 3 cycles, 8531 -> 32 051 -> 48 511 dofs, estimate
    5.74e-7 against the true 5.74e-7 (the benchmark's run from the default h = 0.06 takes
    2 cycles, 46 831 dofs, 4.3 s of solve: bench/results/accuracy.md)."""
    mat = make_material("mn", DELTA)
    sol = solve_fe(Cone(THETA_W), mat, MU_W, degree=4, mesh_size=0.2, symmetry="auto",
                   target_error=1e-6, wall_target_error=1e-5)
    acc = sol.info["accuracy"]
    assert acc["resolved"] and len(sol.info["cycles"]) >= 2
    assert sol.info["degree"] == 4 and max(acc["P"], acc["v"]) <= 1e-6
    exact = solve_radial(mat, math.radians(THETA_W), MU_W)
    eP, ev = sol.errors_against(lambda X, Y: exact.evaluate(X, Y, clamp=True))
    assert max(eP, ev) <= 2e-6
    assert 1 / 3 <= acc["P"] / eP <= 3


def test_probes_are_held_to_the_target():
    """MN cone, P2 from h = 0.2, target 2e-3: the L2 targets alone stop with P on the
    axis 4e-3 off (2x the target); with probes the loop refines around the ones that
    miss, every probe ends within the target, and each probe's estimate is within the
    issue's effectivity band [1/3, 3] of its true error against the radial solution
    (far below the target the P(k+1) companion's own error is no longer negligible),
    and within [1/2, 2] at the probes within 4x of the target, where it decides."""
    mat = make_material("mn", DELTA)
    exact = solve_radial(mat, math.radians(THETA_W), MU_W)
    e = exact.evaluate(PROBES[:, 0], PROBES[:, 1], clamp=True)
    P_exact = np.trace(e["T"], axis1=-2, axis2=-1) / 3
    run = dict(degree=2, mesh_size=0.2, symmetry="auto", target_error=2e-3, wall_target_error=2e-2)
    plain = solve_fe(Cone(THETA_W), mat, MU_W, **run)
    assert plain.info["accuracy"]["resolved"] and "probes" not in plain.info["accuracy"]
    assert np.max(np.abs(_fields(plain)[0] / P_exact - 1)) > 2e-3
    sol = solve_fe(Cone(THETA_W), mat, MU_W, probes=PROBES, **run)
    acc = sol.info["accuracy"]
    true = np.abs(_fields(sol)[0] / P_exact - 1)
    estimated = np.array([p["P"] for p in acc["probes"]])
    assert acc["resolved"] and acc["probe_max"] <= 2e-3
    assert len(sol.info["cycles"]) > len(plain.info["cycles"])
    assert np.all(true <= 2e-3)
    assert np.all((estimated >= true / 3) & (estimated <= 3 * true))
    near = true >= 2e-3 / 4  # where the estimate decides whether the target is met
    assert near.any() and np.all((estimated[near] >= true[near] / 2) & (estimated[near] <= 2 * true[near]))


def test_budget_stop_is_reported(capfd):
    """A budget too small for the target stops with resolved = false and a warning line."""
    sol = solve_fe(Cone(THETA_W), make_material("vm", DELTA), MU_W, degree=1, mesh_size=0.2,
                   symmetry="auto", target_error=1e-6, max_dofs=2000)
    acc = sol.info["accuracy"]
    assert acc["resolved"] is False and "fe.max_dofs" in acc["stopped"]
    # the loop stopped on a marking-only estimate: it was finished before being reported
    assert acc["estimate_solve"]["fraction"] == estimate.CHORD_FRACTION
    assert "accuracy target 1e-06 not met" in capfd.readouterr().err


def test_memory_stop_is_reported(capfd, monkeypatch):
    """A machine whose memory cannot hold the next mesh: the run stops on that, not on
    fe.max_dofs, with resolved = false, the memory named, and a warning line."""
    from fem_hopper.fem import memory

    # the memory the run can still take (available + what it holds beyond its start) is
    # 1.1 times what the first cycle took: no room to refine by MIN_GROWTH (before the
    # run's budget exists, the first mesh's check sees plenty)
    def available():
        if not budget:
            return 1e12
        held = memory._status_bytes("VmRSS") - budget[0].baseline
        return 1.1 * (memory._status_bytes("VmHWM") - budget[0].baseline) - max(held, 0)

    budget = []
    real = memory.MemoryBudget.__init__

    def remembered(self, comm):
        real(self, comm)
        budget.append(self)

    monkeypatch.setattr(memory.MemoryBudget, "__init__", remembered)
    monkeypatch.setattr(memory, "_available_bytes", available)
    sol = solve_fe(Cone(THETA_W), make_material("vm", DELTA), MU_W, degree=1, mesh_size=0.2,
                   symmetry="auto", target_error=1e-6, max_dofs=400000)
    if not budget[0].enabled:
        pytest.skip("VmHWM cannot be reset here")
    acc = sol.info["accuracy"]
    assert acc["resolved"] is False and "memory this run can still take" in acc["stopped"]
    assert "fe.max_dofs" not in acc["stopped"] and len(sol.info["cycles"]) == 1
    assert sol.info["cycles"][0]["memory_dofs"] < 1.25 * sol.info["cycles"][0]["dofs"]
    assert "accuracy target 1e-06 not met" in capfd.readouterr().err


def test_memory_budget_follows_the_measured_bytes_per_dof(monkeypatch):
    """The dofs allowed: MEMORY_SHARE of the memory left (and what the run holds beyond
    its start), at SAFETY times the bytes per dof measured, grown as dofs^FILL_GROWTH."""
    from mpi4py import MPI

    from fem_hopper.fem import memory

    status = {"VmRSS": 1e9, "VmHWM": 1e9}
    monkeypatch.setattr(memory, "_status_bytes", lambda key: status.get(key))
    monkeypatch.setattr(memory, "_reset_peak", lambda: True)
    monkeypatch.setattr(memory, "_available_bytes", lambda: 10e9)
    budget = memory.MemoryBudget(MPI.COMM_SELF)
    status.update(VmRSS=1.5e9, VmHWM=2e9)  # the cycle took 1 GB at its peak, holds 0.5 GB
    dofs = 50000
    allowed, words = budget.allowed_dofs(dofs)
    per_dof = memory.SAFETY * 1e9 / dofs
    room = memory.MEMORY_SHARE * (10e9 + 0.5e9)
    assert per_dof * (allowed / dofs) ** memory.FILL_GROWTH * allowed == pytest.approx(room, rel=1e-4)
    assert "8.4 GB" in words
    monkeypatch.setattr(memory, "_available_bytes", lambda: None)
    assert budget.allowed_dofs(dofs) == (None, None)


def test_a_refinement_beyond_the_budget_is_cut_to_it():
    """The next mesh that the budget cannot hold: the cells asked to refine most are
    refined to a mesh of BUDGET_SHARE of it, none coarsened; no room to refine by
    MIN_GROWTH: the stop, with the budget named."""
    from fem_hopper.fem import adapt

    rng = np.random.default_rng(1)
    h = rng.uniform(0.02, 0.08, 500)
    h_new = h * rng.uniform(0.25, 2.0, 500)
    asked = adapt.predicted_cells(h, h_new)
    cut = adapt.capped_sizes(h, h_new, 0.5 * (len(h) + asked))
    assert adapt.predicted_cells(h, cut) == pytest.approx(0.5 * (len(h) + asked), rel=1e-6)
    assert np.all(cut <= h) and np.all(cut >= np.minimum(h_new, h) - 1e-15)
    refined = cut < h
    # the cut keeps the order of the marking: a cell refined is one asked to refine more
    # than every cell left as it was
    assert (h_new / h)[refined].max() <= (h_new / h)[~refined].min() + 1e-12
    points = rng.random((500, 2))
    dofs_per_cell = 10.0
    budget = int(0.9 * asked * dofs_per_cell)  # 85 % of it: more than a quarter more cells
    assert adapt.BUDGET_SHARE * budget / dofs_per_cell > adapt.MIN_GROWTH * len(h)
    plan, why = adapt.budgeted_sizes(points, h, h_new, dofs_per_cell, budget)
    assert why is None and plan.asked == pytest.approx(asked * dofs_per_cell)
    assert plan.model_cells * dofs_per_cell == pytest.approx(adapt.BUDGET_SHARE * budget, rel=1e-6)
    assert callable(plan.size_map())
    tight = int(1.2 * len(h) * dofs_per_cell)  # 85 % of it is not a quarter more cells
    plan, why = adapt.budgeted_sizes(points, h, h_new, dofs_per_cell, tight)
    assert plan is None and f"fe.max_dofs = {tight}" in why


class _Mesh:
    def __init__(self, cells):
        self.info = {"cells": cells}


def test_a_mesh_beyond_the_budget_is_cut_again(monkeypatch):
    """gmsh's graded meshes exceed the cell model (the nozzle at offset 2: from 961
    cells, 1203 predicted, 1480 meshed, beyond its 30 000-dof budget): a mesher that adds
    1.4 times the cells the model adds gets its sizes cut again until the mesh holds the
    budget, the next prediction is calibrated by the miss, and a mesher that no cut
    brings within the budget stops the run."""
    from fem_hopper.fem import adapt
    from fem_hopper.fem.cycle import Cycles, MeshSolve

    rng = np.random.default_rng(2)
    points, h = rng.random((400, 2)), rng.uniform(0.02, 0.08, 400)
    h_new = h * rng.uniform(0.3, 0.7, 400)  # about four times the cells asked for
    inflation, dofs_per_cell = [1.4], 10.0
    # the mesher is handed the sizes themselves, and adds inflation x the model's cells
    monkeypatch.setattr(adapt, "size_map", lambda points, sizes: sizes)

    def mesher(sizes, t_start):
        cells = int(len(h) + inflation[0] * (adapt.predicted_cells(h, sizes) - len(h)))
        inflation[0] *= growth
        return _Mesh(cells)

    def run(budget):
        inflation[0] = 1.4
        cycles = Cycles.__new__(Cycles)
        cycles.max_dofs, cycles.mesh_ratio = budget, 1.0
        step = MeshSolve(*[None] * 7, {}, 0.0)
        plan, why = adapt.budgeted_sizes(points, h, h_new, dofs_per_cell, budget)
        assert why is None and plan.asked is not None
        return cycles, step, cycles._mesh_within_budget(step, plan, mesher)

    budget, growth = 3 * len(h) * dofs_per_cell, 1.0
    cycles, step, (mesh, why) = run(budget)
    assert why is None and mesh.info["cells"] * dofs_per_cell <= budget
    # the first cut, to 85 % of the budget by the model, came out beyond it
    cut_cells = adapt.BUDGET_SHARE * budget / dofs_per_cell
    assert step.record["next_mesh_recut_from_dofs"] == [pytest.approx(
        (len(h) + 1.4 * (cut_cells - len(h))) * dofs_per_cell, rel=0.01)]
    assert cycles.mesh_ratio == pytest.approx(1.4, rel=0.01)
    # calibrated by the last mesh, the prediction of the uncut sizes is the mesher's count
    asked = adapt.predicted_cells(h, h_new)
    plan, _ = adapt.budgeted_sizes(points, h, h_new, dofs_per_cell, budget, cycles.mesh_ratio)
    assert plan.asked == pytest.approx((len(h) + 1.4 * (asked - len(h))) * dofs_per_cell, rel=0.01)
    # a mesher that overshoots each cut by more than the last: the stop, the budget named
    growth = 1.5
    _, step, (mesh, why) = run(budget)
    assert mesh is None and "fe.max_dofs" in why and len(step.record["next_mesh_recut_from_dofs"]) == 3


def test_a_mesh_that_adds_few_cells_keeps_the_calibration():
    """A mesh whose model adds almost no cells (below adapt.RATIO_BASE of them) says
    nothing of gmsh's grading: the calibration the plan was made with stands (it was
    reset to 1 before); a mesh that adds cells calibrates the next prediction."""
    from fem_hopper.fem import adapt

    rng = np.random.default_rng(3)
    points, h = rng.random((400, 2)), rng.uniform(0.02, 0.08, 400)
    barely = h * 0.995  # the model adds about 1 % of the cells
    plan, why = adapt.budgeted_sizes(points, h, barely, 10.0, 10 ** 6, ratio=2.5)
    assert why is None and plan.model_cells - len(h) < adapt.RATIO_BASE * len(h)
    assert plan.ratio(len(h) + 1) == 2.5
    plan, _ = adapt.budgeted_sizes(points, h, 0.5 * h, 10.0, 10 ** 6, ratio=2.5)
    added = plan.model_cells - len(h)
    assert plan.ratio(len(h) + 1.5 * added) == pytest.approx(1.5)


def test_coarse_slot_says_it_is_not_resolved(capfd):
    """The 4:1 slot (meshes/slot.csv, 600 x 150 mm at 500 mm) on one coarse mesh: the
    result says it misses the default targets (once silently 1.9 % off in P)."""
    import os

    from fem_hopper.fem.solver import solve_scene
    from fem_hopper.scene import scene_from_dict

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    scene = scene_from_dict({
        "hopper": {"shape": "outline", "file": "meshes/slot.csv", "units": "mm", "height": 500},
        "solver": {"method": "fe"}, "fe": {"degree": 2, "mesh_size": 0.1, "target_error": 0}},
        base_dir=root)
    acc = solve_scene(scene).info["accuracy"]
    assert acc["resolved"] is False and max(acc["P"], acc["v"]) > 1e-4
    assert "accuracy target 0.0001 not met" in capfd.readouterr().err


def test_unmet_estimate_is_located_at_the_outline_junctions():
    """``adapt.error_at_junctions``: an indicator at a corner of a square is located there
    (share 1, 4 corners); at the joints of a stadium (lines meeting half circles) as
    joints; spread over the section it is not located."""
    from fem_hopper.fem.adapt import JUNCTION_RADIUS, error_at_junctions
    from fem_hopper.geometry.outline import PlanarOutline
    from fem_hopper.geometry.pieces import Arc, Line

    square = PlanarOutline([Line((-1, -1), (1, -1)), Line((1, -1), (1, 1)), Line((1, 1), (-1, 1)),
                            Line((-1, 1), (-1, -1))])
    r, a = 0.3, 0.4
    stadium = PlanarOutline([Line((-a, -r), (a, -r)), Arc((a, 0), r, -np.pi / 2, np.pi / 2),
                             Line((a, r), (-a, r)), Arc((-a, 0), r, np.pi / 2, 3 * np.pi / 2)])
    grid = np.stack(np.meshgrid(np.linspace(-0.9, 0.9, 19), np.linspace(-0.9, 0.9, 19)), -1).reshape(-1, 2)
    points = np.vstack([grid, [[0.99, 0.99], [0.98, 0.97]]])
    eta = np.concatenate([np.full(len(grid), 1e-9), [1.0, 0.5]])
    where, words = error_at_junctions(points, eta, square, stalled=True)
    assert where["corners"] == 4 and where["joints"] == 0 and where["share"] > 0.99
    assert where["radius"] == pytest.approx(JUNCTION_RADIUS * square.size)
    assert "4 sharp corner(s)" in words and "refining does not reduce it" in words
    assert error_at_junctions(points, np.ones(len(points)), square, stalled=True) == (None, "")
    where, words = error_at_junctions(np.array([[a, -r + 0.01], [0.0, 0.0]]), np.array([1.0, 0.2]),
                                      stadium, stalled=False)
    assert where["corners"] == 0 and where["joints"] == 4 and where["share"] == pytest.approx(1 / 1.2)
    assert "4 joint(s) between its pieces" in words and "refining" not in words
    # a polygon of 200 short sides (a circle drawn as a polyline): its joints cover the
    # whole wall, so they locate nothing
    t = np.linspace(0.0, 2 * np.pi, 201)[:-1]
    ring = np.stack([np.cos(t), np.sin(t)], -1)
    polygon = PlanarOutline([Line(ring[k], ring[(k + 1) % 200]) for k in range(200)])
    assert error_at_junctions(ring * 0.99, np.ones(200), polygon, stalled=True) == (None, "")


def test_chamfered_square_says_where_its_estimate_stalls(capfd):
    """The chamfered square (meshes/chamfered_square.dxf, eight 135 deg corners) at P2 and a
    3e-3 target (the hard-cases grid's settings): the estimate stops falling, and the
    result says that the error sits at the sharp corners (99 % of the indicator)."""
    from fem_hopper.fem.solver import solve_scene
    from fem_hopper.scene import scene_from_dict

    scene = scene_from_dict({
        "hopper": {"shape": "outline", "file": "meshes/chamfered_square.dxf", "units": "mm", "height": 500},
        "solver": {"method": "fe"},
        "fe": {"degree": 2, "target_error": 3e-3, "wall_target_error": 3e-2, "max_dofs": 30000}},
        base_dir=ROOT)
    acc = solve_scene(scene).info["accuracy"]
    assert acc["resolved"] is False and "stopped improving" in acc["stopped"]
    assert acc["error_at_junctions"]["corners"] == 8 and acc["error_at_junctions"]["share"] > 0.9
    assert "of the outline's 8 sharp corner(s)" in capfd.readouterr().err


SLOT = {"shape": "outline", "file": "meshes/slot.csv", "units": "mm", "height": 500}


@pytest.mark.parametrize("hopper, expected", [
    ({"shape": "cone", "theta_w_deg": THETA_W}, "newton"),
    ({"shape": "pnorm", "p": 20, "theta_w_deg": THETA_W}, "newton"),
    (SLOT, "snes")], ids=["cone", "square", "slot"])
def test_estimate_companion_by_newton_corrections_is_the_full_solve(hopper, expected):
    """The P(k+1) companion of the estimate is taken by exact Newton corrections from the
    interpolated P(k) solution, stopped by a chord check (chord below CHORD_FRACTION of the
    total correction and below CONTRACTION of the last step), with the full SNES solve as
    the fallback.  P2 on coarse sector meshes, MN: on the cone and the p = 20 square the
    corrections are accepted (on the square they once contracted only linearly, about 0.5
    per step, before the wall residuals were weighted by 1/h); on the coarse 4:1 slot the
    first exact step diverges (its chord is larger than the step), so the fallback runs.
    Either way the estimate is the one from the fully converged P3 solve on the same
    mesh, to CHORD_FRACTION."""
    from fem_hopper.fem import estimate
    from fem_hopper.fem.shared_mesh import fixed_mesh
    from fem_hopper.fem.solver import solve_scene
    from fem_hopper.scene import scene_from_dict

    def scene(degree):
        return scene_from_dict({
            "hopper": hopper, "material": {"model": "mn", "delta_deg": DELTA, "mu_w": MU_W},
            "solver": {"method": "fe"},
            "fe": {"degree": degree, "mesh_size": 0.15, "target_error": 0}}, base_dir=ROOT)

    mesh = fixed_mesh(scene(3), 3)
    p3 = solve_scene(scene(3), mesh_data=mesh)
    own = solve_scene(scene(2), mesh_data=mesh).info["accuracy"]
    full = solve_scene(scene(2), mesh_data=mesh, enriched=p3).info["accuracy"]
    solve = own["estimate_solve"]
    assert solve["solve"] == expected and 1 <= solve["newton_steps"] <= estimate.NEWTON_STEPS
    if expected == "newton":
        assert solve["chord_ratio"] <= estimate.CHORD_FRACTION
        assert solve["contraction"] <= estimate.CONTRACTION
    for q in ("P", "v", "wall_max"):
        assert own[q] == pytest.approx(full[q], rel=estimate.CHORD_FRACTION), q


def test_failed_estimate_refines_the_whole_mesh(monkeypatch):
    """An adaptive run whose P(k+1) estimate solve fails records the cycle, halves every
    cell and goes on; a single-mesh run refuses with the reason."""
    from fem_hopper.errors import ConvergenceError
    from fem_hopper.fem import cycle

    real, calls = cycle.enriched_solution, []

    def failing_once(*args, **kwargs):
        u1, info = real(*args, **kwargs)
        calls.append(1)
        return u1, (dict(info, converged=False, reason=-5) if len(calls) == 1 else info)

    monkeypatch.setattr(cycle, "enriched_solution", failing_once)
    mat = make_material("vm", DELTA)
    sol = solve_fe(Cone(THETA_W), mat, MU_W, degree=2, mesh_size=0.2, symmetry="auto",
                   target_error=1e-2, wall_target_error=0.1, max_dofs=20000)
    first, second = sol.info["cycles"][:2]
    assert first["estimate"] is None and "did not converge" in first["estimate_failed"]
    assert second["cells"] > 3 * first["cells"] and second["estimate"] is not None
    calls.clear()
    with pytest.raises(ConvergenceError, match="error estimate did not converge"):
        solve_fe(Cone(THETA_W), mat, MU_W, degree=2, mesh_size=0.2, symmetry="auto")


def test_hopeless_estimate_refines_without_the_fallback(monkeypatch):
    """Newton corrections whose chord is more than ``HOPELESS_CONTRACTION`` times their
    step: an adaptive run halves every cell without the globalised fallback (which took
    40 s and 150 s on the square at von Mises mu_w = 0.45 before refusing), refuses when
    it happens on the halved mesh again, and a single-mesh run still takes the fallback."""
    from fem_hopper.errors import ConvergenceError

    real, fallbacks = estimate._newton_corrections, []
    hopeless = {"left": 0}

    def corrections(*args, **kwargs):
        info = real(*args, **kwargs)
        if hopeless["left"] > 0:
            hopeless["left"] -= 1
            info.update(converged=False, contraction=10 * estimate.HOPELESS_CONTRACTION, reason=-5)
        return info

    class CountedAttempts(estimate.Attempts):
        def __init__(self, *args, **kwargs):
            fallbacks.append(1)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(estimate, "_newton_corrections", corrections)
    monkeypatch.setattr(estimate, "Attempts", CountedAttempts)
    mat = make_material("vm", DELTA)
    adaptive = dict(degree=2, mesh_size=0.2, symmetry="auto", target_error=1e-2,
                    wall_target_error=0.1, max_dofs=20000)
    hopeless["left"] = 1
    sol = solve_fe(Cone(THETA_W), mat, MU_W, **adaptive)
    first, second = sol.info["cycles"][:2]
    assert first["estimate_hopeless"] and "diverged" in first["estimate_failed"]
    assert second["cells"] > 3 * first["cells"] and second["estimate"] is not None
    assert not fallbacks
    hopeless["left"] = 2
    with pytest.raises(ConvergenceError, match="as on the previous mesh"):
        solve_fe(Cone(THETA_W), mat, MU_W, **adaptive)
    assert not fallbacks
    hopeless["left"] = 1
    one_mesh = solve_fe(Cone(THETA_W), mat, MU_W, degree=2, mesh_size=0.2, symmetry="auto")
    assert fallbacks and one_mesh.info["accuracy"]["estimate_solve"]["solve"] == "snes"
