"""The Chebyshev-Fourier reference solver (fem_hopper.spectral).

Checked against the independent radial solver (cone, also through the full 2-D
machinery), for geometric convergence on the paper's p = 20 square, for the size of
the discrete residual, for independence of the symmetry reduction, for the tilted
cone, and for its error handling.  Sizes are small; the slow studies are in
``bench/bench_spectral.py``.
"""

import math

import numpy as np
import pytest

from fem_hopper import post
from fem_hopper.errors import ConvergenceError, InputError
from fem_hopper.frames import gravity_vector
from fem_hopper.geometry.shapes import Cone, Nozzle, PNorm, PolarShape
from fem_hopper.materials import make_material
from fem_hopper.radial import solve_radial
from fem_hopper.scene import scene_from_dict
from fem_hopper.spectral import SpectralSolution, solve_scene, solve_spectral
from fem_hopper.spectral import collocation as col
from fem_hopper.spectral.equations import FIELDS, spherical_tensor

LAWS = ("vm", "mn")
THETA_W = 30.0
MU_W = 0.3


def _probes(theta_w_deg, n=12, seed=1):
    """Points of the plane x3 = 1 inside the cone, the axis and the wall included."""
    rng = np.random.default_rng(seed)
    R = math.tan(math.radians(theta_w_deg))
    rad = R * np.concatenate([[0.0, 1.0, 0.5], np.sqrt(rng.uniform(0, 1, n))])
    phi = np.concatenate([[0.0, 0.3, -2.0], rng.uniform(-np.pi, np.pi, n)])
    return rad * np.cos(phi), rad * np.sin(phi)


def _max_errors(sol, ref, X, Y):
    a, b = sol.evaluate(X, Y), ref.evaluate(X, Y)
    P = lambda f: np.trace(f["T"], axis1=-2, axis2=-1) / 3.0  # noqa: E731
    return np.max(np.abs(P(a) - P(b))), np.max(np.abs(a["v"] - b["v"])), np.max(np.abs(a["T"] - b["T"]))


# -- collocation building blocks ----------------------------------------------------------
def test_chebyshev_radau_differentiation_and_pole_extrapolation():
    x = col.radau_nodes(26)
    assert x[0] == 1.0 and x.min() > -1.0
    w = col.barycentric_weights(x)
    f = np.exp(np.sin(2 * x))
    D = col.differentiation_matrix(x, w)
    assert np.max(np.abs(D @ f - 2 * np.cos(2 * x) * f)) < 1e-7
    B = col.barycentric_matrix(x, w, np.array([-1.0, 0.123]))
    assert np.max(np.abs(B @ f - np.exp(np.sin(2 * np.array([-1.0, 0.123]))))) < 1e-8
    V = col.chebyshev_vandermonde(x, 26)
    assert np.allclose(V[:, 3], 4 * x**3 - 3 * x)
    a = np.linalg.solve(V, f)  # Chebyshev coefficients: geometric decay of an entire function
    assert abs(a[-1]) < 1e-9 and np.max(np.abs(V @ a - f)) < 1e-13


def test_fourier_parity_matrices_match_full_grid():
    m, period = 11, 2 * np.pi
    t = col.fourier_nodes(m, period)
    D = col.fourier_differentiation(m, period)
    f = np.cos(3 * t) + np.sin(2 * t)
    assert np.max(np.abs(D @ f - (-3 * np.sin(3 * t) + 2 * np.cos(2 * t)))) < 1e-12
    F = col.trigonometric_matrix(m, period, np.array([0.3, -2.9]))
    exact = np.array([np.cos(0.9) + np.sin(0.6), np.cos(-8.7) + np.sin(-5.8)])
    assert np.max(np.abs(F @ f - exact)) < 1e-12
    even, odd = np.cos(2 * t), np.sin(3 * t)
    c = (m - 1) // 2
    assert np.allclose(col.parity_extension(m, 1) @ even[c:], even)
    assert np.allclose(col.parity_extension(m, -1) @ odd[c + 1:], odd)
    amap = col.AzimuthMap(4, 2.5)
    tau = np.linspace(-4, 4, 101)
    assert np.max(np.abs(amap.tau(amap.phi(tau)) - tau)) < 1e-13
    assert np.allclose(amap.phi(-tau), -amap.phi(tau))


def test_segment_map_is_flat_at_the_breaks_and_odd():
    nz = Nozzle(30.0)
    breaks = [-nz.phi_1, -nz.phi_2, nz.phi_2, nz.phi_1]
    m = 29
    smap = col.SegmentMap(breaks, n_nodes=m)
    tau = np.linspace(-7.0, 7.0, 1001)
    assert np.max(np.abs(smap.tau(smap.phi(tau)) - tau)) < 1e-8
    assert np.max(np.abs(smap.phi(-tau) + smap.phi(tau))) < 1e-13  # mirror kept
    assert np.all(np.diff(smap.phi(tau)) > 0)
    h = 1e-6
    assert np.max(np.abs((smap.phi(tau + h) - smap.phi(tau - h)) / (2 * h) - smap.dphi(tau))) < 1e-6
    tau_b = smap.tau_breaks
    assert np.max(np.abs(smap.phi(tau_b) - np.sort(breaks))) < 1e-12 and np.max(smap.dphi(tau_b)) < 1e-12
    assert np.max(np.abs(smap.tau(np.sort(breaks)) - tau_b)) < 1e-4  # cube-root sensitive there
    # The tau breaks sit half-way between Fourier nodes (phi' never tiny at a node).
    nodes = col.fourier_nodes(m, 2 * np.pi)
    gap = np.min(np.abs(nodes[:, None] - tau_b[None, :]), axis=0) / (2 * np.pi / m)
    assert np.allclose(gap, 0.5)


# -- p = 2 against the radial solution ------------------------------------------------------
@pytest.mark.parametrize("law", LAWS)
def test_cone_reproduces_radial_solution(law):
    mat = make_material(law, delta_deg=30.0)
    ref = solve_radial(mat, math.radians(THETA_W), MU_W)
    sol = solve_spectral(Cone(THETA_W), mat, MU_W, n_theta=28)
    assert isinstance(sol, SpectralSolution) and sol.info["symmetry"]["reduction"] == "axisymmetric"
    eP, ev, eT = _max_errors(sol, ref, *_probes(THETA_W))
    assert eP < 1e-9 and ev < 1e-9 and eT < 1e-9
    X, Y = _probes(THETA_W)
    a, b = sol.evaluate(X, Y)["L"], ref.evaluate(X, Y)["L"]
    assert np.max(np.abs(a - b) / np.abs(b)) < 1e-9


@pytest.mark.parametrize("law", LAWS)
def test_pnorm2_through_full_2d_machinery_reproduces_radial(law):
    """PNorm(p=2) with the symmetry switched off: every Fourier mode is in the system."""
    mat = make_material(law, delta_deg=30.0)
    ref = solve_radial(mat, math.radians(THETA_W), MU_W)
    sol = solve_spectral(PNorm(THETA_W, 2), mat, MU_W, n_theta=26, n_phi=7, symmetry="none",
                         estimate=False)
    assert sol.info["symmetry"]["reduction"] == "none" and sol.info["n_phi"] == 7
    eP, ev, eT = _max_errors(sol, ref, *_probes(THETA_W))
    assert eP < 1e-9 and ev < 1e-9 and eT < 1e-9
    th, ph = np.meshgrid(np.linspace(0, math.radians(THETA_W), 9), np.linspace(-np.pi, np.pi, 13))
    assert np.max(np.abs(sol.spherical_fields(th, ph)["V_p"])) < 1e-9
    assert np.max(np.abs(post.sample_polar(sol, PNorm(THETA_W, 2), n_rho=9, n_phi=13)["psi"])) < 1e-9


@pytest.mark.parametrize("law", LAWS)
def test_chebyshev_convergence_in_the_cone_is_geometric(law):
    """Theory (docs/equations.md 8.1): geometric decay in N, fitted over four levels."""
    mat = make_material(law, delta_deg=30.0)
    ref = solve_radial(mat, math.radians(THETA_W), MU_W)
    ns = np.array([6, 9, 12, 15])
    err = np.array([_max_errors(solve_spectral(Cone(THETA_W), mat, MU_W, n_theta=n, estimate=False), ref,
                                *_probes(THETA_W))[0] for n in ns])
    rate = -np.polyfit(ns, np.log(err), 1)[0]
    assert rate > 1.0, (err, rate)  # error ~ exp(-rate n)
    assert np.all(np.diff(np.log(err)) < 0)


# -- the p = 20 square ----------------------------------------------------------------------
SQUARE_PROBES = np.array([[0.0, 0.0], [0.2, 0.1], [0.4, 0.0], [0.3, 0.3], [0.45, 0.3]])


def _square_P(sol):
    f = sol.evaluate(SQUARE_PROBES[:, 0], SQUARE_PROBES[:, 1])
    return np.trace(f["T"], axis1=-2, axis2=-1) / 3.0


@pytest.mark.parametrize("law", LAWS)
def test_square_p20_converges_geometrically(law):
    """Probe values settle geometrically as (N, M) grow (grid sequencing keeps it quick)."""
    mat = make_material(law, delta_deg=30.0)
    shape = PNorm(THETA_W, 20)
    levels = [(8, 11), (11, 17), (14, 23), (17, 29)]
    values, prev, paths = [], None, []
    for n, m in levels:
        prev = solve_spectral(shape, mat, MU_W, n_theta=n, n_phi=m, initial=prev, estimate=False)
        assert prev.info["residual_norm"] < 1e-10
        values.append(_square_P(prev))
        paths.append(prev.info["continuation"])
    diffs = np.array([np.max(np.abs(values[k + 1] - values[k])) for k in range(len(values) - 1)])
    # Geometric: every refinement (about 3 more nodes in N, 6 in M) gains a factor
    # >= 5, and the finest change is small.
    assert np.all(diffs[1:] < diffs[:-1] / 5.0), diffs
    assert diffs[-1] < 1.5e-4, diffs
    # The coarsest level was reached by continuation in p from the cone, the others
    # directly from the interpolated coarser solution.
    assert [step["parameter"] for step in paths[0]][-1] == "p" and paths[0][-1]["values"][-1] == 20.0
    assert all(path == [] for path in paths[1:])


@pytest.mark.parametrize("law", LAWS)
def test_square_p20_rotation_and_mirror_reductions_agree(law):
    """On p = 20 itself: the quarter period with mirror parity (auto) and without it
    (rotation only, twice the azimuth unknowns) give the same discrete solution."""
    mat = make_material(law, delta_deg=30.0)
    shape = PNorm(THETA_W, 20)
    auto = solve_spectral(shape, mat, MU_W, n_theta=8, n_phi=11, estimate=False)
    rot = solve_spectral(shape, mat, MU_W, n_theta=8, n_phi=11, symmetry="rotation", initial=auto,
                         estimate=False)
    assert auto.info["symmetry"]["reduction"] == "rotation+mirror"
    assert rot.info["symmetry"]["reduction"] == "rotation" and rot.info["unknowns"] > auto.info["unknowns"]
    assert rot.info["residual_norm"] < 1e-10
    X, Y = 0.9 * SQUARE_PROBES[:, 0], 0.9 * SQUARE_PROBES[:, 1]
    eP, ev, eT = _max_errors(auto, rot, np.concatenate([X, -Y]), np.concatenate([Y, X]))
    assert eP < 1e-10 and ev < 1e-10 and eT < 1e-10
    # Fields off the mirror line: the rotation-only grid carries the odd fields freely,
    # and still finds them odd.
    s_, ph = np.meshgrid(np.linspace(0, 1, 7), np.linspace(-np.pi, np.pi, 33), indexing="ij")
    vp = rot.spherical_fields(s_ * shape.C(ph), ph)["V_p"].reshape(s_.shape)
    assert np.max(np.abs(vp + vp[:, ::-1])) < 1e-10


# -- the nozzle (C^1 wall: curvature jumps at four tangent points) ----------------------------
NOZZLE_PROBES = np.array([[0.0, 0.0], [0.3, 0.1], [-0.3, 0.2], [0.7, 0.05], [0.2, 0.45],
                          [-0.5, -0.2], [0.9, 0.1]]) * math.tan(math.radians(30.0))


def _nozzle_P(sol):
    f = sol.evaluate(NOZZLE_PROBES[:, 0], NOZZLE_PROBES[:, 1])
    return np.trace(f["T"], axis1=-2, axis2=-1) / 3.0


def test_nozzle_converges_with_the_tangent_point_map():
    """The map flat at the tangent points: successive differences shrink fast, and at
    equal size it is far closer to the finest solution than plain Fourier."""
    mat = make_material("vm", delta_deg=30.0)
    shape = Nozzle(30.0)
    levels = [(10, 21), (14, 29), (18, 41)]
    values, prev = [], None
    for n, m in levels:
        prev = solve_spectral(shape, mat, MU_W, n_theta=n, n_phi=m, initial=prev, estimate=False)
        assert prev.info["residual_norm"] < 1e-10 and len(prev.info["phi_breaks"]) == 4
        values.append(_nozzle_P(prev))
    diffs = np.array([np.max(np.abs(values[k + 1] - values[k])) for k in range(2)])
    assert diffs[1] < diffs[0] / 3.0 and diffs[1] < 1e-3, diffs
    plain = solve_spectral(shape, mat, MU_W, n_theta=14, n_phi=29, initial=prev, phi_stretch=1.0,
                           estimate=False)
    assert plain.info["phi_breaks"] == []
    err_plain = np.max(np.abs(_nozzle_P(plain) - values[-1]))
    err_map = np.max(np.abs(values[1] - values[-1]))
    assert err_plain > 5.0 * err_map, (err_plain, err_map)


# -- discrete residual, reductions ------------------------------------------------------------
def test_symmetry_reductions_agree():
    """The rotation+mirror reduction solves a quarter of the unknowns of the rotation-only
    one; both are the same discrete solution (the reductions are exact)."""
    mat = make_material("mn", delta_deg=30.0)
    shape = PNorm(THETA_W, 4)
    auto = solve_spectral(shape, mat, MU_W, n_theta=12, n_phi=9, estimate=False)
    rot = solve_spectral(shape, mat, MU_W, n_theta=12, n_phi=9, symmetry="rotation", estimate=False)
    assert auto.info["symmetry"]["reduction"] == "rotation+mirror"
    assert rot.info["unknowns"] > auto.info["unknowns"]
    assert auto.info["residual_norm"] < 1e-10 and rot.info["residual_norm"] < 1e-10
    X, Y = _probes(THETA_W, seed=3)
    X, Y = 0.8 * X, 0.8 * Y
    eP, ev, eT = _max_errors(auto, rot, X, Y)
    assert eP < 1e-10 and ev < 1e-10 and eT < 1e-10


def _problem(sol):
    from fem_hopper.spectral.scene import Problem
    ref = solve_radial(sol.material, sol.shape.mean_half_angle, sol.mu_w)
    return Problem(sol.material, sol.mu_w, sol.shape.C, sol.shape.dC, sol.gravity,
                   float(ref.at(np.array([0.0]))["P"][0]))


@pytest.mark.parametrize("law", LAWS)
def test_tilted_cone_breaks_axisymmetry(law):
    """Fig. 6 scene: theta_w = 24, mu = 0.42, mu_w = 0.34, tilt 8 degrees."""
    mat = make_material(law, mu=0.42)
    g = gravity_vector(8.0)
    mirror = solve_spectral(Cone(24.0), mat, 0.34, g, n_theta=14, n_phi=9, estimate=False)
    full = solve_spectral(Cone(24.0), mat, 0.34, g, n_theta=14, n_phi=9, symmetry="none", estimate=False)
    assert mirror.info["symmetry"]["reduction"] == "mirror"
    assert full.info["residual_norm"] < 1e-10 and mirror.info["residual_norm"] < 1e-10
    X, Y = _probes(24.0, seed=5)
    eP, ev, _ = _max_errors(mirror, full, X, Y)
    assert eP < 1e-10 and ev < 1e-10
    th = math.radians(24.0)
    phi = np.array([0.0, math.pi / 2, math.pi - 1e-12, -math.pi / 2])
    w = mirror.spherical_fields(np.full(4, th), phi)
    # The wall at phi = 0 is 8 degrees steeper than the one at phi = pi: it flows faster.
    assert w["V_r"][0] < w["V_r"][2] < 0
    # Secondary flow: V_phi odd in phi, clearly nonzero at the side walls.
    assert abs(w["V_p"][1]) > 1e-4 and abs(w["V_p"][1] + w["V_p"][3]) < 1e-10
    # Untilted, the same solver returns an axisymmetric flow.
    straight = solve_spectral(Cone(24.0), mat, 0.34, gravity_vector(0.0), n_theta=14, n_phi=9,
                              symmetry="mirror", estimate=False)
    th, ph = np.meshgrid(np.linspace(0, math.radians(24.0), 7), np.linspace(-np.pi, np.pi, 9))
    assert np.max(np.abs(straight.spherical_fields(th, ph)["V_p"])) < 1e-10


def test_tilted_cone_secondary_cell_is_linear_in_tilt_with_law_dependent_sense():
    """Small-tilt structure of the secondary flow in the Fig. 6 cone.

    The cross-section flow is divergence-free on the sphere and V_phi vanishes on the
    mirror plane, so the stream function is zero on the axis and on the wall: the net
    azimuthal flux ``int_0^theta_w V_phi dtheta`` through every meridian is zero (one
    closed cell per half, V_phi changes sign along theta).  V_phi is linear in the tilt
    for small tilts.  Its sense is the law's: eq. (26) gives
    ``3 V_phi = dVr/dphi / sin(theta) + 2 lambda A_rphi``, a near cancellation of the
    differential descent (positive) and the plastic shear (negative); at the wall the
    shear wins for von Mises (flow towards the steeper side phi = 0), the descent for
    Matsuoka-Nakai (towards the shallow side).
    """
    th_w = math.radians(24.0)
    theta = np.linspace(0.0, th_w, 201)
    phi = np.full(theta.size, math.pi / 2)
    wall = {}
    for law in LAWS:
        mat = make_material(law, mu=0.42)
        one = solve_spectral(Cone(24.0), mat, 0.34, gravity_vector(1.0), n_theta=12, n_phi=9,
                             estimate=False)
        two = solve_spectral(Cone(24.0), mat, 0.34, gravity_vector(2.0), n_theta=12, n_phi=9,
                             initial=one, estimate=False)
        v1 = one.spherical_fields(theta, phi)["V_p"]
        v2 = two.spherical_fields(theta, phi)["V_p"]
        # Stream function (41) at the axis = the net flux through the meridian phi = 90
        # (post integrates it along the rays from the wall; column 12 of 16 is phi = 90).
        psi = post.sample_polar(one, Cone(24.0), n_rho=201, n_phi=16)["psi"][:, 12]
        # (zero up to the discretisation error: continuity holds at the nodes only)
        assert abs(psi[0]) < 1e-3 * np.max(np.abs(psi)), (psi[0], np.max(np.abs(psi)))
        assert v1.max() > 0 > v1.min()
        assert np.max(np.abs(v2 - 2.0 * v1)) < 0.02 * np.max(np.abs(v2))
        wall[law] = v1[-1]
        # eq. (26) at the wall point, with the material's flow direction
        h = 1e-5
        f = one.spherical_fields(theta[-1:], phi[-1:])
        dVr = (one.spherical_fields(theta[-1:], phi[-1:] + h)["V_r"]
               - one.spherical_fields(theta[-1:], phi[-1:] - h)["V_r"]) / (2 * h)
        A_rp = mat.flow_direction(spherical_tensor([f[k] for k in FIELDS]))[0][2]
        descent, shear = dVr / math.sin(th_w), 2.0 * f["L"] * A_rp
        assert abs(3.0 * f["V_p"] - descent - shear) < 1e-6 * abs(descent)
        assert descent > 0 > shear
    assert wall["vm"] < 0 < wall["mn"]


# -- outputs -----------------------------------------------------------------------------------
def test_post_fields_and_stream_function_of_a_spectral_solution():
    """The derived fields of fem_hopper.post on a spectral solution (the solution itself
    only interpolates): psi vanishes on the wall, is odd under the mirror and is the
    integral (41) of V_phi; the secondary flow is small; the wall is compressed."""
    mat = make_material("mn", delta_deg=30.0)
    shape = PNorm(THETA_W, 4)
    sol = solve_spectral(shape, mat, MU_W, n_theta=12, n_phi=9, estimate=False)
    g = post.sample_polar(sol, shape, n_rho=201, n_phi=40, inset=0.0)
    assert abs(sol.evaluate(np.zeros(1), np.zeros(1))["v"][0, 2] + 1.0) < 1e-12
    assert np.max(np.abs(g["psi"][-1])) < 1e-15  # zero on the wall
    # phi = -pi + k pi / 20: column k mirrors column 40 - k
    assert np.max(np.abs(g["psi"][:, 1:] + g["psi"][:, :0:-1])) < 1e-12
    assert np.max(np.abs(g["psi"])) > 1e-6
    assert 0 < np.max(g["secondary_speed"]) < 0.1 * np.max(np.abs(g["V_z"]))
    assert np.all(post.sample_wall(sol, shape, n=64)["normal_stress"] > 0)
    # eq. (41): psi = int_theta^C(phi) V~_phi dtheta' (Gauss-Legendre along the ray)
    xg, wg = np.polynomial.legendre.leggauss(40)
    for i, j in ((100, 3), (150, 7), (180, 13)):
        th0, phi = math.atan(math.hypot(g["X"][i, j], g["Y"][i, j])), -np.pi + j * np.pi / 20
        C = float(shape.C(np.array([phi]))[0])
        th = th0 + (C - th0) * 0.5 * (xg + 1)
        psi41 = 0.5 * (C - th0) * np.sum(wg * sol.spherical_fields(th, np.full(40, phi))["V_p"])
        assert abs(g["psi"][i, j] - psi41) < 1e-3 * np.max(np.abs(g["psi"])), (g["psi"][i, j], psi41)


def test_scene_runner_and_probe_outside():
    scene = scene_from_dict({"hopper": {"shape": "cone", "theta_w_deg": 30.0},
                             "material": {"model": "vm"},
                             "spectral": {"n_theta": 20},
                             "output": {"probes": [[0.0, 0.0], [0.1, 0.2]]}})
    sol = solve_scene(scene)
    rec = sol.probes(scene.probes())
    assert abs(rec[0]["v"][2] + 1.0) < 1e-12 and abs(rec[0]["P"] - 0.2180992293) < 1e-9
    bad = scene_from_dict({"hopper": {"shape": "cone", "theta_w_deg": 30.0},
                           "output": {"probes": [[2.0, 0.0]]}})
    with pytest.raises(InputError, match="output.probes"):
        solve_scene(bad)


# -- bad input ------------------------------------------------------------------------------------
def test_bad_input_raises_input_error():
    mat = make_material("mn", delta_deg=30.0)
    with pytest.raises(InputError, match="n_phi"):
        solve_spectral(PNorm(THETA_W, 4), mat, MU_W, n_phi=8)
    with pytest.raises(InputError, match="n_theta"):
        solve_spectral(Cone(THETA_W), mat, MU_W, n_theta=2)
    with pytest.raises(InputError, match="mu_w"):
        solve_spectral(Cone(THETA_W), mat, -0.1)
    with pytest.raises(InputError, match="mirror"):
        solve_spectral(PolarShape(lambda p: 0.5 + 0.05 * np.sin(p)), mat, MU_W, symmetry="mirror")
    with pytest.raises(InputError, match="hopper"):
        solve_spectral(PolarShape(lambda p: 0.5 + 0.1 * np.tan(p)), mat, MU_W)
    with pytest.raises(InputError, match="phi_stretch"):
        solve_spectral(PNorm(THETA_W, 20), mat, MU_W, phi_stretch=0.5)
    with pytest.raises(InputError, match="spectral.n_phi"):
        scene_from_dict({"spectral": {"n_phi": 10}})


def test_no_convergence_raises_convergence_error():
    mat = make_material("mn", delta_deg=30.0)
    with pytest.raises(ConvergenceError):
        solve_spectral(PNorm(THETA_W, 20), mat, MU_W, n_theta=8, n_phi=7, max_iterations=1,
                       continuation=False)


def test_physical_checks_reject_unphysical_states():
    from fem_hopper.spectral.solver import check_physical
    mat = make_material("mn", delta_deg=30.0)
    sol = solve_spectral(Cone(THETA_W), mat, MU_W, n_theta=12, estimate=False)
    d, problem = sol._disc, _problem(sol)
    factor = mat.polynomial_factor
    assert check_physical(d, problem, sol.u, factor) == ""
    n = d.N  # axisymmetric grid: fields Trr, Trt, Ttt, Tpp, Vr, Vt, L of n values each
    blocks = {f: slice(k * n, (k + 1) * n) for k, f in enumerate(d.fields)}
    u = sol.u.copy()
    u[:4 * n] *= -1.0  # compression turned into tension
    assert "positive definite" in check_physical(d, problem, u, factor)
    u = sol.u.copy()
    u[blocks["L"]] *= -1.0
    assert "multiplier" in check_physical(d, problem, u, factor)
    u = sol.u.copy()
    u[blocks["T_rt"]] *= -1.0  # wall shear along the slip instead of against it
    assert "friction" in check_physical(d, problem, u, factor)


# -- grids too coarse for the scene ---------------------------------------------------------------
def test_degenerate_grids_are_refused():
    """n_phi = 1 on the square would solve the cone (P +8.5 %, Q +26 %): refused, with the
    minimum in a one-line message; the coarsest accepted grid is flagged unresolved."""
    from fem_hopper.spectral.scene import minimum_grid
    square = {"hopper": {"shape": "pnorm", "p": 20.0, "theta_w_deg": THETA_W},
              "solver": {"method": "spectral"}}
    n_min, m_min = minimum_grid(PNorm(THETA_W, 20), make_material("mn", delta_deg=30.0), MU_W)
    assert (n_min, m_min) == (6, 7)
    for key, value, minimum in (("n_phi", 1, m_min), ("n_phi", m_min - 2, m_min), ("n_theta", 5, n_min)):
        scene = scene_from_dict({**square, "spectral": {key: value}})
        with pytest.raises(InputError) as exc:
            solve_scene(scene)
        msg = str(exc.value)
        assert msg.startswith(f"spectral.{key} = {value}:") and f"{key} >= {minimum}" in msg
        assert "\n" not in msg
    # symmetry "none" needs four times the nodes of the quarter period
    assert minimum_grid(PNorm(THETA_W, 20), make_material("mn", delta_deg=30.0), MU_W,
                        symmetry="none")[1] >= 4 * m_min - 4
    # a tilted cone needs the first harmonic; the vertical cone only the axisymmetric grid
    assert minimum_grid(Cone(24.0), make_material("mn", mu=0.42), 0.34, gravity_vector(8.0))[1] == 3
    assert minimum_grid(Cone(24.0), make_material("mn", mu=0.42), 0.34)[1] == 1
    coarse = solve_spectral(PNorm(THETA_W, 20), make_material("mn", delta_deg=30.0), MU_W,
                            n_theta=n_min, n_phi=m_min)
    acc = coarse.info["accuracy"]
    assert not acc["resolved"] and max(acc["P"], acc["v"], acc["wall_max"]) > 1e-2


# -- independence from the radial solver ----------------------------------------------------------
@pytest.mark.parametrize("law", LAWS)
def test_generic_guess_solves_the_cone_to_the_radial_solution(law):
    """From the radial guess the cone converges at once; from the generic guess (material
    only) Newton really solves, and lands on the radial solution."""
    scene = scene_from_dict({"hopper": {"shape": "cone", "theta_w_deg": THETA_W},
                             "material": {"model": law, "delta_deg": 30.0, "mu_w": MU_W},
                             "solver": {"method": "spectral"},
                             "spectral": {"n_theta": 28, "guess": "generic"}})
    generic = solve_scene(scene)
    radial_start = solve_spectral(Cone(THETA_W), scene.material(), MU_W, n_theta=28, estimate=False)
    assert generic.info["guess"] == "generic" and generic.info["newton_iterations_finest"] >= 3
    assert radial_start.info["newton_iterations"] <= 1
    ref = solve_radial(scene.material(), math.radians(THETA_W), MU_W)
    eP, ev, eT = _max_errors(generic, ref, *_probes(THETA_W))
    assert eP < 1e-10 and ev < 1e-10 and eT < 1e-10, (eP, ev, eT)
