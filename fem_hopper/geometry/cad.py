"""Hopper cross-sections from CAD files: the entry points.

A drawing is read by the reader of its format, its pieces (lines, arcs, splines) are
chained into one closed loop (:func:`~fem_hopper.geometry.outline.chain_pieces`),
scaled to metres and placed on the plane ``x3 = 1``
(:mod:`~fem_hopper.geometry.placement`).

========================================  ==============================================
extension                                 reader
========================================  ==============================================
``.dxf``                                  :mod:`~fem_hopper.geometry.dxf_reader`
``.svg``                                  :mod:`~fem_hopper.geometry.svg_reader`
``.csv .txt .dat .xy``                    :mod:`~fem_hopper.geometry.points_reader`
``.step .stp .iges .igs .brep .brp``      :mod:`~fem_hopper.geometry.occ_reader`
========================================  ==============================================

Conventions: drawing units are mandatory; every problem with a file is an
:class:`~fem_hopper.errors.InputError` of one line that names the file and the cause.
"""

import os

import numpy as np

from ..errors import InputError
from .fillet import round_corners
from .outline import PlanarOutline, chain_pieces
from .placement import UNITS, outline_from_sections, place_outline, unit_scale

__all__ = [
    "UNITS",
    "read_outline",
    "read_drawing",
    "place_outline",
    "outline_from_sections",
    "outline_from_table",
]

_FORMATS = {
    ".dxf": "dxf", ".svg": "svg",
    ".csv": "points", ".txt": "points", ".dat": "points", ".xy": "points",
    ".step": "occ", ".stp": "occ", ".iges": "occ", ".igs": "occ", ".brep": "occ", ".brp": "occ",
}


def _format_of(path):
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in _FORMATS:
        raise InputError(f"hopper.file = {path}: unknown outline format {ext!r} (expected "
                         f"{', '.join(sorted(_FORMATS))})")
    if not os.path.isfile(path):
        raise InputError(f"hopper.file = {path}: no such file")
    return _FORMATS[ext]


def _read(fmt, path, units, layer, spline):
    """The reader's pieces; any failure is an InputError naming the file."""
    from . import dxf_reader, occ_reader, points_reader, svg_reader

    try:
        if fmt == "dxf":
            return dxf_reader.read_dxf(path, units, layer)
        if fmt == "svg":
            return svg_reader.read_svg(path, units)
        if fmt == "points":
            return points_reader.read_points(path, spline)
        return occ_reader.read_occ(path)
    except InputError as exc:
        msg = _one_line(exc)
        if msg == str(exc) and os.path.basename(str(path)) in msg:
            raise
        named = os.path.basename(str(path)) in msg
        raise InputError(msg if named else f"hopper.file = {path}: {msg}") from exc
    except Exception as exc:  # noqa: BLE001 - a malformed file must not end in a traceback
        raise InputError(f"hopper.file = {path}: cannot read this {fmt.upper()} file "
                         f"({type(exc).__name__}: {_one_line(exc) or 'malformed data'})") from exc


def _one_line(exc):
    return " ".join(str(exc).split())


def _loop_outline(pieces, scale, name, source):
    """Chained, scaled to metres, counter-clockwise, starting at its lowest-leftmost vertex.

    The canonical start makes one geometry read from any format give the same gmsh
    input, hence the same mesh.
    """
    loop = chain_pieces(pieces, name)
    out = PlanarOutline([p.mapped(scale, np.zeros(2)) for p in loop], (0.0, 0.0), name, source)
    starts = np.array([p.start for p in out.pieces])
    key = np.round(starts / max(out.size, 1e-300), 9)
    first = int(np.lexsort((key[:, 0], key[:, 1]))[0])
    out.pieces = out.pieces[first:] + out.pieces[:first]
    return out


def read_drawing(path, units, layer=None, spline=False, name=None):
    """The closed outline drawn in ``path``, in metres, in the drawing's own frame.

    Returns:
        ``(PlanarOutline, z)``: ``z`` is the elevation of a planar STEP/IGES/BREP
        outline (metres) or ``None``; the outline's axis is the drawing origin.

    Raises:
        InputError: units missing, unknown format, unreadable file, open outline,
            several loops, or a STEP hopper surface (use :func:`read_outline`).
    """
    scale = unit_scale(units, path)
    fmt = _format_of(path)
    name = name or os.path.basename(str(path))
    z = None
    pieces = _read(fmt, path, units, layer, spline)
    if fmt == "occ":
        kind, pieces, z = pieces
        if kind != "planar":
            raise InputError(f"hopper.file = {path}: a 3D hopper surface, not a planar outline")
    outline = _loop_outline(pieces, scale, name, {"file": str(path), "format": fmt, "units": units})
    return outline, (None if z is None else z * scale)


def read_outline(path, units=None, height=None, apex=(0.0, 0.0), outlet=None, z_rim=None,
                 z_outlet=None, layer=None, spline=False, rel_tol=1e-3, validate=True,
                 corner_radius=None):
    """Cross-section on ``x3 = 1`` from a CAD file, validated.

    Exactly one placement: ``height`` (+ ``apex``) for a drawing; ``outlet`` (second
    drawing) with ``z_rim`` and ``z_outlet``; or nothing for a STEP/IGES/BREP hopper
    surface (sliced at a quarter and three quarters of its height).  All lengths
    (``height``, ``apex``, ``z_*``) are in the drawing ``units``.  ``corner_radius`` (drawing
    units) rounds every sharp corner of the section (:func:`.fillet.round_corners`): of the
    drawing; with two sections, of the rim section (``file``) at its height; of a hopper
    surface, of its upper slice at that slice's height.

    Raises:
        InputError: as :func:`read_drawing`, :func:`outline_from_sections` and
            :meth:`PlanarOutline.validate`, or a missing/ambiguous placement.
    """
    scale = unit_scale(units, path)
    name = os.path.basename(str(path))
    fmt = _format_of(path)
    if fmt == "occ" and outlet is None:
        kind, data, z = _read(fmt, path, units, layer, spline)
        if kind == "surface":
            if height is not None:
                raise InputError(f"hopper.height: {name} is a hopper surface; its apex is computed, "
                                 "do not give a height")
            (z_lo, lo), (z_hi, hi) = data
            src = {"file": str(path), "format": fmt, "units": units}
            top = _loop_outline(hi, scale, name, dict(src))
            low = _loop_outline(lo, scale, name, dict(src))
            out = outline_from_sections(top, z_hi * scale, low, z_lo * scale, rel_tol, name)
            out.source.update(placement="surface slices", slices_m=[z_lo * scale, z_hi * scale])
            out = _rounded_placed(out, corner_radius, scale, units)
            return out.validate() if validate else out
    if outlet is not None:
        if z_rim is None or z_outlet is None:
            raise InputError("hopper.z_rim and hopper.z_outlet are needed with an outlet section")
        rim, _ = read_drawing(path, units, layer, spline)
        low, _ = read_drawing(outlet, units, layer, spline)
        out = outline_from_sections(rim, float(z_rim) * scale, low, float(z_outlet) * scale,
                                    rel_tol, name)
        out.source.update(placement="two sections", outlet_file=str(outlet))
        out = _rounded_placed(out, corner_radius, scale, units)
    else:
        if height is None:
            raise InputError(f"hopper.height missing for {name}: give the outline plane's height "
                             "above the apex (or an outlet section)")
        drawing, z = read_drawing(path, units, layer, spline)
        if corner_radius is not None:  # in the drawing's frame: messages name its points
            drawing = round_corners(drawing, float(corner_radius) * scale, scale, units)
        out = place_outline(drawing, float(height) * scale, np.asarray(apex, dtype=float) * scale)
        # the drawing's plane in its own frame (a 2-D drawing: z = 0), for output there
        out.source.update(placement="height", plane_z_m=0.0 if z is None else float(z))
    return out.validate() if validate else out


def _rounded_placed(out, corner_radius, scale, units):
    """``out`` (placed on ``x3 = 1``) with its corners rounded, the radius given in the
    drawing's units at the rim section's height."""
    if corner_radius is None:
        return out
    per_unit = scale / out.source["height_m"]
    return round_corners(out, float(corner_radius) * per_unit, per_unit, units)


def outline_from_table(hopper, base_dir="."):
    """``read_outline`` from a scene's ``[hopper]`` table (``shape = "outline"``).

    Keys: ``file`` (relative to ``base_dir``), ``units``, then ``height`` and
    optional ``apex = [x, y]``, or ``outlet_file``, ``z_rim``, ``z_outlet``;
    optional ``layer`` (DXF), ``spline`` (point lists), ``similarity_tol``, ``corner_radius``.
    """
    if "file" not in hopper:
        raise InputError("hopper.file missing: shape = 'outline' needs a drawing")

    def resolve(p):
        return p if os.path.isabs(p) else os.path.join(base_dir, p)

    return read_outline(
        resolve(hopper["file"]), hopper.get("units"), height=hopper.get("height"),
        apex=hopper.get("apex", (0.0, 0.0)),
        outlet=resolve(hopper["outlet_file"]) if hopper.get("outlet_file") else None,
        z_rim=hopper.get("z_rim"), z_outlet=hopper.get("z_outlet"), layer=hopper.get("layer"),
        spline=bool(hopper.get("spline", False)), rel_tol=float(hopper.get("similarity_tol", 1e-3)),
        corner_radius=hopper.get("corner_radius"))
