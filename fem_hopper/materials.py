"""The two plasticity laws of the paper (eqs. 4-7), written once.

Both laws are coded as plain arithmetic (``+ - * /`` only, no ``sqrt``, no branches on
values) on a 3x3 tensor given as a nested sequence ``T[i][j]``.  Each entry may be a
float, a complex number (complex-step derivatives), a numpy array (the laws then act
pointwise, with broadcasting) or a UFL expression (the FE forms).  Every solver in the
package calls these functions, so there is exactly one definition of the physics.

Conventions (``docs/equations.md``): stress is compression-positive, the strain rate is
``V = -(grad v + grad v^T)/2`` and the flow rule reads ``V = lambda A(T)`` with

* von Mises:        ``A(T) = dev T``,        yield ``|dev T|^2 = 2 s^2 (tr T/3)^2``;
* Matsuoka-Nakai:   ``A(T) = -dev(T^-1)``,   yield ``tr T tr(T^-1) = k``.

For Matsuoka-Nakai ``k = 9 (1 + mu^2)`` is the paper's constant (the default).  The
usual calibration that puts the triaxial-compression corner of the yield surface on
the Mohr-Coulomb cone of friction angle ``delta`` is ``k = (9 - sin^2)/(1 - sin^2) =
9 + 8 tan^2 delta``; it is offered as ``calibration="triaxial"``.

The inverse-free (polynomial) form uses ``T^-1 = cof(T) / det T``: the yield condition
becomes ``tr T tr cof(T) = k det T`` and ``-dev(cof T)`` is a positive multiple of the
flow direction wherever ``det T > 0``.  Solvers that cannot afford a division use it;
the plasticity multiplier then changes by the factor ``det T``.

Under the similarity ansatz ``T = r T~``, ``v = r^-2 V~`` the multiplier scales as
``lambda = r^lambda_power L`` with ``lambda_power = -4`` (von Mises) and ``-2``
(Matsuoka-Nakai).
"""

import math

import numpy as np

from .errors import InputError
from .limits import check_delta

__all__ = [
    "as_nested",
    "trace",
    "dev",
    "det",
    "cofactor",
    "frobenius_squared",
    "Material",
    "VonMises",
    "MatsuokaNakai",
    "make_material",
]


# ---------------------------------------------------------------------------------
# Tensor arithmetic on nested 3x3 sequences (array-like entries)
# ---------------------------------------------------------------------------------
def as_nested(T):
    """Return ``T`` as a 3x3 list of lists of its entries.

    Accepts nested sequences, numpy arrays of shape ``(3, 3, ...)`` (entries are then
    arrays over the trailing axes) and UFL tensors of shape ``(3, 3)``.
    """
    shape = getattr(T, "ufl_shape", None)
    if shape is not None:
        if tuple(shape) != (3, 3):
            raise ValueError(f"expected a 3x3 UFL tensor, got shape {shape}")
        return [[T[i, j] for j in range(3)] for i in range(3)]
    return [[T[i][j] for j in range(3)] for i in range(3)]


def trace(T):
    """Trace ``T11 + T22 + T33``."""
    return T[0][0] + T[1][1] + T[2][2]


def dev(T):
    """Deviatoric part ``T - (tr T / 3) I`` as a nested list."""
    p = trace(T) / 3
    return [[T[i][j] - p if i == j else T[i][j] for j in range(3)] for i in range(3)]


def frobenius_squared(T):
    """``|T|^2 = sum_ij T_ij^2``."""
    return sum(T[i][j] * T[i][j] for i in range(3) for j in range(3))


def cofactor(T):
    """Cofactor matrix, ``cof(T) = det(T) T^-T``; symmetric for symmetric ``T``."""
    c = [[None] * 3 for _ in range(3)]
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            # The cyclic index choice makes the sign (-1)^(i+j) automatic.
            c[i][j] = T[i1][j1] * T[i2][j2] - T[i1][j2] * T[i2][j1]
    return c


def det(T, cof=None):
    """Determinant by expansion along the first row.

    Args:
        cof: ``cofactor(T)`` if the caller has it already (saves recomputing it).
    """
    c = cofactor(T) if cof is None else cof
    return T[0][0] * c[0][0] + T[0][1] * c[0][1] + T[0][2] * c[0][2]


def _scale(a, T):
    return [[a * T[i][j] for j in range(3)] for i in range(3)]


# ---------------------------------------------------------------------------------
# The laws
# ---------------------------------------------------------------------------------
class Material:
    """A rigid-plastic granular material with internal friction ``mu = tan(delta)``.

    Attributes:
        name: ``"vm"`` or ``"mn"``.
        mu: coefficient of internal friction.
        delta: angle of internal friction in radians.
        lambda_power: similarity exponent of the plastic multiplier.
        yield_degree: degree ``b`` of :meth:`yield_function`, ``f(c T) = c^b f(T)``.
        flow_polynomial_degree: degree ``a`` of :meth:`flow_direction_polynomial`.

    The two degrees let every solver make the yield and flow-rule residuals pure
    numbers (divide by ``P^b`` and ``P^a``); ``tests/test_materials.py`` measures them.
    """

    name = ""
    lambda_power = 0
    yield_degree = 0
    flow_polynomial_degree = 0

    def __init__(self, delta_deg=None, mu=None):
        if (delta_deg is None) == (mu is None):
            raise InputError("material: give exactly one of delta_deg or mu")
        if mu is None:
            delta_deg = float(delta_deg)
            if not (0.0 < delta_deg < 90.0) or not math.isfinite(delta_deg):
                raise InputError(f"material.delta_deg = {delta_deg}: must lie in (0, 90) degrees")
            mu = math.tan(math.radians(delta_deg))
        mu = float(mu)
        if not (mu > 0.0) or not math.isfinite(mu):
            raise InputError(f"material.mu = {mu}: internal friction must be positive")
        self.mu = mu
        self.delta = math.atan(mu)
        # Keep the angle as given: degrees(atan(tan(60 deg))) is 59.999..., and the
        # von Mises bound delta < 60 must reject 60 itself.
        self.delta_deg = float(delta_deg) if delta_deg is not None else math.degrees(self.delta)

    @property
    def s(self):
        """``sin(delta)``."""
        return math.sin(self.delta)

    @property
    def yield_parameter(self):
        """The one number of the yield function that depends on ``delta`` (``s^2``
        for von Mises, ``k`` for Matsuoka-Nakai)."""
        raise NotImplementedError

    def yield_function(self, T, parameter=None):
        """Polynomial yield function; zero on the yield surface.

        ``parameter`` replaces :attr:`yield_parameter` (a UFL constant in the FE forms,
        so that one compiled form serves every ``delta``).
        """
        raise NotImplementedError

    def flow_direction(self, T):
        """Flow direction ``A(T)`` of ``V = lambda A(T)`` as a nested list."""
        raise NotImplementedError

    def flow_direction_polynomial(self, T):
        """Inverse-free positive multiple of :meth:`flow_direction`."""
        return self.flow_direction(T)

    def polynomial_factor(self, T):
        """Factor ``c(T) > 0`` with ``flow_direction_polynomial = c * flow_direction``."""
        return 1.0

    def plastic_functions(self, T):
        """``(flow_direction_polynomial, yield_function, polynomial_factor)`` of ``T`` at once.

        The same values as the three methods; a law overrides it to share their common
        intermediate results (the solvers' inner loops evaluate all three together).
        """
        return self.flow_direction_polynomial(T), self.yield_function(T), self.polynomial_factor(T)

    # -- admissibility (numpy only) ---------------------------------------------
    def admissibility(self, T, L, tol=0.0):
        """Check physical admissibility of stresses and multiplier.

        Args:
            T: numpy array of shape ``(..., 3, 3)``.
            L: numpy array of the plastic multiplier over the same points.
            tol: eigenvalues and ``L`` must exceed ``tol`` times their scale.

        Returns:
            ``(ok, reason)``: reason is an empty string when ``ok``.
        """
        T = np.asarray(T, dtype=float)
        L = np.asarray(L, dtype=float)
        eig = np.linalg.eigvalsh(T.reshape(-1, 3, 3))
        scale = max(np.abs(eig).max(), 1e-300)
        if eig.min() <= tol * scale:
            return False, f"stress not positive definite (smallest eigenvalue {eig.min():.3g})"
        lscale = max(np.abs(L).max(), 1e-300)
        if L.size and L.min() <= tol * lscale:
            return False, f"plastic multiplier L not positive (min {L.min():.3g})"
        return True, ""

    def describe(self):
        return {"model": self.name, "delta_deg": self.delta_deg, "mu": self.mu}

    def __repr__(self):
        return f"{type(self).__name__}(delta_deg={self.delta_deg:.6g})"


class VonMises(Material):
    """von Mises: ``V = lambda dev T`` and ``|dev T|^2 = 2 s^2 (tr T/3)^2`` (eqs. 4-5).

    One nappe of the yield cone lies in the positive octant only for ``delta < 60``
    degrees, so larger angles are rejected.
    """

    name = "vm"
    lambda_power = -4
    yield_degree = 2
    flow_polynomial_degree = 1

    def __init__(self, delta_deg=None, mu=None):
        super().__init__(delta_deg=delta_deg, mu=mu)
        check_delta("vm", self.delta_deg)  # the yield cone leaves the positive octant at 60

    @property
    def yield_parameter(self):
        return self.s**2

    def yield_function(self, T, parameter=None):
        return self._yield(T, dev(T), parameter)

    def _yield(self, T, dev_T, parameter=None):
        s2 = self.yield_parameter if parameter is None else parameter
        p = trace(T) / 3
        return frobenius_squared(dev_T) - 2 * s2 * p * p

    def flow_direction(self, T):
        return dev(T)

    def plastic_functions(self, T):
        dev_T = dev(T)
        return dev_T, self._yield(T, dev_T), 1.0


class MatsuokaNakai(Material):
    """Matsuoka-Nakai: ``V = -lambda dev(T^-1)``, ``tr T tr T^-1 = k`` (eqs. 6-7).

    Args:
        delta_deg: angle of internal friction in degrees (or give ``mu``).
        mu: coefficient of internal friction ``tan(delta)``.
        calibration: ``"paper"`` for ``k = 9 (1 + mu^2)`` (default, the paper's law) or
            ``"triaxial"`` for ``k = 9 + 8 mu^2`` (matches Mohr-Coulomb in triaxial
            compression).
    """

    name = "mn"
    lambda_power = -2
    yield_degree = 3
    flow_polynomial_degree = 2

    def __init__(self, delta_deg=None, mu=None, calibration="paper"):
        super().__init__(delta_deg=delta_deg, mu=mu)
        if calibration == "paper":
            self.k = 9.0 * (1.0 + self.mu**2)
        elif calibration == "triaxial":
            self.k = 9.0 + 8.0 * self.mu**2
        else:
            raise InputError(
                f"material.calibration = {calibration!r}: expected 'paper' or 'triaxial'"
            )
        self.calibration = calibration

    @property
    def yield_parameter(self):
        return self.k

    def yield_function(self, T, parameter=None):
        """``tr T tr cof(T) - k det T`` (the inverse-free form of eq. 7)."""
        cof = cofactor(T)
        return self._yield(T, cof, det(T, cof), parameter)

    def _yield(self, T, cof, det_T, parameter=None):
        k = self.k if parameter is None else parameter
        return trace(T) * trace(cof) - k * det_T

    def yield_function_inverse(self, T):
        """``tr T tr(T^-1) - k`` (eq. 7 as printed)."""
        return trace(T) * trace(cofactor(T)) / det(T) - self.k

    def flow_direction(self, T):
        """``-dev(T^-1) = -dev(cof T) / det T``."""
        return _scale(-1 / det(T), dev(cofactor(T)))

    def flow_direction_polynomial(self, T):
        """``-dev(cof T)``: ``det T`` times the flow direction."""
        return _scale(-1, dev(cofactor(T)))

    def polynomial_factor(self, T):
        return det(T)

    def plastic_functions(self, T):
        cof = cofactor(T)
        det_T = det(T, cof)
        return _scale(-1, dev(cof)), self._yield(T, cof, det_T), det_T

    def describe(self):
        d = super().describe()
        d["calibration"] = self.calibration
        return d


def make_material(model, delta_deg=None, mu=None, calibration="paper"):
    """Build a material from its short name ``"vm"`` or ``"mn"``."""
    if model == "vm":
        if calibration not in (None, "paper"):
            raise InputError("material.calibration applies to Matsuoka-Nakai only")
        return VonMises(delta_deg=delta_deg, mu=mu)
    if model == "mn":
        return MatsuokaNakai(delta_deg=delta_deg, mu=mu, calibration=calibration or "paper")
    raise InputError(f"material.model = {model!r}: expected 'vm' or 'mn'")
