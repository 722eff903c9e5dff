"""A chart's curves side by side in worker processes (``chart.jobs``, ``--jobs``).

The curves of a chart are independent (the continuation runs along each curve, never
between them), so they parallelise perfectly: each worker computes whole curves with the same
arithmetic as one process.  The chart is the same as a serial one to the last bit when
the workers' BLAS runs as many threads as the caller's; with fewer (below) the rounding
of the linear algebra differs, and a radial walk may take another path to the same limit
within its tolerance (the p = 2 pyramid and the cone: limits within 1e-8, tested).  A
point within a curve cannot move to another worker: it starts from its neighbour's
states.

Workers are *spawned* (fresh interpreters), not forked: a curve may factor with MUMPS
through petsc4py, and a forked copy of an MPI-initialised parent is not safe.  Spawned
workers re-import the caller's main module, so a script that asks for ``jobs > 1``
needs the usual ``if __name__ == "__main__":`` guard; the library default is therefore
``jobs = 1`` and only the command line (a guarded entry point) defaults to every core.

Order.  The costliest curves go first (longest-processing-time order, which keeps the
slowest worker within 4/3 of the best split): 2-D sections by the unknowns of their
grids, Matsuoka-Nakai before von Mises (its curves take about twice the CPU on the same
grids: the full chart's per-curve seconds in bench/results/mass_flow.md), cones
(milliseconds) last.

Threads.  A lone process lets OpenBLAS use every core (the square p = 20 curve: 46 s
wall, 87 s CPU); workers side by side would then fight over the cores, so each worker
gets ``cores // jobs`` BLAS and OpenMP threads (as joblib does), unless the caller set
those variables itself.

Interrupts.  Workers ignore SIGINT; a Ctrl-C reaches the parent, which terminates them
(the pool's exit), so the command line's one-line "interrupted" is all that shows.
"""

import os
import signal
import time

from .. import progress

__all__ = ["default_jobs", "worker_count", "map_curves"]


#: Thread counts of the numerical libraries, read when a worker loads them.
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def default_jobs():
    """The cores this process may use; 1 under an MPI launcher (its ranks are the parallelism)."""
    from ..parallel import _RANK_VARIABLES

    if any(os.environ.get(name, "").isdigit() for name in _RANK_VARIABLES):
        return 1
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def worker_count(jobs, tasks):
    """Workers for ``tasks`` asked ``jobs``: at least one, at most one per task."""
    return max(1, min(int(jobs), len(tasks)))


def _cost(task):
    """Sort key of a curve task, costliest first (see the module docstring)."""
    from .memory import section_grids
    from .sections import parse_section

    shape, model, _delta, thetas, _tol, n_theta, n_phi = task[:7]
    section = parse_section(shape)
    if section.kind == "cone":
        return (1, 0.0, 0)
    unknowns = 0
    for n, m in section_grids(section, n_theta, n_phi, True):
        unknowns += n * m
    return (0, -unknowns * len(thetas), model != "mn")


def run_curve(task):
    """One curve from a picklable task (see :func:`map_curves`); adds its wall and CPU seconds."""
    from ..materials import make_material
    from .chart import curve
    from .sections import parse_section

    shape, model, delta, thetas, tol, n_theta, n_phi, calibration, estimate, max_memory_gb = task
    material, section = make_material(model, delta_deg=float(delta), calibration=calibration), parse_section(shape)
    progress.report(f"chart: {section.label}, {model}, delta = {float(delta):g} deg")
    t0, c0 = time.perf_counter(), time.process_time()
    out = curve(section, material, thetas, tol, n_theta, n_phi, estimate, max_memory_gb)
    out.update({"seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0})
    return out


def _worker_init(quiet):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    progress.set_quiet(quiet)


def _indexed(item):
    k, task = item
    return k, run_curve(task)


def map_curves(tasks, jobs=1):
    """The curves of ``tasks`` (in their order), computed by ``jobs`` processes.

    Args:
        tasks: ``(shape, model, delta_deg, thetas_deg, tol, n_theta, n_phi, calibration,
            estimate, max_memory_gb)`` tuples, one per curve.
        jobs: worker processes (at most one per task; 1 computes in this process).

    Raises:
        HopperError: the first error of any curve (the other workers are terminated).
    """
    jobs = worker_count(jobs, tasks)
    if jobs == 1:
        return [run_curve(t) for t in tasks]
    import multiprocessing

    order = sorted(range(len(tasks)), key=lambda k: _cost(tasks[k]))
    progress.report(f"chart: {len(tasks)} curves on {jobs} worker processes")
    threads = str(max(1, default_jobs() // jobs))
    added = [name for name in _THREAD_VARIABLES if name not in os.environ]
    os.environ.update({name: threads for name in added})  # spawned workers inherit them
    try:
        pool = multiprocessing.get_context("spawn").Pool(jobs, initializer=_worker_init,
                                                         initargs=(progress.is_quiet(),))
    finally:
        for name in added:
            del os.environ[name]
    with pool:
        done = dict(pool.imap_unordered(_indexed, [(k, tasks[k]) for k in order], chunksize=1))
    return [done[k] for k in range(len(tasks))]

