"""Radial (right-cone) similarity solutions: accuracy, its estimate, existence, errors."""

import math

import numpy as np
import pytest
from scipy.integrate import trapezoid  # np.trapz is deprecated in numpy 2, trapezoid absent in 1.24

from fem_hopper import frames
from fem_hopper.errors import InputError, NoSolutionError
from fem_hopper.materials import make_material
from fem_hopper.radial import (
    mass_flow_limit,
    reduced_relations,
    shoot_radial,
    shooting_mass_flow_limit,
    solve_radial,
    solve_scene,
    wall_friction_bound,
)
from fem_hopper.radial.collocation import MAX_N, MAX_RESOLVED_N
from fem_hopper.radial.relations import DELTA_MAX_DEG
from fem_hopper.scene import scene_from_dict

TW30 = math.radians(30.0)
#: Paper's Fig. 1 case (delta = 30, theta_w = 30, mu_w = 0.3): P(0) to 10 digits from
#: docs/equations.md (an independent radial solution whose residuals were checked to
#: ~1e-10); shoot_radial at rtol 1e-12 gives 0.218099229308 and 0.267664856956, the
#: same to the 10 digits quoted.
REFERENCE_P0 = {"vm": 0.2180992293, "mn": 0.2676648570}


@pytest.fixture(scope="module", params=["vm", "mn"])
def fig1(request):
    m = make_material(request.param, delta_deg=30.0)
    return solve_radial(m, TW30, 0.3)


def test_reference_mean_stress_on_axis(fig1):
    P0 = float(fig1.at(0.0)["P"])
    assert abs(P0 - REFERENCE_P0[fig1.material.name]) < 1e-9


def test_residuals_between_nodes_are_small(fig1):
    # Angles that are not collocation nodes (those are cos(j pi / (2n - 1)) theta_w).
    theta = np.linspace(0.013, TW30, 37)
    res = fig1.residuals(theta)
    for name, r in res.items():
        assert np.abs(r).max() < 1e-10, name
    wall = fig1.at(TW30)
    assert abs(wall["T_rt"] + 0.3 * wall["T_tt"]) < 1e-12
    assert abs(fig1.at(0.0)["T_rt"]) < 1e-14 and abs(fig1.at(0.0)["V_r"] + 1.0) < 1e-14


def test_passive_branch_and_physical(fig1):
    f = fig1.at(np.linspace(0.0, TW30, 50))
    assert np.all(f["T_tt"] > f["T_rr"])
    assert np.all(f["L"] > 0) and f["T_rt"][-1] < 0
    assert np.all(np.diff(np.abs(f["V_r"])) < 0)  # |Vr| decreases toward the wall


@pytest.mark.parametrize("model", ["vm", "mn"])
def test_spectral_convergence(model):
    # Theory: for a profile analytic near [-theta_w, theta_w] the collocation error
    # decays geometrically, err ~ C rho^(-2n).  Fit log(err) over six levels: a straight
    # line in n (and a better fit than the algebraic law log err ~ log n), whose
    # extrapolation predicts the error at n = 20 to within 10x.  No rate is pinned.
    m = make_material(model, delta_deg=30.0)
    theta = np.linspace(0.0, TW30, 41)
    ref = solve_radial(m, TW30, 0.3, n=40).at(theta)

    def error(n):
        f = solve_radial(m, TW30, 0.3, n=n).at(theta)
        return max(np.abs(f[k] - ref[k]).max() / np.abs(ref[k]).max() for k in ("P", "T_rt", "V_r"))

    ns = np.array([6, 8, 10, 12, 14, 16])
    log_err = np.log(np.array([error(n) for n in ns]))

    def r2(x):
        fit = np.polyval(np.polyfit(x, log_err, 1), x)
        return 1 - np.sum((log_err - fit) ** 2) / np.sum((log_err - log_err.mean()) ** 2)

    slope, icpt = np.polyfit(ns, log_err, 1)
    assert slope < 0 and r2(ns) > 0.97 and r2(ns) > r2(np.log(ns)), (slope, r2(ns), r2(np.log(ns)))
    predicted = math.exp(slope * 20 + icpt)
    assert 0.1 < error(20) / predicted < 10.0


# ---------------------------------------------------------------------------------
# The accuracy estimate
# ---------------------------------------------------------------------------------
def _true_errors(sol, ref):
    """Relative errors of ``sol`` against ``ref`` by the definition (not the estimator's code).

    The section x3 = 1: P_bar = P / cos(theta), |v_bar| = cos(theta)^2 |V_r|, area
    element rho d rho with rho = tan(theta); trapezoidal rule on 4001 angles.
    """
    theta = np.linspace(0.0, sol.theta_w, 4001)
    rho = np.tan(theta)
    a, b = sol.at(theta), ref.at(theta)
    out = []
    for fa, fb in ((a["P"] / np.cos(theta), b["P"] / np.cos(theta)),
                   (a["V_r"] * np.cos(theta) ** 2, b["V_r"] * np.cos(theta) ** 2)):
        out.append(math.sqrt(trapezoid((fa - fb) ** 2 * rho, rho) / trapezoid(fb**2 * rho, rho)))
    wa, wb = float(sol.at(sol.theta_w)["T_tt"]), float(ref.at(ref.theta_w)["T_tt"])
    out.append(abs(wa - wb) / abs(wb))
    return out


@pytest.mark.parametrize("model", ["vm", "mn"])
def test_accuracy_estimate_is_honest_on_coarse_grids(model):
    m = make_material(model, delta_deg=30.0)
    ref = solve_radial(m, TW30, 0.3, n=60)
    assert max(ref.info["accuracy"][k] for k in ("P", "v", "wall_max")) < 1e-13  # ref exact here
    for n in (6, 8, 10, 12):
        sol = solve_radial(m, TW30, 0.3, n=n)
        acc = sol.info["accuracy"]
        assert not acc["resolved"]
        for key, true in zip(("P", "v", "wall_max"), _true_errors(sol, ref)):
            assert 1 / 3 <= acc[key] / true <= 3, (n, key, acc[key], true)


def test_default_solve_reports_its_accuracy(fig1):
    acc = fig1.info["accuracy"]
    assert set(acc) == {"P", "v", "wall_max", "method", "resolved"}
    assert acc["P"] <= 1e-10 and acc["v"] <= 1e-10 and acc["wall_max"] <= 1e-10
    assert acc["resolved"] is True and fig1.info["resolved"] is True
    assert isinstance(acc["method"], str) and acc["method"]


def test_target_error():
    m = make_material("mn", delta_deg=30.0)
    loose = solve_radial(m, TW30, 0.3, target_error=1e-5)
    assert loose.info["accuracy"]["resolved"]
    assert max(loose.info["accuracy"][k] for k in ("P", "v", "wall_max")) <= 1e-5
    coarse = solve_radial(m, TW30, 0.3, n=6)  # a given grid is not refined
    assert coarse.info["n"] == 6 and not coarse.info["accuracy"]["resolved"]
    assert solve_radial(m, TW30, 0.3, n=6, target_error=1e-4).info["accuracy"]["resolved"]
    with pytest.raises(InputError, match="target_error"):
        solve_radial(m, TW30, 0.3, target_error=0.0)


@pytest.mark.parametrize("model, calibration, theta_w_deg, mu_w", [
    ("vm", "paper", 30.0, 0.3),
    ("mn", "paper", 30.0, 0.3),
    ("mn", "triaxial", 45.0, 0.2),
])
def test_agrees_with_shooting(model, calibration, theta_w_deg, mu_w):
    m = make_material(model, delta_deg=30.0, calibration=calibration)
    tw = math.radians(theta_w_deg)
    theta = np.array([0.0, 0.1, 0.37, 0.71, 0.93, 1.0]) * tw
    a = solve_radial(m, tw, mu_w).at(theta)
    b = shoot_radial(m, tw, mu_w, theta)
    for k in ("T_rr", "T_rt", "T_tt", "T_pp", "P", "V_r", "L"):
        assert np.abs(a[k] - b[k]).max() < 1e-9 * np.abs(a[k]).max(), k


def test_reduced_relations_match_paper():
    rng = np.random.default_rng(1)
    Trr, Ttt = rng.uniform(0.2, 1.0, 5), rng.uniform(1.0, 2.0, 5)
    Trt, Tpp = rng.uniform(-0.3, 0.3, 5), rng.uniform(0.5, 2.0, 5)
    mn = make_material("mn", delta_deg=30.0)
    flow, _ = reduced_relations(mn, Trr, Trt, Ttt, Tpp)
    assert np.allclose(flow, Trr * Ttt - Trt**2 - Trr * Tpp, rtol=0, atol=1e-14)  # eq. (12)
    Tpp12 = Ttt - Trt**2 / Trr  # on eq. (12) the yield function is Tpp times eq. (13)
    _, yld = reduced_relations(mn, Trr, Trt, Ttt, Tpp12)
    eq13 = (Trr + Ttt + Tpp12) * (2 * Trr + Ttt) - 9 * (1 + mn.mu**2) * Trr * Tpp12
    assert np.allclose(yld, Tpp12 * eq13, rtol=0, atol=1e-13)
    vm = make_material("vm", delta_deg=30.0)
    flow, _ = reduced_relations(vm, Trr, Trt, Ttt, Tpp)
    assert np.allclose(flow, Ttt - Tpp, rtol=0, atol=1e-14)  # Tpp = Ttt
    _, yld = reduced_relations(vm, Trr, Trt, Ttt, Ttt)
    P = (Trr + 2 * Ttt) / 3
    assert np.allclose(yld, 2 * ((Trr - Ttt) ** 2 / 3 + Trt**2 - vm.s**2 * P**2), rtol=0, atol=1e-14)


def test_evaluate_on_plane(fig1):
    X = np.array([0.0, 0.2, -0.3, 0.1, 0.4])
    Y = np.array([0.0, 0.1, 0.25, -0.45, 0.0])
    out = fig1.evaluate(X, Y)
    r, theta, phi = frames.plane_to_sphere(X, Y)
    f = fig1.at(theta)
    T_sph = frames.tensor_to_spherical(out["T"], theta, phi) / r[:, None, None]
    expect = np.zeros_like(T_sph)
    expect[:, 0, 0], expect[:, 1, 1], expect[:, 2, 2] = f["T_rr"], f["T_tt"], f["T_pp"]
    expect[:, 0, 1] = expect[:, 1, 0] = f["T_rt"]
    assert np.abs(T_sph - expect).max() < 1e-14
    v_sph = frames.vector_to_spherical(out["v"], theta, phi) * r[:, None] ** 2
    assert np.abs(v_sph[:, 0] - f["V_r"]).max() < 1e-14 and np.abs(v_sph[:, 1:]).max() < 1e-14
    # Purely radial: v_bar is parallel to the ray (X, Y, 1).
    assert np.abs(np.cross(out["v"], np.column_stack([X, Y, np.ones_like(X)]))).max() < 1e-14
    assert abs(out["v"][0, 2] + 1.0) < 1e-14
    assert abs(np.trace(out["T"][0]) / 3 - fig1.at(0.0)["P"]) < 1e-14
    assert np.allclose(out["L"], r ** fig1.material.lambda_power * f["L"], rtol=1e-14)
    with pytest.raises(InputError, match="outside the cone"):
        fig1.evaluate(np.array([0.6]), np.array([0.0]))


def test_profile_contract(fig1):
    p = fig1.profile(points=11)
    assert set(p) == {"theta", "T_rr", "T_rt", "T_tt", "T_pp", "P", "V_r", "V_z"}
    assert len(p["theta"]) == 11 and p["theta"][0] == 0.0 and p["theta"][-1] == pytest.approx(TW30, abs=1e-15)
    assert np.allclose(p["V_z"], np.array(p["V_r"]) * np.cos(p["theta"]), rtol=0, atol=1e-15)
    assert p["V_r"][0] == pytest.approx(-1.0, abs=1e-14)


def test_mass_flow_limit_is_the_wall_bound_for_narrow_cones():
    # In a narrow cone the branch ends when the wall state reaches Trr = Ttt, where the
    # yield condition caps -Trt/Ttt: sin(delta) (von Mises, Tpp = Ttt) and
    # sqrt((k - 9) / (k - 3)) (Matsuoka-Nakai, eq. 12 gives Tpp = Ttt - Trt^2/Trr).
    vm = make_material("vm", delta_deg=25.0)
    assert abs(mass_flow_limit(vm, math.radians(20.0)) - vm.s) < 1e-4
    mn = make_material("mn", delta_deg=25.0)
    assert abs(mass_flow_limit(mn, math.radians(20.0)) - math.sqrt((mn.k - 9) / (mn.k - 3))) < 1e-4


@pytest.mark.parametrize("model, calibration", [("vm", None), ("mn", "paper"), ("mn", "triaxial")])
def test_wall_friction_bound_closed_form(model, calibration):
    # the closed forms of wall_friction_bound's docstring at small and at the largest
    # verified friction angles (Matsuoka-Nakai's yield function has a spurious zero at
    # -Trt/Ttt = 1 that a loose bracket converged to, quoting 1 for every delta)
    for delta in (10.0, 30.0, 55.0) + ((80.0, 88.0) if model == "mn" else ()):
        m = make_material(model, delta_deg=delta, calibration=calibration)
        exact = m.s if model == "vm" else math.sqrt((m.k - 9) / (m.k - 3))
        assert wall_friction_bound(m) == pytest.approx(exact, rel=1e-12)
        assert wall_friction_bound(m) < 1.0


def test_no_solution_beyond_mass_flow_limit():
    vm = make_material("vm", delta_deg=30.0)
    with pytest.raises(NoSolutionError, match=r"material\.mu_w = 0\.9.*mass-flow limit.*below 0\.5"):
        solve_radial(vm, TW30, 0.9)
    with pytest.raises(NoSolutionError, match=r"hopper\.theta_w_deg = 80"):
        solve_radial(vm, math.radians(80.0), 0.3)


@pytest.mark.parametrize("theta_w, mu_w, n, key", [
    (0.0, 0.3, None, "hopper.theta_w_deg"),
    (-0.1, 0.3, None, "hopper.theta_w_deg"),
    (math.pi / 2, 0.3, None, "hopper.theta_w_deg"),
    (TW30, -0.1, None, "material.mu_w"),
    (TW30, math.nan, None, "material.mu_w"),
    (TW30, 0.3, 2, "radial n"),
])
def test_bad_input(theta_w, mu_w, n, key):
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        solve_radial(make_material("mn", delta_deg=30.0), theta_w, mu_w, n=n)


def test_solve_scene():
    sol = solve_scene(scene_from_dict({"hopper": {"shape": "cone", "theta_w_deg": 30.0},
                                       "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3}}))
    assert abs(float(sol.at(0.0)["P"]) - REFERENCE_P0["mn"]) < 1e-9 and sol.method == "radial"
    assert sol.info["accuracy"]["resolved"]
    with pytest.raises(InputError, match=r"hopper\.shape"):
        solve_scene(scene_from_dict({"hopper": {"shape": "pnorm"}}))
    with pytest.raises(InputError, match=r"hopper\.tilt_deg"):
        solve_scene(scene_from_dict({"hopper": {"tilt_deg": 5.0}}))


# ---------------------------------------------------------------------------------
# Hard cases: large and small friction angles, wide cones, near the mass-flow limit
# ---------------------------------------------------------------------------------
def _check_solution(sol, mu_w):
    """Residuals between the nodes, wall condition, physical passive branch, accuracy.

    Each residual is taken relative to the size of its terms (the velocity one: the size
    of (log |Vr|)' = -6 Trt / (Trr - Ttt), large where Trr nears Ttt at the limit).  The
    solution is resolved to 1e-10 in value; a derivative of a Chebyshev series of degree
    ~2n loses up to ~n^2/theta_w of that, hence 1e-7.
    """
    tw = sol.theta_w
    theta = np.linspace(0.0, tw, 97)[1:] - 0.0031 * tw  # off the collocation nodes
    f = sol.at(theta)
    size = {"momentum_r": np.abs(f["T_rr"]).max(), "momentum_theta": np.abs(f["T_tt"]).max(),
            "velocity": np.abs(6 * f["T_rt"] / (f["T_rr"] - f["T_tt"])).max()}
    for name, r in sol.residuals(theta).items():
        assert np.abs(r).max() < 1e-7 * max(1.0, size.get(name, 1.0)), name
    wall = sol.at(tw)
    assert abs(wall["T_rt"] + mu_w * wall["T_tt"]) < 1e-11 * abs(wall["T_tt"])
    f = sol.at(np.linspace(0.0, tw, 201))
    assert np.all(f["T_tt"] > f["T_rr"]) and np.all(f["T_rr"] > 0) and np.all(f["T_pp"] > 0)
    assert np.all(f["L"] > 0) and np.all(np.diff(np.abs(f["V_r"])) < 0)
    acc = sol.info["accuracy"]
    assert sol.info["resolved"] and max(acc["P"], acc["v"], acc["wall_max"]) <= 1e-10


@pytest.mark.parametrize("model, delta, theta_w_deg, mu_w", [
    ("mn", 60.0, 30.0, 0.3),    # took 4.6 s before the passive-branch Newton
    ("mn", 75.0, 30.0, 0.3),    # took 120-220 s
    ("mn", 85.0, 30.0, 0.5),    # steep interior layer in T_pp
    ("mn", 80.0, 10.0, 0.95),   # narrow cone, near the bound sqrt((k - 9)/(k - 3)) = 0.9898
    ("mn", 60.0, 60.0, 0.2),
    ("vm", 55.0, 45.0, 0.1),    # limit 0.11808 (mass_flow_limit): T_rr nears T_tt inside
    ("vm", 30.0, 60.0, 0.24),   # wide cone near the mass-flow limit 0.24750 (mass_flow_limit)
    ("mn", 10.0, 30.0, 0.1),    # small friction angle: needs wall friction > 0.0187 (below)
    ("vm", 5.0, 5.0, 0.08),
])
def test_hard_cases_solve(model, delta, theta_w_deg, mu_w):
    m = make_material(model, delta_deg=delta)
    sol = solve_radial(m, math.radians(theta_w_deg), mu_w)
    _check_solution(sol, mu_w)
    assert "continuation" not in sol.info  # the guess tracks the passive branch


@pytest.mark.parametrize("model, delta, theta_w_deg, mu_w", [
    ("mn", 60.0, 30.0, 0.3),
    ("mn", 10.0, 30.0, 0.05),
])
def test_hard_cases_agree_with_shooting(model, delta, theta_w_deg, mu_w):
    m = make_material(model, delta_deg=delta)
    tw = math.radians(theta_w_deg)
    theta = np.array([0.0, 0.23, 0.61, 0.88, 1.0]) * tw
    a = solve_radial(m, tw, mu_w).at(theta)
    b = shoot_radial(m, tw, mu_w, theta)
    for k in ("T_rr", "T_rt", "T_tt", "T_pp", "V_r"):
        assert np.abs(a[k] - b[k]).max() < 1e-9 * np.abs(a[k]).max(), k


def test_small_friction_angle_needs_wall_friction():
    # K = Ttt/Trr on the axis is below 3/2: the radial field needs wall shear.  The bound
    # comes from the gravity-free field (shooting); check it against the collocation
    # solver, independently: just above it solutions exist and the stress level grows
    # like 1 / (mu_w - bound) (the gravity-free field is the limit of large stress).
    # The bound, 0.018699 (shooting from T_rr(0) = 1e12 at rtol 1e-7), is read from the
    # error rather than pinned.
    m = make_material("mn", delta_deg=10.0)
    tw = math.radians(30.0)
    with pytest.raises(NoSolutionError, match=r"material\.delta_deg = 10.*material\.mu_w = 0:.*exceeds 0\.018") as exc:
        solve_radial(m, tw, 0.0)
    bound = exc.value.mu_w_minimum  # the gravity-free wall shear ratio, as reported
    with pytest.raises(NoSolutionError, match=r"material\.delta_deg = 10.*exceeds 0\.018"):
        solve_radial(m, tw, bound - 2e-4)
    scaled = []
    for excess in (0.002, 0.004, 0.008):
        sol = solve_radial(m, tw, bound + excess)
        _check_solution(sol, bound + excess)
        scaled.append(float(sol.at(0.0)["P"]) * excess)
    assert float(sol.at(0.0)["P"]) > 20.0
    assert max(scaled) / min(scaled) < 1.01  # P(0) (mu_w - bound) tends to a constant


@pytest.mark.parametrize("model, delta, theta_w_deg, mu_w", [
    ("vm", 5.0, 30.0, 0.0),
    ("vm", 5.0, 30.0, 0.08),
])
def test_small_friction_angle_no_solution(model, delta, theta_w_deg, mu_w):
    with pytest.raises(NoSolutionError, match=r"material\.delta_deg = 5: .*too small"):
        solve_radial(make_material(model, delta_deg=delta), math.radians(theta_w_deg), mu_w)


def test_hard_case_beyond_mass_flow_limit():
    # Wide cone: the branch ends below the algebraic bound 0.5; the message names mu_w
    # and quotes the limit found by continuation (at the resolution 1e-4 of solve_radial:
    # 0.2474, against 0.24750 from mass_flow_limit and shooting_mass_flow_limit).
    vm = make_material("vm", delta_deg=30.0)
    with pytest.raises(NoSolutionError, match=r"material\.mu_w = 0\.26: .*mass-flow limit.*0\.247"):
        solve_radial(vm, math.radians(60.0), 0.26)


# ---------------------------------------------------------------------------------
# Large friction angles: existence decided on a resolved profile
# ---------------------------------------------------------------------------------
def test_large_friction_angle_88_solves():
    # Was refused as "beyond the mass-flow limit, about mu_w = 0.2454" (a 20-node
    # continuation artefact).  The profile has a thin layer in T_pp (it falls from
    # ~Ttt to ~1e-3 Ttt across a few degrees) that needs a fine grid.
    m = make_material("mn", delta_deg=88.0)
    sol = solve_radial(m, TW30, 0.3)
    _check_solution(sol, 0.3)
    assert sol.info["n"] > 100
    theta = np.array([0.0, 0.23, 0.48, 0.61, 0.88, 1.0]) * TW30
    a = sol.at(theta)
    # Shooting is ill-conditioned here (the wall friction moves 250x faster than the axis
    # stress, relatively): the collocation's axis stress only selects the root, the
    # wall condition decides it, to what the integration error allows.
    b = shoot_radial(m, TW30, 0.3, theta, Trr0_guess=float(a["T_rr"][0]), wall_tol=1e-9)
    for k in ("T_rr", "T_rt", "T_tt", "T_pp", "V_r"):
        assert np.abs(a[k] - b[k]).max() < 2e-8 * np.abs(a[k]).max(), k


@pytest.mark.slow
def test_steep_large_delta_case_resolves_beyond_320_nodes():
    # Was refused "profile not resolved with n = 320 nodes (estimated errors P 6.4e-08)
    # ... too close to the mass-flow limit" (bench/results/hard_cases_radial.md), while
    # the branch goes on to mu_w ~ 0.389: the final refinement may now go to
    # MAX_RESOLVED_N.  Shooting confirms the profile independently.
    m = make_material("mn", delta_deg=88.0)
    tw = math.radians(60.0)
    sol = solve_radial(m, tw, 0.3)
    _check_solution(sol, 0.3)
    assert MAX_N < sol.info["n"] <= MAX_RESOLVED_N
    assert max(sol.info["accuracy"][k] for k in ("P", "v", "wall_max")) <= 1e-10
    theta = np.array([0.0, 0.23, 0.48, 0.61, 0.88, 1.0]) * tw
    a = sol.at(theta)
    b = shoot_radial(m, tw, 0.3, theta, rtol=1e-11, Trr0_guess=float(a["T_rr"][0]))
    P = (a["T_rr"] + a["T_tt"] + a["T_pp"]) / 3
    assert np.abs((b["T_rr"] + b["T_tt"] + b["T_pp"]) / 3 - P).max() < 1e-8 * np.abs(P).max()


def test_friction_angle_beyond_the_verified_range_is_refused():
    m = make_material("mn", delta_deg=DELTA_MAX_DEG + 0.5)
    with pytest.raises(InputError, match=rf"material\.delta_deg = {DELTA_MAX_DEG + 0.5:g}: .*verified .*"
                                         rf"up to {DELTA_MAX_DEG:g} deg"):
        solve_radial(m, TW30, 0.3)
    with pytest.raises(InputError, match=r"material\.delta_deg"):
        mass_flow_limit(m, TW30)


@pytest.mark.parametrize("theta_w_deg, mu_start", [(45.0, 0.45), (60.0, 0.245)])
def test_mass_flow_limit_agrees_with_shooting_in_wide_cones(theta_w_deg, mu_start):
    # von Mises delta = 30: below the wall bound 0.5 the branch ends where T_rr first
    # touches T_tt inside the cone.  (The limits quoted before the between-samples check
    # of T_tt > T_rr, 0.45501 and 0.24758, were 5e-5 to 8e-5 too high.)
    vm = make_material("vm", delta_deg=30.0)
    tw = math.radians(theta_w_deg)
    lim = mass_flow_limit(vm, tw)
    start = float(solve_radial(vm, tw, mu_start, n=200).at(0.0)["T_rr"])  # only a start
    assert abs(shooting_mass_flow_limit(vm, tw, start)[0] - lim) < 1e-5


@pytest.mark.slow
def test_mass_flow_limit_smooth_in_delta_and_agrees_with_shooting():
    # Before the adaptive grid: 0.943 (80) -> 0.78 (85) -> 0.245 (88) on 20 nodes.
    deltas = [70.0, 76.0, 82.0, DELTA_MAX_DEG]
    limits = [mass_flow_limit(make_material("mn", delta_deg=d), TW30) for d in deltas]
    rate = np.diff(limits) / np.diff(deltas)
    assert np.all(rate > 0), limits  # monotone
    assert np.all(np.diff(rate) < 0), limits  # smooth: increments shrink towards 90 deg
    # Independent check: the shooting trajectory that first touches Trr = Ttt, started
    # from the collocation's axis stress at a wall friction below the limit.
    for d, lim in zip(deltas, limits):
        if d not in (70.0, 82.0):
            continue
        m = make_material("mn", delta_deg=d)
        start = float(solve_radial(m, TW30, lim - 0.01).at(0.0)["T_rr"])
        mu_shoot, _ = shooting_mass_flow_limit(m, TW30, start)
        assert abs(mu_shoot - lim) < 1e-5, (d, mu_shoot, lim)


def test_flow_rate_one_dimensional_and_polar_quadratures_agree(fig1):
    """Q = -2 pi int V_r sin(theta) (the radial solution's own integral) is the
    section integral of -v3 on x3 = 1, evaluated independently on a polar grid."""
    from fem_hopper.geometry.shapes import Cone
    from fem_hopper.solution import polar_flow_rate

    Q = fig1.flow_rate()
    assert Q > 0
    cone = Cone(math.degrees(fig1.theta_w))
    assert polar_flow_rate(fig1, cone, n_rho=64) == pytest.approx(Q, rel=1e-12)


def _synthetic_solution(D_coef, n=20):
    """A von Mises 'solution' with ``T_rr = 1``, ``T_tt = T_pp = 1 + D(x)``, no shear."""
    from fem_hopper.radial import RadialSolution

    size = 2 * n
    pad = (lambda c: np.pad(np.asarray(c, dtype=float), (0, size - len(c))))
    coef = {"T_rr": pad([1.0]), "T_rt": pad([0.0]), "T_tt": pad([1.0]) + pad(D_coef),
            "T_pp": pad([1.0]) + pad(D_coef), "log_speed": pad([0.0])}
    return RadialSolution(make_material("vm", delta_deg=30.0), TW30, 0.0, coef, {"n": n})


def test_physical_check_finds_a_dip_between_samples():
    # T_tt - T_rr = (x - x*)^2 - 1e-4 with x* halfway between two of the 2n + 1 samples:
    # positive at every sample, negative around x*.  The Markov bound cannot prove it
    # positive, so the check must locate the dip on the series.
    from numpy.polynomial import chebyshev as cheb

    from fem_hopper.radial.collocation import _check_physical, _no_sign_change

    n = 20
    x_star = (13 + 0.5) / (2 * n)
    D = cheb.poly2cheb([x_star**2 - 1e-4, -2 * x_star, 1.0])
    samples = np.linspace(0.0, 1.0, 2 * n + 1)
    assert np.all(cheb.chebval(samples, D) > 0)
    assert not _no_sign_change(D, cheb.chebval(samples, D), 1.0 / (2 * n))
    assert _check_physical(_synthetic_solution(D, n)) == "not the passive branch (T_tt <= T_rr between samples)"
    # Lifted clear of zero, the same profile is proved positive without the search.
    D_up = cheb.poly2cheb([x_star**2 + 0.1, -2 * x_star, 1.0])
    assert _no_sign_change(D_up, cheb.chebval(samples, D_up), 1.0 / (2 * n))
    assert _check_physical(_synthetic_solution(D_up, n)) == ""


def test_physical_check_proves_the_fig1_profile_between_samples(fig1):
    from fem_hopper.radial.collocation import _no_sign_change

    n = fig1.info["n"]
    x = np.linspace(0.0, 1.0, 2 * n + 1)
    f = fig1.at(x * fig1.theta_w)
    c = fig1.coefficients
    assert _no_sign_change(c["T_tt"] - c["T_rr"], f["T_tt"] - f["T_rr"], 1.0 / (2 * n))


@pytest.mark.parametrize("model", ["vm", "mn"])
def test_structural_zero_gives_the_relations_of_real_zeros(model):
    # The solver evaluates the laws with an exact structural zero in the four vanishing
    # entries (fewer array operations); the values must be those of real zeros, on
    # complex arrays (the complex step) and on floats (shooting).
    from fem_hopper.radial.relations import ZERO, reduced_tensor, solver_relations

    m = make_material(model, delta_deg=40.0)
    rng = np.random.default_rng(3)
    Trr, Ttt, Tpp = (1.0 + rng.random(9) + 1e-3j * rng.random(9) for _ in range(3))
    Trt = -0.3 * rng.random(9) + 0j
    for args in ((Trr, Trt, Ttt, Tpp), (1.0, -0.2, 2.0, 1.5)):
        flow, yld = reduced_relations(m, *args)
        factor = m.polynomial_factor(reduced_tensor(*args))
        flow_z, yld_z = solver_relations(m, *args)
        assert np.allclose(flow_z, flow, rtol=1e-15, atol=0)
        assert np.allclose(yld_z, yld / factor, rtol=1e-14, atol=0)
    assert 2.0 * ZERO is ZERO and ZERO + Trr is Trr and np.array_equal(ZERO - Trr, -Trr)
