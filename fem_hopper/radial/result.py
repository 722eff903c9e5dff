"""The result of a radial solve: Chebyshev series in ``x = theta / theta_w``.

:class:`RadialSolution` evaluates the fields of a radial solution in spherical
components (:meth:`RadialSolution.at`), checks them against the equations between the
collocation nodes (:meth:`RadialSolution.residuals`), measures its difference to
another solution over the cross-section (:meth:`RadialSolution.errors_against`, the
accuracy estimate's norms) and answers the common
:class:`~fem_hopper.solution.Solution` interface on the plane ``x3 = 1``
(``docs/equations.md``, "Relations to the sphere").
"""

import functools
import math

import numpy as np
from numpy.polynomial import chebyshev as cheb

from ..errors import InputError
from ..solution import Solution
from .relations import reduced_relations, reduced_tensor

__all__ = ["RadialSolution", "FIELDS"]

#: The stress components, in the order of the collocation unknowns.
FIELDS = ("T_rr", "T_rt", "T_tt", "T_pp")
#: Largest Vandermonde matrix built at once by :meth:`RadialSolution.at` (entries).
_VANDERMONDE_ENTRIES = 1 << 16


def chebyshev_vandermonde(x, degree):
    """``V[i, k] = T_k(x_i)`` for ``k <= degree`` and ``|x_i| <= 1``, as ``cos(k arccos x)``.

    One matrix product then evaluates every field's series at all points (numpy's
    ``chebval`` runs a Python loop over the degree, per field and call).
    """
    x = np.clip(np.asarray(x, dtype=float), -1.0, 1.0)
    return np.cos(np.multiply.outer(np.arccos(x), np.arange(degree + 1)))


@functools.lru_cache(maxsize=64)
def gauss_vandermonde(q, degree):
    """Gauss-Legendre nodes and weights of order ``q`` mapped to ``x in [0, 1]`` and the
    :func:`chebyshev_vandermonde` there (fixed matrices of the accuracy estimate's norms)."""
    xg, wg = _gauss_legendre(q)
    x = 0.5 * (xg + 1.0)
    V = chebyshev_vandermonde(x, degree)
    for a in (x, V):
        a.flags.writeable = False
    return x, wg, V


#: Gauss-Legendre orders up to this from numpy (every grid up to 640 nodes), above from scipy.
_NUMPY_GAUSS_MAX = 1296


@functools.lru_cache(maxsize=8)
def _gauss_legendre(q):
    """Gauss-Legendre nodes and weights, cached: numpy's ``leggauss`` (an eigenvalue
    problem and a Newton polish) is needed for a handful of orders only and would
    otherwise be recomputed by every radial solve's estimate."""
    if q <= _NUMPY_GAUSS_MAX:
        xg, wg = np.polynomial.legendre.leggauss(q)
    else:
        # numpy's dense eigenvalue problem costs 2 s at q = 2288 (the doubled grid of
        # the finest refinement); scipy's nodes agree to 2e-16 there, in 0.16 s
        from scipy.special import roots_legendre

        xg, wg = roots_legendre(q)
    xg.flags.writeable = False
    wg.flags.writeable = False
    return xg, wg


class RadialSolution(Solution):
    """A radial solution, stored as Chebyshev series in ``x = theta / theta_w``.

    Attributes:
        method: ``"radial"``.
        material: the material solved for.
        theta_w: wall half-angle in radians.
        mu_w: wall friction coefficient.
        coefficients: field name (``T_rr``, ``T_rt``, ``T_tt``, ``T_pp``,
            ``log_speed`` = ``log |V_r|``) -> Chebyshev coefficients in ``x``.
        info: ``n``, ``newton_iterations``, ``solve_seconds``, ``chebyshev_tail``
            (largest trailing coefficient relative to the field's size), ``dofs``,
            ``accuracy`` (see :func:`~.collocation.estimate_accuracy`), ``resolved``
            and ``continuation`` (the path if one was needed).
    """

    method = "radial"

    def __init__(self, material, theta_w, mu_w, coefficients, info=None):
        super().__init__(material, info)
        self.theta_w = float(theta_w)
        self.mu_w = float(mu_w)
        self.coefficients = coefficients
        # All series have the same length: the rows of one matrix (FIELDS, then log_speed)
        # evaluate together by one product with a Chebyshev Vandermonde matrix.
        self.coefficient_matrix = np.array([coefficients[k] for k in FIELDS + ("log_speed",)])

    # -- fields in the spherical frame ---------------------------------------------
    def series(self, name, theta, deriv=0):
        """The series of one field (or its ``deriv``-th derivative in theta) at ``theta``, unchecked."""
        c = self.coefficients[name]
        if deriv:
            c = cheb.chebder(c, deriv) / self.theta_w**deriv
        theta = np.asarray(theta, dtype=float)
        return chebyshev_vandermonde(theta / self.theta_w, c.size - 1) @ c

    def series_matrix(self, V):
        """All five series at the points of the Vandermonde matrix ``V`` (rows: points).

        Returns:
            array ``(5, points)``: ``T_rr, T_rt, T_tt, T_pp, log_speed``.
        """
        return self.coefficient_matrix @ V.T

    def _check_theta(self, theta):
        theta = np.asarray(theta, dtype=float)
        slack = 1e-12 * self.theta_w
        if np.any(~np.isfinite(theta)) or np.any(theta < -slack) or np.any(theta > self.theta_w + slack):
            raise InputError(f"theta must lie in [0, theta_w = {self.theta_w:.6g}] radians")
        return theta

    def at(self, theta):
        """Fields at polar angles ``theta`` (radians, in ``[0, theta_w]``).

        Returns:
            dict of arrays shaped like ``theta``: ``T_rr, T_rt, T_tt, T_pp`` (spherical
            components at r = 1), ``P`` (mean stress), ``V_r`` (``V_r(0) = -1``) and
            ``L`` (similarity multiplier of ``2 V_r = L A_rr``).
        """
        return self.fields_and_direction(theta)[0]

    def fields_and_direction(self, theta):
        """:meth:`at` and the flow direction ``A(T)`` (nested 3x3) it computed ``L`` from.

        The mass-flow criterion needs ``A`` at the same points: returning it saves a
        second law evaluation per point of a chart walk.
        """
        theta = self._check_theta(theta)
        x = theta.ravel() / self.theta_w
        degree = self.coefficient_matrix.shape[1] - 1
        # Blocks of points keep the Vandermonde matrices small for large point sets.
        block = max(1, _VANDERMONDE_ENTRIES // (degree + 1))
        f = np.concatenate([self.series_matrix(chebyshev_vandermonde(x[i:i + block], degree))
                            for i in range(0, max(x.size, 1), block)], axis=1).reshape((5,) + theta.shape)
        out = dict(zip(FIELDS, f[:4]))
        out["P"] = (out["T_rr"] + out["T_tt"] + out["T_pp"]) / 3.0
        out["V_r"] = -np.exp(f[4])
        A = self.material.flow_direction(reduced_tensor(out["T_rr"], out["T_rt"], out["T_tt"], out["T_pp"]))
        out["L"] = 2.0 * out["V_r"] / A[0][0]
        return out, A

    def profile(self, points=101):
        """The JSON fields of ``fem-hopper radial`` on ``points`` equispaced angles."""
        points = int(points)
        if points < 2:
            raise InputError(f"radial.points = {points}: must be at least 2")
        theta = np.linspace(0.0, self.theta_w, points)
        f = self.at(theta)
        out = {"theta": theta.tolist()}
        for name in FIELDS + ("P", "V_r"):
            out[name] = f[name].tolist()
        out["V_z"] = (f["V_r"] * np.cos(theta)).tolist()
        return out

    def residuals(self, theta):
        """Residuals of eqs. (12)-(16) of the interpolated solution at ``0 < theta <= theta_w``.

        Returns:
            dict of arrays: ``flow``, ``yield`` (divided by ``P`` to the law's
            ``flow_polynomial_degree`` resp. ``yield_degree`` so that they are relative), ``momentum_r`` (14), ``momentum_theta`` (15) and
            ``velocity`` (16, divided by ``|V_r|``).
        """
        theta = self._check_theta(theta)
        if np.any(theta <= 0.0):
            raise InputError("residuals: theta must be positive (cot theta is singular at the pole)")
        f = self.at(theta)
        Trr, Trt, Ttt, Tpp, P = (f[k] for k in ("T_rr", "T_rt", "T_tt", "T_pp", "P"))
        cot = 1.0 / np.tan(theta)
        flow, yld = reduced_relations(self.material, Trr, Trt, Ttt, Tpp)
        dlog = self.series("log_speed", theta, 1)
        return {
            "flow": flow / P ** self.material.flow_polynomial_degree,
            "yield": yld / P ** self.material.yield_degree,
            "momentum_r": self.series("T_rt", theta, 1) + 3 * Trr + cot * Trt - Ttt - Tpp + np.cos(theta),
            "momentum_theta": self.series("T_tt", theta, 1) + 4 * Trt + cot * (Ttt - Tpp) - np.sin(theta),
            "velocity": dlog + 6 * Trt / (Trr - Ttt),
        }

    # -- accuracy -----------------------------------------------------------------------
    def errors_against(self, ref):
        """Relative errors against ``ref``: L2 of P and v over the section, wall normal stress.

        The section is the cross-section of the cone by the plane ``x3 = 1`` (the domain
        of the other solvers, ``docs/equations.md``, "The same problem on the plane"): the
        disc of radius ``tan(theta_w)`` with area element ``rho d rho d phi``,
        ``rho = tan(theta)``, i.e. the weight ``tan(theta) / cos(theta)^2`` in ``theta``,
        and the fields of that plane ``P_bar = r P``, ``|v_bar| = r^-2 |V_r|`` with
        ``r = 1 / cos(theta)``.  The wall normal stress is ``s_N = T N . N = r
        T_tt(theta_w)`` (``N = -e_theta``), the same all round the wall, so its relative
        error is that of ``T_tt(theta_w)``.

        Returns:
            ``(e_P, e_v, e_wall)``.
        """
        tw = self.theta_w
        q = 2 * max(self.info["n"], ref.info["n"]) + 16  # Gauss-Legendre: exact to degree 2q - 1
        x, wg, _ = gauss_vandermonde(q, 0)
        theta = tw * x
        cos = np.cos(theta)
        w = 0.5 * tw * wg * np.tan(theta) / cos**2
        r = 1.0 / cos

        def mean_stress_and_speed(sol):
            f = sol.series_matrix(gauss_vandermonde(q, sol.coefficient_matrix.shape[1] - 1)[2])
            return (f[0] + f[2] + f[3]) / 3.0, np.exp(f[4])

        (Pa, va), (Pb, vb) = mean_stress_and_speed(self), mean_stress_and_speed(ref)

        def rel_l2(da, norm):
            return math.sqrt(np.sum(w * da**2) / np.sum(w * norm**2))

        e_P = rel_l2(r * (Pa - Pb), r * Pb)
        e_v = rel_l2(r**-2 * (va - vb), r**-2 * vb)
        # T_k(1) = 1: the wall value is the sum of the coefficients.
        wa, wb = math.fsum(self.coefficients["T_tt"]), math.fsum(ref.coefficients["T_tt"])
        return e_P, e_v, abs(wa - wb) / abs(wb)

    # -- the Solution interface on the plane x3 = 1 -----------------------------------
    def min_L_over_mean_L(self, n=201):
        L = self.at(np.linspace(0.0, self.theta_w, n))["L"]
        return float(L.min() / L.mean())

    def flow_rate(self, n=48):
        """``Q = -integral v3 dA`` over the disc on x3 = 1: ``-2 pi int_0^theta_w V_r sin(theta)``.

        (On x3 = 1, ``v3 = V_r cos^3 theta`` and ``dA = tan(theta) sec^2(theta) dtheta
        dphi``.)  Gauss-Legendre with ``n`` points: exact to rounding for the series.
        """
        x, w = _gauss_legendre(int(n))
        theta = 0.5 * self.theta_w * (x + 1.0)
        V_r = self.at(theta)["V_r"]
        return float(-2 * math.pi * 0.5 * self.theta_w * np.sum(w * V_r * np.sin(theta)))

    def evaluate(self, X, Y, clamp=False):
        """Cartesian ``T_bar = r R T~ R^T``, ``v_bar = r^-2 V_r e_r`` and ``L`` on x3 = 1.

        Args:
            X, Y: points of the plane inside the cone.
            clamp: evaluate a point outside the cone at the wall point of its ray
                instead of refusing it (the interior of a curved finite element reaches
                its geometric approximation error outside the exact circle).
        """
        from ..frames import plane_to_sphere, tensor_to_cartesian, vector_to_cartesian

        X = np.asarray(X, dtype=float)
        Y = np.asarray(Y, dtype=float)
        X, Y = np.broadcast_arrays(X, Y)
        if clamp:
            s = np.minimum(1.0, math.tan(self.theta_w) / np.maximum(np.hypot(X, Y), 1e-300))
            X, Y = X * s, Y * s
        r, theta, phi = plane_to_sphere(X, Y)
        if np.any(theta > self.theta_w * (1 + 1e-12)):
            bad = np.argmax(theta)
            raise InputError(
                f"point (X, Y) = ({X.flat[bad]:.6g}, {Y.flat[bad]:.6g}) lies outside the cone "
                f"(plane radius {math.tan(self.theta_w):.6g})")
        f = self.at(np.minimum(theta, self.theta_w))
        T_sph = np.zeros(theta.shape + (3, 3))
        T_sph[..., 0, 0] = f["T_rr"]
        T_sph[..., 0, 1] = T_sph[..., 1, 0] = f["T_rt"]
        T_sph[..., 1, 1] = f["T_tt"]
        T_sph[..., 2, 2] = f["T_pp"]
        v_sph = np.zeros(theta.shape + (3,))
        v_sph[..., 0] = f["V_r"]
        return {
            "T": r[..., None, None] * tensor_to_cartesian(T_sph, theta, phi),
            "v": r[..., None] ** -2 * vector_to_cartesian(v_sph, theta, phi),
            "L": r ** self.material.lambda_power * f["L"],
        }


