"""The accepted ranges of the physical parameters: each limit defined once, here.

The scene validator, ``fem-hopper radial`` and ``--help`` read these; the solvers'
own guards (materials, shapes, the radial solver) use the same constants, so a limit
is never stated twice with two values.
"""

import math

from .errors import InputError

__all__ = ["THETA_W_MAX_DEG", "VM_DELTA_MAX_DEG", "MN_DELTA_MAX_DEG", "P_MIN", "P_MAX",
           "TILT_MAX_DEG", "delta_max_deg", "check_theta_w", "check_delta"]

#: Wall half-angle (of a cone, and the largest of any section: the p-norm corners and
#: outlines too), exclusive.  The radial ODE itself is posed for any angle below 90
#: (the radial solver accepts those, as an initial guess may need them); 80 is where
#: the FE and spectral solvers are verified.
THETA_W_MAX_DEG = 80.0

#: von Mises: one nappe of the yield cone lies in the positive octant only below 60.
VM_DELTA_MAX_DEG = 60.0

#: Matsuoka-Nakai: largest friction angle for which the radial solver (and so every
#: method's initial guess) is verified: resolved, checked against shooting, mass-flow
#: limit smooth in delta (``tests/test_radial.py``).  Inclusive.
MN_DELTA_MAX_DEG = 88.0

#: Exponent of the p-norm family (eq. 43): 2 is the cone; above 50 the corners are
#: sharper than the spectral reference resolves.
P_MIN, P_MAX = 2.0, 50.0

#: Tilt of the axis from vertical, exclusive.
TILT_MAX_DEG = 90.0


def delta_max_deg(model):
    """``(limit, inclusive)`` of the friction angle for ``model`` ('vm' or 'mn')."""
    return (VM_DELTA_MAX_DEG, False) if model == "vm" else (MN_DELTA_MAX_DEG, True)


def check_theta_w(theta_w_deg, key="hopper.theta_w_deg"):
    """The wall half-angle in degrees as a float; InputError outside ``(0, 80)``."""
    theta_w_deg = float(theta_w_deg)
    if not math.isfinite(theta_w_deg) or not (0.0 < theta_w_deg < THETA_W_MAX_DEG):
        raise InputError(f"{key} = {theta_w_deg:g}: wall half-angle must lie in "
                         f"(0, {THETA_W_MAX_DEG:g}) degrees")
    return theta_w_deg


def check_delta(model, delta_deg, key="material.delta_deg"):
    """The friction angle in degrees; InputError beyond the law's verified range."""
    delta_deg = float(delta_deg)
    if not math.isfinite(delta_deg) or not (0.0 < delta_deg < 90.0):
        raise InputError(f"{key} = {delta_deg:g}: must lie in (0, 90) degrees")
    limit, inclusive = delta_max_deg(model)
    if delta_deg > limit or (delta_deg == limit and not inclusive):
        if model == "vm":
            raise InputError(f"{key} = {delta_deg:.6g}: von Mises needs delta < {limit:g} degrees "
                             "(its yield cone leaves the positive octant)")
        raise InputError(f"{key} = {delta_deg:.6g}: Matsuoka-Nakai is verified for delta up to "
                         f"{limit:g} degrees only")
    return delta_deg
