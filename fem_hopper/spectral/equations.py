"""The pointwise residual of the similarity system (paper eqs. 20-39) in mapped coordinates.

Unknowns (paper's spherical variables at r = 1, order of :data:`FIELDS`):
``Trr, Trt, Ttt, Trp, Ttp, Tpp, Vr, Vt, Vp, L`` with ``L`` the multiplier of the
*polynomial* flow direction ``material.flow_direction_polynomial`` (the multiplier of
``flow_direction`` is ``L * material.polynomial_factor(T)``).

Coordinates: ``Theta = theta_w theta / C(phi)``, ``Phi = phi``, so that
``d/dtheta = (theta_w / C) d/dTheta`` and ``d/dphi|_theta = d/dPhi - Theta (C'/C) d/dTheta``.
(The collocation variables behind ``Theta`` and ``Phi`` may be stretched, see
:mod:`.collocation`; this module only sees ``d/dTheta`` and ``d/dPhi``.)

Equations at every collocation node (order of :data:`EQUATIONS`):

* ``mom_r, mom_t, mom_p``: balance of forces (20)-(22) with ``rho g . (e_r, e_t, e_p)``
  for any gravity direction, multiplied by ``sin(theta)`` (removes the 1/theta scale of
  the nodes next to the pole) and divided by the stress scale;
* ``flow_rr ... flow_pp``: the six components of ``V = L A(T)`` (eqs. 23-28 resp. 30-35),
  those with ``csc, cot`` multiplied by ``sin(theta)``;
* ``yield``: ``material.yield_function(T) / P**d`` with ``d`` its degree of homogeneity.

At the wall nodes ``Theta = theta_w`` three of the six equations containing a
``theta``-derivative are replaced by the wall conditions:

* ``mom_t`` (the derivative of ``Ttt``) <- radial Coulomb component
  ``s_r |v_s| + mu_w s_N V_r = 0``;
* ``mom_p`` (the derivative of ``Ttp``) <- tangential Coulomb component
  ``s_t |v_s| + mu_w s_N v_t = 0``;
* ``flow_tt`` (the derivative of ``Vt``) <- impenetrability (37) ``Vt Nt + Vp Np = 0``.

Here ``s = T N`` with the interior normal ``N = (0, -sin theta, C') / |.|``,
``t = (0, -Np, Nt)`` the tangent of the cross-section, ``s_N = N.TN``, ``s_t = t.TN``,
``v_t = t.V`` and ``|v_s| = sqrt(Vr^2 + v_t^2)``.  The two Coulomb components are
(38) and (39) together with the physical sign of (9): (38) states ``s_T || v``,
(39) ``|s_T| = mu_w s_N``; both are implied, and the spurious root ``s_T = +mu_w s_N v/|v|``
is excluded, and unlike the square root of (39) the form stays smooth for ``mu_w = 0``.

Why these three: the equations for ``Trt`` (20), like the pole-singular part of the
flow rule, need no boundary condition (``(sin theta Trt)' / sin theta`` is invertible on
polynomials without one: regularity at the pole is the condition), while ``Ttt`` in
(21) and ``Vt`` in (25) obey regular first-order equations whose one free constant is
fixed by the wall.  For the cone this is exactly the radial problem: (21) <- the radial
friction law ``-Trt = mu_w Ttt`` and ``Vt = 0``; the p = 2 test checks it to 1e-9.
The remaining free constant is the velocity scale: the ``(V, L)`` equations are
homogeneous, so with every equation kept the collocation system has one equation too
many (for the cone: the ``Vr`` equation (24), ``Vr' = a Vr``, has only ``Vr = 0`` as a
collocation solution).  The paper drops (24) at one node and imposes (40) there.  A
single node would break the symmetry of the discrete system (the discrete solution of
a cone would then carry a swirl at the level of the discretisation error), so instead
the equations (24) on the whole ring of nodes next to the pole get a common unknown
shift ``alpha`` and ``Vr = -1`` is imposed at the ring's node ``phi = 0`` (a bordered
system; for the axisymmetric grid it is exactly the paper's choice).  ``alpha`` is
reported: it vanishes with the discretisation error.
"""

import numpy as np

from .. import wall

__all__ = ["FIELDS", "EQUATIONS", "PARITY", "EQUATION_PARITY", "WALL_REPLACES",
           "PointData", "pointwise_residual", "spherical_tensor", "wall_normal", "wall_traction"]

FIELDS = ("T_rr", "T_rt", "T_tt", "T_rp", "T_tp", "T_pp", "V_r", "V_t", "V_p", "L")
EQUATIONS = ("mom_r", "mom_t", "mom_p", "flow_rr", "flow_rt", "flow_tt", "flow_rp",
             "flow_tp", "flow_pp", "yield")
#: Parity of each field under the mirror ``phi -> -phi`` (spherical components).
PARITY = {"T_rr": 1, "T_rt": 1, "T_tt": 1, "T_rp": -1, "T_tp": -1, "T_pp": 1,
          "V_r": 1, "V_t": 1, "V_p": -1, "L": 1}
#: Parity of each equation (the residual of a mirror-symmetric state).
EQUATION_PARITY = {"mom_r": 1, "mom_t": 1, "mom_p": -1, "flow_rr": 1, "flow_rt": 1,
                   "flow_tt": 1, "flow_rp": -1, "flow_tp": -1, "flow_pp": 1, "yield": 1}
WALL_REPLACES = {"mom_t": "coulomb_r", "mom_p": "coulomb_t", "flow_tt": "impenetrability"}


class PointData:
    """Geometry of the collocation nodes, flattened (``Theta`` index major).

    Attributes:
        Theta, Phi: mapped coordinates.
        theta: polar angle ``C(Phi) Theta / theta_w``.
        dtheta: factor ``theta_w / C`` of ``d/dtheta``.
        dphi_mix: factor ``-Theta C'/C`` of the ``d/dTheta`` part of ``d/dphi``.
        gravity_sph: ``rho g`` in ``(e_r, e_t, e_p)``, shape ``(3, n)``.
        wall: mask of the wall nodes.
        normal: interior unit normal ``(Nt, Np)`` at every node (used at the wall).
        norm_point: mask of the node where ``Vr = -1`` is imposed.
        pole_ring: 1.0 on the nodes next to the pole (where ``alpha`` enters), else 0.
    """

    def __init__(self, Theta, Phi, theta_w, C, dC, gravity, wall, norm_point):
        from ..frames import spherical_basis

        self.Theta = Theta
        self.Phi = Phi
        c, dc = C(Phi), dC(Phi)
        self.theta = c * Theta / theta_w
        self.dtheta = theta_w / c
        self.dphi_mix = -Theta * dc / c
        self.sin = np.sin(self.theta)
        self.cos = np.cos(self.theta)
        e_r, e_t, e_p = spherical_basis(self.theta, Phi)
        g = np.asarray(gravity, dtype=float)
        self.gravity_sph = np.stack([e_r @ g, e_t @ g, e_p @ g])
        self.normal = wall_normal(self.theta, dc)
        self.wall = wall
        self.norm_point = norm_point
        self.pole_ring = (Theta == Theta.min()).astype(float)


def wall_normal(theta, dC):
    """Interior unit normal ``(N_theta, N_phi)`` of the wall ``theta = C(phi)`` (``N_r = 0``)."""
    s = np.sin(theta)
    n = np.sqrt(s * s + dC * dC)
    return -s / n, dC / n


def wall_traction(u, Nt, Np):
    """Traction ``s = T N`` on a wall with interior unit normal ``(0, Nt, Np)``.

    Args:
        u: the fields in the order of :data:`FIELDS` (the first nine are used).

    Returns:
        ``(s_r, s_N, s_t, v_t)``: radial and normal traction, tangential traction
        along ``t = (0, -Np, Nt)`` (the tangent of the cross-section), and ``t . V``.
    """
    N = (0.0, Nt, Np)
    s, s_N, _ = wall.traction(spherical_tensor(u), N)
    # t is orthogonal to N, so t . s_T = t . s; likewise for the slip
    return s[0], s_N, -Np * s[1] + Nt * s[2], -Np * u[7] + Nt * u[8]


def spherical_tensor(u):
    """Nested 3x3 stress in ``(r, theta, phi)`` from the first six fields."""
    Trr, Trt, Ttt, Trp, Ttp, Tpp = u[:6]
    return [[Trr, Trt, Trp], [Trt, Ttt, Ttp], [Trp, Ttp, Tpp]]


def pointwise_residual(material, mu_w, pts, u, uT, uP, stress_scale, alpha=0.0):
    """Residuals of :data:`EQUATIONS` at every node.

    Args:
        material: a :mod:`fem_hopper.materials` material (the physics).
        mu_w: wall friction.
        pts: :class:`PointData`.
        u, uT, uP: sequences of the ten fields, their ``d/dTheta`` and ``d/dPhi``
            (real or complex arrays over the nodes).
        stress_scale: reference mean stress dividing the momentum equations.
        alpha: common shift of eq. (24) on the ring next to the pole (see above).

    Returns:
        list of ten residual arrays.
    """
    Trr, Trt, Ttt, Trp, Ttp, Tpp, Vr, Vt, Vp, L = u
    s, cos = pts.sin, pts.cos

    def d_theta(k):
        return pts.dtheta * uT[k]

    def d_phi(k):  # d/dphi at fixed theta
        return uP[k] + pts.dphi_mix * uT[k]

    g_r, g_t, g_p = pts.gravity_sph
    T = spherical_tensor(u)
    A = material.flow_direction_polynomial(T)
    P = (Trr + Ttt + Tpp) / 3.0

    # Balance of forces (20)-(22), times sin(theta).
    mom_r = (s * (d_theta(1) + 3 * Trr - Ttt - Tpp - g_r) + d_phi(3) + cos * Trt) / stress_scale
    mom_t = (s * (d_theta(2) + 4 * Trt - g_t) + d_phi(4) + cos * (Ttt - Tpp)) / stress_scale
    mom_p = (s * (d_theta(4) + 4 * Trp - g_p) + d_phi(5) + 2 * cos * Ttp) / stress_scale
    # Flow rule V = L A (paper 23-28 with A from the material).
    flow_rr = 2 * Vr - L * A[0][0]
    flow_rt = -(d_theta(6) - 3 * Vt) / 2 - L * A[0][1]
    flow_tt = -(d_theta(7) + Vr) - L * A[1][1]
    flow_rp = -(d_phi(6) - 3 * s * Vp) / 2 - s * L * A[0][2]
    flow_tp = -(s * d_theta(8) + d_phi(7) - cos * Vp) / 2 - s * L * A[1][2]
    flow_pp = -(d_phi(8) + s * Vr + cos * Vt) - s * L * A[2][2]
    yld = material.yield_function(T) / P ** material.yield_degree

    # Wall conditions at Theta = theta_w.
    Nt, Np = pts.normal
    s_r, s_N, s_t, v_t = wall_traction(u, Nt, Np)
    speed = np.sqrt(Vr * Vr + v_t * v_t)
    coulomb_r = (s_r * speed + mu_w * s_N * Vr) / stress_scale
    coulomb_t = (s_t * speed + mu_w * s_N * v_t) / stress_scale
    impenetrability = Vt * Nt + Vp * Np

    w = pts.wall
    mom_t = np.where(w, coulomb_r, mom_t)
    mom_p = np.where(w, coulomb_t, mom_p)
    flow_tt = np.where(w, impenetrability, flow_tt)
    flow_rt = flow_rt + alpha * pts.pole_ring
    return [mom_r, mom_t, mom_p, flow_rr, flow_rt, flow_tt, flow_rp, flow_tp, flow_pp, yld]
