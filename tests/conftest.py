"""Shared test set-up: the environment MPI runs need, and one way to launch them."""

import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# OpenMPI refuses to start as root without these (CI runs as root); tests that spawn
# mpirun inherit them.  The Makefile exports the same for `make test`.
os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
os.environ.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
os.environ.setdefault("MPLBACKEND", "Agg")


def _launcher():
    """The MPI launcher matching the MPI library mpi4py was built with, or None."""
    from mpi4py import MPI

    if "Open MPI" in MPI.Get_library_version():
        return shutil.which("mpirun.openmpi") or shutil.which("mpirun")
    return shutil.which("mpiexec.mpich") or shutil.which("mpiexec") or shutil.which("mpirun")


@pytest.fixture
def mpirun():
    """``mpirun(args, ranks=2, timeout=600)``: run ``python args...`` on MPI ranks.

    Runs from the repository root with one BLAS thread per rank (2 cores) and returns
    the ``subprocess.CompletedProcess`` (text output captured).  Skips without a launcher.
    """
    exe = _launcher()
    if exe is None:
        pytest.skip("no MPI launcher")

    def run(args, ranks=2, timeout=600):
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        return subprocess.run([exe, "-n", str(ranks), sys.executable, *map(str, args)], cwd=ROOT,
                              env=env, capture_output=True, text=True, timeout=timeout)

    return run
