"""Planar outlines and their gmsh meshes: exactness, convergence rates, validation, MPI."""

import json
import math
import textwrap

import numpy as np
import pytest

from fem_hopper.errors import InputError
from fem_hopper.geometry.outline import (
    Arc,
    Line,
    PlanarOutline,
    Spline,
    outline_from_shape,
    polygon_outline,
)
from fem_hopper.geometry.shapes import Cone, Nozzle, PNorm

mesh_mod = pytest.importorskip("fem_hopper.geometry.mesh", reason="needs gmsh")
pytest.importorskip("dolfinx")
pytest.importorskip("gmsh")

SQUARE = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
L_SHAPE = [(-0.3, -0.3), (0.5, -0.3), (0.5, 0.1), (0.1, 0.1), (0.1, 0.5), (-0.3, 0.5)]


def n_tagged(md, tag):
    from mpi4py import MPI

    local = md.mesh.topology.index_map(1).size_local
    vals = md.facet_tags.values[md.facet_tags.indices < local]
    return md.mesh.comm.allreduce(int(np.sum(vals == tag)), op=MPI.SUM)


# ---- outlines ------------------------------------------------------------------------
def test_disk_outline_exact():
    o = outline_from_shape(Cone(30.0))
    R = math.tan(math.radians(30.0))
    assert o.area() == pytest.approx(math.pi * R * R, rel=1e-14)
    lo, hi = o.wall_half_angles()
    assert lo == pytest.approx(30.0, abs=1e-12) and hi == pytest.approx(30.0, abs=1e-12)
    assert o.corners() == []
    pts = o.boundary_points(50)
    assert np.allclose(np.hypot(pts[:, 0], pts[:, 1]), R, atol=1e-15)


def test_nozzle_outline_matches_shape():
    sh = Nozzle(30.0)
    o = outline_from_shape(sh).validate()
    pts = o.boundary_points(2000)
    r = np.hypot(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(r - sh.rho(np.arctan2(pts[:, 1], pts[:, 0])))) < 1e-13
    # tangent-continuous: the 4 junctions are not corners
    assert o.corners(min_angle_deg=1e-6) == []
    phi = np.linspace(-np.pi, np.pi, 20001)[:-1]
    area = 0.5 * np.mean(sh.rho(phi) ** 2) * 2 * np.pi  # periodic trapezoid; rho is C^1
    assert o.area() == pytest.approx(area, rel=1e-6)


@pytest.mark.parametrize("p", [4.0, 20.0])
def test_pnorm_spline_geometric_error(p):
    """The spline wall is within 1e-9 of rho = tan C, checked on a grid it never saw."""
    sh = PNorm(30.0, p)
    o = outline_from_shape(sh).validate()
    (spline,) = o.pieces
    t = np.random.default_rng(0).uniform(0.0, 1.0, 200000)
    xy = spline.point(t)
    err = np.abs(np.hypot(xy[:, 0], xy[:, 1]) - sh.rho(np.arctan2(xy[:, 1], xy[:, 0])))
    assert err.max() < 1e-9
    phi = np.linspace(-np.pi, np.pi, 40000, endpoint=False)
    assert o.area() == pytest.approx(np.pi * np.mean(sh.rho(phi) ** 2), rel=1e-9)
    lo, hi = o.wall_half_angles()
    assert lo == pytest.approx(30.0, abs=1e-6)
    assert hi == pytest.approx(math.degrees(sh.max_half_angle), abs=1e-3)


def test_polygon_corners_angles_contains():
    sq = polygon_outline(SQUARE[::-1])  # clockwise input is reversed
    assert sq.signed_area() == pytest.approx(1.0)
    corners = sq.corners()
    assert len(corners) == 4 and all(a == pytest.approx(90.0) for _, a in corners)
    lo, hi = sq.wall_half_angles()
    assert lo == pytest.approx(math.degrees(math.atan(0.5)))
    assert hi == pytest.approx(math.degrees(math.atan(math.sqrt(0.5))))
    assert list(sq.contains([0.0, 0.49, 0.51, -0.2], [0.0, 0.0, 0.0, 0.6])) == [True, True, False,
                                                                               False]
    ell = polygon_outline(L_SHAPE).validate()
    angles = sorted(a for _, a in ell.corners())
    assert angles == pytest.approx([90.0] * 5 + [270.0])
    assert ell.area() == pytest.approx(0.8 * 0.8 - 0.4 * 0.4)
    assert not ell.contains(0.3, 0.3)


def test_mixed_pieces_area():
    """A stadium (two half circles, two lines): exact area from Green's formula."""
    r, a = 0.3, 0.4
    o = PlanarOutline([Line((-a, -r), (a, -r)), Arc((a, 0), r, -np.pi / 2, np.pi / 2),
                       Line((a, r), (-a, r)), Arc((-a, 0), r, np.pi / 2, 3 * np.pi / 2)]).validate()
    assert o.area() == pytest.approx(math.pi * r * r + 4 * a * r, rel=1e-14)
    assert o.corners() == []


def _regular(n, a=1.0, b=1.0):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([0.4 * a * np.cos(t), 0.4 * b * np.sin(t)])


@pytest.mark.parametrize("points, corners", [
    (_regular(40), 0),            # a dense circle turns 9 degrees a point
    (_regular(40, 1.0, 0.5), 0),  # 2:1 ellipse: up to 18 degrees at its ends
    (_regular(100, 1.0, 0.3), 0),
    (_regular(8), 8),             # octagon: 45 degree turns, interior 135
    (_regular(12), 12),           # 30 degrees: the threshold is a corner
    (_regular(13), 0),
    (SQUARE, 4),
], ids=["circle-40", "ellipse-40", "ellipse-100", "octagon", "12-gon", "13-gon", "square"])
def test_corners_need_a_turn_of_30_degrees(points, corners):
    from fem_hopper.geometry.outline import CORNER_TURN_DEG

    o = polygon_outline(points)
    assert CORNER_TURN_DEG == 30.0 and len(o.corners()) == corners
    assert len(o.corners(min_angle_deg=1.0)) == len(points)  # every vertex turns


def test_full_circle_is_canonical():
    """However a circle is given (start, sense, in pieces), it is the arc (-pi, pi)."""
    from fem_hopper.geometry.pieces import full_circle

    want = full_circle((0.1, 0.0), 0.5)
    for pieces in ([Arc((0.1, 0), 0.5, 0.0, 2 * np.pi)], [Arc((0.1, 0), 0.5, 1.0, 1.0 - 2 * np.pi)],
                   [Arc((0.1, 0), 0.5, 0.5, np.pi + 0.5), Arc((0.1, 0), 0.5, np.pi + 0.5, 2 * np.pi + 0.5)]):
        (arc,) = PlanarOutline(pieces).pieces
        assert (arc.angle0, arc.angle1) == (-np.pi, np.pi) and np.array_equal(arc.center, want.center)
    assert outline_from_shape(Cone(30.0)).pieces[0].angle0 == -np.pi
    # arcs of one circle that do not close it stay as they are
    half = [Arc((0, 0), 0.5, 0, np.pi), Line((-0.5, 0), (0.5, 0))]
    assert [p.kind for p in PlanarOutline(half).pieces] == ["arc", "line"]


@pytest.mark.parametrize("spline", [
    Spline(np.array(SQUARE), periodic=True),                      # one span per point: 1 segment before
    Spline.from_bspline(np.arange(12.0), [(250, 0), (150, 220), (-120, 240), (-260, 0), (-120, -240),
                                           (150, -220), (250, 0), (150, 220)], 3),  # closed, unclamped
    Spline(np.array(L_SHAPE), periodic=False, degree=3),          # open: one segment
], ids=["periodic", "closed-unclamped", "open"])
def test_spline_segments_are_the_curve(spline):
    """Clamped segments reproduce the curve; a closed one is cut in two at least (gmsh takes a
    B-spline from a point back to itself for a periodic one)."""
    from scipy.interpolate import BSpline

    segs = spline.segments()
    assert len(segs) == (2 if spline.closed else 1)
    bs, u0, u1 = spline._curve
    for poles, k, knots, mult in segs:
        seg = BSpline(np.repeat(knots, mult), poles, k)
        u = np.linspace(knots[0], knots[-1], 50)
        assert np.abs(seg(u) - bs(u)).max() < 1e-12 * spline.length
        assert np.allclose(poles[0], bs(knots[0]), atol=1e-12 * spline.length)
    assert np.array_equal(segs[0][0][-1], segs[1][0][0]) if len(segs) > 1 else True


def test_fitted_spline_reaches_its_tolerance():
    from fem_hopper.geometry.pieces import fitted_spline

    a, b = 0.5, 0.1  # an eccentric ellipse: curvature 50 at its ends
    sp = fitted_spline(lambda t: np.column_stack([a * np.cos(t), b * np.sin(t)]), 0, 2 * np.pi,
                       closed=True)
    xy = sp.point(np.random.default_rng(3).uniform(0, 1, 50000))
    assert sp.periodic and np.abs(np.hypot(xy[:, 0] / a, xy[:, 1] / b) - 1).max() < 1e-8
    assert PlanarOutline([sp]).area() == pytest.approx(np.pi * a * b, rel=1e-10)


@pytest.mark.parametrize(
    "pieces, match",
    [
        ([Line((0, 0), (1, 0)), Line((1, 0), (1, 1)), Line((1, 1), (0.1, 1))], "open"),
        ([Line((-1, -1), (1, 1)), Line((1, 1), (1, -1)), Line((1, -1), (-1, 1)),
          Line((-1, 1), (-1, -1))], "intersects itself"),
        ([Line((-1, -1), (1, -1)), Line((1, -1), (1, -1)), Line((1, -1), (0, 1)),
          Line((0, 1), (-1, -1))], "degenerate"),
        ([Line((-1, 0), (0, 0)), Line((0, 0), (1, 0)), Line((1, 0), (-1, 0))], "zero area"),
        ([Line((1, 1), (2, 1)), Line((2, 1), (2, 2)), Line((2, 2), (1, 2)), Line((1, 2), (1, 1))],
         "axis"),
        ([Arc((0, 0), 6.0, 0, 2 * np.pi)], "half-angle"),
    ],
    ids=["open", "self-intersecting", "degenerate", "zero-area", "axis-outside", "too-wide"],
)
def test_validation_errors(pieces, match):
    with pytest.raises(InputError, match=match):
        PlanarOutline(pieces, name="bad").validate()


def test_validation_names_the_place():
    o = PlanarOutline([Line((0, 0), (1, 0)), Line((1, 0), (1, 1)), Line((1, 1), (0.1, 1))], name="x")
    with pytest.raises(InputError, match=r"piece 2 at \(0\.1, 1\)"):
        o.validate()


# ---- meshes: exactness and convergence rates -----------------------------------------
class AreaConvergence:
    """Area of the meshed domain vs the outline's exact area, fitted rate in h_wall.

    ``h_wall`` = perimeter / number of wall facets (the boundary resolution that
    controls the geometric error).  Subclasses set the outline, order and rate.
    """

    order = 1
    rate = 2.0
    sizes = (0.2, 0.1, 0.05, 0.025)
    finest_error = None

    def outline(self):
        raise NotImplementedError

    def test_rate(self):
        o = self.outline()
        h, err = [], []
        for size in self.sizes:
            md = mesh_mod.build_mesh(o, mesh_size=size, order=self.order)
            h.append(o.perimeter() / n_tagged(md, md.wall_tag))
            err.append(abs(md.area() - o.area()))
        fitted = np.polyfit(np.log(h), np.log(err), 1)[0]
        assert abs(fitted - self.rate) < 0.1, (h, err, fitted)
        assert err[-1] < self.finest_error


class TestDiskP1(AreaConvergence):
    order, rate, finest_error = 1, 2.0, 5e-4

    def outline(self):
        return outline_from_shape(Cone(30.0))


class TestDiskP2(AreaConvergence):
    order, rate, finest_error = 2, 4.0, 2e-8

    def outline(self):
        return outline_from_shape(Cone(30.0))


class TestNozzleP1(AreaConvergence):
    order, rate, finest_error = 1, 2.0, 5e-4

    def outline(self):
        return outline_from_shape(Nozzle(30.0))


class TestNozzleP2(AreaConvergence):
    order, rate, finest_error = 2, 4.0, 3e-8

    def outline(self):
        return outline_from_shape(Nozzle(30.0))


@pytest.mark.parametrize("order", [1, 2, 3])
def test_square_mesh_is_exact(order):
    """Straight walls: every order meshes the square exactly, corners refined."""
    md = mesh_mod.build_mesh(polygon_outline(SQUARE), mesh_size=0.2, order=order, corner_size=0.02)
    assert md.area() == pytest.approx(1.0, abs=1e-13)
    assert md.info["corners"] == 4
    assert md.info["h_min"] < 0.04 and md.info["h_max"] < 0.25


@pytest.mark.parametrize("shape, order", [(Cone(30.0), 2), (Nozzle(30.0), 3), (PNorm(30.0, 20.0), 2),
                                          (PNorm(30.0, 20.0), 3)])
def test_wall_nodes_on_exact_curve(shape, order):
    """Every geometry node on the wall lies on rho = tan C(phi) to 1e-9.

    Wall nodes are recognised by their distance to the exact curve; their number
    must be ``order`` per wall facet, so straight-sided (midpoint) nodes would fail.
    """
    o = outline_from_shape(shape)
    md = mesh_mod.build_mesh(o, mesh_size=0.1, order=order)
    x = md.mesh.geometry.x
    dev = np.hypot(x[:, 0], x[:, 1]) - shape.rho(np.arctan2(x[:, 1], x[:, 0]))
    on_wall = np.abs(dev) < 1e-6
    assert on_wall.sum() == order * n_tagged(md, md.wall_tag)
    assert np.max(np.abs(dev[on_wall])) < 1e-9
    assert np.max(dev) < 1e-9  # nothing outside the wall


def test_corner_and_wall_refinement():
    o = polygon_outline(L_SHAPE)
    coarse = mesh_mod.build_mesh(o, mesh_size=0.1, order=1)
    fine = mesh_mod.build_mesh(o, mesh_size=0.1, order=1, corner_size=0.005)
    walls = mesh_mod.build_mesh(o, mesh_size=0.1, order=1, wall_size=0.02)
    assert fine.info["h_min"] < 0.01 < coarse.info["h_min"]
    assert fine.info["cells"] > coarse.info["cells"]
    assert n_tagged(walls, 1) > 3 * n_tagged(coarse, 1)
    assert fine.area() == pytest.approx(0.48, abs=1e-13)


def test_sector_tags():
    """The pnorm square's octant: three tag groups, 1/8 of the area, cuts on the rays."""
    o = outline_from_shape(PNorm(30.0, 20.0))
    md = mesh_mod.build_mesh(o, mesh_size=0.025, order=2, sector=(0.0, math.pi / 4))
    assert md.info["symmetry_tags"] == list(mesh_mod.SYMMETRY_TAGS)
    assert sorted(set(md.facet_tags.values)) == [1, 2, 3]
    assert md.area() == pytest.approx(o.area() / 8, abs=1e-6)
    from dolfinx.mesh import compute_midpoints

    for tag, phi in zip(mesh_mod.SYMMETRY_TAGS, (0.0, math.pi / 4)):
        mid = compute_midpoints(md.mesh, 1, md.facet_tags.indices[md.facet_tags.values == tag])
        assert np.allclose(mid[:, 0] * math.sin(phi) - mid[:, 1] * math.cos(phi), 0, atol=1e-12)


def test_axis_size_refines_the_sector_corner_and_keeps_the_curvature_sizes():
    """``axis_size`` refines the axis where it is a corner of the sector (the cells
    nearest to it no longer than 1.5 axis_size), and the wall's curvature sizes of the
    p = 20 square's rounded corner stay (the smallest cell is unchanged)."""
    from fem_hopper.fem.adapt import cell_geometry

    o = outline_from_shape(PNorm(30.0, 20.0))
    kw = dict(mesh_size=0.1, order=1, sector=(0.0, math.pi / 2), curvature_points=24)
    plain, refined = (mesh_mod.build_mesh(o, axis_size=a, **kw) for a in (None, 0.02))

    def near_axis(md):  # the three cells nearest to the axis
        mid, h = cell_geometry(md.mesh)
        return h[np.argsort(np.hypot(mid[:, 0], mid[:, 1]))[:3]]

    assert near_axis(plain).max() > 0.06
    assert near_axis(refined).max() < 1.5 * 0.02
    assert refined.info["h_min"] == pytest.approx(plain.info["h_min"], rel=0.3)


def test_bad_mesh_arguments():
    o = polygon_outline(SQUARE)
    with pytest.raises(InputError, match="order"):
        mesh_mod.build_mesh(o, order=4)
    with pytest.raises(InputError, match="mesh_size"):
        mesh_mod.build_mesh(o, mesh_size=-1)
    with pytest.raises(InputError, match="sector"):
        mesh_mod.build_mesh(o, sector=(1.0, 0.5))
    with pytest.raises(InputError, match="axis"):
        mesh_mod.build_mesh(o.mapped(1.0, (2.0, 0.0), axis=(0.0, 0.0)))


def test_repeated_sessions():
    """gmsh is initialised and finalised per call; many calls in one process are fine."""
    o = outline_from_shape(Cone(20.0))
    areas = [mesh_mod.build_mesh(o, mesh_size=0.1, order=1).area() for _ in range(3)]
    assert areas[0] == areas[1] == areas[2]


@pytest.mark.mpi
def test_mesh_in_parallel(tmp_path, mpirun):
    """Two ranks: the disk is split, the area and global counts match serial."""
    script = tmp_path / "par.py"
    script.write_text(textwrap.dedent("""
        import json
        from fem_hopper.geometry.shapes import Cone
        from fem_hopper.geometry.outline import outline_from_shape
        from fem_hopper.geometry.mesh import build_mesh
        md = build_mesh(outline_from_shape(Cone(30.0)), mesh_size=0.1, order=2)
        local = md.mesh.topology.index_map(2).size_local
        walls = md.mesh.comm.allreduce(int(sum(
            (md.facet_tags.values == 1) & (md.facet_tags.indices < md.mesh.topology.index_map(1).size_local))))
        out = dict(area=md.area(), walls=walls, ranks=md.info["ranks"],
                   cells=md.info["cells"], local=md.mesh.comm.gather(local, root=0))
        if md.mesh.comm.rank == 0:
            print("RESULT", json.dumps(out))
    """))
    proc = mpirun([script], timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    assert len(lines) == 1, proc.stdout[-2000:]
    par = json.loads(lines[0][len("RESULT"):])
    serial = mesh_mod.build_mesh(outline_from_shape(Cone(30.0)), mesh_size=0.1, order=2)
    assert par["ranks"] == 2 and len(par["local"]) == 2 and min(par["local"]) > 0
    assert sum(par["local"]) == par["cells"] == serial.info["cells"]
    assert par["walls"] == n_tagged(serial, 1)
    assert par["area"] == pytest.approx(serial.area(), rel=1e-12)


def test_polar_shape_spline():
    """Any star-shaped C(phi): the spline wall is within 1e-9 of tan C on unseen points."""
    from fem_hopper.geometry.shapes import PolarShape

    sh = PolarShape(lambda phi: np.radians(25.0) + 0.08 * np.cos(3 * phi) + 0.03 * np.sin(phi))
    o = outline_from_shape(sh).validate()
    t = np.random.default_rng(1).uniform(0.0, 1.0, 100000)
    xy = o.pieces[0].point(t)
    err = np.abs(np.hypot(xy[:, 0], xy[:, 1]) - sh.rho(np.arctan2(xy[:, 1], xy[:, 0])))
    assert err.max() < 1e-9


# ---- symmetry ----------------------------------------------------------------------------
@pytest.mark.parametrize("make, order, mirrors_deg", [
    (lambda: outline_from_shape(Cone(30.0)), 0, []),
    (lambda: outline_from_shape(Nozzle(30.0)), 1, [0.0]),
    (lambda: outline_from_shape(PNorm(30.0, 20.0)), 4, [0.0, 45.0, 90.0, 135.0]),
    (lambda: polygon_outline(SQUARE), 4, [0.0, 45.0, 90.0, 135.0]),
    (lambda: polygon_outline([(-0.6, -0.15), (0.6, -0.15), (0.6, 0.15), (-0.6, 0.15)]), 2, [0.0, 90.0]),
    (lambda: polygon_outline(L_SHAPE), 1, [45.0]),  # symmetric about the diagonal
    (lambda: polygon_outline(SQUARE).mapped(1.0, (0.05, -0.02), axis=(0.0, 0.0)), 1, []),
    (lambda: polygon_outline([(math.cos(a + 0.3), math.sin(a + 0.3))
                              for a in np.arange(4) * math.pi / 2]), 4,
     [17.188733853924695, 62.188733853924695, 107.1887338539247, 152.1887338539247]),
], ids=["circle", "nozzle", "pnorm", "square", "slot", "L", "off-axis", "turned-square"])
def test_detect_symmetry(make, order, mirrors_deg):
    from fem_hopper.geometry.symmetry import detect_symmetry

    sym = detect_symmetry(make())
    assert sym.rotation_order == order
    assert np.degrees(sym.mirror_angles) == pytest.approx(mirrors_deg, abs=1e-6)
    if mirrors_deg and order:
        assert sym.sector[1] - sym.sector[0] == pytest.approx(math.pi / order)


def test_sector_from_symmetry_meshes_one_eighth():
    from fem_hopper.geometry.symmetry import detect_symmetry

    o = polygon_outline(SQUARE)
    sym = detect_symmetry(o)
    md = mesh_mod.build_mesh(o, mesh_size=0.1, order=1, sector=sym.sector)
    assert md.area() == pytest.approx(1.0 / 8, abs=1e-14)
    assert sorted(set(md.facet_tags.values)) == [1, 2, 3]


def test_every_kind_of_section_follows_one_protocol():
    """Shapes and outlines answer the same questions (geometry/section.py)."""
    from fem_hopper.geometry.pieces import full_circle
    from fem_hopper.geometry.section import is_section

    circle = PlanarOutline([full_circle((0.0, 0.0), math.tan(math.radians(25.0)))])
    square = polygon_outline([(-0.4, -0.4), (0.4, -0.4), (0.4, 0.4), (-0.4, 0.4)])
    for section in (Cone(25.0), PNorm(25.0, 2), PNorm(25.0, 8), Nozzle(30.0), circle, square,
                    square.polar_shape()):
        assert is_section(section)
        assert section.planar_outline().planar_outline() is section.planar_outline()
        assert section.is_star_shaped()
    # a circle about the axis is a cone, however it was made
    for section in (Cone(25.0), PNorm(25.0, 2), circle):
        assert section.cone_half_angle == pytest.approx(math.radians(25.0), abs=1e-14)
    for section in (PNorm(25.0, 8), Nozzle(30.0), square, square.polar_shape()):
        assert section.cone_half_angle is None
    assert circle.mean_half_angle == pytest.approx(math.radians(25.0), abs=1e-14)
    # the same wall from both sides
    phi = np.linspace(-3.0, 3.0, 7)
    np.testing.assert_allclose(square.polar_shape().rho(phi),
                               0.4 / np.maximum(np.abs(np.cos(phi)), np.abs(np.sin(phi))), rtol=1e-12)


def test_curvature_spread_and_the_chosen_degree():
    """A circle's spread is 1, a p-norm square's grows with p, an outline of several
    pieces (the nozzle's arcs and lines) is not smooth; P4 only for tight targets on
    smooth walls (fem/options.py, chosen_degree)."""
    from fem_hopper.fem.options import DEFAULT_DEGREE, chosen_degree

    circle = Cone(30.0).planar_outline()
    assert circle.curvature_spread() == pytest.approx(1.0, abs=1e-5)
    spreads = [PNorm(30.0, p).planar_outline().curvature_spread() for p in (3, 4, 8, 20)]
    assert spreads == sorted(spreads) and 2 < spreads[0] and 3 < spreads[1] < 4 and spreads[-1] > 15
    nozzle = Nozzle(30.0).planar_outline()
    assert nozzle.curvature_spread() == math.inf
    square4, square20 = PNorm(30.0, 4).planar_outline(), PNorm(30.0, 20).planar_outline()
    assert [chosen_degree(0, 1e-6, o) for o in (circle, square4, square20, nozzle)] == [4, 4, 4, 3]
    assert [chosen_degree(0, 1e-5, o) for o in (circle, square4, square20, nozzle)] == [4, 4, 3, 3]
    assert chosen_degree(0, 1e-5, PNorm(30.0, 8).planar_outline()) == DEFAULT_DEGREE
    assert chosen_degree(0, 1e-4, circle) == DEFAULT_DEGREE
    assert chosen_degree(0, 0.0, circle) == DEFAULT_DEGREE  # one mesh: no target
    assert chosen_degree(2, 1e-6, circle) == 2


def _crossing_by_all_pairs(pts):
    """Whether two non-adjacent edges of the closed polygon ``pts`` intersect (every pair,
    proper crossings and touching alike): the reference of the sweep below."""
    n = len(pts)

    def orient(p, q, r):
        return np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    def on_segment(p, q, r):
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            p1, p2, q1, q2 = pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]
            o1, o2, o3, o4 = orient(p1, p2, q1), orient(p1, p2, q2), orient(q1, q2, p1), orient(q1, q2, p2)
            if o1 != o2 and o3 != o4:
                return True
            for o, a, b, c in ((o1, p1, p2, q1), (o2, p1, p2, q2), (o3, q1, q2, p1), (o4, q1, q2, p2)):
                if o == 0 and on_segment(a, b, c):
                    return True
    return False


def test_self_intersection_sweep_finds_what_all_pairs_find():
    """The validation's sweep in x (geometry/loops.py) finds a crossing exactly when the
    check of every pair of edges does, on random polygons with and without crossings."""
    from fem_hopper.geometry.loops import self_intersection

    class Polygon:
        def __init__(self, pts):
            self.pts, self.size = pts, float(np.ptp(pts, axis=0).max())

        def polygon(self, tol, max_points):
            return self.pts

    rng = np.random.default_rng(7)
    found = []
    for trial in range(300):
        n = int(rng.integers(4, 40))
        theta = np.sort(rng.uniform(0, 2 * np.pi, n))
        radius = 1 + rng.uniform(0, 0.8) * rng.standard_normal(n) if trial % 2 else np.ones(n)
        pts = np.c_[radius * np.cos(theta), radius * np.sin(theta)]
        if trial % 3 == 0:
            pts = rng.uniform(-1, 1, (n, 2))
        crossing = _crossing_by_all_pairs(pts)
        assert (self_intersection(Polygon(pts), 1e-12) is not None) == crossing, trial
        found.append(crossing)
    assert 50 < sum(found) < 250  # both kinds were tried
