"""The whole pipeline for one scene: solve every model asked for, write the results.

``fem-hopper run`` and the demos call :func:`run_scene`, so a demo reproduces exactly
what a user gets from the command line.
"""

import os
import sys
import time

from . import progress
from .solve import solve

__all__ = ["run_scene"]


def _is_root():
    mpi = sys.modules.get("mpi4py.MPI")
    return mpi is None or mpi.COMM_WORLD.rank == 0


def run_scene(scene, out_dir):
    """Solve ``scene`` (both laws when ``output.compare_models``) and write ``out_dir``.

    Returns:
        ``(solutions, files)``: dict model -> Solution, and the files written (rank 0).
    """
    from .output.results import write_results

    summary_path = os.path.join(out_dir, "summary.json")
    # A failed run must not leave an older summary looking like its result.
    if _is_root() and os.path.exists(summary_path):
        os.remove(summary_path)
    t0 = time.perf_counter()
    model = scene["material"]["model"]
    models = [model]
    if scene["output"]["compare_models"]:
        models += [m for m in ("vm", "mn") if m != model]
    solutions = {}
    for m in models:
        progress.report(f"solving {m} ({scene['hopper']['shape']})")
        solutions[m] = solve(scene if m == model else scene.with_material(m))
    files = write_results(scene, solutions, out_dir, time.perf_counter() - t0)
    progress.report(f"wrote {summary_path}")
    return solutions, files
