"""Memory estimate of a 2-D mass-flow limit, checked before any solve allocates.

A 2-D limit (:mod:`.window`) runs one Newton solve after another on a fixed spectral
grid and on its richer grid; each Newton step holds one sparse LU factorisation of
the Jacobian, and after a solve its factorisation is freed
(:meth:`fem_hopper.spectral.linear.MumpsFactor.close`), so the peak is one
factorisation of the larger (richer) grid on top of the process itself.

The collocation Jacobian couples every node with its whole polar line and its whole
azimuth line, so no ordering keeps the factors sparse: measured on the square p = 20
and the 4:1 rectangle (1500 to 9800 unknowns ``n``) the factors hold 0.37-0.39 ``n^2``
entries and MUMPS's workspace (``INFOG(16)`` after the analysis) is 5.0-6.2 ``n^2``
bytes (SuperLU's L and U about 3.9 ``n^2``).  The estimate is
:data:`BYTES_PER_UNKNOWN_SQUARED` ``n^2`` plus :data:`BASELINE_BYTES` (Python, numpy,
petsc4py and the grids' arrays: the 2:1 and 4:1 Matsuoka-Nakai rectangle points at
``theta_w = 30`` deg on (14, 41) + (17, 53) peak at 0.42 and 0.48 GB resident).

A chart (``chart.max_memory_gb``, ``--max-memory-gb``) refuses a grid whose estimate
exceeds the limit, with one line naming the section, the grids, the unknowns and the
estimate, before the first solve; a :class:`~.branch.SpectralBranch` checks its own
grid again when it sets up (a summary's limit, a direct API call).
"""

from ..errors import InputError

__all__ = ["BYTES_PER_UNKNOWN_SQUARED", "BASELINE_BYTES", "DEFAULT_MAX_MEMORY_GB", "estimate_bytes",
           "section_grids", "check_grids", "process_memory_bytes", "check_fits_process"]

#: LU workspace per squared unknown (measured 5.0-6.2 for MUMPS: module docstring).
BYTES_PER_UNKNOWN_SQUARED = 6.0
#: The process without the factorisation (measured 0.25-0.3 GB).
BASELINE_BYTES = 0.4e9
#: Default of ``chart.max_memory_gb`` (and of a summary's limit).
DEFAULT_MAX_MEMORY_GB = 4.0


def estimate_bytes(unknowns):
    """Estimated peak resident bytes of Newton solves with ``unknowns`` unknowns."""
    return BASELINE_BYTES + BYTES_PER_UNKNOWN_SQUARED * float(unknowns) ** 2


def section_grids(section, n_theta, n_phi, estimate=True):
    """``[(n_theta, n_phi), ...]``: the grids a chart curve of ``section`` solves on.

    ``n_phi`` is meant for the square's reduced period (rotation order 4, mirror): a
    rectangle's (rotation order 2) is twice as long, so its azimuth grid has
    ``2 n_phi - 1`` nodes; an outline's grid is stretched by its period over the square's
    in the same way.  With ``estimate`` the richer grid follows.
    """
    from ..spectral.solver import richer_grid

    if section.kind == "rectangle":
        n_phi = 2 * n_phi - 1
    elif section.kind == "outline" and section.params["rotation_order"] != 0:
        q, mirror = section.params["rotation_order"], section.params["mirror"]
        stretch = max(1, round(4 / q)) * (1 if mirror else 2)
        n_phi = stretch * (n_phi - 1) + 1
    grids = [(n_theta, n_phi)]
    if estimate:
        grids.append(richer_grid(n_theta, n_phi, n_phi == 1))
    return grids


def check_grids(shape, grids, max_memory_gb, label, key="chart.max_memory_gb"):
    """Raise :class:`InputError` if the largest of ``grids`` on ``shape`` needs more than the limit.

    Args:
        shape: one section of the family (its symmetry fixes the unknowns of a grid).
        grids: ``[(n_theta, n_phi), ...]``.
        max_memory_gb: the limit (GB, 1e9 bytes).
        label: names the section in the message.
        key: names the setting in the message.

    Returns:
        the estimate (bytes) of the largest grid.
    """
    import numpy as np

    from ..spectral.discretization import PeriodReduction
    from ..spectral.solver import grid_unknowns

    reduction = PeriodReduction.for_scene(shape, np.array([0.0, 0.0, -1.0]))
    sizes = [grid_unknowns(reduction, *g) for g in grids]
    need = estimate_bytes(max(sizes))
    if need > max_memory_gb * 1e9:
        shown = " with its richer grid " if len(grids) > 1 else " "
        grid_text = f"{tuple(grids[0])}" + (f"{shown}{tuple(grids[-1])}" if len(grids) > 1 else "")
        raise InputError(
            f"{label}: the spectral grid {grid_text} needs about {need / 1e9:.2g} GB "
            f"({max(sizes)} unknowns: LU factors of ~{BYTES_PER_UNKNOWN_SQUARED:g} bytes per unknown "
            f"squared), more than {key} = {max_memory_gb:g}; use fewer nodes (n_theta, n_phi) "
            f"or raise the limit")
    return need


def process_memory_bytes():
    """Bytes this process may use: the machine's memory, or a smaller address-space
    limit (``ulimit -v``, ``prlimit --as``) when one is set."""
    import os
    import resource

    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    return min(total, soft) if soft != resource.RLIM_INFINITY else total


def check_fits_process(unknowns, what):
    """Raise :class:`InputError` if Newton solves with ``unknowns`` unknowns cannot fit.

    For a grid the user gave (``spectral.n_theta``, ``spectral.n_phi``): the adaptive
    choice keeps to ``spectral.max_unknowns``, but a given grid was solved until the
    LU factorisation ran out of memory (a ``MemoryError`` traceback, or the machine's
    out-of-memory killer) after minutes of assembly.

    Args:
        unknowns: unknowns of the largest grid the run solves.
        what: names the grid in the message (the keys that set it).
    """
    need, limit = estimate_bytes(unknowns), process_memory_bytes()
    if need > limit:
        raise InputError(
            f"{what}: {unknowns} unknowns need about {need / 1e9:.3g} GB (LU factors of "
            f"~{BYTES_PER_UNKNOWN_SQUARED:g} bytes per unknown squared), more than the "
            f"{limit / 1e9:.3g} GB this process may use; use fewer nodes")
