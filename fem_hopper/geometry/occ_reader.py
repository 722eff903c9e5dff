"""STEP, IGES and BREP models of a cross-section or of the hopper wall (gmsh's OpenCASCADE).

A model is either

* planar (its bounding box has no height): a face or a wire at one elevation, the
  cross-section itself; its boundary curves are the outline; or
* a wall surface (no solid): it is sliced by two horizontal planes, at a quarter and
  three quarters of its height, and the two sections go to
  :func:`~fem_hopper.geometry.placement.outline_from_sections`, which finds the apex.

Conventions: OpenCASCADE returns plane sections of planar or conical faces as
B-splines; a curve whose samples lie on a line or a circle to ``1e-9`` of its size is
made that line or arc, so flat walls stay straight and round walls circular in the
mesh; any other curve is a fitted quintic spline of the kernel's own evaluation.
Coordinates are in the model's units (``hopper.units``).
"""

import math

import numpy as np

from ..errors import InputError
from .pieces import Arc, Line, diameter, fitted_spline

__all__ = ["read_occ"]


def _circumcenter(a, b, c):
    d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    ux = ((a @ a) * (b[1] - c[1]) + (b @ b) * (c[1] - a[1]) + (c @ c) * (a[1] - b[1])) / d
    uy = ((a @ a) * (c[0] - b[0]) + (b @ b) * (a[0] - c[0]) + (c @ c) * (b[0] - a[0])) / d
    return np.array([ux, uy])


def _line_or_arc(xy, rel_tol=1e-9):
    """The line or circle arc that samples ``xy`` lie on, or ``None``."""
    size = diameter(xy)
    chord = xy[-1] - xy[0]
    L = float(np.linalg.norm(chord))
    if L > 0:
        off = np.abs((xy[:, 0] - xy[0, 0]) * chord[1] - (xy[:, 1] - xy[0, 1]) * chord[0]) / L
        if off.max() <= rel_tol * size:
            return Line(xy[0], xy[-1])
    n = len(xy)
    with np.errstate(all="ignore"):
        center = _circumcenter(xy[0], xy[n // 3], xy[(2 * n) // 3])
    if np.all(np.isfinite(center)):
        r = np.linalg.norm(xy - center, axis=1)
        if np.ptp(r) <= rel_tol * size:
            ang = np.unwrap(np.arctan2(xy[:, 1] - center[1], xy[:, 0] - center[0]))
            return Arc(center, float(r.mean()), ang[0], ang[-1])
    return None


def _occ_piece(gmsh, tag):
    """One OCC curve as a piece, from its type and its parametrisation."""
    lo, hi = (b[0] for b in gmsh.model.getParametrizationBounds(1, tag))

    def curve(t):
        return np.array(gmsh.model.getValue(1, tag, [float(x) for x in t])).reshape(-1, 3)[:, :2]

    xy = curve(np.linspace(lo, hi, 257))
    if gmsh.model.getType(1, tag) == "Line":
        return Line(xy[0], xy[-1])
    piece = _line_or_arc(xy)
    if piece is None:
        closed = float(np.linalg.norm(xy[-1] - xy[0])) <= 1e-12 * diameter(xy)
        piece = fitted_spline(curve, lo, hi, closed)
    return piece


def _occ_import(gmsh, path):
    try:
        ents = gmsh.model.occ.importShapes(path)
        gmsh.model.occ.synchronize()
    except Exception as exc:  # noqa: BLE001 - gmsh raises a bare Exception
        raise InputError(f"hopper.file = {path}: OpenCASCADE could not read it ({exc})") from exc
    if not ents:
        raise InputError(f"hopper.file = {path}: the file holds no shapes")
    return ents


def _slice(gmsh, walls, z, box):
    """Curves where the plane ``x3 = z`` cuts the wall surfaces (OCC fragment)."""
    occ = gmsh.model.occ
    x0, y0, x1, y1 = box
    pad = 0.5 * max(x1 - x0, y1 - y0) + 1.0
    plane = occ.addRectangle(x0 - pad, y0 - pad, z, x1 - x0 + 2 * pad, y1 - y0 + 2 * pad)
    out, out_map = occ.fragment(list(walls), [(2, plane)], removeObject=False, removeTool=True)
    occ.synchronize()
    wall_parts = {t for m in out_map[: len(walls)] for d, t in m if d == 2}
    plane_parts = {t for d, t in out_map[len(walls)] if d == 2}
    curves = []
    for _, c in gmsh.model.getEntities(1):
        up, _ = gmsh.model.getAdjacencies(1, c)
        up = set(int(u) for u in up)
        if up & wall_parts and up & plane_parts:
            bb = gmsh.model.getBoundingBox(1, c)
            if abs(bb[2] - z) < 1e-7 * pad and abs(bb[5] - z) < 1e-7 * pad:
                curves.append(c)
    pieces = [_occ_piece(gmsh, c) for c in curves]
    # leave the model as imported for the next slice
    occ.remove([(2, t) for t in plane_parts], recursive=True)
    occ.synchronize()
    return pieces


def read_occ(path):
    """The curves of a STEP/IGES/BREP model, in its units.

    Returns:
        ``("planar", pieces, z)`` for a planar model at elevation ``z``, or
        ``("surface", [(z_low, pieces), (z_high, pieces)], None)`` for a wall surface.

    Raises:
        InputError: unreadable, empty, a solid, or neither planar nor a surface.
    """
    from .mesh import gmsh_session

    with gmsh_session() as gmsh:
        _occ_import(gmsh, path)
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(-1, -1)
        size = math.hypot(x1 - x0, y1 - y0)
        if z1 - z0 <= 1e-9 * max(size, 1e-300):
            faces = gmsh.model.getEntities(2)
            if faces:
                bnd = gmsh.model.getBoundary(faces, combined=True, oriented=False)
                curves = sorted({abs(t) for d, t in bnd if d == 1})
            else:
                curves = [t for _, t in gmsh.model.getEntities(1)]
            return "planar", [_occ_piece(gmsh, c) for c in curves], 0.5 * (z0 + z1)
        if gmsh.model.getEntities(3):
            raise InputError(f"hopper.file = {path}: holds a solid; give the hopper's wall surface "
                             "(or a planar outline)")
        walls = gmsh.model.getEntities(2)
        if not walls:
            raise InputError(f"hopper.file = {path}: not planar and has no surfaces to slice")
        sections = [(z, _slice(gmsh, walls, z, (x0, y0, x1, y1)))
                    for z in (z0 + 0.25 * (z1 - z0), z0 + 0.75 * (z1 - z0))]
        return "surface", sections, None
