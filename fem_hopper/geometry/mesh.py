"""gmsh meshes of a planar outline (the hopper's cross-section on ``x3 = 1``).

The outline's pieces become OpenCASCADE curves one to one (lines, circle arcs, and
B-splines with the very knots and poles of :class:`~fem_hopper.geometry.outline.Spline`),
so curved walls are meshed on the exact curve and ``order >= 2`` puts the high-order
nodes on it.  The mesh is made on one rank and distributed by
:func:`fem_hopper.compat.model_to_mesh`.

Facet tags: ``WALL_TAG`` on the wall; with ``sector=(phi0, phi1)`` the domain is the
part of the outline between the two azimuths about the axis and the cut edges get
``SYMMETRY_TAGS`` (``phi0`` first).  Cell tag ``DOMAIN_TAG``.
"""

import contextlib
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

__all__ = ["MeshData", "build_mesh", "triangulate", "gmsh_session", "WALL_TAG", "SYMMETRY_TAGS",
           "DOMAIN_TAG"]

WALL_TAG = 1
SYMMETRY_TAGS = (2, 3)
DOMAIN_TAG = 1
#: Growth of the local edge length per unit distance from the refined walls, corners and
#: axis (the default ``grading`` of the meshes; the adaptive loop keeps the axis sizes
#: with it, :func:`fem_hopper.fem.adapt.axis_sizes`).
GRADING = 0.3
_TRIANGLE_TYPE = {1: 2, 2: 9, 3: 21}  # gmsh element type of the complete Lagrange triangle
_model_counter = itertools.count()
_session_depth = [0]  # nesting of gmsh_session (gmsh 4.8 has no isInitialized)


@dataclass
class MeshData:
    """A distributed dolfinx mesh of the cross-section and what it was made from.

    Attributes:
        mesh: ``dolfinx.mesh.Mesh`` (gdim 2, geometry of degree ``order``).
        cell_tags, facet_tags: ``dolfinx.mesh.MeshTags``.
        wall_tag: facet tag of the wall.
        seconds: wall time of the gmsh meshing (geometry + generate + setOrder).
        outline: the :class:`~fem_hopper.geometry.outline.PlanarOutline` meshed (its
            exact wall normal enters the wall conditions: :mod:`fem_hopper.fem.wall_normal`).
        info: ``cells``, ``vertices``, ``nodes``, ``h_min``, ``h_max``, ``order``,
            ``mesh_seconds``, ``distribute_seconds``, ``symmetry_tags``, ``sector``.
    """

    mesh: object
    cell_tags: object
    facet_tags: object
    wall_tag: int = WALL_TAG
    seconds: float = 0.0
    info: dict = field(default_factory=dict)
    outline: object = None
    #: exact wall normals by degree (:func:`fem_hopper.fem.wall_normal.exact_wall_normal`)
    wall_normals: dict = field(default_factory=dict, repr=False)

    def area(self, quadrature_degree=8):
        """Area of the meshed domain through its (curved) geometry map, summed over ranks.

        A sector mesh gives the sector's area.  Degree 8 integrates the Jacobian of a
        cubic geometry exactly.
        """
        import ufl
        from dolfinx import fem
        from mpi4py import MPI

        dx = ufl.dx(domain=self.mesh, metadata={"quadrature_degree": int(quadrature_degree)})
        form = fem.form(fem.Constant(self.mesh, 1.0) * dx)
        return self.mesh.comm.allreduce(fem.assemble_scalar(form), op=MPI.SUM)


@contextlib.contextmanager
def gmsh_session(verbose=False):
    """A fresh gmsh model; initialises/finalises gmsh unless the caller already did.

    Safe to enter many times in one process and nested inside a user's own session.
    """
    import gmsh

    owner = not _gmsh_initialized(gmsh)
    if owner:
        try:  # gmsh >= 4.9: no SIGINT handler, so sessions also work off the main thread
            gmsh.initialize(readConfigFiles=False, interruptible=False)
        except TypeError:
            gmsh.initialize([], False)
    name = f"fem_hopper_{next(_model_counter)}"
    _session_depth[0] += 1
    try:
        gmsh.option.setNumber("General.Terminal", 1 if verbose else 0)
        gmsh.option.setNumber("General.Verbosity", 5 if verbose else 1)
        gmsh.model.add(name)
        gmsh.model.setCurrent(name)
        yield gmsh
    finally:
        try:
            gmsh.model.setCurrent(name)
            gmsh.model.remove()
        except Exception:  # noqa: BLE001 - model may already be gone after a gmsh error
            pass
        _session_depth[0] -= 1
        if owner:
            gmsh.finalize()


def _gmsh_initialized(gmsh):
    if hasattr(gmsh, "isInitialized"):  # gmsh >= 4.9
        return bool(gmsh.isInitialized())
    # gmsh 4.8 cannot tell (its API only prints an error); trust our own bookkeeping
    return _session_depth[0] > 0


def _add_outline(occ, outline):
    """OCC curves for the outline's pieces; returns the curve loop's curve tags."""
    starts = [occ.addPoint(float(p.start[0]), float(p.start[1]), 0.0) for p in outline.pieces]
    curves = []
    m = len(outline.pieces)
    for i, piece in enumerate(outline.pieces):
        v0, v1 = starts[i], starts[(i + 1) % m]
        if piece.kind == "line":
            curves.append(occ.addLine(v0, v1))
        elif piece.kind == "arc":
            # OCC arcs through 3 points must sweep less than pi: split
            k = max(1, int(math.ceil(abs(piece.sweep) / (0.6 * math.pi))))
            c = occ.addPoint(float(piece.center[0]), float(piece.center[1]), 0.0)
            verts = [v0]
            for j in range(1, k):
                x, y = piece.point(j / k)
                verts.append(occ.addPoint(float(x), float(y), 0.0))
            verts.append(v1)
            for a, b in zip(verts[:-1], verts[1:]):
                curves.append(occ.addCircleArc(a, c, b))
            occ.remove([(0, c)])
        else:
            if piece.periodic and m > 1:
                raise InputError(f"{outline.name}: a periodic spline must be the only piece")
            segments = piece.segments()
            ends = [v0] + [occ.addPoint(float(seg[0][0][0]), float(seg[0][0][1]), 0.0)
                           for seg in segments[1:]] + [v1]
            for (poles, degree, knots, mult), a, b in zip(segments, ends[:-1], ends[1:]):
                tags = [a] + [occ.addPoint(float(x), float(y), 0.0) for x, y in poles[1:-1]] + [b]
                curves.append(occ.addBSpline(tags, -1, degree, [], knots, mult))
                occ.remove([(0, t) for t in tags[1:-1]])
    return curves


def _wedge(occ, axis, phi0, phi1, radius):
    """Polygon ``{axis + r (cos phi, sin phi): 0 <= r <= radius, phi0 <= phi <= phi1}``-ish.

    The far side is a polygon outside the circle of ``radius``, so intersecting the
    outline with it cuts exactly along the two rays.
    """
    n = max(2, int(math.ceil((phi1 - phi0) / (math.pi / 8))))
    far = radius / math.cos((phi1 - phi0) / (2 * n))
    pts = [axis] + [axis + far * np.array([math.cos(a), math.sin(a)])
                    for a in np.linspace(phi0, phi1, n + 1)]
    tags = [occ.addPoint(float(x), float(y), 0.0) for x, y in pts]
    lines = [occ.addLine(tags[i], tags[(i + 1) % len(tags)]) for i in range(len(tags))]
    return occ.addPlaneSurface([occ.addCurveLoop(lines)])


def _classify_curves(gmsh, curves, axis, sector, tol):
    """Split boundary curves into wall / cut at ``phi0`` / cut at ``phi1``."""
    wall, cut0, cut1 = [], [], []
    for c in curves:
        lo, hi = gmsh.model.getParametrizationBounds(1, c)
        ts = [lo[0] + s * (hi[0] - lo[0]) for s in (0.1, 0.5, 0.9)]
        xyz = np.array(gmsh.model.getValue(1, c, ts)).reshape(-1, 3)[:, :2] - axis
        placed = False
        if sector is not None:
            for phi, bucket in ((sector[0], cut0), (sector[1], cut1)):
                d = np.array([math.cos(phi), math.sin(phi)])
                off = np.abs(xyz[:, 0] * d[1] - xyz[:, 1] * d[0])
                if np.all(off <= tol) and np.all(xyz @ d >= -tol):
                    bucket.append(c)
                    placed = True
                    break
        if not placed:
            wall.append(c)
    return wall, cut0, cut1


def _size_field(gmsh, mesh_size, wall_curves, wall_size, corner_points, corner_size, grading,
                axis_points=(), axis_size=None):
    """Background size: Threshold(Distance) toward the wall, the corners and the axis
    (a corner of the sector), their Min."""
    fld = gmsh.model.mesh.field
    thresholds = []
    for entities, key, size in ((wall_curves, "CurvesList", wall_size),
                                (corner_points, "PointsList", corner_size),
                                (axis_points, "PointsList", axis_size)):
        if size is None or not entities:
            continue
        d = fld.add("Distance")
        fld.setNumbers(d, key, list(entities))
        for opt, val in (("Sampling", 200), ("NumPointsPerCurve", 200)):
            with contextlib.suppress(Exception):  # option name depends on the gmsh version
                fld.setNumber(d, opt, val)
        t = fld.add("Threshold")
        fld.setNumber(t, "InField" if _has_infield(gmsh) else "IField", d)
        fld.setNumber(t, "SizeMin" if _has_infield(gmsh) else "LcMin", size)
        fld.setNumber(t, "SizeMax" if _has_infield(gmsh) else "LcMax", mesh_size)
        fld.setNumber(t, "DistMin", 0.0)
        fld.setNumber(t, "DistMax", max(mesh_size - size, 0.0) / grading)
        thresholds.append(t)
    if not thresholds:
        return
    m = fld.add("Min")
    fld.setNumbers(m, "FieldsList", thresholds)
    fld.setAsBackgroundMesh(m)
    if wall_size is None and corner_size is None:
        # the axis refinement alone: the sizes from the wall's curvature
        # (curvature_points) must still reach into the surface, or the p = 20 square's
        # rounded corners lose their refinement (h_min 7.6e-3 -> 1.7e-2 measured)
        return
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)


def _has_infield(gmsh):
    major, minor = (int(x) for x in gmsh.__version__.split(".")[:2])
    return (major, minor) >= (4, 8)


def _mesh_statistics(gmsh, order):
    """Counts and edge lengths from gmsh (rank 0), independent of dolfinx's version."""
    etype = _TRIANGLE_TYPE[order]
    _, nodes = gmsh.model.mesh.getElementsByType(etype)
    npe = {1: 3, 2: 6, 3: 10}[order]
    conn = np.asarray(nodes, dtype=np.int64).reshape(-1, npe)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xyz = np.zeros((int(np.max(tags)) + 1, 3))
    xyz[np.asarray(tags, dtype=np.int64)] = np.asarray(coords).reshape(-1, 3)
    tri = conn[:, :3]
    e = np.stack([xyz[tri[:, 1]] - xyz[tri[:, 0]], xyz[tri[:, 2]] - xyz[tri[:, 1]],
                  xyz[tri[:, 0]] - xyz[tri[:, 2]]], axis=1)
    h = np.linalg.norm(e, axis=2).max(axis=1)
    return {
        "cells": int(len(conn)),
        "vertices": int(len(np.unique(tri))),
        "nodes": int(len(np.unique(conn))),
        "h_min": float(h.min()),
        "h_max": float(h.max()),
    }


def build_mesh(outline, mesh_size=0.05, order=2, corner_size=None, wall_size=None, comm=None,
               sector=None, grading=GRADING, curvature_points=None, verbose=False, size_map=None,
               axis_size=None):
    """Triangle mesh of the outline (or of its sector) with tagged wall facets.

    Args:
        outline: a :class:`~fem_hopper.geometry.outline.PlanarOutline` (validated here).
        mesh_size: global target edge length.
        order: geometry order 1, 2 or 3 (high-order nodes on the curved walls).
        corner_size: edge length at the outline's corners (graded to ``mesh_size``).
        wall_size: edge length along the wall.
        comm: MPI communicator (default ``MPI.COMM_WORLD``); meshed on rank 0.
        sector: ``(phi0, phi1)`` in radians about the axis, ``phi0 < phi1 <= phi0 + 2 pi``;
            keeps the part of the domain between the two rays (symmetry reductions).
        grading: growth of the local size per unit distance away from walls/corners.
        curvature_points: if given, at most ``2 pi / curvature_points`` radians of wall
            curvature per element (gmsh ``Mesh.MeshSizeFromCurvature``): resolves the
            rounded corners of the p-norm squares.
        verbose: let gmsh print.
        size_map: optional ``f(X, Y) -> edge length`` (called on rank 0 by gmsh's size
            callback, so adaptive sizes act on the exact geometry); the mesh follows the
            smaller of it and the sizes above.
        axis_size: edge length at the axis where it is a corner of the sector (one
            narrower than the half plane), graded to ``mesh_size``.

    Returns:
        :class:`MeshData`.

    Raises:
        InputError: bad sizes, order or sector, or an invalid outline.
    """
    from mpi4py import MPI

    from .. import compat

    comm = MPI.COMM_WORLD if comm is None else comm
    order = int(order)
    if order not in _TRIANGLE_TYPE:
        raise InputError(f"mesh order = {order}: expected 1, 2 or 3")
    for key, val in (("mesh_size", mesh_size), ("corner_size", corner_size), ("wall_size", wall_size),
                     ("axis_size", axis_size)):
        if val is not None and not (math.isfinite(float(val)) and float(val) > 0):
            raise InputError(f"{key} = {val}: must be a positive length")
    if not (0 < grading):
        raise InputError(f"grading = {grading}: must be positive")
    if curvature_points is not None and not (int(curvature_points) >= 3):
        raise InputError(f"curvature_points = {curvature_points}: expected an integer >= 3")
    if sector is not None:
        phi0, phi1 = (float(a) for a in sector)
        if not (phi0 < phi1 <= phi0 + 2 * math.pi) or phi1 - phi0 < 1e-6:
            raise InputError(f"sector = {sector}: expected phi0 < phi1 <= phi0 + 2 pi (radians)")
        sector = (phi0, phi1)
    axis = np.asarray(outline.axis, dtype=float)

    outline.validate()  # on every rank: deterministic, and no rank is left waiting
    if comm.rank == 0:
        with gmsh_session(verbose) as gmsh:
            error, info = None, None
            try:
                gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", int(curvature_points or 0))
                info = _build_model(gmsh, outline, axis, float(mesh_size), order, corner_size,
                                    wall_size, sector, grading, size_map, axis_size)
            except Exception as exc:  # noqa: BLE001 - re-raised below, after telling the others
                error = exc
            comm.bcast(error, root=0)
            if error is not None:
                raise error
            t1 = time.perf_counter()
            mesh, cell_tags, facet_tags = compat.model_to_mesh(gmsh.model, comm, 0, gdim=2)
            info["distribute_seconds"] = time.perf_counter() - t1
        info = comm.bcast(info, root=0)
    else:
        import gmsh

        error = comm.bcast(None, root=0)
        if error is not None:
            raise error
        mesh, cell_tags, facet_tags = compat.model_to_mesh(gmsh.model, comm, 0, gdim=2)
        info = comm.bcast(None, root=0)
    info["ranks"] = comm.size
    return MeshData(mesh, cell_tags, facet_tags, WALL_TAG, info["mesh_seconds"], info, outline)


def triangulate(outline, mesh_size=0.05, corner_size=None, wall_size=None, sector=None,
                grading=GRADING, curvature_points=None):
    """Linear triangles of the outline from gmsh alone (no MPI, no dolfinx): for figures.

    Returns:
        ``(points (n, 2), triangles (m, 3) indices into points, info)``; ``info`` as
        in :func:`build_mesh` plus ``wall_edges`` ``(k, 2)`` (indices, wall facets).
    """
    outline.validate()
    with gmsh_session() as gmsh:
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", int(curvature_points or 0))
        info = _build_model(gmsh, outline, np.asarray(outline.axis, dtype=float), float(mesh_size),
                            1, corner_size, wall_size, sector, grading)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        index = {int(t): i for i, t in enumerate(tags)}
        xy = np.asarray(coords).reshape(-1, 3)[:, :2]
        _, nodes = gmsh.model.mesh.getElementsByType(2)
        tri = np.array([index[int(n)] for n in nodes], dtype=np.int64).reshape(-1, 3)
        edges = []
        for ent in gmsh.model.getEntitiesForPhysicalGroup(1, WALL_TAG):
            _, _, enodes = gmsh.model.mesh.getElements(1, int(ent))
            if len(enodes):
                edges.extend(index[int(n)] for n in enodes[0])
        info["wall_edges"] = np.array(edges, dtype=np.int64).reshape(-1, 2)
    return xy, tri, info


def _build_model(gmsh, outline, axis, mesh_size, order, corner_size, wall_size, sector, grading,
                 size_map=None, axis_size=None):
    """Geometry, physical groups, size fields and the mesh in the current gmsh model."""
    size = outline.size
    t0 = time.perf_counter()
    occ = gmsh.model.occ
    curves = _add_outline(occ, outline)
    surf = occ.addPlaneSurface([occ.addCurveLoop(curves)])
    surfaces = [surf]
    if sector is not None:
        radius = outline.distance_range()[1] * 1.5 + size
        wedge = _wedge(occ, axis, sector[0], sector[1], radius)
        out, _ = occ.intersect([(2, surf)], [(2, wedge)])
        surfaces = [t for d, t in out if d == 2]
        if not surfaces:
            raise InputError(f"sector = {sector}: the sector does not meet the outline")
    occ.synchronize()
    bnd = gmsh.model.getBoundary([(2, s) for s in surfaces], combined=True, oriented=False)
    bcurves = sorted({abs(t) for d, t in bnd if d == 1})
    wall, cut0, cut1 = _classify_curves(gmsh, bcurves, axis, sector, 1e-9 * size)
    gmsh.model.addPhysicalGroup(2, surfaces, DOMAIN_TAG)
    gmsh.model.addPhysicalGroup(1, wall, WALL_TAG)
    for tag, cs in zip(SYMMETRY_TAGS, (cut0, cut1)):
        if cs:
            gmsh.model.addPhysicalGroup(1, cs, tag)
    corner_pts = _model_points_near(gmsh, [c for c, _ in outline.corners()], 1e-8 * size)
    gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.0)
    # the caller decides where the axis is a corner (fem.symmetry.axis_size): None elsewhere
    axis_pts = _model_points_near(gmsh, [axis], 1e-8 * size) if axis_size is not None else []
    _size_field(gmsh, mesh_size, wall, wall_size, corner_pts, corner_size, grading, axis_pts,
                axis_size)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    if size_map is not None:
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        # gmsh >= 4.9 passes the size it computed as a sixth argument; 4.8 does not
        gmsh.model.mesh.setSizeCallback(
            lambda dim, tag, x, y, z, *lc: min([float(size_map(x, y))] + list(lc)))
    try:
        gmsh.model.mesh.generate(2)
    finally:
        if size_map is not None:
            gmsh.model.mesh.removeSizeCallback()
    if order > 1:
        gmsh.model.mesh.setOrder(order)
    seconds = time.perf_counter() - t0
    info = _mesh_statistics(gmsh, order)
    info.update(order=order, mesh_seconds=seconds, sector=sector,
                symmetry_tags=[t for t, cs in zip(SYMMETRY_TAGS, (cut0, cut1)) if cs],
                wall_curves=len(wall), corners=len(corner_pts))
    return info


def _model_points_near(gmsh, targets, tol):
    """Tags of the model's points within ``tol`` of the given coordinates."""
    if not len(targets):
        return []
    out = []
    for _, tag in gmsh.model.getEntities(0):
        x = np.array(gmsh.model.getValue(0, tag, []))[:2]
        if min(np.linalg.norm(x - np.asarray(t)) for t in targets) <= tol:
            out.append(tag)
    return out
