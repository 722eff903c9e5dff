"""The pieces of a planar outline: straight lines, circular arcs and B-splines.

A :class:`~fem_hopper.geometry.outline.PlanarOutline` is a closed chain of these.
Every piece is parametrised on ``t in [0, 1]`` (:meth:`point`, :meth:`tangent`),
can be reversed and mapped by a similarity, and contributes its exact share of the
enclosed area.  A :class:`Spline` carries its B-spline (knots, poles, degree), which
is what gmsh receives (:meth:`Spline.segments`), so the curve evaluated here is the
curve that is meshed.

Conventions: a full circle is always :func:`full_circle`, the arc from ``-pi`` to
``pi`` (the gmsh mesh of a circle depends on where its arc starts, so every reader
and :func:`~fem_hopper.geometry.outline.outline_from_shape` agree on one start);
curves known only by evaluation (ellipses, rational splines, CAD kernel curves) become
quintic interpolants by :func:`fitted_spline`.

No gmsh or dolfinx here: this module is cheap to import.
"""

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import InputError

__all__ = ["Line", "Arc", "Spline", "full_circle", "fitted_spline", "diameter", "fmt_point",
           "distance_to_polyline"]

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(6)


def diameter(points):
    """Diagonal of the bounding box of ``points`` ``(n, 2)`` (the scale of tolerances)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def distance_to_polyline(points, poly):
    """Distance of each of ``points`` ``(m, 2)`` from the closed polyline ``poly`` ``(n, 2)``."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    a = np.asarray(poly, dtype=float)
    b = np.roll(a, -1, axis=0)
    d = b - a
    L2 = np.maximum((d * d).sum(axis=1), 1e-300)
    best = np.full(len(points), np.inf)
    for s in range(0, len(points), 256):  # blocks: (256, n) temporaries, not (m, n)
        p = points[s : s + 256, None, :]
        t = np.clip(((p - a) * d).sum(axis=2) / L2, 0.0, 1.0)
        dist = np.linalg.norm(a + t[..., None] * d - p, axis=2)
        best[s : s + 256] = dist.min(axis=1)
    return best


def fmt_point(p):
    """``(x, y)`` with 6 significant digits, for messages."""
    return "(" + ", ".join(f"{float(x):.6g}" for x in np.asarray(p).ravel()) + ")"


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
    is a full circle (build it with :func:`full_circle`).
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


def full_circle(center, radius):
    """The canonical full circle: counter-clockwise from angle ``-pi`` to ``pi``.

    gmsh (4.13) meshes a circle differently depending on where its arc starts, so a
    circle drawn in a DXF, an SVG, a STEP file or made by
    :func:`~fem_hopper.geometry.outline.outline_from_shape` is always this arc.
    """
    return Arc(center, radius, -math.pi, math.pi)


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
        """The B-spline of the full knot vector ``knots`` (``len(poles) + degree + 1``).

        Its domain is ``[knots[degree], knots[-degree - 1]]``; the knot vector need
        not be clamped (a DXF periodic spline has uniform knots and wrapped poles,
        and is closed on that domain).
        """
        t = np.asarray(knots, dtype=float)
        c = np.asarray(poles, dtype=float)
        k = int(degree)
        if (c.ndim != 2 or c.shape[1] != 2 or k < 1 or len(t) != len(c) + k + 1
                or np.any(np.diff(t) < 0) or not t[len(c)] > t[k]):
            raise InputError(f"outline: inconsistent B-spline ({len(t)} knots, {len(c)} poles, "
                             f"degree {k})")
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
            raise InputError(f"outline: spline has two equal consecutive points at {fmt_point(pts[i])}")
        u = np.concatenate([[0.0], np.cumsum(chords)])
        k = self.degree
        if len(pts) < k + 1 + (1 if self.periodic else 0):
            k = min(3, len(pts) - 1 - (1 if self.periodic else 0))
            if k < 1:
                raise InputError("outline: spline needs at least 3 points")
        bc = "periodic" if self.periodic else None
        return make_interp_spline(u, pts, k=k, bc_type=bc), 0.0, float(u[-1])

    @property
    def start(self):
        return self.point(0.0) if self.tck is not None else self.points[0].copy()

    @property
    def end(self):
        if self.tck is not None:
            return self.point(1.0)
        return self.points[0].copy() if self.periodic else self.points[-1].copy()

    @property
    def closed(self):
        """Whether the curve ends where it starts (periodic, or a closed B-spline)."""
        return self.periodic or bool(
            np.linalg.norm(self.end - self.start) <= 1e-12 * max(diameter(self.points), 1e-300))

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
        from scipy.optimize import minimize_scalar

        t = np.linspace(0.0, 1.0, max(64, 8 * len(self.points)) + 1)
        d = np.linalg.norm(self.point(t) - q, axis=-1)
        dmin, dmax = float(d.min()), float(d.max())
        for target, sign in ((int(np.argmin(d)), 1.0), (int(np.argmax(d)), -1.0)):
            # refine the sampled extremum on its neighbourhood (bounded Brent search)
            lo, hi = t[max(target - 1, 0)], t[min(target + 1, len(t) - 1)]
            f = lambda s: sign * float(np.linalg.norm(self.point(s) - q))  # noqa: E731
            best = minimize_scalar(f, bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-14 * max(hi - lo, 1e-300) + 1e-15})
            val = abs(float(best.fun))
            dmin, dmax = (min(dmin, val), dmax) if sign > 0 else (dmin, max(dmax, val))
        return dmin, dmax

    def segments(self, max_spans=128):
        """The same curve cut into clamped B-splines of at most about ``max_spans`` spans.

        Exact (Boehm knot insertion, :func:`scipy.interpolate.insert`): each segment is
        ``(poles, degree, knots, multiplicities)`` in OpenCASCADE's convention, clamped
        (end multiplicities ``degree + 1``, so the end poles are the end points), and
        consecutive segments share their end poles.  CAD kernels classify points
        against short curves much faster than against one curve of a thousand spans.
        A closed curve is cut in two at least: one B-spline from a point back to the
        same point is taken by gmsh for a periodic curve, whose knots these are not.
        """
        from scipy.interpolate import insert

        bs, lo, hi = self._curve
        k = bs.k
        inner = np.unique(bs.t[(bs.t > lo) & (bs.t < hi)])
        m = max(1, int(math.ceil((len(inner) + 1) / max_spans)))
        if self.closed:
            m = max(m, 2)
        # cut at the knots nearest to equal parameter (~ arc length) steps
        targets = lo + (hi - lo) * np.arange(1, m) / m
        cuts = {float(inner[np.argmin(np.abs(inner - x))]) if len(inner) else float(x)
                for x in targets}
        splits = [lo] + sorted(cuts) + [hi]
        for u in splits:
            missing = k - int(np.sum(bs.t == u))
            if missing > 0:
                bs = insert(u, bs, m=missing)
        t = np.asarray(bs.t, dtype=float)
        c = np.asarray(bs.c, dtype=float)[: len(t) - k - 1]  # FITPACK pads the poles
        out = []
        for a, b in zip(splits[:-1], splits[1:]):
            ia, ib = np.nonzero(t == a)[0], np.nonzero(t == b)[0]
            la, fb, lb = ia[-1], ib[0], ib[-1]
            poles = c[la - k : lb - k + 1]
            knots, mult = np.unique(t[la + 1 : fb], return_counts=True)
            out.append((poles, k, [float(a)] + list(map(float, knots)) + [float(b)],
                        [k + 1] + list(map(int, mult)) + [k + 1]))
        return out


def fitted_spline(curve, t0, t1, closed=False, rel_tol=1e-10, n=64, max_points=4096):
    """Quintic interpolant of a curve known only by evaluation.

    Ellipses, rational splines and the curves of a CAD kernel have no exact
    :class:`Spline`; they are sampled uniformly in their own parameter, and the
    samples are doubled until every sample midway between two is within
    ``rel_tol`` times the curve's size of the interpolant (or ``max_points`` is
    reached).

    Args:
        curve: ``curve(t) -> (len(t), 2)`` points for parameters in ``[t0, t1]``.
        closed: the curve ends where it starts: a periodic spline.
    """
    while True:
        t = np.linspace(t0, t1, n + 1)
        pts = np.asarray(curve(t), dtype=float).reshape(-1, 2)
        spline = Spline(pts[:-1] if closed else pts, periodic=closed, degree=5)
        # parameter of each sample on the spline (chord length), then Gauss-Newton
        # projection of the true midpoints onto it
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        u = np.concatenate([[0.0], np.cumsum(chords)]) / max(chords.sum(), 1e-300)
        s = 0.5 * (u[1:] + u[:-1])
        q = np.asarray(curve(0.5 * (t[1:] + t[:-1])), dtype=float).reshape(-1, 2)
        for _ in range(4):
            r, d = spline.point(s) - q, spline.tangent(s)
            s = s - np.sum(r * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-300)
        err = float(np.max(np.linalg.norm(spline.point(s) - q, axis=1)))
        if err <= rel_tol * max(diameter(pts), 1e-300) or 2 * n > max_points:
            return spline
        n *= 2
