"""The nonlinear problem and its PETSc SNES: Newton on ``grad J = 0`` with a flux constraint.

The unknown of SNES is the augmented vector ``z = (u, m)``: the FE coefficients ``u``
(a dolfinx Function) and one Lagrange multiplier ``m`` of the global flux constraint
``int_Omega v3 = q``.  Residual and Jacobian are the bordered system::

    F(z) = [ grad J(u) + m b ]        dF = [ H   b ]      b = d/du int v3  (constant)
           [ b.u - q         ]             [ b^T 0 ]      H = Hessian of J (exact, UFL)

Layout: the augmented vector has the FE dofs in dolfinx's global order and ``m`` as
the last global entry, owned by the last rank, so no index mapping is needed.  The
bordered AIJ matrix is preallocated once per problem (the sparsity never changes): on one
rank straight from the cells' dofs (:mod:`.sparsity`), under MPI from the sparsity of a
coupling form assembled by dolfinx; it carries the FE space's local-to-global
map, so dolfinx assembles ``H`` straight into it (``compat.assemble_matrix_local``, the
same in dolfinx 0.5 and 0.9 and in parallel); the border entries are added after it.
The matrix is kept across SNES set-ups (continuation attempts, Hessian kinds).

Chord steps.  An exact Newton step that cut the residual norm by at least
:data:`REUSE_AFTER_FRESH` has left the iterate deep in Newton's basin, where the
Hessian barely changes over the remaining steps: the next step reuses the factorised
Hessian (one residual and one back-substitution instead of an assembly and a
factorisation, which are most of a step's time), and so does each step after a chord
step that cut the residual by :data:`REUSE_AFTER_CHORD`; a chord step that contracts
less hands the next step a fresh Hessian again.  Gauss-Newton steps never reuse (their
matrix is not the Jacobian, and their phase ends at a loose tolerance anyway).  The
convergence test is the residual's, as for exact steps, so the converged state is the
same to the SNES tolerances.

A solve that fails after chord steps is run again with a fresh Hessian at every step,
from where it stopped if its residual fell, else from its start.  Measured where this
was needed: the 4:1 slot at target 2.5e-5, on its seventh mesh, stopped at the chord
step after a fresh one that had cut the residual to 3e-9, and the friction path that
followed diverged; and a capped direct attempt of the estimate's fallback ran out of
steps at 1.1e-8 (the globalised solve then did the rest).

Measured on the demo's MN square (``bench/bench_chord_steps.py``,
``bench/results/chord_steps.md``; P3, last of two meshes): after the Gauss-Newton descent
the exact steps cut the residual 1600x, 170x and 60x (not the linear solve: GMRES on the
factorisation to a relative 1e-13 gives the same steps; nor the slip smoothing:
``SLIP_REGULARISATION`` 100 times larger gives about the same; the cause is not known),
and three chord steps after the first cut it 12x, 9x and 9x; the P3 solves factorise 7
Hessians instead of 9.

Linear solvers (option ``linear_solver``):

* ``"mumps"``: ``preonly`` + symmetric-indefinite ``LDL^T`` (MUMPS ``cholesky`` on the
  symmetric bordered matrix), the default; its pivoting copes with the zero diagonal
  entry of the border.
* ``"iterative"``: right-preconditioned GMRES with additive Schwarz (overlap 2) on the
  bordered matrix and MUMPS LU on each subdomain (see ``DEFAULT_PETSC_OPTIONS`` for why
  not a field split); under MPI it needs 2-4 iterations on the p = 20 square.  The
  border couples every ``v3`` dof, so the subdomains are large: robust, not scalable.

Any PETSc option can be passed through (``petsc_options``: e.g.
``"-snes_monitor -ksp_type gmres"``); they are applied under this problem's own
options prefix, after the defaults, so they override them.
"""

import time
from itertools import count

import numpy as np
import ufl
from petsc4py import PETSc

from .. import compat, progress
from ..errors import InputError
from . import forms
from .adapt import cell_size_function
from .mumps import factorise
from .petsc_options import parse_petsc_options, petsc_errors, report_unused
from .sparsity import bordered_csr
from .wall_normal import wall_unit_normal

__all__ = ["FluxConstrainedProblem", "build_problem", "measures", "parse_petsc_options",
           "DEFAULT_PETSC_OPTIONS"]

_ids = count()
#: an exact step with a fresh Hessian that multiplied the residual norm by at most this
#: lets the next step reuse its factorisation (module docstring: chord steps)
REUSE_AFTER_FRESH = 1e-2
#: a chord step that multiplied the residual norm by at most this lets the next one reuse
#: the factorisation again (chords contract linearly, but a chord is one residual and one
#: back-substitution, a fresh step an assembly and a factorisation)
REUSE_AFTER_CHORD = 0.2

DEFAULT_PETSC_OPTIONS = {
    "mumps": {
        "ksp_type": "preonly",
        # the bordered matrix is symmetric (Hessian of J): LDL^T, half the cost of LU
        "pc_type": "cholesky",
        "pc_factor_mat_solver_type": "mumps",
        # workspace margin: the default 20 % failed (linear solve failed) on adapted P4 meshes
        "mat_mumps_icntl_14": "100",
    },
    "iterative": {
        "ksp_type": "gmres",
        "ksp_gmres_restart": "200",
        "ksp_rtol": "1e-10",
        # right preconditioning: rtol then bounds the true residual (left-preconditioned
        # GMRES stopped on a small preconditioned residual, the Newton step was too inexact
        # and the line search failed on the von Mises cone, P1, h = 0.1)
        "ksp_pc_side": "right",
        "ksp_max_it": "2000",
        # Additive Schwarz on the whole bordered matrix, each subdomain factorised by
        # MUMPS (pivoting copes with the border's zero diagonal).  Not a field split: the
        # FE block H alone is nearly singular (the equations are homogeneous in (v, L):
        # scaling them changes J only by the small residual of the discrete solution),
        # so the split's H solves were unstable (true residual growing while GMRES's
        # estimate fell; SNES "linear solve failed" on the p = 20 square).  Overlap 2:
        # with overlap 1 GMRES broke down on the adapted MN square under mpirun -n 2.
        # The border couples every v3 dof, so the overlapping subdomains are large: a
        # robust method for meshes MUMPS handles in pieces, not a scalable one.
        "pc_type": "asm",
        "pc_asm_overlap": "2",
        "sub_pc_type": "lu",
        "sub_pc_factor_mat_solver_type": "mumps",
    },
}


class FluxConstrainedProblem:
    """``min J(u)`` subject to ``int v3 = q`` by Newton (SNES) on the bordered system.

    Args:
        u: the dolfinx Function (holds the initial guess; overwritten by the solution).
        terms: residual terms of :func:`fem_hopper.fem.forms.residual_terms`.
        flux: UFL linear form ``int v3`` in ``u``.
        flux_target: ``q``.
        flux_component: index of ``v3`` inside the block of ``u``'s space.
        jit_options: passed to form compilation.

    Attributes:
        timings: ``compile_seconds``, ``assemble_seconds`` (cumulative).
        hessians: ``{"factorised": n, "reused": n}``, the SNES Jacobians of this
            problem factorised afresh and those answered by the last factorisation
            (chord steps), and ``"retried"`` the solves run again without chords.
    """

    def __init__(self, u, terms, flux, flux_target, flux_component, jit_options=None):
        self.u = u
        self.V = u.function_space
        self.comm = self.V.mesh.comm
        self.flux_target = float(flux_target)
        self.timings = {"compile_seconds": 0.0, "assemble_seconds": 0.0}
        t0 = time.perf_counter()
        self._terms = terms
        self._jit = jit_options
        w = ufl.TestFunction(self.V)
        du = ufl.TrialFunction(self.V)
        functional = forms.least_squares_functional(terms)
        gradient = ufl.derivative(functional, u, w)
        hessian = ufl.derivative(gradient, u, du)
        self._F = compat.form(gradient, jit_options=jit_options)
        self._hessians = {"exact": compat.form(hessian, jit_options=jit_options)}
        self._H = self._hessians["exact"]
        self._J = compat.form(functional, jit_options=jit_options)
        b_form = compat.form(ufl.derivative(flux, u, w), jit_options=jit_options)
        self.timings["compile_seconds"] = time.perf_counter() - t0

        self._Fvec = compat.create_vector(self._F)
        # dolfinx's matrix of H: only its row ownership and sparsity under MPI
        self._Hmat = compat.create_matrix(self._H) if self.comm.size > 1 else None
        bvec = compat.assemble_vector(compat.create_vector(b_form), b_form)
        self.n_local = compat.owned_size(self.V)
        self.n_global = self.V.dofmap.index_map.size_global * self.V.dofmap.index_map_bs
        self.bs = self.V.dofmap.index_map_bs
        self._last = self.comm.size - 1
        self._owns_m = self.comm.rank == self._last
        self._b = bvec.getArray(readonly=True)[: self.n_local].copy()
        bvec.destroy()
        # structurally nonzero border entries: every v3 dof (P2 vertex integrals vanish)
        self._b_rows = np.flatnonzero(np.arange(self.n_local) % self.bs == flux_component)
        self._flux_component = int(flux_component)
        n_aug = self.n_local + (1 if self._owns_m else 0)
        self.z = PETSc.Vec().createMPI((n_aug, self.n_global + 1), comm=self.comm)
        self.f = self.z.duplicate()
        self._A = self._border = self._csr = None
        self.multiplier = 0.0
        #: why the last Jacobian's MUMPS factorisation failed (None: it did not)
        self.factor_failure = None
        self._workspace = 0  # the largest ICNTL(14) a factorisation of this matrix used
        self.residual_history = []
        self.hessians = {"factorised": 0, "reused": 0, "retried": 0}
        self._chords = self._reused = False
        self.snes = None

    # -- augmented vector <-> Function ------------------------------------------------
    def initial_vector(self):
        z = self.z.getArray()
        z[: self.n_local] = self.u.x.array[: self.n_local]
        if self._owns_m:
            z[self.n_local] = 0.0
        return self.z

    def set_state(self, z):
        """Put the augmented vector ``z`` into the Function and :attr:`multiplier` (collective)."""
        self._unpack(z)

    def _unpack(self, z):
        arr = z.getArray(readonly=True)
        self.u.x.array[: self.n_local] = arr[: self.n_local]
        self.u.x.scatter_forward()
        m = arr[self.n_local] if self._owns_m else None
        self.multiplier = self.comm.bcast(m, root=self._last)

    # -- SNES callbacks -----------------------------------------------------------------
    def _residual(self, snes, z, f):
        t0 = time.perf_counter()
        self._unpack(z)
        compat.assemble_vector(self._Fvec, self._F)
        local = f.getArray()
        local[: self.n_local] = self._Fvec.getArray(readonly=True)[: self.n_local]
        local[self._b_rows] += self.multiplier * self._b[self._b_rows]
        flux = self.comm.allreduce(float(self._b @ self.u.x.array[: self.n_local]))
        if self._owns_m:
            local[self.n_local] = flux - self.flux_target
        self.timings["assemble_seconds"] += time.perf_counter() - t0

    def _jacobian(self, snes, z, A, P):
        # SNES's callback: a chord step or a fresh Hessian (module docstring)
        self._reused = self._chord_step(snes)
        if self._reused:
            # the matrix is left untouched, so PETSc's PC keeps its factorisation
            self.hessians["reused"] += 1
            return
        self._fresh_jacobian(snes, z, A, P)

    def _fresh_jacobian(self, snes, z, A, P):
        """Assemble the bordered Hessian at ``z`` into ``P`` and factorise it."""
        t0 = time.perf_counter()
        self._unpack(z)
        P.zeroEntries()
        # H straight into the bordered matrix through its local-to-global map (copying
        # dolfinx's own matrix into it took a third of each Jacobian's time), then the border
        compat.assemble_matrix_local(P, self._H)
        rows, column, row_cols, row_vals = self._border
        add = PETSc.InsertMode.ADD_VALUES
        P.setValues(rows, column, self._b[self._b_rows].reshape(-1, 1), addv=add)
        if self._owns_m:
            P.setValues(column, row_cols, row_vals.reshape(1, -1), addv=add)
        P.assemble()
        if A.handle != P.handle:
            A.assemble()
        self.timings["assemble_seconds"] += time.perf_counter() - t0
        # factored here, not in the KSP solve, so that MUMPS can retry with more
        # workspace (fem/mumps.py); the solve then reuses this factorisation
        self.factor_failure, percent = factorise(snes.getKSP(), P)
        self._workspace = max(self._workspace, percent or 0)
        self.hessians["factorised"] += 1

    def _chord_step(self, snes):
        """Whether this Newton step reuses the factorised Hessian (module docstring)."""
        history = snes.getConvergenceHistory()[0]
        # history: the residual norms up to this step's (the same on every rank)
        if not (self._chords and len(history) >= 2 and self.factor_failure is None):
            return False
        limit = REUSE_AFTER_CHORD if self._reused else REUSE_AFTER_FRESH
        return bool(history[-1] <= limit * history[-2])

    def _bordered_matrix(self):
        """The matrix ``[[H, b], [b^T, 0]]``, preallocated once per problem and kept for
        every SNES set-up (the sparsity never changes); the border's indices and values
        are kept for :meth:`_jacobian`."""
        if self._A is None and self.comm.size == 1:
            # from the dofmap (fem/sparsity.py: a sixth of the CPU of the path below)
            ai, aj = bordered_csr(compat.dofmap_array(self.V), self.bs, self._flux_component)
            self._create_bordered(ai, aj, 0, aj[ai[-2]:],
                                  np.concatenate([self._b[self._b_rows], [0.0]]))
        elif self._A is None:
            # its CSR gives H's sparsity: every pair of dofs of a cell (the boundary terms
            # couple the dofs of a facet's cell only), from a one-point coupling form
            # instead of a full Hessian assembly (which cost as much as a Newton step's)
            compat.assemble_matrix(self._Hmat, self._coupling_form())
            ai, aj, _ = self._Hmat.getValuesCSR()
            self._build_structure(ai, aj)
            self._Hmat.destroy()  # not needed again: H is assembled into the bordered matrix
            self._Hmat = None
        return self._A

    def _coupling_form(self):
        """``(sum_i du_i)(sum_j w_j) dx`` at one quadrature point: every dof of a cell
        coupled with every other, the structure of the Hessian.  PETSc keeps the entries
        dolfinx inserts even where their value is zero, so the structure is complete."""
        t0 = time.perf_counter()
        w, du = ufl.TestFunction(self.V), ufl.TrialFunction(self.V)
        dx = ufl.Measure("dx", domain=self.V.mesh, metadata={"quadrature_degree": 0})
        compiled = compat.form(sum(du[i] for i in range(self.bs)) * sum(w[i] for i in range(self.bs)) * dx,
                               jit_options=self._jit)
        self.timings["compile_seconds"] += time.perf_counter() - t0
        return compiled

    def _build_structure(self, ai, aj):
        N = self.n_global
        lens = np.diff(ai)
        extra = np.zeros(self.n_local, dtype=np.int64)
        extra[self._b_rows] = 1
        shift = np.concatenate([[0], np.cumsum(extra)])
        rows_ai = ai + shift  # row pointers with the border column inserted at row ends
        pos_h = np.arange(len(aj)) + np.repeat(shift[:-1], lens)
        pos_b = rows_ai[1:][self._b_rows] - 1
        rstart = self._Hmat.getOwnershipRange()[0]
        border_cols = self.comm.gather(rstart + self._b_rows, root=self._last)
        border_vals = self.comm.gather(self._b[self._b_rows], root=self._last)
        nnz = int(rows_ai[-1])
        aj2 = np.empty(nnz, dtype=PETSc.IntType)
        aj2[pos_h] = aj
        aj2[pos_b] = N
        ai2 = rows_ai.astype(PETSc.IntType)
        row_cols = row_vals = None
        if self._owns_m:
            cols = np.concatenate(border_cols + [[N]]).astype(PETSc.IntType)
            vals = np.concatenate(border_vals + [[0.0]])
            order = np.argsort(cols, kind="stable")
            row_cols, row_vals = cols[order], vals[order]
            ai2 = np.concatenate([ai2, [ai2[-1] + len(row_cols)]]).astype(PETSc.IntType)
            aj2 = np.concatenate([aj2, row_cols]).astype(PETSc.IntType)
        self._create_bordered(ai2, aj2, rstart, row_cols, row_vals)

    def _create_bordered(self, ai2, aj2, rstart, row_cols, row_vals):
        """The bordered AIJ matrix preallocated with the CSR ``(ai2, aj2)`` of this rank's
        rows; ``row_cols``, ``row_vals``: the multiplier's row (on its owner, else None)."""
        N = self.n_global
        n_aug = self.z.getLocalSize()
        sizes = ((n_aug, N + 1), (n_aug, N + 1))
        if self.comm.size == 1:
            # on one rank PETSc takes the arrays as they are (kept alive here): inserting
            # millions of zeros row by row (setPreallocationCSR) cost more than the arrays
            self._csr = (ai2, aj2, np.zeros(len(aj2)))
            self._A = PETSc.Mat().createAIJWithArrays(sizes, self._csr, comm=self.comm)
        else:
            self._A = PETSc.Mat().createAIJ(sizes, comm=self.comm)
            self._A.setPreallocationCSR((ai2, aj2))
        self._A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
        lgmap = PETSc.LGMap().create(compat.local_to_global_dofs(self.V).astype(PETSc.IntType),
                                     comm=self.comm)
        self._A.setLGMap(lgmap, lgmap)
        lgmap.destroy()
        self._border = ((rstart + self._b_rows).astype(PETSc.IntType),
                        np.array([N], dtype=PETSc.IntType), row_cols, row_vals)

    # -- set-up and solve -------------------------------------------------------------
    def functional_value(self):
        return compat.assemble_scalar(self._J, self.comm)

    def _objective(self, snes, z):
        t0 = time.perf_counter()
        self._unpack(z)
        value = self.functional_value()
        self.timings["assemble_seconds"] += time.perf_counter() - t0
        return value if np.isfinite(value) else np.inf

    def _hessian_form(self, kind):
        """Compiled exact or Gauss-Newton Hessian (the latter compiled on first use)."""
        if kind not in self._hessians:
            t0 = time.perf_counter()
            w, du = ufl.TestFunction(self.V), ufl.TrialFunction(self.V)
            self._hessians[kind] = compat.form(
                forms.gauss_newton_form(self._terms, self.u, du, w), jit_options=self._jit)
            self.timings["compile_seconds"] += time.perf_counter() - t0
        return self._hessians[kind]

    def setup(self, snes_type="newtonls", linear_solver="mumps", rtol=1e-10, atol=1e-12,
              max_iterations=30, petsc_options="", hessian="exact", objective=False):
        """Create the SNES (options: defaults, then the user's pass-through string).

        Args:
            hessian: ``"exact"`` or ``"gauss-newton"``.
            objective: line search on ``J`` itself instead of the residual norm.
        """
        if hessian not in ("exact", "gauss-newton"):
            raise ValueError(f"hessian = {hessian!r}")
        if linear_solver not in DEFAULT_PETSC_OPTIONS:
            raise InputError(f"fe.linear_solver = {linear_solver!r}: expected mumps or iterative")
        self.destroy_snes()
        prefix = f"fem_hopper_{next(_ids)}_"
        self._H = self._hessian_form(hessian)
        # Gauss-Newton's matrix is not the Jacobian: its phase ends loose (rtol 1e-4) and
        # a chord there only hands the exact phase a looser start (tried on the demo: no
        # Hessian fewer)
        self._chords, self._reused = hessian == "exact", False
        self._bordered_matrix().setOptionsPrefix(prefix)
        snes = PETSc.SNES().create(self.comm)
        snes.setOptionsPrefix(prefix)
        opts = PETSc.Options()
        settings = {"snes_type": snes_type, "snes_linesearch_type": "bt"}
        settings.update(DEFAULT_PETSC_OPTIONS[linear_solver])
        user = parse_petsc_options(petsc_options, settings)
        settings.update(user)
        if float(settings.get("mat_mumps_icntl_14", self._workspace)) < self._workspace:
            # the margin an earlier SNES's retry found (fem/mumps.py), not its failure again
            settings["mat_mumps_icntl_14"] = str(self._workspace)
        for key, value in settings.items():
            opts[prefix + key] = value
        self._option_keys = [prefix + k for k in settings]
        snes.setFunction(self._residual, self.f)
        snes.setJacobian(self._jacobian, self._A, self._A)
        if objective:
            snes.setObjective(self._objective)
        snes.setTolerances(rtol=rtol, atol=atol, max_it=max_iterations)
        snes.setConvergenceHistory()
        snes.setMonitor(lambda _snes, it, norm: progress.report(f"fe: Newton {it}: residual {norm:.3e}"))
        self.snes = snes
        self.settings = settings
        self._prefix, self._user_options = prefix, petsc_options
        self._user_keys = list(user)
        with petsc_errors(petsc_options):
            snes.setFromOptions()
            ksp = snes.getKSP()
            if ksp.getPC().getType() == "fieldsplit":
                self._set_fieldsplit(ksp.getPC())
        return snes

    def newton_correction(self, z, dz, new_jacobian=True):
        """The Newton correction ``dz = -dF(z)^-1 F(z)`` at ``z`` (after :meth:`setup`).

        With ``new_jacobian=False`` the matrix factorised by the previous call is reused
        (a chord step: one residual assembly and one back-substitution, no assembly or
        factorisation of the Hessian).  ``z`` is not changed.

        Returns:
            True when the linear solve converged and ``dz`` is finite.
        """
        snes, ksp = self.snes, self.snes.getKSP()
        with petsc_errors(self._user_options):
            snes.computeFunction(z, self.f)
            if new_jacobian:
                # straight to the assembly: the chord decision is the SNES solve's own
                self._fresh_jacobian(snes, z, self._A, self._A)
                ksp.setOperators(self._A, self._A)
            ksp.solve(self.f, dz)
        dz.scale(-1.0)
        self._unpack(z)  # the Function holds z again (the residual callback unpacked it too)
        return ksp.getConvergedReason() > 0 and bool(np.all(np.isfinite(dz.getArray(readonly=True))))

    def _set_fieldsplit(self, pc):
        lo, hi = self.z.getOwnershipRange()
        fe = PETSc.IS().createStride(self.n_local, first=lo, step=1, comm=self.comm)
        flux = PETSc.IS().createStride(1 if self._owns_m else 0, first=hi - 1, step=1, comm=self.comm)
        pc.setFieldSplitIS(("fe", fe), ("flux", flux))

    def solve(self):
        """Run SNES from the Function's current values.

        A solve that fails after chord steps is run again with a fresh Hessian at every
        step, from its last iterate when that is closer than its start (module docstring:
        chord steps).

        Returns:
            ``(converged, reason, iterations, seconds)``; the Function holds the last
            iterate; ``iterations`` and :attr:`residual_history` count both runs.
        """
        t0 = time.perf_counter()
        start = self.u.x.array.copy()
        reused = self.hessians["reused"]
        reason, iterations, history = self._run_snes()
        if reason <= 0 and self.hessians["reused"] > reused:
            progress.report("fe: Newton with chord steps failed; again with a fresh Hessian "
                            "at every step")
            self.hessians["retried"] += 1
            self._chords = False
            if not history or history[-1] >= history[0]:
                # from the start unless the failed run got closer (a capped attempt that
                # ran out of steps, or a line search that failed at its last point)
                self.u.x.array[:] = start
                self.u.x.scatter_forward()
            reason, more, again = self._run_snes()
            iterations, history = iterations + more, history + again
        report_unused(self._prefix, self._user_keys)
        self.residual_history = history
        return reason > 0, reason, iterations, time.perf_counter() - t0

    def _run_snes(self):
        """One SNES solve from the Function: ``(reason, iterations, residual norms)``."""
        z = self.initial_vector()
        with petsc_errors(self._user_options):
            self.snes.solve(None, z)
        self._unpack(z)
        history = self.snes.getConvergenceHistory()[0]
        return (self.snes.getConvergedReason(), self.snes.getIterationNumber(),
                [float(r) for r in history])

    def destroy_snes(self):
        """Free the SNES, the bordered matrix and this problem's PETSc options."""
        opts = PETSc.Options()
        for key in getattr(self, "_option_keys", []):
            opts.delValue(key)
        self._option_keys = []
        if self.snes is not None:
            self.snes.destroy()
        self.snes = None

    def destroy(self):
        self.destroy_snes()
        for obj in (self.z, self.f, self._Fvec, self._Hmat, self._A):
            if obj is not None:
                obj.destroy()
        self._A = self._csr = None


def measures(mesh_data, quadrature_degree):
    """``dx``, the wall ``ds`` and the mirror cuts' ``ds`` (``None`` without a sector)."""
    md = {"quadrature_degree": int(quadrature_degree)}
    dx = ufl.Measure("dx", domain=mesh_data.mesh, metadata=md)
    ds = ufl.Measure("ds", domain=mesh_data.mesh, subdomain_data=mesh_data.facet_tags, metadata=md)
    cuts = tuple(mesh_data.info.get("symmetry_tags") or ())
    return dx, ds(mesh_data.wall_tag), (ds(cuts) if cuts else None)


def build_problem(u, mesh_data, material, gravity, mu_w, quadrature_degree, jit_options=None):
    """The discrete problem of a scene on a mesh: forms, canonical flux target, SNES host.

    The flux target is :func:`fem_hopper.fem.forms.canonical_flux` (mean ``v3 = -1``
    over the meshed section), so the discrete problem depends on the scene and the
    mesh only, never on the initial guess held in ``u``.

    Returns:
        :class:`FluxConstrainedProblem` with two extra attributes: ``mu_w`` (the
        ``dolfinx.fem.Constant`` of the wall friction, for continuation) and
        ``measures`` (``dx, ds_wall, ds_cuts``).
    """
    import dolfinx

    mesh = mesh_data.mesh
    dx, ds_wall, ds_cuts = measures(mesh_data, quadrature_degree)

    def constant(value):
        return dolfinx.fem.Constant(mesh, np.asarray(value, dtype=PETSc.ScalarType))

    # every number of the scene enters as a Constant: the compiled forms then depend on
    # the law, the degrees and the geometry's kind only (module docstring of forms)
    mu_constant = constant(mu_w)
    terms = forms.residual_terms(u, material, constant(np.asarray(gravity, dtype=float)),
                                 mu_constant, dx, ds_wall, ds_cuts,
                                 eps=constant(forms.SLIP_REGULARISATION),
                                 yield_parameter=constant(material.yield_parameter),
                                 cell_size=cell_size_function(mesh),
                                 wall_normal=wall_unit_normal(
                                     mesh_data, compat.element_degree(u.function_space) + 1))
    flux_target = compat.assemble_scalar(
        compat.form(forms.canonical_flux(dx), jit_options=jit_options), mesh.comm)
    problem = FluxConstrainedProblem(u, terms, forms.flux_functional(u, dx), flux_target,
                                     forms.FIELDS.index("v3"), jit_options=jit_options)
    problem.mu_w = mu_constant
    problem.measures = (dx, ds_wall, ds_cuts)
    return problem
