"""The finite-element result: point evaluation, symmetry unfolding, output points.

:class:`FESolution` is the common :class:`~fem_hopper.solution.Solution` interface over
the blocked dolfinx Function of the ten fields.

Evaluation (:meth:`FESolution.evaluate`): points in no cell but within a quarter of the
smallest cell of the curved mesh are evaluated in their nearest cell; the output mesh
(:meth:`FESolution.output_points`) splits each P_k cell into ``k^2`` linear triangles.
With a symmetry reduction the sector's solution is mapped onto the whole section.
"""

import math

import numpy as np

from .. import compat
from ..errors import ConvergenceError, InputError
from ..solution import Solution
from . import forms

__all__ = ["FESolution", "SNAP_FRACTION", "tensor_from_columns", "multiplier", "columns_from_fields"]

_T_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
#: evaluation tolerance outside the curved mesh, as a fraction of the nearest cell's
#: longest edge: a curved wall cell departs from the exact curve by an amount set by its
#: own size, not by the mesh's smallest cell (a quarter of that failed, once, the wall
#: samples of the nozzle at offset 2 and the default settings, a point 3.47e-5 outside
#: its adapted 3137-cell mesh against a tolerance of 3.27e-5)
SNAP_FRACTION = 0.25


# ---------------------------------------------------------------------------------
# Fields on the nodes <-> Cartesian T, v, L
# ---------------------------------------------------------------------------------
def tensor_from_columns(cols):
    """``(n, 10)`` node values -> ``(n, 3, 3)`` stresses."""
    T = np.empty(cols.shape[:-1] + (3, 3))
    for c, (i, j) in enumerate(_T_PAIRS):
        T[..., i, j] = T[..., j, i] = cols[..., c]
    return T


def multiplier(material, T, Lhat):
    """True multiplier ``L = Lhat c(T) / P^a`` (see :func:`forms.multiplier_factor`)."""
    factor, a = forms.multiplier_factor(material)
    nested = [[T[..., i, j] for j in range(3)] for i in range(3)]
    P = np.trace(T, axis1=-2, axis2=-1) / 3.0
    return Lhat * np.asarray(factor(nested), dtype=float) / P**a


def columns_from_fields(material, T, v, L):
    """Inverse of the above: ``(10, n)`` interpolation values."""
    out = np.empty((forms.N_FIELDS, T.shape[0]))
    for c, (i, j) in enumerate(_T_PAIRS):
        out[c] = T[:, i, j]
    out[6:9] = v.T
    factor, a = forms.multiplier_factor(material)
    nested = [[T[:, i, j] for j in range(3)] for i in range(3)]
    P = np.trace(T, axis1=-2, axis2=-1) / 3.0
    out[9] = L * P**a / np.asarray(factor(nested), dtype=float)
    return out


# ---------------------------------------------------------------------------------
# The result
# ---------------------------------------------------------------------------------
class FESolution(Solution):
    """The finite-element solution on the mesh of the cross-section.

    Attributes:
        mesh: the dolfinx mesh (geometry of degree ``degree``).
        facet_tags, wall_tag: wall facets.
        u: the blocked Function of the ten fields (velocity already normalised).
        outline: the planar outline that was meshed.
    """

    method = "fe"

    def __init__(self, material, u, mesh_data, outline, info, reduction=None):
        super().__init__(material, info)
        self.reduction = reduction
        self.u = u
        self.mesh = mesh_data.mesh
        self.facet_tags = mesh_data.facet_tags
        self.wall_tag = mesh_data.wall_tag
        self.outline = outline
        self._tree = compat.bounding_box_tree(self.mesh)
        self._cell_sizes = None  # longest edge of each owned cell, for snap_tolerances
        self._flux_form = None  # the compiled form of flow_rate

    @property
    def comm(self):
        return self.mesh.comm

    def evaluate(self, X, Y):
        """Fields at points of the plane; collective: call on every rank with the same points.

        With a symmetry reduction (``reduction``) a point is first mapped into the
        solved sector, ``x_s = M x``, and the fields there are mapped back:
        ``T(x) = M^T T(x_s) M``, ``v(x) = M^T v(x_s)``.
        """
        if self.reduction is None:
            return self._evaluate_mesh(X, Y)
        X, Y = np.broadcast_arrays(np.asarray(X, dtype=float), np.asarray(Y, dtype=float))
        shape = X.shape
        Xs, Ys, M = self.reduction.to_sector(X, Y)
        f = self._evaluate_mesh(Xs, Ys)
        T = np.einsum("nji,njk,nkl->nil", M, f["T"], M)
        v = np.einsum("nji,nj->ni", M, f["v"])
        return {"T": T.reshape(shape + (3, 3)), "v": v.reshape(shape + (3,)), "L": f["L"].reshape(shape)}

    def _evaluate_mesh(self, X, Y):
        """Fields at points of the meshed domain (the sector when reduced); collective.

        Raises:
            InputError: a point farther than :meth:`snap_tolerances` from the mesh.
        """
        X, Y = np.broadcast_arrays(np.asarray(X, dtype=float), np.asarray(Y, dtype=float))
        shape = X.shape
        values = self.nodal_columns(np.column_stack([X.ravel(), Y.ravel()]))
        T = tensor_from_columns(values)
        return {
            "T": T.reshape(shape + (3, 3)),
            "v": values[:, 6:9].reshape(shape + (3,)),
            "L": multiplier(self.material, T, values[:, 9]).reshape(shape),
        }

    def snap_tolerances(self, cells):
        """How far outside the mesh a point near each of these owned ``cells`` may lie and
        still be evaluated there: :data:`SNAP_FRACTION` of the cell's longest edge."""
        if self._cell_sizes is None:
            from .adapt import cell_geometry

            self._cell_sizes = cell_geometry(self.mesh)[1]
        cells = np.asarray(cells, dtype=np.int64)
        if len(self._cell_sizes) == 0:  # a rank without cells (MPI) is never the owner
            return np.zeros(len(cells))
        return SNAP_FRACTION * self._cell_sizes[cells]

    def min_L_over_mean_L(self):
        return float(self.info["checks"]["min_L_over_mean_L"])  # measured by the solver

    def flow_rate(self):
        """``-integral v3`` of the discrete field over the whole section (collective).

        A symmetry sector's integral times the group order.  Equals the flux
        constraint of the bordered system, ``-|Omega|`` times the velocity scale.
        """
        if self._flux_form is None:  # compiled (or looked up in the JIT cache) once per solution
            import ufl

            self._flux_form = compat.form(self.u[8] * ufl.Measure("dx", domain=self.mesh))
        q = -compat.assemble_scalar(self._flux_form, self.comm)
        return float(q * (1 if self.reduction is None else self.reduction.order))

    def errors_against(self, exact):
        """Relative L2 errors of ``P`` and ``v`` over the meshed domain against a reference.

        Args:
            exact: ``exact(X, Y) -> {"T": (..., 3, 3), "v": (..., 3)}`` on the plane, e.g.
                a radial or spectral solution's ``evaluate`` (wrapped to clamp points of
                a curved cell that fall a rounding error outside the reference's domain).

        Returns:
            ``(e_P, e_v)``.  The reference is interpolated at degree ``k + 2`` and the
            integrals use quadrature of degree ``2k + 6``, so the interpolation and
            quadrature errors are of higher order than the error of a P_k solution.
        """
        import dolfinx
        import ufl

        mesh, k = self.mesh, int(self.info["degree"])
        scalars = compat.function_space(mesh, compat.lagrange_element(mesh, k + 2))
        vectors = compat.function_space(mesh, compat.lagrange_element(mesh, k + 2, shape=(3,)))
        P_exact = dolfinx.fem.Function(scalars)
        P_exact.interpolate(lambda x: np.trace(exact(x[0], x[1])["T"], axis1=-2, axis2=-1) / 3)
        v_exact = dolfinx.fem.Function(vectors)
        v_exact.interpolate(lambda x: exact(x[0], x[1])["v"].T)
        u = self.u
        P_h = (u[0] + u[3] + u[5]) / 3
        v_h = ufl.as_vector([u[6], u[7], u[8]])
        dx = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": 2 * k + 6})

        def integral(e):
            return compat.assemble_scalar(compat.form(e * dx), mesh.comm)

        e_P = np.sqrt(integral((P_h - P_exact) ** 2) / integral(P_exact ** 2))
        dv = v_h - v_exact
        e_v = np.sqrt(integral(ufl.dot(dv, dv)) / integral(ufl.dot(v_exact, v_exact)))
        return float(e_P), float(e_v)

    def nodal_columns(self, points, tolerance=None):
        """The ten unknowns ``(T11 .. T33, v1, v2, v3, Lhat)`` at points ``(n, 2)`` of the
        meshed domain; collective (every rank passes the same points, gets all values).

        Each rank evaluates the points in the cells it owns; the results are summed
        over ranks.  A point in no cell but within ``tolerance`` (default
        :meth:`snap_tolerances`; ``numpy.inf`` to accept every point, as when moving a
        solution to another mesh of the same outline) is evaluated in its closest
        cell, i.e. that cell's polynomial is extrapolated; exactly one rank (the
        closest, lowest rank on ties) does it.

        Raises:
            InputError: a point farther than ``tolerance`` from the mesh.
        """
        from mpi4py import MPI

        points = np.asarray(points, dtype=float).reshape(-1, 2)
        pts = np.zeros((len(points), 3))
        pts[:, :2] = points
        cells = compat.owned_colliding_cells(self.mesh, self._tree, pts)
        found = cells >= 0
        count = self.comm.allreduce(found.astype(np.int64), op=MPI.SUM)
        missing = np.flatnonzero(count == 0)
        if len(missing):
            near, dist = compat.nearest_owned_cells(self.mesh, pts[missing])
            # element-wise minima need the buffer interface (pickled MIN compares arrays)
            dist = np.ascontiguousarray(dist, dtype=np.float64)
            best = np.empty_like(dist)
            self.comm.Allreduce(dist, best, op=MPI.MIN)
            mine = np.where(dist == best, self.comm.rank, self.comm.size).astype(np.int64)
            owner = np.empty_like(mine)
            self.comm.Allreduce(mine, owner, op=MPI.MIN)
            chosen = owner == self.comm.rank
            if tolerance is None:  # the nearest cell's own tolerance, from its owner
                allowed = np.where(chosen, self.snap_tolerances(near), 0.0)
                self.comm.Allreduce(MPI.IN_PLACE, allowed, op=MPI.MAX)
            else:
                allowed = np.full(len(missing), float(tolerance))
            if np.any(best > allowed):
                bad = int(np.argmax(best > allowed))
                raise InputError(
                    f"output.probes: point (X, Y) = ({pts[missing[bad], 0]:.6g}, "
                    f"{pts[missing[bad], 1]:.6g}) lies outside the meshed cross-section "
                    f"(distance {best[bad]:.3g} > {allowed[bad]:.3g})")
            cells[missing[chosen]] = near[chosen]
            found[missing[chosen]] = True
            count[missing] = 1
        values, failure = np.zeros((len(pts), forms.N_FIELDS)), None
        if found.any():
            outside = np.zeros(len(pts), dtype=bool)
            outside[missing] = True
            try:
                values[found] = self._eval(pts[found], cells[found], outside[found])
            except ConvergenceError as exc:  # raised on every rank, not only this one
                failure = str(exc)
        failures = [f for f in self.comm.allgather(failure) if f]
        if failures:
            raise ConvergenceError(failures[0])
        values = self.comm.allreduce(values, op=MPI.SUM)
        return values / count[:, None]

    def _eval(self, pts, cells, outside):
        """The unknowns at ``pts`` in their local ``cells``, point by point where the
        batch fails.  On coarse curved cells (P2, P3 cells at a tight fillet) dolfinx's
        pull-back can diverge for a point on the wall of another mesh: inside the
        convex hull of a cell's nodes, or within the snap tolerance, but outside the
        curved cell.  Then the other cells holding it are tried, and then the point
        moved toward a cell's midpoint by a thousandth, then a hundredth of the way
        (a wall node moves by less than the snap tolerance)."""
        try:
            return compat.eval_function(self.u, pts, cells)
        except RuntimeError:
            pass
        nodes, x = compat.cell_geometry_nodes(self.mesh), self.mesh.geometry.x
        out = np.empty((len(pts), forms.N_FIELDS))
        for i, (point, cell) in enumerate(zip(pts, cells)):
            holding = [cell]
            if not outside[i]:
                others = compat.owned_colliding_cells(self.mesh, self._tree, point[None], every=True)[0]
                holding += [c for c in others if c != cell]
            tries = [(point, c) for c in holding]
            for c in holding:
                middle = x[nodes[c]].mean(axis=0)
                tries += [(point + t * (middle - point), c) for t in (1e-3, 1e-2)]
            for where, candidate in tries:
                try:
                    out[i] = compat.eval_function(self.u, where[None], [candidate])[0]
                    break
                except RuntimeError:
                    continue
            else:
                raise ConvergenceError(
                    f"fe: the solution cannot be evaluated at (X, Y) = ({point[0]:.6g}, {point[1]:.6g}):"
                    " the pull-back of its curved cells diverges; try a finer fe.mesh_size")
        return out

    def owned_cell_ids(self):
        """Global indices of this rank's owned cells (the ``parent_cell`` of output triangles)."""
        start = self.mesh.topology.index_map(self.mesh.topology.dim).local_range[0]
        return start + np.arange(compat.owned_cells(self.mesh))

    def output_points(self, cell_values=None):
        """Mesh nodes and a linear sub-triangulation for field output (collective).

        Each P_k cell is split into ``k^2`` linear triangles through its geometry nodes
        (the nodes are matched to the reference lattice ``(i/k, j/k)`` by the affine
        map of the cell's vertices, so no node ordering is assumed), so P3 fields are
        shown faithfully.  Gathered to rank 0 and broadcast, so every rank returns the
        same arrays and the following collective :meth:`evaluate` sees the same points.

        With a symmetry reduction the sector's triangulation is copied by every group
        element onto the whole cross-section (nodes on the cuts merged).

        Args:
            cell_values: optional array over this rank's owned cells (e.g. the error
                indicator; 2-D for several values per cell); returned per output
                triangle (its parent cell's value).

        Returns:
            ``(X, Y, triangles)``: node coordinates and ``(n, 3)`` vertex indices, and
            with ``cell_values`` a fourth item, the values per triangle.
        """
        X, Y, tri, values = self._mesh_output_points(cell_values)
        if self.reduction is None:
            tri = _counter_clockwise(X, Y, tri)
            return (X, Y, tri) if cell_values is None else (X, Y, tri, values)
        pts = np.column_stack([X, Y, np.zeros_like(X)])
        images = np.concatenate([pts @ E.T for E in self.reduction.elements])
        # a mirror image reverses the triangles' orientation: reoriented below
        tris = np.concatenate([tri + j * len(X) for j in range(self.reduction.order)])
        scale = max(float(np.abs(pts).max()), 1e-300)
        key = np.round(images[:, :2] / scale * 1e10).astype(np.int64)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        X, Y = images[first, 0].copy(), images[first, 1].copy()
        out = X, Y, _counter_clockwise(X, Y, inverse[tris])
        if cell_values is None:
            return out
        return out + (np.concatenate([values] * self.reduction.order),)

    def _mesh_output_points(self, cell_values=None):
        nodes = compat.cell_geometry_nodes(self.mesh)[: compat.owned_cells(self.mesh)]
        # the geometry's degree (P4 fields live on cubic geometry: fem.options.geometry_order)
        k = geometry_degree(nodes.shape[1])
        x = self.mesh.geometry.x[:, :2]
        gid = np.asarray(self.mesh.geometry.input_global_indices, dtype=np.int64)
        tri, parent = _sub_triangles(x, nodes, k)
        values = np.zeros(len(tri)) if cell_values is None else np.asarray(cell_values)[parent]
        used = np.unique(tri) if len(tri) else np.zeros(0, dtype=np.int64)
        parts = self.comm.gather((gid[used], x[used], gid[tri], values), root=0)
        if self.comm.rank == 0:
            ids = np.concatenate([p[0] for p in parts])
            xy = np.concatenate([p[1] for p in parts])
            glob_tri = np.concatenate([p[2].reshape(-1, 3) for p in parts])
            uniq, first = np.unique(ids, return_index=True)
            tri_out = np.searchsorted(uniq, glob_tri)
            out = (xy[first, 0].copy(), xy[first, 1].copy(), tri_out.astype(np.int64),
                   np.concatenate([p[3] for p in parts]))
        else:
            out = None
        return self.comm.bcast(out, root=0)


def _counter_clockwise(X, Y, tri):
    """``tri`` with every triangle turned counter-clockwise in the (X, Y) plane."""
    tri = np.array(tri, dtype=np.int64)
    if len(tri) == 0:
        return tri
    area2 = ((X[tri[:, 1]] - X[tri[:, 0]]) * (Y[tri[:, 2]] - Y[tri[:, 0]])
             - (X[tri[:, 2]] - X[tri[:, 0]]) * (Y[tri[:, 1]] - Y[tri[:, 0]]))
    flip = area2 < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    return tri


def geometry_degree(nodes_per_cell):
    """The degree ``k`` of a Lagrange triangle with ``(k + 1) (k + 2) / 2`` nodes."""
    k = int(round((math.sqrt(8 * nodes_per_cell + 1) - 3) / 2))
    if (k + 1) * (k + 2) // 2 != nodes_per_cell:
        raise ValueError(f"{nodes_per_cell} nodes per cell: not a complete Lagrange triangle")
    return k


def _sub_triangles(x, cell_nodes, k):
    """``k^2`` linear triangles per P_k cell, in local geometry-node indices, and their cells.

    The first three geometry nodes of a cell are its vertices (every dolfinx
    version); the others are placed on the lattice ``(i, j) / k`` through the
    inverse affine map of the vertex triangle and rounded.  A cell whose nodes do not
    map one-to-one (a badly curved cell) falls back to its vertex triangle.
    """
    n_cells = len(cell_nodes)
    if n_cells == 0:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    if k == 1 or cell_nodes.shape[1] == 3:
        return cell_nodes[:, :3].astype(np.int64), np.arange(n_cells)
    lattice = {}
    for i in range(k + 1):
        for j in range(k + 1 - i):
            lattice[(i, j)] = len(lattice)
    local = []
    for i in range(k):
        for j in range(k - i):
            local.append((lattice[(i, j)], lattice[(i + 1, j)], lattice[(i, j + 1)]))
            if i + j < k - 1:
                local.append((lattice[(i + 1, j)], lattice[(i + 1, j + 1)], lattice[(i, j + 1)]))
    local = np.array(local)
    p = x[cell_nodes]  # (n, m, 2)
    A = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], axis=-1)  # columns: edge vectors
    xi = np.linalg.solve(A[:, None, :, :], (p - p[:, :1])[..., None])[..., 0] * k
    ij = np.rint(xi).astype(np.int64)
    code = ij[..., 0] * (k + 1) + ij[..., 1]
    valid = np.all(np.all(ij >= 0, axis=-1) & (ij.sum(axis=-1) <= k), axis=1)
    codes = np.array([i * (k + 1) + j for (i, j) in lattice])
    order = np.full((n_cells, len(lattice)), -1, dtype=np.int64)
    for slot, c in enumerate(codes):
        hit = code == c
        ok = hit.sum(axis=1) == 1
        valid &= ok
        order[ok, slot] = cell_nodes[ok][hit[ok]]
    out = [order[valid][:, local].reshape(-1, 3)]
    out.append(cell_nodes[~valid, :3])
    cells = np.arange(n_cells)
    parent = np.concatenate([np.repeat(cells[valid], len(local)), cells[~valid]])
    return np.concatenate(out).astype(np.int64), parent
