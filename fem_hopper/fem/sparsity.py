"""The structure of the bordered Newton matrix on one rank, straight from the dofmap.

The Hessian of the least-squares functional couples every scalar dof of a cell with
every other (the boundary terms couple the dofs of a facet's cell only), so its
structure is the set of node pairs sharing a cell, each expanded to a dense block of
the ten fields; the flux border adds one column (the multiplier) to every ``v3`` row and
one last row.  :class:`~fem_hopper.fem.problem.FluxConstrainedProblem` used to get it
from the CSR of an assembled one-point coupling form and then shift every row to insert
the border column, which cost more than a Hessian assembly on the P4 estimate problems
(``bench/results/cold_start.md``, session 7); ``tests/test_fe.py`` checks that both give
the same structure.  Under MPI a rank's rows also couple through cells of other
ranks, which the local dofmap does not see: the problem keeps the assembled path there.
"""

import numpy as np
from petsc4py import PETSc

__all__ = ["bordered_csr"]


def bordered_csr(cell_nodes, bs, flux_component):
    """CSR ``(ai, aj)``, sorted columns, of ``[[H, b], [b^T, 0]]`` for a blocked space on one rank.

    Args:
        cell_nodes: ``(cells, nodes per cell)`` node indices of every cell (all owned).
        bs: fields per node: scalar dof ``i bs + a`` is field ``a`` of node ``i``.
        flux_component: the field ``a`` whose rows carry the border column.

    Returns:
        ``(ai, aj)`` as PETSc integers, ``n bs + 1`` rows: the last one is the
        multiplier's (``v3`` columns and its own zero diagonal).
    """
    cell_nodes = np.asarray(cell_nodes, dtype=np.int64)
    n = int(cell_nodes.max()) + 1 if cell_nodes.size else 0
    per_cell = cell_nodes.shape[1]
    keys = np.unique(np.repeat(cell_nodes, per_cell, axis=1).ravel() * n
                     + np.tile(cell_nodes, (1, per_cell)).ravel())
    block_row, block_col = np.divmod(keys, n)
    block_ptr = np.concatenate([[0], np.cumsum(np.bincount(block_row, minlength=n))])
    N = n * bs
    lengths = np.repeat(np.diff(block_ptr) * bs, bs)
    lengths[flux_component::bs] += 1
    ai = np.zeros(N + 2, dtype=np.int64)
    np.cumsum(lengths, out=ai[1:-1])
    ai[-1] = ai[-2] + n + 1
    aj = np.empty(ai[-1], dtype=PETSc.IntType)
    expanded = (block_col[:, None] * bs + np.arange(bs)).ravel().astype(PETSc.IntType)
    head, tail = flux_component + 1, bs - flux_component - 1
    # one node's rows share their columns: a loop over nodes copying whole rows is
    # several times faster than index arithmetic over all 25 million entries
    for i, start in enumerate(ai[:-2:bs]):
        columns = expanded[bs * block_ptr[i]: bs * block_ptr[i + 1]]
        split = start + head * len(columns)
        aj[start:split] = np.tile(columns, head)
        aj[split] = N
        aj[split + 1: split + 1 + tail * len(columns)] = np.tile(columns, tail)
    aj[ai[-2]:-1] = np.arange(n, dtype=PETSc.IntType) * bs + flux_component
    aj[-1] = N
    return ai.astype(PETSc.IntType), aj
