"""Field output that keeps the P_k solution: arbitrary-order VTK and a reloadable checkpoint.

* :func:`write_lagrange_vtk`: ``P``, ``L``, ``v1``..``v3``, ``T_11``..``T_33`` as
  degree-k scalar Lagrange functions in a ``dolfinx.io.VTKFile`` (ParaView shows the higher-order cells
  without a linear sub-triangulation).
* :func:`save_checkpoint` / :func:`load_checkpoint`: the mesh (degree-k geometry nodes
  and cells) and the dof vector of the ten fields in one ``.npz``; loading rebuilds the
  mesh and the same function space and puts every nodal value back on its node (nodes
  matched by their coordinates), so the reloaded Function *is* the solution.

Reload (documented in docs/formats.md)::

    from mpi4py import MPI
    from fem_hopper.fem.checkpoint import load_checkpoint
    u, meta = load_checkpoint("results/square/solution_mn.npz", MPI.COMM_WORLD)
    # u: dolfinx Function, 10 components T11 T12 T13 T22 T23 T33 v1 v2 v3 Lhat
    values = evaluate_function(u, [0.1, 0.2], [0.05, 0.1])   # (2, 10)

With a symmetry reduction the files hold the solved sector (``meta["symmetry"]``).
"""

import json

import numpy as np

from .. import compat
from . import forms

__all__ = ["write_lagrange_vtk", "save_checkpoint", "load_checkpoint", "evaluate_function",
           "CHECKPOINT_VERSION"]

CHECKPOINT_VERSION = 1


def _space(mesh, degree, components):
    shape = None if components is None else (components,)
    return compat.function_space(mesh, compat.lagrange_element(mesh, degree, shape=shape))


def _nodal(u):
    """Node values ``(nodes, 10)`` of the blocked Function (local + ghost nodes)."""
    return u.x.array.reshape(-1, forms.N_FIELDS)


def write_lagrange_vtk(solution, path):
    """``path`` (.pvd) with P, T, v and L of degree k on the (sector) mesh; collective."""
    import dolfinx.fem

    from .solution import multiplier, tensor_from_columns

    mesh = solution.mesh
    k = compat.element_degree(solution.u.function_space)
    cols = _nodal(solution.u)
    T = tensor_from_columns(cols)
    # the blocked spaces share the node numbering of the ten-field space (same mesh,
    # same scalar element), so nodal values carry over one to one
    # dolfinx 0.5's VTKFile writes scalar Lagrange functions of any degree (not blocked
    # ones): one scalar per component, ParaView's Calculator recombines them
    arrays = {"P": np.trace(T, axis1=1, axis2=2) / 3.0,
              "L": multiplier(solution.material, T, cols[:, 9]),
              "v1": cols[:, 6], "v2": cols[:, 7], "v3": cols[:, 8]}
    for c, name in enumerate(("T_11", "T_12", "T_13", "T_22", "T_23", "T_33")):
        arrays[name] = cols[:, c]
    V = _space(mesh, k, None)
    out = []
    for name, values in arrays.items():
        f = dolfinx.fem.Function(V, name=name)
        f.x.array[:] = values
        out.append(f)
    compat.write_vtk_functions(solution.comm, path, out)
    return path


def save_checkpoint(solution, path, metadata=None):
    """Write mesh and dof vector of ``solution`` to ``path`` (.npz); collective, rank 0 writes."""
    mesh = solution.mesh
    V = solution.u.function_space
    comm = solution.comm
    n_cells = compat.owned_cells(mesh)
    gid = np.asarray(mesh.geometry.input_global_indices, dtype=np.int64)
    x = mesh.geometry.x[:, :2]
    nodes = compat.cell_geometry_nodes(mesh)[:n_cells]
    n_owned = V.dofmap.index_map.size_local
    parts = comm.gather((gid[nodes], gid, x, V.tabulate_dof_coordinates()[:n_owned, :2],
                         _nodal(solution.u)[:n_owned]), root=0)
    if comm.rank != 0:
        return None
    ids = np.concatenate([p[1] for p in parts])
    uniq, first = np.unique(ids, return_index=True)
    cells = np.searchsorted(uniq, np.concatenate([p[0] for p in parts]))
    meta = {"checkpoint_version": CHECKPOINT_VERSION, "fields": list(forms.FIELDS),
            "degree": compat.element_degree(V), "model": solution.material.name,
            "symmetry": None if solution.reduction is None else "sector", **(metadata or {})}
    np.savez(path, x=np.concatenate([p[2] for p in parts])[first], cells=cells,
             dof_coordinates=np.concatenate([p[3] for p in parts]),
             dof_values=np.concatenate([p[4] for p in parts]), metadata=json.dumps(meta))
    return path


def load_checkpoint(path, comm):
    """A dolfinx Function equal to the saved solution, on a mesh rebuilt from the file.

    Returns:
        ``(u, metadata)``; ``u.function_space.mesh`` is the rebuilt mesh.

    Raises:
        InputError: a node of the rebuilt space that is not in the file.
    """
    import dolfinx.fem
    from scipy.spatial import cKDTree

    from ..errors import InputError

    data = np.load(path)
    meta = json.loads(str(data["metadata"]))
    root = comm.rank == 0
    cells = data["cells"] if root else np.zeros((0, data["cells"].shape[1]), dtype=np.int64)
    x = data["x"] if root else np.zeros((0, 2))
    from .solution import geometry_degree

    # the geometry's degree from its cells' nodes: P4 fields live on cubic geometry
    mesh = compat.create_mesh(comm, cells, x, geometry_degree(data["cells"].shape[1]))
    V = _space(mesh, meta["degree"], forms.N_FIELDS)
    u = dolfinx.fem.Function(V, name="fields")
    saved = data["dof_coordinates"]
    dist, index = cKDTree(saved).query(V.tabulate_dof_coordinates()[:, :2])
    scale = max(float(np.abs(saved).max()), 1e-300)
    if np.any(dist > 1e-10 * scale):
        raise InputError(f"{path}: the rebuilt mesh has nodes the checkpoint does not hold")
    _nodal(u)[:] = data["dof_values"][index]
    u.x.scatter_forward()
    return u, meta


def evaluate_function(u, X, Y):
    """Values of a Function of the section at points ``(X, Y)`` (serial).

    Returns:
        ``(n, value_size)``; rows of points in no cell of this rank are NaN.
    """
    mesh = u.function_space.mesh
    X = np.asarray(X, dtype=float).ravel()
    points = np.column_stack([X, np.asarray(Y, dtype=float).ravel(), np.zeros_like(X)])
    cells = compat.owned_colliding_cells(mesh, compat.bounding_box_tree(mesh), points)
    found = cells >= 0
    out = np.full((len(points), int(np.prod(u.ufl_shape)) or 1), np.nan)
    if found.any():
        out[found] = compat.eval_function(u, points[found], cells[found])
    return out
