"""The scene of a spectral solve, independent of the grid: the wall's coordinate maps,
the symmetry reduction, the reference (radial) solution and the coarsest grids that can
represent the scene.

A grid coarser than :func:`minimum_grid` converges to the solution of another problem
(``n_phi = 1`` on a square is the cone), so the solver refuses it; the limits come from
how well the grid reproduces the scene's data (the wall ``C(phi)``, gravity, the mean
cone's polar profile), to :data:`REPRESENTATION_TOL` of their variation.
"""

import math

import numpy as np

from ..errors import InputError
from . import collocation as col
from .collocation import AzimuthMap, SegmentMap, WallMap
from .discretization import Discretization, PeriodReduction

__all__ = ["Problem", "Scene", "check_shape", "default_stretch", "default_wall_stretch",
           "minimum_grid", "REPRESENTATION_TOL", "DEFAULT_WALL_STRETCH"]

#: A grid must represent the scene's data to this fraction of their variation.
REPRESENTATION_TOL = 0.01

class Problem:
    """Physics and geometry of one solve (a point on a continuation path)."""

    def __init__(self, material, mu_w, C, dC, gravity, stress_scale):
        self.material = material
        self.mu_w = float(mu_w)
        self.C = C
        self.dC = dC
        self.gravity = np.asarray(gravity, dtype=float)
        self.stress_scale = float(stress_scale)


def check_shape(shape, n=2048):
    """Reject outlines the mapped grid cannot represent (InputError)."""
    phi = np.linspace(-math.pi, math.pi, n, endpoint=False)
    try:
        C, dC = np.asarray(shape.C(phi), dtype=float), np.asarray(shape.dC(phi), dtype=float)
    except Exception as exc:  # a user-supplied C(phi) that cannot be evaluated
        raise InputError(f"hopper: C(phi) cannot be evaluated ({exc})") from None
    if C.shape != phi.shape or dC.shape != phi.shape:
        raise InputError("hopper: C(phi) must return one angle per azimuth")
    if not (np.all(np.isfinite(C)) and np.all(np.isfinite(dC))):
        raise InputError("hopper: C(phi) or C'(phi) is not finite: the outline is not star-shaped "
                         "about the axis")
    if C.min() <= 0.0 or C.max() >= math.radians(80.0):
        raise InputError("hopper: the wall angle C(phi) must lie in (0, 80) degrees: the outline "
                         "must be star-shaped about the axis and below 80 degrees")


def default_stretch(shape):
    """Corner clustering of the polar nodes: none for smooth walls, growing with sharpness."""
    return float(min(3.0, 1.0 + 1.5 * shape.corner_sharpness))


def default_wall_stretch(shape):
    """Wall clustering of the polar nodes: only for sharp-cornered walls."""
    return DEFAULT_WALL_STRETCH if shape.corner_sharpness > 0 else 0.0


DEFAULT_WALL_STRETCH = 2.0


# -- the scene, independent of the grid -----------------------------------------------------
class Scene:
    """Symmetry reduction, coordinate maps, reference solution and grid limits of one solve."""

    def __init__(self, shape, material, mu_w, gravity, symmetry, phi_stretch, theta_stretch, guess):
        from ..radial import solve_radial

        self.shape, self.material, self.mu_w, self.g = shape, material, mu_w, gravity
        self.symmetry, self.phi_stretch, self.guess = symmetry, phi_stretch, guess
        self.reduction = PeriodReduction.for_scene(shape, gravity, symmetry)
        self.theta_ref = float(shape.nominal_half_angle)
        self.kappa = default_stretch(shape) if phi_stretch == 0 else float(phi_stretch)
        if not (self.kappa >= 1.0 and math.isfinite(self.kappa)):
            raise InputError(f"spectral.phi_stretch = {phi_stretch}: must be 0 (auto) or >= 1")
        self.breaks = shape.azimuth_breaks() if phi_stretch != 1.0 else None
        self.gamma = default_wall_stretch(shape) if theta_stretch < 0 else float(theta_stretch)
        if not math.isfinite(self.gamma):
            raise InputError(f"spectral.theta_stretch = {theta_stretch}: must be a finite number")
        self.radial = solve_radial(material, shape.mean_half_angle, mu_w)
        self.stress_scale = float(self.radial.at(np.array([0.0]))["P"][0])
        self.n_min, self.m_min = _minimum_n_theta(self), _minimum_n_phi(self)

    def phi_map(self, n_phi):
        """The azimuth map for ``n_phi`` nodes (ValueError if the map cannot be built)."""
        if self.breaks is not None:
            full = self.reduction.period == 2.0 * math.pi
            return SegmentMap(self.breaks, n_nodes=n_phi if full else None)
        q = int(self.shape.rotation_order)
        return AzimuthMap(q, self.kappa) if (q >= 2 and self.kappa > 1.0) else None

    def discretization(self, n_theta, n_phi):
        return Discretization(n_theta, n_phi, self.reduction, self.theta_ref, self.phi_map(n_phi),
                              WallMap(self.gamma))

    def problem(self, C=None, dC=None, tilt_rad=None):
        """The target problem, or a point of the homotopy (wall ``C``, tilt in the x1x3 plane)."""
        g = self.g
        if tilt_rad is not None:
            g = np.array([-math.sin(tilt_rad), self.g[1], -math.cos(tilt_rad)])
            g /= np.linalg.norm(g)
        return Problem(self.material, self.mu_w, C or self.shape.C, dC or self.shape.dC, g,
                       self.stress_scale)


def _minimum_n_phi(scene):
    """Fewest azimuth nodes (odd) representing ``C(phi)`` and gravity over the period.

    The wall, in the collocation variable of the azimuth map, must be reproduced by its
    trigonometric interpolant to :data:`REPRESENTATION_TOL` of its variation; a tilted
    gravity varies like ``cos phi`` over the whole circle and needs 3 nodes.
    """
    red = scene.reduction
    if red.axisymmetric:
        return 1
    P = red.period
    tt = np.linspace(-0.5 * P, 0.5 * P, 1001)
    least = 1 if (abs(scene.g[0]) < 1e-14 and abs(scene.g[1]) < 1e-14) else 3
    for m in range(1, 402, 2):
        try:
            pm = scene.phi_map(m) or AzimuthMap()
        except ValueError:  # too few nodes for the nozzle's segments
            continue
        exact = scene.shape.C(pm.phi(tt))
        variation = float(np.ptp(exact))
        if variation <= 1e-12 * float(np.max(exact)):
            return max(m, least)
        nodes = scene.shape.C(pm.phi(col.fourier_nodes(m, P)))
        err = np.max(np.abs(col.trigonometric_matrix(m, P, tt) @ nodes - exact))
        if err <= REPRESENTATION_TOL * variation:
            return max(m, least)
    return 401


def _minimum_n_theta(scene):
    """Fewest polar nodes representing the cone's polar profile (``P``, ``V_r``).

    The radial solution of the mean cone, interpolated on the Radau nodes of the wall
    map, must be within :data:`REPRESENTATION_TOL` of the variation of each profile.
    """
    theta_m = scene.shape.mean_half_angle
    wmap = WallMap(scene.gamma)
    tt = np.linspace(0.0, theta_m, 401)
    fine = scene.radial.at(tt)
    for n in range(4, 201):
        x = col.radau_nodes(n)
        nodes = scene.radial.at(theta_m * wmap.xi(x))
        B = col.barycentric_matrix(x, col.barycentric_weights(x), wmap.x(tt / theta_m))
        ok = True
        for k in ("P", "V_r"):
            scale = max(float(np.ptp(fine[k])), 1e-2 * float(np.max(np.abs(fine[k]))))
            ok = ok and np.max(np.abs(B @ nodes[k] - fine[k])) <= REPRESENTATION_TOL * scale
        if ok:
            return n
    return 200


def minimum_grid(shape, material, mu_w, gravity=(0.0, 0.0, -1.0), symmetry="auto", phi_stretch=0.0,
                 theta_stretch=-1.0):
    """``(n_theta, n_phi)``: the coarsest grid accepted for a scene.

    ``n_phi``: the wall ``C(phi)`` (in the azimuth map's variable, over the reduced
    period) is reproduced by its trigonometric interpolant to 1 % of its variation,
    and a tilted gravity gets at least 3 nodes.  ``n_theta``: the radial solution of
    the mean cone is reproduced on the polar nodes to 1 % of its variation.  Coarser
    grids converge to the solution of another problem (``n_phi = 1`` on a square is
    the cone), so they are refused.
    """
    s = Scene(shape, material, float(mu_w), np.asarray(gravity, dtype=float), symmetry,
               phi_stretch, theta_stretch, "radial")
    return s.n_min, s.m_min
