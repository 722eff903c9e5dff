"""Which MPI rank this process is, without importing mpi4py.

A radial or spectral run never loads MPI; an FE run has imported ``mpi4py.MPI`` by
the time anything asks.  Output, progress lines and error messages are written by
rank 0 only, so every module asks here.
"""

import sys

__all__ = ["rank", "is_root", "alone"]


#: Variables in which MPI launchers give each process its rank (Open MPI, PMIx, MPICH
#: and Intel MPI, MVAPICH): read before ``mpi4py`` is loaded.
_RANK_VARIABLES = ("OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK", "MV2_COMM_WORLD_RANK")


def rank():
    """This process's rank in ``COMM_WORLD``.

    Without ``mpi4py.MPI`` loaded (scene validation, a radial or spectral run) the
    launcher's environment says it; otherwise every rank of ``mpirun -n 2`` took
    itself for rank 0 and printed each error and warning of the scene once per rank.
    0 for a process that no launcher started.
    """
    import os

    mpi = sys.modules.get("mpi4py.MPI")
    if mpi is not None:
        return mpi.COMM_WORLD.rank
    for name in _RANK_VARIABLES:
        value = os.environ.get(name, "")
        if value.isdigit():
            return int(value)
    return 0


def is_root():
    """True on rank 0 (or without MPI): the rank that writes files and messages."""
    return rank() == 0


def alone():
    """True for a process that is the whole run: no other MPI rank beside it."""
    import os

    mpi = sys.modules.get("mpi4py.MPI")
    if mpi is not None:
        return mpi.COMM_WORLD.size == 1
    return not any(os.environ.get(name, "").isdigit() for name in _RANK_VARIABLES)
