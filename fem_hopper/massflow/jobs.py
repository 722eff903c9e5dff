"""A chart's curves side by side in worker processes (``chart.jobs``, ``--jobs``).

The curves of a chart are independent (the continuation runs along each curve, never
between them), so they parallelise perfectly: each worker computes whole curves with the same
arithmetic as one process.  The chart is the same as a serial one to the last bit when
the workers' BLAS runs as many threads as the caller's; with fewer (below) the rounding
of the linear algebra differs, and a radial walk may take another path to the same limit
within its tolerance (the p = 2 pyramid and the cone: limits within 1e-8, tested).  A
point within a curve cannot move to another worker: it starts from its neighbour's
states.

Workers are spawned, get a share of the cores' BLAS threads and ignore SIGINT
(:mod:`fem_hopper.workers`).

Order.  The costliest curves go first (longest-processing-time order, which keeps the
slowest worker within 4/3 of the best split): 2-D sections by the unknowns of their
grids, Matsuoka-Nakai before von Mises (its curves take about twice the CPU on the same
grids: the full chart's per-curve seconds in bench/results/mass_flow.md), cones
(milliseconds) last.

Threads.  A lone process lets OpenBLAS use every core (the square p = 20 curve: 46 s
wall, 87 s CPU); each worker gets ``cores // jobs`` threads instead.
"""

import time

from .. import progress
from ..workers import Worker

__all__ = ["worker_count", "map_curves"]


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


def map_curves(tasks, jobs=1):
    """The curves of ``tasks`` (in their order), computed by ``jobs`` processes.

    Each curve runs in its own watched worker process (:class:`fem_hopper.workers.Worker`),
    at most ``jobs`` at a time, the costliest first: a worker that dies (killed for
    memory) is an error naming its curve, where a pool would wait for ever.  A worker's
    start (the imports, about a second) is small beside a 2-D curve's tens of seconds.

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
    order = sorted(range(len(tasks)), key=lambda k: _cost(tasks[k]))
    progress.report(f"chart: {len(tasks)} curves on {jobs} worker processes")
    running, done = {}, {}
    try:
        while order or running:
            while order and len(running) < jobs:
                k = order.pop(0)
                shape, model, delta = tasks[k][:3]
                running[k] = Worker(run_curve, (tasks[k],), f"the chart's curve {shape}, {model}, "
                                    f"delta = {float(delta):g} deg", processes=jobs)
            finished = [k for k, worker in running.items() if worker.ready()]
            for k in finished:
                done[k] = running.pop(k).result()
            if not finished:
                time.sleep(0.05)
    finally:
        for worker in running.values():
            worker.stop()
    return [done[k] for k in range(len(tasks))]
