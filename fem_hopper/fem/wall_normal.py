"""The wall's exact unit normal as a finite-element function (the wall residuals' ``n``).

Why.  A curved wall is meshed by cells of geometry order at most 3
(:data:`~fem_hopper.fem.options.MAX_GEOMETRY_ORDER`), whose facet normal is off the
exact one by ``O(h^3)``, kinked from facet to facet.  The wall conditions (``v.N = 0``
and Coulomb friction, :func:`~fem_hopper.fem.forms.wall_residuals`) weighted by
``1/h`` then fit that wrong normal, and a higher field degree fits it more closely:
on the p = 20 square (VM, h = 0.05, cubic geometry) P4's wall normal stress was
*less* accurate than P3's where the wall turns sharply (RMS 5.4e-4 against 5.6e-5
over the corners' azimuths), so the P(k+1) companion of the error estimate
(:mod:`.estimate`) measured its own geometry error at the wall, not P3's error.  With
the exact normal, interpolated at degree ``k + 1`` into a continuous Lagrange space,
P4's error there falls to 4.0e-6 against P3's 3.9e-5
(``bench/bench_wall_normal.py``, ``bench/results/wall_normal.md``).

Which walls.  Only outlines with a curved piece and no corner get it: a straight
facet's normal is exact already, and a continuous field cannot carry the two normals
of a corner, where :class:`ufl.FacetNormal` stays (the outlines of lines only, the CAD
outlines with sharp corners).  ``corner_radius`` rounds corners into tangent arcs,
which makes such an outline smooth.

Where the wall is smooth, the normal at a wall node is the outline's normal at its
nearest point (:func:`fem_hopper.geometry.nearest.nearest_normals`); nodes off the
wall keep zero (the field enters wall integrals only).
"""

import numpy as np

from .. import compat

__all__ = ["KINK_DEG", "uses_exact_normal", "exact_wall_normal", "wall_unit_normal"]

#: a tangent turn at a junction of two pieces larger than this (degrees) is a corner
KINK_DEG = 1e-3


def uses_exact_normal(outline):
    """True when ``outline`` has a curved piece and no corner (module docstring)."""
    if outline is None or all(piece.kind == "line" for piece in outline.pieces):
        return False
    return not outline.corner_turns(min_angle_deg=KINK_DEG)


def exact_wall_normal(mesh_data, degree):
    """The exact outward wall normal on ``mesh_data``'s wall nodes, degree ``degree``.

    Returns:
        a ``dolfinx.fem.Function`` (vector Lagrange of ``degree``), or None where the
        facet normal is used (:func:`uses_exact_normal`).
    """
    outline = getattr(mesh_data, "outline", None)
    if not uses_exact_normal(outline):
        return None
    degree = int(degree)
    if degree not in mesh_data.wall_normals:
        mesh_data.wall_normals[degree] = _interpolated_normal(mesh_data, outline, degree)
    return mesh_data.wall_normals[degree]


def wall_unit_normal(mesh_data, degree):
    """The normal the wall conditions take on ``mesh_data`` (fields of ``degree - 1``):
    :func:`exact_wall_normal` where the outline allows it, else ``ufl.FacetNormal``."""
    import ufl

    normal = exact_wall_normal(mesh_data, degree)
    return ufl.FacetNormal(mesh_data.mesh) if normal is None else normal


def _interpolated_normal(mesh_data, outline, degree):
    import dolfinx

    from ..geometry.nearest import nearest_normals

    mesh = mesh_data.mesh
    V = compat.function_space(mesh, compat.lagrange_element(mesh, degree, shape=(2,)))
    normal = dolfinx.fem.Function(V)
    fdim = mesh.topology.dim - 1
    mesh.topology.create_connectivity(fdim, mesh.topology.dim)
    facets = mesh_data.facet_tags.indices[mesh_data.facet_tags.values == mesh_data.wall_tag]
    # every local node of a local wall facet, ghosts included: each rank fills its own
    # copy from the same coordinates, so no scatter is needed
    nodes = np.asarray(dolfinx.fem.locate_dofs_topological(V, fdim, facets))
    xy = V.tabulate_dof_coordinates()[nodes, :2]
    nX, nY, _ = nearest_normals(outline, xy[:, 0], xy[:, 1])
    values = normal.x.array.reshape(-1, 2)
    values[nodes, 0], values[nodes, 1] = nX, nY
    return normal
