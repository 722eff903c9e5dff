"""DXF drawings of a cross-section, read with ``ezdxf``.

Reads, from the model space (and the blocks it INSERTs, at any depth): LINE, ARC,
CIRCLE, LWPOLYLINE and 2D POLYLINE with bulges, SPLINE and ELLIPSE, as exported by
AutoCAD, LibreCAD, FreeCAD, QCAD and the like.  Everything else (text, dimensions,
hatches, points) is ignored.

Conventions:
    * the section is drawn in plan view: every curve lies in a horizontal plane
      (entities with a mirrored object coordinate system, extrusion ``(0, 0, -1)``,
      are mapped to world coordinates; tilted ones are refused);
    * ``$INSUNITS``, when the file sets it, must agree with ``hopper.units``;
    * a ``layer`` keeps only that layer's entities;
    * bulges are arcs (``ezdxf.math.bulge_to_arc``); a CIRCLE is the canonical full
      circle; a non-rational SPLINE is that very B-spline (clamped or not, closed
      periodic ones included), and a closed one given by fit points only is the
      periodic cubic spline through them; rational splines and ellipses (whole or
      arcs) are fitted quintic splines (:func:`~fem_hopper.geometry.pieces.fitted_spline`).
"""

import math
import os

import numpy as np

from ..errors import InputError
from .pieces import Arc, Line, Spline, diameter, fitted_spline, full_circle
from .placement import UNITS

__all__ = ["read_dxf"]

_DXF_INSUNITS = {1: "inch", 2: "ft", 4: "mm", 5: "cm", 6: "m"}


def _bulge_piece(p0, p1, bulge):
    """Segment ``p0 -> p1`` of a polyline: straight, or the arc of ``bulge = tan(sweep/4)``."""
    from ezdxf.math import bulge_to_arc

    if abs(bulge) < 1e-12:
        return Line(p0, p1)
    center, a_start, a_end, radius = bulge_to_arc(p0, p1, bulge)
    # ezdxf's arc runs counter-clockwise from a_start to a_end: from p0 when the bulge
    # is positive, from p1 when it is negative (the segment then turns clockwise)
    sweep = (a_end - a_start) % (2 * math.pi)
    if bulge > 0:
        return Arc((center.x, center.y), radius, a_start, a_start + sweep)
    return Arc((center.x, center.y), radius, a_end, a_end - sweep)


def _ocs_sign(entity, path):
    """+1 or -1 for an entity whose OCS z is the world's +z or -z; refuse tilted ones."""
    ez = entity.dxf.get("extrusion", None)
    if ez is None:
        return 1.0
    if abs(ez[0]) > 1e-9 or abs(ez[1]) > 1e-9:
        raise InputError(f"hopper.file = {path}: {entity.dxftype()} is not in the XY plane "
                         "(3D drawings: export the cross-section in plan view)")
    return 1.0 if ez[2] > 0 else -1.0


def _arc(entity, path):
    sign = _ocs_sign(entity, path)
    c = entity.ocs().to_wcs(entity.dxf.center)
    r = float(entity.dxf.radius)
    if entity.dxftype() == "CIRCLE":
        return full_circle((c[0], c[1]), r)
    s = entity.start_point  # world coordinates
    a0 = math.atan2(s[1] - c[1], s[0] - c[0])
    sweep = math.radians((entity.dxf.end_angle - entity.dxf.start_angle) % 360.0) or 2 * math.pi
    return Arc((c[0], c[1]), r, a0, a0 + sign * sweep)  # counter-clockwise in the OCS


def _polyline(entity, path):
    sign = _ocs_sign(entity, path)
    ocs = entity.ocs()
    if entity.dxftype() == "LWPOLYLINE":
        raw = list(entity.get_points("xyb"))
        pts = [ocs.to_wcs((x, y, entity.dxf.elevation)) for x, y, _ in raw]
        bulges = [b for _, _, b in raw]
        closed = entity.closed
    else:
        if not entity.is_2d_polyline:
            raise InputError(f"hopper.file = {path}: a 3D POLYLINE or mesh is not a planar outline")
        pts = [ocs.to_wcs(v.dxf.location) for v in entity.vertices]
        bulges = [float(v.dxf.get("bulge", 0.0)) for v in entity.vertices]
        closed = entity.is_closed
    xy = [(p[0], p[1]) for p in pts]
    n = len(xy)
    out = []
    for i in range(n if closed else n - 1):
        a, b = xy[i], xy[(i + 1) % n]
        if math.dist(a, b) > 0:
            out.append(_bulge_piece(a, b, sign * bulges[i]))  # a mirror turns bulges round
    return out


def _spline(entity, path):
    fit_only = entity.control_point_count() == 0
    raw = entity.fit_points if fit_only else entity.control_points
    pts = np.array([tuple(p) for p in raw], dtype=float).reshape(-1, 3)
    if np.ptp(pts[:, 2]) > 1e-9 * max(diameter(pts[:, :2]), 1e-300):
        raise InputError(f"hopper.file = {path}: a SPLINE is not in a horizontal plane "
                         "(export the cross-section in plan view)")
    if fit_only and entity.closed:  # ezdxf's interpolation of fit points ignores "closed"
        fit = pts[:, :2]
        if len(fit) > 3 and np.linalg.norm(fit[-1] - fit[0]) <= 1e-12 * diameter(fit):
            fit = fit[:-1]  # the first point repeated at the end
        return Spline(fit, periodic=True, degree=3)
    tool = entity.construction_tool()
    ctrl = np.array([tuple(p) for p in tool.control_points], dtype=float)
    knots, k = np.asarray(tool.knots(), dtype=float), tool.degree
    weights = np.asarray(tool.weights(), dtype=float) if tool.is_rational else None
    if weights is None or np.allclose(weights, weights[0]):
        return Spline.from_bspline(knots, ctrl[:, :2], k)
    lo, hi = knots[k], knots[len(ctrl)]
    ends = np.array([tuple(p)[:2] for p in tool.points([lo, hi])])
    closed = bool(entity.closed) or diameter(ends) <= 1e-12 * diameter(ctrl[:, :2])
    return fitted_spline(lambda t: np.array([tuple(p)[:2] for p in tool.points(t)]), lo, hi,
                         closed)


def _ellipse(entity, path):
    _ocs_sign(entity, path)
    ellipse = entity.construction_tool()  # world coordinates
    span = ellipse.param_span  # 2 pi for a whole ellipse
    t0 = float(entity.dxf.start_param)
    closed = abs(span - 2 * math.pi) <= 1e-12
    return fitted_spline(lambda t: np.array([(v.x, v.y) for v in ellipse.vertices(t)]),
                         t0, t0 + span, closed)


_READERS = {"LINE": lambda e, path: [Line(tuple(e.dxf.start)[:2], tuple(e.dxf.end)[:2])],
            "ARC": lambda e, path: [_arc(e, path)], "CIRCLE": lambda e, path: [_arc(e, path)],
            "LWPOLYLINE": _polyline, "POLYLINE": _polyline,
            "SPLINE": lambda e, path: [_spline(e, path)],
            "ELLIPSE": lambda e, path: [_ellipse(e, path)]}


def _entities(space):
    for e in space:
        if e.dxftype() == "INSERT":
            yield from _entities(e.virtual_entities())
        else:
            yield e


def read_dxf(path, units, layer=None):
    """Pieces (drawing units, any order) of the curves in a DXF file.

    Raises:
        InputError: not a DXF file, ``$INSUNITS`` contradicting ``units``, a curve
            out of the XY plane, or no curve (on ``layer``).
    """
    import ezdxf

    try:
        doc = ezdxf.readfile(path)
    except (OSError, ezdxf.DXFError) as exc:
        raise InputError(f"hopper.file = {path}: not a readable DXF file ({exc})") from exc
    declared = _DXF_INSUNITS.get(int(doc.header.get("$INSUNITS", 0)))
    if declared is not None and units is not None and UNITS.get(str(units).lower()) != UNITS[declared]:
        raise InputError(f"hopper.units = {units!r} but {os.path.basename(path)} declares "
                         f"{declared!r} ($INSUNITS): fix one of them")
    pieces = []
    for e in _entities(doc.modelspace()):
        if layer is not None and e.dxf.get("layer", "0") != layer:
            continue
        reader = _READERS.get(e.dxftype())
        if reader is not None:
            pieces.extend(reader(e, path))
    if not pieces:
        where = f" on layer {layer!r}" if layer is not None else ""
        raise InputError(f"hopper.file = {path}: no lines, arcs, polylines, splines or "
                         f"ellipses{where}")
    return pieces
