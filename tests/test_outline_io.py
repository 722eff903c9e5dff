"""CAD outlines: each format gives the same outline and mesh; placement; bad files."""

import json
import math
import os

import numpy as np
import pytest

from fem_hopper.errors import InputError
from fem_hopper.geometry.cad import outline_from_table, read_drawing, read_outline
from fem_hopper.geometry.outline import outline_from_shape
from fem_hopper.geometry.shapes import Cone

pytest.importorskip("gmsh")
ezdxf = pytest.importorskip("ezdxf", reason="DXF reading needs ezdxf (a project dependency)")

MESHES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "meshes")


def example(name):
    return os.path.join(MESHES, name)


def same_outline(a, b, tol=1e-9):
    """Same pieces (kinds, start points), area, corners and half-angles."""
    assert [p.kind for p in a.pieces] == [p.kind for p in b.pieces]
    for p, q in zip(a.pieces, b.pieces):
        assert np.allclose(p.start, q.start, atol=tol) and np.allclose(p.end, q.end, atol=tol)
    assert a.area() == pytest.approx(b.area(), abs=tol)
    ca, cb = a.corners(), b.corners()
    assert len(ca) == len(cb)
    for (pa, aa), (pb, ab) in zip(ca, cb):
        assert np.allclose(pa, pb, atol=tol) and aa == pytest.approx(ab, abs=1e-6)
    assert np.allclose(a.wall_half_angles(), b.wall_half_angles(), atol=1e-6)


# ---- the same geometry through every format ----------------------------------------------
SQUARE_FILES = [("square.dxf", {"height": 500}), ("square.csv", {"height": 500}),
                ("square.svg", {"height": 500}), ("square.step", {"height": 500}),
                ("square_pyramid_wall.step", {})]


def test_square_every_format_same_outline_and_mesh():
    from fem_hopper.geometry.mesh import triangulate

    outlines = [read_outline(example(f), "mm", **kw) for f, kw in SQUARE_FILES]
    ref = outlines[0]
    assert ref.area() == pytest.approx(0.64, abs=1e-14)  # 400 mm square, 500 mm above the apex
    assert [a for _, a in ref.corners()] == pytest.approx([90.0] * 4)
    assert np.allclose(ref.wall_half_angles(), [math.degrees(math.atan(0.4)),
                                                 math.degrees(math.atan(0.4 * math.sqrt(2)))])
    meshes = [triangulate(o, mesh_size=0.08, corner_size=0.02) for o in outlines]
    xy0, tri0, info0 = meshes[0]
    wall0 = np.unique(np.round(xy0[info0["wall_edges"].ravel()], 12), axis=0)
    for k, (o, (xy, tri, info)) in enumerate(zip(outlines[1:], meshes[1:]), 1):
        same_outline(ref, o)
        assert info["cells"] == info0["cells"] and info["vertices"] == info0["vertices"]
        assert np.array_equal(np.unique(np.round(xy[info["wall_edges"].ravel()], 12), axis=0), wall0)
        if SQUARE_FILES[k][0] != "square_pyramid_wall.step":
            # identical gmsh input -> bit-identical mesh (the sliced wall differs by 1e-16,
            # which is enough to reorder gmsh's interior nodes)
            assert np.array_equal(xy, xy0) and np.array_equal(tri, tri0)


def test_square_dxf_csv_step_same_dolfinx_mesh():
    pytest.importorskip("dolfinx")
    from test_geometry import n_tagged

    from fem_hopper.geometry.mesh import build_mesh

    got = []
    for f, kw in (SQUARE_FILES[0], SQUARE_FILES[1], SQUARE_FILES[4]):
        md = build_mesh(read_outline(example(f), "mm", **kw), mesh_size=0.1, order=2,
                        corner_size=0.02)
        got.append((md.info["cells"], n_tagged(md, md.wall_tag), md.area(), md.info["corners"]))
    assert got[0][:2] == got[1][:2] == got[2][:2]
    assert all(g[3] == 4 for g in got)
    assert all(g[2] == pytest.approx(0.64, abs=1e-12) for g in got)


def test_brep_planar_face(tmp_path):
    """BREP goes through the same OpenCASCADE import as STEP (a face 500 mm up)."""
    import gmsh

    from fem_hopper.geometry.mesh import gmsh_session

    f = str(tmp_path / "square.brep")
    with gmsh_session():
        gmsh.model.occ.addRectangle(-200, -200, 500, 400, 400)
        gmsh.model.occ.synchronize()
        gmsh.write(f)
    drawing, z = read_drawing(f, "mm")
    assert z == pytest.approx(0.5)
    same_outline(read_outline(f, "mm", height=500), read_outline(example("square.csv"), "mm",
                                                                   height=500))


@pytest.mark.parametrize("files", [
    [("slot.dxf", {"height": 500}), ("slot.csv", {"height": 500}), ("slot_wall.step", {})],
    [("chamfered_square.dxf", {"height": 500}), ("chamfered_square.svg", {"height": 500})],
    [("rounded_square.dxf", {"height": 500}), ("rounded_square.svg", {"height": 500})],
    [("l_shape.dxf", {"height": 500}), ("l_shape.csv", {"height": 500}),
     ("l_shape.svg", {"height": 500})],
], ids=["slot", "chamfered", "rounded", "L"])
def test_formats_agree(files):
    outlines = [read_outline(example(f), "mm", **kw) for f, kw in files]
    for o in outlines[1:]:
        same_outline(outlines[0], o)


def test_example_geometry_is_what_was_drawn():
    slot = read_outline(example("slot.dxf"), "mm", height=500)
    assert slot.area() == pytest.approx(1.2 * 0.3, abs=1e-14)
    cham = read_outline(example("chamfered_square.dxf"), "mm", height=500)
    assert sorted(a for _, a in cham.corners()) == pytest.approx([135.0] * 8)
    rounded = read_outline(example("rounded_square.dxf"), "mm", height=500)
    r = 0.12  # 60 mm bulge arcs on x3 = 1
    assert rounded.area() == pytest.approx(0.64 - (4 - math.pi) * r * r, abs=1e-13)
    assert [p.kind for p in rounded.pieces].count("arc") == 4 and rounded.corners() == []
    ell = read_outline(example("l_shape.dxf"), "mm", height=500)
    assert sorted(a for _, a in ell.corners()) == pytest.approx([90.0] * 5 + [270.0])
    from fem_hopper.geometry.describe import is_star_shaped

    assert not is_star_shaped(ell) and is_star_shaped(cham)


def test_circle_dxf_is_the_cone():
    o = read_outline(example("circle.dxf"), "mm", height=500)
    cone = outline_from_shape(Cone(30.0))
    (arc,) = o.pieces
    assert arc.kind == "arc" and arc.radius == pytest.approx(cone.pieces[0].radius, rel=1e-12)
    assert np.allclose(arc.center, 0.0, atol=1e-15)
    assert o.area() == pytest.approx(cone.area(), rel=1e-12)


# ---- placement --------------------------------------------------------------------------
def test_units_and_apex_placement():
    mm = read_outline(example("square.csv"), "mm", height=500)
    inch = read_outline(example("square.csv"), "inch", height=500)  # same numbers, other unit
    assert inch.area() == pytest.approx(mm.area(), rel=1e-14)  # placement lengths share units
    shifted = read_outline(example("square.csv"), "mm", height=500, apex=(50.0, -100.0))
    assert np.allclose([p.start for p in shifted.pieces],
                       [p.start - [0.1, -0.2] for p in mm.pieces], atol=1e-15)
    assert shifted.source["apex_m"] == pytest.approx([0.05, -0.1])
    assert shifted.source["height_m"] == pytest.approx(0.5)


def test_two_sections_recover_the_apex():
    o = read_outline(example("offset_pyramid_rim.dxf"), "mm",
                     outlet=example("offset_pyramid_outlet.dxf"),
                     z_rim=500.0, z_outlet=150.0)
    assert o.source["apex_m"] == pytest.approx([0.03, -0.02], abs=1e-12)
    assert o.source["apex_z_m"] == pytest.approx(0.0, abs=1e-12)
    assert o.source["height_m"] == pytest.approx(0.5, rel=1e-12)
    same_outline(o, read_outline(example("square.dxf"), "mm", height=500))


def test_step_wall_recovers_apex():
    o = read_outline(example("square_pyramid_wall.step"), "mm")
    assert o.source["apex_z_m"] == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(o.source["apex_m"], 0.0, atol=1e-9)
    assert o.source["self_similarity_deviation"] < 1e-9


@pytest.mark.parametrize("kw", [
    {"path": "transition_wall.step"},
    {"path": "transition_rim.dxf", "outlet": "transition_outlet.dxf", "z_rim": 500, "z_outlet": 100},
], ids=["step-wall", "two-sections"])
def test_transition_hopper_rejected(kw):
    kw = dict(kw)
    path = example(kw.pop("path"))
    if "outlet" in kw:
        kw["outlet"] = example(kw["outlet"])
    with pytest.raises(InputError, match="not self-similar.*transition hopper"):
        read_outline(path, "mm", **kw)


def test_scene_table(tmp_path):
    o = outline_from_table({"file": "square.dxf", "units": "mm", "height": 500}, base_dir=MESHES)
    assert o.area() == pytest.approx(0.64)
    with pytest.raises(InputError, match="hopper.file missing"):
        outline_from_table({"units": "mm"})


# ---- readers in detail --------------------------------------------------------------------
def _svg_path(tmp_path, d, name="p.svg"):
    """An SVG file holding one path ``d``, in user units (no width/height)."""
    return _txt(tmp_path, name, f'<svg xmlns="http://www.w3.org/2000/svg"><path d="{d}"/></svg>')


def test_svg_arcs_and_compact_flags(tmp_path):
    # half disc of radius 5 (flags glued, relative commands)
    o, _ = read_drawing(_svg_path(tmp_path, "m-5,0 h10 a5,5 0 01-10,0 z"), "m")
    assert [p.kind for p in o.pieces].count("arc") == 1
    assert o.area() == pytest.approx(math.pi * 25 / 2, rel=1e-14)
    # parabola over [0, 10] of height 5 (area 2/3 * 10 * 5) closed by a cubic below the axis
    # (Green's formula on the Bernstein polynomials: 18)
    quad, _ = read_drawing(_svg_path(tmp_path, "M0,0 Q 5,10 10,0 C 10,-3 0,-3 0,0 Z"), "m")
    assert quad.area() == pytest.approx(100 / 3 + 18, rel=1e-12)


def test_dxf_spline_is_exact(tmp_path):
    doc = ezdxf.new()
    msp = doc.modelspace()
    ctrl = [(1, 0), (1, 1), (0, 2), (-1, 1), (-1, 0)]
    sp = msp.add_open_spline(ctrl, degree=3)
    msp.add_line((-1, 0), (1, 0))
    f = tmp_path / "spline.dxf"
    doc.saveas(f)
    o, _ = read_drawing(str(f), "m")
    (spline,) = [p for p in o.pieces if p.kind == "spline"]
    tool = sp.construction_tool()
    t = np.linspace(0, tool.max_t, 50)
    want = np.array([(p[0], p[1]) for p in tool.points(t)])
    got = spline.point(t / tool.max_t)
    if np.linalg.norm(got[0] - want[0]) > 1e-12:  # the outline may run it backwards
        got = spline.point(1.0 - t / tool.max_t)
    assert np.abs(got - want).max() < 1e-13


def test_dxf_mirrored_arc(tmp_path):
    """An ARC with extrusion (0, 0, -1) (mirrored in many CAD exports) keeps its WCS ends."""
    doc = ezdxf.new()
    msp = doc.modelspace()
    arc = msp.add_arc((0, 0), 1.0, 30, 150, dxfattribs={"extrusion": (0, 0, -1)})
    s, e = np.array(arc.start_point)[:2], np.array(arc.end_point)[:2]
    msp.add_line(tuple(s), tuple(e))
    f = tmp_path / "mirrored.dxf"
    doc.saveas(f)
    o, _ = read_drawing(str(f), "m")
    a = [p for p in o.pieces if p.kind == "arc"][0]
    ends = sorted([tuple(np.round(a.start, 12)), tuple(np.round(a.end, 12))])
    assert ends == sorted([tuple(np.round(s, 12)), tuple(np.round(e, 12))])
    # and passes through the WCS image of its OCS mid-angle
    (want,) = [np.array(v)[:2] for v in arc.vertices([90.0])]
    assert np.allclose(a.point(0.5), want, atol=1e-12)


# ---- bad files ------------------------------------------------------------------------------
def _dxf(tmp_path, name, build, insunits=4):  # ezdxf.new() says metres otherwise
    doc = ezdxf.new()
    if insunits is not None:
        doc.header["$INSUNITS"] = insunits
    build(doc.modelspace())
    f = tmp_path / name
    doc.saveas(f)
    return str(f)


def _txt(tmp_path, name, text):
    f = tmp_path / name
    f.write_text(text)
    return str(f)


SQ = [(-200, -200), (200, -200), (200, 200), (-200, 200)]


@pytest.mark.parametrize("case, match", [
    ("units-missing", "units missing"),
    ("units-unknown", "expected one of"),
    ("units-contradict", "declares 'mm'"),
    ("format", "unknown outline format"),
    ("missing-file", "no such file"),
    ("not-dxf", "not a readable DXF"),
    ("open", "outline is open"),
    ("two-loops", "2 closed loops"),
    ("branch", "3 curves meet"),
    ("csv-two-loops", "2 loops"),
    ("csv-garbage", "line 3 is not a point"),
    ("csv-duplicate", "degenerate"),
    ("bow-tie", "intersects itself"),
    ("height-missing", "height missing"),
    ("too-wide", "wall half-angle reaches"),
    ("axis-outside", "axis point .* not strictly inside"),
    ("svg-no-moveto", "does not start with a moveto"),
    ("step-garbage", "OpenCASCADE could not read|holds no shapes"),
    ("empty-layer", "no lines, arcs"),
])
def test_bad_files(tmp_path, case, match):
    kw = {"units": "mm", "height": 500}
    if case == "units-missing":
        path, kw = example("square.dxf"), {"units": None, "height": 500}
    elif case == "units-unknown":
        path, kw = example("square.dxf"), {"units": "furlong", "height": 500}
    elif case == "units-contradict":
        path, kw = example("square.dxf"), {"units": "inch", "height": 500}
    elif case == "format":
        path = _txt(tmp_path, "a.docx", "x")
    elif case == "missing-file":
        path = str(tmp_path / "nope.dxf")
    elif case == "not-dxf":
        path = _txt(tmp_path, "bad.dxf", "this is not a drawing\n")
    elif case == "open":
        path = _dxf(tmp_path, "open.dxf", lambda m: m.add_lwpolyline(SQ, close=False))
    elif case == "two-loops":
        path = _dxf(tmp_path, "two.dxf", lambda m: (m.add_lwpolyline(SQ, close=True),
                                                    m.add_circle((0, 0), 50)))
    elif case == "branch":
        path = _dxf(tmp_path, "branch.dxf", lambda m: (m.add_lwpolyline(SQ, close=True),
                                                       m.add_line((-200, -200), (0, 0))))
    elif case == "csv-two-loops":
        path = _txt(tmp_path, "two.csv", "0,0\n1,0\n0,1\n\n5,5\n6,5\n5,6\n")
    elif case == "csv-garbage":
        path = _txt(tmp_path, "g.csv", "x,y\n-100,-100\nabc,1\n")
    elif case == "csv-duplicate":
        path = _txt(tmp_path, "d.csv", "-100,-100\n100,-100\n100,-100\n100,100\n-100,100\n")
    elif case == "bow-tie":
        path = _txt(tmp_path, "bow.csv", "-100,-100\n100,100\n100,-100\n-100,100\n")
    elif case == "height-missing":
        path, kw = example("square.csv"), {"units": "mm"}
    elif case == "too-wide":
        path, kw = example("square.csv"), {"units": "mm", "height": 30}
    elif case == "axis-outside":
        path, kw = example("square.csv"), {"units": "mm", "height": 500, "apex": (300, 0)}
    elif case == "svg-no-moveto":
        path = _svg_path(tmp_path, "S 200,200 200,0 L -200,0 Z")
    elif case == "step-garbage":
        path = _txt(tmp_path, "bad.step", "ISO-10303-21;\nnonsense\n")
    elif case == "empty-layer":
        path = example("square.dxf")
        kw = {"units": "mm", "height": 500, "layer": "NOPE"}
    with pytest.raises(InputError, match=match):
        read_outline(path, **kw)


# ---- inputs that used to crash: each reads (and meshes) or is refused in one line ----------
PX = 96 / 25.4  # CSS pixels per millimetre
SVG_MM = ('<svg xmlns="http://www.w3.org/2000/svg" width="600mm" height="600mm" '
          'viewBox="-300 -300 600 600">{}</svg>')


def _closed_dxf_spline(m):
    m.add_spline().set_closed([(250, 0, 0), (150, 220, 0), (-120, 240, 0), (-260, 0, 0),
                               (-120, -240, 0), (150, -220, 0)], degree=3)


def _rational_circle(m):  # a full circle as a closed rational SPLINE (FreeCAD exports these)
    from ezdxf.math import rational_bspline_from_arc

    bs = rational_bspline_from_arc(center=(0, 0), radius=200, start_angle=0, end_angle=360)
    m.add_rational_spline(bs.control_points, bs.weights(), degree=bs.degree, knots=bs.knots())


def _dense_ellipse_csv(tmp_path):
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    return _txt(tmp_path, "dense.csv", "".join(f"{200 * math.cos(a)!r},{100 * math.sin(a)!r}\n"
                                                for a in t))


def _shoelace(pts, height=500.0):
    x, y = pts[:, 0], pts[:, 1]
    return abs(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) / height**2


def _flattened_area(path):
    """Area on x3 = 1 of the curves as drawn, computed without the reader.

    A closed periodic SPLINE (uniform knots, poles wrapped) is the textbook uniform
    cubic B-spline, segment by segment (ezdxf's own evaluation of such splines runs
    outside their domain, so it is no reference); anything else is ezdxf's flattening.
    """
    doc = ezdxf.readfile(path)
    pts = []
    for e in doc.modelspace():
        if e.dxftype() == "SPLINE" and e.closed:
            P = np.array([tuple(p)[:2] for p in e.control_points])
            s = np.linspace(0, 1, 2000, endpoint=False)[:, None]
            basis = [(1 - s) ** 3, 3 * s**3 - 6 * s**2 + 4, -3 * s**3 + 3 * s**2 + 3 * s + 1, s**3]
            for i in range(len(P) - 3):
                pts.extend(sum(b * P[i + j] for j, b in enumerate(basis)) / 6)
        else:
            pts.extend(tuple(v)[:2] for v in e.flattening(1e-4))
    return _shoelace(np.array(pts))


# id: (make the input file, read_outline keywords, expected area on x3 = 1 or the words
# of the refusal, extra check of the outline)
CRASH_CASES = {
    # a periodic spline in one piece went to gmsh as one B-spline from a point back to it
    "csv-spline-repo-square": (lambda tp: example("square.csv"), {"spline": True}, None,
                               lambda o: [p.kind for p in o.pieces] == ["spline"]),
    "csv-spline": (lambda tp: _txt(tp, "seven.csv", "".join(
        f"{200 * math.cos(a) + 20 * math.cos(3 * a)!r} {200 * math.sin(a)!r}\n"
        for a in np.linspace(0, 2 * np.pi, 7, endpoint=False))), {"spline": True}, None, None),
    "dxf-closed-spline": (lambda tp: _dxf(tp, "closed.dxf", _closed_dxf_spline), {},
                          "flattened", lambda o: o.corners() == []),
    "dxf-closed-rational-spline": (lambda tp: _dxf(tp, "rational.dxf", _rational_circle), {},
                                   math.pi * 0.4**2, lambda o: o.corners() == []),
    # the duplicate closing sample of a whole ellipse broke the interpolation
    "dxf-closed-ellipse": (lambda tp: _dxf(tp, "ellipse.dxf", lambda m: m.add_ellipse(
        (0, 0), (250, 0, 0), ratio=0.6)), {}, math.pi * 0.5 * 0.3, None),
    # S/T with no previous curve (and no M) crashed the hand-written parser
    "svg-path-starts-with-S": (lambda tp: _txt(tp, "s.svg", SVG_MM.format(
        '<path d="S 200,200 200,0 L -200,0 Z"/>')), {}, ["s.svg", "S 200,200", "moveto (M)"], None),
    "svg-path-starts-with-T": (lambda tp: _txt(tp, "t.svg", SVG_MM.format(
        '<path d="T 200,0 L 0,200 Z"/>')), {}, ["t.svg", "T 200,0", "moveto (M)"], None),
    # 300 mm across a viewBox of 1133.86 px: read as mm, the area was 14 times too large
    "svg-mm-width-px-viewbox": (lambda tp: _txt(tp, "px.svg", (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="300mm" height="300mm" viewBox="'
        f'{-150 * PX!r} {-150 * PX!r} {300 * PX!r} {300 * PX!r}"><path d="M {-100 * PX!r},'
        f'{-100 * PX!r} h {200 * PX!r} v {200 * PX!r} h {-200 * PX!r} z"/></svg>')), {},
        0.4**2, lambda o: len(o.corners()) == 4),
    # transforms were refused: a turned square in nested groups, a skewed ellipse
    "svg-group-transforms": (lambda tp: _txt(tp, "groups.svg", SVG_MM.format(
        '<g transform="translate(10,20)"><g transform="rotate(30)"><path transform="scale(2)" '
        'd="M -50,-50 h 100 v 100 h -100 z"/></g></g>')), {}, 0.4**2,
        lambda o: sorted(a for _, a in o.corners()) == pytest.approx([90.0] * 4)),
    "svg-skewed-ellipse": (lambda tp: _txt(tp, "ellipse.svg", SVG_MM.format(
        '<g transform="rotate(20) skewX(15)"><ellipse cx="0" cy="0" rx="200" ry="120"/></g>')),
        {}, math.pi * 0.4 * 0.24, None),
    # 40 points of a smooth wall were 40 corners, each refined by the mesher
    "csv-dense-smooth-curve": (_dense_ellipse_csv, {}, None, lambda o: o.corners() == []),
    "svg-malformed-path": (lambda tp: _txt(tp, "bad.svg", SVG_MM.format(
        '<path id="wall" d="M 0,0 L 10"/>')), {}, ["bad.svg", "malformed path data", "wall"], None),
    "svg-distorted-viewbox": (lambda tp: _txt(tp, "distorted.svg", (
        '<svg xmlns="http://www.w3.org/2000/svg" width="600mm" height="300mm" '
        'viewBox="-300 -300 600 600"><circle r="200"/></svg>')), {},
        ["distorted.svg", "width and height"], None),
    "dxf-spline-not-plan-view": (lambda tp: _dxf(tp, "tilted.dxf", lambda m: m.add_open_spline(
        [(0, 0, 0), (100, 0, 50), (100, 100, 0), (0, 100, 0)])), {},
        ["tilted.dxf", "not in a horizontal plane"], None),
}


@pytest.mark.parametrize("case", list(CRASH_CASES))
def test_inputs_that_crashed(tmp_path, case):
    from fem_hopper.geometry.mesh import triangulate

    make, kw, expected, check = CRASH_CASES[case]
    path = make(tmp_path)
    if isinstance(expected, list):  # refused, in one line naming the file and the cause
        with pytest.raises(InputError) as err:
            read_outline(path, "mm", height=500, **kw)
        msg = str(err.value)
        assert "\n" not in msg and all(w in msg for w in expected), msg
        return
    o = read_outline(path, "mm", height=500, **kw)
    if expected == "flattened":
        expected = _flattened_area(path)
    if expected is not None:
        assert o.area() == pytest.approx(expected, rel=1e-5 if case.startswith("dxf-closed-s")
                                         else 1e-9)
    assert check is None or check(o)
    xy, tri, info = triangulate(o, mesh_size=o.size / 10)  # gmsh crashed on the splines
    a = xy[tri]
    e1, e2 = a[:, 1] - a[:, 0], a[:, 2] - a[:, 0]
    triangulated_area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    assert triangulated_area == pytest.approx(o.area(), rel=0.03)


# ---- outlines as common tools export them (meshes/make_examples.py) -----------------------
INKSCAPE = {"height": 500, "apex": (300, -300)}  # the apex below the page centre


@pytest.mark.parametrize("name, kw, twin, area, kinds", [
    ("inkscape_square.svg", INKSCAPE, "square.dxf", 0.64, None),
    ("inkscape_rounded_square.svg", INKSCAPE, "rounded_square.dxf", None, None),
    ("inkscape_circle.svg", INKSCAPE, "circle.dxf", math.pi * math.tan(math.radians(30)) ** 2, None),
    ("librecad_slot.dxf", {"height": 500}, None, 0.9 * 0.3 + math.pi * 0.15**2,
     ["arc", "arc", "line", "line"]),
    ("librecad_spline.dxf", {"height": 500}, None, "flattened", ["spline"]),
    ("freecad_ellipse.dxf", {"height": 500}, None, math.pi * 0.5 * 0.3, ["spline"]),
    ("freecad_d_shape.dxf", {"height": 500}, None, "flattened", ["spline", "spline"]),
])
def test_tool_exports(name, kw, twin, area, kinds):
    from fem_hopper.geometry.mesh import triangulate

    o = read_outline(example(name), "mm", **kw)
    if twin is not None:  # the same outline to 1e-9 (a mesh may differ: rounding of transforms)
        same_outline(o, read_outline(example(twin), "mm", height=500))
    if area == "flattened":
        assert o.area() == pytest.approx(_flattened_area(example(name)), rel=1e-5)
    elif area is not None:
        assert o.area() == pytest.approx(area, rel=1e-10)
    if kinds is not None:
        assert sorted(p.kind for p in o.pieces) == kinds and o.corners() == []
    xy, tri, info = triangulate(o, mesh_size=0.1)
    assert info["cells"] > 50


def test_ellipse_is_the_ellipse():
    """freecad_ellipse.dxf: the fitted spline lies on the drawn ellipse to 1e-10."""
    o = read_outline(example("freecad_ellipse.dxf"), "mm", height=500)
    xy = o.pieces[0].point(np.random.default_rng(2).uniform(0, 1, 20000))
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    u, v = xy @ np.array([c, s]), xy @ np.array([-s, c])  # the ellipse's own axes
    assert np.abs(np.hypot(u / 0.5, v / 0.3) - 1).max() < 1e-10
    assert o.wall_half_angles() == pytest.approx([math.degrees(math.atan(0.3)),
                                                  math.degrees(math.atan(0.5))], abs=1e-8)


def test_full_circles_are_canonical(tmp_path):
    """Every circle, however drawn, is the arc (-pi, pi) the cone gets: the same gmsh mesh."""
    import gmsh

    from fem_hopper.geometry.mesh import gmsh_session, triangulate

    r = 500 * math.tan(math.radians(30))
    brep = str(tmp_path / "circle.brep")
    with gmsh_session():
        loop = gmsh.model.occ.addCurveLoop([gmsh.model.occ.addCircle(0, 0, 500, r)])
        gmsh.model.occ.addPlaneSurface([loop])
        gmsh.model.occ.synchronize()
        gmsh.write(brep)
    # (file, placement, its numbers reach the plane bit for bit as the cone's: the same
    # mesh; a circle's mesh changes with the last bit of its radius or centre)
    files = [
        (example("circle.dxf"), {}, True),
        (_dxf(tmp_path, "arcs.dxf", lambda m: (m.add_arc((0, 0), r, 90, 270),
                                                 m.add_arc((0, 0), r, 270, 90))), {}, True),
        (_txt(tmp_path, "c.svg", SVG_MM.format(f'<circle cx="0" cy="0" r="{r!r}"/>')), {}, True),
        (brep, {}, False),  # centre and radius from samples of the OCC curve
        (example("inkscape_circle.svg"), {"apex": (300, -300)}, False),  # transforms round
    ]
    cone = outline_from_shape(Cone(30.0))
    xy0, tri0, _ = triangulate(cone, mesh_size=0.1)
    for path, kw, exact in files:
        o = read_outline(path, "mm", height=500, **kw)
        (arc,) = o.pieces
        assert (arc.kind, arc.angle0, arc.angle1) == ("arc", -math.pi, math.pi), path
        assert arc.radius == pytest.approx(cone.pieces[0].radius, rel=1e-12)
        assert np.allclose(arc.center, 0.0, atol=1e-15)
        if exact:
            xy, tri, _ = triangulate(o, mesh_size=0.1)
            assert np.array_equal(tri, tri0) and np.allclose(xy, xy0, atol=1e-12), path


def _fit_closed(m):
    t = np.linspace(0, 2 * np.pi, 9)[:-1]
    m.add_spline([(220 * math.cos(a), 150 * math.sin(a)) for a in t]).closed = True


def _nested_blocks(doc):
    doc.blocks.new("INNER").add_lwpolyline(SQ, close=True)
    doc.blocks.new("OUTER").add_blockref("INNER", (0, 0))
    doc.modelspace().add_blockref("OUTER", (0, 0))


def _squashed_circle(doc):  # a CIRCLE in a block inserted at half height: an ellipse
    doc.blocks.new("C").add_circle((0, 0), 200)
    doc.modelspace().add_blockref("C", (0, 0), dxfattribs={"xscale": 1.0, "yscale": 0.5})


@pytest.mark.parametrize("build, area, kinds, corners", [
    (lambda doc: _fit_closed(doc.modelspace()), (math.pi * 0.44 * 0.3, 2e-3), ["spline"], 0),
    (_nested_blocks, (0.64, 1e-14), ["line"] * 4, 4),
    (_squashed_circle, (math.pi * 0.4 * 0.2, 1e-10), ["spline"], 0),
], ids=["closed-fit-point-spline", "nested-blocks", "squashed-circle"])
def test_dxf_variants(tmp_path, build, area, kinds, corners):
    """What exporters also write: a closed SPLINE by fit points only (LibreCAD), blocks in
    blocks, a circle inserted with unequal scales."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    build(doc)
    f = str(tmp_path / "variant.dxf")
    doc.saveas(f)
    o = read_outline(f, "mm", height=500)
    assert [p.kind for p in o.pieces] == kinds and len(o.corners()) == corners
    assert o.area() == pytest.approx(area[0], rel=area[1])
    first = ezdxf.readfile(f).modelspace()[0]
    if first.dxftype() == "SPLINE":  # the closed curve passes through every fit point
        fit = np.array([tuple(p)[:2] for p in first.fit_points]) / 500
        d = np.linalg.norm(o.pieces[0].point(np.linspace(0, 1, 20001))[:, None] - fit[None], axis=2)
        assert o.pieces[0].periodic and d.min(axis=0).max() < 1e-4


def test_clockwise_bulges(tmp_path):
    """A polyline drawn clockwise has negative bulges: the same rounded square."""
    chamfer = [(-140, -200), (140, -200), (200, -140), (200, 140), (140, 200), (-140, 200),
               (-200, 140), (-200, -140)]  # meshes/make_examples.py CHAMFER
    b = -math.tan(math.radians(90.0) / 4)
    pts = [(x, y, bb) for (x, y), bb in zip(chamfer[::-1], [0, b, 0, b, 0, b, 0, b])]
    path = _dxf(tmp_path, "cw.dxf", lambda m: m.add_lwpolyline(pts, format="xyb", close=True))
    same_outline(read_outline(path, "mm", height=500),
                 read_outline(example("rounded_square.dxf"), "mm", height=500))


# ---- describe -------------------------------------------------------------------------------
def test_describe_outline(tmp_path):
    from fem_hopper.geometry.describe import describe_outline

    png = tmp_path / "l.png"
    s = describe_outline(example("l_shape.dxf"), str(png), units="mm", height=500)
    assert png.stat().st_size > 10000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    json.dumps(s)
    assert s["star_shaped"] is False and len(s["corners"]) == 6
    assert s["wall_half_angle_deg"] == pytest.approx([math.degrees(math.atan(0.2)),
                                                      math.degrees(math.atan(0.8 * math.sqrt(2)))])
    assert s["mesh"]["cells"] > 100 and s["mesh"]["h_min"] < s["mesh"]["mesh_size"]
    s2 = describe_outline(outline_from_shape(Cone(30.0)))
    assert s2["star_shaped"] is True and s2["corners"] == [] and "png" not in s2
