"""Where output points go: the hopper frame, or the CAD drawing's own frame and units.

The solvers work on the plane ``x3 = 1`` of the hopper frame (apex at the origin).  A CAD
outline was placed there by its height ``h`` above the apex and the apex's foot ``a``
(both in metres, drawing frame; :mod:`fem_hopper.geometry.placement`), so the point
``(X, Y)`` of the plane is the drawing point ``a + h (X, Y)`` on the drawing's section
plane.  With ``output.frame = "drawing"`` the field and wall files use those
coordinates, in the drawing's units, so a result overlays the drawing or the STEP model
in ParaView.  Axes are parallel in both frames (the drawing's z is the hopper axis), so
vectors and tensors are unchanged.
"""

import numpy as np

from ..errors import InputError
from ..geometry.placement import UNITS

__all__ = ["OutputFrame", "output_frame"]


class OutputFrame:
    """An affine placement ``(X, Y) -> origin + length (X, Y, 1)`` of the plane x3 = 1.

    Attributes:
        name: ``"hopper"`` or ``"drawing"``.
        description: one sentence for the files' metadata.
    """

    def __init__(self, name, origin, length, description):
        self.name = name
        self.origin = np.asarray(origin, dtype=float)
        self.length = float(length)
        self.description = description

    def points(self, X, Y):
        """``(n, 3)`` coordinates of the points ``(X, Y)`` of the plane x3 = 1."""
        X = np.asarray(X, dtype=float).ravel()
        plane = np.column_stack([X, np.asarray(Y, dtype=float).ravel(), np.ones_like(X)])
        return self.origin + self.length * plane


HOPPER = OutputFrame("hopper", np.zeros(3), 1.0,
                     "hopper frame: apex at the origin, e3 up the axis; points on the plane x3 = 1")


def output_frame(scene):
    """The frame ``scene["output"]["frame"]`` asks for.

    Raises:
        InputError: ``frame = "drawing"`` for a scene without a CAD outline.
    """
    if scene["output"]["frame"] == "hopper":
        return HOPPER
    if scene["hopper"]["shape"] != "outline":
        raise InputError(f"output.frame = 'drawing': hopper.shape = {scene['hopper']['shape']!r} "
                         "has no drawing; use it with shape = 'outline'")
    src = scene.outline().source
    units = str(src.get("units") or scene["hopper"]["units"]).strip().lower()
    scale = UNITS[units]  # metres per drawing unit
    h = float(src["height_m"])
    apex = np.asarray(src.get("apex_m", (0.0, 0.0)), dtype=float)
    # elevation of the apex in the drawing's frame: from two sections or a sliced
    # surface it was computed; a single drawing lies at its own plane, h above the apex
    apex_z = float(src["apex_z_m"]) if "apex_z_m" in src else float(src.get("plane_z_m", 0.0)) - h
    origin = np.array([apex[0], apex[1], apex_z]) / scale
    return OutputFrame("drawing", origin, h / scale,
                       f"the drawing's frame in {units}: the section at {h:g} m above the apex "
                       f"(apex at {np.round(origin, 9).tolist()} {units})")
