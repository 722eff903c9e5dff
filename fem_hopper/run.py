"""The whole pipeline for one scene: solve every model asked for, write the results.

``fem-hopper run`` and the demos call :func:`run_scene`, so a demo reproduces exactly
what a user gets from the command line.
"""

import os
import time

from . import progress
from .parallel import is_root
from .solve import solve

__all__ = ["run_scene"]


def run_scene(scene, out_dir):
    """Solve ``scene`` (both laws when ``output.compare_models``) and write ``out_dir``.

    Everything that can be checked without solving is checked first (the second law's
    scene, the probes against the section, the output folder), so an input error
    never costs a solve.

    Returns:
        ``(solutions, files)``: dict model -> Solution, and the files written (rank 0).
    """
    from .output.folder import check_out_dir, clear_results
    from .output.results import write_results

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
    t0, cpu0 = time.perf_counter(), time.process_time()
    solutions = {}
    for m, s in scenes.items():
        progress.report(f"solving {m} ({scene['hopper']['shape']})")
        solutions[m] = solve(s)
    files = write_results(scene, solutions, out_dir, time.perf_counter() - t0,
                          time.process_time() - cpu0)
    progress.report(f"wrote {summary_path}")
    return solutions, files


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
