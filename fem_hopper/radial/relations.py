"""The algebraic part of the radial problem, from the one definition of the physics.

In the cone the axisymmetric similarity stress is
``T~ = [[Trr, Trt, 0], [Trt, Ttt, 0], [0, 0, Tpp]]`` (spherical components, functions of
the polar angle only, ``docs/equations.md``, "Radial solutions in a cone").  Two of the
four components follow pointwise from the other two: the radial flow rule
(``A_tt = A_pp``: von Mises ``Tpp = Ttt``, Matsuoka-Nakai eq. 12) and the yield
condition (eq. 13).  This module holds those relations, taken from
:mod:`fem_hopper.materials`, with what follows from them alone: the passive state on
the axis, the bound they put on wall friction, the test of a physical profile and the
accepted inputs.  Solving them node by node is :mod:`~fem_hopper.radial.closure`.
Neither module knows the collocation or the shooting method.
"""

import math

import numpy as np
from scipy.optimize import brentq

from ..errors import InputError, NoSolutionError
from ..limits import MN_DELTA_MAX_DEG, check_delta
from .polynomial import cached_by_law, flow_direction_rr

__all__ = [
    "reduced_tensor",
    "reduced_relations",
    "passive_ratio",
    "wall_friction_bound",
    "solver_relations",
    "physical_reason",
    "check_inputs",
    "DELTA_MAX_DEG",
    "BRENTQ_RTOL",
]

#: Largest Matsuoka-Nakai friction angle (degrees) for which the radial solver is
#: verified; defined in :mod:`fem_hopper.limits` (von Mises: delta < 60 by the law).
DELTA_MAX_DEG = MN_DELTA_MAX_DEG

#: The smallest relative tolerance :func:`scipy.optimize.brentq` accepts.
BRENTQ_RTOL = 4 * np.finfo(float).eps


class _StructuralZero:
    """An exact zero for the entries of a tensor that vanish by symmetry.

    The laws of :mod:`fem_hopper.materials` are plain arithmetic on the entries; with
    this zero in the four vanishing entries of the reduced tensor every product with
    it is skipped instead of being an array operation on zeros (``0 x = 0``,
    ``x + 0 = x``, ``0 - x = -x``, ``0 / x = 0``), which makes the evaluation of the
    relations about half as many array operations.  ``__array_ufunc__ = None`` makes
    numpy hand the mixed operations to these methods.
    """

    __array_ufunc__ = None
    __slots__ = ()

    def __mul__(self, other):
        return self

    __rmul__ = __truediv__ = __mul__

    def __pow__(self, other):
        return self

    def __add__(self, other):
        return other

    __radd__ = __add__

    def __sub__(self, other):
        return -other

    def __rsub__(self, other):
        return other

    def __neg__(self):
        return self

    def __repr__(self):
        return "ZERO"


#: The structural zero of :class:`_StructuralZero`.
ZERO = _StructuralZero()


def _structured_tensor(Trr, Trt, Ttt, Tpp):
    """:func:`reduced_tensor` with :data:`ZERO` in the vanishing entries (internal use:
    the laws' results then hold ``ZERO`` in those entries too, not arrays)."""
    return [[Trr, Trt, ZERO], [Trt, Ttt, ZERO], [ZERO, ZERO, Tpp]]


def reduced_tensor(Trr, Trt, Ttt, Tpp):
    """Nested 3x3 axisymmetric stress ``[[Trr, Trt, 0], [Trt, Ttt, 0], [0, 0, Tpp]]``."""
    zero = 0 * Trr
    return [[Trr, Trt, zero], [Trt, Ttt, zero], [zero, zero, Tpp]]


def reduced_relations(material, Trr, Trt, Ttt, Tpp):
    """The two algebraic relations of the radial problem.

    Args:
        material: a :mod:`fem_hopper.materials` material.
        Trr, Trt, Ttt, Tpp: the four stress components; floats, complex numbers or
            numpy arrays.

    Returns:
        ``(flow, yld)``: ``flow = A_tt - A_pp`` of the inverse-free flow direction
        (zero when the strain rates ``V_tt`` and ``V_pp`` are equal, as radial flow
        requires) and the polynomial yield function.
    """
    A, yld, _ = material.plastic_functions(reduced_tensor(Trr, Trt, Ttt, Tpp))
    return A[1][1] - A[2][2], yld


def solver_relations(material, Trr, Trt, Ttt, Tpp):
    """:func:`reduced_relations` with the yield function divided by the polynomial factor.

    For Matsuoka-Nakai the polynomial yield function carries the factor ``det T``
    (``Tpp`` times eq. 13 on eq. 12); dividing it out removes the spurious root
    ``Tpp = 0`` that otherwise attracts Newton from crude guesses (and, in the steep
    layer of large friction angles, from good ones).
    """
    A, yld, factor = material.plastic_functions(_structured_tensor(Trr, Trt, Ttt, Tpp))
    if not (isinstance(factor, float) and factor == 1.0):  # von Mises: nothing to divide
        yld = yld / factor
    return A[1][1] - A[2][2], yld


def _axis_yield(material, K):
    return material.yield_function(reduced_tensor(1.0, 0.0, K, K))


def passive_ratio(material):
    """``Ttt / Trr`` of the passive state on the axis (``Trt = 0``, ``Tpp = Ttt``).

    The yield function restricted to ``diag(1, K, K)`` is negative at ``K = 1``
    (isotropic stress is inside the cone) and positive for large ``K``; the passive
    root is the one above 1, found by Brent's method.  Cached by the law and its one
    parameter (every radial solve's guess needs it: a Brent solve is 2 % of one).
    """
    return cached_by_law(_PASSIVE_RATIOS, material, _solve_passive_ratio, limit=1024)


#: :func:`passive_ratio` by ``(law, yield parameter)``.
_PASSIVE_RATIOS = {}


def _solve_passive_ratio(material):
    hi = 2.0
    while _axis_yield(material, hi) <= 0.0:
        hi *= 2.0
        if hi > 1e12:  # pragma: no cover - every admissible delta has a root below
            raise NoSolutionError(f"material.delta_deg = {material.delta_deg:g}: no passive state")
    return brentq(lambda K: _axis_yield(material, K), 1.0, hi, xtol=1e-300, rtol=BRENTQ_RTOL, maxiter=200)


def wall_friction_bound(material):
    """Largest ``-Trt / Ttt`` of a passive state on the yield surface (radial flow rule).

    On the passive side ``Ttt >= Trr`` the ratio grows up to the state ``Trr = Ttt``,
    where eq. (16) for ``Vr`` becomes singular: no radial solution has a wall friction
    at or above this bound (von Mises: ``sin delta``; Matsuoka-Nakai:
    ``sqrt((k - 9) / (k - 3))``).  Computed from the material functions (Brent's method).
    """
    def excess(t):
        # Trr = Ttt = 1, Trt = -t; the flow relation is affine in Tpp for both laws.
        f0 = reduced_relations(material, 1.0, -t, 1.0, 0.0)[0]
        f1 = reduced_relations(material, 1.0, -t, 1.0, 1.0)[0]
        Tpp = -f0 / (f1 - f0)
        return material.yield_function(reduced_tensor(1.0, -t, 1.0, Tpp))

    # The bound is the first sign change from t = 0: Matsuoka-Nakai's yield function
    # has a second, spurious zero at t = 1 (Tpp = 0 there, a singular state), so the
    # bracket is found on a scan of (0, 1) that closes in on 1 (a bracket [0, 1] let
    # Brent's method converge to 1, quoting that for every delta).
    scan = np.union1d(np.linspace(0.0, 1.0, 65)[1:-1], 1.0 - 0.5 ** np.arange(7, 41))
    lo = 0.0
    for hi in scan:
        if excess(hi) >= 0.0:
            break
        lo = hi
    else:  # pragma: no cover - both laws change sign below t = 1
        hi = 1.0
        while excess(hi) < 0.0:
            lo, hi = hi, 2.0 * hi
    return brentq(excess, lo, hi, xtol=1e-300, rtol=BRENTQ_RTOL, maxiter=200)




def physical_reason(material, mu_w, Trr, Trt, Ttt, Tpp):
    """Empty string if a sampled profile is on the physical passive branch, else why not.

    Physical (``docs/equations.md``): ``Ttt > Trr`` (passive), ``T`` positive definite,
    ``L > 0`` and, with wall friction, ``Trt < 0`` at the wall (the last sample).  With
    ``Vr < 0`` the multiplier of ``2 Vr = L A_rr`` is positive exactly where
    ``A_rr < 0``; the sign is read from ``A_rr``, since near the mass-flow limit ``Vr``
    underflows to zero beyond the point where ``Trr`` nears ``Ttt``: from the law's
    inverse-free flow direction (:func:`~.polynomial.flow_direction_rr`), a positive
    multiple of ``A_rr`` once ``T`` is positive definite (``det T > 0``).
    """
    if not np.all(Ttt > Trr):
        return "not the passive branch (T_tt <= T_rr somewhere)"
    if not (np.all(Trr > 0) and np.all(Tpp > 0) and np.all(Trr * Ttt - Trt**2 > 0)):
        return "stress not positive definite"
    X = np.array(np.broadcast_arrays(Trr, Trt, Ttt, Tpp), dtype=float).reshape(4, -1)
    if not np.all(flow_direction_rr(material, X) < 0):
        return "plastic multiplier L not positive"
    if mu_w > 0 and not np.asarray(Trt)[-1] < 0:
        return "wall shear T_rt(theta_w) not negative (friction opposes the wrong way)"
    return ""


def check_inputs(material, theta_w, mu_w):
    """Validated ``(theta_w, mu_w)`` as floats; the one place for the accepted ranges.

    Raises:
        InputError: ``theta_w`` outside ``(0, pi/2)``, negative ``mu_w``, not a material,
            or a Matsuoka-Nakai friction angle above :data:`DELTA_MAX_DEG`.
    """
    theta_w = float(theta_w)
    mu_w = float(mu_w)
    if not math.isfinite(theta_w) or not (0.0 < theta_w < 0.5 * math.pi):
        raise InputError(
            f"hopper.theta_w_deg = {math.degrees(theta_w) if math.isfinite(theta_w) else theta_w:.6g}: "
            "the cone half-angle must lie in (0, 90) degrees")
    if not math.isfinite(mu_w) or mu_w < 0.0:
        raise InputError(f"material.mu_w = {mu_w:g}: wall friction must be a non-negative number")
    if getattr(material, "name", None) not in ("vm", "mn"):
        raise InputError(f"material = {material!r}: expected a fem_hopper.materials material")
    check_delta(material.name, material.delta_deg)
    return theta_w, mu_w


#: Names that moved to :mod:`~fem_hopper.radial.closure`, still importable from here.
_MOVED = ("closure_step", "passive_closure", "track_closure")


def __getattr__(name):
    # lazy (PEP 562): closure imports this module, so it cannot be imported at the top
    if name in _MOVED:
        from . import closure
        return getattr(closure, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
