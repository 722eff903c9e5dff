"""Finite-element solver: cone against the radial solution, h-convergence, checks, errors.

The cone tests use the exact radial solution as reference.  Convergence classes
(scikit-fem style) fit the L2 rates of the mean stress P and of the velocity over a
fixed sequence of meshes and assert them within 0.1 of the rates stated for the
formulation (``fem_hopper/fem/forms.py``), plus a bound on the finest error.
"""

import logging
import math

import numpy as np
import pytest

pytest.importorskip("dolfinx")

from fem_hopper.errors import ConvergenceError, InputError  # noqa: E402
from fem_hopper.fem import solve_fe  # noqa: E402
from fem_hopper.fem.options import DEFAULT_DEGREE, DEFAULT_MESH_SIZE, geometry_order  # noqa: E402
from fem_hopper.fem.petsc_options import parse_petsc_options  # noqa: E402
from fem_hopper.geometry.shapes import Cone  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import solve_radial  # noqa: E402

logging.getLogger("ffcx").setLevel(logging.WARNING)
logging.getLogger("UFL").setLevel(logging.WARNING)

THETA_W, MU_W, DELTA = 30.0, 0.3, 30.0
PROBES = np.array([[0.0, 0.0], [0.2, 0.1], [-0.3, 0.2], [0.1, -0.4], [0.45, 0.0], [0.0, 0.5]])


@pytest.fixture(scope="module")
def radial():
    return {m: solve_radial(make_material(m, DELTA), math.radians(THETA_W), MU_W) for m in ("vm", "mn")}


def _l2_errors(sol, reference):
    """Relative L2 errors of P and v against the radial solution of the cone."""
    return sol.errors_against(lambda X, Y: reference.evaluate(X, Y, clamp=True))


# ---------------------------------------------------------------------------------
# Default resolution reproduces the radial solution
# ---------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["vm", "mn"])
def test_cone_default_resolution_matches_radial(model, radial):
    sol = solve_fe(Cone(THETA_W), make_material(model, DELTA), MU_W)
    assert sol.info["degree"] == DEFAULT_DEGREE and sol.info["mesh_size"] == DEFAULT_MESH_SIZE
    f = sol.evaluate(PROBES[:, 0], PROBES[:, 1])
    e = radial[model].evaluate(PROBES[:, 0], PROBES[:, 1])
    P = np.trace(f["T"], axis1=-2, axis2=-1) / 3
    P_ex = np.trace(e["T"], axis1=-2, axis2=-1) / 3
    assert np.max(np.abs(P / P_ex - 1)) <= 1e-4
    assert np.max(np.abs(f["v"] - e["v"])) <= 1e-4
    assert f["v"][0, 2] == pytest.approx(-1.0, abs=1e-12)  # the contract's normalisation
    # the full stress tensor and the multiplier, not only their trace
    assert np.max(np.abs(f["T"] - e["T"])) <= 1e-4 * np.max(np.abs(P_ex))
    assert np.max(np.abs(f["L"] / e["L"] - 1)) <= 1e-2
    info = sol.info
    for key in ("dofs", "newton_iterations", "mesh_seconds", "compile_seconds", "assemble_seconds",
                "solve_seconds", "residual_history"):
        assert key in info
    assert info["checks"]["min_stress_eigenvalue"] > 0 and info["checks"]["min_L"] > 0


# ---------------------------------------------------------------------------------
# h-convergence on the cone, both laws, and the error estimate's effectivity
# ---------------------------------------------------------------------------------
class _ConeConvergence:
    """Rates fitted over four mesh sizes against the theory of ``docs/equations.md``
    section 8 (lower bounds: ``k - 1/2`` for the stresses without the L2-stability
    hypothesis, ``k`` for the velocity), within 0.1, both laws; and at every size the
    estimate/true-error ratio of ``info["accuracy"]`` in [1/3, 3].  Subclasses change
    the element, the ladder and the finest-error bounds."""

    degree = None
    sizes = ()
    check_rates = True
    finest_stress = None
    finest_velocity = None
    #: the velocity estimate's effectivity is checked at the sizes whose true velocity
    #: error lies above this (the error the estimate cannot see: P4's cubic geometry)
    velocity_floor = 0.0

    @property
    def rate_degree(self):
        """The degree the theory's rates follow: the fields', or the geometry's where it
        is lower (P4 fields on cubic walls: ``fem.options.geometry_order``)."""
        return geometry_order(self.degree)

    @pytest.fixture(scope="class", params=["vm", "mn"])
    def study(self, request, radial):
        mat = make_material(request.param, DELTA)
        errors, estimates = [], []
        for h in self.sizes:
            sol = solve_fe(Cone(THETA_W), mat, MU_W, degree=self.degree, mesh_size=h,
                           symmetry="auto")
            errors.append(_l2_errors(sol, radial[request.param])[:2])
            estimates.append([sol.info["accuracy"][q] for q in ("P", "v")])
        return np.array(errors), np.array(estimates)

    def _rate(self, e):
        return np.polyfit(np.log(self.sizes), np.log(e), 1)[0]

    def test_stress_rate(self, study):
        errors = study[0][:, 0]
        if self.check_rates:
            assert self._rate(errors) >= self.rate_degree - 0.5 - 0.1
        assert errors[-1] <= self.finest_stress

    def test_velocity_rate(self, study):
        errors = study[0][:, 1]
        if self.check_rates:
            assert self._rate(errors) >= self.rate_degree - 0.1
        assert errors[-1] <= self.finest_velocity

    def test_estimate_is_honest(self, study):
        ratio = study[1] / study[0]
        checked = np.ones_like(ratio, dtype=bool)
        checked[:, 1] = study[0][:, 1] > self.velocity_floor
        assert checked[:, 0].all() and checked[:2, 1].all()  # the floor spares the fine end only
        assert np.all(ratio[checked] >= 1 / 3) and np.all(ratio[checked] <= 3), ratio


class TestConvergenceP1(_ConeConvergence):
    degree = 1
    sizes = (0.1, 0.05, 0.035)
    check_rates = False  # pre-asymptotic on these meshes (von Mises local rate 0.4)
    finest_stress, finest_velocity = 6e-2, 4e-1


class TestConvergenceP2(_ConeConvergence):
    degree = 2
    sizes = (0.1, 0.07, 0.05, 0.035)
    finest_stress, finest_velocity = 6e-4, 6e-4


class TestConvergenceP3(_ConeConvergence):
    degree = 3
    sizes = (0.1, 0.07, 0.05, 0.035)
    finest_stress, finest_velocity = 2e-5, 2e-6


class TestConvergenceP4(_ConeConvergence):
    """P4 fields on cubic geometry.  Measured (2026-12-24): P rates 3.49 (VM) and 3.24
    (MN), v 3.84 and 3.97, P effectivities 1.00-1.04.  The velocity error stops falling
    at about 1e-8 (VM 3.3e-8 -> 1.9e-8, MN 1.7e-8 -> 8.7e-9 from h = 0.05 to 0.035,
    the radial reference converged to 1e-15 there): the wall's cubic geometry, shared by
    the P5 companion, so the estimate cannot see it (effectivity 0.25 and 0.30 at h =
    0.035).  ``docs/equations.md`` section 8.2 states that floor."""
    degree = 4
    sizes = (0.1, 0.07, 0.05, 0.035)
    finest_stress, finest_velocity = 3e-7, 3e-8
    velocity_floor = 3e-8


# ---------------------------------------------------------------------------------
# Options, errors, continuation
# ---------------------------------------------------------------------------------
def test_petsc_options_parsing():
    assert parse_petsc_options("-snes_monitor -ksp_type gmres -ksp_rtol 1e-8 -x -1") == {
        "snes_monitor": "", "ksp_type": "gmres", "ksp_rtol": "1e-8", "x": "-1"}
    with pytest.raises(InputError, match="petsc_options"):
        parse_petsc_options("gmres")


@pytest.mark.parametrize("linear_solver", ["mumps", "iterative"])
def test_petsc_option_without_its_value(linear_solver):
    # PETSc ignores a valueless int/real option silently; its -help text gives the type
    from fem_hopper.fem.problem import DEFAULT_PETSC_OPTIONS

    defaults = dict(DEFAULT_PETSC_OPTIONS[linear_solver], snes_type="newtonls")
    for text, name in (("-snes_max_it", "snes_max_it"), ("-ksp_rtol", "ksp_rtol"),
                       ("-snes_monitor -snes_rtol", "snes_rtol"),
                       ("-snes_linesearch_max_it -snes_monitor", "snes_linesearch_max_it")):
        with pytest.raises(InputError, match=f"-{name} needs a value"):
            parse_petsc_options(text, defaults)
    if linear_solver == "mumps":  # read only when MUMPS factors: the probe factors a 1 x 1 matrix
        for name in ("mat_mumps_icntl_14", "mat_mumps_cntl_1"):
            with pytest.raises(InputError, match=f"-{name} needs a value"):
                parse_petsc_options(f"-snes_monitor -{name}", defaults)
        assert parse_petsc_options("-mat_mumps_icntl_14 50", defaults) == {"mat_mumps_icntl_14": "50"}
    flags = "-snes_monitor -ksp_monitor -snes_converged_reason -ksp_converged_reason -snes_view -snes_ksp_ew"
    assert parse_petsc_options(flags, defaults) == {f[1:]: "" for f in flags.split()}
    assert parse_petsc_options("-snes_max_it 3 -ksp_rtol 1e-6", defaults) == {
        "snes_max_it": "3", "ksp_rtol": "1e-6"}


def test_bad_input_names_the_key():
    mat = make_material("vm", DELTA)
    with pytest.raises(InputError, match="fe.degree"):
        solve_fe(Cone(THETA_W), mat, MU_W, degree=5)
    with pytest.raises(InputError, match="mu_w"):
        solve_fe(Cone(THETA_W), mat, -0.1)
    with pytest.raises(InputError, match="linear_solver"):
        solve_fe(Cone(THETA_W), mat, MU_W, degree=1, mesh_size=0.2, linear_solver="cg")


def test_no_convergence_is_reported():
    """One Newton step allowed and no continuation: a ConvergenceError naming SNES."""
    with pytest.raises(ConvergenceError, match="SNES reason"):
        solve_fe(Cone(THETA_W), make_material("vm", DELTA), MU_W, degree=1, mesh_size=0.1,
                 max_iterations=1, continuation=False, rtol=1e-14, atol=1e-30)


def test_iterative_and_trust_region_agree_with_direct(radial):
    """The scalable linear solver and the trust-region Newton reach the same solution."""
    mat = make_material("vm", DELTA)
    # the solvers, not the estimate; P2 (with P1 at h = 0.1, whose radial guess is far from
    # the discrete solution, the iterative linear solver's line search fails)
    kw = dict(degree=2, mesh_size=0.15, estimate=False)
    direct = solve_fe(Cone(THETA_W), mat, MU_W, **kw)
    iterative = solve_fe(Cone(THETA_W), mat, MU_W, linear_solver="iterative", **kw)
    trust = solve_fe(Cone(THETA_W), mat, MU_W, snes_type="newtontr", **kw)
    a = direct.evaluate(PROBES[:, 0], PROBES[:, 1])
    for other in (iterative, trust):
        b = other.evaluate(PROBES[:, 0], PROBES[:, 1])
        assert np.max(np.abs(a["T"] - b["T"])) < 1e-8
        assert np.max(np.abs(a["v"] - b["v"])) < 1e-8


def test_continuation_path_is_reported():
    """Direct Newton capped below what it needs: the globalised path takes over and is recorded."""
    sol = solve_fe(Cone(THETA_W), make_material("vm", DELTA), MU_W, degree=1, mesh_size=0.1,
                   max_iterations=3)
    path = sol.info["continuation"]
    assert len(path) > 1 and path[-1]["converged"] and not path[0]["converged"]


def test_point_outside_is_an_input_error():
    sol = solve_fe(Cone(THETA_W), make_material("vm", DELTA), MU_W, degree=1, mesh_size=0.2)
    with pytest.raises(InputError, match="outside"):
        sol.evaluate(np.array([1.0]), np.array([0.0]))


# ---------------------------------------------------------------------------------
# The paper's square against the independent spectral solver
# ---------------------------------------------------------------------------------
def test_square_default_resolution_matches_spectral():
    """p = 20 square, MN: FE at the default resolution within 1e-3 of the spectral answer.

    Probes up to 0.8 of the wall radius on 24 rays (the rounded corners included); the
    spectral reference (N = 20, M = 57) differs from N = 16, M = 41 by 5e-4, so it is
    accurate well below the tolerance.  Refinement studies: ``bench/bench_fe.py --square``.
    """
    from fem_hopper.geometry.shapes import PNorm
    from fem_hopper.spectral import solve_spectral

    shape, mat = PNorm(THETA_W, 20), make_material("mn", DELTA)
    phi = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    pts = [(0.0, 0.0)]
    for frac in (0.3, 0.6, 0.8):
        r = frac * shape.rho(phi)
        pts += list(zip(r * np.cos(phi), r * np.sin(phi)))
    pts = np.array(pts)
    spec = solve_spectral(shape, mat, MU_W, np.array([0.0, 0.0, -1.0]), n_theta=20, n_phi=57)
    sol = solve_fe(shape, mat, MU_W)
    f, e = sol.evaluate(pts[:, 0], pts[:, 1]), spec.evaluate(pts[:, 0], pts[:, 1])
    P, P_ref = (np.trace(a, axis1=-2, axis2=-1) / 3 for a in (f["T"], e["T"]))
    assert np.max(np.abs(P / P_ref - 1)) <= 1e-3
    assert np.max(np.abs(f["v"] - e["v"])) <= 1e-3
    assert sol.info["continuation"]  # the approximate guess goes through the globalised path


# ---------------------------------------------------------------------------------
# Evaluation just outside the curved mesh; output mesh
# ---------------------------------------------------------------------------------
def test_points_just_outside_the_curved_mesh_are_extrapolated():
    """p = 20 square, P2, h = 0.12: Gauss points at s = 0.9994 fall outside the P2 cells
    near the rounded corners; they are evaluated in the nearest cell, consistently with
    the field just inside, and the flow rate integrates.  Far points still fail."""
    from fem_hopper import compat
    from fem_hopper.solution import polar_flow_rate
    from fem_hopper.geometry.shapes import PNorm

    shape = PNorm(THETA_W, 20)
    sol = solve_fe(shape, make_material("mn", DELTA), MU_W, degree=2, mesh_size=0.12)
    phi = np.linspace(-np.pi, np.pi, 256, endpoint=False)  # polar_flow_rate's outer Gauss ring
    r = 0.5 * (np.polynomial.legendre.leggauss(48)[0][-1] + 1) * shape.rho(phi)
    pts = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.zeros_like(phi)])
    outside = compat.owned_colliding_cells(sol.mesh, sol._tree, pts) < 0
    assert outside.sum() >= 1  # the situation of the bug report exists on this mesh
    near, dist = compat.nearest_owned_cells(sol.mesh, pts[outside])
    assert np.all(dist > 0) and np.all(dist <= sol.snap_tolerances(near))
    f_out = sol.evaluate(pts[outside, 0], pts[outside, 1])
    inner = pts[outside] * (1 - 3 * dist / np.hypot(pts[outside, 0], pts[outside, 1]))[:, None]
    assert np.all(compat.owned_colliding_cells(sol.mesh, sol._tree, inner) >= 0)
    f_in = sol.evaluate(inner[:, 0], inner[:, 1])
    P_out, P_in = (np.trace(f["T"], axis1=-2, axis2=-1) / 3 for f in (f_out, f_in))
    assert np.all(np.isfinite(P_out)) and np.max(np.abs(P_out / P_in - 1)) < 1e-3
    # the reported failure: the polar quadrature's Gauss points; it agrees with the exact
    # integral of the discrete field (itself the bordered system's flux constraint)
    assert sol.flow_rate() == pytest.approx(sol.info["flow_rate"], rel=1e-10)
    assert polar_flow_rate(sol, shape) == pytest.approx(sol.flow_rate(), rel=2e-3)
    compiled = sol._flux_form  # compiled once per solution, not per call
    assert compiled is not None and sol.flow_rate() == sol.flow_rate() and sol._flux_form is compiled
    with pytest.raises(InputError, match="output.probes"):
        sol.evaluate(np.array([0.0, 0.7]), np.array([0.0, 0.7]))


def test_output_mesh_subdivides_cells_and_xdmf_matches_evaluate(tmp_path):
    """P2 cone: k^2 linear triangles per cell through the geometry nodes; the XDMF's P
    equals ``evaluate`` at the written points."""
    import h5py
    from fem_hopper.output.results import write_results
    from fem_hopper.scene import scene_from_dict

    scene = scene_from_dict({"units": {"bulk_density": 1600.0}, "solver": {"method": "fe"},
                             "output": {"fields": True, "figures": False, "wall": False}})
    sol = solve_fe(scene.shape(), scene.material(), scene.mu_w, degree=2, mesh_size=0.2)
    X, Y, tri = sol.output_points()
    cells = sol.info["cells"]
    assert tri.shape == (4 * cells, 3)
    assert len(X) == len(np.unique(tri)) == (sol.info["dofs"] - 1) // 10  # P2 nodes = geometry nodes
    # every sub-triangle is positively oriented with the same orientation, and the
    # sub-triangulation covers the curved mesh: areas sum to the mesh area
    e1 = np.column_stack([X[tri[:, 1]] - X[tri[:, 0]], Y[tri[:, 1]] - Y[tri[:, 0]]])
    e2 = np.column_stack([X[tri[:, 2]] - X[tri[:, 0]], Y[tri[:, 2]] - Y[tri[:, 0]]])
    area = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    assert np.all(area * np.sign(area[0]) > 0)
    # chords of half the length: a quarter of the vertex triangulation's area deficit
    from fem_hopper import compat

    exact = math.pi * math.tan(math.radians(THETA_W)) ** 2
    x = sol.mesh.geometry.x
    v = compat.cell_geometry_nodes(sol.mesh)[:, :3]
    e1, e2 = x[v[:, 1], :2] - x[v[:, 0], :2], x[v[:, 2], :2] - x[v[:, 0], :2]
    coarse = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    ratio = (exact - np.abs(area).sum()) / (exact - coarse)
    assert 0.2 < ratio < 0.3
    write_results(scene, {"mn": sol}, tmp_path / "out")
    with h5py.File(tmp_path / "out" / "fields_mn.h5") as h5:
        pts = h5["mesh/geometry"][...]
        topo = h5["mesh/topology"][...]
        P = h5["fields/P"][...]
    assert np.array_equal(topo, tri) and np.allclose(pts[:, 0], X) and np.allclose(pts[:, 1], Y)
    ref = sol.evaluate(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(P - np.trace(ref["T"], axis1=1, axis2=2) / 3)) < 1e-12


# ---------------------------------------------------------------------------------
# Symmetry reduction (sector meshes are not restrictions of a symmetric full mesh, so
# reduced and full solves agree to the discretisation error, not to rounding)
# ---------------------------------------------------------------------------------
def _random_points(shape, n=40, seed=1):
    rng = np.random.default_rng(seed)
    phi, s = rng.uniform(-np.pi, np.pi, n), rng.uniform(0.0, 0.9, n)
    r = s * shape.rho(phi)
    return r * np.cos(phi), r * np.sin(phi)


def _max_diff(a, b):
    return max(np.max(np.abs(a["T"] - b["T"])), np.max(np.abs(a["v"] - b["v"])))


def test_square_quarter_sector_converges_to_the_full_solve():
    """p = 4 square: solved on the sector 0 < phi < pi/2 (the subgroup of order 4 of its
    dihedral group of order 8, whose cuts meet the wall at the sides' middles, not at the
    corners: ``symmetry._cuts_off_the_far_wall``), reported everywhere; the reduced-full
    difference falls from P2 to P3 (h = 0.1) by more than 5x, to below 1e-3, and at P3 the discharge agrees to 1e-3 (at P2, h = 0.1
    both differ from the converged value by more than that)."""
    from fem_hopper.geometry.shapes import PNorm

    shape, mat = PNorm(THETA_W, 4), make_material("mn", DELTA)
    X, Y = _random_points(shape)
    diffs, rates = [], []
    for degree in (2, 3):
        full = solve_fe(shape, mat, MU_W, degree=degree, mesh_size=0.1)
        red = solve_fe(shape, mat, MU_W, degree=degree, mesh_size=0.1, symmetry="auto")
        assert red.info["symmetry"] == {"sector": [0.0, math.pi / 2], "order": 4}
        assert full.info["symmetry"] is None
        # a quarter of the area, plus the cut nodes and the refinement at the axis (the
        # sector corner: mesh_size / 4, graded, a large part of so coarse a mesh)
        assert red.info["dofs"] < 0.5 * full.info["dofs"]
        diffs.append(_max_diff(full.evaluate(X, Y), red.evaluate(X, Y)))
        rates.append((red.info["flow_rate"], full.info["flow_rate"]))
    assert diffs[1] < 1e-3 and diffs[0] > 5 * diffs[1]
    assert rates[1][0] == pytest.approx(rates[1][1], rel=1e-3)


@pytest.mark.parametrize("vertices_deg, radius, expected_deg", [
    ([45, 135, 225, 315], 1.0, (0, 90)),   # square: cuts at the sides' middles, not corners
    (list(range(0, 360, 60)), 1.0, (30, 90)),  # hexagon: likewise, sector 60 not 30
    ([90, 210, 330], 1.0, (30, 90)),       # triangle (odd): every line meets a corner
    ([0, 90, 180, 270], (2.0, 1.0), (0, 90)),  # rhombus: both cuts at corners, kept
], ids=["square", "hexagon", "triangle", "rhombus"])
def test_sector_cuts_avoid_the_outline_corners(vertices_deg, radius, expected_deg):
    """The automatic reduction doubles the smallest sector when exactly one of its cuts
    meets the wall at a corner (the square's 45 deg cut through its corner, where the
    wall stress peaks and converges slowly at the mesh corner of wall and cut)."""
    from fem_hopper.fem.symmetry import choose_reduction
    from fem_hopper.geometry.outline import polygon_outline

    a = np.radians(vertices_deg)
    rx, ry = (radius, radius) if np.isscalar(radius) else radius
    outline = polygon_outline(list(zip(rx * np.cos(a), ry * np.sin(a))))
    red = choose_reduction(outline, (0.0, 0.0, -1.0))
    assert np.degrees(red.sector) == pytest.approx(expected_deg, abs=1e-6)


def test_nozzle_half_domain_matches_full_solve_to_its_asymmetry():
    """Nozzle (one mirror line Y = 0): the half-domain solve is exactly mirror symmetric,
    T(X, -Y) = R T R, v(X, -Y) = R v, and its difference to the full solve is a
    discretisation error: it falls at least 4x from h = 0.1 to h = 0.05 (P2; measured
    6.8x with gmsh 4.8 / Debian 12, 6.0x with gmsh 4.13 / Debian 13).  The full mesh's own
    mirror asymmetry is no bound for it: their ratio depends on the mesh generator."""
    from fem_hopper.fem.symmetry import reflection
    from fem_hopper.geometry.shapes import Nozzle

    shape, mat = Nozzle(24.0), make_material("vm", DELTA)
    X, Y = _random_points(shape)
    full = solve_fe(shape, mat, MU_W, degree=2, mesh_size=0.1, estimate=False)
    red = solve_fe(shape, mat, MU_W, degree=2, mesh_size=0.1, symmetry="auto", estimate=False)
    assert red.info["symmetry"] == {"sector": [0.0, math.pi], "order": 2}
    R = reflection(0.0)

    def mirrored(f):
        return {"T": np.einsum("ij,njk,kl->nil", R, f["T"], R), "v": f["v"] @ R.T}

    fu, fd = full.evaluate(X, Y), full.evaluate(X, -Y)
    ru, rd = red.evaluate(X, Y), red.evaluate(X, -Y)
    assert _max_diff(fu, mirrored(fd)) > 0  # the full mesh is not mirror symmetric
    assert _max_diff(ru, mirrored(rd)) < 1e-12
    coarse = _max_diff(fu, ru)
    fine_full = solve_fe(shape, mat, MU_W, degree=2, mesh_size=0.05, estimate=False)
    fine_red = solve_fe(shape, mat, MU_W, degree=2, mesh_size=0.05, symmetry="auto", estimate=False)
    fine = _max_diff(fine_full.evaluate(X, Y), fine_red.evaluate(X, Y))
    assert 0 < fine < coarse / 4


@pytest.mark.parametrize("model", ["vm", "mn"])
def test_tilted_cone_half_domain_matches_spectral(model):
    """Cone 24 deg, mu = 0.42, mu_w = 0.34, axis tilted 8 deg: FE (P3, h = 0.1, the half
    domain Y > 0, the only mirror line left by the tilt) against the independent spectral
    solver (N = 16, M = 15; 12/11 differs by 2e-4 (VM), 7e-6 (MN)) to 1e-3 in P and v,
    and the same sign pattern of the azimuthal velocity V_phi."""
    from fem_hopper.scene import scene_from_dict
    from fem_hopper import fem, spectral

    scene = scene_from_dict({"hopper": {"shape": "cone", "theta_w_deg": 24.0, "tilt_deg": 8.0},
                             "material": {"model": model, "mu": 0.42, "mu_w": 0.34},
                             "solver": {"method": "fe"}, "fe": {"degree": 3, "mesh_size": 0.1, "target_error": 0},
                             "spectral": {"n_theta": 16, "n_phi": 15}})
    fs, sp = fem.solve_scene(scene), spectral.solve_scene(scene)
    assert fs.info["symmetry"] == {"sector": [0.0, math.pi], "order": 2}  # scene default: auto
    R = math.tan(math.radians(24.0))
    phi = np.linspace(-np.pi, np.pi, 16, endpoint=False) + 0.1
    pts = np.array([(0.0, 0.0)] + [(f * R * math.cos(p), f * R * math.sin(p))
                                   for f in (0.3, 0.6, 0.85) for p in phi])
    a, b = fs.evaluate(pts[:, 0], pts[:, 1]), sp.evaluate(pts[:, 0], pts[:, 1])
    Pa, Pb = (np.trace(x["T"], axis1=1, axis2=2) / 3 for x in (a, b))
    assert np.max(np.abs(Pa / Pb - 1)) <= 1e-3
    assert np.max(np.abs(a["v"] - b["v"])) <= 1e-3
    ph = np.arctan2(pts[1:, 1], pts[1:, 0])
    vphi = [-np.sin(ph) * f["v"][1:, 0] + np.cos(ph) * f["v"][1:, 1] for f in (a, b)]
    clear = np.abs(vphi[1]) > 2e-4
    assert clear.sum() > 20 and np.all(np.sign(vphi[0][clear]) == np.sign(vphi[1][clear]))


@pytest.mark.parametrize("degree", [2, 3])
def test_bordered_structure_from_the_dofmap_is_the_assembled_one(degree):
    """On one rank the bordered Newton matrix gets its structure from the dofmap
    (``fem/sparsity.py``); it must be exactly the one the assembled coupling form gives
    (the MPI path), the border column and the multiplier's row included."""
    import dolfinx

    from fem_hopper import compat
    from fem_hopper.fem import forms
    from fem_hopper.fem.problem import build_problem
    from fem_hopper.geometry.mesh import build_mesh
    from fem_hopper.geometry.outline import outline_from_shape
    from fem_hopper.geometry.shapes import PNorm

    md = build_mesh(outline_from_shape(PNorm(THETA_W, 8)), mesh_size=0.2, order=degree,
                    sector=(0.0, math.pi / 4))
    V = compat.function_space(md.mesh, compat.lagrange_element(md.mesh, degree, shape=(forms.N_FIELDS,)))
    problem = build_problem(dolfinx.fem.Function(V), md, make_material("mn", DELTA),
                            (0.0, 0.0, -1.0), MU_W, 2 * degree + 2)
    if problem.comm.size > 1:
        pytest.skip("the dofmap path is the one-rank path")
    new = problem._bordered_matrix().getValuesCSR()
    problem._A.destroy()
    problem._A, problem._Hmat = None, compat.create_matrix(problem._H)
    compat.assemble_matrix(problem._Hmat, problem._coupling_form())
    problem._build_structure(*problem._Hmat.getValuesCSR()[:2])
    old = problem._A.getValuesCSR()
    problem._Hmat.destroy()
    problem._Hmat = None
    problem.destroy()
    assert len(new[1]) == len(old[1]) > 0
    assert np.array_equal(new[0], old[0]) and np.array_equal(new[1], old[1])
