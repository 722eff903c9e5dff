"""Every difference between the dolfinx versions the project supports.

Debian 12 ships dolfinx 0.5.2, Debian 13 ships 0.9.0; the shims below also follow the
names that survive into 0.10 where they exist.  No other module looks at
``dolfinx.__version__``: code elsewhere calls these functions instead.

Import this module only where dolfinx is needed (it imports dolfinx).
"""

import numpy as np

import dolfinx
import dolfinx.fem
import dolfinx.geometry
import dolfinx.io
import ufl

__all__ = [
    "DOLFINX_VERSION",
    "model_to_mesh",
    "lagrange_element",
    "mixed_element",
    "function_space",
    "mesh_cell",
    "bounding_box_tree",
    "colliding_cells",
]

DOLFINX_VERSION = tuple(int(x) for x in dolfinx.__version__.split(".")[:2])
_NEW = DOLFINX_VERSION >= (0, 7)  # basix.ufl elements, lower-case functionspace, bb_tree


def model_to_mesh(model, comm, rank=0, gdim=2):
    """gmsh model -> ``(mesh, cell_tags, facet_tags)`` on every rank of ``comm``."""
    from dolfinx.io import gmshio

    out = gmshio.model_to_mesh(model, comm, rank, gdim=gdim)
    if hasattr(out, "mesh"):  # 0.10: a MeshData named tuple
        return out.mesh, out.cell_tags, out.facet_tags
    return out[0], out[1], out[2]


def mesh_cell(mesh):
    """The mesh's cell as elements want it (UFL cell in 0.5, basix cell name later)."""
    if _NEW:
        return mesh.basix_cell()
    return mesh.ufl_cell()


def lagrange_element(mesh, degree, shape=None):
    """Continuous Lagrange element of ``degree`` (scalar, or ``shape=(n,)`` vector)."""
    if _NEW:
        import basix.ufl

        return basix.ufl.element("Lagrange", mesh.basix_cell(), degree, shape=shape)
    if shape is None:
        return ufl.FiniteElement("Lagrange", mesh.ufl_cell(), degree)
    return ufl.VectorElement("Lagrange", mesh.ufl_cell(), degree, dim=shape[0])


def mixed_element(elements):
    if _NEW:
        import basix.ufl

        return basix.ufl.mixed_element(list(elements))
    return ufl.MixedElement(list(elements))


def function_space(mesh, element):
    if _NEW:
        return dolfinx.fem.functionspace(mesh, element)
    return dolfinx.fem.FunctionSpace(mesh, element)


def bounding_box_tree(mesh):
    tdim = mesh.topology.dim
    if _NEW:
        return dolfinx.geometry.bb_tree(mesh, tdim)
    return dolfinx.geometry.BoundingBoxTree(mesh, tdim)


def colliding_cells(mesh, tree, points):
    """First cell containing each point (``-1`` where none on this rank).

    Args:
        points: array ``(n, 3)``.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    if _NEW:
        candidates = dolfinx.geometry.compute_collisions_points(tree, points)
    else:
        candidates = dolfinx.geometry.compute_collisions(tree, points)
    cells = dolfinx.geometry.compute_colliding_cells(mesh, candidates, points)
    first = np.full(len(points), -1, dtype=np.int32)
    for i in range(len(points)):
        links = cells.links(i)
        if len(links):
            first[i] = links[0]
    return first
