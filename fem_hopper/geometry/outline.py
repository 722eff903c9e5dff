"""Closed planar outlines of a hopper's cross-section on the plane ``x3 = 1``.

The planar (gnomonic) formulation solves on the hopper's horizontal cross-section at
unit height above the apex: flat walls are straight edges, circular walls are arcs,
anything else is a B-spline (the pieces, :mod:`fem_hopper.geometry.pieces`).  A
:class:`PlanarOutline` is one closed simple curve, counter-clockwise; it knows its
area, corners and wall half-angles and validates itself.  :func:`chain_pieces` (:mod:`.loops`)
makes one from the unordered pieces a CAD reader finds; :func:`outline_from_shape` from an
analytic shape.  The gmsh mesher (:mod:`fem_hopper.geometry.mesh`) turns every piece
into the *same* curve in OpenCASCADE.

Conventions: a full circle is the arc from ``-pi`` to ``pi`` whatever built it (arcs
of one circle that close it are merged into that arc); a corner is a junction where
the tangent turns by at least :data:`CORNER_TURN_DEG`.

No gmsh or dolfinx here: this module is cheap to import.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..limits import THETA_W_MAX_DEG
from .loops import canonical_circle, chain_pieces, self_intersection
from .pieces import Arc, Line, Spline, diameter, fmt_point

__all__ = [
    "Line",
    "Arc",
    "Spline",
    "PlanarOutline",
    "chain_pieces",
    "is_star_shaped",
    "outline_from_shape",
    "polygon_outline",
    "CORNER_TURN_DEG",
    "MAX_HALF_ANGLE_DEG",
]

MAX_HALF_ANGLE_DEG = THETA_W_MAX_DEG
# A corner (refined by the mesher, listed by `fem-hopper outline`) is a junction whose
# tangent turns by at least this much.  A smooth wall given as points turns at each
# point by its curvature times the spacing: by 360/n degrees on a circle of n points,
# whose chords then leave the circle by 1 - cos(turn / 2) of its radius, 3.4% at a
# 30 degree turn, far coarser than any point list of a smooth wall (40 points turn by
# 9 degrees on a circle, by up to 18 on a 2:1 ellipse and 27 on a 3:1 one).  Drawn
# polygonal hoppers turn by 90 (square), 60 (hexagon) or 45 degrees (octagon,
# chamfers), and 30 degrees is the usual feature angle of mesh and CAD tools.  A
# junction that turns less has an interior angle within 30 degrees of flat: at most a
# weak singularity (for a Laplace-like operator the exponent pi / angle stays within
# 0.86..1.2 of the smooth wall's 1).
CORNER_TURN_DEG = 30.0


@dataclass(eq=False)
class PlanarOutline:
    """One closed simple curve on the plane ``x3 = 1``, counter-clockwise.

    Args:
        pieces: consecutive :class:`Line`, :class:`Arc`, :class:`Spline`; the end of
            each is the start of the next, the last ends at the first's start.  A
            clockwise list is reversed on construction.
        axis: the apex's foot on the plane, ``(0, 0)`` after placement.
        name: label used in messages and figures.
        source: where the outline came from (file name, shape description).
    """

    pieces: list
    axis: tuple = (0.0, 0.0)
    name: str = "outline"
    source: dict = field(default_factory=dict)

    def __post_init__(self):
        self.pieces = list(self.pieces)
        if not self.pieces:
            raise InputError(f"{self.name}: outline has no pieces")
        self.axis = tuple(float(a) for a in self.axis)
        if self.signed_area() < 0:
            self.pieces = [p.reversed() for p in reversed(self.pieces)]
        self.pieces = canonical_circle(self.pieces)

    # ---- the cross-section protocol (geometry/section.py) ----------------------------
    @property
    def cone_half_angle(self):
        """Half-angle (radians) when the outline is one full circle about the axis."""
        if len(self.pieces) != 1 or self.pieces[0].kind != "arc":
            return None
        arc = self.pieces[0]
        full = abs(abs(arc.angle1 - arc.angle0) - 2 * math.pi) < 1e-12
        centred = float(np.hypot(*(np.asarray(arc.center) - self.axis))) <= 1e-12 * arc.radius
        return math.atan(arc.radius) if full and centred else None

    @property
    def mean_half_angle(self):
        """Half-angle (radians) of the cone of equal cross-section area."""
        return math.atan(math.sqrt(self.area() / math.pi))

    def planar_outline(self):
        return self

    def polar_shape(self):
        """The outline as ``theta < C(phi)`` (cached).

        Raises:
            InputError: the outline is not star-shaped about its axis point.
        """
        if "_polar_shape" not in self.__dict__:
            from .outline_shape import OutlineShape
            self._polar_shape = OutlineShape(self)
        return self._polar_shape

    def is_star_shaped(self):
        return is_star_shaped(self)

    # ---- geometry ---------------------------------------------------------------
    @property
    def size(self):
        """Diameter of the bounding box (scale for tolerances)."""
        return diameter(self.boundary_points(256))

    def signed_area(self):
        return float(sum(p.area_term() for p in self.pieces))

    def area(self):
        """Enclosed area (exact for lines and arcs, exact quadrature for splines)."""
        return abs(self.signed_area())

    def perimeter(self):
        return float(sum(p.length for p in self.pieces))

    def boundary_points(self, n=400):
        """``n`` points along the curve, counter-clockwise, every piece start included.

        Points are spaced uniformly in each piece's parameter, piece counts in
        proportion to length; all lie exactly on the curve.
        """
        n = int(n)
        lengths = np.array([p.length for p in self.pieces])
        m = len(self.pieces)
        n = max(n, m)
        counts = np.maximum(1, np.floor((n - m) * lengths / lengths.sum()).astype(int) + 1)
        while counts.sum() > n:
            counts[np.argmax(counts)] -= 1
        while counts.sum() < n:
            counts[np.argmax(lengths / counts)] += 1
        out = [p.point(np.arange(c) / c) for p, c in zip(self.pieces, counts)]
        return np.vstack(out)

    def polygon(self, tol=None, max_points=20000):
        """Closed polyline whose chord error is about ``tol`` (default ``1e-4 * size``)."""
        tol = 1e-4 * (self.size or 1.0) if tol is None else tol
        out = []
        for p in self.pieces:
            if p.kind == "line":
                c = 1
            elif p.kind == "arc":
                dth = 2.0 * math.sqrt(2.0 * tol / max(p.radius, 1e-300))
                c = int(math.ceil(abs(p.sweep) / max(dth, 1e-6)))
            else:
                c = max(4 * len(p.points), 64)
            c = max(1, min(c, max_points))
            out.append(p.point(np.arange(c) / c))
        return np.vstack(out)

    def contains(self, X, Y):
        """Whether points lie inside (a fine polygonisation, ``matplotlib.path.Path``).

        Points within about ``1e-4 * size`` of the curve may be misclassified.
        """
        from matplotlib.path import Path

        X, Y = np.broadcast_arrays(np.asarray(X, dtype=float), np.asarray(Y, dtype=float))
        inside = Path(self.polygon()).contains_points(np.column_stack([X.ravel(), Y.ravel()]))
        return inside.reshape(X.shape)

    def curvature_spread(self, n=2048):
        """Largest wall curvature against a circle's of the same perimeter, ``max kappa P / (2 pi)``.

        1 for a circle; ``inf`` for an outline of more than one piece (at its joints the
        curvature jumps, or the tangent turns: the fields are not smooth there).  From the
        turning of the chords between ``n`` points of the curve.
        """
        if len(self.pieces) > 1 or self.corners():
            return math.inf
        points = self.boundary_points(n)
        chords = np.roll(points, -1, axis=0) - points
        lengths = np.linalg.norm(chords, axis=1)
        heading = np.arctan2(chords[:, 1], chords[:, 0])
        turn = np.abs(np.angle(np.exp(1j * (np.roll(heading, -1) - heading))))
        kappa = turn / (0.5 * (lengths + np.roll(lengths, -1)))
        return float(np.max(kappa) * self.perimeter() / (2.0 * math.pi))

    def corners(self, min_angle_deg=CORNER_TURN_DEG):
        """Junctions where the tangent turns by at least ``min_angle_deg``.

        Returns:
            list of ``(point (2,), interior angle in degrees)``; an interior angle
            below 180 is a convex corner, above 180 a re-entrant one (singular for
            the flow, the mesher refines toward both).
        """
        return [(self.pieces[i].start.copy(), 180.0 - turn)
                for i, turn in self.corner_turns(min_angle_deg)]

    def corner_turns(self, min_angle_deg=CORNER_TURN_DEG):
        """The corners of :meth:`corners` as ``(i, turn)``: the corner is the start of
        piece ``i``, where the tangent turns by ``turn`` degrees (positive to the left,
        a convex corner of this counter-clockwise curve; negative at a re-entrant one)."""
        out = []
        m = len(self.pieces)
        for i in range(m):
            prev, nxt = self.pieces[i - 1], self.pieces[i]
            if m == 1 and nxt.kind != "line" and (nxt.kind == "arc" or nxt.periodic):
                continue
            t_in, t_out = prev.tangent(1.0), nxt.tangent(0.0)
            turn = math.degrees(math.atan2(t_in[0] * t_out[1] - t_in[1] * t_out[0],
                                           float(np.dot(t_in, t_out))))
            if abs(turn) >= min_angle_deg - 1e-9:
                out.append((i, turn))
        return out

    def distance_range(self, q=None):
        """``(min, max)`` distance of the curve from ``q`` (default: the axis point)."""
        q = np.asarray(self.axis if q is None else q, dtype=float)
        ranges = np.array([p.distance_range(q) for p in self.pieces])
        return float(ranges[:, 0].min()), float(ranges[:, 1].max())

    def wall_half_angles(self):
        """``(min, max)`` wall half-angle in degrees: ``atan`` of the distance from the axis."""
        dmin, dmax = self.distance_range()
        return math.degrees(math.atan(dmin)), math.degrees(math.atan(dmax))

    def mapped(self, scale, shift=(0.0, 0.0), axis=None, name=None):
        """Image under ``x -> scale * x + shift`` (placement of drawings)."""
        shift = np.asarray(shift, dtype=float)
        ax = np.asarray(self.axis) * scale + shift if axis is None else axis
        return PlanarOutline([p.mapped(scale, shift) for p in self.pieces], tuple(ax),
                             name or self.name, dict(self.source))

    # ---- validation -------------------------------------------------------------
    def validate(self, rel_tol=1e-7):
        """Raise :class:`InputError` naming the first problem found.

        Checks: degenerate pieces, gaps between consecutive pieces (open curve),
        self-intersections, zero area, axis not strictly inside, wall half-angles
        outside ``(0, 80)`` degrees.

        Returns:
            self, so that ``outline.validate()`` can be chained.
        """
        # every mesh of an adaptive run validates its outline: check the same pieces once
        checked = (id(self.pieces), len(self.pieces), rel_tol)
        if getattr(self, "_validated", None) == checked:
            return self
        size = self.size
        tol = rel_tol * max(size, 1e-300)
        if not math.isfinite(size) or size <= 0:
            raise InputError(f"{self.name}: outline has zero extent")
        for i, p in enumerate(self.pieces):
            if p.length <= tol:
                raise InputError(f"{self.name}: piece {i} ({p.kind}) is degenerate "
                                 f"(zero length) at {fmt_point(p.start)}")
        for i, p in enumerate(self.pieces):
            q = self.pieces[(i + 1) % len(self.pieces)]
            gap = float(np.linalg.norm(p.end - q.start))
            if gap > tol:
                raise InputError(f"{self.name}: outline is open: gap of {gap:.3g} between the "
                                 f"end of piece {i} at {fmt_point(p.end)} and the start of piece "
                                 f"{(i + 1) % len(self.pieces)} at {fmt_point(q.start)}")
        hit = self_intersection(self, tol)
        if hit is not None:
            raise InputError(f"{self.name}: outline intersects itself near {fmt_point(hit)}")
        if self.area() <= tol * size:
            raise InputError(f"{self.name}: outline encloses zero area")
        dmin, dmax = self.distance_range()
        if dmin <= tol or not bool(self.contains(self.axis[0], self.axis[1])):
            polygon = self.polygon()
            (x0, y0), (x1, y1) = polygon.min(axis=0), polygon.max(axis=0)
            raise InputError(f"{self.name}: hopper axis point {fmt_point(self.axis)} is not strictly "
                             f"inside the outline (X {x0:.4g}..{x1:.4g}, Y {y0:.4g}..{y1:.4g}): "
                             "check hopper.apex (fem-hopper outline: --apex), the apex's foot in "
                             "drawing units")
        lo, hi = self.wall_half_angles()
        if hi >= MAX_HALF_ANGLE_DEG:
            far = self.boundary_points(2048)
            at = far[np.argmax(np.linalg.norm(far - np.asarray(self.axis), axis=1))]
            raise InputError(f"{self.name}: wall half-angle reaches {hi:.4g} deg near {fmt_point(at)}; "
                             f"it must stay below {MAX_HALF_ANGLE_DEG:g} deg (check units and "
                             "the height above the apex)")
        self._validated = checked
        return self

    def summary(self):
        lo, hi = self.wall_half_angles()
        return {
            "name": self.name,
            "pieces": {k: sum(p.kind == k for p in self.pieces) for k in ("line", "arc", "spline")},
            "area": self.area(),
            "perimeter": self.perimeter(),
            "axis": list(self.axis),
            "wall_half_angle_deg": [lo, hi],
            "corners": [{"point": [float(c[0]), float(c[1])], "interior_angle_deg": a}
                        for c, a in self.corners()],
        }


def is_star_shaped(outline, n=4000):
    """Whether every ray from the axis point meets the wall once (``theta < C(phi)`` form).

    The spectral method needs this; the planar FE method does not.
    """
    t = np.linspace(0.0, 1.0, max(8, n // len(outline.pieces)), endpoint=False)
    ax = np.asarray(outline.axis)
    for p in outline.pieces:
        r, d = p.point(t) - ax, p.tangent(t)
        if np.min(r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0]) <= 0.0:
            return False
    return True


# ---- constructors -------------------------------------------------------------------
def polygon_outline(points, axis=(0.0, 0.0), name="polygon"):
    """Straight edges through ``points`` (closing edge implied), sharp corners."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise InputError(f"{name}: a polygon needs at least 3 (X, Y) points")
    if np.allclose(pts[0], pts[-1], rtol=0, atol=0):
        pts = pts[:-1]
    pieces = [Line(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    return PlanarOutline(pieces, axis, name)


def _curvature_adapted_angles(shape, n, n_fine=20001):
    """``n`` azimuths with density ``|dx/dphi| sqrt(kappa^2 + 1/R^2)``.

    Equidistributing curvature keeps the interpolation error uniform: the p-norm
    "square" has its curvature concentrated near the four rounded corners.
    """
    f = np.linspace(-np.pi, np.pi, n_fine)
    r = shape.rho(f)
    dr = shape.drho(f)
    x, y = r * np.cos(f), r * np.sin(f)
    dx, dy = dr * np.cos(f) - y, dr * np.sin(f) + x
    ddx, ddy = np.gradient(dx, f), np.gradient(dy, f)
    speed = np.hypot(dx, dy)
    kappa = np.abs(dx * ddy - dy * ddx) / speed**3
    w = speed * np.sqrt(kappa**2 + 1.0 / r.max() ** 2)
    W = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(f))])
    return np.interp(np.linspace(0.0, W[-1], n, endpoint=False), W, f)


def shape_spline_error(spline, shape, n_test=None):
    """Max radial distance ``|r - rho(phi)|`` between a spline piece and a shape's wall."""
    t = np.linspace(0.0, 1.0, n_test or 16 * len(spline.points) + 1)
    p = spline.point(t)
    return float(np.max(np.abs(np.hypot(p[:, 0], p[:, 1]) - shape.rho(np.arctan2(p[:, 1], p[:, 0])))))


def outline_from_shape(shape, tol=1e-10, max_points=16384):
    """Exact planar outline of an analytic shape on ``x3 = 1``.

    The shape's :meth:`~fem_hopper.geometry.shapes.Shape.exact_pieces` when it has
    them (cone: one full circle of radius ``tan theta_w``; nozzle: two arcs and two
    tangent lines); otherwise (p-norm squares, any star-shaped ``C``) a
    periodic quintic spline through ``(rho cos phi, rho sin phi)`` at curvature-adapted
    azimuths, doubled until its measured radial error is below ``tol``.

    Raises:
        InputError: if ``tol`` cannot be reached with ``max_points`` points.
    """
    desc = shape.describe()
    pieces = shape.exact_pieces()
    if pieces is not None:
        return PlanarOutline(pieces, name=shape.name, source=desc)
    n = 256
    while True:
        phi = _curvature_adapted_angles(shape, n)
        r = shape.rho(phi)
        spline = Spline(np.column_stack([r * np.cos(phi), r * np.sin(phi)]), periodic=True, degree=5)
        err = shape_spline_error(spline, shape)
        if err <= tol:
            break
        if 2 * n > max_points:
            raise InputError(f"hopper: the {shape.name} wall cannot be represented to {tol:g} "
                             f"with {max_points} spline points (error {err:.3g})")
        n *= 2
    desc = dict(desc, spline_points=n, spline_error=err)
    return PlanarOutline([spline], name=shape.name, source=desc)
