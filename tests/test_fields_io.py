"""Field files as ParaView, meshio and dolfinx users read them (FE and polar-grid outputs).

One coarse P2 FE solve of the square p = 4 (symmetry-reduced, so mirrored sectors are
unfolded) with ``[units]`` and one radial cone (polar grid) are written once per module.
"""

import json

import numpy as np
import pytest

import fem_hopper

UNITS = {"bulk_density": 1500.0, "height": 2.0, "discharge": 4.0}


@pytest.fixture(scope="module")
def fe_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fe")
    scene = {"hopper": {"shape": "pnorm", "p": 4}, "solver": {"method": "fe", "quiet": True},
             "fe": {"degree": 2, "mesh_size": 0.25, "target_error": 0},
             "output": {"fields": True, "wall": True, "figures": False}, "units": UNITS}
    solutions, files = fem_hopper.run_scene(scene, out)
    return out, solutions["mn"], files


@pytest.fixture(scope="module")
def cone_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cone")
    scene = {"hopper": {"shape": "cone"}, "units": UNITS,
             "output": {"fields": True, "wall": True, "grid": [9, 64],
                        "volume": {"z_outlet": 0.5, "z_rim": 3.0, "layers": 5}}}
    solutions, files = fem_hopper.run_scene(scene, out)
    return out, solutions["mn"], files


def _areas(points, triangles):
    p, t = points[:, :2], triangles
    return 0.5 * ((p[t[:, 1], 0] - p[t[:, 0], 0]) * (p[t[:, 2], 1] - p[t[:, 0], 1])
                  - (p[t[:, 2], 0] - p[t[:, 0], 0]) * (p[t[:, 1], 1] - p[t[:, 0], 1]))


@pytest.mark.parametrize("run", ["fe_run", "cone_run"])
def test_meshio_reads_one_oriented_triangulation_without_duplicates(run, request):
    meshio = pytest.importorskip("meshio")
    out, sol, _ = request.getfixturevalue(run)
    mesh = meshio.read(out / "fields_mn.xdmf")
    pts, tri = mesh.points, mesh.cells_dict["triangle"]
    assert np.all(_areas(pts, tri) > 0)  # counter-clockwise seen from +x3, none flipped
    assert len(np.unique(np.round(pts, 12), axis=0)) == len(pts)  # the axis is one point
    assert len(np.unique(tri)) == len(pts)  # every point is used
    ref = sol.evaluate(pts[:, 0], pts[:, 1])
    assert np.allclose(mesh.point_data["v"], ref["v"], atol=1e-12)
    # the section is covered: triangle areas add up to (nearly) the section's area
    assert abs(_areas(pts, tri).sum() - sol.scene.outline().area()) < 0.02 * sol.scene.outline().area()


def test_dolfinx_reads_the_xdmf_with_its_defaults(fe_run):
    from mpi4py import MPI

    import dolfinx.io

    out, sol, _ = fe_run
    with dolfinx.io.XDMFFile(MPI.COMM_WORLD, str(out / "fields_mn.xdmf"), "r") as f:
        mesh = f.read_mesh()
        tags = f.read_meshtags(mesh, "mesh")
    meshio_mesh = pytest.importorskip("meshio").read(out / "fields_mn.xdmf")
    n_tri = len(meshio_mesh.cells_dict["triangle"])
    assert mesh.topology.index_map(2).size_global == n_tri
    assert tags.dim == 2 and len(tags.values) == n_tri
    # the tags are the FE cells the sub-triangles came from: k^2 = 4 per cell and per
    # image of the solved sector
    counts = np.bincount(tags.values)
    assert set(counts[counts > 0]) == {4 * sol.reduction.order}


def test_lagrange_vtk_keeps_degree_k_cells(fe_run):
    pyvista = pytest.importorskip("pyvista")
    out, sol, files = fe_run
    assert "fields_mn_P2.pvd" in files
    grid = pyvista.read(out / "fields_mn_P2_p0_000000.vtu")
    assert set(grid.celltypes) == {69}  # VTK_LAGRANGE_TRIANGLE
    assert grid.cells.reshape(-1, 7).shape[0] == sol.info["cells"]  # 6 nodes per P2 cell
    f = sol._evaluate_mesh(grid.points[:, 0], grid.points[:, 1])  # the solved sector
    assert np.allclose(grid.point_data["P"], np.trace(f["T"], axis1=1, axis2=2) / 3, atol=1e-12)
    assert np.allclose(grid.point_data["v3"], f["v"][:, 2], atol=1e-12)
    assert json.loads(grid.field_data["fem_hopper"][0])["method"] == "fe"


def test_checkpoint_reloads_into_an_equal_dolfinx_function(fe_run):
    from mpi4py import MPI

    from fem_hopper import compat
    from fem_hopper.fem.checkpoint import load_checkpoint

    out, sol, _ = fe_run
    u, meta = load_checkpoint(str(out / "solution_mn.npz"), MPI.COMM_WORLD)
    assert meta["degree"] == 2 and meta["method"] == "fe" and meta["symmetry"] == "sector"
    points = np.array([[0.02, 0.01, 0.0], [0.2, 0.1, 0.0], [0.35, 0.05, 0.0], [0.3, 0.25, 0.0]])
    mesh = u.function_space.mesh
    cells = compat.owned_colliding_cells(mesh, compat.bounding_box_tree(mesh), points)
    assert np.all(cells >= 0)
    reloaded = compat.eval_function(u, points, cells)
    assert np.max(np.abs(reloaded - sol.nodal_columns(points[:, :2]))) < 1e-12


def test_unit_arrays_are_the_dimensionless_fields_scaled(fe_run):
    meshio = pytest.importorskip("meshio")
    out, sol, _ = fe_run
    summary = json.loads((out / "summary.json").read_text())
    rho_g_h = UNITS["bulk_density"] * 9.81 * UNITS["height"] / 1e3  # kPa per unit stress
    # discharge = rho_b c Q, velocity at height h = c / h^2 times the dimensionless one
    velocity = UNITS["discharge"] / (UNITS["bulk_density"] * summary["flow_rate"]) / UNITS["height"] ** 2
    mesh = meshio.read(out / "fields_mn.xdmf")
    d = mesh.point_data
    assert np.allclose(d["P_kPa"], d["P"] * rho_g_h, rtol=1e-14)
    assert np.allclose(d["T_kPa"], d["T"] * rho_g_h, rtol=1e-14)
    assert np.allclose(d["v_m_s"], d["v"] * velocity, rtol=1e-14)
    wall = pytest.importorskip("pyvista").read(out / "wall_mn.vtp")
    assert np.allclose(wall.point_data["normal_stress_kPa"], wall.point_data["normal_stress"] * rho_g_h)
    assert np.allclose(wall.point_data["shear_stress_kPa"], wall.point_data["shear_stress"] * rho_g_h)
    assert np.allclose(wall.point_data["v_m_s"], wall.point_data["v"] * velocity)


def test_wall_polyline_and_metadata(fe_run):
    pyvista = pytest.importorskip("pyvista")
    out, sol, _ = fe_run
    wall = pyvista.read(out / "wall_mn.vtp")
    csv = np.genfromtxt(out / "wall_mn.csv", delimiter=",", names=True)
    assert wall.n_points == len(csv) and wall.n_lines == 1
    assert np.allclose(wall.point_data["normal_stress"], csv["normal_stress"])
    assert np.allclose(wall.point_data["shear_stress"], csv["shear_stress"])
    # wall velocity is tangent to the wall: impenetrability v.N = 0
    vN = np.sum(wall.point_data["v"] * wall.point_data["N"], axis=1)
    assert np.abs(vN).max() < 1e-2
    grid = pyvista.read(out / "fields_mn.vtu")
    assert grid.active_vectors_name == "v"
    for meta in (json.loads(wall.field_data["fem_hopper"][0]),
                 json.loads(grid.field_data["fem_hopper"][0])):
        assert meta["method"] == "fe" and meta["model"] == "mn"
        assert meta["scene"]["hopper"]["p"] == 4 and "P" in meta["accuracy"]
        assert "dolfinx" in meta["versions"] and meta["units"]["height_m"] == 2.0
    import h5py
    with h5py.File(out / "fields_mn.h5") as h5:
        assert json.loads(h5.attrs["fem_hopper"])["method"] == "fe"


def test_drawing_frame_puts_the_outline_where_the_drawing_has_it(tmp_path):
    """square.dxf (400 mm side, corners at +-200 mm) placed 500 mm above an apex whose
    foot is (10, -20) mm: in the drawing frame the results lie on the drawing's plane
    z = 0 with the square's corners at (+-200, +-200) mm."""
    import os

    pyvista = pytest.importorskip("pyvista")
    meshio = pytest.importorskip("meshio")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    scene = {"hopper": {"shape": "outline", "file": os.path.join(root, "meshes", "square.dxf"),
                        "units": "mm", "height": 500.0, "apex": [10.0, -20.0]},
             "solver": {"quiet": True}, "fe": {"degree": 2, "mesh_size": 0.25, "target_error": 0},
             "output": {"fields": True, "wall": True, "frame": "drawing", "wall_points": 64}}
    fem_hopper.run_scene(scene, tmp_path)
    corners = np.array([[-200.0, -200.0], [200.0, -200.0], [200.0, 200.0], [-200.0, 200.0]])
    mesh = meshio.read(tmp_path / "fields_mn.xdmf")
    assert np.allclose(mesh.points[:, 2], 0.0, atol=1e-9)
    for corner in corners:  # a mesh node sits on every corner of the drawing
        assert np.min(np.linalg.norm(mesh.points[:, :2] - corner, axis=1)) < 1e-9
    assert np.allclose(mesh.points[:, :2].min(axis=0), -200.0) and np.allclose(mesh.points[:, :2].max(axis=0), 200.0)
    wall = pyvista.read(tmp_path / "wall_mn.vtp")
    # every wall point lies on one of the square's sides
    on_side = np.min(np.abs(np.abs(wall.points[:, :2]) - 200.0), axis=1)
    assert on_side.max() < 1e-9 and np.allclose(wall.points[:, 2], 0.0, atol=1e-9)
    meta = json.loads(wall.field_data["fem_hopper"][0])
    assert meta["frame"] == "drawing" and "mm" in meta["coordinates"]


def test_drawing_frame_needs_a_drawing():
    with pytest.raises(fem_hopper.InputError, match="output.frame"):
        fem_hopper.run_scene({"hopper": {"shape": "cone"},
                              "output": {"wall": True, "frame": "drawing"}}, "/nonexistent/never")


def test_volume_mesh_of_the_cone_follows_the_similarity_scaling(cone_run):
    pyvista = pytest.importorskip("pyvista")
    out, sol, files = cone_run
    grid = pyvista.read(out / "volume_mn.vtu")
    assert set(grid.celltypes) == {13}  # wedges
    x, y, z = grid.points.T
    assert np.allclose(sorted(set(np.round(z, 12))), np.linspace(0.5, 3.0, 6))
    # the outer nodes lie on the cone's wall r = z tan(theta_w)
    r = np.hypot(x, y)
    wall = r > 0.99 * z * np.tan(np.radians(30.0))
    assert wall.sum() == 6 * 64 and np.allclose(r[wall], z[wall] * np.tan(np.radians(30.0)))
    # stress ~ r, velocity ~ r^-2 along each ray; kPa and m/s from rho_b g z and c / z^2
    f = sol.evaluate(x / z, y / z)
    P_bar = np.trace(f["T"], axis1=1, axis2=2) / 3
    assert np.allclose(grid.point_data["P"], z * P_bar, rtol=1e-12)
    assert np.allclose(grid.point_data["v"], f["v"] / z[:, None] ** 2, rtol=1e-12, atol=1e-15)
    assert np.allclose(grid.point_data["P_kPa"], UNITS["bulk_density"] * 9.81 * z * P_bar / 1e3)
    q = json.loads((out / "summary.json").read_text())["flow_rate"]
    c = UNITS["discharge"] / (UNITS["bulk_density"] * q)  # m^3/s
    assert np.allclose(grid.point_data["v_m_s"], c * f["v"] / z[:, None] ** 2)
    cells = grid.compute_cell_sizes(length=False, area=False, volume=True)
    assert cells.cell_data["Volume"].min() > 0  # no inverted wedge
    # the mass discharge through the outlet and through the rim is the scene's
    n, base = len(x) // 6, grid.cells.reshape(-1, 7)[:, 1:4]
    base = base[: len(base) // 5]
    for layer in (0, 5):
        t = base + layer * n
        p = grid.points
        area = 0.5 * np.abs(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])[:, 2])
        flux = -np.sum(area * grid.point_data["v_m_s"][t, 2].mean(axis=1))
        assert UNITS["bulk_density"] * flux == pytest.approx(UNITS["discharge"], rel=2e-2)


def test_drawing_frame_of_a_step_wall_lies_on_the_model(tmp_path):
    """square_pyramid_wall.step: the pyramid's wall (400 mm side at z = 500 mm, apex at
    the origin) is sliced and its apex recovered; in the drawing frame the wall points
    lie on the model's wall, max(|x|, |y|) = 0.4 z, at the rim slice's elevation."""
    import os

    pyvista = pytest.importorskip("pyvista")
    pytest.importorskip("gmsh")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    scene = {"hopper": {"shape": "outline", "units": "mm",
                        "file": os.path.join(root, "meshes", "square_pyramid_wall.step")},
             "solver": {"quiet": True}, "fe": {"degree": 2, "mesh_size": 0.25, "target_error": 0},
             "output": {"wall": True, "frame": "drawing", "wall_points": 32}}
    fem_hopper.run_scene(scene, tmp_path)
    wall = pyvista.read(tmp_path / "wall_mn.vtp")
    x, y, z = wall.points.T
    assert np.ptp(z) < 1e-9 and 100.0 < z[0] < 500.0
    assert np.allclose(np.maximum(np.abs(x), np.abs(y)), 0.4 * z, rtol=1e-6)


def test_spectral_results_have_polar_fields_and_no_fe_files(tmp_path):
    meshio = pytest.importorskip("meshio")
    scene = {"hopper": {"shape": "pnorm", "p": 4}, "solver": {"method": "spectral", "quiet": True},
             "spectral": {"n_theta": 10, "n_phi": 17},
             "output": {"fields": True, "grid": [9, 32], "volume": {"z_outlet": 0.5, "z_rim": 1.0}}}
    solutions, files = fem_hopper.run_scene(scene, tmp_path)
    assert "volume_mn.vtu" in files and not [f for f in files if f.endswith((".npz", ".pvd"))]
    mesh = meshio.read(tmp_path / "fields_mn.xdmf")
    assert len(mesh.points) == 8 * 32 + 1  # the axis once
    assert np.all(_areas(mesh.points, mesh.cells_dict["triangle"]) > 0)


@pytest.mark.parametrize("run", ["fe_run", "cone_run"])
def test_every_written_file_is_one_a_rerun_clears(run, request):
    """A rerun removes what the previous run wrote (output/folder.py): every file of a
    results folder matches RESULT_PATTERNS, and clear_results leaves the folder empty."""
    import fnmatch
    import shutil

    from fem_hopper.output.folder import RESULT_PATTERNS, clear_results

    out, _, files = request.getfixturevalue(run)
    present = sorted(p.name for p in out.iterdir())
    assert set(files) <= set(present)
    unknown = [n for n in present if not any(fnmatch.fnmatch(n, p) for p in RESULT_PATTERNS)]
    assert not unknown, unknown
    copy = out.parent / (out.name + "-copy")
    shutil.copytree(out, copy)
    clear_results(copy)
    assert not list(copy.iterdir())


@pytest.mark.parametrize("degree", [3, 4])
def test_fields_on_cubic_geometry(tmp_path, degree):
    """Cubic geometry (P3, and P4 fields on it): the degree-k VTK file holds Lagrange
    cells of the fields' degree, one per mesh cell, with the solution's values at their
    nodes, and the checkpoint reloads onto a rebuilt cubic mesh (read as gmsh's
    equispaced nodes: with basix's default GLL-warped variant dolfinx 0.9 bent the
    rebuilt cells, whose P3 dofs then missed the saved ones by 5e-3)."""
    pyvista = pytest.importorskip("pyvista")
    from mpi4py import MPI

    from fem_hopper import compat
    from fem_hopper.fem.checkpoint import load_checkpoint

    scene = {"hopper": {"shape": "pnorm", "p": 4}, "solver": {"method": "fe", "quiet": True},
             "material": {"model": "mn"},
             "fe": {"degree": degree, "mesh_size": 0.3, "target_error": 0},
             "output": {"fields": True, "wall": False, "figures": False}}
    solutions, files = fem_hopper.run_scene(scene, tmp_path)
    sol = solutions["mn"]
    assert f"fields_mn_P{degree}.pvd" in files and sol.info["accuracy"]["P"] < 1e-2
    grid = pyvista.read(tmp_path / f"fields_mn_P{degree}_p0_000000.vtu")
    per_cell = (degree + 1) * (degree + 2) // 2
    assert grid.cells.reshape(-1, per_cell + 1).shape[0] == sol.info["cells"]
    f = sol._evaluate_mesh(grid.points[:, 0], grid.points[:, 1])
    assert np.allclose(grid.point_data["P"], np.trace(f["T"], axis1=1, axis2=2) / 3, atol=1e-10)
    assert compat.cell_geometry_nodes(sol.mesh).shape[1] == 10  # cubic geometry
    u, meta = load_checkpoint(str(tmp_path / "solution_mn.npz"), MPI.COMM_WORLD)
    assert meta["degree"] == degree and compat.element_degree(u.function_space) == degree
    points = np.array([[0.02, 0.01, 0.0], [0.2, 0.1, 0.0], [0.3, 0.25, 0.0]])
    mesh = u.function_space.mesh
    cells = compat.owned_colliding_cells(mesh, compat.bounding_box_tree(mesh), points)
    assert np.all(cells >= 0)
    assert np.max(np.abs(compat.eval_function(u, points, cells) - sol.nodal_columns(points[:, :2]))) < 1e-12
