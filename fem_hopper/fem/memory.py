"""The memory an adaptive FE run may use: the dofs its next mesh may have.

``fe.max_dofs`` (default 400 000) is a budget of work, not of memory: measured on this
project's 2-core, 23 GB machine (``bench/bench_memory.py``, ``bench/results/memory.md``), a
run's resident memory grows by about 16.5-16.6 kB per dof of its last mesh (the MN square
of ``make demo``: 44 681 P3 dofs, 0.74 GB with the P4 estimate) to 18.6 kB (the MN cone at 1e-6 and P3: 307 811 dofs, 5.7 GB), so 400 000 P3
dofs need about 7.5 GB and a P4 run more: a machine with less would kill the run.

So after each cycle the loop measures what that cycle took (the peak resident memory
since the run began, above what the process held then: Linux's ``VmHWM``, reset at the
start of the run) and allows the next mesh no more dofs than :data:`MEMORY_SHARE` of the
memory the process can still have holds (the machine's available memory, or a smaller
``ulimit -v``, and what the process holds beyond its start, which it reuses), at the
bytes per dof just measured grown as ``dofs^FILL_GROWTH`` (the factors' fill) and
:data:`SAFETY`.  Ranks sharing a machine share its memory.  Where the memory cannot be
read (not Linux, or ``VmHWM`` cannot be reset), only ``fe.max_dofs`` limits the run.
Only adaptive runs measure (and reset ``VmHWM``, which ``getrusage``'s ``ru_maxrss``
reports too): a single-mesh solve leaves both alone.
"""

import math
import resource

__all__ = ["MemoryBudget", "first_mesh_memory", "MEMORY_SHARE", "FILL_GROWTH", "SAFETY",
           "BYTES_PER_DOF_AT_LEAST"]

#: Share of the memory the process can still have that the next mesh may take
MEMORY_SHARE = 0.8
#: Bytes per dof grow like ``dofs^FILL_GROWTH``: 16.5-16.6 kB at 44 681 dofs, 18.6 kB at
#: 307 811
FILL_GROWTH = 0.07
#: ... and the prediction is taken this much larger
SAFETY = 1.25
#: Below the least measured (16.5 kB, ``bench/bench_memory.py``): a first mesh is refused
#: only when it surely cannot fit
BYTES_PER_DOF_AT_LEAST = 10e3


def _status_bytes(key):
    """``VmRSS``, ``VmHWM``, ``VmSize`` of this process in bytes (None if unreadable)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _available_bytes():
    """Memory the machine can still give (``MemAvailable``), capped by ``ulimit -v``."""
    available = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    available = int(line.split()[1]) * 1024
    except OSError:
        return None
    soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    size = _status_bytes("VmSize")
    if soft != resource.RLIM_INFINITY and size is not None and available is not None:
        available = min(available, max(soft - size, 0))
    return available


def _reset_peak():
    """Reset ``VmHWM`` to the present resident size (Linux >= 4.0); False if not allowed."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


class MemoryBudget:
    """What one run's cycles take, and the dofs the memory allows the next mesh.

    Args:
        comm: the run's communicator (every rank measures itself; the tightest decides).
    """

    def __init__(self, comm):
        self.comm = comm
        self.baseline = _status_bytes("VmRSS")
        self.enabled = self.baseline is not None and _reset_peak()
        if self.enabled:
            self.baseline = _status_bytes("VmRSS")
            self.sharing = _ranks_on_this_machine(comm)

    def allowed_dofs(self, dofs):
        """``(dofs the next mesh may have, words naming the limit)`` after a cycle of
        ``dofs`` dofs, or ``(None, None)`` where the memory cannot be measured."""
        if not self.enabled:
            return None, None
        peak, rss, available = _status_bytes("VmHWM"), _status_bytes("VmRSS"), _available_bytes()
        if None in (peak, rss, available):
            allowed, room = math.inf, math.inf
        else:
            used = max(peak - self.baseline, 1.0)
            room = MEMORY_SHARE * (available + max(rss - self.baseline, 0)) / self.sharing
            per_dof = SAFETY * used / max(dofs, 1)
            # per_dof (d / dofs)^g d <= room
            allowed = (room / per_dof * dofs ** FILL_GROWTH) ** (1.0 / (1.0 + FILL_GROWTH))
        from mpi4py import MPI

        allowed = self.comm.allreduce(allowed, op=MPI.MIN)
        room = self.comm.allreduce(room, op=MPI.MIN)
        if not math.isfinite(allowed):
            return None, None
        return int(allowed), (f"the memory this run can still take ({room * self.sharing / 1e9:.3g} GB"
                              f" of this machine: about {allowed:.3g} dofs at the bytes per dof "
                              "measured on this mesh)")


def _ranks_on_this_machine(comm):
    """How many ranks of ``comm`` share this rank's machine (and so its memory)."""
    if comm.size == 1:
        return 1
    from mpi4py import MPI

    local = comm.Split_type(MPI.COMM_TYPE_SHARED)
    try:
        return local.size
    finally:
        local.Free()


def first_mesh_memory(dofs, comm):
    """Why a first mesh of at least ``dofs`` dofs cannot fit this machine's memory at
    :data:`BYTES_PER_DOF_AT_LEAST` (None when it may, or the memory cannot be read)."""
    available = _available_bytes()
    if available is None:
        return None
    from mpi4py import MPI

    sharing = _ranks_on_this_machine(comm)
    available = comm.allreduce(available / sharing, op=MPI.MIN) * sharing
    need = dofs * BYTES_PER_DOF_AT_LEAST
    if need <= available:
        return None
    return (f"at least {need / 1e9:.3g} GB of memory at {BYTES_PER_DOF_AT_LEAST / 1e3:g} kB per dof, "
            f"more than the {available / 1e9:.3g} GB this machine has available")
