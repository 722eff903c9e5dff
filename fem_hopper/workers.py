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
(leaving a :class:`Worker`'s block), so the command line's one-line "interrupted" is all
that shows.

A pool waits for ever on a task whose worker died (killed for memory), so each call
(:class:`Worker`: a run's second law, a chart's curve) has a watched process of its own,
and its death is an error.
"""

import contextlib
import os
import signal

from . import progress

__all__ = ["default_jobs", "thread_share", "limited_threads", "Worker"]

#: Thread counts of the numerical libraries, read when a worker loads them.
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def default_jobs():
    """The cores this process may use; 1 under an MPI launcher (its ranks are the parallelism)."""
    from .parallel import alone

    if not alone():
        return 1
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _worker_init(quiet):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    progress.set_quiet(quiet)


def thread_share(processes):
    """BLAS/OpenMP threads of each of ``processes`` processes sharing the cores."""
    return max(1, default_jobs() // processes)


def _thread_environment(processes):
    """The thread variables a spawned worker should inherit: ``{name: count}`` for those
    the caller did not set (:func:`thread_share` each)."""
    threads = str(thread_share(processes))
    return {name: threads for name in _THREAD_VARIABLES if name not in os.environ}


@contextlib.contextmanager
def _environment(variables):
    os.environ.update(variables)  # spawned processes inherit them
    try:
        yield
    finally:
        for name in variables:
            del os.environ[name]


def _call(send, function, args, quiet):
    """A :class:`Worker`'s process: ``(True, result)`` or ``(False, error)`` down ``send``."""
    _worker_init(quiet)
    try:
        outcome = (True, function(*args))
    except BaseException as exc:  # noqa: B902 -- every failure goes back to the caller
        outcome = (False, exc)
    try:
        send.send(outcome)
    except Exception as exc:  # an error that does not pickle: its words still go back
        from .errors import HopperError

        send.send((False, HopperError(f"{type(exc).__name__} in a worker process: {exc}")))


class Worker:
    """One call ``function(*args)`` in a spawned process, with a share of the cores.

    Unlike a pool's task, a worker that dies (killed for memory, a crash of a native
    library) is noticed: :meth:`result` raises a one-line :class:`HopperError` instead
    of waiting for ever.  Use it as a context manager: leaving it terminates the
    process if it still runs (an error or Ctrl-C in the caller).

    Args:
        function, args: a picklable module-level function and its arguments.
        what: words for the error message (e.g. "the von Mises solve").
        processes: processes sharing the cores, this one included.
    """

    def __init__(self, function, args, what, processes=2):
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        self.what = what
        self._receive, send = context.Pipe(duplex=False)
        self._process = context.Process(target=_call, args=(send, function, args, progress.is_quiet()),
                                        daemon=True)
        with _environment(_thread_environment(processes)):
            self._process.start()
        send.close()

    def result(self):
        """The call's value; its exception re-raised here; HopperError if the process died."""
        from .errors import HopperError

        while not self._receive.poll(0.2):
            if not self._process.is_alive() and not self._receive.poll(0):
                break
        try:
            ok, value = self._receive.recv()
        except EOFError:  # the process ended (its end of the pipe closed) without sending
            self._process.join()
            code = self._process.exitcode
            cause = (f"killed by signal {-code}" + (", probably for want of memory" if code == -9 else "")
                     if code is not None and code < 0 else f"exit status {code}")
            raise HopperError(f"{self.what} in a worker process ended without a result ({cause}); "
                              "try --jobs 1") from None
        self._process.join()
        self._receive.close()
        if not ok:
            raise value
        return value

    def ready(self):
        """Whether :meth:`result` would return (or raise) without waiting."""
        return self._receive.poll(0) or not self._process.is_alive()

    def stop(self):
        if self._process.is_alive():
            self._process.terminate()
        self._process.join()
        self._receive.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False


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
    for name, get, put in (("libopenblas", "openblas_get_num_threads", "openblas_set_num_threads"),
                           ("libgomp", "omp_get_max_threads", "omp_set_num_threads")):
        for path in _loaded_libraries(name):
            try:
                lib = ctypes.CDLL(path)
                before = getattr(lib, get)()
                if before > threads:
                    getattr(lib, put)(int(threads))
                    restore.append((getattr(lib, put), before))
            except (OSError, AttributeError):
                pass
    try:
        yield
    finally:
        for setter, value in restore:
            setter(int(value))
