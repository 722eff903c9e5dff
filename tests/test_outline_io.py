"""CAD outlines: each format gives the same outline and mesh; placement; bad files."""

import json
import math
import os

import numpy as np
import pytest

from fem_hopper.errors import InputError
from fem_hopper.geometry.cad import outline_from_table, read_drawing, read_outline
from fem_hopper.geometry.outline import PlanarOutline, outline_from_shape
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
    from test_geometry import mesh_area, n_tagged

    from fem_hopper.geometry.mesh import build_mesh

    got = []
    for f, kw in (SQUARE_FILES[0], SQUARE_FILES[1], SQUARE_FILES[4]):
        md = build_mesh(read_outline(example(f), "mm", **kw), mesh_size=0.1, order=2,
                        corner_size=0.02)
        got.append((md.info["cells"], n_tagged(md, md.wall_tag), mesh_area(md), md.info["corners"]))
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
