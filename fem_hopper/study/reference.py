"""The reference of a study: the most accurate solution the scene admits.

* a vertical right cone: the radial solution (its own doubled-grid estimate is ~1e-13,
  ``bench/results/converge.json``);
* a smooth star-shaped section with a spectral ladder: the finest level's estimate grid
  (:meth:`~.runs.SpectralChain.reference`, solved once for both);
* a smooth star-shaped section (``pnorm`` with an even integer ``p``, whose wall is
  analytic; a tilted cone): the spectral solution on the grid beyond the ladder's
  finest (:func:`~fem_hopper.spectral.solver.richer_grid`), started from the finest
  spectral level, where the convergence is geometric (docs/equations.md section 8.1);
* otherwise (the C1 nozzle, CAD outlines with corners): an adaptive FE solution of the
  highest degree (P3) with a target ten times below the smallest estimate of the ladder.

Each reference brings its own error estimate (its ``info["accuracy"]``), which the
study prints beside it and compares with the errors of the finest level:
:func:`clearly_better` says whether the reference can measure them.
"""

from ..errors import InputError
from ..solve import solve
from .plan import variant

__all__ = ["reference_kind", "solve_reference", "clearly_better", "MARGIN"]

# The reference must be this factor more accurate than the study's smallest error for
# that error to be a measurement (a reference error e_r moves an error e by at most e_r).
MARGIN = 0.3


def reference_kind(scene):
    """``"radial"``, ``"spectral"`` or ``"fe"`` for ``scene`` (see the module docstring)."""
    hopper = scene.data["hopper"]
    if scene.is_vertical_cone:
        return "radial"
    if hopper["shape"] == "cone":
        return "spectral"
    if hopper["shape"] == "pnorm" and float(hopper["p"]).is_integer() and int(hopper["p"]) % 2 == 0:
        return "spectral"
    return "fe"


def solve_reference(scene, kind, finest_grid=None, start=None, fe_target=None, degree=3):
    """Solve the reference of ``kind``.

    Args:
        finest_grid: the finest spectral grid of the ladder (``[N, M]``), for ``spectral``.
        start: the solution on ``finest_grid`` to start Newton from (optional).
        fe_target: ``fe.target_error`` of an FE reference.
        degree: FE degree of an FE reference.

    Returns:
        ``(solution, description, estimate)``: ``estimate`` the reference's own relative
        error estimate per quantity (``P, v, wall_max, flow_rate``; the radial one's flow
        rate against the radial solution on twice its grid, as its estimate does the rest).
    """
    flow_rate = None
    if kind == "radial":
        from ..radial import solve_radial

        sol = solve(scene, "radial")
        description = f"radial collocation, n = {sol.info['n']}"
        # the radial estimate (twice the grid) has no flow rate: the same comparison here
        twice = solve_radial(scene.material(), scene.section().cone_half_angle, scene.mu_w,
                             n=2 * sol.info["n"])
        flow_rate = abs(sol.flow_rate() - twice.flow_rate()) / abs(twice.flow_rate())
    elif kind == "spectral":
        from ..spectral import solve_scene as solve_spectral_scene
        from ..spectral.solver import richer_grid

        if finest_grid is None:
            raise InputError("converge: a spectral reference needs the spectral ladder's grids")
        # the estimate's step beyond the finest level: a fixed factor more accurate
        N, M = richer_grid(*finest_grid, finest_grid[1] == 1)
        sol = solve_spectral_scene(variant(scene, spectral={"n_theta": N, "n_phi": M}), initial=start)
        description = f"spectral ({N}, {M})"
    elif kind == "fe":
        sol = solve(variant(scene, fe={"degree": degree, "target_error": fe_target}), "fe")
        description = (f"fe P{degree} adaptive, target {fe_target:.2g}, {sol.info['dofs']} dofs"
                       + ("" if sol.info["accuracy"]["resolved"] else " (target not met)"))
    else:  # pragma: no cover - kinds come from reference_kind
        raise ValueError(kind)
    acc = sol.info.get("accuracy") or {}
    estimate = {q: (float(acc[q]) if q in acc else None) for q in ("P", "v", "wall_max", "flow_rate")}
    if flow_rate is not None:
        estimate["flow_rate"] = flow_rate
    return sol, description, estimate


def clearly_better(estimate, rows, quantities):
    """Quantities for which the reference is not clearly more accurate than the finest level.

    Returns:
        dict quantity -> ``(reference estimate, smallest error of the study)`` for every
        quantity where ``estimate > MARGIN * smallest error`` (empty: the reference is fine).
    """
    doubtful = {}
    for q in quantities:
        e_ref = estimate.get(q)
        errs = [r["errors"][q] for r in rows if r.get("errors")]
        if e_ref is None or not errs:
            continue
        smallest = min(errs)
        if e_ref > MARGIN * smallest:
            doubtful[q] = (e_ref, smallest)
    return doubtful
