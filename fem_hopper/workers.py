"""Worker processes for independent pieces of work: a chart's curves, a run's two laws.

Workers are *spawned* (fresh interpreters), not forked: the work may factor with MUMPS
through petsc4py, and a forked copy of an MPI-initialised parent is not safe.  Spawned
workers re-import the caller's main module, so a script that asks for ``jobs > 1``
needs the usual ``if __name__ == "__main__":`` guard; library defaults are therefore
``jobs = 1`` and only the command line (a guarded entry point) defaults to every core.

Threads.  A lone process lets OpenBLAS use every core; workers side by side would then
fight over the cores, so each worker gets ``cores // processes`` BLAS and OpenMP
threads (as joblib does), unless the caller set those variables itself.  A caller that
computes beside its workers has loaded its libraries already, with every core's
threads: :func:`limited_threads` lowers them through the libraries' own calls
(``openblas_set_num_threads``, ``omp_set_num_threads``), as threadpoolctl does.  On
the demo's two laws side by side (2 cores) the parent's two BLAS threads beside the
worker's one made the Matsuoka-Nakai solve 15-16 s instead of 10-12 s alone; with one
thread each it stays near its lone time (``bench/results/cold_start.md``, session 13).

Interrupts.  Workers ignore SIGINT; a Ctrl-C reaches the parent, which terminates them
(the pool's exit), so the command line's one-line "interrupted" is all that shows.
"""

import contextlib
import os
import signal

from . import progress

__all__ = ["default_jobs", "spawn_pool", "limited_threads"]

#: Thread counts of the numerical libraries, read when a worker loads them.
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def default_jobs():
    """The cores this process may use; 1 under an MPI launcher (its ranks are the parallelism)."""
    from .parallel import _RANK_VARIABLES

    if any(os.environ.get(name, "").isdigit() for name in _RANK_VARIABLES):
        return 1
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _worker_init(quiet):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    progress.set_quiet(quiet)


def spawn_pool(workers, processes=None):
    """A ``multiprocessing`` pool of ``workers`` spawned processes (use it as a context
    manager: leaving it terminates them).

    Args:
        workers: processes in the pool.
        processes: processes sharing the cores, the caller's included when it computes
            too (default ``workers``); each worker gets ``cores // processes`` threads.
    """
    import multiprocessing

    threads = str(max(1, default_jobs() // (processes or workers)))
    added = [name for name in _THREAD_VARIABLES if name not in os.environ]
    os.environ.update({name: threads for name in added})  # spawned workers inherit them
    try:
        return multiprocessing.get_context("spawn").Pool(workers, initializer=_worker_init,
                                                         initargs=(progress.is_quiet(),))
    finally:
        for name in added:
            del os.environ[name]


def _loaded_libraries(*names):
    """Paths of this process's loaded shared libraries whose file names contain a name."""
    try:
        with open("/proc/self/maps") as f:
            paths = {line.split()[-1] for line in f if ".so" in line}
    except OSError:  # not Linux
        return []
    return sorted(p for p in paths if any(n in os.path.basename(p) for n in names))


@contextlib.contextmanager
def limited_threads(threads):
    """Run the block with at most ``threads`` OpenBLAS and OpenMP threads in this process
    (restored after it); libraries that are not loaded, or not found, are left alone."""
    import ctypes

    restore = []
    for path in _loaded_libraries("libopenblas"):
        try:
            lib = ctypes.CDLL(path)
            before = lib.openblas_get_num_threads()
            if before > threads:
                lib.openblas_set_num_threads(int(threads))
                restore.append((lib.openblas_set_num_threads, before))
        except (OSError, AttributeError):
            pass
    for path in _loaded_libraries("libgomp"):
        try:
            lib = ctypes.CDLL(path)
            before = lib.omp_get_max_threads()
            if before > threads:
                lib.omp_set_num_threads(int(threads))
                restore.append((lib.omp_set_num_threads, before))
        except (OSError, AttributeError):
            pass
    try:
        yield
    finally:
        for setter, value in restore:
            setter(int(value))
