"""A posteriori error estimate of a spectral solution: the same scene on a richer grid.

Estimator.  The solution ``u`` on the grid ``(N, M)`` is interpolated onto the richer
grid ``(N+, M+)`` of :func:`~.solver.richer_grid` (3 more Chebyshev modes, at least 6
more Fourier pairs) and the discrete problem is solved there by Newton from it (a few
steps: the start is already close).  The estimates are

* ``e_P = |P - P+|_L2 / |P+|_L2`` (``P = tr T / 3``, ``docs/equations.md``) over the
  cross-section on the plane ``x3 = 1`` (:func:`cross_section_quadrature`), ``e_v``
  likewise for the velocity (each solution normalised by its own ``v3(0, 0) = -1``, as
  results are reported);
* ``e_w = |max s_N - max s_N+| / max s_N+``, the peak wall normal stress of each
  solution located between wall samples (:func:`fem_hopper.post.peak_wall_normal_stress`).

Why this estimator and not the tail of the expansion alone.  The tail of each field's
Chebyshev (in ``Theta``) and Fourier (in ``Phi``) coefficients measures that field's
interpolation error, not the discretisation error of the coupled system: on the
p = 20 square the velocity error is driven by the stress error (near the corners and,
through the normalisation ``v3(0, 0) = -1``, at the pole, where the fields are
extrapolated), while the velocity's own spectrum has long decayed below it, and a
geometric model of the tail missed the velocity error by factors of 3 to 7.  The
difference to a richer solution sees every such coupling.  It is honest because with
``e`` and ``e+`` the true errors, ``|u - u+|`` lies between ``e - e+`` and ``e + e+``: the
effectivity is within ``1 -/+ r`` of one, ``r = e+/e``, and for the geometric
convergence of these expansions ``r`` is a fixed factor below one per added mode.
Smaller steps were measured to be worse: with 2 more Chebyshev modes (same parity of
``N``) the velocity effectivity fell to 0.3 on the von Mises square, with 4 more
Fourier pairs the peak wall stress's to 0.3 on the Matsuoka-Nakai square at
``M = 17``, where the corner is not yet in the asymptotic regime (the error at
``M = 23`` is larger than at ``M = 17``).  The effectivity on the square is measured in
``tests/test_spectral_accuracy.py`` and ``bench/bench_spectral.py``.  The cost is one
solve on a grid 1.3-1.7 times larger (from an excellent start).

The tail is still what chooses the grid (:func:`direction_tails`): the decay rate of
each direction and the share of the error each carries predict the ``N, M`` that meet
a target.
"""

import math

import numpy as np

from .. import post
from . import collocation as col
from .equations import wall_normal, wall_traction

__all__ = ["ESTIMATOR", "cross_section_quadrature", "field_samples", "sample_differences",
           "relative_differences", "all_differences", "accuracy_record",
           "mode_contributions", "direction_tails"]

ESTIMATOR = "difference to the solution on a richer grid (spectral.solver.richer_grid)"


def cross_section_quadrature(shape, n_s=32, n_phi=256):
    """Points ``(X, Y)`` of the plane ``x3 = 1`` and area weights over the cross-section.

    Gauss-Legendre in ``s = theta / C(phi)``, trapezoidal (spectral) in ``phi``;
    ``dA = rho drho dphi`` with ``rho = tan(s C(phi))``.  Also returns ``theta, phi``.
    """
    xg, wg = np.polynomial.legendre.leggauss(int(n_s))
    s, ws = 0.5 * (xg + 1.0), 0.5 * wg
    phi = np.linspace(-np.pi, np.pi, int(n_phi), endpoint=False)
    C = shape.C(phi)
    theta = np.outer(s, C)
    rho = np.tan(theta)
    w = ws[:, None] * rho * C[None, :] / np.cos(theta) ** 2 * (2.0 * np.pi / n_phi)
    PHI = np.broadcast_to(phi, theta.shape)
    return rho * np.cos(PHI), rho * np.sin(PHI), w, theta, PHI


def field_samples(sol, shape, wall_points=512, quadrature=None):
    """What the relative differences need of one solution: ``P`` and ``v`` at the points of
    ``quadrature`` (default :func:`cross_section_quadrature` of ``shape``), the peak wall
    normal stress and the flow rate.  Reducing a solution to these lets a study compare
    solutions it no longer holds."""
    X, Y = (cross_section_quadrature(shape) if quadrature is None else quadrature)[:2]
    f = sol.evaluate(X, Y)
    peak = post.peak_wall_normal_stress(sol, shape, n=wall_points)["value"]
    return {"P": post.mean_stress(f["T"]), "v": f["v"], "wall_max": peak,
            "flow_rate": float(sol.flow_rate())}


def sample_differences(a, b, w):
    """Relative differences per quantity of the :func:`field_samples` ``a`` against ``b``:
    L2 (weights ``w``) for ``P`` and ``v``, of the peak for ``wall_max`` and of ``Q`` for
    ``flow_rate``."""
    dP = a["P"] - b["P"]
    dv = a["v"] - b["v"]
    return {
        "P": math.sqrt(np.sum(w * dP ** 2) / np.sum(w * b["P"] ** 2)),
        "v": math.sqrt(np.sum(w[..., None] * dv ** 2) / np.sum(w[..., None] * b["v"] ** 2)),
        "wall_max": abs(a["wall_max"] - b["wall_max"]) / abs(b["wall_max"]),
        "flow_rate": abs(a["flow_rate"] - b["flow_rate"]) / abs(b["flow_rate"]),
    }


def relative_differences(sol, ref, wall_points=512, shape=None):
    """``(e_P, e_v, e_w)`` of ``sol`` against ``ref`` (any two solutions of one scene).

    Relative L2 differences of ``P`` and ``v`` over the cross-section and the relative
    difference of the peak wall normal stress (see the module docstring); used by the
    estimate (``ref`` = the richer solution) and by the tests (``ref`` = a converged or
    the exact radial one).  ``shape`` defaults to ``sol.shape``.
    """
    d = all_differences(sol, ref, wall_points, shape)
    return d["P"], d["v"], d["wall_max"]


def all_differences(sol, ref, wall_points=512, shape=None):
    """:func:`sample_differences` of two solutions (``P, v, wall_max, flow_rate``)."""
    shape = sol.shape if shape is None else shape
    quadrature = cross_section_quadrature(shape)
    a, b = (field_samples(s, shape, wall_points, quadrature) for s in (sol, ref))
    return sample_differences(a, b, quadrature[2])


def accuracy_record(sol, richer, target, wall_points=512):
    """The ``info["accuracy"]`` record of ``sol`` from its ``richer`` companion.

    ``resolved`` is ``max(e_P, e_v, e_w) <= target``; ``flow_rate`` (the relative
    difference of ``Q``) is reported, not targeted.
    """
    d = all_differences(sol, richer, wall_points)
    record = {**d, "method": ESTIMATOR, "target": target,
              "richer_grid": [richer.info["n_theta"], richer.info["n_phi"]]}
    record["resolved"] = bool(max(d["P"], d["v"], d["wall_max"]) <= target)
    return record


# -- the tail of the expansion (choice of the grid) -------------------------------------------
def _tau_reduced(d, phi):
    P = d.reduction.period
    tau = d.phi_map.tau(np.asarray(phi, dtype=float))
    return (tau + 0.5 * P) % P - 0.5 * P


def _wall_stress(shape, phi, T):
    """``s_N`` on the plane ``x3 = 1`` at wall azimuths ``phi`` from ``T`` (six fields there)."""
    C = shape.C(phi)
    Nt, Np = wall_normal(C, shape.dC(phi))
    zero = np.zeros_like(C)
    return wall_traction(list(T) + [zero, zero, zero], Nt, Np)[1] / np.cos(C)


def mode_contributions(sol):
    """Size of every mode of the expansion in ``P`` and in the peak wall stress.

    Returns ``{direction: {"P": c, "wall": c}}`` for ``theta`` (Chebyshev index
    ``k = 0..N-1``) and, unless axisymmetric, ``phi`` (Fourier pairs ``|m| = 0..(M-1)/2``
    of the reduced period, in the azimuth map's variable): ``P`` the relative L2 norm
    over the cross-section of the mode's part of the mean stress, ``wall`` the mode's
    signed part of ``s_N`` at the peak, relative to the peak.
    """
    d = sol._disc
    nodes = sol._nodes
    X, Y, w, theta, phi = (np.ravel(a) for a in cross_section_quadrature(sol.shape))
    r = 1.0 / np.cos(theta)
    xt = d.theta_map.x(theta / sol.shape.C(phi))
    Wt = col.barycentric_matrix(d.x, d.w, xt)
    tau = _tau_reduced(d, phi)
    period, N, M = d.reduction.period, d.N, d.M
    omega = 2.0 * np.pi / period
    ms = np.arange((M - 1) // 2 + 1)
    Vinv = np.linalg.inv(col.chebyshev_vandermonde(d.x, N))
    Tq = col.chebyshev_vandermonde(xt, N)
    Wp = col.trigonometric_matrix(M, period, tau)
    Enode = np.exp(-1j * omega * np.outer(d.tau_full, ms))

    def fourier_pairs(F, E):          # F (rows, M) -> parts of the |m| pairs at E's points
        B = 2.0 * np.real(((F @ Enode) / M) * E)
        B[..., 0] *= 0.5
        return B

    P_nodes = (nodes["T_rr"] + nodes["T_tt"] + nodes["T_pp"]) / 3.0
    norm_P = math.sqrt(np.sum(w * (r * np.sum((Wt @ P_nodes) * Wp, axis=1)) ** 2))
    out = {"theta": {"P": np.sqrt(w @ (r[:, None] * Tq * (Wp @ (Vinv @ P_nodes).T)) ** 2) / norm_P}}
    if M > 1:
        E = np.exp(1j * omega * np.outer(tau, ms))
        bands = r[:, None] * 2.0 * np.real((Wt @ (P_nodes @ Enode) / M) * E)
        bands[:, 0] *= 0.5
        out["phi"] = {"P": np.sqrt(w @ bands ** 2) / norm_P}
    # Peak wall stress: Fourier pairs of the wall row (x = 1 is node 0) at the peak's
    # azimuth, Chebyshev modes of the column s_N(x, phi_peak) (every T_k(1) = 1).
    samples = np.linspace(-np.pi, np.pi, 1024, endpoint=False)
    Ws = col.trigonometric_matrix(M, period, _tau_reduced(d, samples))
    sN = _wall_stress(sol.shape, samples, [Ws @ nodes[k][0] for k in FIELDS6])
    phi_pk = samples[int(np.argmax(sN))]
    peak = float(np.max(sN))
    one = np.array([phi_pk])
    Wpk = col.trigonometric_matrix(M, period, _tau_reduced(d, one))[0]
    column = _wall_stress(sol.shape, np.full(N, phi_pk), [nodes[k] @ Wpk for k in FIELDS6])
    out["theta"]["wall"] = (Vinv @ column) / peak
    if M > 1:
        row = _wall_stress(sol.shape, d.phi_full, [nodes[k][0] for k in FIELDS6])
        e_pk = np.exp(1j * omega * ms * _tau_reduced(d, one)[0])
        out["phi"]["wall"] = fourier_pairs(row, e_pk) / peak
    return out


FIELDS6 = ("T_rr", "T_rt", "T_tt", "T_rp", "T_tp", "T_pp")


def _fit_tail(c, skip=2):
    """Decay rate per mode and size of the tail of the mode sizes ``|c[m]|``.

    The rate ``r`` is a least-squares fit of ``log`` of the upper envelope
    (``max_{j >= m} |c[j]|``) over the modes ``1 .. n - skip - 1``: the top ``skip``
    modes are damped by the collocation and not trusted, and a spectrum that levels off
    (a localised error, e.g. at the pole) keeps its level in the envelope.  The tail is
    the root-sum-square of ``A r^m`` over the top ``skip`` and all missing modes, ``A
    r^m`` the larger of the fitted line and the envelope's last value continued at
    rate ``r``.  Returns ``(tail, r)``.
    """
    a = np.abs(np.asarray(c, dtype=float))
    n = a.size
    hi = n - skip
    if hi < 4:  # too few modes for a rate: all of them are the tail
        return float(np.sqrt(np.sum(a[1:] ** 2))), 1.0
    env = np.maximum.accumulate(a[1:hi][::-1])[::-1]
    slope, icpt = np.polyfit(np.arange(1, hi), np.log(np.maximum(env, 1e-300)), 1)
    r = min(max(math.exp(slope), 0.05), 0.95)
    first = max(math.exp(icpt + slope * hi), env[-1] * r)
    return first / math.sqrt(1.0 - r * r), r


def direction_tails(sol):
    """``{direction: {"tail", "rate"}}``: modelled tail (the larger of ``P``'s and the wall
    stress's) and decay rate per mode (the slower) of each direction of ``sol``."""
    out = {}
    for direction, parts in mode_contributions(sol).items():
        fits = [_fit_tail(c) for c in parts.values()]
        out[direction] = {"tail": max(f[0] for f in fits), "rate": max(f[1] for f in fits)}
    return out
