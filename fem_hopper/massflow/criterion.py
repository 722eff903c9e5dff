"""What ends mass flow: the radial flow-direction margin, and the rigidity ratio.

In a similarity solution the radial strain rate is ``V_rr = 2 V_r`` (``v ~ r^-2``),
and the flow rule makes it ``L A_rr(T)``.  Material that moves toward the apex
(``V_r < 0``) with ``L > 0`` therefore needs ``A_rr(T) < 0`` at every point of the
section.  As the wall friction grows the stress state near the wall (or, in wide cones,
in the interior) turns until ``A_rr`` reaches zero; there the flow rule can no longer
carry converging radial flow, ``V_r`` and ``L`` fall to zero ahead of it (like
``exp(-c / (mu_w* - mu_w))``: far too steep to extrapolate) and part of the material
stops.  The *margin*

    m = min over the section of  -A_rr(T) / |A(T)|

is a stress quantity, smooth in the parameters, positive on every mass-flow solution,
and it falls *linearly* to zero at the limit (radial solver: m = 0.028, 0.0028, 0.00028
at 0.99, 0.999, 0.9999 of the von Mises limit for delta = theta_w = 30 deg; 0.018,
0.0018 for Matsuoka-Nakai).  So the limit is located as the root of ``m(mu_w)`` by secant
steps along the continuation, not by bisection on failures.  For von Mises with
``T_pp = T_tt`` the margin is ``(T_tt - T_rr) / |dev T|`` up to a constant, the paper's
``T_rr = T_tt`` wall bound of the cone.

``min L / mean L`` (the rigidity ratio) is reported beside it: it is what an engineer
sees (a region that barely deforms), but not what the limit is located from.
"""

import numpy as np

__all__ = ["flow_margin", "direction_margin", "rigidity_ratio", "section_margin", "margin_at",
           "CRITERION"]

#: Named in results: what ends the branch of mass-flow solutions.
CRITERION = "radial flow direction: min over the section of -A_rr/|A| reaches 0 (L -> 0 there)"


def flow_margin(material, T, radial=None):
    """``min -A_rr(T) / |A(T)|`` over points.

    Args:
        material: a :mod:`fem_hopper.materials` law.
        T: nested 3x3 sequence of arrays: spherical components ``r, theta, phi``, or
            Cartesian ones when ``radial`` is given.
        radial: the radial unit vectors ``e_r`` (shape ``(3, ...)``) of Cartesian ``T``;
            ``A`` is isotropic in ``T``, so ``A_rr = e_r . A(T) . e_r``.

    Returns:
        the margin (float); positive while converging radial flow is possible everywhere.
    """
    return direction_margin(material.flow_direction(T), radial)


def direction_margin(A, radial=None):
    """:func:`flow_margin` from the flow direction ``A(T)`` already evaluated (nested 3x3)."""
    A = np.array(A, dtype=float)
    norm = np.sqrt(np.sum(A ** 2, axis=(0, 1)))
    A_rr = A[0, 0] if radial is None else np.einsum("i...,ij...,j...->...", radial, A, radial)
    return float(np.min(-A_rr / norm))


def rigidity_ratio(L):
    """``min L / mean L`` over sample points (1 in a uniformly deforming section)."""
    L = np.asarray(L, dtype=float).ravel()
    return float(L.min() / L.mean())


def section_margin(solution, shape, n=40, inner=0.995):
    """The flow margin of any method's solution, sampled on the section (plane ``x3 = 1``).

    The same points for every method (``n`` rays over the full circle times ``n``
    fractions of the wall angle up to ``inner``), so that solvers can be compared on
    one criterion (:func:`flow_margin` of the Cartesian ``T`` of
    :meth:`~fem_hopper.solution.Solution.evaluate`).

    Returns:
        ``(margin, min L / mean L)`` over the sample points.
    """
    phi = np.linspace(0.0, 2.0 * np.pi, 4 * n, endpoint=False)
    frac = np.linspace(0.0, inner, n)
    theta = frac[:, None] * np.asarray(shape.C(phi))[None, :]
    return margin_at(solution, np.tan(theta) * np.cos(phi), np.tan(theta) * np.sin(phi))


def margin_at(solution, X, Y):
    """``(flow margin, min L / mean L)`` of a solution at the section points ``(X, Y)``
    (plane ``x3 = 1``; the Cartesian ``T`` of
    :meth:`~fem_hopper.solution.Solution.evaluate`; collective for FE under MPI)."""
    X, Y = np.asarray(X, dtype=float), np.asarray(Y, dtype=float)
    out = solution.evaluate(X, Y)
    T = out["T"]
    radial = np.stack([X, Y, np.ones_like(X)]) / np.sqrt(1.0 + X * X + Y * Y)
    margin = flow_margin(solution.material, [[T[..., i, j] for j in range(3)] for i in range(3)], radial)
    return margin, rigidity_ratio(out["L"])
