"""The reference of a study: the most accurate solution the scene admits.

* a vertical right cone: the radial solution (its own doubled-grid estimate is ~1e-13,
  ``bench/results/converge.json``);
* a smooth star-shaped section with a spectral ladder: the finest level's estimate grid
  (:meth:`~.runs.SpectralChain.reference`, solved once for both);
* a smooth star-shaped section (``pnorm`` with an even integer ``p``, whose wall is
  analytic; a tilted cone): the spectral solution on the grid beyond the ladder's
  finest (:func:`~fem_hopper.spectral.solver.richer_grid`), started from the finest
  spectral level, where the convergence is geometric (docs/equations.md section 8.1);
* otherwise (the C1 nozzle, CAD outlines with corners, sections that are not
  star-shaped such as ``meshes/l_shape.dxf``): the FE solution one level finer than the
  ladder (:func:`fe_reference_level`: the highest degree at ``h_finest / ratio``), on its
  own mesh, with its own P(k+1) estimate.  A fixed finer level, not an adaptive solve to a
  target: its cost is one predictable level, and on an outline with a re-entrant corner
  (whose stress is singular) an adaptive target below the ladder's errors may never be
  met.  Whether it is more accurate than the ladder is then measured, not assumed.
  When that solve fails (a Newton or estimate solve that does not converge on the
  finer mesh), the reference is the Richardson extrapolation of the ladder's two finest
  levels of the highest degree k (:func:`richardson`, at the L2 rate ``h^k`` of
  docs/equations.md section 8.2, with the mesh ratio the dofs say), whose estimated
  error is the size of its correction.

Each reference brings its own error estimate (its ``info["accuracy"]``), which the
study prints beside it and compares with the errors of the finest level:
:func:`clearly_better` says whether the reference can measure them; a quantity the
reference has no estimate of (an FE reference's flow rate) is listed too, since nothing
then says it can.
"""

from ..errors import InputError
from ..solve import solve
from .plan import fe_ladder, variant

__all__ = ["reference_kind", "solve_reference", "fe_reference_level", "richardson", "clearly_better",
           "MARGIN"]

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


def fe_reference_level(degree, levels, coarsest, ratio, curvature_h):
    """The FE reference's :class:`~.plan.Level`: level ``levels`` (one past the finest) of
    the ladder of ``degree``, so its mesh and curvature sizing follow the ladder's rule."""
    return fe_ladder(degree, levels + 1, coarsest, ratio, curvature_h)[-1]


def solve_reference(scene, kind, finest_grid=None, start=None, fe_level=None, fe_runs=None):
    """Solve the reference of ``kind``.

    Args:
        finest_grid: the finest spectral grid of the ladder (``[N, M]``), for ``spectral``.
        start: the solution on ``finest_grid`` to start Newton from (optional).
        fe_level: the :class:`~.plan.Level` of an FE reference (:func:`fe_reference_level`).
        fe_runs: the :class:`~.runs.FELevels` that solves it (its mesh and estimate).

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
        if fe_level is None or fe_runs is None:
            raise InputError("converge: an FE reference needs its level and its solver")
        sol = fe_runs.solve(fe_level, scene)[0]
        description = (f"fe P{fe_level.degree} h={fe_level.resolution:.4g}, one level finer "
                       f"than the ladder, {sol.info['dofs']} dofs")
    else:  # pragma: no cover - kinds come from reference_kind
        raise ValueError(kind)
    acc = sol.info.get("accuracy") or {}
    estimate = {q: (float(acc[q]) if q in acc else None) for q in ("P", "v", "wall_max", "flow_rate")}
    if flow_rate is not None:
        estimate["flow_rate"] = flow_rate
    return sol, description, estimate


def richardson(coarse, fine, ratio, rate, weights):
    """Richardson extrapolation of two levels' samples, with its estimated error.

    Args:
        coarse, fine: :meth:`~.measure.Sampler.samples` of the levels ``h`` and ``h / ratio``.
        rate: the assumed order ``p`` of ``error ~ h^p`` (every quantity the same).
        weights: the quadrature weights of the samples (:attr:`~.measure.Sampler.quadrature`).

    Returns:
        ``(samples, estimate)``: ``fine + (fine - coarse) / (ratio^p - 1)`` for every
        sampled quantity, and per quantity the relative size of that correction, the usual
        (and, away from the asymptotic regime, optimistic) measure of the extrapolation's
        own error: it is the finest level's error if the rate held exactly.
    """
    from ..spectral.accuracy import sample_differences

    c = 1.0 / (ratio ** rate - 1.0)
    samples = {k: fine[k] + c * (fine[k] - coarse[k]) for k in fine}
    return samples, sample_differences(fine, samples, weights)


def clearly_better(estimate, rows, quantities):
    """Quantities for which the reference is not clearly more accurate than the finest level.

    Returns:
        dict quantity -> ``(reference estimate, smallest error of the study)`` for every
        quantity where ``estimate > MARGIN * smallest error``, or where the reference has
        no estimate (``None``: nothing says it is more accurate); empty: the reference is fine.
    """
    doubtful = {}
    for q in quantities:
        e_ref = estimate.get(q)
        errs = [r["errors"][q] for r in rows if r.get("errors")]
        if not errs:
            continue
        smallest = min(errs)
        if e_ref is None or e_ref > MARGIN * smallest:
            doubtful[q] = (e_ref, smallest)
    return doubtful
