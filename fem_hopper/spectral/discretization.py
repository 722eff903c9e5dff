"""The collocation grid of one scene and the discrete system on it (residual, sparse Jacobian).

The grid is ``N`` Chebyshev-Gauss-Radau nodes in ``Theta`` times the azimuth nodes of
the reduction chosen by :class:`PeriodReduction`.  Unknowns are stored field-major, each field
as its node values (``Theta`` index major).

The residual is a pointwise function of the fields and of their ``d/dTheta`` and
``d/dPhi`` (:mod:`.equations`), and those derivatives are linear in the node values
(Kronecker products of the 1-D collocation matrices).  The exact Jacobian is therefore

    ``J[e, f] = diag(dR_e/du_f) + diag(dR_e/du_f,Theta) D_Theta + diag(dR_e/du_f,Phi) D_Phi[f]``

with the pointwise partials obtained by complex-step differentiation through the same
residual code (and the material functions), assembled in ``scipy.sparse``.
"""

import math

import numpy as np
import scipy.sparse as sp

from . import collocation as col
from .equations import EQUATION_PARITY, EQUATIONS, FIELDS, PARITY, PointData, pointwise_residual

__all__ = ["PeriodReduction", "Discretization"]

_STEP = 1e-30  # complex step: no subtractive cancellation, any tiny value works


class PeriodReduction:
    """Which symmetry of the scene shrinks the azimuthal grid.

    Attributes:
        name: ``"axisymmetric"``, ``"rotation+mirror"``, ``"rotation"``, ``"mirror"``
            or ``"none"``.
        period: azimuthal period of the grid, ``2 pi / order``.
        order: rotation order used (1 = none; 0 only for the axisymmetric case).
        parity: ``True`` if mirror parity halves the grid (cosine/sine collocation).
        swirl: ``False`` when the odd fields vanish identically (axisymmetric + mirror).
    """

    def __init__(self, name, order, parity, swirl=True):
        self.name = name
        self.order = order
        self.period = 2.0 * math.pi / order if order > 0 else 2.0 * math.pi
        self.parity = parity
        self.swirl = swirl

    @property
    def axisymmetric(self):
        return self.order == 0

    def describe(self):
        return {"reduction": self.name, "rotation_order": self.order, "mirror_parity": self.parity,
                "period_rad": self.period}

    @classmethod
    def for_scene(cls, shape, gravity, mode="auto"):
        """The reduction for ``mode`` in ``auto | rotation | mirror | none``."""
        from ..errors import InputError

        g = np.asarray(gravity, dtype=float)
        vertical = abs(g[0]) < 1e-14 and abs(g[1]) < 1e-14
        mirror_ok = bool(shape.mirror) and abs(g[1]) < 1e-14
        order = int(shape.rotation_order) if vertical else 1  # 0: axisymmetric
        if mode == "auto":
            if order == 0 and mirror_ok:
                return cls("axisymmetric", 0, False, swirl=False)
            name = "rotation+mirror" if (mirror_ok and order != 1) else (
                "mirror" if mirror_ok else ("rotation" if order > 1 else "none"))
            return cls(name, order, mirror_ok)
        if mode == "rotation":
            return cls("rotation", order, False)
        if mode == "mirror":
            if not mirror_ok:
                raise InputError("spectral.symmetry = 'mirror': the scene has no mirror plane x2 = 0")
            return cls("mirror", 1, True)
        if mode == "none":
            return cls("none", 1, False)
        raise InputError(f"spectral.symmetry = {mode!r}: expected auto, rotation, mirror or none")


class Discretization:
    """Collocation grid and discrete system for one reduction.

    The residual is evaluated on the grid ``G``: the ``N`` Radau nodes times the
    azimuth nodes of the period (only ``phi >= 0`` with mirror parity).  An even field
    has an unknown at every node of ``G``; an odd field is zero at ``phi = 0`` and has
    unknowns at ``phi > 0`` only, and odd equations (whose residual vanishes there
    identically) are imposed at ``phi > 0`` only, so the system stays square.

    Args:
        n_theta: Chebyshev-Gauss-Radau nodes ``N`` in ``Theta``.
        n_phi: Fourier nodes ``M`` (odd) over the reduction's period (ignored when
            axisymmetric, where ``M = 1``).
        reduction: a :class:`PeriodReduction`.
        theta_ref: ``theta_w`` of the mapped coordinate ``Theta``.
        phi_map: optional :class:`~.collocation.AzimuthMap`; the Fourier nodes are
            equispaced in its variable ``tau`` and ``d/dPhi = (1/phi'(tau)) d/dtau``.
        theta_map: optional :class:`~.collocation.WallMap`; ``Theta = theta_ref xi(x)``
            with the Radau nodes ``x`` (identity: ``xi = (1 + x) / 2``).
    """

    def __init__(self, n_theta, n_phi, reduction, theta_ref, phi_map=None, theta_map=None):
        self.N = int(n_theta)
        self.reduction = reduction
        self.M = 1 if reduction.axisymmetric else int(n_phi)
        self.theta_ref = float(theta_ref)
        self.theta_map = theta_map if theta_map is not None else col.WallMap()
        self.x = col.radau_nodes(self.N)
        self.w = col.barycentric_weights(self.x)
        self.Theta = self.theta_ref * self.theta_map.xi(self.x)
        D_theta = col.differentiation_matrix(self.x, self.w) / (
            self.theta_ref * self.theta_map.dxi(self.x))[:, None]
        M = self.M
        self.phi_map = phi_map if phi_map is not None else col.AzimuthMap()
        self.tau_full = col.fourier_nodes(M, reduction.period)
        self.phi_full = self.phi_map.phi(self.tau_full)
        D_full = col.fourier_differentiation(M, reduction.period)
        D_full = D_full / self.phi_map.dphi(self.tau_full)[:, None]
        parity = reduction.parity or (reduction.axisymmetric and not reduction.swirl)
        if parity:
            c = (M - 1) // 2
            self.Mg = c + 1
            self.phi = self.phi_full[c:]
            self._ext = {p: col.parity_extension(M, p) for p in (1, -1)}
            restrict = np.eye(M)[c:]
            self._eq_cols = {1: np.arange(self.Mg), -1: np.arange(1, self.Mg)}
        else:
            self.Mg = M
            self.phi = self.phi_full
            self._ext = {1: np.eye(M), -1: np.eye(M)}
            restrict = np.eye(M)
            self._eq_cols = {1: np.arange(M), -1: np.arange(M)}
        self.parity = parity
        self.npts = self.N * self.Mg
        # Per parity: value, d/dTheta and d/dPhi on G from the unknowns of one field.
        eye_t = sp.identity(self.N, format="csr")
        K_theta = sp.kron(sp.csr_matrix(D_theta), sp.identity(self.Mg), format="csr")
        self._ops = {}
        for p in (1, -1):
            S = sp.kron(eye_t, sp.csr_matrix(restrict @ self._ext[p]), format="csr")
            D_phi = sp.kron(eye_t, sp.csr_matrix(restrict @ D_full @ self._ext[p]), format="csr")
            self._ops[p] = (S, K_theta @ S, D_phi)
        self._cols = {p: self._ext[p].shape[1] for p in (1, -1)}
        self.fields = [f for f in FIELDS if self._cols[PARITY[f]] > 0]
        self.equations = [e for e in EQUATIONS if self._eq_cols[EQUATION_PARITY[e]].size > 0]
        self._size = {f: self.N * self._cols[PARITY[f]] for f in self.fields}
        self.unknowns = sum(self._size.values()) + 1  # + alpha of the normalisation
        self._rows = {}
        for e in self.equations:
            cols = self._eq_cols[EQUATION_PARITY[e]]
            self._rows[e] = (np.arange(self.N)[:, None] * self.Mg + cols[None, :]).ravel()
        if sum(r.size for r in self._rows.values()) + 1 != self.unknowns:
            raise AssertionError("collocation system is not square")
        self.Theta_pts = np.repeat(self.Theta, self.Mg)
        # Row weights: with a map that is flat at break angles (SegmentMap) the
        # d/dPhi terms carry 1/phi'(tau), huge next to a break; weighting those rows by
        # phi'(tau) (i.e. writing the equations in tau) keeps the Newton merit function
        # balanced.  The discrete solution is the same (rows scaled by nonzero weights).
        if getattr(self.phi_map, "flat_at_breaks", False):
            wphi = self.phi_map.dphi(self.tau_full)[-self.Mg:] if parity else \
                self.phi_map.dphi(self.tau_full)
            wpts = np.tile(wphi, self.N)
            self._row_weight = np.concatenate([wpts[self._rows[e]] for e in self.equations] + [np.ones(1)])
        else:
            self._row_weight = None
        self.Phi_pts = np.tile(self.phi, self.N)
        self.wall = self.Theta_pts == self.Theta[0]
        # Velocity scale fixed at the node next to the pole at phi = 0.  The same node
        # in every reduction, so that the replaced equation (hence the discrete
        # solution) does not depend on the reduction.
        self.norm_point = np.zeros(self.npts, dtype=bool)
        self.norm_point[(self.N - 1) * self.Mg + int(np.argmin(np.abs(self.phi)))] = True

    # -- geometry ------------------------------------------------------------------
    def points(self, C, dC, gravity):
        """:class:`~.equations.PointData` of the nodes of ``G`` for a wall ``C`` and gravity."""
        return PointData(self.Theta_pts, self.Phi_pts, self.theta_ref, C, dC, gravity,
                         self.wall, self.norm_point)

    # -- unknown vector <-> fields -----------------------------------------------------
    def split(self, u):
        """Ten arrays of field values on ``G`` (zeros for fields absent from the reduction).

        ``u`` ends with ``alpha``, which is not a field.
        """
        out, k = [], 0
        for f in FIELDS:
            if f in self.fields:
                n = self._size[f]
                out.append(self._ops[PARITY[f]][0] @ u[k:k + n])
                k += n
            else:
                out.append(np.zeros(self.npts, dtype=u.dtype))
        return out

    def join(self, fields):
        """Unknown vector from a dict ``name -> values on G``."""
        parts = []
        for f in self.fields:
            v = np.asarray(fields[f], dtype=float).reshape(self.N, self.Mg)
            if PARITY[f] == -1 and self.parity:
                v = v[:, 1:]
            parts.append(v.ravel())
        parts.append(np.zeros(1))  # alpha
        return np.concatenate(parts)

    def full_period(self, u):
        """Dict ``name -> (N, M)`` node values over the whole period (mirror rebuilt)."""
        out, k = {}, 0
        for f in FIELDS:
            if f in self.fields:
                n = self._size[f]
                vals = u[k:k + n].reshape(self.N, -1)
                out[f] = vals @ self._ext[PARITY[f]].T
                k += n
            else:
                out[f] = np.zeros((self.N, self.M))
        return out

    # -- the discrete system -------------------------------------------------------------
    def _pieces(self, u):
        """Values, ``d/dTheta`` and ``d/dPhi`` of the ten fields on ``G`` (zeros if absent).

        One sparse product with the stacked operators of every field (the grids are small:
        thirty separate products cost more in Python than in arithmetic).
        """
        stack = self.__dict__.get("_stack")
        if stack is None:
            blocks = [sp.block_diag([self._ops[PARITY[f]][kind] for f in self.fields])
                      for kind in range(3)]
            stack = self._stack = sp.hstack([sp.vstack(blocks), sp.csr_matrix((3 * len(self.fields)
                                                                                 * self.npts, 1))],
                                            format="csr")
        y = (stack @ u).reshape(3, len(self.fields), self.npts)
        zero = np.zeros(self.npts)
        out = ([], [], [])
        for f in FIELDS:
            j = self.fields.index(f) if f in self.fields else None
            for kind in range(3):
                out[kind].append(zero if j is None else y[kind, j])
        return out

    def residual(self, u, problem, pts):
        vals, uT, uP = self._pieces(u)
        res = pointwise_residual(problem.material, problem.mu_w, pts, vals, uT, uP,
                                 problem.stress_scale, alpha=u[-1])
        parts = [res[EQUATIONS.index(e)][self._rows[e]] for e in self.equations]
        parts.append(vals[6][self.norm_point] + 1.0)  # normalisation Vr = -1
        R = np.concatenate(parts)
        return R if self._row_weight is None else R * self._row_weight

    def alpha(self, u):
        """The normalisation shift ``alpha`` (a discretisation-error indicator)."""
        return float(u[-1])

    def _partials(self, u, problem, pts):
        """Pointwise partials ``dR_e/d(u_f, u_f,Theta, u_f,Phi)`` on each equation's rows.

        One complex-step perturbation per field and kind (value, d/dTheta, d/dPhi): the
        material functions are differentiated exactly, pointwise.  The residual is
        pointwise, so all perturbations go through it in one batched call (arrays of
        shape ``(perturbations, nodes)``): the grids are small enough that the cost of a
        call is Python's, not the arithmetic's.

        Returns:
            dict ``(ie, jf, kind) -> partials on the rows of equation ie``, only the
            combinations that are not identically zero at ``u``.
        """
        vals, uT, uP = self._pieces(u)
        kinds = (0, 1) if self.M == 1 else (0, 1, 2)
        batch = [(jf, FIELDS.index(f), kind) for jf, f in enumerate(self.fields) for kind in kinds]
        args = []
        for kind, arrays in enumerate((vals, uT, uP)):
            args.append([])
            for k, v in enumerate(arrays):
                hit = np.array([kk == k and kd == kind for _, kk, kd in batch])
                args[-1].append(v[None, :] + (1j * _STEP) * hit[:, None] if hit.any() else v)
        res = pointwise_residual(problem.material, problem.mu_w, pts, *args,
                                 problem.stress_scale, alpha=u[-1])
        out = {}
        for ie, e in enumerate(self.equations):
            d = np.imag(np.broadcast_to(res[EQUATIONS.index(e)], (len(batch), self.npts)))
            d = d[:, self._rows[e]] / _STEP
            for b in np.flatnonzero(np.any(d != 0.0, axis=1)):
                out[(ie, batch[b][0], batch[b][2])] = d[b]
        return out

    def _pattern(self, active):
        """The fixed sparsity of the Jacobian for a set of active ``(ie, jf, kind)`` terms.

        Every term ``diag(d) op[kind][rows_e]`` contributes ``d[r] * a`` at the entries
        ``(r, c, a)`` of its (fixed) collocation matrix; the map ``slot`` sends each of
        them to its place in the CSC arrays, so a Jacobian is one ``bincount`` instead
        of one sparse product per term and a ``bmat`` (the assembly this replaced; the
        time per Jacobian now is in ``bench/results/speed.md``).
        """
        row_off = np.cumsum([0] + [self._rows[e].size for e in self.equations])
        col_off = np.cumsum([0] + [self._size[f] for f in self.fields])
        rows, cols, coef, terms = [], [], [], []
        sliced = {}  # the rows of an operator, shared by the fields of one parity
        for key in sorted(active):
            ie, jf, kind = key
            parity = PARITY[self.fields[jf]]
            if (parity, kind, ie) not in sliced:
                sliced[parity, kind, ie] = self._ops[parity][kind][self._rows[self.equations[ie]]].tocoo()
            op = sliced[parity, kind, ie]
            rows.append(op.row + row_off[ie])
            cols.append(op.col + col_off[jf])
            coef.append(op.data)
            terms.append((key, op.row))
        n = self.unknowns
        # the border: alpha in flow_rt on the pole ring, and the normalisation row
        ie = self.equations.index("flow_rt")
        ring = np.arange(self._rows["flow_rt"].size)
        rows.append(ring + row_off[ie])
        cols.append(np.full(ring.size, n - 1))
        coef.append(np.ones(ring.size))
        pick = self._ops[1][0][self.norm_point].tocoo()
        jv = self.fields.index("V_r")
        rows.append(np.full(pick.nnz, n - 1))
        cols.append(pick.col + col_off[jv])
        coef.append(pick.data)
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        linear = cols.astype(np.int64) * n + rows
        keys, slot = np.unique(linear, return_inverse=True)
        indptr = np.searchsorted(keys // n, np.arange(n + 1)).astype(np.int32)
        return {"terms": terms, "coef": np.concatenate(coef), "slot": slot, "nnz": keys.size,
                "indices": (keys % n).astype(np.int32), "indptr": indptr, "rows": rows,
                "border": (ring, pick.nnz)}

    def jacobian(self, u, problem, pts):
        """Exact sparse Jacobian (complex-step partials times collocation matrices).

        Assembled into a sparsity pattern computed once per set of active terms
        (:meth:`_pattern`); exact zeros are dropped, so the matrix (and SuperLU's
        column ordering of it) is the one of the plain sparse-product assembly.
        """
        partials = self._partials(u, problem, pts)
        key = frozenset(partials)
        cache = self.__dict__.setdefault("_patterns", {})
        if key not in cache:
            cache.clear()  # the active set changes rarely (first step, continuation)
            cache[key] = self._pattern(key)
        pat = cache[key]
        scale = [partials[k][r] for k, r in pat["terms"]]
        ring, n_pick = pat["border"]
        scale.append(pts.pole_ring[self._rows["flow_rt"]][ring])
        scale.append(np.ones(n_pick))
        data = np.concatenate(scale) * pat["coef"]
        if self._row_weight is not None:
            data = data * self._row_weight[pat["rows"]]
        values = np.bincount(pat["slot"], weights=data, minlength=pat["nnz"])
        J = sp.csc_matrix((values, pat["indices"].copy(), pat["indptr"].copy()),
                          shape=(self.unknowns, self.unknowns))
        J.eliminate_zeros()
        return J
