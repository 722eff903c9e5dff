"""Which MPI rank this process is, without importing mpi4py.

A radial or spectral run never loads MPI; an FE run has imported ``mpi4py.MPI`` by
the time anything asks.  Output, progress lines and error messages are written by
rank 0 only, so every module asks here.
"""

import sys

__all__ = ["rank", "is_root"]


def rank():
    """This process's rank in ``COMM_WORLD`` (0 when MPI was never imported)."""
    mpi = sys.modules.get("mpi4py.MPI")
    return mpi.COMM_WORLD.rank if mpi is not None else 0


def is_root():
    """True on rank 0 (or without MPI): the rank that writes files and messages."""
    return rank() == 0
