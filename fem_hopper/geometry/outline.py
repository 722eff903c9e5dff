"""Closed planar outlines of a hopper's cross-section on the plane ``x3 = 1``.

The planar (gnomonic) formulation solves on the hopper's horizontal cross-section at
unit height above the apex: flat walls are straight edges, circular walls are arcs,
anything else is a B-spline.  A :class:`PlanarOutline` is one closed simple curve,
counter-clockwise, made of :class:`Line`, :class:`Arc` and :class:`Spline` pieces; it
knows its area, corners and wall half-angles and validates itself.  The gmsh mesher
(:mod:`fem_hopper.geometry.mesh`) turns every piece into the *same* curve in
OpenCASCADE (splines are handed over as explicit B-splines, knots and poles, so the
curve evaluated here is the curve gmsh meshes).

No gmsh or dolfinx here: this module is cheap to import.
"""

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import InputError

__all__ = [
    "Line",
    "Arc",
    "Spline",
    "PlanarOutline",
    "outline_from_shape",
    "polygon_outline",
    "spline_outline",
    "MAX_HALF_ANGLE_DEG",
]

MAX_HALF_ANGLE_DEG = 80.0
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(6)


def _as_point(p):
    p = np.asarray(p, dtype=float).reshape(-1)
    if p.size != 2 or not np.all(np.isfinite(p)):
        raise InputError(f"outline: point {p!r} is not a finite (X, Y) pair")
    return p


@dataclass(frozen=True, eq=False)
class Line:
    """Straight edge from ``p0`` to ``p1``."""

    p0: np.ndarray
    p1: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "p0", _as_point(self.p0))
        object.__setattr__(self, "p1", _as_point(self.p1))

    kind = "line"

    @property
    def start(self):
        return self.p0

    @property
    def end(self):
        return self.p1

    @property
    def length(self):
        return float(np.linalg.norm(self.p1 - self.p0))

    def point(self, t):
        t = np.asarray(t, dtype=float)[..., None]
        return self.p0 + t * (self.p1 - self.p0)

    def tangent(self, t):
        t = np.asarray(t, dtype=float)
        return np.broadcast_to(self.p1 - self.p0, t.shape + (2,)).copy()

    def reversed(self):
        return Line(self.p1, self.p0)

    def mapped(self, scale, shift):
        """Image under ``x -> scale * x + shift`` (a similarity keeps a line a line)."""
        return Line(scale * self.p0 + shift, scale * self.p1 + shift)

    def area_term(self):
        """This piece's share of ``1/2 \\oint (X dY - Y dX)``."""
        return 0.5 * float(self.p0[0] * self.p1[1] - self.p1[0] * self.p0[1])

    def distance_range(self, q):
        """``(min, max)`` distance from point ``q`` to the piece (exact)."""
        d = self.p1 - self.p0
        s = np.clip(np.dot(q - self.p0, d) / max(np.dot(d, d), 1e-300), 0.0, 1.0)
        dmin = float(np.linalg.norm(self.p0 + s * d - q))
        dmax = max(float(np.linalg.norm(self.p0 - q)), float(np.linalg.norm(self.p1 - q)))
        return dmin, dmax


@dataclass(frozen=True, eq=False)
class Arc:
    """Circular arc ``center + radius (cos a, sin a)``, ``a`` from ``angle0`` to ``angle1``.

    Counter-clockwise when ``angle1 > angle0``; angles in radians; a sweep of ``2 pi``
    is a full circle.
    """

    center: np.ndarray
    radius: float
    angle0: float
    angle1: float

    kind = "arc"

    def __post_init__(self):
        object.__setattr__(self, "center", _as_point(self.center))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "angle0", float(self.angle0))
        object.__setattr__(self, "angle1", float(self.angle1))

    @property
    def sweep(self):
        return self.angle1 - self.angle0

    @property
    def start(self):
        return self.point(0.0)

    @property
    def end(self):
        return self.point(1.0)

    @property
    def length(self):
        return abs(self.radius * self.sweep)

    def point(self, t):
        a = self.angle0 + np.asarray(t, dtype=float) * self.sweep
        return self.center + self.radius * np.stack([np.cos(a), np.sin(a)], axis=-1)

    def tangent(self, t):
        a = self.angle0 + np.asarray(t, dtype=float) * self.sweep
        return self.radius * self.sweep * np.stack([-np.sin(a), np.cos(a)], axis=-1)

    def reversed(self):
        return Arc(self.center, self.radius, self.angle1, self.angle0)

    def mapped(self, scale, shift):
        return Arc(scale * self.center + shift, scale * self.radius, self.angle0, self.angle1)

    def area_term(self):
        R, (cx, cy) = self.radius, self.center
        a0, a1 = self.angle0, self.angle1
        return 0.5 * (R * R * (a1 - a0) + R * cx * (math.sin(a1) - math.sin(a0))
                      - R * cy * (math.cos(a1) - math.cos(a0)))

    def _contains_angle(self, a):
        lo, hi = sorted((self.angle0, self.angle1))
        k = math.ceil((lo - a) / (2 * math.pi))
        return a + 2 * math.pi * k <= hi

    def distance_range(self, q):
        v = q - self.center
        dc = float(np.linalg.norm(v))
        ends = [float(np.linalg.norm(self.start - q)), float(np.linalg.norm(self.end - q))]
        dmin, dmax = min(ends), max(ends)
        if dc > 0:
            toward = math.atan2(-v[1], -v[0])  # the circle's point farthest from q
            if self._contains_angle(toward):
                dmax = max(dmax, dc + self.radius)
            if self._contains_angle(toward + math.pi):
                dmin = min(dmin, abs(dc - self.radius))
        else:
            dmin = dmax = self.radius
        return dmin, dmax


@dataclass(frozen=True, eq=False)
class Spline:
    """Interpolating B-spline through ``points`` (chord-length parameter).

    With ``periodic=True`` the curve is closed and smooth through the first point
    (do not repeat it at the end); otherwise it runs from ``points[0]`` to
    ``points[-1]`` (not-a-knot ends).  ``degree`` 3 or 5; the B-spline itself (knots
    and poles, :meth:`segments`) is what gmsh receives, so both sides mesh the same curve.

    :meth:`from_bspline` makes the piece from given B-spline data instead (a DXF
    spline, an SVG Bezier): then ``tck = (knots, poles, degree)`` defines the curve
    and ``points`` are its values at the knots (for drawing and sampling).
    """

    points: np.ndarray
    periodic: bool = False
    degree: int = 3
    tck: tuple = field(default=None, repr=False)

    kind = "spline"

    @classmethod
    def from_bspline(cls, knots, poles, degree):
        """Open (non-periodic) B-spline with the full knot vector ``knots``.

        Its domain is ``[knots[degree], knots[-degree - 1]]``.
        """
        t = np.asarray(knots, dtype=float)
        c = np.asarray(poles, dtype=float)
        k = int(degree)
        if c.ndim != 2 or c.shape[1] != 2 or len(t) != len(c) + k + 1 or np.any(np.diff(t) < 0):
            raise InputError("outline: inconsistent B-spline (knots, poles, degree)")
        from scipy.interpolate import BSpline

        bs = BSpline(t, c, k)
        lo, hi = t[k], t[len(c)]
        u = np.unique(np.clip(t, lo, hi))
        return cls(bs(u), False, k, (t, c, k))

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
            raise InputError("outline: spline points must be a finite (n, 2) array")
        if self.periodic and len(pts) > 1 and np.allclose(pts[0], pts[-1], rtol=0, atol=1e-14):
            pts = pts[:-1]
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "degree", int(self.degree))

    @cached_property
    def _curve(self):
        """``(scipy BSpline, u0, u1)``: the curve on its parameter domain ``[u0, u1]``."""
        from scipy.interpolate import BSpline, make_interp_spline

        if self.tck is not None:
            t, c, k = self.tck
            return BSpline(t, c, k), float(t[k]), float(t[len(c)])

        pts = np.vstack([self.points, self.points[:1]]) if self.periodic else self.points
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if np.any(chords <= 0):
            i = int(np.argmin(chords))
            raise InputError(f"outline: spline has two equal consecutive points at {tuple(pts[i])}")
        u = np.concatenate([[0.0], np.cumsum(chords)])
        k = self.degree
        if len(pts) < k + 1 + (1 if self.periodic else 0):
            k = min(3, len(pts) - 1 - (1 if self.periodic else 0))
            if k < 1:
                raise InputError("outline: spline needs at least 3 points")
        bc = "periodic" if self.periodic else None
        return make_interp_spline(u, pts, k=k, bc_type=bc), 0.0, float(u[-1])

    @property
    def param_length(self):
        _, u0, u1 = self._curve
        return u1 - u0

    @property
    def start(self):
        return self.point(0.0) if self.tck is not None else self.points[0].copy()

    @property
    def end(self):
        if self.tck is not None:
            return self.point(1.0)
        return self.points[0].copy() if self.periodic else self.points[-1].copy()

    def point(self, t):
        bs, u0, u1 = self._curve
        return bs(u0 + np.asarray(t, dtype=float) * (u1 - u0))

    def tangent(self, t):
        bs, u0, u1 = self._curve
        return bs.derivative()(u0 + np.asarray(t, dtype=float) * (u1 - u0)) * (u1 - u0)

    @cached_property
    def length(self):
        t, w = self._quadrature()
        return float(np.sum(w * np.linalg.norm(self.tangent(t), axis=-1)))

    def _quadrature(self):
        """Gauss points in ``t`` on every knot span (exact for the polynomial pieces)."""
        bs, u0, u1 = self._curve
        knots = (np.unique(np.clip(bs.t, u0, u1)) - u0) / (u1 - u0)
        a, b = knots[:-1], knots[1:]
        t = (0.5 * (b - a))[:, None] * _GAUSS_X[None, :] + (0.5 * (a + b))[:, None]
        w = (0.5 * (b - a))[:, None] * _GAUSS_W[None, :]
        return t.ravel(), w.ravel()

    def reversed(self):
        if self.tck is not None:
            t, c, k = self.tck
            return Spline.from_bspline(t[0] + t[-1] - t[::-1], c[::-1], k)
        pts = self.points[::-1]
        if self.periodic:
            pts = np.roll(pts, 1, axis=0)
        return Spline(pts, self.periodic, self.degree)

    def mapped(self, scale, shift):
        if self.tck is not None:
            t, c, k = self.tck
            return Spline.from_bspline(t, scale * c + shift, k)
        return Spline(scale * self.points + shift, self.periodic, self.degree)

    def area_term(self):
        t, w = self._quadrature()
        p, d = self.point(t), self.tangent(t)
        return 0.5 * float(np.sum(w * (p[:, 0] * d[:, 1] - p[:, 1] * d[:, 0])))

    def distance_range(self, q):
        t = np.linspace(0.0, 1.0, max(64, 8 * len(self.points)) + 1)
        d = np.linalg.norm(self.point(t) - q, axis=-1)
        dmin, dmax = float(d.min()), float(d.max())
        for target, sign in ((int(np.argmin(d)), 1.0), (int(np.argmax(d)), -1.0)):
            # refine the sampled extremum by golden-section search on its neighbourhood
            lo, hi = t[max(target - 1, 0)], t[min(target + 1, len(t) - 1)]
            f = lambda s: sign * float(np.linalg.norm(self.point(s) - q))  # noqa: E731
            g = (math.sqrt(5) - 1) / 2
            for _ in range(60):
                m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
                if f(m1) < f(m2):
                    hi = m2
                else:
                    lo = m1
            val = abs(f(0.5 * (lo + hi)))
            dmin, dmax = (min(dmin, val), dmax) if sign > 0 else (dmin, max(dmax, val))
        return dmin, dmax

    def segments(self, max_spans=128):
        """The same curve cut into ``ceil(spans / max_spans)`` clamped B-splines.

        Exact (knot insertion, Boehm): each segment is ``(poles, degree, knots,
        multiplicities)`` in OpenCASCADE's convention, clamped (end multiplicities
        ``degree + 1``, so the end poles are the end points), and consecutive
        segments share their end poles.  CAD kernels classify points against short curves much
        faster than against one curve of a thousand spans.
        """
        bs, _, _ = self._curve
        t, c, k = np.array(bs.t, dtype=float), np.array(bs.c, dtype=float), bs.k
        n = len(c)
        lo, hi = t[k], t[n]
        inner = np.unique(t[(t > lo) & (t < hi)])
        m = max(1, int(math.ceil((len(inner) + 1) / max_spans)))
        # cut at the knots nearest to equal parameter (~ arc length) steps
        cuts = [float(inner[np.argmin(np.abs(inner - (lo + j * (hi - lo) / m)))]) for j in range(1, m)]
        splits = [lo] + sorted(set(cuts)) + [hi]
        for u in splits:
            for _ in range(k - int(np.sum(t == u))):
                t, c = _insert_knot(t, c, k, u)
        out = []
        for a, b in zip(splits[:-1], splits[1:]):
            ia, ib = np.nonzero(t == a)[0], np.nonzero(t == b)[0]
            la, fb, lb = ia[-1], ib[0], ib[-1]
            poles = c[la - k : lb - k + 1]
            knots, mult = np.unique(t[la + 1 : fb], return_counts=True)
            out.append((poles, k, [float(a)] + list(map(float, knots)) + [float(b)],
                        [k + 1] + list(map(int, mult)) + [k + 1]))
        return out


def _insert_knot(t, c, k, u):
    """Boehm's insertion of knot ``u`` into the B-spline ``(t, c, k)`` (same curve)."""
    span = int(np.searchsorted(t, u, side="right")) - 1
    if span > len(c) - 1:  # u at the end of the domain: use the span on its left
        span = int(np.searchsorted(t, u, side="left")) - 1
    new = []
    for i in range(span - k + 1, span + 1):
        a = (u - t[i]) / (t[i + k] - t[i])
        new.append((1.0 - a) * c[i - 1] + a * c[i])
    c = np.concatenate([c[: span - k + 1], np.array(new), c[span:]])
    t = np.insert(t, span + 1, u)
    return t, c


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

    # ---- geometry ---------------------------------------------------------------
    @property
    def size(self):
        """Diameter of the bounding box (scale for tolerances)."""
        pts = self.boundary_points(256)
        return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))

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
        pts = self.boundary_points(256)
        size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) or 1.0
        tol = 1e-4 * size if tol is None else tol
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
        """Whether points lie inside (winding number of a fine polygonisation).

        Points within about ``1e-4 * size`` of the curve may be misclassified.
        """
        X, Y = np.broadcast_arrays(np.asarray(X, dtype=float), np.asarray(Y, dtype=float))
        q = np.column_stack([X.ravel(), Y.ravel()])
        poly = self.polygon()
        a, b = poly, np.roll(poly, -1, axis=0)
        wind = np.zeros(len(q))
        for s in range(0, len(q), 2048):
            qx, qy = q[s : s + 2048, 0:1], q[s : s + 2048, 1:2]
            ay, by = a[None, :, 1], b[None, :, 1]
            cross = (b[None, :, 0] - a[None, :, 0]) * (qy - ay) - (qx - a[None, :, 0]) * (by - ay)
            up = (ay <= qy) & (by > qy) & (cross > 0)
            down = (ay > qy) & (by <= qy) & (cross < 0)
            wind[s : s + 2048] = up.sum(axis=1) - down.sum(axis=1)
        return (wind != 0).reshape(X.shape)

    def corners(self, min_angle_deg=1.0):
        """Junctions where the tangent jumps by more than ``min_angle_deg``.

        Returns:
            list of ``(point (2,), interior angle in degrees)``; an interior angle
            below 180 is a convex corner, above 180 a re-entrant one (singular for
            the flow, the mesher refines toward both).
        """
        out = []
        m = len(self.pieces)
        for i in range(m):
            prev, nxt = self.pieces[i - 1], self.pieces[i]
            if m == 1 and nxt.kind != "line" and (nxt.kind == "arc" or nxt.periodic):
                continue
            t_in, t_out = prev.tangent(1.0), nxt.tangent(0.0)
            turn = math.degrees(math.atan2(t_in[0] * t_out[1] - t_in[1] * t_out[0],
                                           float(np.dot(t_in, t_out))))
            if abs(turn) > min_angle_deg:
                out.append((nxt.start.copy(), 180.0 - turn))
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
        pts = np.vstack([np.atleast_2d(p.start) for p in self.pieces]
                        + [self.boundary_points(64)])
        size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
        tol = rel_tol * max(size, 1e-300)
        if not math.isfinite(size) or size <= 0:
            raise InputError(f"{self.name}: outline has zero extent")
        for i, p in enumerate(self.pieces):
            if p.length <= tol:
                raise InputError(f"{self.name}: piece {i} ({p.kind}) is degenerate "
                                 f"(zero length) at {_fmt(p.start)}")
        for i, p in enumerate(self.pieces):
            q = self.pieces[(i + 1) % len(self.pieces)]
            gap = float(np.linalg.norm(p.end - q.start))
            if gap > tol:
                raise InputError(f"{self.name}: outline is open: gap of {gap:.3g} between the "
                                 f"end of piece {i} at {_fmt(p.end)} and the start of piece "
                                 f"{(i + 1) % len(self.pieces)} at {_fmt(q.start)}")
        hit = _self_intersection(self, tol)
        if hit is not None:
            raise InputError(f"{self.name}: outline intersects itself near {_fmt(hit)}")
        if self.area() <= tol * size:
            raise InputError(f"{self.name}: outline encloses zero area")
        dmin, dmax = self.distance_range()
        if dmin <= tol or not bool(self.contains(self.axis[0], self.axis[1])):
            raise InputError(f"{self.name}: hopper axis point {_fmt(self.axis)} is not strictly "
                             "inside the outline (check the apex position)")
        lo, hi = self.wall_half_angles()
        if hi >= MAX_HALF_ANGLE_DEG:
            far = self.boundary_points(2048)
            at = far[np.argmax(np.linalg.norm(far - np.asarray(self.axis), axis=1))]
            raise InputError(f"{self.name}: wall half-angle reaches {hi:.4g} deg near {_fmt(at)}; "
                             f"it must stay below {MAX_HALF_ANGLE_DEG:g} deg (check units and "
                             "the height above the apex)")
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


def _fmt(p):
    return "(" + ", ".join(f"{float(x):.6g}" for x in np.asarray(p).ravel()) + ")"


def _self_intersection(outline, tol):
    """First crossing of two non-adjacent edges of a fine polygonisation, or ``None``."""
    poly = outline.polygon(tol=max(tol, 1e-6 * outline_size(outline)), max_points=4000)
    n = len(poly)
    if n < 3:
        return None
    a, b = poly, np.roll(poly, -1, axis=0)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    for start in range(0, n, 512):
        idx = np.arange(start, min(start + 512, n))
        # bounding-box candidates first (cheap), then exact orientation tests
        ov = ((lo[idx, None, 0] <= hi[None, :, 0] + tol) & (lo[None, :, 0] <= hi[idx, None, 0] + tol)
              & (lo[idx, None, 1] <= hi[None, :, 1] + tol) & (lo[None, :, 1] <= hi[idx, None, 1] + tol))
        j = np.arange(n)[None, :]
        i = idx[:, None]
        near = (np.abs(i - j) <= 1) | (np.abs(i - j) == n - 1)
        ov &= ~near & (j > i)
        ii, jj = np.nonzero(ov)
        if ii.size == 0:
            continue
        ii = idx[ii]
        p, r = a[ii], b[ii] - a[ii]
        q, s = a[jj], b[jj] - a[jj]
        den = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
        qp = q - p
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / den
            u = (qp[:, 0] * r[:, 1] - qp[:, 1] * r[:, 0]) / den
        cross = (np.abs(den) > 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
        # collinear overlapping edges (den == 0): distance of endpoints to the other edge
        par = np.abs(den) <= 1e-14 * (np.linalg.norm(r, axis=1) * np.linalg.norm(s, axis=1) + 1e-300)
        if np.any(par):
            for k in np.nonzero(par)[0]:
                if _segment_distance(p[k], b[ii[k]], q[k], b[jj[k]]) <= tol:
                    return p[k]
        if np.any(cross):
            k = int(np.nonzero(cross)[0][0])
            return p[k] + t[k] * r[k]
    return None


def outline_size(outline):
    pts = outline.boundary_points(256)
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def _segment_distance(a0, a1, b0, b1):
    def pt_seg(p, s0, s1):
        d = s1 - s0
        s = np.clip(np.dot(p - s0, d) / max(np.dot(d, d), 1e-300), 0, 1)
        return float(np.linalg.norm(s0 + s * d - p))

    return min(pt_seg(a0, b0, b1), pt_seg(a1, b0, b1), pt_seg(b0, a0, a1), pt_seg(b1, a0, a1))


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


def spline_outline(points, axis=(0.0, 0.0), name="spline", degree=3):
    """One periodic interpolating spline through ``points`` (smooth closed curve)."""
    return PlanarOutline([Spline(points, periodic=True, degree=degree)], axis, name)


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

    Cone -> one full circle of radius ``tan theta_w``; Nozzle -> two arcs and two
    tangent lines (exact); PNorm (``p > 2``) and other star-shaped shapes -> a
    periodic quintic spline through ``(rho cos phi, rho sin phi)`` at curvature-adapted
    azimuths, doubled until its measured radial error is below ``tol``.

    Raises:
        InputError: if ``tol`` cannot be reached with ``max_points`` points.
    """
    from .shapes import Cone, Nozzle, PNorm

    desc = shape.describe() if hasattr(shape, "describe") else {"shape": shape.name}
    if isinstance(shape, Cone) or (isinstance(shape, PNorm) and shape.p == 2.0):
        R = math.tan(shape.theta_w)
        return PlanarOutline([Arc((0.0, 0.0), R, -math.pi, math.pi)], name=shape.name, source=desc)
    if isinstance(shape, Nozzle):
        a, R1, R2, d = shape.alpha, shape.R1, shape.R2, shape.d
        n_up, n_lo = np.array([math.sin(a), math.cos(a)]), np.array([math.sin(a), -math.cos(a)])
        c2 = np.array([d, 0.0])
        beta = math.pi / 2 - a  # polar angle of the upper wall's normal
        pieces = [
            Arc(c2, R2, -beta, beta),
            Line(c2 + R2 * n_up, R1 * n_up),
            Arc((0.0, 0.0), R1, beta, 2 * math.pi - beta),
            Line(R1 * n_lo, c2 + R2 * n_lo),
        ]
        return PlanarOutline(pieces, name="nozzle", source=desc)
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
