"""Mass-flow limits (fem_hopper.massflow): cones against the radial solver's own limit and
shooting, the p = 2 pyramid against the cone, bracketing of the 2-D limit, chart files."""

import csv
import json
import math
import os

import numpy as np
import pytest

from fem_hopper.cli import main
from fem_hopper.geometry.shapes import PNorm
from fem_hopper.massflow import flow_margin, mu_w_limit, theta_w_limit
from fem_hopper.massflow.branch import FAILURES, RadialBranch, SpectralBranch
from fem_hopper.massflow.chart import curve
from fem_hopper.massflow.sections import Rectangle, parse_section
from fem_hopper.materials import make_material
from fem_hopper.radial import mass_flow_limit, shooting_mass_flow_limit, solve_radial
from fem_hopper.scene import scene_from_dict

TW30 = math.radians(30.0)
MESHES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "meshes")


@pytest.mark.parametrize("model, delta, theta_w_deg", [
    ("vm", 30.0, 20.0), ("vm", 30.0, 45.0), ("vm", 30.0, 55.0), ("mn", 30.0, 50.0), ("mn", 40.0, 35.0)])
def test_cone_limit_agrees_with_radial_continuation(model, delta, theta_w_deg):
    # Two different algorithms: the end of the radial continuation (a lower bound within
    # 1e-6) and the secant root of the flow margin.
    m = make_material(model, delta_deg=delta)
    tw = math.radians(theta_w_deg)
    limit = mu_w_limit(RadialBranch(m), tw)
    assert not limit.stalled
    assert abs(limit.value - mass_flow_limit(m, tw)) < 2e-5
    assert limit.below.margin > 0 and limit.below.margin < 1e-3


def test_cone_limit_agrees_with_shooting():
    # Shooting finds where T_rr first touches T_tt (for a radial state A_rr = 0 there,
    # for both laws): the same criterion reached from the axis by integration.
    vm = make_material("vm", delta_deg=30.0)
    tw = math.radians(45.0)
    start = float(solve_radial(vm, tw, 0.45, n=200).at(0.0)["T_rr"])
    assert abs(mu_w_limit(RadialBranch(vm), tw).value - shooting_mass_flow_limit(vm, tw, start)[0]) < 1e-5


def test_margin_vanishes_linearly_at_the_cone_limit():
    mn = make_material("mn", delta_deg=30.0)
    lim = mu_w_limit(RadialBranch(mn), TW30).value
    margins = []
    for gap in (1e-2, 1e-3):
        sol = solve_radial(mn, TW30, lim * (1 - gap))
        f = sol.at(np.linspace(0.0, TW30, 201))
        T = [[f["T_rr"], f["T_rt"], 0 * f["T_rr"]], [f["T_rt"], f["T_tt"], 0 * f["T_rr"]],
             [0 * f["T_rr"], 0 * f["T_rr"], f["T_pp"]]]
        margins.append(flow_margin(mn, T))
    assert 8.0 < margins[0] / margins[1] < 12.0  # ten times closer, ten times smaller


def test_radial_state_margin_is_the_flow_margin_of_its_fields():
    # The branch takes L and the margin from one law evaluation (fields_and_direction):
    # the same numbers as the criterion applied to the solution's own fields.
    from fem_hopper.massflow.criterion import rigidity_ratio
    from fem_hopper.radial.relations import reduced_tensor

    mn = make_material("mn", delta_deg=30.0)
    state = RadialBranch(mn).start(math.radians(45.0), 0.5)
    f = state.solution.at(np.linspace(0.0, math.radians(45.0), 201))
    margin = flow_margin(mn, reduced_tensor(f["T_rr"], f["T_rt"], f["T_tt"], f["T_pp"]))
    assert 0.0 < margin < 0.2  # near the limit (0.5729 at 45 deg): a nontrivial margin
    assert abs(state.margin - margin) < 1e-14 and abs(state.ratio - rigidity_ratio(f["L"])) < 1e-14


def test_curve_seeds_extrapolate_only_on_one_grid():
    # The MN 4:1 curve started afresh at 30 deg on a larger grid (3599 unknowns against
    # 2899 at 10 deg) and the secant of the next seeds crashed on the mismatch.
    from types import SimpleNamespace as NS

    from fem_hopper.massflow.chart import _seeds

    def located(theta_deg, value, n):
        window = [NS(mu_w=value - 0.05 * k, u=np.full(n, float(k))) for k in range(3)]
        return (math.radians(theta_deg), NS(value=value, window=window))

    seeds = _seeds([located(10.0, 0.5, 2899), located(30.0, 0.4, 3599)], math.radians(35.0))
    assert [len(g) for _, g in seeds] == [1, 1, 1]  # the states as they are, no secant
    assert all(g[0].size == 3599 for _, g in seeds)
    assert abs(seeds[0][0] - (0.4 + 0.25 * (0.4 - 0.5))) < 1e-12  # mu_w still shifted along the curve
    seeds = _seeds([located(25.0, 0.5, 3599), located(30.0, 0.4, 3599)], math.radians(35.0))
    assert [len(g) for _, g in seeds] == [2, 2, 2]


def test_theta_w_limit_inverts_mu_w_limit():
    vm = make_material("vm", delta_deg=30.0)
    theta = theta_w_limit(RadialBranch(vm), 0.4)
    assert math.radians(49) < theta.value < math.radians(51)  # the curve: 0.4078 at 49.2, 0.3928 at 50.4
    assert abs(mu_w_limit(RadialBranch(vm), theta.value).value - 0.4) < 2e-4


@pytest.fixture(scope="module")
def pyramid_p2():
    """Spectral limits of the p = 2 pyramid (the cone, by the 2-D solver), both laws."""
    out = {}
    for model in ("vm", "mn"):
        m = make_material(model, delta_deg=30.0)
        branch = SpectralBranch(lambda t: PNorm(math.degrees(t), 2.0), m, 12, 1)
        out[model] = (m, branch, mu_w_limit(branch, TW30))
    return out


@pytest.mark.parametrize("model", ["vm", "mn"])
def test_p2_pyramid_limit_equals_the_cone(pyramid_p2, model):
    m, _, limit = pyramid_p2[model]
    assert abs(limit.value - mu_w_limit(RadialBranch(m), TW30).value) < 1e-4


@pytest.mark.parametrize("model", ["vm", "mn"])
def test_spectral_limit_is_bracketed(pyramid_p2, model):
    m, branch, limit = pyramid_p2[model]
    k = max(i for i, s in enumerate(limit.states) if s.mu_w <= 0.99 * limit.value)
    a, b = limit.states[k - 1], limit.states[k]
    guess = branch.predict(a, b, (0.99 * limit.value - b.mu_w) / (b.mu_w - a.mu_w))
    ok = branch.solve(TW30, 0.99 * limit.value, guess, max_iterations=40)
    assert ok.margin > 0 and ok.ratio > 0  # converged, physical, deforming everywhere
    beyond = 1.01 * limit.value
    for start in limit.states[::-1][:3]:
        try:
            s = branch.solve(TW30, beyond, start.u, max_iterations=40)
        except FAILURES:
            continue
        assert s.margin <= 0, f"a mass-flow solution beyond the limit ({s.margin})"


@pytest.mark.parametrize("model", ["vm", "mn"])
def test_chart_limit_is_bracketed_by_solves(model):
    """The chart's 2-D limit (window root, richer-grid answer, the chart's grids) of the
    p = 2 pyramid: the continuation reaches 0.99 mu_w* with a resolved state deforming
    everywhere, and nothing at 1.01 mu_w* deforms everywhere (by continuation, or by a
    solve from any of the last window states or their secant predictions)."""
    from fem_hopper.massflow.memory import section_grids
    from fem_hopper.massflow.criterion import CRITERION
    from fem_hopper.massflow.window import DEFORMING, approach, deforms, direct_solves, locate_mu_w

    section, m = parse_section("square:2"), make_material(model, delta_deg=30.0)
    grid, rich = section_grids(section, 14, 21, True)  # the chart's defaults
    branch = SpectralBranch(section, m, *grid)
    limit = locate_mu_w(branch, TW30, richer=SpectralBranch(section, m, *rich))
    assert limit.criterion == CRITERION
    below, _ = approach(branch, limit, 0.99)
    assert below is not None and below.mu_w == pytest.approx(0.99 * limit.value, rel=1e-12)
    # Resolved: the margin is about the linear fall's 1 % of mu_w* |dm/dmu_w| (not ~0).
    assert below.margin > 5 * DEFORMING and deforms(below)
    above, last = approach(branch, limit, 1.01)
    assert above is None and last.mu_w < limit.value
    for s in direct_solves(branch, limit, 1.01):
        assert not deforms(s), f"a mass-flow solution beyond the located limit ({s.margin}, {s.ratio})"


def test_approach_goes_on_onto_richer_grids_where_the_coarse_branch_ends():
    """The p = 2 pyramid at 40 deg (von Mises): on (14, 1) the approach toward 0.99 mu_w*
    ends early; with polar refinements it goes on onto the richer grids, every accepted
    state deforming everywhere, and stops on the last grid where a resolved state's
    min L / mean L reaches MIN_RATIO (a further grid gives the same margin there)."""
    from fem_hopper.massflow.window import MIN_RATIO, approach, deforms, locate_mu_w, polar_refinements

    section, m, tw = parse_section("square:2"), make_material("vm", delta_deg=30.0), math.radians(40.0)
    branch = SpectralBranch(section, m, 14, 1)
    limit = locate_mu_w(branch, tw)
    _, plain = approach(branch, limit, 0.99)
    trail = []
    reached, last = approach(branch, limit, 0.99, max_solves=150, trail=trail,
                             richer=polar_refinements(section, m, (14, 1), (24, 40, 64)))
    assert reached is None and last.mu_w < 0.99 * limit.value
    assert last.solution.info["n_theta"] == 64 and last.mu_w > plain.mu_w + 5e-3
    assert all(deforms(s) for s in trail) and last.ratio < 2 * MIN_RATIO
    check = SpectralBranch(section, m, 48, 1)
    again = check.solve(tw, last.mu_w, check.adopt(last), max_iterations=30)
    assert abs(again.margin - last.margin) < 1e-3


def test_rectangle_is_the_p_norm_of_the_plane():
    r = Rectangle(30.0, 2.0)
    phi = np.linspace(-math.pi, math.pi, 64)
    assert np.allclose(r.rho(0.0), 2 * math.tan(TW30), rtol=1e-12)
    assert np.allclose(r.C(math.pi / 2), TW30, rtol=1e-12)
    h = 1e-6
    assert np.allclose(r.dC(phi), (r.C(phi + h) - r.C(phi - h)) / (2 * h), atol=1e-6)
    assert parse_section("rect:4").params["aspect"] == 4.0


def test_chart_writes_files_and_csv_matches_json(tmp_path):
    assert main(["chart", "--out", str(tmp_path), "--shapes", "cone", "--models", "vm", "mn",
                 "--theta-w", "20", "45", "--quiet"]) == 0
    chart = json.loads((tmp_path / "chart.json").read_text())
    rows = list(csv.DictReader((tmp_path / "chart.csv").open()))
    points = [(c, p) for c in chart["curves"] for p in c["points"]]
    assert len(rows) == len(points) == 4
    for row, (c, p) in zip(rows, points):
        assert row["shape"] == c["shape"] and row["model"] == c["model"]
        assert float(row["theta_w_deg"]) == p["theta_w_deg"]
        assert float(row["mu_w_limit"]) == p["mu_w_limit"]
        assert float(row["phi_w_deg"]) == pytest.approx(math.degrees(math.atan(p["mu_w_limit"])), abs=1e-12)
    assert (tmp_path / "chart.png").stat().st_size > 10_000
    vm45 = [p for c, p in points if c["model"] == "vm" and p["theta_w_deg"] == 45.0][0]
    assert abs(vm45["mu_w_limit"] - mass_flow_limit(make_material("vm", delta_deg=30.0),
                                                    math.radians(45.0))) < 2e-5


def test_chart_curves_in_worker_processes_equal_the_serial_chart():
    """``jobs = 2`` spreads whole curves over spawned workers, in the serial order, each
    curve keeping its own CPU seconds; every point is the serial one, to the rounding of
    the workers' fewer BLAS threads (the limits to 1e-8, far inside the cone walk's
    tolerance 1e-4; the spectral ones agree to 1e-14)."""
    from fem_hopper.massflow.chart import compute_chart

    args = (["square:2", "cone"], ["vm", "mn"], [30.0], [20.0, 30.0])
    serial = compute_chart(*args, n_theta=12, n_phi=1, jobs=1)
    workers = compute_chart(*args, n_theta=12, n_phi=1, jobs=2)
    assert workers["jobs"] == 2 and serial["jobs"] == 1
    assert [(c["shape"], c["model"]) for c in workers["curves"]] == [
        ("square p=2", "vm"), ("square p=2", "mn"), ("cone", "vm"), ("cone", "mn")]
    for a, b in zip(serial["curves"], workers["curves"]):
        assert [p["theta_w_deg"] for p in a["points"]] == [p["theta_w_deg"] for p in b["points"]]
        for p, q in zip(a["points"], b["points"]):
            assert p["criterion"] == q["criterion"] and (p["mu_w_limit"] is None) == (q["mu_w_limit"] is None)
            for key in ("mu_w_limit", "unresolved_mu_w_limit", "error"):
                if p.get(key) is not None:
                    assert abs(p[key] - q[key]) < 1e-8, (a["shape"], a["model"], key)
    assert all(c["cpu_seconds"] > 0 for c in workers["curves"])
    assert workers["cpu_seconds"] == pytest.approx(sum(c["cpu_seconds"] for c in workers["curves"]))


def test_chart_runs_only_the_workers_that_fit_in_memory(monkeypatch, capsys):
    """Two workers whose estimates (0.4 GB each, the baseline) exceed the memory the
    process may use run as one, and the chart says so."""
    from fem_hopper import progress
    from fem_hopper.massflow import memory
    from fem_hopper.massflow.chart import compute_chart

    monkeypatch.setattr(memory, "process_memory_bytes", lambda: 0.6e9)
    monkeypatch.setitem(progress._state, "quiet", False)  # an earlier --quiet test may have set it
    chart = compute_chart(["square:2", "cone"], ["vm"], [30.0], [30.0], n_theta=12, n_phi=1, jobs=2)
    assert chart["jobs"] == 1
    assert "2 workers of about 0.4 GB each do not fit into 0.6 GB: 1 instead" in capsys.readouterr().err


def test_chart_scene_table(tmp_path):
    scene = tmp_path / "chart.toml"
    scene.write_text('[chart]\nshapes = ["cone"]\nmodels = ["mn"]\ntheta_w_deg = [30.0]\n')
    assert main(["chart", str(scene), "--out", str(tmp_path / "o"), "--no-figure", "--quiet"]) == 0
    chart = json.loads((tmp_path / "o" / "chart.json").read_text())
    assert chart["settings"]["models"] == ["mn"] and len(chart["curves"]) == 1
    assert not (tmp_path / "o" / "chart.png").exists()


@pytest.mark.parametrize("argv, words", [
    (["--shapes", "blob"], "chart.shapes"),
    (["--theta-w", "95"], "--theta-w"),
    (["--jobs", "-1"], "--jobs"),
    (["--models", "vm", "--deltas", "70"], "von Mises"),
    (["--shapes", "outline:" + os.path.join(MESHES, "l_shape.dxf")], "star-shaped"),
    (["--shapes", "outline:" + os.path.join(MESHES, "missing.dxf")], "no such file"),
    (["--shapes", "outline:" + os.path.join(MESHES, "square.dxf") + ":inch"], "declares 'mm'"),
])
def test_chart_bad_input_is_one_line(tmp_path, capsys, argv, words):
    assert main(["chart", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fem-hopper: error:") and words in err[0]


def test_outline_family_scales_the_drawing():
    # The nearest wall point at theta_w (mid-wall of the drawn square), the same outline
    # shape at every half-angle, the symmetry of the drawing.
    section = parse_section("outline:" + os.path.join(MESHES, "rounded_square.dxf"))
    phi = np.linspace(0.0, 2.0 * math.pi, 721)
    for deg in (20.0, 35.0):
        shape = section(math.radians(deg))
        assert np.min(shape.C(phi)) == pytest.approx(math.radians(deg), abs=1e-9)
        assert np.allclose(shape.rho(phi) / math.tan(math.radians(deg)),
                           section(math.radians(20.0)).rho(phi) / math.tan(math.radians(20.0)), rtol=1e-12)
        h = 1e-6  # dC is the derivative of C
        assert np.allclose(shape.dC(phi[1:-1]), (shape.C(phi[1:-1] + h) - shape.C(phi[1:-1] - h)) / (2 * h),
                           atol=1e-6)
    assert (shape.rotation_order, shape.mirror) == (4, True)


def test_chart_scene_outline_is_relative_to_the_scene(tmp_path):
    import shutil

    (tmp_path / "cad").mkdir()
    shutil.copy(os.path.join(MESHES, "circle.dxf"), tmp_path / "cad" / "c.dxf")
    scene = tmp_path / "chart.toml"
    scene.write_text('[chart]\nshapes = ["outline:cad/c.dxf"]\nmodels = ["mn"]\ntheta_w_deg = [30.0]\n')
    assert main(["chart", str(scene), "--out", str(tmp_path / "o"), "--no-figure", "--quiet"]) == 0
    chart = json.loads((tmp_path / "o" / "chart.json").read_text())
    assert chart["curves"][0]["shape"] == "outline c.dxf"
    assert chart["curves"][0]["points"][0]["mu_w_limit"] is not None


def test_outline_circle_chart_point_is_the_cone():
    # A drawn circle about the origin, through the outline family and the spectral branch,
    # at the chart's grids: the radial cone's limit (Matsuoka-Nakai, below its bound).
    mn = make_material("mn", delta_deg=30.0)
    c = curve(parse_section("outline:" + os.path.join(MESHES, "circle.dxf")), mn, [30.0])
    p = c["points"][0]
    assert c["method"] == "spectral" and p["mu_w_limit"] is not None
    assert abs(p["mu_w_limit"] - mu_w_limit(RadialBranch(mn), TW30).value) < 1e-4


def test_outline_chart_point_lies_between_square_and_cone(tmp_path):
    # The rounded square (mid-wall at theta_w, corners rounded inside the square) by the
    # chart command: its limit lies between the p = 20 square's and the cone's.
    out = tmp_path / "c"
    assert main(["chart", "--out", str(out), "--shapes", "outline:" + os.path.join(MESHES, "rounded_square.dxf"),
                 "square:20", "--models", "vm", "--theta-w", "30", "--n-theta", "12", "--n-phi", "17",
                 "--no-figure", "--quiet"]) == 0
    rows = {r["shape"]: r for r in csv.DictReader((out / "chart.csv").open())}
    rounded, square = float(rows["outline rounded_square.dxf"]["mu_w_limit"]), float(rows["square p=20"]["mu_w_limit"])
    cone = mu_w_limit(RadialBranch(make_material("vm", delta_deg=30.0)), TW30).value
    assert square + 0.01 < rounded < cone - 0.01


def test_run_summary_reports_mass_flow(tmp_path):
    from fem_hopper.output.results import summary_record
    from fem_hopper.solve import solve

    scene = scene_from_dict({"hopper": {"shape": "cone", "theta_w_deg": 30.0},
                             "material": {"model": "vm", "mu_w": 0.3},
                             "output": {"mass_flow": True}})
    record = summary_record(scene, solve(scene))
    mf = record["mass_flow"]
    assert abs(mf["mu_w_limit"] - 0.5) < 1e-6  # von Mises, theta_w = 30: the wall bound sin(delta)
    assert mf["margin"] == pytest.approx(mf["mu_w_limit"] - 0.3, abs=1e-15)
    assert "A_rr" in mf["criterion"]
    assert 0 < record["min_L_over_mean_L"] < 1
    plain = summary_record(scene_from_dict({"hopper": {"shape": "cone"}}), solve(scene))
    assert "mass_flow" not in plain and plain["min_L_over_mean_L"] > 0


def test_run_summary_of_a_section_that_is_not_star_shaped():
    """The rounded L-shape (no spectral branch): the window on its FE P2 branch (P3 the
    estimate) is not resolved, as the window's fit cannot be there (its margin bends:
    estimated error near a quarter of the value, ``bench/results/lshape_mass_flow.md``),
    and the branch, continued toward that value (three solves here, ten in a run),
    gives a lower bound: a converged state beyond every window state, deforming
    everywhere.  CI size: h = 0.2 (480 cells)."""
    pytest.importorskip("dolfinx")
    import fem_hopper.massflow.summary as summary
    from fem_hopper.massflow.window import DEFORMING, MAX_RELATIVE_ERROR, MIN_RATIO

    scene = scene_from_dict({
        "hopper": {"shape": "outline", "file": os.path.join(MESHES, "l_shape.dxf"), "units": "mm",
                   "height": 500.0, "corner_radius": 10.0},
        "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.1},
        "solver": {"method": "fe"}, "fe": {"mesh_size": 0.2}, "output": {"mass_flow": True}})
    mf = summary.mass_flow_record(scene, scene.material(), fe_solves=3)
    json.dumps(mf, allow_nan=False)
    assert mf["method"] == "fe" and mf["degree"] == 2 and mf["mu_w_limit"] is None
    assert mf["unresolved_mu_w_limit"] > mf["lower_bound"] > scene.mu_w
    assert mf["error"] > MAX_RELATIVE_ERROR * mf["unresolved_mu_w_limit"]
    assert mf["margin_at_lower_bound"] >= DEFORMING and mf["min_L_over_mean_L_at_lower_bound"] >= MIN_RATIO
    assert f"mass flow found up to mu_w = {mf['lower_bound']:.5g}" in mf["note"]


def test_fe_branch_locates_the_square_limit():
    """The FE branch (P2 on the default first mesh, P3 as its error estimate; the window
    locator unchanged) locates the p = 20 square's limit (von Mises, theta_w = delta = 30
    deg) where the spectral branch does, 0.3990 +- 4e-4 (``square_window``: an independent
    discretisation of the same limit), within its own estimated error and 2e-3."""
    pytest.importorskip("dolfinx")
    from fem_hopper.massflow.criterion import CRITERION as ROOT
    from fem_hopper.massflow.fe_branch import FEBranch
    from fem_hopper.massflow.window import locate_mu_w

    scene = scene_from_dict({"hopper": {"shape": "pnorm", "p": 20, "theta_w_deg": 30.0},
                             "material": {"model": "vm", "delta_deg": 30.0, "mu_w": 0.3},
                             "solver": {"method": "fe"}, "fe": {"degree": 2}})
    branch = FEBranch(scene, scene.material(), 2)
    limit = locate_mu_w(branch, TW30, richer=branch.richer())
    assert limit.criterion == ROOT and limit.grid_error is not None
    assert abs(limit.value - 0.3990) < min(limit.error, 2e-3)
    assert all(s.ratio > 0 and s.margin > 0 for s in limit.window)


def test_window_fit_finds_the_root_and_a_fold():
    from fem_hopper.massflow.window import CRITERION as ROOT, FOLD, fit_root

    # mu_w(m) = 0.4 - 0.3 m + 0.2 m^2 sampled in the window: the root is exact.
    pts = [(m, 0.4 - 0.3 * m + 0.2 * m * m) for m in (0.085, 0.12, 0.17, 0.24)]
    value, err, crit = fit_root(pts)
    assert abs(value - 0.4) < 1e-12 and err < 1e-12 and crit == ROOT
    # A branch that turns back at m = 0.15 (mu_w max 0.3): a fold, not a root.
    pts = [(m, 0.3 - 2.0 * (m - 0.15) ** 2) for m in (0.10, 0.14, 0.19)]
    value, _, crit = fit_root(pts)
    assert crit == FOLD and abs(value - 0.3) < 1e-12


class _AnalyticBranch:
    """A branch whose states' margin is a known function of ``mu_w`` (no solver)."""

    def __init__(self, margin):
        self.margin, self.solves = margin, 0

    def solve(self, theta_w, mu_w, guess, max_iterations=None):
        from fem_hopper.massflow.branch import State

        self.solves += 1
        return State(theta_w, mu_w, None, self.margin(mu_w), 1.0, None)

    def start(self, theta_w, mu_w=0.0):
        return self.solve(theta_w, mu_w, None)

    @staticmethod
    def predict(a, b, frac):
        return None


def test_window_filled_when_one_step_falls_past_two_targets():
    """Margins that fall fast at first (as the L-shape's FE margins do: past two
    targets in the first step) leave the target 0.17 between two states: it is filled between them,
    once, and the window's states have distinct mu_w (the walk from the state above
    repeated the 0.05 solve and divided by zero at the next target)."""
    from fem_hopper.massflow.window import locate_mu_w

    branch = _AnalyticBranch(lambda mu: 0.3 * math.exp(-mu / 0.02) + 0.14 - 0.6 * mu)
    limit = locate_mu_w(branch, TW30)
    mus = [s.mu_w for s in limit.states]
    assert len(set(mus)) == len(mus) >= 4
    assert any(0.0 < mu < 0.05 for mu in mus)  # the interpolated fill
    # The margin is linear beyond the first states: the root 0.14 / 0.6 within the fit's error.
    assert abs(limit.value - 0.14 / 0.6) <= limit.error + 1e-3

def test_fold_ahead_of_a_continued_branch():
    """A branch that turns back at mu_f = 0.1424 with its margin still 0.0535 (shaped like
    the rounded L-shape's FE branch near its end, bench/results/lshape_mass_flow.md)
    continued by :func:`approach`, whose
    solves fail beyond the fold: the fold is located to FOLD_TOL from the states crowding
    toward it, and the walk stops there.  A straight branch whose solves fail at the same
    place (a Newton basin shrinking, no fold) has none."""
    from fem_hopper.errors import ConvergenceError
    from fem_hopper.massflow.window import FOLD_TOL, approach, fold_ahead, locate_mu_w

    mu_f = 0.1424

    class Ending(_AnalyticBranch):
        def solve(self, theta_w, mu_w, guess, max_iterations=None):
            if mu_w >= mu_f:
                self.solves += 1
                raise ConvergenceError("beyond the branch end")
            return super().solve(theta_w, mu_w, guess, max_iterations)

    def folding(mu):  # margin 0.29 at mu_w = 0, 0.096 at 0.1, as the L-shape's
        d = mu_f - mu
        return 0.0535 + 0.095 * math.sqrt(d) + 0.3 * d + 8 * d * d

    def straight(mu):  # slope -0.8 at the end
        d = mu_f - mu
        return 0.0535 + 0.8 * d + 8 * d * d

    for margin, folds in ((folding, True), (straight, False)):
        branch = Ending(margin)
        limit = locate_mu_w(branch, TW30)
        trail = []
        approach(branch, limit, 1.0, max_solves=40, trail=trail,
                 until=lambda _: fold_ahead([*limit.states, *trail]) is not None)
        found = fold_ahead([*limit.states, *trail])
        if folds:
            assert found is not None and abs(found[0] - mu_f) < 2 * FOLD_TOL * mu_f
            assert found[1] <= FOLD_TOL * found[0] and branch.solves < limit.solves + 40
        else:
            assert found is None and max(s.mu_w for s in trail) > mu_f - 1e-3


@pytest.fixture(scope="module")
def square_window():
    """The p = 20 square's window limit (von Mises, theta_w = 30 deg): the default grid with
    its richer-grid estimate, and an independent finer grid."""
    from fem_hopper.massflow.window import locate_mu_w

    vm = make_material("vm", delta_deg=30.0)
    make = lambda t: PNorm(math.degrees(t), 20.0)  # noqa: E731
    other = locate_mu_w(SpectralBranch(make, vm, 18, 29), TW30)
    fine = locate_mu_w(SpectralBranch(make, vm, 14, 21), TW30, richer=SpectralBranch(make, vm, 17, 33))
    return other, fine


def test_square_window_limit_carries_its_error(square_window):
    from fem_hopper.massflow.window import CRITERION as ROOT, FLOOR, WINDOW

    other, fine = square_window
    assert fine.criterion == ROOT and fine.grid_error is not None
    assert fine.error < 1e-3  # the located limit resolves to 1e-3 in mu_w
    # An independent grid, not the estimate's, agrees within the estimate (and 1e-3).
    assert abs(other.value - fine.value) < fine.error + 1e-3
    # Every point of the fit is a mass-flow solution in the resolved window.
    assert len(fine.window) >= 3 and all(FLOOR < s.margin <= WINDOW and s.ratio > 0 for s in fine.window)
    # The square's limit lies below the cone's (0.5 = sin delta at theta_w = 30 deg).
    assert fine.value < 0.5 - 0.05


def test_square_limit_is_bracketed_in_the_margin(square_window):
    """The square's limit between a resolved mass-flow solution and no solution at 1.01 mu_w*.

    A solve at 0.99 mu_w* would need the velocity layer resolved to L ~ 1e-7 of its mean
    (no grid tried converges below margin ~0.05), so the lower side of the bracket is
    the lowest-margin state of the window: converged, L > 0 everywhere, margin > FLOOR,
    below the located root by about margin / |dm/dmu_w|.  The upper side is as for the
    cone: no solve at 1.01 mu_w* (from the window's states and their secant
    predictions) converges to a state with a positive margin.  (On (14, 21) the
    unresolved discrete branch reaches mu_w = 0.3927 with positive margins, so a root
    located more than 1.5 % too low would fail this.)
    """
    from fem_hopper.massflow.window import FLOOR

    _, fine = square_window
    states = sorted(fine.window, key=lambda s: s.mu_w)
    low = states[-1]
    assert low.margin > FLOOR and low.ratio > 0 and low.mu_w < fine.value
    # The margin falls at a steady rate toward the root: no fold, the gap is margin / rate.
    rates = [(b.margin - a.margin) / (b.mu_w - a.mu_w) for a, b in zip(states, states[1:])]
    assert all(-6.0 < r < -2.0 for r in rates)
    assert abs(low.mu_w - low.margin / rates[-1] - fine.value) < 5e-3
    branch = SpectralBranch(lambda t: PNorm(math.degrees(t), 20.0), make_material("vm", delta_deg=30.0),
                            14, 21)
    branch.adopt(low)  # same grid: sets it up without a solve
    beyond = 1.01 * fine.value
    for a, b in ((states[-2], states[-1]), (states[-3], states[-2])):
        for guess in (branch.predict(a, b, (beyond - b.mu_w) / (b.mu_w - a.mu_w)), b.u):
            try:
                s = branch.solve(TW30, beyond, guess)
            except FAILURES:
                continue
            assert s.margin <= 0, f"a mass-flow solution beyond the located limit ({s.margin})"


def test_square_curve_continues_along_the_curve():
    from fem_hopper.massflow.window import CRITERION as ROOT

    c = curve(parse_section("square:20"), make_material("vm", delta_deg=30.0), [20.0, 22.0, 24.0],
              n_theta=12, n_phi=17, estimate=False)
    pts = c["points"]
    assert all(p["criterion"] == ROOT for p in pts)
    mu = [p["mu_w_limit"] for p in pts]
    assert mu[0] > mu[1] > mu[2]  # the limit falls with the half-angle, smoothly
    assert abs((mu[2] - mu[1]) - (mu[1] - mu[0])) < 2e-3
    assert all(p["solves"] <= 8 for p in pts[1:])  # a few solves per point, not a walk


def test_rectangle_starts_from_the_square():
    # The solver's shape blend from the mean cone stalls for 2:1 (at 0.886); the branch
    # starts on the square of the family and stretches it.
    vm = make_material("vm", delta_deg=30.0)
    branch = SpectralBranch(parse_section("rect:2"), vm, 12, 33)
    s = branch.start(TW30, 0.0)
    assert s.margin > 0 and s.ratio > 0
    assert np.allclose(s.solution.shape.C(np.array([0.0, math.pi / 2])),
                       [math.atan(2 * math.tan(TW30)), TW30], rtol=1e-12)
    prev = None
    for mu in (0.05, 0.1, 0.15):  # mass flow along the branch, into the rough-wall range
        guess = s.u if prev is None else branch.predict(prev, s, 1.0)
        prev, s = s, branch.solve(TW30, mu, guess)
        assert s.margin > 0 and s.ratio > 0


def test_section_margin_of_the_p2_pyramid_is_the_cone_margin():
    # One criterion for every method: sampled on the plane x3 = 1 from the Cartesian
    # stress of the spectral p = 2 pyramid, the margin is the radial solver's.
    from fem_hopper.massflow.criterion import section_margin

    vm = make_material("vm", delta_deg=30.0)
    shape = PNorm(30.0, 2.0)
    branch = SpectralBranch(lambda t: shape, vm, 12, 1)
    s = branch.start(TW30, 0.3)
    margin, ratio = section_margin(s.solution, shape, n=201, inner=1.0)
    f = solve_radial(vm, TW30, 0.3).at(np.linspace(0.0, TW30, 201))
    T = [[f["T_rr"], f["T_rt"], 0 * f["T_rr"]], [f["T_rt"], f["T_tt"], 0 * f["T_rr"]],
         [0 * f["T_rr"], 0 * f["T_rr"], f["T_pp"]]]
    assert abs(margin - flow_margin(vm, T)) < 1e-4
    assert 0 < ratio <= 1


def test_an_unresolved_2d_limit_is_not_drawn():
    """A located limit with an error above 5 % of its value, or above the law's wall
    friction bound (the MN 4:1 rectangle gave 0.944 +- 0.65 at 35 deg on (14, 41)), is
    kept as unresolved_mu_w_limit, not as a chart point."""
    from types import SimpleNamespace

    from fem_hopper.massflow import chart
    from fem_hopper.massflow.window import unresolved
    from fem_hopper.radial import wall_friction_bound

    mn = make_material("mn", delta_deg=30.0)
    bound = wall_friction_bound(mn)
    located = SimpleNamespace(value=0.43, error=2e-3, criterion="radial flow direction", stalled=False,
                              solves=12, fit_error=1e-3, grid_error=1e-3, coarse_value=0.431)
    assert unresolved(mn, located) is None
    wide = SimpleNamespace(**{**vars(located), "error": 0.04})
    assert "estimated error" in unresolved(mn, wide)
    beyond = SimpleNamespace(**{**vars(located), "value": 0.944, "error": 0.65})
    assert bound < 0.944 and "wall-friction bound" in unresolved(mn, beyond)
    point = chart._point(35.0, beyond, unresolved(mn, beyond))
    assert point["mu_w_limit"] is None and point["phi_w_deg"] is None
    assert point["unresolved_mu_w_limit"] == 0.944 and "bound" in point["note"]
    assert chart._point(30.0, located)["mu_w_limit"] == 0.43
