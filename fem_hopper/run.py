"""The whole pipeline for one scene: solve every model asked for, write the results.

``fem-hopper run`` and the demos call :func:`run_scene`, so a demo reproduces exactly
what a user gets from the command line.

The two laws of ``output.compare_models`` share nothing until the results are written,
so with ``jobs >= 2`` (the command line's default on a machine of two cores or more, not
under ``mpirun``) von Mises is solved and sampled in a spawned worker process
(:mod:`fem_hopper.workers`) while this process solves Matsuoka-Nakai, the costlier law;
the worker returns plain data (:func:`fem_hopper.output.results.collect_law`), not its
solution.  Each process then runs half the cores' BLAS threads; the numbers are the
serial run's up to the linear algebra's rounding (``tests/test_run_jobs.py``).
"""

import os
import shutil
import time

from . import progress
from .parallel import alone, is_root
from .solve import resolve_method, solve

__all__ = ["run_scene"]


def run_scene(scene, out_dir, jobs=1):
    """Solve ``scene`` (both laws when ``output.compare_models``) and write ``out_dir``.

    Everything that can be checked without solving is checked first (the second law's
    scene, the probes against the section, the output folder), so an input error
    never costs a solve.

    Args:
        scene: the validated scene.
        out_dir: the results folder.
        jobs: processes for the two laws of ``compare_models`` (module docstring); 1
            solves them one after the other in this process.

    Returns:
        ``(solutions, files)``: dict model -> Solution of the laws solved in this process
        (with a worker, the other law's solution stays there: its results are in the
        folder), and the files written (rank 0).
    """
    from .output.folder import check_out_dir, clear_results
    from .output.results import LAGRANGE_FOLDER, write_collected, write_results

    summary_path = os.path.join(out_dir, "summary.json")
    model = scene["material"]["model"]
    scenes = {model: scene}
    if scene["output"]["compare_models"]:
        for m in ("vm", "mn"):
            if m != model:
                scenes[m] = scene.with_material(m)
    check_probes(scene)
    out = check_out_dir(out_dir)  # on every rank: all fail alike
    if is_root():
        # a failed or interrupted run must leave no older result looking like its own
        clear_results(out)
    # radial laws take milliseconds: a worker's start-up (about a second) would not pay
    costly = any(resolve_method(s) != "radial" for s in scenes.values())
    if len(scenes) > 1 and jobs >= 2 and alone() and costly:
        try:
            solutions, collected, lagrange, seconds, cpu_seconds = _solve_side_by_side(scenes, out_dir)
        except BaseException:  # an error or Ctrl-C: no hidden half of the FE files stays
            shutil.rmtree(os.path.join(out_dir, LAGRANGE_FOLDER), ignore_errors=True)
            raise
        files = write_collected(scene, collected, out_dir, seconds, cpu_seconds, lagrange)
    else:
        t0, cpu0 = time.perf_counter(), time.process_time()
        solutions = {}
        for m, s in scenes.items():
            progress.report(f"solving {m} ({scene['hopper']['shape']})")
            solutions[m] = solve(s)
        files = write_results(scene, solutions, out_dir, time.perf_counter() - t0,
                              time.process_time() - cpu0)
    progress.report(f"wrote {summary_path}")
    return solutions, files


def _solve_side_by_side(scenes, out_dir):
    """Matsuoka-Nakai here, von Mises in a worker (module docstring).

    Returns:
        ``(solutions, collected, lagrange, seconds, cpu_seconds)``: this process's
        solution, both laws' :func:`~fem_hopper.output.results.collect_law` records (the
        scene's own law first), the FE files' folder, and the wall seconds until the
        last law was solved and the CPU seconds of both solves.
    """
    from .output.results import collect_law, lagrange_folder
    from .workers import Worker, limited_threads, thread_share

    scene = next(iter(scenes.values()))
    here, there = "mn", "vm"
    lagrange = lagrange_folder(scene, out_dir, any(resolve_method(s) == "fe" for s in scenes.values()))
    progress.report(f"solving {here} and {there} ({scene['hopper']['shape']}) side by side")
    start, cpu0 = time.time(), time.process_time()
    task = (scenes[there].data, os.path.abspath(scenes[there].base_dir), lagrange)
    with Worker(_solve_law, (task,), "the von Mises solve", processes=2) as worker, \
            limited_threads(thread_share(2)):
        solution = solve(scenes[here])
        solved_here, cpu_here = time.time(), time.process_time() - cpu0
        collected = {here: collect_law(scene, here, solution, lagrange)}
        law, solved_there, cpu_there = worker.result()
    collected[there] = law
    return ({here: solution}, {m: collected[m] for m in scenes}, lagrange,
            max(solved_here, solved_there) - start, cpu_here + cpu_there)


def _solve_law(task):
    """In the worker: solve one law's scene and collect its results (the same record as
    the run's scene would give: only the law differs)."""
    from .output.results import collect_law
    from .scene import Scene

    data, base_dir, lagrange = task
    scene = Scene(data, base_dir)
    cpu0 = time.process_time()
    solution = solve(scene)
    solved, cpu = time.time(), time.process_time() - cpu0
    return collect_law(scene, scene["material"]["model"], solution, lagrange), solved, cpu


def check_probes(scene):
    """InputError for a probe outside the cross-section (found before any solve)."""
    import numpy as np

    from .errors import InputError
    from .geometry.pieces import distance_to_polyline

    probes = scene.probes()
    if not probes:
        return
    outline = scene.outline()
    poly = outline.polygon()
    points = np.array(probes, dtype=float).reshape(-1, 2)
    outside = np.flatnonzero(~np.asarray(outline.contains(points[:, 0], points[:, 1]), dtype=bool))
    # contains() may misclassify points on the wall; only clearly outside ones are refused
    # (the solvers evaluate within a fraction of a cell of the boundary)
    distance = distance_to_polyline(points[outside], poly)
    far = np.flatnonzero(distance > 1e-3 * outline.size)
    if len(far):
        (X, Y), d = points[outside[far[0]]], distance[far[0]]
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        raise InputError(
            f"output.probes: [{X:g}, {Y:g}] lies outside the cross-section on the plane "
            f"x3 = 1 (distance {d:.3g}; the section spans X {lo[0]:.4g}..{hi[0]:.4g}, "
            f"Y {lo[1]:.4g}..{hi[1]:.4g})")
