"""The nearest point of an outline and its unit normal, for points on or near the wall.

A curved wall is meshed by polynomial (at most cubic) cells, whose facet normal is off
the exact one by ``O(h^order)``; the FE wall conditions take the exact normal instead
(:mod:`fem_hopper.fem.wall_normal`), read here at the nearest point of the outline.
"""

import numpy as np

__all__ = ["nearest_normals"]

#: samples per piece for the first guess of the nearest point (then Gauss-Newton)
SAMPLES_PER_PIECE = 4096
#: Gauss-Newton steps on ``|P(t) - q|^2``; each gains a factor ``distance x curvature``,
#: tiny for points within a cell's geometry error of the wall
NEWTON_STEPS = 8


def nearest_normals(outline, X, Y):
    """Outward unit normals of ``outline`` at the points nearest to ``(X, Y)``.

    Args:
        outline: a :class:`~fem_hopper.geometry.outline.PlanarOutline` (counter-clockwise).
        X, Y: arrays of points (any shape), expected within a small distance of the wall.

    Returns:
        ``(nX, nY, distance)`` shaped like ``X``.
    """
    from scipy.spatial import cKDTree

    X, Y = np.asarray(X, dtype=float), np.asarray(Y, dtype=float)
    q = np.column_stack([X.ravel(), Y.ravel()])
    pieces = outline.pieces
    t_grid = np.linspace(0.0, 1.0, SAMPLES_PER_PIECE)
    samples = np.vstack([piece.point(t_grid) for piece in pieces])
    _, index = cKDTree(samples).query(q)
    which, t = index // SAMPLES_PER_PIECE, t_grid[index % SAMPLES_PER_PIECE]
    nX, nY, dist = (np.empty(len(q)) for _ in range(3))
    for i, piece in enumerate(pieces):
        m = which == i
        if not np.any(m):
            continue
        ti, qi = t[m], q[m]
        # a closed piece (a periodic spline, a full circle) wraps its parameter
        periodic = bool(np.allclose(piece.start, piece.end, rtol=0.0, atol=1e-12 * max(piece.length, 1e-300)))
        for _ in range(NEWTON_STEPS):
            p, d = piece.point(ti), piece.tangent(ti)
            ti = ti - np.sum((p - qi) * d, axis=-1) / np.sum(d * d, axis=-1)
            ti = np.mod(ti, 1.0) if periodic else np.clip(ti, 0.0, 1.0)
        p, d = piece.point(ti), piece.tangent(ti)
        norm = np.hypot(d[:, 0], d[:, 1])
        nX[m], nY[m] = d[:, 1] / norm, -d[:, 0] / norm  # outward for a counter-clockwise curve
        dist[m] = np.hypot(*(p - qi).T)
    return nX.reshape(X.shape), nY.reshape(X.shape), dist.reshape(X.shape)
