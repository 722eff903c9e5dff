"""The spectral solution as a :class:`~fem_hopper.solution.Solution` on the plane x3 = 1.

Fields are interpolated spectrally: barycentric Chebyshev in ``Theta`` (which also
extrapolates to the pole ``Theta = 0``, not a node) and trigonometric in ``Phi`` over
the reduced period, the mirrored half rebuilt by parity.  Spherical components are
turned into Cartesian ones with :mod:`fem_hopper.frames`; the velocity and the
multiplier are rescaled so that ``v_bar3(0, 0) = -1``.
"""

import numpy as np

from ..errors import InputError
from ..frames import plane_to_sphere, tensor_to_cartesian, vector_to_cartesian
from ..solution import Solution, polar_flow_rate
from . import collocation as col
from .equations import FIELDS, spherical_tensor

__all__ = ["SpectralSolution"]


class SpectralSolution(Solution):
    """Collocation solution of :func:`~fem_hopper.spectral.solve_spectral`.

    Attributes:
        method: ``"spectral"``.
        shape: the cross-section solved for.
        velocity_scale: factor applied to the solved ``V, L`` for ``v_bar3(0, 0) = -1``.
        info: ``n_theta, n_phi, unknowns, newton_iterations, residual_norm,
            solve_seconds, continuation, symmetry, guess``; ``accuracy`` (the error
            estimate of :mod:`.accuracy`: ``P, v, wall_max, method, target, resolved``)
            and ``cycles`` (each grid solved: ``n_theta, n_phi, unknowns, estimate,
            seconds``).

    Derived quantities (stream function, wall stresses, fields on a grid) come from
    :mod:`fem_hopper.post`, as for every method.
    """

    method = "spectral"

    def __init__(self, material, shape, disc, u, gravity, mu_w, info=None):
        super().__init__(material, info)
        self.shape = shape
        self.gravity = np.asarray(gravity, dtype=float)
        self.mu_w = float(mu_w)
        self._disc = disc
        self.u = np.asarray(u, dtype=float)
        nodes = disc.full_period(self.u)
        # Multiplier of flow_direction, not of its polynomial multiple.
        nodes["L"] = nodes["L"] * material.polynomial_factor(spherical_tensor([nodes[f] for f in FIELDS]))
        self._nodes = nodes
        self.velocity_scale = 1.0
        v3 = self.evaluate(np.zeros(1), np.zeros(1))["v"][0, 2]
        self.velocity_scale = -1.0 / v3

    def flow_rate(self):
        return polar_flow_rate(self, self.shape)

    def min_L_over_mean_L(self):
        L = np.asarray(self._nodes["L"], dtype=float)
        return float(L.min() / L.mean())

    # -- interpolation in the mapped coordinates -----------------------------------------
    def _weights(self, theta, phi):
        d = self._disc
        W_theta = col.barycentric_matrix(d.x, d.w, d.theta_map.x(theta / self.shape.C(phi)))
        P = d.reduction.period
        tau = d.phi_map.tau(phi)
        W_phi = col.trigonometric_matrix(d.M, P, (tau + 0.5 * P) % P - 0.5 * P)
        return W_theta, W_phi

    def _interp(self, name, W_theta, W_phi):
        return np.sum((W_theta @ self._nodes[name]) * W_phi, axis=1)

    def spherical_fields(self, theta, phi):
        """Paper's fields ``T~, V~, L~`` (spherical components, r = 1) at ``(theta, phi)``.

        Velocity and multiplier include :attr:`velocity_scale`.
        """
        theta = np.asarray(theta, dtype=float).ravel()
        phi = np.asarray(phi, dtype=float).ravel()
        Wt, Wp = self._weights(theta, phi)
        out = {f: self._interp(f, Wt, Wp) for f in FIELDS}
        for f in ("V_r", "V_t", "V_p", "L"):
            out[f] = out[f] * self.velocity_scale
        return out

    def _check_inside(self, X, Y, theta, phi):
        outside = theta > self.shape.C(phi) * (1.0 + 1e-10)
        if np.any(outside):
            k = int(np.argmax(outside))
            raise InputError(f"point (X, Y) = ({X.flat[k]:.6g}, {Y.flat[k]:.6g}) lies outside the hopper")

    def evaluate(self, X, Y):
        X, Y = np.broadcast_arrays(np.asarray(X, dtype=float), np.asarray(Y, dtype=float))
        shape = X.shape
        r, theta, phi = (a.ravel() for a in plane_to_sphere(X, Y))
        self._check_inside(X, Y, theta, phi)
        f = self.spherical_fields(theta, phi)
        T_sph = np.moveaxis(np.array(spherical_tensor([f[k] for k in FIELDS]), dtype=float),
                            (0, 1), (-2, -1))
        v_sph = np.stack([f["V_r"], f["V_t"], f["V_p"]], axis=-1)
        return {
            "T": (r[:, None, None] * tensor_to_cartesian(T_sph, theta, phi)).reshape(shape + (3, 3)),
            "v": (r[:, None] ** -2 * vector_to_cartesian(v_sph, theta, phi)).reshape(shape + (3,)),
            "L": (r ** self.material.lambda_power * f["L"]).reshape(shape),
        }
