"""A star-shaped planar outline seen as a :class:`~fem_hopper.geometry.shapes.Shape`.

CAD outlines arrive as :class:`~fem_hopper.geometry.outline.PlanarOutline` pieces on the
plane ``x3 = 1``.  The FE solver meshes them directly, whatever their shape.  The
spectral solver and the polar post-processing need the ``theta < C(phi)`` form; when
the outline is star-shaped about the axis point this adapter provides it, with
``rho(phi)`` from the intersection of the ray with a fine polygon of the wall (chord
error ~1e-10 of the size) and ``drho`` from the hit segment, and the symmetry flags
from :func:`~fem_hopper.geometry.symmetry.detect_symmetry`.
"""

import math

import numpy as np

from ..errors import InputError
from ..limits import THETA_W_MAX_DEG
from .outline import is_star_shaped
from .shapes import WallRadiusShape

__all__ = ["OutlineShape", "wall_geometry", "wall_points_at", "piece_edges"]


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class OutlineShape(WallRadiusShape):
    """Star-shaped outline as ``rho(phi)`` about its axis point (the origin)."""

    name = "outline"

    def __init__(self, outline):
        from .symmetry import detect_symmetry

        if any(abs(a) > 1e-12 for a in outline.axis):
            raise InputError(f"{outline.name}: the axis point must be the origin of the plane")
        if not is_star_shaped(outline):
            raise InputError(
                f"hopper.file: outline {outline.name!r} is not star-shaped about the axis; "
                "only solver.method = 'fe' can solve it")
        self.outline = outline
        # A fine polygon locates the hit piece and parameter; Newton on the exact piece
        # then makes rho and drho exact to rounding.
        verts, owner, param = [], [], []
        for i, piece in enumerate(outline.pieces):
            c = 1 if piece.kind == "line" else 256
            t = np.arange(c) / c
            verts.append(piece.point(t))
            owner.append(np.full(c, i))
            param.append(t)
        self._a = np.vstack(verts)
        self._d = np.roll(self._a, -1, axis=0) - self._a
        self._owner = np.concatenate(owner)
        self._t0 = np.concatenate(param)
        self._t1 = np.where(np.roll(self._owner, -1) == self._owner, np.roll(self._t0, -1), 1.0)
        # polar angle range of each segment, for the ray test
        sym = detect_symmetry(outline)
        self.rotation_order = sym.rotation_order
        self.mirror = self.rotation_order == 0 or any(
            min(abs(m), abs(m - math.pi)) < 1e-9 for m in sym.mirror_angles)
        lo, hi = outline.wall_half_angles()
        if not (0.0 < lo and hi < THETA_W_MAX_DEG):
            raise InputError(f"{outline.name}: wall half-angles {lo:.3g}..{hi:.3g} deg leave "
                             f"(0, {THETA_W_MAX_DEG:g})")

    def _hit(self, phi):
        """``rho`` and ``drho/dphi`` of the wall along the rays ``phi``."""
        phi = np.asarray(phi, dtype=float)
        u = np.stack([np.cos(phi), np.sin(phi)], axis=-1).reshape(-1, 2)
        a, d = self._a, self._d
        seg = np.empty(len(u), dtype=np.int64)
        frac = np.empty(len(u))
        for s in range(0, len(u), 512):
            uu = u[s:s + 512, None, :]
            den = _cross(uu, d[None])
            with np.errstate(divide="ignore", invalid="ignore"):
                t = _cross(a[None], uu) / den
                r = _cross(a[None], d[None]) / den
            ok = (t >= -1e-9) & (t <= 1 + 1e-9) & (r > 0)
            r = np.where(ok, r, np.inf)
            k = np.argmin(r, axis=1)
            seg[s:s + 512] = k
            frac[s:s + 512] = np.clip(t[np.arange(len(k)), k], 0.0, 1.0)
        rho = np.empty(len(u))
        drho = np.empty(len(u))
        piece_of = self._owner[seg]
        t = self._t0[seg] + frac * (self._t1[seg] - self._t0[seg])
        for i, piece in enumerate(self.outline.pieces):
            m = piece_of == i
            if not np.any(m):
                continue
            ti, ui = t[m], u[m]
            for _ in range(8):  # Newton on cross(P(t), u) = 0
                step = _cross(piece.point(ti), ui) / _cross(piece.tangent(ti), ui)
                ti = ti - step
                if np.max(np.abs(step)) < 1e-15:
                    break
            P, dP = piece.point(ti), piece.tangent(ti)
            r = np.sum(P * ui, axis=-1)
            dt = -r / _cross(dP, ui)          # from P(t(phi)) = rho u
            rho[m] = r
            drho[m] = np.sum(dP * ui, axis=-1) * dt
        return rho.reshape(phi.shape), drho.reshape(phi.shape)

    def rho(self, phi):
        return self._hit(phi)[0]

    def drho(self, phi):
        return self._hit(phi)[1]

    def describe(self):
        return {"shape": "outline", "name": self.outline.name}

    cone_half_angle = property(lambda self: self.outline.cone_half_angle)

    def planar_outline(self):
        return self.outline


def wall_points_at(section, s):
    """Points and outward unit normals of a wall at arclength parameters ``s``.

    Args:
        section: any cross-section (:mod:`fem_hopper.geometry.section`).
        s: arclength positions along the outline's pieces, taken modulo the perimeter
            (arclength is proportional to each piece's parameter for lines and arcs, and
            close to it for splines).

    Returns:
        ``(X, Y, nX, nY, piece)``: arrays shaped like ``s``; ``piece`` the index of the
        outline piece each point lies on.
    """
    pieces = section.planar_outline().pieces
    edges = piece_edges(section)
    s = np.mod(np.asarray(s, dtype=float), edges[-1])
    k = np.minimum(np.searchsorted(edges, s, side="right") - 1, len(pieces) - 1)
    X, Y, tx, ty = (np.empty(s.shape) for _ in range(4))
    for i, piece in enumerate(pieces):
        m = k == i
        if not np.any(m):
            continue
        t = (s[m] - edges[i]) / (edges[i + 1] - edges[i])
        pt, tg = piece.point(t), piece.tangent(t)
        X[m], Y[m], tx[m], ty[m] = pt[:, 0], pt[:, 1], tg[:, 0], tg[:, 1]
    tn = np.hypot(tx, ty)
    return X, Y, ty / tn, -tx / tn, k  # outward for a counter-clockwise curve


def piece_edges(section):
    """Arclength positions where the outline's pieces start, and the perimeter last."""
    lengths = [p.length for p in section.planar_outline().pieces]
    return np.concatenate([[0.0], np.cumsum(lengths)])


def wall_geometry(section, n=256):
    """Points, outward unit normals, azimuth and arclength along a wall.

    Args:
        section: any cross-section (:mod:`fem_hopper.geometry.section`); its planar
            outline's pieces give exact points and tangents.

    Returns:
        dict of ``X, Y, nX, nY, phi, arclength`` (arrays of length ``n``, at the
        midpoints of ``n`` equal arclength steps, so no point falls on a corner) and
        ``perimeter``.
    """
    s = (np.arange(n) + 0.5) * piece_edges(section)[-1] / n
    X, Y, nX, nY, _ = wall_points_at(section, s)
    phi = np.arctan2(Y, X)
    closed = np.append(np.column_stack([X, Y]), [[X[0], Y[0]]], axis=0)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    return {"X": X, "Y": Y, "nX": nX, "nY": nY, "phi": phi, "arclength": arc[:-1],
            "perimeter": arc[-1]}
