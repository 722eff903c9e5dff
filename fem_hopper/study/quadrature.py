"""A quadrature over any cross-section, star-shaped or not, for the study's L2 errors.

A star-shaped section has the polar rule of
:func:`fem_hopper.spectral.accuracy.cross_section_quadrature` (Gauss in ``theta / C(phi)``,
trapezoidal in ``phi``), the one the solvers' own estimates use.  A section that is not
star-shaped about its axis (the L-shape of ``meshes/l_shape.dxf``) has no ``C(phi)``;
its rule here is built on the planar outline alone, so it does not depend on any mesh of
the study: the Delaunay triangulation of the outline's polygon (boundary points a grid
step apart) and of the points of a square grid inside it, the triangles whose centroid
lies outside dropped (a non-convex outline's hull), and the 6-point degree-4 Gauss rule
on each triangle.  The rule integrates over the polygon, whose chord error is about
``1e-4`` of the section's size; that is far below what an error *measure* needs (a
relative error of the norm of ``1e-3`` changes a measured error by ``0.1 %``).
"""

import numpy as np

__all__ = ["planar_quadrature", "GRID_STEPS"]

# grid steps across the section's bounding box (48: 3310 triangles, 19860 points on the
# L-shape, where the polar rule of a star-shaped section has 32 x 256 = 8192)
GRID_STEPS = 48

# Dunavant's degree-4 rule: barycentric points (a, b, b) and weights, each with its 3 turns
_RULE = ((0.108103018168070, 0.445948490915965, 0.223381589678011),
         (0.816847572980459, 0.091576213509771, 0.109951743655322))


def _rule():
    bary, weights = [], []
    for a, b, w in _RULE:
        for turn in range(3):
            p = [b, b, b]
            p[turn] = a
            bary.append(p)
            weights.append(w)
    return np.array(bary), np.array(weights)


def _resampled(polygon, step):
    """The closed polygon with points at most ``step`` apart (its vertices kept)."""
    out = []
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
        k = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        t = np.arange(k)[:, None] / k
        out.append(a + t * (b - a))
    return np.vstack(out)


def planar_quadrature(outline, grid_steps=GRID_STEPS):
    """Points ``(X, Y)`` of the plane ``x3 = 1`` and area weights over ``outline``.

    Args:
        outline: a :class:`~fem_hopper.geometry.outline.PlanarOutline` (any simple curve).
        grid_steps: grid steps across the larger side of its bounding box.

    Returns:
        ``(X, Y, w)``: flat arrays; ``sum(w)`` is the area inside the outline's polygon.
    """
    from matplotlib.path import Path
    from scipy.spatial import Delaunay

    from ..geometry.pieces import distance_to_polyline

    polygon = outline.polygon()
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    step = float(np.max(hi - lo)) / int(grid_steps)
    boundary = _resampled(polygon, 0.5 * step)
    gx = np.arange(lo[0] + 0.5 * step, hi[0], step)
    gy = np.arange(lo[1] + 0.5 * step, hi[1], step)
    grid = np.column_stack([a.ravel() for a in np.meshgrid(gx, gy)])
    path = Path(polygon)
    grid = grid[path.contains_points(grid)]
    # grid points within a quarter step of the wall only make slivers
    grid = grid[distance_to_polyline(grid, polygon) > 0.25 * step]
    points = np.vstack([boundary, grid])
    tri = points[Delaunay(points).simplices]  # (n, 3, 2)
    tri = tri[path.contains_points(tri.mean(axis=1))]
    area = 0.5 * np.abs((tri[:, 1, 0] - tri[:, 0, 0]) * (tri[:, 2, 1] - tri[:, 0, 1])
                        - (tri[:, 2, 0] - tri[:, 0, 0]) * (tri[:, 1, 1] - tri[:, 0, 1]))
    bary, weights = _rule()
    xy = np.einsum("qk,nkd->nqd", bary, tri)
    w = area[:, None] * weights[None, :]
    return xy[..., 0].ravel(), xy[..., 1].ravel(), w.ravel()

