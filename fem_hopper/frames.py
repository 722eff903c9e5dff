"""Coordinates shared by every solver: spherical frame, the plane x3 = 1, gravity.

The hopper frame has its apex at the origin and ``e3`` along the axis, pointing up
into the material.  A point ``(X, Y)`` of the plane ``x3 = 1`` stands for the ray
through ``(X, Y, 1)``: polar angle ``theta = atan(sqrt(X^2 + Y^2))``, azimuth
``phi = atan2(Y, X)``, distance ``r = sqrt(1 + X^2 + Y^2)`` from the apex.

Similarity fields (``T = r T~``, ``v = r^-2 V~``) on that plane are ``T_bar = r T~``
and ``v_bar = r^-2 V~`` with Cartesian components.
"""

import numpy as np

__all__ = [
    "spherical_basis",
    "plane_to_sphere",
    "tensor_to_cartesian",
    "vector_to_cartesian",
    "tensor_to_spherical",
    "vector_to_spherical",
    "gravity_vector",
]


def spherical_basis(theta, phi):
    """Unit vectors ``(e_r, e_theta, e_phi)``, each of shape ``(..., 3)``."""
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    e_r = np.stack([st * cp, st * sp, ct], axis=-1)
    e_t = np.stack([ct * cp, ct * sp, -st], axis=-1)
    e_p = np.stack([-sp, cp, np.zeros_like(st)], axis=-1)
    return e_r, e_t, e_p


def _spherical_frame(theta, phi):
    """Matrix whose columns are ``e_r, e_theta, e_phi``: ``x_cart = R x_sph``."""
    e_r, e_t, e_p = spherical_basis(theta, phi)
    return np.stack([e_r, e_t, e_p], axis=-1)


def plane_to_sphere(X, Y):
    """Return ``(r, theta, phi)`` of the points ``(X, Y, 1)``."""
    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y, dtype=float)
    rho = np.hypot(X, Y)
    return np.sqrt(1.0 + rho**2), np.arctan(rho), np.arctan2(Y, X)


def tensor_to_cartesian(T_sph, theta, phi):
    """Spherical components ``(..., 3, 3)`` (order r, theta, phi) to Cartesian."""
    R = _spherical_frame(theta, phi)
    return np.einsum("...ia,...ab,...jb->...ij", R, np.asarray(T_sph), R)


def vector_to_cartesian(v_sph, theta, phi):
    R = _spherical_frame(theta, phi)
    return np.einsum("...ia,...a->...i", R, np.asarray(v_sph))


def tensor_to_spherical(T_cart, theta, phi):
    R = _spherical_frame(theta, phi)
    return np.einsum("...ai,...ab,...bj->...ij", R, np.asarray(T_cart), R)


def vector_to_spherical(v_cart, theta, phi):
    R = _spherical_frame(theta, phi)
    return np.einsum("...ai,...a->...i", R, np.asarray(v_cart))


def gravity_vector(tilt_deg=0.0):
    """Unit gravity ``g/|g|`` in the hopper frame for an axis tilted by ``tilt`` about e2.

    ``g = -(sin(eps), 0, cos(eps))``: zero tilt is the vertical hopper, ``g = -e3``.
    """
    eps = np.radians(float(tilt_deg))
    return np.array([-np.sin(eps), 0.0, -np.cos(eps)])
