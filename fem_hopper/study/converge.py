"""Run a convergence study of one scene: the ladders, the reference, the errors and rates.

:func:`converge_scene` is what ``fem-hopper converge`` and the benchmarks call.  The
levels are run level by level across the ladders (every method's coarsest first), so a
``budget`` that cuts the study keeps a balanced one: a ladder stops when its next
level's predicted time would take the study past the budget.
"""

import time

from .. import progress
from ..errors import HopperError, InputError
from ..fem.options import DEGREES, geometry_order
from . import plan, reference, runs
from .bar import StudyProgress
from .measure import QUANTITIES, Sampler, fit_rates

__all__ = ["converge_scene", "admitted_methods"]

METHODS = ("fe", "spectral")


def admitted_methods(scene):
    """The ladder methods ``scene`` admits: FE always, spectral on star-shaped sections
    (a section that is not, such as an L-shape, is measured with a planar quadrature
    (:mod:`.quadrature`) against an FE reference)."""
    return ("fe", "spectral") if scene.is_star_shaped() else ("fe",)


def _check(scene, methods, degrees, levels, quantities):
    for m in methods:
        if m not in METHODS:
            raise InputError(f"--methods: {m!r}: expected fe or spectral")
        if m not in admitted_methods(scene):
            raise InputError(f"--methods: {m} does not apply to this scene")
    for k in degrees:
        if k not in DEGREES:
            raise InputError(f"--degrees: {k}: FE degrees are " + ", ".join(map(str, DEGREES)))
    if levels < 2:
        raise InputError(f"--levels = {levels}: a ladder needs at least 2 levels")
    for q in quantities:
        if q not in QUANTITIES:
            raise InputError(f"--quantities: {q!r}: expected some of {', '.join(QUANTITIES)}")


def _row(level, sol, seconds, warnings):
    info = sol.info
    acc = info.get("accuracy") or {}
    return {
        "method": level.method, "degree": level.degree, "level": level.level,
        "resolution": level.resolution, "size": level.size, "dofs": int(info["dofs"]),
        "mesh_seconds": info.get("mesh_seconds"), "compile_seconds": info.get("compile_seconds"),
        "solve_seconds": info.get("solve_seconds"), "seconds": seconds,
        "newton_iterations": info.get("newton_iterations"),
        "estimate": {q: (float(acc[q]) if q in acc else None) for q in QUANTITIES},
        "warnings": warnings,
    }


def converge_scene(scene, methods=None, degrees=(1, 2, 3), levels=4, budget=None,
                   quantities=QUANTITIES, quiet=False, fe_coarsest=plan.FE_COARSEST,
                   fe_ratio=plan.FE_RATIO, spectral_start=None, spectral_step=None, bar=None,
                   fe_curvature_h=plan.CURVATURE_H, fe_isoparametric=False):
    """Convergence study of ``scene``.

    Args:
        methods: ladder methods (default :func:`admitted_methods`).
        degrees: FE degrees, one ladder each.
        levels: length of every ladder.
        budget: seconds; a ladder stops before a level predicted to exceed it.
        quantities: subset of :data:`~.measure.QUANTITIES`.
        quiet: no progress bar.
        fe_coarsest, fe_ratio: the FE ladder ``h = fe_coarsest * fe_ratio**-level``.
        fe_curvature_h: the mesh size at which ``fe.curvature_points`` applies as given;
            a level of size ``h`` uses it times ``fe_curvature_h / h``.
        fe_isoparametric: every degree on its own mesh of its own geometry order, with
            its own estimate solve (:class:`~.runs.FELevels`), instead of one shared mesh.
        spectral_start, spectral_step: the spectral ladder's first grid and step.
        bar: the :class:`~.bar.StudyProgress` to report to (default: a new one, closed
            at the end; a given one is left open for the caller's closing lines).

    Returns:
        dict: ``scene`` (the resolved scene), ``reference`` (kind, description, estimate,
        seconds, ``doubtful``), ``rows`` (one per level solved, with ``errors``),
        ``skipped``, ``rates`` (:func:`~.measure.fit_rates`), ``seconds``.
    """
    t_start, cpu_start = time.perf_counter(), time.process_time()
    methods = tuple(methods or admitted_methods(scene))
    quantities = tuple(quantities)
    _check(scene, methods, degrees, levels, quantities)
    ladders = []
    if "fe" in methods:
        # highest degree first: its solution is the next (lower) degree's estimate companion
        ladders += [plan.fe_ladder(k, levels, fe_coarsest, fe_ratio, fe_curvature_h)
                    for k in sorted(set(degrees), reverse=True)]
    spectral = plan.spectral_ladder(scene, levels, spectral_start, spectral_step) \
        if ("spectral" in methods or reference.reference_kind(scene) == "spectral") else None
    if "spectral" in methods:
        ladders.append(spectral)
    sampler = Sampler(scene.section(), scene.data["output"]["wall_points"])
    fe_runs = runs.FELevels(degrees, fe_isoparametric) if "fe" in methods else None
    chain = runs.SpectralChain(scene, sampler)
    own_bar = bar is None
    bar = StudyProgress(quiet) if own_bar else bar
    was_quiet = progress.is_quiet()
    progress.set_quiet(True)  # the solvers' own lines would break the bar
    rows, samples, skipped, stopped = [], [], [], set()
    try:
        for l in range(levels):
            for j, ladder in enumerate(ladders):
                level = ladder[l]
                if level.ladder in stopped:
                    continue
                guess = plan.predicted_seconds(level, rows)
                elapsed = time.perf_counter() - t_start
                if budget is not None and guess is not None and elapsed + guess > budget:
                    stopped.add(level.ladder)
                    skipped.append({"level": level.label(), "reason":
                                    f"predicted {guess:.1f} s would exceed --budget {budget:g} s"})
                    continue
                bar.start(level.label(), _remaining(ladders, l, j, rows, stopped))
                t0, c0 = time.perf_counter(), time.process_time()
                try:
                    with progress.collected_warnings() as warnings:
                        if level.method == "fe":
                            sol = fe_runs.solve(level, scene)[0]
                        else:
                            sol = chain.solve_level(level)
                except HopperError as exc:
                    # a coarse level that does not converge ends its ladder, not the study
                    stopped.add(level.ladder)
                    skipped.append({"level": level.label(), "reason": " ".join(str(exc).split())})
                    bar.finish(time.perf_counter() - t0)
                    continue
                rows.append(_row(level, sol, time.perf_counter() - t0, list(warnings)))
                rows[-1]["cpu_seconds"] = time.process_time() - c0
                samples.append(sampler.samples(sol))
                if level.method == "spectral":
                    chain.keep(rows[-1], sol)
                del sol
                bar.finish(rows[-1]["seconds"])
            if fe_runs is not None:
                fe_runs.release()
        if not rows:
            raise InputError("converge: no level was solved: " + "; ".join(
                f"{s['level']}: {s['reason']}" for s in skipped))
        kind = reference.reference_kind(scene)
        bar.start(f"reference ({kind})", None)
        t0, c0 = time.perf_counter(), time.process_time()
        with progress.collected_warnings() as ref_warnings:
            if kind == "spectral" and chain.finest is not None:
                # the finest level's estimate grid: solved once, as its companion and as the reference
                ref, description, ref_estimate = chain.reference()
            else:
                chain.complete()
                fe_level = reference.fe_reference_level(max(degrees), levels, fe_coarsest, fe_ratio,
                                                        fe_curvature_h)
                try:
                    ref, description, ref_estimate = reference.solve_reference(
                        scene, kind, finest_grid=spectral[-1].resolution if spectral else None,
                        fe_level=fe_level, fe_runs=runs.FELevels((fe_level.degree,), fe_isoparametric))
                except HopperError as exc:
                    if kind != "fe":
                        raise
                    ref = None
                    kind, ref_samples, description, ref_estimate = _richardson_reference(
                        rows, samples, fe_level, sampler, exc)
        ref_seconds, ref_cpu = time.perf_counter() - t0, time.process_time() - c0
        bar.finish(ref_seconds)
        if ref is not None:
            ref_samples = sampler.samples(ref)
        del ref, chain
    finally:
        progress.set_quiet(was_quiet)
        if own_bar:
            bar.close()
    for row, s in zip(rows, samples):
        row["errors"] = {q: v for q, v in sampler.errors(s, ref_samples).items() if q in quantities}
    # the table's order: level by level, FE degrees upward, spectral last
    rows.sort(key=lambda r: (r["level"], r["method"] != "fe", r["degree"] or 0))
    doubtful = reference.clearly_better(ref_estimate, rows, quantities)
    return {
        "scene": scene.data, "methods": list(methods), "degrees": list(degrees), "levels": levels,
        "budget": budget, "quantities": list(quantities),
        "fe_geometry": ("isoparametric" if fe_isoparametric
                        else f"shared, order {geometry_order(max(degrees))}"),
        "reference": {"kind": kind, "description": description, "estimate": ref_estimate,
                      "seconds": ref_seconds, "cpu_seconds": ref_cpu, "warnings": list(ref_warnings),
                      "doubtful": {q: {"reference_estimate": e, "smallest_error": s}
                                   for q, (e, s) in doubtful.items()}},
        "rows": rows, "skipped": skipped, "rates": fit_rates(rows, quantities),
        "seconds": time.perf_counter() - t_start, "cpu_seconds": time.process_time() - cpu_start,
    }


def _richardson_reference(rows, samples, fe_level, sampler, failure):
    """The reference when the finer FE level fails: Richardson on the ladder of its degree.

    Returns ``(kind, samples, description, estimate)``; raises the ``failure`` again
    when that ladder has fewer than two levels or its last two meshes are alike
    (``sqrt`` of the dofs ratio below 1.2).
    """
    k = fe_level.degree
    top = sorted((i for i, r in enumerate(rows) if r["method"] == "fe" and r["degree"] == k),
                 key=lambda i: rows[i]["level"])
    if len(top) < 2:
        raise failure
    coarse, fine = top[-2], top[-1]
    # the refinement the meshes made, not the nominal h ratio: the corner and wall sizing
    # can leave two levels' meshes (nearly) alike, and extrapolating with the nominal
    # ratio then manufactures an error
    ratio = (rows[fine]["dofs"] / rows[coarse]["dofs"]) ** 0.5
    if ratio < 1.2:
        raise failure
    extrapolated, estimate = reference.richardson(samples[coarse], samples[fine], ratio, k,
                                                  sampler.quadrature[2])
    reason = " ".join(str(failure).split())
    description = (f"Richardson extrapolation (rate h^{k}, mesh ratio {ratio:.3g} from the dofs) of "
                   f"fe P{k} h={rows[coarse]['resolution']:.4g} and h={rows[fine]['resolution']:.4g}, "
                   f"whose own errors against it follow from its construction (the finer level "
                   f"h={fe_level.resolution:.4g} failed: {reason})")
    return "richardson", extrapolated, description, {q: float(v) for q, v in estimate.items()}


def _remaining(ladders, l, current, rows, stopped):
    """Predicted seconds of the level ``(l, ladders[current])`` and of every later one."""
    total = 0.0
    for j, ladder in enumerate(ladders):
        if ladder[0].ladder in stopped:
            continue
        for lev in ladder[l if j >= current else l + 1:]:
            guess = plan.predicted_seconds(lev, rows)
            if guess is None:
                return None
            total += guess
    return total
