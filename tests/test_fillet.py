"""Rounded corners (``hopper.corner_radius``, :mod:`fem_hopper.geometry.fillet`): exact
areas of the rounded polygons, tangency to lines and arcs, the largest radius that fits,
and the refusals."""

import math
import os

import numpy as np
import pytest

from fem_hopper.errors import InputError
from fem_hopper.geometry.cad import outline_from_table, read_outline
from fem_hopper.geometry.fillet import round_corners
from fem_hopper.geometry.outline import Arc, Line, PlanarOutline, Spline, polygon_outline

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CHAMFERED = os.path.join(ROOT, "meshes", "chamfered_square.dxf")


def _cut_area(turn, r):
    """Area a fillet of radius ``r`` cuts off a corner whose tangent turns by ``turn``."""
    return r * r * (math.tan(turn / 2) - turn / 2)


def _joints(outline):
    """Largest gap and largest tangent turn (radians) over the outline's joints."""
    gap = turn = 0.0
    for a, b in zip(outline.pieces[-1:] + outline.pieces[:-1], outline.pieces):
        ta, tb = a.tangent(1.0), b.tangent(0.0)
        gap = max(gap, float(np.linalg.norm(a.end - b.start)))
        turn = max(turn, abs(math.atan2(ta[0] * tb[1] - ta[1] * tb[0], float(ta @ tb))))
    return gap, turn


L_SHAPE = [(-1, -1), (1, -1), (1, 0), (0, 0), (0, 1), (-1, 1)]  # one re-entrant corner
CHAMFER = [(x / 500, y / 500) for x, y in [(-140, 200), (140, 200), (200, 140), (200, -140),
                                            (140, -200), (-140, -200), (-200, -140), (-200, 140)]]


@pytest.mark.parametrize("points, axis, r, cut", [
    ([(-1, -1), (1, -1), (1, 1), (-1, 1)], (0, 0), 0.2, 4 * _cut_area(math.pi / 2, 0.2)),
    # five convex corners lose area, the re-entrant one gains the same amount
    (L_SHAPE, (-0.5, -0.5), 0.2, 4 * _cut_area(math.pi / 2, 0.2)),
    (CHAMFER, (0, 0), 0.02, 8 * _cut_area(math.pi / 4, 0.02)),
])
def test_rounded_polygons_have_the_exact_area_and_no_corners(points, axis, r, cut):
    sharp = polygon_outline(points, axis=axis)
    rounded = round_corners(sharp, r).validate()
    assert rounded.area() == pytest.approx(sharp.area() - cut, rel=1e-13)
    assert rounded.corners(min_angle_deg=1e-6) == []
    gap, turn = _joints(rounded)
    assert gap < 1e-12 and turn < 1e-12
    arcs = [p for p in rounded.pieces if p.kind == "arc"]
    assert len(arcs) == len(points) and all(a.radius == pytest.approx(r) for a in arcs)


def test_square_perimeter():
    r = 0.25
    rounded = round_corners(polygon_outline([(-1, -1), (1, -1), (1, 1), (-1, 1)]), r)
    assert rounded.perimeter() == pytest.approx(8 - 8 * r + 2 * math.pi * r, rel=1e-14)


def test_fillet_between_a_line_and_an_arc_touches_both():
    """The D-shape: a diameter and a half circle of radius 1 meet at right angles; the
    fillet's centre lies r from the line and 1 - r from the circle's centre."""
    D = PlanarOutline([Line((0, -1), (0, 1)), Arc((0, 0), 1, math.pi / 2, -math.pi / 2)],
                      axis=(0.3, 0.0))
    assert len(D.corners()) == 2
    r = 0.1
    rounded = round_corners(D, r).validate()
    fillets = [p for p in rounded.pieces if p.kind == "arc" and p.radius == pytest.approx(r)]
    assert len(fillets) == 2
    for f in fillets:
        assert abs(f.center[0]) == pytest.approx(r, rel=1e-12)
        assert np.linalg.norm(f.center) == pytest.approx(1 - r, rel=1e-12)
    gap, turn = _joints(rounded)
    assert gap < 1e-12 and turn < 1e-12 and rounded.corners(min_angle_deg=1e-6) == []
    assert rounded.area() < D.area()


def test_a_radius_too_large_names_the_largest_that_fits():
    """The chamfers are 60 sqrt 2 mm long and turn by 45 degrees at both ends: fillets fit
    up to 60 sqrt 2 / (2 tan 22.5) = 102.4 mm."""
    largest = 60 * math.sqrt(2) / (2 * math.tan(math.radians(22.5)))
    with pytest.raises(InputError, match=r"hopper.corner_radius = 500 mm is too large .* about "
                                         r"102.4 mm"):
        read_outline(CHAMFERED, "mm", height=500, corner_radius=500)
    read_outline(CHAMFERED, "mm", height=500, corner_radius=0.999 * largest)  # fits
    with pytest.raises(InputError, match="too large"):
        read_outline(CHAMFERED, "mm", height=500, corner_radius=1.001 * largest)


def test_corners_of_a_spline_are_refused():
    spline = Spline(np.array([[1.0, -1.0], [1.5, 0.0], [1.0, 1.0]]))
    outline = PlanarOutline([Line((-1, 1), (-1, -1)), Line((-1, -1), (1, -1)), spline,
                             Line((1, 1), (-1, 1))])
    with pytest.raises(InputError, match="spline"):
        round_corners(outline, 0.1)


def test_the_scene_key_rounds_the_placed_section():
    """``corner_radius`` is in drawing units: 10 mm at 500 mm above the apex is 0.02 on the
    plane x3 = 1; the source records it."""
    table = {"file": CHAMFERED, "units": "mm", "height": 500.0}
    sharp = outline_from_table(table)
    rounded = outline_from_table(dict(table, corner_radius=10.0))
    assert rounded.area() == pytest.approx(sharp.area() - 8 * _cut_area(math.pi / 4, 0.02),
                                           rel=1e-12)
    assert rounded.source["corner_radius"] == pytest.approx(0.01)  # metres in the drawing
    assert len(sharp.corners()) == 8 and rounded.corners() == []


@pytest.mark.parametrize("name", sorted(
    f for f in os.listdir(os.path.join(ROOT, "meshes"))
    if f.endswith((".dxf", ".svg", ".csv", ".step")) and not f.startswith(("transition", "offset_pyramid"))))
def test_every_shipped_outline_can_be_rounded(name):
    """Each drawing in ``meshes/`` read with a 5 mm radius: valid, without corners, and
    unchanged when it had none."""
    kwargs = {} if name.endswith("_wall.step") else {"height": 500}  # a surface: no placement
    if name.startswith("inkscape_"):
        kwargs["apex"] = (300.0, -300.0)  # drawn on a page (meshes/README.md)
    path = os.path.join(ROOT, "meshes", name)
    sharp = read_outline(path, "mm", **kwargs)
    rounded = read_outline(path, "mm", corner_radius=5.0, **kwargs)
    assert rounded.corners() == []
    if sharp.corners():
        assert len(rounded.pieces) == len(sharp.pieces) + len(sharp.corners())
        assert rounded.area() < sharp.area() or any(a > 180 for _, a in sharp.corners())
    else:
        assert rounded.area() == sharp.area()
