"""Hopper cross-sections described by their wall, independent of any solver.

A pyramidal hopper is ``{0 <= theta < C(phi)}`` (paper eq. 2).  On the plane
``x3 = 1`` the same wall is the closed curve ``rho(phi) = tan C(phi)`` in polar
coordinates about the axis point ``(0, 0)``.  Star-shaped shapes expose both; the
spectral solver uses ``C``, ``dC``, the FE mesher uses the planar curve.

Symmetry is described by ``rotation_order`` (the shape is invariant under rotations by
``2 pi / rotation_order`` about the axis) and ``mirror`` (invariant under
``phi -> -phi``, i.e. the mirror plane x2 = 0).  Solvers use it to shrink the domain.

Every shape follows the cross-section protocol of :mod:`fem_hopper.geometry.section`,
as planar outlines do: solvers ask a section for what they need and never for its type.
"""

import math

import numpy as np

from ..errors import InputError
from ..limits import P_MAX, P_MIN, THETA_W_MAX_DEG, check_theta_w

__all__ = ["Shape", "WallRadiusShape", "Cone", "PNorm", "Nozzle", "PolarShape", "make_shape"]


def _check_half_angle(theta_w_deg, key="hopper.theta_w_deg"):
    return check_theta_w(theta_w_deg, key)


class Shape:
    """A star-shaped cross-section ``theta < C(phi)``.

    Subclasses implement :meth:`C` and :meth:`dC` (derivative in ``phi``); both accept
    numpy arrays of ``phi`` in radians.
    """

    name = "shape"
    rotation_order = 1
    mirror = False
    #: how sharply the wall turns (0 smooth); the spectral grid clusters nodes for it
    corner_sharpness = 0.0

    def C(self, phi):
        raise NotImplementedError

    def dC(self, phi):
        raise NotImplementedError

    def rho(self, phi):
        """Planar radius of the wall on ``x3 = 1``."""
        return np.tan(self.C(phi))

    def drho(self, phi):
        return self.dC(phi) / np.cos(self.C(phi)) ** 2

    @property
    def mean_half_angle(self):
        """Half-angle of the cone with the same mean ``C`` (initial guesses)."""
        phi = np.linspace(-np.pi, np.pi, 512, endpoint=False)
        return float(np.mean(self.C(phi)))

    @property
    def max_half_angle(self):
        phi = np.linspace(-np.pi, np.pi, 4096, endpoint=False)
        return float(np.max(self.C(phi)))

    @property
    def nominal_half_angle(self):
        """The half-angle that names the shape (``theta_w``); the mean without one."""
        return self.mean_half_angle

    def describe(self):
        return {"shape": self.name}

    # ---- the cross-section protocol (geometry/section.py) ----------------------------
    @property
    def cone_half_angle(self):
        """Half-angle (radians) when the section is a circle about the axis, else None."""
        return None

    def planar_outline(self):
        """The wall as a :class:`~fem_hopper.geometry.outline.PlanarOutline` (cached)."""
        if "_planar_outline" not in self.__dict__:
            from .outline import outline_from_shape
            self._planar_outline = outline_from_shape(self)
        return self._planar_outline

    def polar_shape(self):
        return self

    def is_star_shaped(self):
        return True

    def exact_pieces(self):
        """The wall as exact lines and arcs when it has such a form, else None (spline)."""
        return None

    def azimuth_breaks(self):
        """Azimuths where ``C`` is not analytic (curvature jumps), or None."""
        return None

    def deformation_from_cone(self):
        """How continuation deforms the cone of mean half-angle into this wall.

        Returns:
            ``(parameter, final value, value(s), walls(s))`` with ``walls(s) = (C, dC)``
            at the continuation fraction ``s`` in ``[0, 1]``, or None for a cone.  The
            default blends ``C`` linearly from the mean half-angle.
        """
        theta_m = self.mean_half_angle

        def walls(s):
            return (lambda phi: theta_m + s * (self.C(phi) - theta_m),
                    lambda phi: s * self.dC(phi))
        return ("shape_blend", 1.0, lambda s: s, walls)


class WallRadiusShape(Shape):
    """A section given by its wall's distance ``rho(phi)`` from the axis on the plane
    ``x3 = 1`` (subclasses implement :meth:`rho` and :meth:`drho`): ``C = atan rho``."""

    def C(self, phi):
        return np.arctan(self.rho(phi))

    def dC(self, phi):
        r = self.rho(phi)
        return self.drho(phi) / (1.0 + r * r)


class Cone(Shape):
    """Right circular cone ``C(phi) = theta_w``."""

    name = "cone"
    rotation_order = 0  # every rotation: axisymmetric
    mirror = True

    def __init__(self, theta_w_deg):
        self.theta_w_deg = _check_half_angle(theta_w_deg)
        self.theta_w = math.radians(self.theta_w_deg)

    def C(self, phi):
        return np.full_like(np.asarray(phi, dtype=float), self.theta_w)

    def dC(self, phi):
        return np.zeros_like(np.asarray(phi, dtype=float))

    def describe(self):
        return {"shape": "cone", "theta_w_deg": self.theta_w_deg}

    nominal_half_angle = property(lambda self: self.theta_w)
    cone_half_angle = property(lambda self: self.theta_w)

    def exact_pieces(self):
        from .pieces import full_circle
        return [full_circle((0.0, 0.0), math.tan(self.theta_w))]

    def deformation_from_cone(self):
        return None


class PNorm(Shape):
    """The paper's "square" family (eq. 43): ``C = theta_w / (|cos|^p + |sin|^p)^(1/p)``.

    ``p = 2`` is the cone; ``p -> infinity`` approaches a square of polar half-angle
    ``theta_w`` at mid-wall.  Note that ``C`` is a polar angle, so on ``x3 = 1`` the
    outline is ``rho = tan C``, not a p-norm ball of the plane.
    """

    name = "pnorm"
    mirror = True

    def __init__(self, theta_w_deg, p):
        self.theta_w_deg = _check_half_angle(theta_w_deg)
        self.theta_w = math.radians(self.theta_w_deg)
        p = float(p)
        if not math.isfinite(p) or not (P_MIN <= p <= P_MAX):
            raise InputError(f"hopper.p = {p}: the p-norm family is supported for "
                             f"{P_MIN:g} <= p <= {P_MAX:g}")
        self.p = p
        self.rotation_order = 0 if p == 2.0 else 4
        if self.max_half_angle >= math.radians(THETA_W_MAX_DEG):
            raise InputError(
                f"hopper: corner half-angle {math.degrees(self.max_half_angle):.3g} deg "
                f"is not below {THETA_W_MAX_DEG:g} degrees"
            )

    def _s(self, phi):
        c, s = np.abs(np.cos(phi)), np.abs(np.sin(phi))
        return c**self.p + s**self.p

    def C(self, phi):
        phi = np.asarray(phi, dtype=float)
        return self.theta_w * self._s(phi) ** (-1.0 / self.p)

    def dC(self, phi):
        phi = np.asarray(phi, dtype=float)
        c, s = np.cos(phi), np.sin(phi)
        p = self.p
        # d/dphi (|c|^p + |s|^p) = p (|s|^(p-1) sgn(s) c - |c|^(p-1) sgn(c) s)
        dS = p * (np.abs(s) ** (p - 1) * np.sign(s) * c - np.abs(c) ** (p - 1) * np.sign(c) * s)
        return -self.theta_w / p * self._s(phi) ** (-1.0 / p - 1.0) * dS

    def describe(self):
        return {"shape": "pnorm", "theta_w_deg": self.theta_w_deg, "p": self.p}

    nominal_half_angle = property(lambda self: self.theta_w)
    cone_half_angle = property(lambda self: self.theta_w if self.p == 2.0 else None)

    @property
    def corner_sharpness(self):
        """0 up to p = 4 (the corners are round), then growing linearly to 1 at p = 20."""
        return max(0.0, (self.p - 4.0) / 16.0)

    def exact_pieces(self):
        return Cone.exact_pieces(self) if self.p == 2.0 else None

    def deformation_from_cone(self):
        """Continuation in ``p`` from 2 (the cone): the paper's path to the square."""
        if self.p == 2.0:
            return None
        p, theta_w_deg = self.p, self.theta_w_deg

        def walls(s):
            shape = PNorm(theta_w_deg, 2.0 + s * (p - 2.0))
            return shape.C, shape.dC
        return ("p", p, lambda s: 2.0 + s * (p - 2.0), walls)


class Nozzle(WallRadiusShape):
    """Reconstruction of the paper's oblong "nozzle" (Fig. 2 right; only drawn there).

    The paper states p = 2 and theta_w = 30 deg and draws an oblong, nozzle-like section
    with two flat walls.  We take, on the plane x3 = 1, the convex hull of two circles
    ("p = 2" pieces): a large one of radius ``tan(theta_w)`` centred on the axis, and a
    small one of radius ``ratio * tan(theta_w)`` centred at ``X = offset * tan(theta_w)``
    on the e1 axis.  The two common tangents are the flat walls (planes through the
    apex, hence straight on this plane).  Defaults ``ratio = 0.5``, ``offset = 1.0``.
    This is our reconstruction, not the paper's definition; results for this shape
    are comparable with Fig. 5 in character, not digit by digit.
    """

    name = "nozzle"
    mirror = True

    def __init__(self, theta_w_deg, ratio=0.5, offset=1.0):
        self.theta_w_deg = _check_half_angle(theta_w_deg)
        self.theta_w = math.radians(self.theta_w_deg)
        self.ratio = float(ratio)
        self.offset = float(offset)
        if not (0.0 < self.ratio < 1.0):
            raise InputError(f"hopper.ratio = {ratio}: must lie in (0, 1)")
        if not (0.0 < self.offset) or self.offset + self.ratio <= 1.0:
            raise InputError(
                f"hopper.offset = {offset}: the small circle must reach beyond the large one"
            )
        R1 = math.tan(self.theta_w)
        self.R1, self.R2, self.d = R1, self.ratio * R1, self.offset * R1
        # Common external tangent: unit normal n = (sin a, cos a), a = flat_wall_angle, with
        # n . c1 - R1 = n . c2 - R2  (same signed distance offset) -> sin a = (R1-R2)/d.
        self.flat_wall_angle = math.asin((self.R1 - self.R2) / self.d)
        # tangent points on the upper wall (mirror for the lower)
        self.phi_1 = math.pi / 2 - self.flat_wall_angle  # on the large circle (polar angle of normal)
        t2 = np.array([self.d, 0.0]) + self.R2 * np.array([math.sin(self.flat_wall_angle), math.cos(self.flat_wall_angle)])
        self.phi_2 = math.atan2(t2[1], t2[0])  # tangent point on the small circle
        if self.max_half_angle >= math.radians(THETA_W_MAX_DEG):
            raise InputError(f"hopper: nozzle reaches a wall half-angle of {THETA_W_MAX_DEG:g} "
                             "degrees or more")

    def rho(self, phi):
        phi = np.asarray(phi, dtype=float)
        ap = np.abs(np.angle(np.exp(1j * phi)))  # mirror symmetric in phi
        out = np.empty_like(ap)
        big = ap >= self.phi_1
        small = ap <= self.phi_2
        flat = ~(big | small)
        out[big] = self.R1
        # ray-circle intersection for the small circle centred at (d, 0)
        c = np.cos(ap[small])
        out[small] = self.d * c + np.sqrt(self.R2**2 - self.d**2 * (1 - c**2))
        # line n . x = R1 with n = (sin a, cos a): rho (sin a cos phi + cos a sin phi) = R1
        out[flat] = self.R1 / np.sin(ap[flat] + self.flat_wall_angle)
        return out

    def drho(self, phi):
        phi = np.asarray(phi, dtype=float)
        wrapped = np.angle(np.exp(1j * phi))
        sgn = np.where(wrapped >= 0, 1.0, -1.0)
        ap = np.abs(wrapped)
        out = np.zeros_like(ap)
        small = ap <= self.phi_2
        flat = (ap > self.phi_2) & (ap < self.phi_1)
        c, s = np.cos(ap[small]), np.sin(ap[small])
        root = np.sqrt(self.R2**2 - self.d**2 * s**2)
        out[small] = -self.d * s - self.d**2 * s * c / root
        a = ap[flat] + self.flat_wall_angle
        out[flat] = -self.R1 * np.cos(a) / np.sin(a) ** 2
        return sgn * out

    def describe(self):
        return {"shape": "nozzle", "theta_w_deg": self.theta_w_deg, "ratio": self.ratio,
                "offset": self.offset}

    nominal_half_angle = property(lambda self: self.theta_w)

    def azimuth_breaks(self):
        """The tangent points ``+-phi_1`` (large circle / flat wall) and ``+-phi_2``
        (flat wall / small circle)."""
        return [-self.phi_1, -self.phi_2, self.phi_2, self.phi_1]

    def exact_pieces(self):
        """Two arcs and the two tangent lines."""
        from .pieces import Arc, Line

        a, R1, R2, d = self.flat_wall_angle, self.R1, self.R2, self.d
        n_up, n_lo = np.array([math.sin(a), math.cos(a)]), np.array([math.sin(a), -math.cos(a)])
        c2 = np.array([d, 0.0])
        beta = math.pi / 2 - a  # polar angle of the upper wall's normal
        return [Arc(c2, R2, -beta, beta), Line(c2 + R2 * n_up, R1 * n_up),
                Arc((0.0, 0.0), R1, beta, 2 * math.pi - beta), Line(R1 * n_lo, c2 + R2 * n_lo)]


class PolarShape(Shape):
    """Any star-shaped section from a function ``C(phi)`` or a periodic sample of it.

    Args:
        C: callable ``C(phi)`` in radians, or an array of ``C`` at equispaced
            ``phi_k = -pi + 2 pi k / n`` (interpolated by a trigonometric polynomial).
        dC: optional derivative; computed spectrally from samples otherwise.
    """

    name = "polar"

    def __init__(self, C, dC=None, n_sample=1024):
        if callable(C):
            phi = np.linspace(-np.pi, np.pi, n_sample, endpoint=False)
            samples = np.asarray(C(phi), dtype=float)
            self._C, self._dC = C, dC
        else:
            samples = np.asarray(C, dtype=float)
            self._C = self._dC = None
        if samples.ndim != 1 or samples.size < 8:
            raise InputError("hopper: C(phi) sample needs at least 8 values")
        if not np.all(np.isfinite(samples)) or samples.min() <= 0 or samples.max() >= math.radians(THETA_W_MAX_DEG):
            raise InputError(f"hopper: C(phi) must lie in (0, {THETA_W_MAX_DEG:g}) degrees everywhere")
        self._coef = np.fft.rfft(samples) / samples.size
        self._n = samples.size

    def _eval(self, phi, deriv):
        phi = np.asarray(phi, dtype=float)
        k = np.arange(self._coef.size)
        c = self._coef.copy()
        if self._n % 2 == 0:
            c[-1] *= 0.5
        wave = np.exp(1j * np.multiply.outer(phi + np.pi, k))
        fac = (1j * k) ** deriv
        return np.real(2 * (wave * (fac * c)).sum(axis=-1) - (fac[0] * c[0]))

    def C(self, phi):
        return self._C(phi) if self._C is not None else self._eval(phi, 0)

    def dC(self, phi):
        if self._dC is not None:
            return self._dC(phi)
        return self._eval(phi, 1)


def make_shape(hopper):
    """Build a shape from the ``[hopper]`` table of a scene (a dict)."""
    kind = hopper.get("shape", "cone")
    if kind == "cone":
        return Cone(hopper["theta_w_deg"])
    if kind == "pnorm":
        return PNorm(hopper["theta_w_deg"], hopper.get("p", 20))
    if kind == "nozzle":
        return Nozzle(hopper["theta_w_deg"], hopper.get("ratio", 0.5), hopper.get("offset", 1.0))
    raise InputError(f"hopper.shape = {kind!r}: expected 'cone', 'pnorm' or 'nozzle'")
