"""The resolution ladders of a study: what each level solves, and what it should cost.

* FE, one ladder per degree: ``mesh_size = coarsest * ratio**-level`` on one mesh
  (``fe.target_error = 0``: no adaptation, the P(k+1) estimate still reported), and
  ``fe.curvature_points`` scaled as ``CURVATURE_H / h``: the wall's curvature sizing
  follows ``h``, otherwise it keeps the corners of a rounded section (the p = 20 square)
  at one size while ``h`` falls, and the error there stops the ladder's convergence.
  The scale is absolute (the scene's ``curvature_points`` at ``h = CURVATURE_H = 0.2``,
  so the square's meshes at h = 0.05 and 0.025 are those of the earlier ladder from 0.2), not
  relative to the coarsest level, so a ladder's corner resolution does not depend on
  where it starts: with the scale tied to the coarsest level, the ladder from
  ``h = 0.0707`` left the square's corners 2.8 times coarser than the one from 0.2 did
  and its P3 stress error stalled at 1e-3.
  All degrees of a level share one mesh (geometry of the highest degree), so the P(k+1)
  level is the companion of the P(k) level's error estimate (:mod:`.runs`).
* Spectral: fixed grids, each the estimate's richer grid of the one before
  (:func:`~fem_hopper.spectral.solver.richer_grid`: 3 more Chebyshev nodes, 6 or more
  Fourier pairs; ``(N0 + 3 l, 1)`` when the section is axisymmetric), so every level's
  estimate is the next level's solve and the finest level's is the reference; or, with
  an explicit step, ``(N0 + dN l, M0 + dM l)``.  The adaptive choice is off.  The
  coarsest level's Newton starts from the generic guess (``spectral.guess =
  "generic"``), so that on a cone the spectral solver really solves instead of taking
  the radial solution as its answer; every finer level starts from the one before,
  exactly as the solver's estimate starts its richer grid.
"""

import copy

from ..scene import Scene

__all__ = ["Level", "fe_ladder", "spectral_ladder", "variant", "predicted_seconds", "ladder_name",
           "resolution_text", "by_ladder"]

# h = 0.0707, 0.05, 0.0354, 0.025: on the p = 20 square every level is a real refinement
# (cells x1.7-1.9 per level); h = 0.2 and 0.1 gave almost the same mesh there (83 and 106
# cells of the symmetry sector: the wall pieces and the curvature sizing set the size,
# not h), so the old coarse levels measured nothing
FE_RATIO = 2.0 ** 0.5
FE_COARSEST = 0.05 * FE_RATIO
CURVATURE_H = 0.2
# the chain (11, 13), (14, 25), (17, 37), (20, 49), reference (23, 61), its estimate (26, 77):
# from (14, 21) the reference's own estimate on (29, 93) alone cost 40 s of SuperLU
SPECTRAL_START = (11, 13)
AXISYMMETRIC_START = 8


def ladder_name(method, degree):
    """``"fe P2"`` or ``"spectral"``: the one name of a ladder in tables, plots and logs."""
    return f"fe P{degree}" if method == "fe" else method


def resolution_text(method, resolution):
    """``"h=0.05"`` or ``"N=14, M=21"``."""
    return f"h={resolution:.4g}" if method == "fe" else "N={}, M={}".format(*resolution)


def by_ladder(rows):
    """Rows (or rates) grouped by ladder ``(method, degree)``, in order of appearance."""
    out = {}
    for r in rows:
        out.setdefault((r["method"], r["degree"]), []).append(r)
    return out


def variant(scene, **tables):
    """A copy of ``scene`` with keys replaced, e.g. ``variant(s, fe={"degree": 2})``.

    Without a ``hopper`` table the copy shares the scene's cross-section object (and so
    its cached planar outline and symmetry): every level of a study would otherwise
    rebuild the outline of the same shape (19 times on the square study, 3 s).
    """
    data = copy.deepcopy(scene.data)
    for table, keys in tables.items():
        data[table].update(keys)
    out = Scene(data, scene.base_dir)
    if "hopper" not in tables:
        out._section = scene._section
    return out


class Level:
    """One solve of a ladder.

    Attributes:
        method, degree: ``"fe"`` with its degree, or ``"spectral"`` (degree None).
        level: index in its ladder (0 = coarsest).
        resolution: ``mesh_size`` (FE) or ``[n_theta, n_phi]`` (spectral).
        size: a cost measure (``h^-2`` or ``N M``) to extrapolate run times.
        refinement: FE only, ``CURVATURE_H / h`` (scales ``fe.curvature_points``).
    """

    def __init__(self, method, degree, level, resolution, size, refinement=None):
        self.method, self.degree, self.level = method, degree, level
        self.resolution, self.size, self.refinement = resolution, size, refinement

    @property
    def ladder(self):
        return (self.method, self.degree)

    def label(self):
        return f"{ladder_name(self.method, self.degree)} {resolution_text(self.method, self.resolution)}"

    def scene(self, scene):
        """The scene of this level."""
        if self.method == "fe":
            fe = scene.data["fe"]
            refinement = 1.0 if self.refinement is None else self.refinement
            return variant(scene, solver={"method": "fe"},
                           fe={"degree": self.degree, "mesh_size": self.resolution, "target_error": 0.0,
                               "curvature_points": int(round(fe["curvature_points"] * refinement))})
        N, M = self.resolution
        return variant(scene, solver={"method": "spectral"},
                       spectral={"n_theta": N, "n_phi": M, "guess": "generic"})


def fe_ladder(degree, levels, coarsest=FE_COARSEST, ratio=FE_RATIO, curvature_h=CURVATURE_H):
    """``h = coarsest ratio^-l``, ``fe.curvature_points`` times ``curvature_h / h``."""
    sizes = [coarsest * ratio**-l for l in range(levels)]
    return [Level("fe", degree, l, h, h ** -2, curvature_h / h) for l, h in enumerate(sizes)]


def spectral_ladder(scene, levels, start=None, step=None):
    """Grids above the solver's minimum grid for the scene (:func:`minimum_grid`): each
    the :func:`richer_grid` of the one before, or with ``step`` a fixed step."""
    from ..spectral.scene import minimum_grid
    from ..spectral.solver import richer_grid

    s = scene.data["spectral"]
    n_min, m_min = minimum_grid(scene.shape(), scene.material(), scene.mu_w, scene.gravity(),
                                s["symmetry"], s["phi_stretch"], s["theta_stretch"])
    axisymmetric = m_min == 1  # one Fourier node
    if axisymmetric:
        grid = [max(n_min, start[0] if start else AXISYMMETRIC_START), 1]
    else:
        N0, M0 = start or SPECTRAL_START
        grid = [max(N0, n_min), max(M0, m_min)]
        grid[1] += 1 - grid[1] % 2
    out = []
    for l in range(levels):
        out.append(Level("spectral", None, l, list(grid), grid[0] * grid[1]))
        if step:
            grid = [grid[0] + step[0], 1 if axisymmetric else grid[1] + step[1]]
        else:
            grid = list(richer_grid(*grid, axisymmetric))
    return out


def predicted_seconds(level, done):
    """Seconds the solve of ``level`` should take, from the ladders solved so far.

    Same ladder: the previous level's time scaled with the cost measure (``h^-2.5``-like
    growth for FE with a direct solver, ``(N M)^1.5`` for the spectral LU); an unstarted
    ladder: the mean of the first levels of the others (None when nothing is known).
    """
    same = [r for r in done if (r["method"], r["degree"]) == level.ladder and "seconds" in r]
    if same:
        last = same[-1]
        # compilation is once per degree and law: it does not grow with the level
        seconds = last["seconds"] - (last.get("compile_seconds") or 0.0)
        return seconds * (level.size / last["size"]) ** (1.25 if level.method == "fe" else 1.5)
    firsts = [r["seconds"] for r in done if r["level"] == 0 and "seconds" in r]
    return sum(firsts) / len(firsts) if firsts else None

