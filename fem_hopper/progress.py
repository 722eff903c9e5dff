"""Progress messages on stderr for long work (meshing, compilation, Newton, continuation).

Solvers call :func:`report`; the command line silences it with ``--quiet`` (or the
scene's ``solver.quiet``).  Only MPI rank 0 prints.
"""

import os
import sys

from .parallel import is_root

__all__ = ["report", "warn", "set_quiet", "is_quiet", "silenced", "collected_warnings"]

_state = {"quiet": os.environ.get("FEM_HOPPER_QUIET", "") not in ("", "0")}


def set_quiet(quiet=True):
    _state["quiet"] = bool(quiet)


def is_quiet():
    return _state["quiet"]


def report(message):
    """Write one progress line to stderr (rank 0 only, unless quiet)."""
    if not _state["quiet"] and is_root():
        print(f"[fem-hopper] {message}", file=sys.stderr, flush=True)


def warn(message):
    """Write one warning line to stderr (rank 0 only; not silenced by quiet).

    For results that are complete but less trustworthy than asked (an accuracy target
    not met, a solution near the mass-flow limit).
    """
    if _state.get("collect") is not None:
        _state["collect"].append(message)
    elif is_root():
        print(f"fem-hopper: warning: {message}", file=sys.stderr, flush=True)


class silenced:
    """Context manager: no :func:`report` lines inside (the quiet state restored after).

    For loops of solves that report once per result, not per Newton step (the
    mass-flow branches).
    """

    def __enter__(self):
        self._was = _state["quiet"]
        _state["quiet"] = True
        return self

    def __exit__(self, *exc):
        _state["quiet"] = self._was
        return False


class collected_warnings:
    """Context manager: :func:`warn` lines are collected into a list instead of printed.

    For studies that run many solves and report each solve's warnings with its result
    (``fem-hopper converge``).  Nested use collects into the innermost list.
    """

    def __enter__(self):
        self.lines = []
        self._outer = _state.get("collect")
        _state["collect"] = self.lines
        return self.lines

    def __exit__(self, *exc):
        _state["collect"] = self._outer
        return False
