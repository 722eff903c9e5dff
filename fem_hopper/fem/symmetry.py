"""Mirror symmetry of the problem: the reduced sector, its group, and the field maps.

The *problem* is symmetric under a reflection in a line through the axis when the
outline is (:func:`fem_hopper.geometry.symmetry.detect_symmetry`) and gravity's
horizontal part lies along the line (a tilt about ``e2`` keeps only ``Y = 0``).  With
two adjacent admissible mirror lines at angle ``pi / n`` the FE domain is the sector
between them (dihedral group of order ``2 n``); with a single one it is the half
domain on one side (order 2).  On the cuts, with in-plane unit normal ``m``, the
symmetric fields satisfy ``v . m = 0`` and ``T m - (m . T m) m = 0`` (least-squares
residuals in :mod:`.forms`).

A symmetric solution satisfies ``T(R x) = R T(x) R^T`` and ``v(R x) = R v(x)`` for every
group element ``R`` (a 3x3 orthogonal map fixing ``e3``), which is how the fields on
the whole cross-section are recovered from the sector.
"""

import math

import numpy as np

from ..errors import InputError

__all__ = ["SectorReduction", "choose_reduction", "reflection", "axis_size", "AXIS_FRACTION"]

_ANGLE_TOL = 1e-7
# An axisymmetric problem allows any sector, but a sector's corner at the axis costs
# accuracy there (10x at P3 for pi/4, where v3(0, 0) = -1 normalises): the half plane,
# whose cut runs straight through the axis, has no such corner.
_CONE_ORDER = 1
#: edge length at the axis, over ``mesh_size``, where the axis is a corner of the sector
#: (two mirror cuts meet there): the p = 20 square's P3 ``P(0, 0)`` was 1.65e-4 (MN)
#: and 1.35e-4 (VM) off the spectral value on the 90 deg sector at ``mesh_size = 0.06``,
#: 1.8e-5 on the whole section (VM) and 1.9e-5 with this refinement (VM), while the
#: L2 estimate (3e-5) does not see one point
AXIS_FRACTION = 0.25


def axis_size(reduction, mesh_size):
    """The mesh's edge length at the axis for ``reduction`` (``build_mesh(axis_size=...)``):
    :data:`AXIS_FRACTION` of ``mesh_size`` where the axis is a corner of the sector (one
    narrower than the half plane), else None."""
    if reduction is None or reduction.sector[1] - reduction.sector[0] >= math.pi - 1e-9:
        return None
    return AXIS_FRACTION * float(mesh_size)


def reflection(angle):
    """3x3 reflection in the vertical plane through the line at ``angle`` (radians)."""
    c, s = math.cos(2 * angle), math.sin(2 * angle)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, 1.0]])


def _rotation(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class SectorReduction:
    """The sector ``(phi0, phi1)`` bounded by mirror lines and its symmetry group.

    Attributes:
        sector: ``(phi0, phi1)`` radians; ``phi1 - phi0 = pi / n`` (``n = 1``: half domain).
        order: number of group elements (``2 n``): full area / sector area.
        elements: the ``2 n`` maps ``R`` (3x3) with ``R(sector)`` tiling the plane.
    """

    def __init__(self, phi0, phi1):
        self.sector = (float(phi0), float(phi1))
        n = math.pi / (phi1 - phi0)
        if abs(n - round(n)) > 1e-6:
            raise InputError(f"fe.symmetry: sector angle {phi1 - phi0:.6g} is not pi / n")
        self.n = int(round(n))
        self.order = 2 * self.n
        rot = [_rotation(2 * math.pi * j / self.n) for j in range(self.n)]
        self.elements = rot + [r @ reflection(phi0) for r in rot]

    def to_sector(self, X, Y):
        """Map points into the closed sector: ``(Xs, Ys, M)`` with ``(Xs, Ys, .) = M (X, Y, .)``.

        Repeated reflection in the bounding line on the side the point lies beyond;
        every reflection moves its angle toward the sector, so ``n + 1`` passes suffice.
        """
        X, Y = np.asarray(X, dtype=float).ravel(), np.asarray(Y, dtype=float).ravel()
        M = np.broadcast_to(np.eye(3), (len(X), 3, 3)).copy()
        pts = np.column_stack([X, Y, np.zeros_like(X)])
        phi0, phi1 = self.sector
        mid = 0.5 * (phi0 + phi1)
        half = 0.5 * (phi1 - phi0)
        for _ in range(4 * self.n + 4):
            ang = np.arctan2(pts[:, 1], pts[:, 0])
            rel = (ang - mid + math.pi) % (2 * math.pi) - math.pi  # in [-pi, pi)
            r = np.hypot(pts[:, 0], pts[:, 1])
            out = (np.abs(rel) > half * (1 + 1e-12)) & (r > 0)
            if not out.any():
                break
            # reflect in the nearer bounding line on the point's side
            line = np.where(rel > 0, phi1, phi0)
            for a in np.unique(line[out]):
                sel = out & (line == a)
                R = reflection(a)
                pts[sel] = pts[sel] @ R.T
                M[sel] = R @ M[sel]
        else:
            raise RuntimeError("symmetry: a point could not be mapped into the sector")
        return pts[:, 0], pts[:, 1], M


def _cuts_off_the_far_wall(outline, sector):
    """The sector to mesh: ``sector`` (the smallest one), or twice it when exactly one of
    its two cuts meets the wall at a protruding point (a local maximum of the wall's
    distance from the axis: a corner of the outline, where the wall stress peaks).

    Why.  A cut meets the wall at a corner of the sector mesh, where the weak (L2) wall
    and mirror conditions meet.  At such a mesh corner on the rounded corner of the
    p = 20 square (45 deg sector) the P3 peak wall normal stress converged at about
    ``h^0.6`` (MN: true errors 2.6e-3, 1.5e-3, 9.0e-4 as the cell there went 8.8e-4,
    3.2e-4, 1.5e-4; five adaptive cycles), while the same peak inside the wall of the
    90 deg sector met the 1e-3 wall target in two (``bench/results/accuracy.md``).
    With ``pi / n`` the smallest sector and ``n`` even, the mirror lines alternate
    between two kinds (for the square: through the corners, through the sides'
    middles) and every other one bounds the sector ``2 pi / n`` of a subgroup of order
    ``n``, whose cuts are both of the kind of the sector's non-protruding one.  For odd
    ``n`` each mirror line meets the wall once at either kind, so nothing is gained and
    the smallest sector is kept, as it is when both cuts are of one kind (a rectangle:
    both through sides' middles).
    """
    phi0, phi1 = sector
    n = int(round(math.pi / (phi1 - phi0)))
    if n < 2 or n % 2:
        return sector
    try:
        rho = outline.polar_shape().rho
    except InputError:  # not star-shaped about the axis: no wall radius per direction
        return sector
    step = 1e-3 * (phi1 - phi0)

    def protruding(phi):  # rho is even about a mirror line: its second difference decides
        r = np.asarray(rho(np.array([phi - step, phi, phi + step])), dtype=float)
        return r[0] + r[2] - 2.0 * r[1] < -1e-9 * r[1]

    ends = [protruding(phi0), protruding(phi1)]
    if ends[0] == ends[1]:
        return sector
    a = phi1 if ends[0] else phi0
    return a, a + 2.0 * (phi1 - phi0)


def choose_reduction(outline, gravity, mode="auto"):
    """The admissible reduction, or ``None``: the smallest sector between mirror lines,
    doubled where one of its cuts would meet the wall at a corner of the outline
    (:func:`_cuts_off_the_far_wall`).

    Args:
        outline: the planar outline (axis at the origin).
        gravity: the 3-vector ``rho g`` in the hopper frame.
        mode: ``"auto"`` or ``"none"``.
    """
    if mode == "none":
        return None
    if mode != "auto":
        raise InputError(f"fe.symmetry = {mode!r}: expected 'auto' or 'none'")
    from ..geometry.symmetry import detect_symmetry

    sym = detect_symmetry(outline)
    g = np.asarray(gravity, dtype=float)
    gh = float(np.hypot(g[0], g[1]))
    tilted = gh > 1e-12 * float(np.linalg.norm(g))
    g_angle = math.atan2(g[1], g[0]) % math.pi if tilted else None

    if sym.rotation_order == 0:  # a circle about the axis: every line is a mirror line
        if tilted:
            return SectorReduction(g_angle, g_angle + math.pi)
        return SectorReduction(0.0, math.pi / _CONE_ORDER)
    if not sym.mirror_angles:
        return None
    if not tilted:
        if sym.sector is None:
            a = sym.mirror_angles[0]
            return SectorReduction(a, a + math.pi)
        return SectorReduction(*_cuts_off_the_far_wall(outline, sym.sector))
    for a in sym.mirror_angles:
        d = (a - g_angle) % math.pi
        if min(d, math.pi - d) < _ANGLE_TOL:
            return SectorReduction(g_angle, g_angle + math.pi)
    return None
