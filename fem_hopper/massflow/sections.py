"""The chart's section families ``theta_w -> shape``: cone, p-norm square, rectangle, CAD outline.

A chart curve varies the half-angle ``theta_w`` of one family of sections:

* ``cone``: the right circular cone (radial solver);
* ``square:P``: the paper's p-norm "square" (eq. 43) with exponent ``P`` (``theta_w``
  at mid-wall);
* ``rect:A`` (optionally ``rect:A:P``): a rectangular pyramid of aspect ratio ``A``,
  rounded as a superellipse of exponent ``P`` (default 20) *on the plane* ``x3 = 1``:
  ``(|X| / (A t))^P + (|Y| / t)^P = 1`` with ``t = tan theta_w``.  Its long walls are
  (nearly) the planes at ``theta_w`` from the axis, so as ``A`` grows it tends to the
  plane wedge of half-angle ``theta_w``;
* ``outline:PATH[:UNITS]``: the closed outline drawn in ``PATH`` (DXF, SVG, points,
  planar STEP: the readers of ``[hopper] shape = "outline"``; ``UNITS`` the drawing's,
  default ``mm``, only checked against units the file declares), the apex beneath the
  drawing origin,
  scaled about it so that its nearest wall point is at ``theta_w`` from the axis (as
  ``theta_w`` of the square is at mid-wall): a hopper of that section at every
  half-angle.  The drawing's size and units do not matter.  The spectral solver needs
  ``theta < C(phi)``, so the outline must be star-shaped about the apex's foot; there
  is no FE branch (:mod:`.branch`), so any other outline is refused.
"""

import math

import numpy as np

from ..errors import InputError
from ..geometry.shapes import Cone, PNorm, Shape, WallRadiusShape
from ..limits import P_MAX, P_MIN

__all__ = ["Rectangle", "SquareToRectangle", "ScaledOutline", "outline_section", "parse_section", "Section"]


class Rectangle(WallRadiusShape):
    """Superellipse rectangle on ``x3 = 1``: half-widths ``A tan theta_w`` (x1), ``tan theta_w`` (x2)."""

    name = "rectangle"
    mirror = True
    rotation_order = 2

    def __init__(self, theta_w_deg, aspect, p=20.0):
        self.theta_w_deg, self.aspect, self.p = float(theta_w_deg), float(aspect), float(p)
        self.theta_w = math.radians(self.theta_w_deg)
        self.t = math.tan(self.theta_w)

    def _s(self, phi):
        c, s = np.abs(np.cos(phi)) / self.aspect, np.abs(np.sin(phi))
        return c ** self.p + s ** self.p

    def rho(self, phi):
        return self.t * self._s(np.asarray(phi, dtype=float)) ** (-1.0 / self.p)

    def drho(self, phi):
        phi = np.asarray(phi, dtype=float)
        c, s, p, a = np.cos(phi), np.sin(phi), self.p, self.aspect
        dS = p * (np.abs(s) ** (p - 1) * np.sign(s) * c - np.abs(c / a) ** (p - 1) * np.sign(c) * s / a)
        return -self.t / p * self._s(phi) ** (-1.0 / p - 1.0) * dS

    #: The short walls' half-angle names the section (and fixes the spectral grid's map).
    nominal_half_angle = property(lambda self: self.theta_w)

    def describe(self):
        return {"shape": "rectangle", "theta_w_deg": self.theta_w_deg, "aspect": self.aspect, "p": self.p}


class SquareToRectangle(Shape):
    """``C = (1 - s) C_square + s C_rectangle``: the p-norm square (eq. 43) blended into
    :class:`Rectangle` of the same ``theta_w`` and exponent, with the rectangle's
    symmetry (rotation order 2, mirror) so that every shape of the path has the target's
    grid.  At ``s = 0`` the solver reaches it by the square's own path in ``p`` from the
    cone (:meth:`deformation_from_cone`), which works where the shape blend from the
    mean cone stalls (for 2:1 at 0.89; for 4:1 at theta_w = 30 deg it starts).
    """

    name = "rectangle"
    mirror = True
    rotation_order = 2

    def __init__(self, theta_w_deg, aspect, p, s):
        self.square, self.rect, self.s = PNorm(theta_w_deg, p), Rectangle(theta_w_deg, aspect, p), float(s)
        self.theta_w = self.rect.theta_w

    nominal_half_angle = property(lambda self: self.theta_w)

    def C(self, phi):
        return (1.0 - self.s) * self.square.C(phi) + self.s * self.rect.C(phi)

    def dC(self, phi):
        return (1.0 - self.s) * self.square.dC(phi) + self.s * self.rect.dC(phi)

    def deformation_from_cone(self):
        return self.square.deformation_from_cone() if self.s == 0.0 else Shape.deformation_from_cone(self)


class ScaledOutline(WallRadiusShape):
    """A drawn outline ``base`` (an :class:`~fem_hopper.geometry.outline_shape.OutlineShape`
    whose nearest wall point is at distance ``t0`` on ``x3 = 1``) scaled to the nearest
    distance ``tan theta_w``.

    One ray-intersection ``base`` serves every half-angle of a curve:
    ``rho = k rho_base`` with ``k = tan theta_w / t0``.
    """

    name = "outline"

    def __init__(self, base, t0, theta_w_deg):
        self.base, self.theta_w_deg = base, float(theta_w_deg)
        self.theta_w = math.radians(self.theta_w_deg)
        self.k = math.tan(self.theta_w) / t0
        self.rotation_order, self.mirror = base.rotation_order, base.mirror

    def rho(self, phi):
        return self.k * self.base.rho(phi)

    def drho(self, phi):
        return self.k * self.base.drho(phi)

    #: The nearest wall point's half-angle names the section (as mid-wall does the square's).
    nominal_half_angle = property(lambda self: self.theta_w)
    #: A drawn circle about the apex's foot is the cone of half-angle theta_w.
    cone_half_angle = property(lambda self: None if self.base.cone_half_angle is None else self.theta_w)

    def describe(self):
        return {"shape": "outline", "name": self.base.outline.name, "theta_w_deg": self.theta_w_deg}


def outline_section(path, units="mm"):
    """The :class:`Section` ``outline:PATH[:UNITS]`` (see the module docstring).

    Raises:
        InputError: no such or unreadable drawing, or an outline not star-shaped about
            the drawing origin.
    """
    import os

    from ..geometry.cad import read_drawing
    from ..geometry.outline import is_star_shaped
    from ..geometry.outline_shape import OutlineShape

    if not os.path.isfile(path):
        raise InputError(f"chart.shapes: outline:{path}: no such file")
    try:
        drawing, _ = read_drawing(path, units)  # the size does not matter: rescaled to each theta_w
    except InputError as exc:
        raise InputError(f"chart.shapes: outline:{path}: {exc}") from None
    dmin = drawing.distance_range()[0]
    if not dmin > 0:
        raise InputError(f"chart.shapes: outline:{path}: the wall passes through the apex's foot "
                         "(the drawing origin)")
    if not is_star_shaped(drawing):
        raise InputError(f"chart.shapes: outline:{path}: the chart needs an outline star-shaped about "
                         "the apex's foot (the drawing origin); solve this one with fem-hopper run "
                         "and solver.method = 'fe'")
    # The base is placed at a nearest half-angle of 20 deg, inside the solvers' range (any
    # placement would do: the family is its rescaling).
    t0 = math.tan(math.radians(20.0))
    try:
        base = OutlineShape(drawing.mapped(t0 / dmin, axis=(0.0, 0.0)))
    except InputError as exc:  # e.g. far corners beyond the half-angle range even at 20 deg
        raise InputError(f"chart.shapes: outline:{path}: {exc}") from None
    return Section(f"outline {os.path.basename(path)}", "outline", lambda d: ScaledOutline(base, t0, d),
                   {"file": path, "units": units, "rotation_order": base.rotation_order, "mirror": base.mirror})


class Section:
    """A family of sections: ``label``, ``kind`` and ``make(theta_w radians) -> shape``.

    ``homotopy`` (optional): ``theta_w -> [s -> shape, ...]``, paths of sections from one
    the spectral solver starts on (``s = 0``) to this family's (``s = 1``), tried in turn
    by :meth:`~.branch.SpectralBranch.start` instead of the solver's own homotopy.
    """

    def __init__(self, label, kind, make, params, homotopy=None):
        self.label, self.kind, self.make, self.params = label, kind, make, params
        if homotopy is not None:
            self.homotopy = homotopy

    def __call__(self, theta_w):
        return self.make(math.degrees(theta_w))


def parse_section(text):
    """``cone``, ``square:P`` (or ``pnorm:P``), ``rect:A[:P]``, ``outline:PATH`` -> :class:`Section`."""
    text = str(text).strip()
    if text.lower().startswith("outline:"):
        from ..geometry.placement import UNITS

        path, _, units = text[len("outline:"):].rpartition(":")
        if not path or units.lower() not in UNITS:  # no units given: all of it is the path
            path, units = text[len("outline:"):], "mm"
        return outline_section(path, units)
    parts = text.lower().split(":")
    try:
        nums = [float(x) for x in parts[1:]]
    except ValueError:
        raise InputError(f"chart.shapes: {text!r}: numbers expected after ':'") from None
    kind = parts[0]
    if kind == "cone" and not nums:
        return Section("cone", "cone", Cone, {})
    if kind in ("square", "pnorm") and len(nums) <= 1:
        p = nums[0] if nums else 20.0
        if not P_MIN <= p <= P_MAX:
            raise InputError(f"chart.shapes: {text!r}: the p-norm exponent must lie in "
                             f"[{P_MIN:g}, {P_MAX:g}]")
        return Section(f"square p={p:g}", "pnorm", lambda d: PNorm(d, p), {"p": p})
    if kind in ("rect", "rectangle") and 1 <= len(nums) <= 2:
        a, p = nums[0], (nums[1] if len(nums) > 1 else 20.0)
        if not (1.0 <= a <= 8.0 and P_MIN <= p <= P_MAX):
            raise InputError(f"chart.shapes: {text!r}: aspect ratio in [1, 8] and exponent in "
                             f"[{P_MIN:g}, {P_MAX:g}]")
        # The shape blend from the mean cone stalls for A >= 2 (at 0.89 for 2:1, 0.70
        # for 4:1): stretch the superellipse square of the family (A from 1), or else
        # blend the p-norm square into the rectangle.
        def stretch(theta_w):
            d = math.degrees(theta_w)
            return [lambda s: Rectangle(d, 1.0 + s * (a - 1.0), p), lambda s: SquareToRectangle(d, a, p, s)]
        return Section(f"rect {a:g}:1", "rectangle", lambda d: Rectangle(d, a, p), {"aspect": a, "p": p},
                       homotopy=stretch)
    raise InputError(f"chart.shapes: {text!r}: expected cone, square:P, rect:A[:P] or outline:PATH")
