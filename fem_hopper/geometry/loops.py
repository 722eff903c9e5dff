"""Loops of pieces: chaining unordered CAD pieces into one closed loop, and its topology.

A CAD reader finds lines, arcs and splines in any order and direction;
:func:`chain_pieces` orders and orients them into the one closed loop a
:class:`~fem_hopper.geometry.outline.PlanarOutline` is made of, naming what is wrong
(a free end, several loops, three curves meeting at a point) otherwise.
:func:`canonical_circle` gives a loop that is one circle the single arc every builder
agrees on; :func:`self_intersection` finds where a loop crosses itself (validation).

numpy only: cheap to import.
"""

import math

import numpy as np

from ..errors import InputError
from .pieces import Line, diameter, fmt_point, full_circle

__all__ = ["chain_pieces", "canonical_circle", "self_intersection"]


def self_intersection(outline, tol):
    """First crossing of two non-adjacent edges of a fine polygonisation, or ``None``.

    The candidate pairs come from a sweep in ``x`` (edges sorted by their left end: an
    edge's candidates are those that start before it ends), not from all ``n^2`` pairs
    (the demo's p = 20 square, 4000 edges: ``bench/bench_chord_steps.py`` times it).
    """
    poly = outline.polygon(tol=max(tol, 1e-6 * outline.size), max_points=4000)
    n = len(poly)
    if n < 3:
        return None
    a, b = poly, np.roll(poly, -1, axis=0)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.argsort(lo[:, 0], kind="stable")
    starts = lo[order, 0]
    # sorted positions k < m with starts[m] <= hi_x of k's edge + tol overlap in x
    ends = np.searchsorted(starts, hi[order, 0] + tol, side="right")
    for first in range(0, n, 512):
        k = np.arange(first, min(first + 512, n))
        counts = np.maximum(ends[k] - k - 1, 0)
        if not counts.any():
            continue
        rows = np.repeat(k, counts)
        offsets = np.arange(rows.size) - np.repeat(np.cumsum(counts) - counts, counts)
        ii, jj = order[rows], order[rows + 1 + offsets]
        ok = (lo[ii, 1] <= hi[jj, 1] + tol) & (lo[jj, 1] <= hi[ii, 1] + tol)
        gap = np.abs(ii - jj)
        ok &= (gap > 1) & (gap != n - 1)  # adjacent edges share a vertex
        ii, jj = ii[ok], jj[ok]
        if ii.size == 0:
            continue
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
            for m in np.nonzero(par)[0]:
                if _segment_distance(p[m], b[ii[m]], q[m], b[jj[m]]) <= tol:
                    return p[m]
        if np.any(cross):
            m = int(np.nonzero(cross)[0][0])
            return p[m] + t[m] * r[m]
    return None


def _segment_distance(a0, a1, b0, b1):
    def pt_seg(p, s0, s1):
        d = s1 - s0
        s = np.clip(np.dot(p - s0, d) / max(np.dot(d, d), 1e-300), 0, 1)
        return float(np.linalg.norm(s0 + s * d - p))

    return min(pt_seg(a0, b0, b1), pt_seg(a1, b0, b1), pt_seg(b0, a0, a1), pt_seg(b1, a0, a1))


def canonical_circle(pieces, rel_tol=1e-9):
    """A loop that is one circle (one arc, or arcs of one circle) as :func:`full_circle`."""
    if not all(p.kind == "arc" for p in pieces):
        return pieces
    c, r = pieces[0].center, pieces[0].radius
    tol = rel_tol * max(r, 1e-300)
    same = all(np.linalg.norm(p.center - c) <= tol and abs(p.radius - r) <= tol for p in pieces)
    sweep = sum(p.sweep for p in pieces)
    if same and abs(abs(sweep) - 2 * math.pi) <= 1e-9 and all(p.sweep * sweep > 0 for p in pieces):
        circle = full_circle(c, r)
        return [circle if sweep > 0 else circle.reversed()]
    return pieces


def chain_pieces(pieces, name="outline", rel_tol=1e-7):
    """Order and orient unordered pieces into one closed loop.

    Args:
        pieces: lines, arcs, splines in any order and direction.
        rel_tol: end points closer than ``rel_tol * size`` are the same point; lines
            are snapped so that the loop closes exactly.

    Raises:
        InputError: no pieces, an open loop (names the free end), several loops
            (names how many), or three pieces meeting at one point.
    """
    pieces = list(pieces)
    if not pieces:
        raise InputError(f"{name}: no curves found")
    size = diameter(np.vstack([p.point(np.linspace(0, 1, 5)) for p in pieces]))
    tol = rel_tol * max(size, 1e-300)
    for p in pieces:
        if p.length <= tol:
            raise InputError(f"{name}: degenerate (zero-length) {p.kind} at {fmt_point(p.start)}")
    closed = [p for p in pieces if np.linalg.norm(p.end - p.start) <= tol]
    open_ = [p for p in pieces if np.linalg.norm(p.end - p.start) > tol]
    if open_:
        ends = np.array([q for p in open_ for q in (p.start, p.end)])
        degree = (np.linalg.norm(ends[:, None, :] - ends[None, :, :], axis=2) <= tol).sum(axis=1)
        if degree.max() > 2:
            i = int(np.argmax(degree))
            raise InputError(f"{name}: {degree[i]} curves meet at {fmt_point(ends[i])}; the "
                             "outline must be one simple closed curve")
        if degree.min() < 2:
            free = ends[degree < 2]
            raise InputError(f"{name}: outline is open: {len(free)} free end(s), e.g. at "
                             f"{fmt_point(free[0])}"
                             + (f" and {fmt_point(free[1])}" if len(free) > 1 else ""))
    loops = [[p] for p in closed]
    unused = list(range(len(open_)))
    while unused:
        loop = [open_[unused.pop(0)]]
        while True:
            here = loop[-1].end
            hits = [i for i in unused
                    if min(np.linalg.norm(open_[i].start - here), np.linalg.norm(open_[i].end - here))
                    <= tol]
            if len(hits) > 1:
                raise InputError(f"{name}: {len(hits) + 1} curves meet at {fmt_point(here)}; the "
                                 "outline must be one simple closed curve")
            if not hits:
                break
            i = hits[0]
            unused.remove(i)
            p = open_[i]
            loop.append(p if np.linalg.norm(p.start - here) <= tol else p.reversed())
        if np.linalg.norm(loop[-1].end - loop[0].start) > tol:
            gap = float(np.linalg.norm(loop[-1].end - loop[0].start))
            raise InputError(f"{name}: outline is open: free ends at {fmt_point(loop[0].start)} "
                             f"and {fmt_point(loop[-1].end)} (gap {gap:.4g})")
        loops.append(loop)
    if len(loops) > 1:
        raise InputError(f"{name}: found {len(loops)} closed loops; the cross-section must be one "
                         "loop (remove construction lines, inner contours or duplicates)")
    return _snap(loops[0])


def _snap(loop):
    """Make consecutive end points identical where a line allows it."""
    out = list(loop)
    m = len(out)
    for i in range(m):
        nxt = out[(i + 1) % m]
        if out[i].kind == "line" and np.any(out[i].end != nxt.start):
            out[i] = Line(out[i].start, nxt.start)
        elif nxt.kind == "line" and np.any(out[i].end != nxt.start):
            out[(i + 1) % m] = Line(out[i].end, nxt.end)
    return out
