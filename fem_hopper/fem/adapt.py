"""Adaptive mesh sizes from the error indicator, for gmsh to remesh the exact geometry.

Rule (equidistribution).  The indicator ``eta_K^2`` of :mod:`.estimate` sums relative
squared errors, so the target is ``sum_K eta_K^2 <= target^2``.  With ``n`` cells the
share of one cell is ``target^2 / n``; a cell's indicator behaves like ``h_K^(2 s)``
with ``s = k + 1`` (an L2 error of order ``h^k`` over an area ``h^2``: the rate
``docs/equations.md`` states for smooth solutions; where the true local rate is lower
the next cycle simply refines again), so the size that meets its share is
``h_K (target / (sqrt(n) eta_K))^(1/s)``, taken with a safety factor, limited to a
refinement by 4 and a coarsening by 2 per cycle (the indicator is a model, not a
law, far from its share) and never above the scene's ``mesh_size``.  The exponent is
milder than the model's own: a region remeshed with the edge ``f h_K`` holds ``f^-2``
cells, so the model asks for ``1/k``.  Measured with ``1/k`` (2026-12-24, one-off runs
of ``bench/bench_accuracy.py --cases cone / square`` and of the default slot scene with
this exponent edited in place; no option reproduces them), every case took as many
cycles and more dofs: the MN cone at P3 and
1e-6 3 cycles, 338 321 dofs instead of 257 441 (its second cycle 1.02e-6 instead of
1.74e-6, still short of the target); the p = 20 square 40 661 / 70 991 dofs (VM / MN)
instead of 36 041 / 58 691, both in 2 cycles; the default slot 60 551 instead of 55 541,
both in 6.

The new sizes live at the old cells' midpoints; gmsh asks for sizes at points of the
exact outline and the interior through its size callback (:func:`size_map`), answered
by the smallest size among the nearest old cells, so walls and corners are remeshed
on the true curves (``fem_hopper.geometry.mesh``).

Where an unmet estimate sits (:func:`error_at_junctions`).  When three cycles do not
reduce the estimate, or the budget stops the run (:mod:`.cycle`), the reason names
where the error is, if most of it is at the junctions of the outline's pieces: at sharp corners (the
chamfered square's eight 135 deg corners hold 99 % of the indicator when its P2 run
stalls, ``tests/test_fe_accuracy.py``; P next to a corner grows as the mesh there is
refined: 0.488, 0.499, 0.522 at 3e-4 from it for h = 0.06, 0.03, 0.015, one-off runs
2026-12-24) or at joints where only the curvature jumps (the nozzle's flat walls meeting
its small circle: offset 2 at P2 and a 30 000-dof budget, 57 % within 5 % of the
outline's size of such joints; row ``nozzle offset=2.0`` of
``bench/results/hard_cases_sections.md``).  The fields are not
smooth there, which no mesh of the P(k) spaces resolves at the rate the rule assumes.

Probes (:func:`probe_sizes`).  The values a scene reports at its probes are pointwise
quantities: a probe whose estimated error misses the target has the cells around it
(a ball of :data:`PROBE_BALL` of its cell's size) refined at the interior pointwise rate
``h^(k+1)`` of smooth least-squares solutions, and at least halved
(:data:`PROBE_REFINE`).  The L2 rule alone leaves them: on the p = 20 square (von
Mises, P3) the first cycle's L2 estimate of P is 3.3e-5 and its worst probe estimate
1.6e-4 (``bench/bench_accuracy.py``'s cycle table).
"""

from dataclasses import dataclass

import numpy as np

from .. import compat
from .forms import N_FIELDS

__all__ = ["error_at_junctions", "JUNCTION_RADIUS", "cell_geometry", "cell_size_function", "gathered_cells", "refined_sizes",
           "halved_sizes", "size_map", "axis_sizes", "probe_sizes", "predicted_cells", "budgeted_sizes", "Refinement",
           "uniform_mesh_estimate", "PROBE_BALL", "PROBE_REFINE", "BUDGET_SHARE", "MIN_GROWTH",
           "capped_sizes", "RATIO_RANGE", "RATIO_BASE"]

_SAFETY = 0.7
#: A refinement whose mesh the budget cannot hold is cut to a predicted this share of
#: ``fe.max_dofs``.  The cell count is a model (:func:`predicted_cells`, calibrated by
#: the last mesh: :func:`budgeted_sizes`) that gmsh's graded meshes still exceed: the
#: nozzle at offset 2 (P2, budget 30 000; ``bench/bench_budget_cut.py``) cut to a
#: predicted 25 500 dofs came out with 28 521 (a mesh beyond the budget is cut again:
#: :mod:`.cycle`) ...
BUDGET_SHARE = 0.85
#: ... when that mesh still has at least this many times the present cells
MIN_GROWTH = 1.25
#: The range of the calibration of the cell model by the last mesh (:func:`budgeted_sizes`)
RATIO_RANGE = (0.5, 4.0)
#: ... which a mesh calibrates only when the model added this share of its cells (a
#: mesh that adds fewer says nothing of gmsh's grading: the calibration it was planned
#: with stands)
RATIO_BASE = 0.05
_MAX_REFINE = 4.0
_MAX_COARSEN = 2.0
#: Radius, in sizes of the probe's cell, of the ball refined around a probe that misses
PROBE_BALL = 3.0
#: ... and the largest ratio of new to old edge length in it
PROBE_REFINE = 0.5


#: Cells whose midpoints lie this close (a fraction of the outline's size) to a junction
#: of its pieces count as "at" the junction in :func:`error_at_junctions`.
JUNCTION_RADIUS = 0.05
#: ... and an unmet estimate is located there when that share of the indicator is.
JUNCTION_SHARE = 0.5


def error_at_junctions(points, indicator, outline, stalled):
    """Where an unmet estimate sits: ``(record, words)`` or ``(None, "")``.

    Args:
        points, indicator: the cells' midpoints and ``eta_K^2`` (gathered).
        outline: the :class:`~fem_hopper.geometry.outline.PlanarOutline` meshed.
        stalled: the estimate stopped falling under refinement (the words say so).

    Returns:
        ``record``: ``{"share", "radius", "corners", "joints"}`` (the indicator's share
        within ``radius`` of the outline's sharp corners and other piece joints) when
        the share is at least :data:`JUNCTION_SHARE` and those neighbourhoods cover at
        most that share of the wall; ``words``: the same for a message.
    """
    corners = [np.asarray(c, dtype=float) for c, _ in outline.corners()]
    starts = [np.asarray(piece.start, dtype=float) for piece in outline.pieces] if len(outline.pieces) > 1 else []
    radius = JUNCTION_RADIUS * outline.size
    joints = [q for q in starts if all(np.linalg.norm(q - c) > 1e-9 * outline.size for c in corners)]
    junctions = corners + joints
    total = float(np.sum(indicator))
    if not junctions or total <= 0.0 or len(points) == 0:
        return None, ""

    def near(x):
        gaps = np.linalg.norm(x[:, None, :] - np.array(junctions)[None, :, :], axis=2)
        return np.min(gaps, axis=1) <= radius

    # Junctions whose neighbourhoods cover most of the wall (a polyline of many short
    # pieces: every vertex a joint) locate nothing.
    if np.mean(near(np.asarray(outline.boundary_points(400), dtype=float))) > JUNCTION_SHARE:
        return None, ""
    share = float(np.sum(indicator[near(points)])) / total
    if share < JUNCTION_SHARE:
        return None, ""
    which = [f"{len(corners)} sharp corner(s)"] if corners else []
    which += [f"{len(joints)} joint(s) between its pieces"] if joints else []
    words = (f"; {share:.0%} of the estimated error sits within {radius:.2g} of the outline's "
             f"{' and '.join(which)}, where the fields are not smooth"
             + (" and refining does not reduce it" if stalled else "")
             + (" (with wall friction a sharp corner can make them singular: give the "
                "corners their real radius, hopper.corner_radius)" if corners else ""))
    return {"share": share, "radius": radius, "corners": len(corners), "joints": len(joints)}, words


def _vertices(mesh, n_cells=None):
    nodes = compat.cell_geometry_nodes(mesh)[:n_cells]
    return mesh.geometry.x[:, :2][nodes[:, :3]]


def _longest_edges(vert):
    return np.linalg.norm(vert - np.roll(vert, 1, axis=1), axis=2).max(axis=1)


def cell_geometry(mesh):
    """Midpoints ``(n, 2)`` and longest vertex-edge lengths of the owned cells."""
    vert = _vertices(mesh, compat.owned_cells(mesh))
    return vert.mean(axis=1), _longest_edges(vert)


def cell_size_function(mesh):
    """The longest vertex edge of each cell as a DG0 function (owned and ghost cells alike,
    so a parallel run weighs every facet as the serial one does)."""
    import dolfinx

    space = compat.function_space(mesh, compat.dg0_element(mesh))
    size = dolfinx.fem.Function(space)
    size.x.array[compat.dofmap_array(space)[:, 0]] = _longest_edges(_vertices(mesh))
    return size


def gathered_cells(mesh, *indicators):
    """Midpoints, sizes and the given per-cell arrays of all cells, on every rank."""
    mid, h = cell_geometry(mesh)
    comm = mesh.comm
    return [np.concatenate(comm.allgather(a)) for a in (mid, h) + indicators]


@dataclass
class Refinement:
    """The sizes of the next mesh, cut to the budget where they must be.

    Attributes:
        points, h: the present cells' midpoints and edge lengths (gathered).
        h_new: the edge lengths the indicators ask for at them.
        dofs_per_cell: the present mesh's dofs per cell.
        max_dofs: the budget.
        limit: words naming it (``fe.max_dofs = N``, or the memory).
        sizes: the lengths the next mesh is made with (``h_new``, or cut).
        model_cells: :func:`predicted_cells` of ``sizes``, the model's count.
        asked: the dofs ``h_new`` would need (calibrated), when they were cut; else None.
        calibration: the ratio the prediction was calibrated with (:func:`budgeted_sizes`).
    """

    points: np.ndarray
    h: np.ndarray
    h_new: np.ndarray
    dofs_per_cell: float
    max_dofs: int
    limit: str
    sizes: np.ndarray
    model_cells: float
    asked: float = None
    calibration: float = 1.0

    def size_map(self):
        """The ``f(X, Y) -> size`` gmsh meshes with (:func:`size_map`)."""
        return size_map(self.points, self.sizes)

    def fits(self, meshed_cells):
        """Whether a mesh of ``meshed_cells`` cells holds the budget."""
        return meshed_cells * self.dofs_per_cell <= self.max_dofs

    def ratio(self, meshed_cells):
        """The cells gmsh added to the present mesh's, over those the model added, in
        the mesh it made from :attr:`sizes` (:attr:`calibration` when the model added
        almost none, :data:`RATIO_BASE`; :func:`budgeted_sizes` clips it to
        :data:`RATIO_RANGE`)."""
        added = self.model_cells - len(self.h)
        if added < RATIO_BASE * len(self.h):
            return self.calibration
        return (meshed_cells - len(self.h)) / added

    def recut(self, meshed_cells):
        """The sizes cut again after gmsh meshed these with ``meshed_cells`` cells,
        beyond the budget: :func:`budgeted_sizes` calibrated by :meth:`ratio`."""
        return budgeted_sizes(self.points, self.h, self.h_new, self.dofs_per_cell,
                              self.max_dofs, self.ratio(meshed_cells), self.limit)


def budgeted_sizes(points, h, h_new, dofs_per_cell, max_dofs, ratio=1.0, limit=None):
    """The sizes of the next mesh within the budget ``max_dofs``.

    The new edge lengths ``h_new`` at the cells ``(points, h)`` when their mesh fits;
    when it does not, the lengths ``min(s h_new, h)`` with the one factor ``s > 1`` that
    makes a mesh of :data:`BUDGET_SHARE` of the budget, provided that still refines (at
    least :data:`MIN_GROWTH` times the present cells): the cells the indicator asks to
    refine most are refined, nothing is coarsened, and the budget is spent before the
    run stops on it.

    Args:
        ratio: the cells gmsh added over those the model added in the last mesh it
            made from sizes (:meth:`Refinement.ratio`): the cell count is a model that
            graded meshes exceed (the nozzle at offset 2, ``bench/bench_budget_cut.py``: from
            269 cells, 694 predicted and 961 meshed, 1.63 times the cells the model added;
            from 961, the cut calibrated by that planned 1110 and gmsh meshed 1347, 2.6
            times), by more cells the more
            the sizes change (gmsh grades the jumps), so each prediction scales the cells
            it adds by the last one's miss.
        limit: words naming the budget in the reasons (default ``fe.max_dofs = N``).

    Returns:
        ``(Refinement, None)``, or ``(None, why not)``.
    """
    h, h_new = np.asarray(h, dtype=float), np.asarray(h_new, dtype=float)
    ratio = float(np.clip(ratio, *RATIO_RANGE))
    cells = predicted_cells(h, h_new)
    predicted = (len(h) + ratio * max(cells - len(h), 0.0)) * dofs_per_cell
    limit = f"fe.max_dofs = {max_dofs}" if limit is None else limit
    common = dict(points=points, h=h, h_new=h_new, dofs_per_cell=dofs_per_cell, max_dofs=max_dofs,
                  limit=limit, calibration=ratio)
    if predicted <= max_dofs:
        return Refinement(sizes=h_new, model_cells=cells, **common), None
    allowed = BUDGET_SHARE * max_dofs / dofs_per_cell
    if allowed < MIN_GROWTH * len(h):
        return None, f"the next mesh would need about {predicted:.3g} dofs > {limit}"
    sizes = capped_sizes(h, h_new, len(h) + (allowed - len(h)) / ratio)  # the model's cells
    return Refinement(sizes=sizes, model_cells=predicted_cells(h, sizes), asked=predicted,
                      **common), None


def capped_sizes(h, h_new, cells):
    """``min(s h_new, h)`` with the factor ``s >= 1`` whose mesh has ``cells`` cells
    (:func:`predicted_cells`; ``cells`` between ``len(h)`` and the cells of ``h_new``)."""
    h, h_new = np.asarray(h, dtype=float), np.asarray(h_new, dtype=float)
    low, high = 0.0, max(np.log(np.max(h / h_new)), 0.0) + 1e-12
    for _ in range(60):  # bisection on log s: the cell count falls as s grows
        mid = 0.5 * (low + high)
        if predicted_cells(h, np.minimum(np.exp(mid) * h_new, h)) > cells:
            low = mid
        else:
            high = mid
    return np.minimum(np.exp(high) * h_new, h)


def halved_sizes(mesh, max_size, dofs_per_cell, max_dofs, ratio=1.0, limit=None):
    """:func:`budgeted_sizes` halving every cell of ``mesh`` (the refinement of a mesh
    on which no error estimate could be computed: no indicator says where to refine);
    ``(Refinement, why not)``."""
    points, h = gathered_cells(mesh)
    return budgeted_sizes(points, h, np.minimum(0.5 * h, max_size), dofs_per_cell, max_dofs, ratio,
                          limit)


def refined_sizes(indicator, h, degree, target, max_size, wall_indicator=None, wall_target=None):
    """New edge lengths at the old cells (see the module docstring).

    Args:
        indicator: ``eta_K^2`` per cell (all cells of the mesh, gathered).
        h: the cells' edge lengths.
        degree: polynomial degree ``k``.
        target: relative accuracy asked for.
        max_size: the largest edge length allowed.
        wall_indicator: squared relative pointwise wall-stress error per cell (0 off
            the wall): the peak wall stress is a pointwise quantity, so each wall cell
            must meet ``target`` itself (no equidistribution), at the pointwise rate
            ``h^(k-1)`` measured for the wall traction of this least-squares method (with
            plain L2 wall terms, a model); its target is ``wall_target`` (default ``target``).
    """
    wall_target = target if wall_target is None else wall_target
    eta = np.sqrt(np.maximum(np.asarray(indicator, dtype=float), 0.0))
    share = _SAFETY * target / np.sqrt(len(eta))
    factor = (share / np.maximum(eta, 1e-300)) ** (1.0 / (degree + 1))
    if wall_indicator is not None and np.isfinite(wall_target):
        wall = np.sqrt(np.maximum(np.asarray(wall_indicator, dtype=float), 0.0))
        on_wall = wall > 0
        factor[on_wall] = np.minimum(
            factor[on_wall], (_SAFETY * wall_target / wall[on_wall]) ** (1.0 / max(degree - 1, 1)))
    factor = np.clip(factor, 1.0 / _MAX_REFINE, _MAX_COARSEN)
    return np.minimum(h * factor, max_size)


def axis_sizes(points, axis_size, grading=None):
    """Edge lengths graded from ``axis_size`` at the axis (default: the meshes' grading,
    :data:`fem_hopper.geometry.mesh.GRADING`):
    where the axis is a corner of the sector, the sizes the first mesh had there are
    kept through the cycles (the L2 indicator alone would coarsen them)."""
    from ..geometry.mesh import GRADING

    points = np.asarray(points, dtype=float)
    grading = GRADING if grading is None else grading
    return float(axis_size) + grading * np.hypot(points[:, 0], points[:, 1])


def probe_sizes(points, h, probes, errors, degree, target):
    """Edge lengths that the probes missing ``target`` ask for (``inf`` elsewhere).

    Args:
        points, h: the cells' midpoints and edge lengths (gathered, in the meshed domain).
        probes: ``(n, 2)`` probe points mapped into the meshed domain.
        errors: the estimated relative error at each probe (the larger of P and v).
        degree: polynomial degree ``k``.
        target: the accuracy asked for.
    """
    points, h = np.asarray(points, dtype=float), np.asarray(h, dtype=float)
    sizes = np.full(len(h), np.inf)
    for (X, Y), error in zip(np.asarray(probes, dtype=float).reshape(-1, 2), errors):
        if not error > target:
            continue
        distance = np.hypot(points[:, 0] - X, points[:, 1] - Y)
        ball = distance <= PROBE_BALL * h[np.argmin(distance)]
        # at least halved: a probe's error answers to its whole neighbourhood, and the rate
        # model alone barely refines near the target (a factor 0.86 at 1.1x the target),
        # so a probe just above it could stay there cycle after cycle
        factor = min(max((_SAFETY * target / error) ** (1.0 / (degree + 1)), 1.0 / _MAX_REFINE),
                     PROBE_REFINE)
        sizes[ball] = np.minimum(sizes[ball], factor * h[ball])
    return sizes


def predicted_cells(h_old, h_new):
    """Cells of the remeshed domain: each old cell becomes ``(h_old/h_new)^2`` cells."""
    return float(np.sum((np.asarray(h_old) / np.asarray(h_new)) ** 2))


def size_map(points, sizes, neighbours=4):
    """``f(X, Y) -> size``: the smallest new size among the nearest old cell midpoints."""
    from scipy.spatial import cKDTree

    tree = cKDTree(np.asarray(points, dtype=float))
    sizes = np.asarray(sizes, dtype=float)
    k = min(int(neighbours), len(sizes))

    def f(X, Y):
        _, idx = tree.query([X, Y], k=k)
        return float(np.min(sizes[np.atleast_1d(idx)]))

    return f


def uniform_mesh_estimate(area, mesh_size, degree, n_fields=N_FIELDS):
    """``(cells, dofs)`` of a mesh of edge length ``mesh_size`` over ``area``, before meshing.

    Equilateral cells of area ``sqrt(3)/4 h^2``; a P``k`` triangulation carries about
    ``k^2 / 2`` nodes per cell.  Refinement at corners and walls only adds cells, so
    this is a lower bound: a mesh it already puts beyond the budget is refused
    without asking gmsh to build it (``fe.mesh_size = 1e-6`` on a section of area 0.5
    is about 1e12 cells).
    """
    cells = float(area) / (0.25 * np.sqrt(3.0) * float(mesh_size) ** 2)
    return cells, n_fields * 0.5 * degree ** 2 * cells

