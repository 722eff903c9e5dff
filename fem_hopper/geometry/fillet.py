"""Rounding the sharp corners of an outline: tangent circular fillets of one radius.

Why.  With wall friction, the finite-element solutions do not converge at the 135 deg
corners of the chamfered square (``meshes/chamfered_square.dxf``; corners off the
section's mirror lines, Matsuoka-Nakai, ``mu_w = 0.3``): the P2 error of ``P`` against a
P3 solution on ``h = 0.0075`` stays at 1.0e-2, 1.2e-2, 8.3e-3 on ``h = 0.06, 0.03,
0.015``, the adaptive run's estimate stalls near 6e-3, and ``P`` at 0.002 from a corner
(on the plane ``x3 = 1``) differs by up to 28 % between corner cell sizes of 0.002 and
0.0005.  Without friction the same outline converges like ``h^2`` (2.3e-4, 6.3e-5,
1.7e-5, each estimate within 1 % of the true error).  Not every sharp corner does this:
a regular octagon's 135 deg corners, on its mirror lines, converge, slowly (5.2e-3,
3.6e-3 on ``h = 0.06, 0.03`` against P3 on 0.015), and the 4:1 slot's 90 deg corners,
off its mirror lines, converge (its default run resolves 1e-4,
``bench/results/accuracy.md``).  Why the chamfered square's do not is not known.  Real
hoppers are welded or folded, so their corners have a radius; given it
(``hopper.corner_radius``), the wall is tangent-continuous and the adaptive run meets
its target (radii of 20, 10 and 5 mm at the hard-case grid's settings; 3 mm needs more
than its 30 000 dofs).  ``bench/bench_corner_fillet.py`` measures all of this but the
slot.

What.  :func:`round_corners` replaces every corner of :meth:`PlanarOutline.corners
<fem_hopper.geometry.outline.PlanarOutline.corners>` (a tangent turn of at least
:data:`~fem_hopper.geometry.outline.CORNER_TURN_DEG`) by the circular arc of the given
radius tangent to both pieces, convex and re-entrant corners alike, and shortens the
two pieces to the tangent points.  The fillet's centre is the intersection of the two
pieces' offsets by the radius toward the side the wall turns to (a line offset is a
line, an arc's a concentric circle), so a corner between lines and arcs is exact.
Corners of a B-spline piece are refused (round them in the drawing).  A radius whose
tangent points leave a piece, or pass the next corner's, is refused with the largest
radius that fits, measured along the pieces.

No gmsh or dolfinx here.
"""

import math

import numpy as np

from ..errors import InputError
from .pieces import Arc, Line, fmt_point

__all__ = ["round_corners"]

KEY = "hopper.corner_radius"


def _cross(a, b):
    return float(a[0] * b[1] - a[1] * b[0])


def _offset(piece, side, radius):
    """The piece's offset by ``radius`` to its left (``side = +1``) or right (``-1``):
    ``("line", point, direction)`` or ``("circle", centre, radius)``."""
    if piece.kind == "line":
        d = (piece.p1 - piece.p0) / piece.length
        return "line", piece.p0 + side * radius * np.array([-d[1], d[0]]), d
    # the left of a counter-clockwise arc is its centre's side
    inward = 1.0 if piece.sweep > 0 else -1.0
    return "circle", piece.center, piece.radius - side * inward * radius


def _intersections(a, b):
    """Intersection points of two offsets (lines or circles)."""
    if a[0] == "circle" and b[0] == "line":
        a, b = b, a
    if a[0] == "line" and b[0] == "line":
        (_, p, d), (_, q, e) = a, b  # p + s d = q + t e
        det = _cross(d, e)
        if abs(det) < 1e-14:
            return []
        return [p + _cross(q - p, e) / det * d]
    if a[0] == "line":
        (_, p, d), (_, c, R) = a, b
        w = p - c
        bq, cq = float(w @ d), float(w @ w) - R * R
        disc = bq * bq - cq
        if disc < 0 or R <= 0:
            return []
        root = math.sqrt(disc)
        return [p + (-bq - root) * d, p + (-bq + root) * d]
    (_, c1, r1), (_, c2, r2) = a, b
    if r1 <= 0 or r2 <= 0:
        return []
    dc = c2 - c1
    dist = float(np.linalg.norm(dc))
    if dist < 1e-14 or dist > r1 + r2 or dist < abs(r1 - r2):
        return []
    along = (r1 * r1 - r2 * r2 + dist * dist) / (2 * dist)
    h = math.sqrt(max(r1 * r1 - along * along, 0.0))
    mid, u = c1 + along * dc / dist, dc / dist
    n = np.array([-u[1], u[0]])
    return [mid + h * n, mid - h * n]


def _parameter(piece, point):
    """The parameter of the foot of ``point`` on the piece (outside ``[0, 1]`` when the
    foot lies beyond the piece's ends)."""
    if piece.kind == "line":
        d = piece.p1 - piece.p0
        return float((point - piece.p0) @ d / (d @ d))
    a = math.atan2(point[1] - piece.center[1], point[0] - piece.center[0])
    # the angle's representative nearest the arc's mid-angle
    mid = 0.5 * (piece.angle0 + piece.angle1)
    a += 2 * math.pi * round((mid - a) / (2 * math.pi))
    return (a - piece.angle0) / piece.sweep


def _sub_piece(piece, t0, t1):
    if piece.kind == "line":
        return Line(piece.point(t0), piece.point(t1))
    a0 = piece.angle0 + t0 * piece.sweep
    return Arc(piece.center, piece.radius, a0, piece.angle0 + t1 * piece.sweep)


def _fillet(prev, nxt, radius, turn):
    """``(t on prev, t on nxt, fillet arc)`` at the corner from ``prev`` to ``nxt``."""
    side = 1.0 if turn > 0 else -1.0  # the centre lies on the side the wall turns to
    corner = nxt.start
    candidates = _intersections(_offset(prev, side, radius), _offset(nxt, side, radius))
    if not candidates:
        return None
    centre = min(candidates, key=lambda c: float(np.linalg.norm(c - corner)))
    t_prev, t_next = _parameter(prev, centre), _parameter(nxt, centre)
    p_in, p_out = prev.point(t_prev), nxt.point(t_next)
    a0 = math.atan2(*(p_in - centre)[::-1])
    a1 = math.atan2(*(p_out - centre)[::-1])
    # counter-clockwise about the centre at a convex corner, clockwise at a re-entrant one
    sweep = (a1 - a0) % (2 * math.pi) if side > 0 else -((a0 - a1) % (2 * math.pi))
    return t_prev, t_next, Arc(centre, radius, a0, a0 + sweep)


class _NoFit(Exception):
    """Fillets of the radius tried do not fit; ``args[0]`` says where."""


def _plan(pieces, corners, radius):
    """``(start t, end t, fillet arc or None)`` per piece, or :class:`_NoFit`;
    ``corners``: ``(i, turn)`` of :meth:`PlanarOutline.corner_turns`."""
    m = len(pieces)
    start_t, end_t, arcs = [0.0] * m, [1.0] * m, [None] * m
    for i, turn in corners:
        prev, nxt = pieces[i - 1], pieces[i]
        made = _fillet(prev, nxt, radius, turn)
        if made is None or not (0.0 < made[0] < 1.0 and 0.0 < made[1] < 1.0):
            raise _NoFit(("corner", nxt.start))
        end_t[i - 1], start_t[i], arcs[i] = made[0], made[1], made[2]
    for i, p in enumerate(pieces):
        if start_t[i] >= end_t[i] - 1e-9:
            raise _NoFit(("piece", p))
    return start_t, end_t, arcs


def _largest(pieces, corners, radius):
    """The largest radius below ``radius`` whose fillets all fit (bisection, 1e-6)."""
    lo, hi = 0.0, radius
    while hi - lo > 1e-6 * radius:
        mid = 0.5 * (lo + hi)
        try:
            _plan(pieces, corners, mid)
            lo = mid
        except _NoFit:
            hi = mid
    return lo


def round_corners(outline, radius, scale=1.0, units=""):
    """The outline with every sharp corner replaced by a tangent arc of ``radius``.

    Args:
        outline: a :class:`~fem_hopper.geometry.outline.PlanarOutline`.
        radius: fillet radius in the outline's coordinates (> 0).
        scale, units: ``radius / scale`` in ``units`` is the radius as the user gave it
            (in the drawing's units), for messages.

    Returns:
        A new outline (same axis, name and source, ``source["corner_radius"]`` added),
        or ``outline`` itself when it has no corners.

    Raises:
        InputError: a corner of a spline piece, or a radius too large for the pieces
            (naming the largest radius that fits).
    """
    from .outline import PlanarOutline  # outline imports this module lazily

    radius = float(radius)

    def shown(x):
        return f"{x / scale:.4g}{(' ' + units) if units else ''}"

    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"{KEY} = {shown(radius)}: must be positive")
    pieces = list(outline.pieces)
    corners = outline.corner_turns()
    if not corners:
        return outline
    for i, _ in corners:
        prev, nxt = pieces[i - 1], pieces[i]
        if "spline" in (prev.kind, nxt.kind):
            raise InputError(f"{KEY}: the corner at {fmt_point(nxt.start / scale)} joins a spline "
                             "piece; only corners between lines and arcs can be rounded (round "
                             "it in the drawing)")
    try:
        start_t, end_t, arcs = _plan(pieces, corners, radius)
    except _NoFit as fail:
        kind, what = fail.args[0]
        where = (f"the corner at {fmt_point(what / scale)}" if kind == "corner" else
                 f"the piece from {fmt_point(what.start / scale)} to {fmt_point(what.end / scale)}"
                 " (the fillets at its ends overlap)")
        raise InputError(f"{KEY} = {shown(radius)} is too large for {where}; the largest radius "
                         f"that fits every corner is about {shown(_largest(pieces, corners, radius))}"
                         ) from None
    out = []
    for i, p in enumerate(pieces):
        if arcs[i] is not None:
            out.append(arcs[i])
        out.append(_sub_piece(p, start_t[i], end_t[i]))
    return PlanarOutline(out, outline.axis, outline.name, dict(outline.source, corner_radius=radius))
