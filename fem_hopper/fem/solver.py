"""The finite-element solve: mesh, initial guess, Newton with continuation, checks, result.

:func:`solve_fe` runs the whole pipeline on a shape or a planar outline; the result is
an :class:`FESolution`, the common :class:`~fem_hopper.solution.Solution` interface
over the dolfinx Functions.

Initial guess: the radial solution of the cone with the shape's mean half-angle (for a
general outline: the cone of equal cross-section area), interpolated at the nodes;
nodes outside that cone take the value on its wall along their ray.

Continuation, when the direct (exact) Newton solve fails, or at once for shapes other
than the cone, whose guess is only approximate (option ``continuation``):
first Gauss-Newton steps with a line search on the functional ``J`` (descent
directions even where the exact Hessian is indefinite) followed by exact Newton, then
a path in the wall friction from ``mu_w = 0`` to the target with the same two phases,
halving the step on failure.  Every attempt is recorded in ``info["continuation"]``.

Symmetry (option ``symmetry``, :mod:`.symmetry`): with ``"auto"`` the mesh is the
sector between adjacent mirror lines of outline and gravity (the half plane for a
single line, and for the cone), with least-squares mirror conditions on the cuts; the
result is evaluated on the whole cross-section through the group.

Evaluation (:meth:`FESolution.evaluate`): points in no cell but within a quarter of the
smallest cell of the curved mesh are evaluated in their nearest cell; the output mesh
(:meth:`FESolution.output_points`) splits each P_k cell into ``k^2`` linear triangles.

Physical checks after convergence: ``T`` positive definite and ``L > 0`` at every
node, and the wall traction opposing the slip (``NotPhysicalError``); no convergence
raises ``ConvergenceError`` with the SNES reason.
"""

import math
import time

import numpy as np
import ufl

from .. import compat, progress
from ..errors import ConvergenceError, InputError, NotPhysicalError
from ..solution import Solution
from . import forms
from .options import DEFAULT_DEGREE, DEFAULT_MESH_SIZE
from .problem import FluxConstrainedProblem
from .symmetry import choose_reduction

__all__ = ["FESolution", "solve_fe", "solve_scene", "SNAP_FRACTION"]

_T_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
_DIRECT_STEPS = 8
_FRICTION_TOL = 1e-3  # allowed relative wall traction along the slip
SNAP_FRACTION = 0.25  # of the smallest cell: evaluation tolerance outside the curved mesh
_SNES_REASONS = {
    -1: "function domain error", -2: "function count exceeded", -3: "linear solve failed",
    -4: "residual became NaN", -5: "maximum iterations reached", -6: "line search failed",
    -7: "inner solve failed", -8: "local minimum (Jacobian singular?)", -9: "trust region collapsed",
    -10: "Jacobian domain error", -11: "diverged",
}


def snes_reason(reason):
    return f"SNES reason {reason} ({_SNES_REASONS.get(reason, 'diverged')})"


# ---------------------------------------------------------------------------------
# Fields on the nodes <-> Cartesian T, v, L
# ---------------------------------------------------------------------------------
def _tensor_from_columns(cols):
    """``(n, 10)`` node values -> ``(n, 3, 3)`` stresses."""
    T = np.empty(cols.shape[:-1] + (3, 3))
    for c, (i, j) in enumerate(_T_PAIRS):
        T[..., i, j] = T[..., j, i] = cols[..., c]
    return T


def _multiplier(material, T, Lhat):
    """True multiplier ``L = Lhat c(T) / P^a`` (see :func:`forms.multiplier_factor`)."""
    factor, a = forms.multiplier_factor(material)
    nested = [[T[..., i, j] for j in range(3)] for i in range(3)]
    P = np.trace(T, axis1=-2, axis2=-1) / 3.0
    return Lhat * np.asarray(factor(nested), dtype=float) / P**a


def _columns_from_fields(material, T, v, L):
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
        functions: collapsed Functions for output: ``"T11" ... "T33"``, ``"v"`` (vector),
            ``"P"``, ``"L"`` (nodal values of the true multiplier).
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
        self._functions = None
        # points this close to the mesh are evaluated in their nearest cell
        self._h_min = float(mesh_data.info.get("h_min", 0.0))
        self.snap_tolerance = SNAP_FRACTION * self._h_min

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

        Each rank evaluates the points in the cells it owns; the results are summed
        over ranks so that every rank returns the full arrays.  A point in no cell but
        within :attr:`snap_tolerance` of the mesh (inside the exact outline, outside
        the curved P_k cells near a high-curvature corner) is evaluated in its closest
        cell, i.e. that cell's polynomial is extrapolated by less than a quarter of
        the smallest cell; exactly one rank (the closest, lowest rank on ties) does it.

        Raises:
            InputError: a point farther than :attr:`snap_tolerance` from the mesh.
        """
        from mpi4py import MPI

        X, Y = np.broadcast_arrays(np.asarray(X, dtype=float), np.asarray(Y, dtype=float))
        shape = X.shape
        pts = np.zeros((X.size, 3))
        pts[:, 0], pts[:, 1] = X.ravel(), Y.ravel()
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
            if np.any(best > self.snap_tolerance):
                bad = missing[int(np.argmax(best > self.snap_tolerance))]
                raise InputError(
                    f"output.probes: point (X, Y) = ({pts[bad, 0]:.6g}, {pts[bad, 1]:.6g}) lies "
                    f"outside the meshed cross-section (distance {best.max():.3g} > "
                    f"{self.snap_tolerance:.3g})")
            mine = np.where(dist == best, self.comm.rank, self.comm.size).astype(np.int64)
            owner = np.empty_like(mine)
            self.comm.Allreduce(mine, owner, op=MPI.MIN)
            chosen = owner == self.comm.rank
            cells[missing[chosen]] = near[chosen]
            found[missing[chosen]] = True
            count[missing] = 1
        values = np.zeros((len(pts), forms.N_FIELDS))
        if found.any():
            values[found] = compat.eval_function(self.u, pts[found], cells[found])
        values = self.comm.allreduce(values, op=MPI.SUM)
        values /= count[:, None]
        T = _tensor_from_columns(values)
        return {
            "T": T.reshape(shape + (3, 3)),
            "v": values[:, 6:9].reshape(shape + (3,)),
            "L": _multiplier(self.material, T, values[:, 9]).reshape(shape),
        }

    def output_points(self):
        """Mesh nodes and a linear sub-triangulation for field output (collective).

        Each P_k cell is split into ``k^2`` linear triangles through its geometry nodes
        (the nodes are matched to the reference lattice ``(i/k, j/k)`` by the affine
        map of the cell's vertices, so no node ordering is assumed), so P3 fields are
        shown faithfully.  Gathered to rank 0 and broadcast, so every rank returns the
        same arrays and the following collective :meth:`evaluate` sees the same points.

        With a symmetry reduction the sector's triangulation is copied by every group
        element onto the whole cross-section (nodes on the cuts merged).

        Returns:
            ``(X, Y, triangles)``: node coordinates and ``(n, 3)`` vertex indices.
        """
        X, Y, tri = self._mesh_output_points()
        if self.reduction is None:
            return X, Y, tri
        pts = np.column_stack([X, Y, np.zeros_like(X)])
        images = np.concatenate([pts @ E.T for E in self.reduction.elements])
        tris = np.concatenate([tri + j * len(X) for j in range(self.reduction.order)])
        scale = max(float(np.abs(pts).max()), 1e-300)
        key = np.round(images[:, :2] / scale * 1e10).astype(np.int64)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        return images[first, 0].copy(), images[first, 1].copy(), inverse[tris]

    def _mesh_output_points(self):
        nodes = compat.cell_geometry_nodes(self.mesh)[: compat.owned_cells(self.mesh)]
        k = compat.element_degree(self.u.function_space)
        x = self.mesh.geometry.x[:, :2]
        gid = np.asarray(self.mesh.geometry.input_global_indices, dtype=np.int64)
        tri = _sub_triangles(x, nodes, k)
        used = np.unique(tri) if len(tri) else np.zeros(0, dtype=np.int64)
        parts = self.comm.gather((gid[used], x[used], gid[tri]), root=0)
        if self.comm.rank == 0:
            ids = np.concatenate([p[0] for p in parts])
            xy = np.concatenate([p[1] for p in parts])
            glob_tri = np.concatenate([p[2].reshape(-1, 3) for p in parts])
            uniq, first = np.unique(ids, return_index=True)
            tri_out = np.searchsorted(uniq, glob_tri)
            out = (xy[first, 0].copy(), xy[first, 1].copy(), tri_out.astype(np.int64))
        else:
            out = None
        return self.comm.bcast(out, root=0)

    @property
    def functions(self):
        """Collapsed Functions (built on first use) for XDMF output."""
        if self._functions is None:
            self._functions = _collapsed_functions(self.material, self.u)
        return self._functions


def _sub_triangles(x, cell_nodes, k):
    """``k^2`` linear triangles per P_k cell, in local geometry-node indices.

    The first three geometry nodes of a cell are its vertices (every dolfinx
    version); the others are placed on the lattice ``(i, j) / k`` through the
    inverse affine map of the vertex triangle and rounded.  A cell whose nodes do not
    map one-to-one (a badly curved cell) falls back to its vertex triangle.
    """
    n_cells = len(cell_nodes)
    if n_cells == 0:
        return np.zeros((0, 3), dtype=np.int64)
    if k == 1 or cell_nodes.shape[1] == 3:
        return cell_nodes[:, :3].astype(np.int64)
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
    return np.concatenate(out).astype(np.int64)


def _collapsed_functions(material, u):
    import dolfinx

    V = u.function_space
    mesh = V.mesh
    degree = compat.element_degree(V)
    nodes = u.x.array.reshape(-1, forms.N_FIELDS)
    S = compat.function_space(mesh, compat.lagrange_element(mesh, degree))
    W = compat.function_space(mesh, compat.lagrange_element(mesh, degree, shape=(3,)))
    # Blocked spaces of one scalar element share the node numbering; checked, not assumed.
    xs, xv = S.tabulate_dof_coordinates(), V.tabulate_dof_coordinates()
    xw = W.tabulate_dof_coordinates()
    if xs.shape != xv.shape or not (np.allclose(xs, xv) and np.allclose(xw, xv)):
        raise RuntimeError("collapsed spaces do not share the node numbering of the mixed space")
    out = {}
    T = _tensor_from_columns(nodes)
    for c, name in enumerate(forms.FIELDS[:6]):
        f = dolfinx.fem.Function(S, name=name)
        f.x.array[:] = nodes[:, c]
        out[name] = f
    v = dolfinx.fem.Function(W, name="v")
    v.x.array[:] = nodes[:, 6:9].ravel()
    out["v"] = v
    P = dolfinx.fem.Function(S, name="P")
    P.x.array[:] = np.trace(T, axis1=1, axis2=2) / 3.0
    out["P"] = P
    L = dolfinx.fem.Function(S, name="L")
    L.x.array[:] = _multiplier(material, T, nodes[:, 9])
    out["L"] = L
    return out


# ---------------------------------------------------------------------------------
# The solve
# ---------------------------------------------------------------------------------
def _guess_cone(domain, outline):
    """Half-angle (radians) of the cone whose radial solution is the initial guess."""
    if hasattr(domain, "mean_half_angle"):
        return float(domain.mean_half_angle)
    return math.atan(math.sqrt(outline.area() / math.pi))


def _is_axis_circle(outline):
    """A single full circle about the axis (a cone drawn in CAD): the guess is exact."""
    pieces = getattr(outline, "pieces", ())
    if len(pieces) != 1 or getattr(pieces[0], "kind", "") != "arc":
        return False
    arc = pieces[0]
    return (abs(abs(arc.angle1 - arc.angle0) - 2 * math.pi) < 1e-12
            and float(np.hypot(*arc.center)) <= 1e-12 * arc.radius)


def _interpolate_radial(u, radial, material, axis=(0.0, 0.0)):
    R = math.tan(radial.theta_w) * (1.0 - 1e-12)

    def values(x):
        X, Y = x[0] - axis[0], x[1] - axis[1]
        rho = np.hypot(X, Y)
        s = np.minimum(1.0, R / np.maximum(rho, 1e-300))  # clamp to the guess cone's wall
        f = radial.evaluate(X * s, Y * s)
        return _columns_from_fields(material, f["T"], f["v"], f["L"])

    u.interpolate(values)
    u.x.scatter_forward()


def _measures(mesh_data, quadrature_degree):
    """``dx``, the wall ``ds`` and the mirror cuts' ``ds`` (``None`` without a sector)."""
    md = {"quadrature_degree": int(quadrature_degree)}
    dx = ufl.Measure("dx", domain=mesh_data.mesh, metadata=md)
    ds = ufl.Measure("ds", domain=mesh_data.mesh, subdomain_data=mesh_data.facet_tags, metadata=md)
    cuts = tuple(mesh_data.info.get("symmetry_tags") or ())
    return dx, ds(mesh_data.wall_tag), (ds(cuts) if cuts else None)


def _check_inputs(degree, mesh_size, mu_w, gravity):
    if degree not in (1, 2, 3):
        raise InputError(f"fe.degree = {degree}: expected 1, 2 or 3")
    if not (mesh_size > 0 and math.isfinite(mesh_size)):
        raise InputError(f"fe.mesh_size = {mesh_size}: must be a positive length")
    if not (mu_w >= 0 and math.isfinite(mu_w)):
        raise InputError(f"material.mu_w = {mu_w}: wall friction must be a finite number >= 0")
    g = np.asarray(gravity, dtype=float).reshape(-1)
    if g.size != 3 or not np.all(np.isfinite(g)) or np.linalg.norm(g) == 0:
        raise InputError(f"gravity = {gravity!r}: expected a nonzero 3-vector")
    return g


def _physical_check(material, u, dx, ds_wall):
    """Raise NotPhysicalError unless T > 0, L > 0 at the nodes and friction opposes slip."""
    from mpi4py import MPI

    comm = u.function_space.mesh.comm
    n_owned = compat.owned_size(u.function_space) // forms.N_FIELDS
    nodes = u.x.array.reshape(-1, forms.N_FIELDS)[:n_owned]
    T = _tensor_from_columns(nodes)
    eig = np.linalg.eigvalsh(T).min(axis=1) if len(T) else np.array([np.inf])
    L = _multiplier(material, T, nodes[:, 9]) if len(T) else np.array([np.inf])
    eig_min = comm.allreduce(float(eig.min()), op=MPI.MIN)
    L_min = comm.allreduce(float(L.min()), op=MPI.MIN)
    if eig_min <= 0:
        raise NotPhysicalError(f"fe: stress not positive definite (smallest eigenvalue {eig_min:.3g})")
    if L_min <= 0:
        raise NotPhysicalError(f"fe: plastic multiplier L not positive (min {L_min:.3g})")
    wrong, scale = forms.friction_sign_functionals(u, dx, ds_wall)
    wrong = compat.assemble_scalar(compat.form(wrong), comm)
    scale = compat.assemble_scalar(compat.form(scale), comm)
    if scale > 0 and wrong > _FRICTION_TOL * scale:
        raise NotPhysicalError(
            f"fe: wall traction along the slip (relative {wrong / scale:.3g}): friction sign violated")
    return {"min_stress_eigenvalue": eig_min, "min_L": L_min,
            "friction_sign_violation": wrong / scale if scale > 0 else 0.0}


def _velocity_scale(u, mesh):
    """``-1 / v3(0, 0)`` (collective)."""
    from mpi4py import MPI

    tree = compat.bounding_box_tree(mesh)
    cells = compat.owned_colliding_cells(mesh, tree, np.zeros((1, 3)))
    v3 = 0.0
    found = int(cells[0] >= 0)
    if found:
        v3 = float(compat.eval_function(u, np.zeros((1, 3)), cells)[0, 8])
    found = mesh.comm.allreduce(found, op=MPI.SUM)
    if found == 0:
        raise InputError("hopper: the axis point (0, 0) is not inside the cross-section")
    v3 = mesh.comm.allreduce(v3 if cells[0] >= 0 else 0.0, op=MPI.SUM) / found
    if not (v3 < 0):
        raise NotPhysicalError(f"fe: material does not flow toward the apex on the axis (v3(0,0) = {v3:.3g})")
    return -1.0 / v3


class _Attempts:
    """Runs Newton solves from saved states and records the path."""

    def __init__(self, problem, mu_constant, u, settings):
        self.problem, self.mu, self.u, self.settings = problem, mu_constant, u, settings
        self.path, self.iterations, self.history = [], 0, []
        self.timings = {"compile_seconds": 0.0, "assemble_seconds": 0.0, "solve_seconds": 0.0}

    def run(self, mu_w, snes_type, start, hessian="exact", **overrides):
        self.u.x.array[:] = start
        self.mu.value = mu_w
        problem = self.problem
        settings = dict(self.settings, **overrides)
        problem.setup(snes_type=snes_type, hessian=hessian, objective=hessian != "exact", **settings)
        ok, reason, its, seconds = problem.solve()
        for key in ("compile_seconds", "assemble_seconds"):
            self.timings[key] = problem.timings[key]
        self.timings["solve_seconds"] += seconds
        self.iterations += its
        self.history.append(problem.residual_history)
        self.path.append({"mu_w": float(mu_w), "snes_type": snes_type, "hessian": hessian,
                          "iterations": int(its), "converged": bool(ok), "reason": int(reason)})
        problem.destroy_snes()
        finite = bool(np.all(np.isfinite(self.u.x.array)))
        return ok and finite, reason

    def globalised(self, mu_w, snes_type, start):
        """Gauss-Newton descent on ``J`` to a loose tolerance, then exact Newton."""
        ok, reason = self.run(mu_w, "newtonls", start, hessian="gauss-newton", rtol=1e-4,
                              max_iterations=max(60, self.settings["max_iterations"]))
        if not ok and reason != -5:  # keep going from an unfinished descent, not from garbage
            return ok, reason
        if not np.all(np.isfinite(self.u.x.array)):
            return False, reason
        return self.run(mu_w, snes_type, self.u.x.array.copy())


def _solve_with_continuation(attempts, mu_w, snes_type, continuation, guess, guess_is_close=True):
    """Direct exact Newton; then Gauss-Newton globalisation; then a friction path.

    With continuation enabled the direct attempt is capped at ``_DIRECT_STEPS`` steps:
    from a good guess exact Newton needs 2-4, and beyond that the globalised path is
    cheaper than a struggling line search.
    """
    cap = {"max_iterations": min(_DIRECT_STEPS, attempts.settings["max_iterations"])} if continuation else {}
    if guess_is_close or not continuation:
        ok, reason = attempts.run(mu_w, snes_type, guess, **cap)
        if ok or not continuation:
            return ok, reason
    ok, reason = attempts.globalised(mu_w, snes_type, guess)
    if ok:
        return ok, reason
    # friction continuation from the frictionless wall
    ok, reason = attempts.globalised(0.0, snes_type, guess)
    if not ok:
        return ok, reason
    state, done, step = attempts.u.x.array.copy(), 0.0, mu_w
    while done < mu_w:
        target = min(mu_w, done + step)
        ok, reason = attempts.globalised(target, snes_type, state)
        if ok:
            state, done = attempts.u.x.array.copy(), target
            step *= 1.5
        else:
            step *= 0.5
            if step < 1e-3 * max(mu_w, 1e-300) or len(attempts.path) > 40:
                attempts.u.x.array[:] = state
                return False, reason
    return True, reason


def solve_fe(domain, material, mu_w, gravity=(0.0, 0.0, -1.0), degree=DEFAULT_DEGREE,
             mesh_size=DEFAULT_MESH_SIZE, corner_size=None, wall_size=None, curvature_points=24,
             quadrature_degree=0, snes_type="newtonls", linear_solver="mumps", petsc_options="",
             rtol=1e-10, atol=1e-12, max_iterations=30, continuation=True, symmetry="none",
             comm=None, jit_options=None):
    """Solve the similarity equations by finite elements on the cross-section.

    Args:
        domain: a shape (:mod:`fem_hopper.geometry.shapes`) or a planar outline
            (:class:`~fem_hopper.geometry.outline.PlanarOutline`).
        material: a :mod:`fem_hopper.materials` material.
        mu_w: wall friction coefficient.
        gravity: unit vector ``rho g`` in the hopper frame (``scene.gravity()``).
        degree: Lagrange degree of the fields and of the geometry (1, 2, 3).
        mesh_size, corner_size, wall_size, curvature_points: mesh options.
        quadrature_degree: 0 for the default ``2 degree + 2``.
        snes_type: ``"newtonls"`` or ``"newtontr"``.
        linear_solver: ``"mumps"`` or ``"iterative"``.
        petsc_options: PETSc options string passed through to this solve.
        rtol, atol, max_iterations: SNES tolerances.
        continuation: try trust region and a friction path when Newton fails.
        symmetry: ``"auto"``: solve on the smallest sector the outline's and gravity's
            mirror symmetry allow (:mod:`.symmetry`), results on the whole section;
            ``"none"``: the whole cross-section (the default here; scenes default to auto).
        comm: MPI communicator (default COMM_WORLD).

    Returns:
        :class:`FESolution` with ``v3(0, 0) = -1``.

    Raises:
        InputError, ConvergenceError, NotPhysicalError.
    """
    import dolfinx
    from mpi4py import MPI

    from ..geometry.mesh import build_mesh
    from ..geometry.outline import PlanarOutline, outline_from_shape
    from ..radial import solve_radial

    comm = MPI.COMM_WORLD if comm is None else comm
    degree, mesh_size, mu_w = int(degree), float(mesh_size), float(mu_w)
    gravity = _check_inputs(degree, mesh_size, mu_w, gravity)
    q = int(quadrature_degree) or 2 * degree + 2
    t_start = time.perf_counter()
    outline = domain if isinstance(domain, PlanarOutline) else outline_from_shape(domain)
    if np.linalg.norm(np.asarray(outline.axis, dtype=float)) > 1e-12 * outline.size:
        raise InputError("hopper: the outline's axis point must be the origin (0, 0)")
    reduction = choose_reduction(outline, gravity, symmetry)
    progress.report(f"fe: meshing (P{degree}, h = {mesh_size:g}"
                    + (", symmetry sector {:g}..{:g} deg".format(*np.degrees(reduction.sector))
                       if reduction is not None else "") + ")")
    mesh_data = build_mesh(outline, mesh_size=mesh_size, order=degree, corner_size=corner_size,
                           wall_size=wall_size, comm=comm, curvature_points=curvature_points or None,
                           sector=None if reduction is None else reduction.sector)
    mesh_seconds = time.perf_counter() - t_start
    mesh = mesh_data.mesh
    progress.report(f"fe: {mesh_data.info.get('cells', '?')} cells in {mesh_seconds:.2f} s; "
                    "compiling forms (first time per degree and law: tens of seconds)")

    V = compat.function_space(mesh, compat.lagrange_element(mesh, degree, shape=(forms.N_FIELDS,)))
    u = dolfinx.fem.Function(V, name="fields")
    theta_g = _guess_cone(domain, outline)
    radial = solve_radial(material, theta_g, mu_w)
    _interpolate_radial(u, radial, material)
    guess = u.x.array.copy()
    dx, ds_wall, ds_cuts = _measures(mesh_data, q)
    flux = forms.flux_functional(u, dx)
    flux_target = compat.assemble_scalar(compat.form(flux, jit_options=jit_options), comm)

    from petsc4py import PETSc

    mu_constant = dolfinx.fem.Constant(mesh, PETSc.ScalarType(mu_w))
    terms = forms.residual_terms(u, material, gravity, mu_constant, dx, ds_wall, ds_cuts)
    problem = FluxConstrainedProblem(u, terms, flux, flux_target, forms.FIELDS.index("v3"),
                                     jit_options=jit_options)
    settings = dict(linear_solver=linear_solver, rtol=rtol, atol=atol,
                    max_iterations=max_iterations, petsc_options=petsc_options)
    attempts = _Attempts(problem, mu_constant, u, settings)
    try:
        # a cone's guess is its radial solution: exact Newton converges from it directly
        close = getattr(domain, "name", "") == "cone" or _is_axis_circle(outline)
        ok, reason = _solve_with_continuation(attempts, mu_w, snes_type, continuation, guess, close)
    finally:
        problem.destroy()
    if not ok:
        raise ConvergenceError(
            f"fe: Newton did not converge ({snes_reason(reason)}) after "
            f"{len(attempts.path)} attempt(s); try fe.snes_type, a finer fe.mesh_size or "
            "fe.continuation = true")
    alpha = _velocity_scale(u, mesh)
    arr = u.x.array.reshape(-1, forms.N_FIELDS)
    arr[:, 6:10] *= alpha  # the equations are homogeneous of degree one in (v, Lhat)
    checks = _physical_check(material, u, dx, ds_wall)
    info = {
        "method": "fe",
        "degree": degree,
        "mesh_size": mesh_size,
        "quadrature_degree": q,
        "dofs": int(V.dofmap.index_map.size_global * forms.N_FIELDS + 1),
        "cells": int(mesh_data.info.get("cells", 0)),
        "ranks": comm.size,
        "newton_iterations": attempts.iterations,
        "residual_history": attempts.history,
        "continuation": attempts.path if len(attempts.path) > 1 else [],
        "guess_half_angle_deg": math.degrees(theta_g),
        "velocity_scale": alpha,
        # Q = -int v3 dX dY over the whole cross-section (the constraint: exact on the mesh)
        "flow_rate": -alpha * flux_target * (1 if reduction is None else reduction.order),
        "symmetry": None if reduction is None else {"sector": list(reduction.sector),
                                                     "order": reduction.order},
        "mesh_seconds": mesh_seconds,
        **attempts.timings,
        "total_seconds": time.perf_counter() - t_start,
        "checks": checks,
        "snes_type": snes_type,
        "linear_solver": linear_solver,
    }
    return FESolution(material, u, mesh_data, outline, info, reduction)


def solve_scene(scene):
    """Solve a validated scene with the ``[fe]`` options."""
    opts = scene.data["fe"]
    # CAD outlines are meshed as drawn (star-shaped or not); analytic shapes keep their
    # name (the cone's radial guess is exact)
    domain = scene.outline() if scene.data["hopper"]["shape"] == "outline" else scene.shape()
    return solve_fe(
        domain, scene.material(), scene.mu_w, gravity=scene.gravity(),
        degree=opts["degree"], mesh_size=opts["mesh_size"], corner_size=opts["corner_size"],
        wall_size=opts["wall_size"], curvature_points=opts["curvature_points"],
        quadrature_degree=opts["quadrature_degree"], snes_type=opts["snes_type"],
        linear_solver=opts["linear_solver"], petsc_options=opts["petsc_options"],
        rtol=opts["rtol"], atol=opts["atol"], max_iterations=opts["max_iterations"],
        continuation=opts["continuation"], symmetry=opts["symmetry"])
