"""Point lists of a cross-section: CSV and plain-text files (``.csv .txt .dat .xy``).

One point a line, ``X, Y`` or ``X, Y, Z`` (``Z`` ignored), separated by commas,
semicolons or blanks; ``#`` starts a comment; header lines before the first point
are skipped.  The points go round the outline once; repeating the first point at the
end is allowed.  A blank line separates loops, and a cross-section is one loop.

Conventions: the points are the vertices of a polygon, or, with ``spline = true``,
points of a smooth closed wall, interpolated by a periodic cubic spline.  Of a
polygon, only the vertices where the wall turns by at least
:data:`~fem_hopper.geometry.outline.CORNER_TURN_DEG` are corners, so a dense list of
points on a smooth wall is not refined as a chain of corners.
"""

import re

import numpy as np

from ..errors import InputError
from .pieces import Line, Spline

__all__ = ["read_points"]


def _point_groups(path):
    groups, cur = [], []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, raw in enumerate(fh, 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                if cur:
                    groups.append(cur)
                    cur = []
                continue
            fields = [x for x in re.split(r"[,;\s]+", line) if x]
            try:
                vals = [float(x) for x in fields]
            except ValueError:
                if not groups and not cur:
                    continue  # a header line
                raise InputError(f"hopper.file = {path}: line {lineno} is not a point: {line!r}")
            if len(vals) not in (2, 3):
                raise InputError(f"hopper.file = {path}: line {lineno} has {len(vals)} values; "
                                 "expected X, Y (or X, Y, Z)")
            cur.append(vals[:2])
    if cur:
        groups.append(cur)
    return groups


def read_points(path, spline=False):
    """Pieces (drawing units) of the loop listed in ``path``: lines, or one periodic spline.

    Raises:
        InputError: a line that is not a point, several loops, fewer than 3 points.
    """
    groups = _point_groups(path)
    if not groups:
        raise InputError(f"hopper.file = {path}: no points")
    if len(groups) > 1:
        raise InputError(f"hopper.file = {path}: found {len(groups)} loops (blocks separated by "
                         "blank lines); the cross-section must be one loop")
    pts = np.array(groups[0], dtype=float)
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise InputError(f"hopper.file = {path}: an outline needs at least 3 points")
    if spline:
        return [Spline(pts, periodic=True, degree=3)]
    return [Line(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
