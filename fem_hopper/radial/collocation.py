"""Radial similarity solutions in a vertical right cone (paper Section 3, eqs. 12-19).

In the cone ``theta < theta_w`` the axisymmetric similarity fields are
``T~ = [[Trr, Trt, 0], [Trt, Ttt, 0], [0, 0, Tpp]]`` (spherical components) and
``V~ = (Vr, 0, 0)``, functions of the polar angle only.  With ``rho g = 1``:

* flow rule ``A_tt = A_pp`` and the yield condition, both taken from
  :mod:`fem_hopper.materials` applied to the reduced tensor (one code path for both laws:
  von Mises gives ``Tpp = Ttt``, Matsuoka-Nakai eqs. 12-13);
* momentum (14) ``Trt' + 3 Trr + cot(theta) Trt - Ttt - Tpp = -cos(theta)`` and
  (15) ``Ttt' + 4 Trt + cot(theta) (Ttt - Tpp) = sin(theta)``;
* velocity (16) ``Vr' = -6 Trt / (Trr - Ttt) Vr``;
* ``Trt(0) = 0``, wall friction ``-Trt(theta_w) = mu_w Ttt(theta_w)``, ``Vr(0) = -1``;
* the passive branch ``Ttt > Trr``.

Main method (:func:`solve_radial`): the fields are extended to ``[-theta_w, theta_w]``
by parity (``Trt`` odd, the others even), which is what regularity at the pole means,
and represented by Chebyshev polynomials of ``x = theta / theta_w`` through ``2n``
Gauss-Lobatto points; the ``n`` points in ``(0, theta_w]`` are the unknowns.  The pole is
not a node, ``Trt(0) = 0`` holds by construction and the ``cot(theta)`` terms are
evaluated only at nodes ``theta > 0``.  The momentum equations are linear; the two
algebraic relations are linearised exactly by complex-step differentiation through the
material functions, so Newton converges quadratically.  After every update ``Trr, Tpp``
are re-solved pointwise on the passive branch (nonlinear elimination): at large friction
angles the other roots of the relations lie close and a plain Newton jumps to them.  The
guess tracks the passive state from the axis into the wall shear.  ``Vr`` follows by
integrating the odd Chebyshev series of ``(log |Vr|)'`` exactly.

Existence: beyond the mass-flow limit (large ``mu_w``) and, at small friction angles
(axis passive ratio ``K = Ttt/Trr`` below about 3/2), below a minimum wall friction
given by the gravity-free passive field, there is no radial solution; both raise
:class:`NoSolutionError` with the reason.

Independent check (:func:`shoot_radial`): an initial-value integration from a series
start next to the pole (``Trt ~ a theta``, ``2a = -1 - 3Trr + 2Ttt``) with the algebraic
relations solved pointwise, shooting on ``Trr(0)`` for the wall condition.
"""

import functools
import math
import time

import numpy as np
from numpy.polynomial import chebyshev as cheb

from ..errors import ConvergenceError, InputError, NoSolutionError, NotPhysicalError
from ..solution import Solution

__all__ = [
    "reduced_tensor",
    "reduced_relations",
    "passive_ratio",
    "RadialSolution",
    "solve_radial",
    "shoot_radial",
    "mass_flow_limit",
    "wall_friction_bound",
    "solve_scene",
    "DEFAULT_N",
]

#: Collocation nodes in (0, theta_w] used first when ``n`` is not given (for
#: ``theta_w <= 30 deg``; wider cones start proportionally finer); the solve refines
#: (grid predicted from the coefficient decay) while the Chebyshev tail shows the profile
#: is not resolved to ~1e-11, up to ``_MAX_N``.
DEFAULT_N = 20
_MAX_N = 320
_TAIL_TOL = 1e-11
_FIELDS = ("T_rr", "T_rt", "T_tt", "T_pp")


# ---------------------------------------------------------------------------------
# The reduced relations, from the one definition of the physics
# ---------------------------------------------------------------------------------
def reduced_tensor(Trr, Trt, Ttt, Tpp):
    """Nested 3x3 axisymmetric stress ``[[Trr, Trt, 0], [Trt, Ttt, 0], [0, 0, Tpp]]``."""
    zero = 0 * Trr
    return [[Trr, Trt, zero], [Trt, Ttt, zero], [zero, zero, Tpp]]


def reduced_relations(material, Trr, Trt, Ttt, Tpp):
    """The two algebraic relations of the radial problem.

    Returns:
        ``(flow, yld)``: ``flow = A_tt - A_pp`` of the inverse-free flow direction
        (zero when the strain rates ``V_tt`` and ``V_pp`` are equal, as radial flow
        requires) and the polynomial yield function.  Entries may be floats, complex
        numbers or numpy arrays.
    """
    T = reduced_tensor(Trr, Trt, Ttt, Tpp)
    A = material.flow_direction_polynomial(T)
    return A[1][1] - A[2][2], material.yield_function(T)


def passive_ratio(material):
    """``Ttt / Trr`` of the passive state on the axis (``Trt = 0``, ``Tpp = Ttt``).

    The yield function restricted to ``diag(1, K, K)`` is negative at ``K = 1``
    (isotropic stress is inside the cone) and positive for large ``K``; the passive
    root is the one above 1.
    """
    def f(K):
        return material.yield_function(reduced_tensor(1.0, 0.0, K, K))

    lo, hi = 1.0, 2.0
    while f(hi) <= 0.0:
        lo, hi = hi, 2.0 * hi
        if hi > 1e8:  # pragma: no cover - every admissible delta has a root below
            raise NoSolutionError(f"material.delta_deg = {material.delta_deg:g}: no passive state")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(mid) > 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 4e-16 * hi:
            break
    return 0.5 * (lo + hi)


def wall_friction_bound(material):
    """Largest ``-Trt / Ttt`` of a passive state on the yield surface (radial flow rule).

    On the passive side ``Ttt >= Trr`` the ratio grows up to the state ``Trr = Ttt``,
    where eq. (16) for ``Vr`` becomes singular: no radial solution has a wall friction
    at or above this bound (von Mises: ``sin delta``; Matsuoka-Nakai:
    ``sqrt((k - 9) / (k - 3))``).  Computed from the material functions by bisection.
    """
    def excess(t):
        # Trr = Ttt = 1, Trt = -t; the flow relation is affine in Tpp for both laws.
        f0 = reduced_relations(material, 1.0, -t, 1.0, 0.0)[0]
        f1 = reduced_relations(material, 1.0, -t, 1.0, 1.0)[0]
        Tpp = -f0 / (f1 - f0)
        return material.yield_function(reduced_tensor(1.0, -t, 1.0, Tpp))

    lo, hi = 0.0, 1.0
    while excess(hi) < 0.0:
        lo, hi = hi, 2.0 * hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if excess(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _solver_relations(material, Trr, Trt, Ttt, Tpp):
    """:func:`reduced_relations` with the yield function divided by the polynomial factor.

    For Matsuoka-Nakai the polynomial yield function carries the factor ``det T``
    (``Tpp`` times eq. 13 on eq. 12); dividing it out removes the spurious root
    ``Tpp = 0`` that otherwise attracts Newton from crude guesses.
    """
    flow, yld = reduced_relations(material, Trr, Trt, Ttt, Tpp)
    return flow, yld / material.polynomial_factor(reduced_tensor(Trr, Trt, Ttt, Tpp))


def _relations_and_gradients(material, U):
    """Relations and their pointwise derivatives in the four fields (complex step).

    Args:
        U: array ``(4, n)`` of ``Trr, Trt, Ttt, Tpp`` at the nodes.

    Returns:
        ``(F, G)``: ``F`` of shape ``(2, n)`` (flow, yield), ``G`` of shape ``(2, 4, n)``.
    """
    h = 1e-30
    n = U.shape[1]
    # The four perturbations side by side: one evaluation of the material functions.
    Uc = np.tile(U.astype(complex), (1, 4))
    for k in range(4):
        Uc[k, k * n:(k + 1) * n] += 1j * h
    Fc = np.array(_solver_relations(material, *Uc))
    F = Fc[:, :n].real
    G = np.stack([Fc[:, k * n:(k + 1) * n].imag / h for k in range(4)], axis=1)
    return F, G


# ---------------------------------------------------------------------------------
# Chebyshev collocation with parity on [-theta_w, theta_w]
# ---------------------------------------------------------------------------------
class _ParityGrid:
    """Chebyshev-Lobatto points ``x_j = cos(j pi / M)``, ``M = 2n - 1``, in x = theta/theta_w.

    The ``n`` points with ``x > 0`` (``j = 0`` is the wall) carry the unknowns; even and
    odd fields are extended to the mirrored points by parity.  All matrices act on
    half-grid values and are for the unit interval (divide derivatives by theta_w).
    """

    def __init__(self, n):
        if n < 3:
            raise InputError(f"radial n = {n}: need at least 3 collocation nodes")
        self.n = n
        M = 2 * n - 1
        j = np.arange(M + 1)
        x = np.cos(np.pi * j / M)
        c = np.where((j == 0) | (j == M), 2.0, 1.0) * (-1.0) ** j
        dX = x[:, None] - x[None, :]
        D = np.outer(c, 1.0 / c) / (dX + np.eye(M + 1))
        D -= np.diag(D.sum(axis=1))
        half = j[:n]
        P_even = np.zeros((M + 1, n))
        P_odd = np.zeros((M + 1, n))
        P_even[half, half] = 1.0
        P_odd[half, half] = 1.0
        P_even[M - half, half] = 1.0
        P_odd[M - half, half] = -1.0
        self.x = x[:n]
        self.D_even = (D @ P_even)[:n]
        self.D_odd = (D @ P_odd)[:n]
        # Values on the full grid -> Chebyshev coefficients (degree M).
        Vinv = np.linalg.inv(cheb.chebvander(x, M))
        self.C_even = Vinv @ P_even
        self.C_odd = Vinv @ P_odd
        # Exact integral from 0 of the odd interpolant, evaluated at the half grid.
        integ = cheb.chebint(np.eye(M + 1), lbnd=0.0, axis=0)
        self.I_odd = cheb.chebvander(self.x, M + 1) @ integ @ self.C_odd


@functools.lru_cache(maxsize=32)
def _grid(n):
    return _ParityGrid(n)


# ---------------------------------------------------------------------------------
# Result
# ---------------------------------------------------------------------------------
class RadialSolution(Solution):
    """A radial solution, stored as Chebyshev series in ``x = theta / theta_w``.

    Attributes:
        method: ``"radial"``.
        material: the material solved for.
        theta_w: wall half-angle in radians.
        mu_w: wall friction coefficient.
        info: ``n``, ``newton_iterations``, ``solve_seconds``, ``chebyshev_tail``
            (largest trailing coefficient relative to the field's size), ``dofs``,
            ``continuation`` (the ``mu_w`` path if one was needed).
    """

    method = "radial"

    def __init__(self, material, theta_w, mu_w, coefficients, info=None):
        super().__init__(material, info)
        self.theta_w = float(theta_w)
        self.mu_w = float(mu_w)
        self._coef = coefficients  # name -> Chebyshev coefficients in x

    # -- fields in the spherical frame ---------------------------------------------
    def _series(self, name, theta, deriv=0):
        c = self._coef[name]
        if deriv:
            c = cheb.chebder(c, deriv) / self.theta_w**deriv
        return cheb.chebval(np.asarray(theta, dtype=float) / self.theta_w, c)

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
        theta = self._check_theta(theta)
        out = {name: self._series(name, theta) for name in _FIELDS}
        out["P"] = (out["T_rr"] + out["T_tt"] + out["T_pp"]) / 3.0
        out["V_r"] = -np.exp(self._series("log_speed", theta))
        T = reduced_tensor(out["T_rr"], out["T_rt"], out["T_tt"], out["T_pp"])
        out["L"] = 2.0 * out["V_r"] / self.material.flow_direction(T)[0][0]
        return out

    def profile(self, points=101):
        """The JSON fields of ``fem-hopper radial`` on ``points`` equispaced angles."""
        points = int(points)
        if points < 2:
            raise InputError(f"radial.points = {points}: must be at least 2")
        theta = np.linspace(0.0, self.theta_w, points)
        f = self.at(theta)
        out = {"theta": theta.tolist()}
        for name in _FIELDS + ("P", "V_r"):
            out[name] = f[name].tolist()
        out["V_z"] = (f["V_r"] * np.cos(theta)).tolist()
        return out

    def residuals(self, theta):
        """Residuals of eqs. (12)-(16) of the interpolated solution at ``0 < theta <= theta_w``.

        Returns:
            dict of arrays: ``flow``, ``yield`` (divided by ``P**2`` resp. ``P**3`` so that
            they are relative), ``momentum_r`` (14), ``momentum_theta`` (15) and
            ``velocity`` (16, divided by ``|V_r|``).
        """
        theta = self._check_theta(theta)
        if np.any(theta <= 0.0):
            raise InputError("residuals: theta must be positive (cot theta is singular at the pole)")
        f = self.at(theta)
        Trr, Trt, Ttt, Tpp, P = (f[k] for k in ("T_rr", "T_rt", "T_tt", "T_pp", "P"))
        cot = 1.0 / np.tan(theta)
        flow, yld = reduced_relations(self.material, Trr, Trt, Ttt, Tpp)
        deg = 2 if self.material.name == "mn" else 1
        dlog = self._series("log_speed", theta, 1)
        return {
            "flow": flow / P**deg,
            "yield": yld / P ** (deg + 1),
            "momentum_r": self._series("T_rt", theta, 1) + 3 * Trr + cot * Trt - Ttt - Tpp + np.cos(theta),
            "momentum_theta": self._series("T_tt", theta, 1) + 4 * Trt + cot * (Ttt - Tpp) - np.sin(theta),
            "velocity": dlog + 6 * Trt / (Trr - Ttt),
        }

    # -- the Solution interface on the plane x3 = 1 -----------------------------------
    def evaluate(self, X, Y):
        """Cartesian ``T_bar = r R T~ R^T``, ``v_bar = r^-2 V_r e_r`` and ``L`` on x3 = 1."""
        from ..frames import plane_to_sphere, tensor_to_cartesian, vector_to_cartesian

        X = np.asarray(X, dtype=float)
        Y = np.asarray(Y, dtype=float)
        X, Y = np.broadcast_arrays(X, Y)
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


# ---------------------------------------------------------------------------------
# Collocation solve
# ---------------------------------------------------------------------------------
def _check_inputs(material, theta_w, mu_w):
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
    return theta_w, mu_w


class _System:
    """Residual and exact Jacobian of the collocated stress equations for one ``(n, mu_w)``."""

    def __init__(self, material, theta_w, mu_w, n):
        self.material = material
        self.theta_w = theta_w
        self.mu_w = mu_w
        self.g = g = _grid(n)
        self.n = n
        th = theta_w * g.x
        self.theta = th
        cot = 1.0 / np.tan(th)
        I = np.eye(n)
        Z = np.zeros((n, n))
        # Momentum (14) on all nodes; (15) on the interior nodes, the wall condition at j = 0.
        mom_r = np.hstack([3 * I, g.D_odd / theta_w + np.diag(cot), -I, -I])
        mom_t = np.hstack([Z, 4 * I, g.D_even / theta_w + np.diag(cot), -np.diag(cot)])
        mom_t[0] = 0.0
        mom_t[0, n + 0] = 1.0
        mom_t[0, 2 * n + 0] = mu_w
        self.linear = np.vstack([mom_r, mom_t])
        rhs_t = np.sin(th)
        rhs_t[0] = 0.0
        self.rhs = np.concatenate([-np.cos(th), rhs_t])

    def newton_step(self, u):
        """Residual ``R(u)`` and the Newton update ``du`` solving ``J du = -R``.

        The algebraic rows are pointwise, so their 2x2 blocks in ``(Trr, Tpp)`` are
        eliminated node by node (exactly: a Schur complement) and only a ``2n x 2n``
        system in ``(Trt, Ttt)`` is factorised.
        """
        n = self.n
        U = u.reshape(4, n)
        F, G = _relations_and_gradients(self.material, U)
        R_lin = self.linear @ u - self.rhs
        R = np.concatenate([F[0], F[1], R_lin])
        # Node-wise: A d(rr, pp) + B d(rt, tt) = -F  ->  d(rr, pp) = c + E d(rt, tt).
        a11, a12, a21, a22 = G[0, 0], G[0, 3], G[1, 0], G[1, 3]
        det_a = a11 * a22 - a12 * a21
        if np.any(det_a == 0.0) or not np.all(np.isfinite(det_a)):
            raise ConvergenceError("radial Newton: singular algebraic block")

        def solve_a(r1, r2):
            return (a22 * r1 - a12 * r2) / det_a, (a11 * r2 - a21 * r1) / det_a

        c = solve_a(-F[0], -F[1])
        e_rt = solve_a(-G[0, 1], -G[1, 1])
        e_tt = solve_a(-G[0, 2], -G[1, 2])
        L_rr, L_rt, L_tt, L_pp = (self.linear[:, k * n:(k + 1) * n] for k in range(4))
        S = np.hstack([L_rt + L_rr * e_rt[0] + L_pp * e_rt[1],
                       L_tt + L_rr * e_tt[0] + L_pp * e_tt[1]])
        try:
            d = np.linalg.solve(S, -R_lin - L_rr @ c[0] - L_pp @ c[1])
        except np.linalg.LinAlgError:
            raise ConvergenceError("radial Newton: singular Jacobian") from None
        d_rt, d_tt = d[:n], d[n:]
        d_rr = c[0] + e_rt[0] * d_rt + e_tt[0] * d_tt
        d_pp = c[1] + e_rt[1] * d_rt + e_tt[1] * d_tt
        return R, np.concatenate([d_rr, d_rt, d_tt, d_pp])


def _closure_step(material, Trr, Tpp, Trt_c, Ttt_c, h=1e-30):
    """Node-wise 2x2 Newton step ``(dTrr, dTpp)`` on the two algebraic relations.

    ``Trt_c, Ttt_c`` are the given fields duplicated (length ``2 m``): both complex-step
    directions are evaluated side by side in one call of the material functions.
    """
    m = Trr.size
    a = _solver_relations(material, np.concatenate([Trr + 1j * h, Trr + 0j]), Trt_c, Ttt_c,
                          np.concatenate([Tpp + 0j, Tpp + 1j * h]))
    f0, f1 = a[0][:m].real, a[1][:m].real
    j11, j12, j21, j22 = (a[0][:m].imag / h, a[0][m:].imag / h,
                          a[1][:m].imag / h, a[1][m:].imag / h)
    det_j = j11 * j22 - j12 * j21
    return (-f0 * j22 + f1 * j12) / det_j, (f0 * j21 - f1 * j11) / det_j


def _passive_closure(material, Trt, Ttt, Trr, Tpp, tol=1e-15, maxit=30):
    """``(Trr, Tpp)`` solving both relations node by node for given ``(Trt, Ttt)``.

    Vectorised 2x2 Newton from ``(Trr, Tpp)``, which must be near the wanted passive
    root (the relations have other roots; at large friction angles they lie close).

    Returns:
        ``(Trr, Tpp)``, or ``None`` if Newton fails or lands off the passive branch
        (``0 < Trr < Ttt``, ``Tpp > 0``).
    """
    Trr = np.array(Trr, dtype=float)
    Tpp = np.array(Tpp, dtype=float)
    Trt_c = np.broadcast_to(np.asarray(Trt, dtype=complex), Trr.shape)
    Ttt_c = np.broadcast_to(np.asarray(Ttt, dtype=complex), Trr.shape)
    prev = np.inf
    Trt_c, Ttt_c = np.concatenate([Trt_c, Trt_c]), np.concatenate([Ttt_c, Ttt_c])
    for _ in range(maxit):
        d0, d1 = _closure_step(material, Trr, Tpp, Trt_c, Ttt_c)
        Trr, Tpp = Trr + d0, Tpp + d1
        if not (np.all(np.isfinite(Trr)) and np.all(np.isfinite(Tpp))):
            return None
        size = np.max(np.abs(d0) + np.abs(d1))
        scale = np.max(np.abs(Trr) + np.abs(Tpp))
        # Converged, or at the rounding floor (updates no longer shrink).
        if size <= tol * scale or (size <= 1e-12 * scale and size > 0.25 * prev):
            break
        if size > prev and size > 1e-6 * scale:
            return None  # diverging: no root near the start (the caller shortens its step)
        prev = size
    else:
        return None
    if not (np.all(Trr > 0) and np.all(Tpp > 0) and np.all(Ttt > Trr)):
        return None
    return Trr, Tpp


def _closure_nodes(material, Trt, Ttt, Trr, Tpp, maxit=12):
    """Node-wise variant of :func:`_passive_closure`: ``(Trr, Tpp, ok)``.

    ``ok`` marks the nodes where Newton converged (to 1e-10) on the passive branch; the
    other nodes keep their starting values.
    """
    m = Trr.size
    Trt_c, Ttt_c = np.concatenate([Trt, Trt]) + 0j, np.concatenate([Ttt, Ttt]) + 0j
    rr, pp = Trr.copy(), Tpp.copy()
    size = np.full(m, np.inf)
    for _ in range(maxit):
        d0, d1 = _closure_step(material, rr, pp, Trt_c, Ttt_c)
        rr, pp = rr + d0, pp + d1
        size = np.abs(d0) + np.abs(d1)
        if np.all(size <= 1e-12 * (np.abs(rr) + np.abs(pp))):
            break
    ok = (np.isfinite(rr) & np.isfinite(pp) & (size <= 1e-10 * (np.abs(rr) + np.abs(pp)))
          & (rr > 0) & (pp > 0) & (Ttt > rr))
    return np.where(ok, rr, Trr), np.where(ok, pp, Tpp), ok


def _initial_guess(material, theta_w, mu_w, x):
    """Passive state of uniform ``Ttt`` with a linear shear ratio meeting the wall condition.

    ``Ttt = K Trr0`` (``K``: axis passive ratio) and ``Trt = -mu_w x Ttt``; ``Trr, Tpp``
    then solve the algebraic relations on the passive branch at every node.  They are
    tracked from the axis state ``Trt = 0`` by continuation in the shear, with steps
    adapted node by node: at large friction angles the passive state is very sensitive
    to the shear (``Tpp`` drops to a fraction of ``Ttt``) and the branch folds back in
    the shear ratio; a node stops at its fold, and a guess with ``Trr, Tpp`` off their
    branch would send Newton to the other root of the relations.  The level ``Trr0``
    comes from the axis relation ``2a + (3 - 2K) Trr = -1`` with
    ``a theta_w = -mu_w K Trr``.
    """
    K = passive_ratio(material)
    denom = 2 * K - 3 + 2 * mu_w * K / theta_w
    Trr0 = 1.0 / max(denom, 0.5)
    Ttt = K * Trr0 * np.ones_like(x)
    Trr, Tpp = Trr0 * np.ones_like(x), Ttt.copy()
    reached = np.zeros_like(x)
    step = np.full_like(x, 0.25)
    active = np.full(x.shape, mu_w > 0.0)
    for _ in range(200):  # each node: a few steps to the wall shear or to its fold
        if not np.any(active):
            break
        s = np.where(active, np.minimum(1.0, reached + step), reached)
        Trr, Tpp, ok = _closure_nodes(material, -s * mu_w * x * Ttt, Ttt, Trr, Tpp)
        ok &= active
        reached = np.where(ok, s, reached)
        step = np.where(ok, np.minimum(2 * step, 0.5), np.where(active, 0.5 * step, step))
        # Approaching a fold only by ever smaller steps gains nothing for the guess.
        active &= (reached < 1.0) & (step >= 1e-4)
    return np.concatenate([Trr, -reached * mu_w * x * Ttt, Ttt, Tpp])


def _project(material, u, n):
    """``u`` with ``Trr, Tpp`` re-solved from ``Trt, Ttt`` on the passive branch, or ``None``."""
    U = u.reshape(4, n)
    r = _passive_closure(material, U[1], U[2], U[0], U[3])
    if r is None:
        return None
    return np.concatenate([r[0], U[1], U[2], r[1]])


def _newton(system, u, tol, maxit=25):
    """Newton with nonlinear elimination of the algebraic relations.

    The update is the exact Newton step of the full system (Schur complement in
    :meth:`_System.newton_step`); after it ``Trr, Tpp`` are re-solved pointwise from the
    new ``Trt, Ttt`` on the passive branch (:func:`_project`), so every iterate satisfies
    the algebraic relations exactly and stays on the physical branch.  The line search
    then only measures the momentum and wall rows, which all have the units of stress
    and need no weighting (the yield row, of size ``k = 9 (1 + mu^2)``, would swamp
    them at large friction angles).  Near the root this is Newton on the reduced
    system ``(Trt, Ttt)``: quadratic convergence.

    Returns ``(u, iterations)`` or raises ConvergenceError.
    """
    material, n = system.material, system.n
    u = _project(material, u, n)
    if u is None:
        raise ConvergenceError("radial Newton: the initial guess has no passive closure")

    def merit(v):
        return np.linalg.norm(system.linear @ v - system.rhs)

    rnorm = merit(u)
    prev_step = np.inf
    for it in range(1, maxit + 1):
        _, du = system.newton_step(u)
        if not np.all(np.isfinite(du)):
            raise ConvergenceError("radial Newton: non-finite update")
        scale = np.abs(u).max()
        # Small updates are taken whole: near the root the residual sits at rounding level
        # and a decrease test would reject exact Newton steps.
        small = np.abs(du).max() <= 1e-8 * scale
        step = 1.0
        for _ in range(20):
            v = _project(material, u + step * du, n)
            if v is not None:
                rt = merit(v)
                if small or rt < (1 - 1e-4 * step) * rnorm:
                    break
            step *= 0.5
        else:
            raise ConvergenceError("radial Newton: line search failed")
        size = np.abs(v - u).max()
        u, rnorm = v, rt
        if step == 1.0 and (size <= tol * scale or
                            (size <= 1e-8 * scale and size**2 <= tol * scale * prev_step) or
                            (size <= 1e-10 * scale and size > 0.25 * prev_step)):
            # Second test: in the quadratic regime the next correction (about
            # size^2 / prev_step) is already below tol.  Third: the rounding floor.
            return u, it
        prev_step = size if step == 1.0 else np.inf
    raise ConvergenceError(f"radial Newton: no convergence in {maxit} iterations")


def _physical_reason(material, mu_w, Trr, Trt, Ttt, Tpp, L):
    """Empty string if the profile is on the physical passive branch, else why not."""
    if not np.all(Ttt > Trr):
        return "not the passive branch (T_tt <= T_rr somewhere)"
    if not (np.all(Trr > 0) and np.all(Tpp > 0) and np.all(Trr * Ttt - Trt**2 > 0)):
        return "stress not positive definite"
    if not np.all(L > 0):
        return "plastic multiplier L not positive"
    if mu_w > 0 and not Trt[-1] < 0:
        return "wall shear T_rt(theta_w) not negative (friction opposes the wrong way)"
    return ""


def _build_solution(material, theta_w, mu_w, system, u, info):
    g, n = system.g, system.n
    U = u.reshape(4, n)
    coef = {"T_rr": g.C_even @ U[0], "T_rt": g.C_odd @ U[1],
            "T_tt": g.C_even @ U[2], "T_pp": g.C_even @ U[3]}
    dlog = -6.0 * U[1] / (U[0] - U[2])
    coef["log_speed"] = g.C_even @ (theta_w * (g.I_odd @ dlog))
    # Trailing coefficients, relative to each stress field's size; absolute for log|Vr|,
    # whose error is the relative error of Vr.
    tail = max(np.abs(c[-3:]).max() / (1.0 if k == "log_speed" else max(np.abs(c).max(), 1e-300))
               for k, c in coef.items())
    info = dict(info, n=n, dofs=4 * n, chebyshev_tail=float(tail))
    return RadialSolution(material, theta_w, mu_w, coef, info)


def _check_physical(sol):
    theta = np.linspace(0.0, sol.theta_w, 2 * sol.info["n"] + 1)
    f = sol.at(theta)
    return _physical_reason(sol.material, sol.mu_w, f["T_rr"], f["T_rt"], f["T_tt"], f["T_pp"], f["L"])


def _solve_at(material, theta_w, mu_w, n, tol, u0=None, maxit=25):
    """One Newton solve, checked; returns ``(solution, u)``.

    Raises:
        ConvergenceError: Newton failed.
        NotPhysicalError: converged off the physical passive branch.
    """
    system = _System(material, theta_w, mu_w, n)
    if u0 is None:
        u0 = _initial_guess(material, theta_w, mu_w, system.g.x)
    with np.errstate(all="ignore"):  # trial states far from the root may be singular
        u, its = _newton(system, u0, tol, maxit)
        sol = _build_solution(material, theta_w, mu_w, system, u, {"newton_iterations": its})
        reason = _check_physical(sol)
    if reason:
        raise NotPhysicalError(f"radial: {reason}")
    return sol, u


def _continue(material, start, end, n, tol, u, min_step=1e-6):
    """Continuation along the segment ``start -> end`` of ``(theta_w, mu_w)``.

    The unknowns are nodal values in ``x = theta / theta_w``, so a solution for one
    parameter pair is directly a guess for the next.  Steps grow after each success and
    halve after each failure; the walk stops at ``end`` or when the step (a fraction of
    the segment) falls below ``min_step``: the branch of radial solutions ends there.

    Returns:
        ``(solution, u, s, iterations)``: the last solution reached, its unknowns, the
        fraction ``s`` of the segment covered (1 at ``end``) and the Newton total.
    """
    def at(frac):
        return tuple(a + frac * (b - a) for a, b in zip(start, end))

    sol, total, reached, step = None, 0, 0.0, 0.25
    while reached < 1.0:
        frac = min(1.0, reached + step)
        try:
            # From a neighbouring solution Newton needs a few steps; failing fast keeps
            # the step halving near the end of a branch cheap.
            # Intermediate points only guide the walk: 1e-9 is plenty there.
            sol_new, u_new = _solve_at(material, *at(frac), n, tol if frac == 1.0 else max(tol, 1e-9),
                                       u0=u, maxit=10)
        except (ConvergenceError, NotPhysicalError):
            step *= 0.5
            if step < min_step:
                break
            continue
        sol, u, reached = sol_new, u_new, frac
        total += sol.info["newton_iterations"]
        step = min(2.0 * step, 0.5)
    return sol, u, reached, total


#: Axis value of ``Trr`` at which gravity (of size 1) is negligible: the shooting
#: trajectory is then the gravity-free passive field to about this relative accuracy.
_GRAVITY_FREE_TRR = 1e12


def _gravity_free_wall_friction(material, theta_w):
    """Smallest wall friction with a radial solution, from the gravity-free passive field.

    The wall residual ``Trt(theta_w) + mu_w Ttt(theta_w)`` of the field integrated from
    the axis grows with the axis stress ``Trr(0)`` (gravity pulls ``Trt`` negative, by
    ``2a = -1 - (3 - 2K) Trr(0)``) and tends to its gravity-free value as
    ``Trr(0) -> infinity``.  Hence a radial solution needs ``mu_w > -Trt/Ttt`` of the
    gravity-free field at the wall.  This bound is positive when the axis passive
    ratio ``K = Ttt/Trr`` is below about 3/2, i.e. at small friction angles, where the
    passive state cannot carry the converging radial stress field without wall
    friction (at ``K < 3/2`` already the pole series has ``Trt' < 0`` for every axis
    stress).

    Returns:
        the bound (negative when any ``mu_w >= 0`` is fine), or ``None`` if even the
        gravity-free field leaves the passive states before reaching the wall.
    """
    K = passive_ratio(material)
    try:
        # A trajectory that leaves the passive states ends at a fold of the algebraic
        # relations, where the integrator's steps shrink without bound: the call cap
        # (20x what a regular field needs at this tolerance) catches that too.
        y = _shoot_once(material, theta_w, 0.0, _GRAVITY_FREE_TRR, K, np.array([theta_w]), 1e-7,
                        max_calls=1000)
    except _Breakdown:
        return None
    if y.status != 0:
        return None
    return float(-y.y[0, -1] / y.y[1, -1])


def _too_little_friction(material, theta_w, mu_w, minimum):
    where = (f"material.delta_deg = {material.delta_deg:.6g}: no radial solution for "
             f"{material.name} in the cone theta_w = {math.degrees(theta_w):.6g} deg")
    if minimum is None:
        exc = NoSolutionError(
            f"{where} with any wall friction: the friction angle is too small for a passive "
            f"radial stress field there (even without gravity the field from the axis leaves "
            f"the passive states T_tt > T_rr before the wall; passive ratio on the axis "
            f"K = {passive_ratio(material):.4g})")
    else:
        exc = NoSolutionError(
            f"{where} and material.mu_w = {mu_w:g}: the friction angle is too small for a "
            f"passive radial stress field unless the wall friction exceeds {minimum:.4g} "
            f"(the wall shear ratio of the gravity-free passive field, at which the stress "
            f"level grows without bound; passive ratio on the axis K = "
            f"{passive_ratio(material):.4g})")
    exc.mu_w_minimum = minimum
    return exc


def _no_solution_message(material, theta_w, mu_w, limit, n):
    # The continuation runs on a modest grid; where the profile is steep (friction
    # angles near 90 deg) its branch can end before the resolved one, so say so.
    return (f"material.mu_w = {mu_w:g}: no radial solution for theta_w = {math.degrees(theta_w):.6g} deg "
            f"and {material.name} delta = {material.delta_deg:.6g} deg (beyond the mass-flow limit, "
            f"which is about mu_w = {limit:.4g}, found by continuation on n = {n} nodes)")


#: Frictionless cone from which continuation in theta_w starts when a direct solve fails.
_SAFE_THETA_W = math.radians(20.0)


def _solve_path(material, theta_w, mu_w, n, tol, mu_resolution=1e-6, finer=()):
    """Newton from the guess, else continuation ``(20 deg, 0) -> (theta_w, 0) -> (theta_w, mu_w)``.

    Args:
        finer: grids on which the direct solve is retried before any continuation (a
            grid too coarse for a steep profile can make Newton fail, and its discrete
            branch can end before the true one).  The continuation runs on ``n``: on
            finer grids its many small steps cost too much.

    Returns:
        ``(solution, u, path)`` where ``path`` lists the legs that were needed.

    Raises:
        NoSolutionError: a leg stalls before its end (the message names the parameter).
    """
    for m in (n,) + tuple(finer):
        try:
            sol, u = _solve_at(material, theta_w, mu_w, m, tol)
            return sol, u, []
        except (ConvergenceError, NotPhysicalError):
            pass
    bound = wall_friction_bound(material)
    if mu_w >= bound:
        exc = NoSolutionError(
            f"material.mu_w = {mu_w:g}: no radial solution for {material.name} delta = "
            f"{material.delta_deg:.6g} deg in any cone (beyond the mass-flow limit: the wall "
            f"friction must stay below {bound:.6g}, where the wall state reaches T_rr = T_tt)")
        exc.mu_w_limit = bound
        raise exc
    minimum = _gravity_free_wall_friction(material, theta_w)
    # A gravity-free field that breaks down only proves a small friction angle the
    # culprit when K < 3/2 (shear of the wrong sign from the pole on, for every axis
    # stress); at large friction angles it may break down in the steep interior layer
    # while the field with gravity exists.
    if (minimum is not None and mu_w <= minimum) or (minimum is None and passive_ratio(material) < 1.5):
        raise _too_little_friction(material, theta_w, mu_w, minimum)
    total, path = 0, []
    for theta0 in (_SAFE_THETA_W, math.radians(5.0), math.radians(1.0)):
        theta0 = min(theta_w, theta0)
        try:
            sol, u = _solve_at(material, theta0, 0.0, n, tol)
            break
        except (ConvergenceError, NotPhysicalError):
            continue
    else:
        raise NoSolutionError(
            f"hopper.theta_w_deg = {math.degrees(theta_w):.6g}: no radial solution found for a "
            f"frictionless wall even at theta_w = {math.degrees(theta0):.3g} deg "
            f"({material.name}, delta = {material.delta_deg:.6g} deg)")
    total += sol.info["newton_iterations"]
    if theta0 < theta_w:
        sol, u, reached, its = _continue(material, (theta0, 0.0), (theta_w, 0.0), n, tol, u, 1e-4)
        total += its
        path.append({"parameter": "theta_w", "from": theta0, "to": theta_w})
        if reached < 1.0:
            last = theta0 + reached * (theta_w - theta0)
            raise NoSolutionError(
                f"hopper.theta_w_deg = {math.degrees(theta_w):.6g}: no radial solution even for a "
                f"frictionless wall ({material.name}, delta = {material.delta_deg:.6g} deg); "
                f"continuation in theta_w ends near {math.degrees(last):.4g} deg")
    if mu_w > 0.0:
        min_step = mu_resolution / mu_w
        sol, u, reached, its = _continue(material, (theta_w, 0.0), (theta_w, mu_w), n, tol, u, min_step)
        total += its
        path.append({"parameter": "mu_w", "from": 0.0, "to": mu_w})
        if reached < 1.0:
            exc = NoSolutionError(_no_solution_message(material, theta_w, mu_w, reached * mu_w, n))
            exc.mu_w_limit = reached * mu_w  # read by mass_flow_limit
            raise exc
    sol.info["newton_iterations"] = total
    return sol, u, path


def mass_flow_limit(material, theta_w, n=None, resolution=1e-6, mu_max=10.0):
    """Largest wall friction with a radial solution, by continuation in ``mu_w``.

    Args:
        material: the material.
        theta_w: wall half-angle in radians.
        n: collocation nodes used along the way (default: as :func:`solve_radial` starts).
        resolution: the limit is bracketed to about this width in ``mu_w``.
        mu_max: search no further (returned if radial solutions persist up to it).

    Returns:
        the last ``mu_w`` reached (a lower bound within ``resolution`` of the limit).

    Raises:
        NoSolutionError: not even the frictionless wall has a radial solution.
    """
    theta_w, _ = _check_inputs(material, theta_w, 0.0)
    n = _starting_n(theta_w) if n is None else int(n)
    # Walk up to the algebraic wall bound, so that the continuation (not the bound
    # itself) decides where the branch ends.
    mu_max = min(float(mu_max), wall_friction_bound(material) * (1 - 1e-12))
    try:
        _solve_path(material, theta_w, mu_max, n, 1e-12, mu_resolution=resolution)
    except NoSolutionError as exc:
        if getattr(exc, "mu_w_limit", None) is None:
            raise
        return exc.mu_w_limit
    return float(mu_max)


def _next_n(n, tail):
    """Finer grid predicted from the Chebyshev tail.

    Coefficients of a profile analytic near ``[-theta_w, theta_w]`` decay geometrically,
    ``tail ~ rho^(2n)``, so ``tail^(n'/n)`` reaches the target at the predicted ``n'``
    (with 15 % margin); at least 1.3x, at most 3x the old grid, capped at the maximum.
    """
    if 0.0 < tail < 1.0:
        want = 1.15 * n * math.log(_TAIL_TOL) / math.log(tail)
    else:
        want = 3.0 * n
    return int(min(_MAX_N, max(math.ceil(1.3 * n), min(math.ceil(want), 3 * n))))


def _starting_n(theta_w):
    # The profiles steepen with the cone's width (a near-stagnant layer forms at the
    # wall of wide cones), so the first grid grows with theta_w.
    return max(DEFAULT_N, int(math.ceil(DEFAULT_N * (theta_w / math.radians(30.0)) ** 1.5)))


def solve_radial(material, theta_w, mu_w, n=None, tol=1e-13):
    """Radial solution in the cone of half-angle ``theta_w`` (radians) with wall friction ``mu_w``.

    Args:
        material: a :mod:`fem_hopper.materials` material.
        theta_w: wall half-angle in radians, in ``(0, pi/2)``.
        mu_w: wall friction coefficient, ``>= 0``.
        n: collocation nodes in ``(0, theta_w]`` (polynomial degree ``2n - 1`` on
            ``[-theta_w, theta_w]``); default: :data:`DEFAULT_N` scaled with
            ``theta_w``, refined (the finer grid predicted from the coefficient decay)
            up to 320 until the Chebyshev tail is below ~1e-11.
        tol: Newton stopping tolerance on the relative update.

    Returns:
        :class:`RadialSolution` on the verified passive branch.

    Raises:
        InputError: impossible ``theta_w``, ``mu_w`` or ``n``.
        NoSolutionError: no radial solution (beyond the mass-flow limit).
        ConvergenceError: so close to the limit (or at so large a friction angle) that
            the largest grid (``n = 320``) does not resolve the profile to 1e-8.

    The accuracy is reported, not assumed: ``info["chebyshev_tail"]`` estimates the
    relative truncation error and ``info["resolved"]`` is true when it is below
    ~1e-11; a profile with a tail between 1e-11 and 1e-8 is returned with
    ``resolved = False``.
    """
    theta_w, mu_w = _check_inputs(material, theta_w, mu_w)
    if n is not None and (isinstance(n, bool) or int(n) != n or n < 3):
        raise InputError(f"radial n = {n}: need an integer of at least 3")
    t0 = time.perf_counter()
    adaptive = n is None
    n = _starting_n(theta_w) if adaptive else int(n)
    # The limit quoted in a NoSolutionError needs only a few digits (mass_flow_limit
    # brackets it finely).
    finer = (min(_MAX_N, 3 * n),) if adaptive else ()
    sol, u, path = _solve_path(material, theta_w, mu_w, n, tol, mu_resolution=1e-4, finer=finer)
    n = sol.info["n"]
    its = sol.info["newton_iterations"]
    while adaptive and sol.info["chebyshev_tail"] > _TAIL_TOL and n < _MAX_N:
        # Not resolved: the interpolated profile is the guess on a finer grid.
        n = _next_n(n, sol.info["chebyshev_tail"])
        f = sol.at(theta_w * _grid(n).x)
        sol, u = _solve_at(material, theta_w, mu_w, n, tol, u0=np.concatenate([f[k] for k in _FIELDS]))
        its += sol.info["newton_iterations"]
    if adaptive and sol.info["chebyshev_tail"] > 1e-8:
        raise ConvergenceError(
            f"radial: profile not resolved with n = {n} nodes (Chebyshev tail "
            f"{sol.info['chebyshev_tail']:.1e}) for material.mu_w = {mu_w:g}, theta_w = "
            f"{math.degrees(theta_w):.6g} deg: too close to the mass-flow limit")
    sol.info["newton_iterations"] = its
    sol.info["resolved"] = bool(sol.info["chebyshev_tail"] <= _TAIL_TOL)
    if path:
        sol.info["continuation"] = path
    sol.info["solve_seconds"] = time.perf_counter() - t0
    return sol


# ---------------------------------------------------------------------------------
# Independent check: shooting from the pole
# ---------------------------------------------------------------------------------
def _algebraic_closure(material, Trt, Ttt, guess):
    """``(Trr, Tpp)`` solving both relations for given ``(Trt, Ttt)``, by 2x2 Newton from ``guess``."""
    h = 1e-30
    Trr, Tpp = guess
    for _ in range(30):
        # The real parts of the complex-step evaluations are the relations themselves.
        a = reduced_relations(material, Trr + 1j * h, Trt, Ttt, Tpp)
        b = reduced_relations(material, Trr, Trt, Ttt, Tpp + 1j * h)
        j11, j12, j21, j22 = a[0].imag / h, b[0].imag / h, a[1].imag / h, b[1].imag / h
        det_j = j11 * j22 - j12 * j21
        if det_j == 0.0 or not math.isfinite(det_j):
            raise _Breakdown
        d = ((-a[0].real * j22 + a[1].real * j12) / det_j, (a[0].real * j21 - a[1].real * j11) / det_j)
        Trr, Tpp = Trr + d[0], Tpp + d[1]
        if abs(d[0]) + abs(d[1]) <= 1e-15 * (abs(Trr) + abs(Tpp)):
            break
    return Trr, Tpp


class _Breakdown(Exception):
    """The shooting trajectory left the physical passive states."""


def _shoot_once(material, theta_w, mu_w, Trr0, K, theta_eval, rtol, max_calls=1500):
    """Integrate from the pole for the axis value ``Trr0``; returns the IVP solution."""
    from scipy.integrate import solve_ivp

    theta0 = 1e-7 * theta_w  # series start: the neglected terms are O(theta0^2)
    Ttt0 = K * Trr0
    a = 0.5 * (-1.0 - 3.0 * Trr0 + 2.0 * Ttt0)
    last = [Trr0, Ttt0]
    calls = [0]

    def rhs(theta, y):
        Trt, Ttt, _ = y
        calls[0] += 1
        Trr, Tpp = _algebraic_closure(material, Trt, Ttt, last)
        if not (calls[0] < max_calls and 0 < Trr < Ttt and Tpp > 0 and math.isfinite(Trt)):
            raise _Breakdown
        last[0], last[1] = Trr, Tpp
        cot = 1.0 / math.tan(theta)
        return [-math.cos(theta) - 3 * Trr - cot * Trt + Ttt + Tpp,
                math.sin(theta) - 4 * Trt - cot * (Ttt - Tpp),
                -6 * Trt / (Trr - Ttt)]

    t_eval = np.clip(theta_eval, theta0, theta_w)
    return solve_ivp(rhs, (theta0, theta_w), [a * theta0, Ttt0, 0.0], method="DOP853",
                     rtol=rtol, atol=rtol * 1e-2, t_eval=t_eval)


def shoot_radial(material, theta_w, mu_w, theta, rtol=1e-12):
    """Radial solution by shooting (independent of the collocation).

    ``Trt`` and ``Ttt`` are integrated with :func:`scipy.integrate.solve_ivp` (DOP853)
    from ``theta0 = 1e-7 theta_w`` with the pole series ``Trt = a theta``,
    ``2a = -1 - 3 Trr(0) + 2 Ttt(0)``, ``Ttt(0) = K Trr(0)`` (``K``: passive ratio);
    ``Trr`` and ``Tpp`` solve the algebraic relations at every step; the secant method
    adjusts ``Trr(0)`` until ``-Trt(theta_w) = mu_w Ttt(theta_w)``.

    Args:
        material, theta_w, mu_w: as for :func:`solve_radial`.
        theta: angles (radians, in ``[0, theta_w]``) at which to report.
        rtol: relative tolerance of the integrator.

    Returns:
        dict with the keys of :meth:`RadialSolution.at`.

    Raises:
        ConvergenceError: the secant iteration did not meet the wall condition.
        NotPhysicalError: the result is not a physical passive state.
    """
    theta_w, mu_w = _check_inputs(material, theta_w, mu_w)
    theta = np.asarray(theta, dtype=float)
    if np.any(theta < 0) or np.any(theta > theta_w * (1 + 1e-12)):
        raise InputError(f"theta must lie in [0, theta_w = {theta_w:.6g}] radians")
    K = passive_ratio(material)

    # The closure (Trr, Tpp) is tracked from sample to sample along the branch, so the
    # requested angles are joined by a dense set: from a distant neighbour the 2x2
    # Newton can land on the other root (at large friction angles the roots are close).
    flat = theta.ravel()
    samples, where = np.unique(np.concatenate([flat, np.linspace(0.0, theta_w, 129)]),
                               return_inverse=True)
    theta_eval = samples[samples >= 1e-7 * theta_w]  # strictly increasing, past the series start
    last = {}

    def wall(Trr0, tol):
        try:
            y = _shoot_once(material, theta_w, mu_w, Trr0, K, theta_eval, tol)
        except _Breakdown:
            return math.nan
        if y.status != 0:
            return math.nan
        last[Trr0] = y
        return (y.y[0, -1] + mu_w * y.y[1, -1]) / (K * Trr0)

    def secant(c0, c1, tol, xtol):
        w0, w1 = wall(c0, tol), wall(c1, tol)
        for _ in range(60):
            if not math.isfinite(w1):
                # The integration broke down (no physical state on the way): step back.
                c1 = 0.5 * (c0 + c1)
                w1 = wall(c1, tol)
                continue
            if w1 == w0 or abs(w1) < 1e-15:
                break
            c_new = c1 - w1 * (c1 - c0) / (w1 - w0)
            c_new = min(max(c_new, 0.5 * c1), 2.0 * c1)  # keep the axis stress positive
            c0, w0, c1 = c1, w1, c_new
            w1 = wall(c1, tol)
            if abs(c1 - c0) <= xtol * abs(c1) and math.isfinite(w1):
                break
        return c1, w1

    # A coarse secant search first: the early iterates need no 1e-12 integrations.
    c = 1.0 / max(2 * K - 3 + 2 * mu_w * K / theta_w, 0.5)
    c, w1 = secant(c, 1.1 * c, max(rtol, 1e-8), 1e-6)
    c1, w1 = secant(c, c * (1 + 1e-6), rtol, 1e-14)
    if not (math.isfinite(w1) and abs(w1) < 1e-10):
        raise ConvergenceError(f"shoot_radial: wall condition not met (residual {w1:.3g})")
    Trr0 = c1
    y = last[Trr0]  # the integration of the accepted iterate, sampled at theta_eval
    cols = np.empty((3, samples.size))
    near = samples < 1e-7 * theta_w
    cols[:, ~near] = y.y
    # Below the series start the fields are the series values.
    a = 0.5 * (-1.0 - 3.0 * Trr0 + 2.0 * K * Trr0)
    cols[0, near] = a * samples[near]
    cols[1, near] = K * Trr0
    cols[2, near] = 0.0
    Trr = np.empty(samples.size)
    Tpp = np.empty(samples.size)
    guess = (Trr0, K * Trr0)
    for i in range(samples.size):  # ascending theta, each closure started from its neighbour
        guess = Trr[i], Tpp[i] = _algebraic_closure(material, cols[0, i], cols[1, i], guess)
    pick = where[:flat.size]  # back to the requested angles
    cols, Trr, Tpp = cols[:, pick], Trr[pick], Tpp[pick]
    out = {"T_rr": Trr, "T_rt": cols[0], "T_tt": cols[1], "T_pp": Tpp}
    out["P"] = (Trr + cols[1] + Tpp) / 3.0
    out["V_r"] = -np.exp(cols[2])
    T = reduced_tensor(Trr, cols[0], cols[1], Tpp)
    out["L"] = 2.0 * out["V_r"] / material.flow_direction(T)[0][0]
    reason = _physical_reason(material, mu_w, Trr, cols[0], cols[1], Tpp, out["L"])
    if reason and not (mu_w > 0 and reason.startswith("wall shear") and flat.max() < theta_w):
        raise NotPhysicalError(f"shoot_radial: {reason}")
    return {k: v.reshape(theta.shape) for k, v in out.items()}


# ---------------------------------------------------------------------------------
# Scene entry point
# ---------------------------------------------------------------------------------
def solve_scene(scene):
    """Radial solution for a scene: a vertical cone only.

    Raises:
        InputError: the scene's hopper is not a cone, or is tilted.
    """
    shape = scene.shape()
    if getattr(shape, "name", None) != "cone":
        raise InputError(f"hopper.shape = {scene['hopper']['shape']!r}: the radial method needs a cone")
    if scene.tilt_deg != 0.0:
        raise InputError(f"hopper.tilt_deg = {scene.tilt_deg:g}: the radial method needs a vertical cone")
    return solve_radial(scene.material(), shape.theta_w, scene.mu_w)
