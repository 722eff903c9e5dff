"""Derived quantities and physical units, for any :class:`~fem_hopper.solution.Solution`.

Everything here is computed from ``Solution.evaluate`` on the plane ``x3 = 1``, so the
radial, spectral and FE results are post-processed by the same code:

* mean stress ``P = tr T / 3``, vertical velocity ``Vz = v . e3``;
* secondary speed ``|v - (v . e_r) e_r|``, the cross-stream motion that purely radial
  flow lacks (paper Fig. 3/5, row 3);
* the stream function of the secondary circulation: on the plane the ray velocity
  ``w = (v1 - X v3, v2 - Y v3)`` is divergence free, ``w = (d psi/dY, -d psi/dX)`` and
  ``psi = 0`` on the wall (``docs/equations.md``); we integrate ``d psi / d rho =
  w1 sin(phi) - w2 cos(phi)`` inward along rays from the wall;
* wall normal stress ``s_N = N . T N`` with the interior unit normal
  ``N = -N~/|N~|``, ``N~ = (nX, nY, -(X nX + Y nY))`` (paper Fig. 4);
* physical units: stresses scale as ``rho g h`` at height ``h`` above the apex, and the
  discharge through any horizontal section is ``-rho_b * integral(v3) dA``, the same at
  every height (similarity), so it sets the velocity scale.
"""

from dataclasses import dataclass

import numpy as np

from . import wall
from .errors import InputError

__all__ = [
    "mean_stress",
    "vertical_velocity",
    "secondary_speed",
    "ray_velocity",
    "interior_wall_normal",
    "polar_grid",
    "sample_polar",
    "sample_wall",
    "peak_wall_normal_stress",
    "Units",
]


def mean_stress(T):
    """``tr T / 3`` of tensors of shape ``(..., 3, 3)``."""
    return np.trace(T, axis1=-2, axis2=-1) / 3.0


def vertical_velocity(v):
    """``v . e3`` (hopper frame)."""
    return np.asarray(v)[..., 2]


def _e_r(X, Y):
    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y, dtype=float)
    r = np.sqrt(1.0 + X**2 + Y**2)
    return np.stack([X / r, Y / r, 1.0 / r], axis=-1)


def secondary_speed(X, Y, v):
    """``|v - (v . e_r) e_r|`` at the points ``(X, Y, 1)``."""
    e = _e_r(X, Y)
    v = np.asarray(v)
    radial = np.sum(v * e, axis=-1)[..., None] * e
    return np.linalg.norm(v - radial, axis=-1)


def ray_velocity(X, Y, v):
    """Velocity ``w`` of a grain's ray across the plane ``x3 = 1``; zero for radial flow."""
    v = np.asarray(v)
    return np.stack([v[..., 0] - X * v[..., 2], v[..., 1] - Y * v[..., 2]], axis=-1)


def interior_wall_normal(X, Y, nX, nY):
    """Interior unit normal ``N`` (3-vector) of the hopper wall through ``(X, Y, 1)``.

    Args:
        nX, nY: outward unit normal of the outline in the plane.
    """
    Nt = np.stack([nX, nY, -(X * nX + Y * nY)], axis=-1)
    return -Nt / np.linalg.norm(Nt, axis=-1, keepdims=True)


# ---------------------------------------------------------------------------------
def polar_grid(shape, n_rho=41, n_phi=128, inset=0.0):
    """Polar grid over a star-shaped cross-section on ``x3 = 1``.

    Rows run from the axis (``rho = 0``) to the wall (``rho = rho_wall(phi)``); the
    ``phi`` columns are periodic.  ``inset`` pulls the outermost row inside by that
    fraction (useful for methods that cannot evaluate exactly on the wall).

    Returns:
        ``(X, Y, s, phi)`` with ``X, Y`` of shape ``(n_rho, n_phi)``, ``s`` the radial
        fraction in [0, 1] and ``phi`` the azimuths.
    """
    s = np.linspace(0.0, 1.0 - inset, n_rho)
    phi = np.linspace(-np.pi, np.pi, n_phi, endpoint=False)
    rho_wall = shape.rho(phi)
    rho = np.outer(s, rho_wall)
    return rho * np.cos(phi), rho * np.sin(phi), s, phi


def _grid_triangles(n_rho, n_phi):
    """Triangles of a periodic polar grid (the axis row is a collapsed ring)."""
    tri = []
    for i in range(n_rho - 1):
        for j in range(n_phi):
            a, b = i * n_phi + j, i * n_phi + (j + 1) % n_phi
            c, d = a + n_phi, b + n_phi
            if i > 0:
                tri.append((a, b, d))
            tri.append((a, d, c))
    return np.array(tri, dtype=np.int64)


def sample_polar(solution, shape, n_rho=41, n_phi=128, inset=1e-9):
    """Fields of a solution on a polar grid, with the stream function.

    Returns:
        dict of arrays of shape ``(n_rho, n_phi)``: ``X, Y, T, v, L, P, V_z,
        secondary_speed, psi``, plus ``triangles`` (indices into the flattened grid).
    """
    X, Y, s, phi = polar_grid(shape, n_rho, n_phi, inset)
    f = solution.evaluate(X, Y)
    T, v = f["T"], f["v"]
    w = ray_velocity(X, Y, v)
    rho_wall = shape.rho(phi) * (1.0 - inset)
    # d psi / d rho along each ray; rho = s * rho_wall
    dpsi = (w[..., 0] * np.sin(phi) - w[..., 1] * np.cos(phi)) * rho_wall
    # integrate from the wall (psi = 0) inward, trapezoid rule in s
    seg = 0.5 * (dpsi[1:] + dpsi[:-1]) * np.diff(s)[:, None]
    psi = np.zeros_like(dpsi)
    psi[:-1] = -np.cumsum(seg[::-1], axis=0)[::-1]
    return {
        "X": X, "Y": Y, "T": T, "v": v, "L": f["L"],
        "P": mean_stress(T), "V_z": vertical_velocity(v),
        "secondary_speed": secondary_speed(X, Y, v), "psi": psi,
        "triangles": _grid_triangles(n_rho, n_phi),
    }


def _wall_tractions(solution, X, Y, nX, nY, inset):
    """``(N, s_N, s_T)`` at wall points with outward normals ``(nX, nY)``."""
    N = interior_wall_normal(X, Y, nX, nY)
    # evaluate a hair inside: curved walls of a discrete mesh may not contain the exact curve
    f = solution.evaluate(X - inset * nX, Y - inset * nY)
    T = f["T"]
    _, sN, sT = wall.traction([[T[..., i, j] for j in range(3)] for i in range(3)],
                              [N[..., i] for i in range(3)])
    return N, sN, np.stack(sT, axis=-1), f


def sample_wall(solution, section, n=256, inset=1e-9):
    """Wall stresses along the circumference of the cross-section.

    Args:
        section: the cross-section (a shape or any outline, star-shaped or not).

    Returns:
        dict with ``phi``, ``arclength`` (on the plane x3 = 1), ``X, Y``, ``N``
        (interior unit normal), ``normal_stress`` (``s_N`` on the plane x3 = 1, i.e. at
        unit height), ``normal_stress_unit_r`` (at unit distance from the apex, the
        paper's Fig. 4 scaling ``s_N / r``), ``shear_stress`` ``|s_T|``, ``v``.
    """
    from .geometry.outline_shape import wall_geometry

    g = wall_geometry(section, n)
    X, Y = g["X"], g["Y"]
    N, sN, sT, f = _wall_tractions(solution, X, Y, g["nX"], g["nY"], inset)
    return {
        "phi": g["phi"], "arclength": g["arclength"], "perimeter": g["perimeter"], "X": X, "Y": Y,
        "N": N, "normal_stress": sN, "normal_stress_unit_r": sN / np.sqrt(1 + X**2 + Y**2),
        "shear_stress": np.linalg.norm(sT, axis=-1), "v": f["v"],
    }


# Located peak: after the even samples, each candidate is bracketed by its neighbours and
# resampled PEAK_POINTS times per round, then moved to the vertex of the parabola through
# its best three samples; PEAK_ROUNDS rounds shrink the bracket by (PEAK_POINTS - 1) / 2
# each, far below any field's scale of variation.
PEAK_CANDIDATES = 4
PEAK_POINTS = 33
PEAK_ROUNDS = 3


def peak_wall_normal_stress(solution, section, n=512, inset=1e-9):
    """The maximum of the wall normal stress ``s_N`` along the wall, located.

    The even samples of :func:`sample_wall` miss a narrow peak (a rounded corner of a
    p = 20 square: 512 samples read it 0.6 % low), and two solutions compared on the
    same samples can agree there while their true peaks differ.  So the
    ``PEAK_CANDIDATES`` largest local maxima of ``n`` even samples are each refined by
    nested resampling within their bracket; a bracket never crosses from one outline
    piece into the next, where a sharp corner makes ``s_N`` singular.  Collective under
    MPI (every rank evaluates the same points).

    Returns:
        dict ``value`` (the peak ``s_N`` on x3 = 1), ``arclength``, ``X``, ``Y``, ``phi``.
    """
    from .geometry.outline_shape import piece_edges, wall_points_at

    edges = piece_edges(section)
    perimeter = edges[-1]
    step = perimeter / n
    s = (np.arange(n) + 0.5) * step

    def normal_stress(s):
        X, Y, nX, nY, piece = wall_points_at(section, s)
        return _wall_tractions(solution, X, Y, nX, nY, inset)[1], piece

    values, piece = normal_stress(s)
    local = np.flatnonzero((values >= np.roll(values, 1)) & (values >= np.roll(values, -1)))
    chosen = local[np.argsort(values[local])[::-1][:PEAK_CANDIDATES]]
    centres, pieces = s[chosen], piece[chosen]
    periodic = len(edges) == 2
    # a bracket stays on its piece, half a sample step from the piece's ends
    low, high = edges[pieces] + 0.5 * step, edges[pieces + 1] - 0.5 * step
    offsets = np.linspace(-1.0, 1.0, PEAK_POINTS)
    half = step
    for _ in range(PEAK_ROUNDS):
        trial = centres[:, None] + half * offsets[None, :]
        if not periodic:
            trial = np.clip(trial, low[:, None], high[:, None])
        sN, _ = normal_stress(trial.ravel())
        sN = sN.reshape(trial.shape)
        rows = np.arange(len(centres))
        j = np.clip(np.argmax(sN, axis=1), 1, PEAK_POINTS - 2)
        centres, best = trial[rows, j], sN[rows, j]
        # the parabola through the best sample and its neighbours: its vertex
        below, above = sN[rows, j - 1], sN[rows, j + 1]
        curvature = below - 2.0 * best + above
        spacing = 2.0 * half / (PEAK_POINTS - 1)
        shift = np.where(curvature < 0, 0.5 * (below - above) / np.where(curvature < 0, curvature, -1.0), 0.0)
        vertex = centres + np.clip(shift, -1.0, 1.0) * spacing
        if not periodic:
            vertex = np.clip(vertex, low, high)
        at_vertex, _ = normal_stress(vertex)
        better = at_vertex > best
        centres, best = np.where(better, vertex, centres), np.where(better, at_vertex, best)
        half = spacing
    k = int(np.argmax(best))
    X, Y, _, _, _ = wall_points_at(section, centres[k:k + 1])
    return {"value": float(best[k]), "arclength": float(np.mod(centres[k], perimeter)),
            "X": float(X[0]), "Y": float(Y[0]), "phi": float(np.arctan2(Y[0], X[0]))}


@dataclass
class Units:
    """Physical scales of a scene's ``[units]`` table.

    Attributes:
        bulk_density: kg/m^3.
        gravity: m/s^2.
        height: m, height above the apex of the cross-section the results refer to.
        discharge: kg/s through the hopper (optional; sets the velocity scale).
    """

    bulk_density: float
    gravity: float = 9.81
    height: float = 1.0
    discharge: float = None

    def __post_init__(self):
        for name in ("bulk_density", "gravity", "height"):
            value = getattr(self, name)
            if not (value > 0 and np.isfinite(value)):
                raise InputError(f"units.{name} = {value}: must be a positive number")
        if self.discharge is not None and not self.discharge > 0:
            raise InputError(f"units.discharge = {self.discharge}: must be positive")

    def stress_kpa(self, T_bar, height=None):
        """Dimensionless plane stress ``T_bar`` to kPa at ``height`` above the apex."""
        h = self.height if height is None else height
        return np.asarray(T_bar) * self.bulk_density * self.gravity * h / 1e3

    def velocity_scale(self, q_dimensionless, height=None):
        """m/s per unit ``v_bar`` at ``height``: ``v = scale * v_bar``.

        From ``discharge = rho_b * c * Q / 1`` with ``v(h) = c v_bar / h^2`` and areas
        scaling as ``h^2``: ``c = discharge / (rho_b Q)`` [m^3/s], velocity at height h
        ``c / h^2``.
        """
        if self.discharge is None:
            return None
        h = self.height if height is None else height
        return self.discharge / (self.bulk_density * q_dimensionless) / h**2
