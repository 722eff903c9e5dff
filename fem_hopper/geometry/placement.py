"""Placing a drawn cross-section on the plane ``x3 = 1``: units, height and apex.

The planar formulation wants the hopper's cross-section at unit height above the apex,
with the apex's foot at the origin.  A drawing (an outline in metres in its own
frame, from :func:`fem_hopper.geometry.cad.read_drawing`) is placed either

* by its plane's ``height`` above the apex and the apex's foot ``apex`` in drawing
  coordinates (:func:`place_outline`), or
* from two parallel sections of the same hopper, top rim and outlet with their
  elevations, from which the apex is computed (:func:`outline_from_sections`); the
  pair is refused when the outlet is not the rim scaled about one apex (a transition
  hopper has no similarity solution).

Conventions: drawing units are mandatory (:data:`UNITS`, :func:`unit_scale`), and
every length the user gives with a drawing (height, apex, elevations) is in them.
"""

import math
import os

import numpy as np

from ..errors import InputError
from .pieces import distance_to_polyline, fmt_point

__all__ = ["UNITS", "unit_scale", "place_outline", "outline_from_sections"]

UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "inch": 0.0254, "in": 0.0254, "ft": 0.3048}


def unit_scale(units, path):
    """Metres per drawing unit; ``path`` names the drawing in the message."""
    if units is None or units == "":
        raise InputError(f"hopper.units missing for {os.path.basename(str(path))}: declare the "
                         f"drawing units, one of {', '.join(sorted(UNITS))}")
    key = str(units).strip().lower()
    if key not in UNITS:
        raise InputError(f"hopper.units = {units!r}: expected one of {', '.join(sorted(UNITS))}")
    return UNITS[key]


def place_outline(drawing, height, apex=(0.0, 0.0)):
    """Cross-section on ``x3 = 1`` from a drawing ``height`` above the apex (metres).

    Args:
        drawing: outline in metres, drawing frame.
        height: height of the drawing plane above the apex (> 0, metres).
        apex: the apex's foot in the drawing frame (metres).
    """
    height = float(height)
    if not (math.isfinite(height) and height > 0):
        raise InputError(f"hopper.height = {height}: the outline plane must lie above the apex "
                         "(positive height)")
    apex = np.asarray(apex, dtype=float).reshape(2)
    out = drawing.mapped(1.0 / height, -apex / height, axis=(0.0, 0.0))
    out.source.update(height_m=height, apex_m=apex.tolist())
    return out


def _centroid(outline):
    poly = outline.polygon(tol=1e-6 * outline.size)
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    A = 0.5 * cr.sum()
    return np.array([((x + xn) * cr).sum(), ((y + yn) * cr).sum()]) / (6 * A)


def outline_from_sections(rim, z_rim, outlet, z_outlet, rel_tol=1e-3, name=None):
    """Apex and cross-section on ``x3 = 1`` from two parallel sections of one hopper.

    A self-similar hopper (a cone from one apex over a closed curve) has every
    horizontal section a scaled copy of the others about the apex's vertical: the
    outlet is ``a + s (rim - a)``.  ``s`` comes from the area ratio, the apex foot
    ``a`` from the centroids, then the scaled rim is compared with the outlet.

    Args:
        rim, outlet: outlines in metres in one drawing frame.
        z_rim, z_outlet: their elevations (metres), ``z_outlet < z_rim``.
        rel_tol: largest accepted deviation (Hausdorff distance / outlet size).

    Returns:
        :class:`~fem_hopper.geometry.outline.PlanarOutline` on ``x3 = 1`` with
        ``source`` holding the apex (``apex_m`` foot, ``apex_z_m``), ``height_m`` of
        the rim and the deviation.

    Raises:
        InputError: equal elevations, widening downward, or not self-similar.
    """
    name = name or rim.name
    dz = float(z_rim) - float(z_outlet)
    if not (math.isfinite(dz) and dz > 0):
        raise InputError(f"{name}: the rim must lie above the outlet (z_rim = {z_rim}, "
                         f"z_outlet = {z_outlet})")
    s = math.sqrt(outlet.area() / rim.area())
    if s >= 1.0 - 1e-6:
        raise InputError(f"{name}: the outlet is not smaller than the rim (area ratio "
                         f"{s * s:.4g}); a converging hopper narrows downward toward its apex")
    c_r, c_o = _centroid(rim), _centroid(outlet)
    apex = (c_o - s * c_r) / (1.0 - s)
    height = dz / (1.0 - s)  # rim's height above the apex
    predicted = rim.mapped(s, (1.0 - s) * apex)
    tol_size = outlet.size
    p_pred = predicted.boundary_points(1200)
    p_out = outlet.boundary_points(1200)
    d1 = distance_to_polyline(p_pred, outlet.polygon(tol=1e-6 * tol_size))
    d2 = distance_to_polyline(p_out, predicted.polygon(tol=1e-6 * tol_size))
    dev = max(d1.max(), d2.max())
    if dev > rel_tol * tol_size:
        where = p_pred[np.argmax(d1)] if d1.max() >= d2.max() else p_out[np.argmax(d2)]
        raise InputError(
            f"{name}: not self-similar: the outlet differs from the rim scaled about a common "
            f"apex by {dev:.4g} m ({100 * dev / tol_size:.3g}% of its size, tolerance "
            f"{100 * rel_tol:.3g}%) near {fmt_point(where)} m; the walls are not a cone from one "
            "apex (e.g. a transition hopper, square top and round outlet), so there is no "
            "similarity solution")
    out = place_outline(rim, height, apex)
    out.source.update(apex_z_m=float(z_rim) - height, section_ratio=s,
                      self_similarity_deviation=float(dev / tol_size))
    return out
