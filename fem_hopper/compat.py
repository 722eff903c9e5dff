"""Every difference between the dolfinx versions the project supports.

Debian 12 ships dolfinx 0.5.2, Debian 13 ships 0.9.0; the shims below also follow the
names that survive into 0.10 where they exist.  No other module looks at
``dolfinx.__version__``: code elsewhere calls these functions instead.

Import this module only where dolfinx is needed (it imports dolfinx).
"""

import contextlib
import logging
import os
import re
import time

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
    "dg0_element",
    "dofmap_array",
    "function_space",
    "mesh_cell",
    "bounding_box_tree",
    "form",
    "create_vector",
    "create_matrix",
    "assemble_vector",
    "assemble_matrix",
    "assemble_matrix_local",
    "local_to_global_dofs",
    "assemble_scalar",
    "owned_size",
    "owned_cells",
    "eval_function",
    "owned_colliding_cells",
    "element_degree",
    "ufl_mesh",
    "cell_geometry_nodes",
    "nearest_owned_cells",
    "create_mesh",
    "write_vtk_functions",
    "quiet_jit",
    "jit_call",
]

DOLFINX_VERSION = tuple(int(x) for x in dolfinx.__version__.split(".")[:2])
_NEW = DOLFINX_VERSION >= (0, 7)  # basix.ufl elements, lower-case functionspace, bb_tree


def model_to_mesh(model, comm, rank=0, gdim=2):
    """gmsh model -> ``(mesh, cell_tags, facet_tags)`` on every rank of ``comm``."""
    from dolfinx.io import gmshio

    out = jit_call(lambda: gmshio.model_to_mesh(model, comm, rank, gdim=gdim))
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


def dg0_element(mesh):
    """Piecewise-constant element (one value per cell: error indicators)."""
    if _NEW:
        import basix.ufl

        return basix.ufl.element("DG", mesh.basix_cell(), 0)
    return ufl.FiniteElement("DG", mesh.ufl_cell(), 0)


def dofmap_array(V):
    """Dof indices of every local cell, ``(n_cells, dofs_per_cell)`` (AdjacencyList in 0.5)."""
    dofmap = V.dofmap.list
    if hasattr(dofmap, "array"):
        return np.asarray(dofmap.array, dtype=np.int64).reshape(dofmap.num_nodes, -1)
    return np.asarray(dofmap, dtype=np.int64)


def mixed_element(elements):
    if _NEW:
        import basix.ufl

        return basix.ufl.mixed_element(list(elements))
    return ufl.MixedElement(list(elements))


def function_space(mesh, element):
    if _NEW:
        return jit_call(lambda: dolfinx.fem.functionspace(mesh, element))
    return jit_call(lambda: dolfinx.fem.FunctionSpace(mesh, element))


def bounding_box_tree(mesh):
    tdim = mesh.topology.dim
    if _NEW:
        return dolfinx.geometry.bb_tree(mesh, tdim)
    return dolfinx.geometry.BoundingBoxTree(mesh, tdim)


def form(ufl_form, form_compiler_options=None, jit_options=None):
    """Compile a UFL form (``form_compiler_params``/``jit_params`` before 0.6)."""
    import inspect

    params = inspect.signature(dolfinx.fem.form).parameters
    kwargs = {}
    if "form_compiler_options" in params:
        kwargs["form_compiler_options"] = form_compiler_options or {}
        kwargs["jit_options"] = jit_options or {}
    else:
        kwargs["form_compiler_params"] = form_compiler_options or {}
        kwargs["jit_params"] = jit_options or {}
    return jit_call(lambda: dolfinx.fem.form(ufl_form, **kwargs))


@contextlib.contextmanager
def quiet_jit():
    """Silence the INFO lines FFCx and the C compiler's build log on every JIT compilation.

    Forms, function spaces (their elements) and meshes (their coordinate element) are
    compiled on first use; those lines are not for users.
    """
    previous = logging.root.manager.disable
    logging.disable(max(previous, logging.INFO))
    try:
        yield
    finally:
        logging.disable(previous)


#: a C file of the JIT cache older than this, with no module built from it, was left by
#: an interrupted compilation (a compile takes seconds to a minute)
STALE_JIT_SECONDS = 300.0
_JIT_WAIT_SECONDS = 600.0


def jit_call(build, stale_seconds=STALE_JIT_SECONDS, wait_seconds=_JIT_WAIT_SECONDS):
    """``build()`` under :func:`quiet_jit`, robust to a half-written JIT cache entry.

    FFCx waits for a module whose C file exists (another process compiling it) and gives
    up with ``TimeoutError`` after its timeout (10 s), naming the file.  A compilation
    interrupted earlier (Ctrl-C, a killed run) leaves such a file for ever, and every later
    run would fail there.  So: while the file is young, another process is compiling: wait
    on (retry); once it is older than ``stale_seconds`` it is stale: remove it and compile.

    Raises:
        HopperError: still waiting after ``wait_seconds`` (one line naming the file).
    """
    from .errors import HopperError

    start = time.monotonic()
    while True:
        with quiet_jit():
            try:
                return build()
            except TimeoutError as exc:
                match = re.search(r"remove (\S+\.c)\)", str(exc))
                if match is None:
                    raise
                path = match.group(1)
        with contextlib.suppress(FileNotFoundError):
            if time.time() - os.path.getmtime(path) > stale_seconds:
                os.remove(path)  # left by an interrupted compilation
                continue
        if time.monotonic() - start > wait_seconds:
            raise HopperError(f"form compilation: still waiting for {path} after "
                              f"{wait_seconds:.0f} s (another process compiling it, or a stale "
                              f"file): remove it and run again") from None


def create_vector(compiled_form):
    """Ghosted PETSc vector for a compiled linear form."""
    import dolfinx.fem.petsc as fp

    return fp.create_vector(compiled_form)


def create_matrix(compiled_form):
    import dolfinx.fem.petsc as fp

    return fp.create_matrix(compiled_form)


def assemble_vector(vec, compiled_form):
    """Zero ``vec``, assemble into it and sum the ghost contributions into owners."""
    import dolfinx.fem.petsc as fp
    from petsc4py import PETSc

    with vec.localForm() as local:
        local.set(0.0)
    fp.assemble_vector(vec, compiled_form)
    vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    return vec


def assemble_matrix(mat, compiled_form):
    import dolfinx.fem.petsc as fp

    mat.zeroEntries()
    fp.assemble_matrix(mat, compiled_form, bcs=[])
    mat.assemble()
    return mat


def assemble_matrix_local(mat, compiled_form):
    """Add a bilinear form's cell matrices into ``mat`` through ``mat``'s own scalar
    local-to-global map (dolfinx's "unrolled" insertion; ``mat`` is not zeroed or
    assembled here).

    For matrices dolfinx did not create, such as a bordered system whose rows are the
    form's dofs plus extra ones: no copy of a dolfinx matrix into it.  Same call in 0.5
    (the compiled form is the C++ form) and 0.9 (it wraps it as ``_cpp_object``).
    """
    import dolfinx.cpp
    import dolfinx.fem.petsc  # noqa: F401  (loads dolfinx.cpp.fem.petsc)

    cpp_form = getattr(compiled_form, "_cpp_object", compiled_form)
    constants = dolfinx.cpp.fem.pack_constants(cpp_form)
    coefficients = dolfinx.cpp.fem.pack_coefficients(cpp_form)
    dolfinx.cpp.fem.petsc.assemble_matrix(mat, cpp_form, constants, coefficients, [], True)
    return mat


def local_to_global_dofs(V):
    """Global index of every local (owned, then ghost) scalar dof of a blocked space."""
    index_map, bs = V.dofmap.index_map, V.dofmap.index_map_bs
    lo, hi = index_map.local_range
    nodes = np.concatenate([np.arange(lo, hi, dtype=np.int64),
                            np.asarray(index_map.ghosts, dtype=np.int64)])
    return (nodes[:, None] * bs + np.arange(bs, dtype=np.int64)).ravel()


def assemble_scalar(compiled_form, comm):
    """Global value of a compiled functional (summed over ranks)."""
    from mpi4py import MPI

    return comm.allreduce(dolfinx.fem.assemble_scalar(compiled_form), op=MPI.SUM)


def owned_size(V):
    """Number of owned entries of a function's array (nodes times block size)."""
    return V.dofmap.index_map.size_local * V.dofmap.index_map_bs


def owned_cells(mesh):
    """Number of cells owned by this rank (they come first in the local numbering)."""
    return mesh.topology.index_map(mesh.topology.dim).size_local


def eval_function(u, points, cells):
    """``u`` at ``points`` (``(n, 3)``) in the given local ``cells``: array ``(n, value_size)``."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    out = u.eval(points, np.asarray(cells, dtype=np.int32))
    return np.asarray(out).reshape(len(points), -1)


def owned_colliding_cells(mesh, tree, points, every=False):
    """First *owned* cell containing each point (``-1`` where none on this rank); with
    ``every``, the list of all owned cells containing each point instead.

    Ghost cells are skipped so that, in parallel, every point is found by the rank(s)
    owning a cell that contains it.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    if _NEW:
        candidates = dolfinx.geometry.compute_collisions_points(tree, points)
    else:
        candidates = dolfinx.geometry.compute_collisions(tree, points)
    cells = dolfinx.geometry.compute_colliding_cells(mesh, candidates, points)
    n_owned = owned_cells(mesh)
    links = [found[found < n_owned] for found in map(cells.links, range(len(points)))]
    if every:
        return links
    return np.array([found[0] if len(found) else -1 for found in links], dtype=np.int32)


def element_degree(V):
    """Polynomial degree of a function space's element (a method in 0.5, a property later)."""
    degree = V.ufl_element().degree
    return int(degree() if callable(degree) else degree)


def ufl_mesh(u):
    """The UFL domain of a Function (``extract_unique_domain`` in newer UFL)."""
    try:
        from ufl.domain import extract_unique_domain
    except ImportError:  # UFL 2022 (dolfinx 0.5)
        return u.ufl_domain()
    return extract_unique_domain(u)


def cell_geometry_nodes(mesh):
    """Geometry node indices of every local cell: array ``(n_cells, nodes_per_cell)``.

    ``mesh.geometry.dofmap`` is an AdjacencyList in 0.5 and a 2D array from 0.7 on.
    """
    dofmap = mesh.geometry.dofmap
    if hasattr(dofmap, "array"):
        n_cells = dofmap.num_nodes
        return np.asarray(dofmap.array, dtype=np.int64).reshape(n_cells, -1)
    return np.asarray(dofmap, dtype=np.int64)


def nearest_owned_cells(mesh, points, candidates=8):
    """Closest *owned* cell to each point and the distance to it (convex hull of its nodes).

    For points a little outside the meshed domain (curved P_k walls cut high-curvature
    corners).  The ``candidates`` cells with the nearest node midpoints are measured
    exactly with ``dolfinx.geometry.squared_distance`` (same call in 0.5 and 0.9).

    Returns:
        ``(cells, distances)``: ``-1`` and ``inf`` on a rank without owned cells.
    """
    from scipy.spatial import cKDTree

    points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    n_owned = owned_cells(mesh)
    cells = np.full(len(points), -1, dtype=np.int32)
    dist = np.full(len(points), np.inf)
    if n_owned == 0 or len(points) == 0:
        return cells, dist
    nodes = cell_geometry_nodes(mesh)[:n_owned]
    mid = mesh.geometry.x[nodes].mean(axis=1)
    k = min(int(candidates), n_owned)
    _, near = cKDTree(mid[:, :2]).query(points[:, :2], k=k)
    near = np.asarray(near, dtype=np.int32).reshape(len(points), k)
    d2 = dolfinx.geometry.squared_distance(mesh, mesh.topology.dim, near.ravel(),
                                           np.repeat(points, k, axis=0))
    d2 = np.asarray(d2).reshape(len(points), k)
    best = np.argmin(d2, axis=1)
    rows = np.arange(len(points))
    return near[rows, best], np.sqrt(d2[rows, best])


def create_mesh(comm, cells, x, degree):
    """A triangle mesh of geometry degree ``degree`` from nodes and cells.

    Args:
        cells: ``(n, (k+1)(k+2)/2)`` node indices per cell in dolfinx's node order (as
            :func:`cell_geometry_nodes` returns them); may be empty on all ranks but one.
        x: ``(m, 2)`` node coordinates.
    """
    import dolfinx.mesh

    cells = np.asarray(cells, dtype=np.int64)
    x = np.ascontiguousarray(x, dtype=float)
    if _NEW:
        import basix.ufl

        # equispaced geometry nodes, as gmsh writes them and as dolfinx's gmsh reader
        # declares them; basix's default variant (GLL-warped) reads the same nodes as a
        # different curve (a reloaded P3 mesh's dofs 5e-3 off the saved ones)
        domain = ufl.Mesh(basix.ufl.element("Lagrange", "triangle", degree, shape=(x.shape[1],),
                                            lagrange_variant=basix.LagrangeVariant.equispaced))
    else:
        domain = ufl.Mesh(ufl.VectorElement("Lagrange", ufl.triangle, degree, dim=x.shape[1]))
    return jit_call(lambda: dolfinx.mesh.create_mesh(comm, cells, x, domain))


def write_vtk_functions(comm, path, functions, time=0.0):
    """Arbitrary-order Lagrange output (``dolfinx.io.VTKFile``, a .pvd + .vtu per rank).

    Every Function must live on the same mesh with elements of the mesh's degree.
    """
    with dolfinx.io.VTKFile(comm, path, "w") as f:
        f.write_function(list(functions), time)
