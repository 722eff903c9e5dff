"""Symmetries of an outline about the hopper axis, and the sector they leave to solve on.

A cross-section invariant under rotations by ``2 pi / n`` about the axis point and
under reflections in lines through it can be solved on one sector between two
adjacent mirror lines (angle ``pi / n``) with symmetry conditions on the cuts; the
mesher cuts that sector with ``build_mesh(..., sector=...)``.  Detection is geometric
(any outline, from a formula or a CAD file): a candidate map is accepted when it maps
dense samples of the wall onto the wall to within ``rel_tol`` of the outline's size.
Gravity and a tilted axis can break the symmetry; deciding whether the *problem* is
symmetric is the solver's business.
"""

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Symmetry", "detect_symmetry"]


@dataclass
class Symmetry:
    """Symmetry group of an outline about its axis point.

    Attributes:
        rotation_order: ``n`` of the largest rotation ``2 pi / n`` found (1: none;
            0: every rotation, a circle centred on the axis).
        mirror_angles: directions (radians, in ``[0, pi)``) of the mirror lines through
            the axis.
        sector: ``(phi0, phi1)`` of the smallest sector between two mirror lines that
            generates the outline (``None`` without a mirror line: rotation alone
            would need periodic conditions).
    """

    rotation_order: int = 1
    mirror_angles: list = field(default_factory=list)
    sector: tuple = None

    def as_dict(self):
        return {"rotation_order": self.rotation_order, "mirror_angles": list(self.mirror_angles),
                "sector": list(self.sector) if self.sector else None}


class _WallDistance:
    """Distance from points to a dense polyline of the wall (KD-tree + adjacent segments)."""

    def __init__(self, outline, rel_chord=1e-8):
        from scipy.spatial import cKDTree

        size = outline.size
        pts = []
        for p in outline.pieces:
            if p.kind == "line":
                n = 64
            elif p.kind == "arc":
                n = int(math.ceil(abs(p.sweep) / (2 * math.sqrt(2 * rel_chord * size / p.radius))))
            else:
                n = 32 * len(p.points)
            pts.append(p.point(np.arange(n) / n))
        self.poly = np.vstack(pts)
        self.tree = cKDTree(self.poly)

    def __call__(self, q):
        _, i = self.tree.query(q)
        n = len(self.poly)
        best = np.full(len(q), np.inf)
        for j0 in (i - 1, i):
            a, b = self.poly[j0 % n], self.poly[(j0 + 1) % n]
            d = b - a
            t = np.clip(((q - a) * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-300), 0, 1)
            best = np.minimum(best, np.linalg.norm(a + t[:, None] * d - q, axis=1))
        return best


def _critical_angles(outline):
    """Directions (from the axis) of the wall's distance extrema: every mirror line
    meets the wall at such points (or at corners, which are piece ends)."""
    from scipy.optimize import minimize_scalar

    ax = np.asarray(outline.axis)
    cand = [p.start for p in outline.pieces]
    for p in outline.pieces:
        if p.kind == "line":
            d = p.p1 - p.p0
            s = np.dot(ax - p.p0, d) / np.dot(d, d)
            if 0 < s < 1:
                cand.append(p.p0 + s * d)
        elif p.kind == "arc":
            v = p.center - ax
            if np.linalg.norm(v) > 0:
                for a in (math.atan2(v[1], v[0]), math.atan2(-v[1], -v[0])):
                    if p._contains_angle(a):
                        cand.append(p.center + p.radius * np.array([math.cos(a), math.sin(a)]))
        else:
            t = np.linspace(0, 1, 16 * len(p.points) + 1)
            r = np.linalg.norm(p.point(t) - ax, axis=1)
            dr = np.diff(r)
            for k in np.nonzero(dr[:-1] * dr[1:] < 0)[0]:
                lo, hi = t[k], t[k + 2]
                sign = 1.0 if dr[k] < 0 else -1.0  # minimum: minimise r; maximum: maximise
                best = minimize_scalar(lambda s: sign * np.linalg.norm(p.point(s) - ax),
                                       bounds=(lo, hi), method="bounded",
                                       options={"xatol": 1e-14})
                cand.append(p.point(best.x))
    v = np.array(cand) - ax
    ang = np.mod(np.arctan2(v[:, 1], v[:, 0]), math.pi)
    # a direction a rounding error below pi is the line at 0: without this the sector
    # (from the first mirror line) depended on the last bit of arctan2 on the machine
    # (the square's sector 45..90 deg on one machine, 0..45 on another)
    ang = np.sort(np.where(ang > math.pi - 1e-9, 0.0, ang))
    keep = np.concatenate([[True], np.diff(ang) > 1e-9])
    return ang[keep]


#: every this-many-th wall sample is mapped first (:func:`_detect_symmetry`)
_COARSE_STRIDE = 50

_known = {}  # fingerprint of an outline -> its Symmetry (a study solves one outline many times)


def detect_symmetry(outline, rel_tol=1e-6, max_order=24, n_samples=3000):
    """Rotations and mirror lines through the axis that map the outline onto itself.

    The answer is remembered for outlines with the same wall (the fingerprint is the
    exact wall samples and the axis): each test costs a fraction of a second, and a
    convergence study builds the same outline for every solve.

    Args:
        outline: a :class:`~fem_hopper.geometry.outline.PlanarOutline`.
        rel_tol: accepted deviation of a mapped wall sample, relative to the size.
        max_order: largest rotation order tried.

    Returns:
        :class:`Symmetry` (a copy: callers may keep it).
    """
    key = (np.asarray(outline.boundary_points(n_samples), dtype=float).tobytes(),
           tuple(np.asarray(outline.axis, dtype=float)), rel_tol, max_order)
    if key not in _known:
        if len(_known) > 16:
            _known.clear()
        _known[key] = _detect_symmetry(outline, rel_tol, max_order, n_samples)
    known = _known[key]
    return Symmetry(known.rotation_order, list(known.mirror_angles), known.sector)


def _detect_symmetry(outline, rel_tol, max_order, n_samples):
    ax = np.asarray(outline.axis, dtype=float)
    size = outline.size
    tol = rel_tol * size
    samples = outline.boundary_points(n_samples) - ax
    dist = _WallDistance(outline)
    r = np.linalg.norm(samples, axis=1)
    if np.ptp(r) <= tol:  # a circle about the axis
        return Symmetry(0, [], None)

    # most of the ~25 candidate maps fail at once: a sparse subset of the samples rejects
    # them before all 3000 are mapped
    coarse = samples[::_COARSE_STRIDE]

    def maps_onto(matrix):
        return all(bool(dist(points @ matrix.T + ax).max() <= tol) for points in (coarse, samples))

    order = 1
    for n in range(max_order, 1, -1):
        c, s = math.cos(2 * math.pi / n), math.sin(2 * math.pi / n)
        if maps_onto(np.array([[c, -s], [s, c]])):
            order = n
            break
    mirrors = []
    for beta in _critical_angles(outline):
        if any(abs(beta - m) < 1e-7 or abs(abs(beta - m) - math.pi) < 1e-7 for m in mirrors):
            continue
        c, s = math.cos(2 * beta), math.sin(2 * beta)
        if maps_onto(np.array([[c, s], [s, -c]])):
            mirrors.append(float(beta))
    mirrors.sort()
    sector = None
    if mirrors:
        # between the first mirror line at or above phi = 0 and the next one
        sector = (mirrors[0], mirrors[0] + math.pi / order)
    return Symmetry(order, mirrors, sector)
