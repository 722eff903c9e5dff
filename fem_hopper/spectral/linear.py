"""Sparse direct factorisation of the spectral Jacobian: PETSc's MUMPS, else SciPy's SuperLU.

The LU factorisation of the final Newton Jacobian dominates a spectral solve.  On the
square p = 20 at (26, 45) (5903 unknowns, 2.8e5 nonzeros, 1.4e7 in the factors) one
SuperLU factorisation (COLAMD) takes 3.2-4.0 s of CPU and one MUMPS factorisation
through petsc4py 0.9-1.1 s.  MUMPS's ordering and pivot threshold were chosen by
measurement on that matrix (``bench/bench_spectral_lu.py``, table in
``bench/results/spectral_lu.md``; Debian's MUMPS has neither METIS nor SCOTCH, so
``ICNTL(7)`` 3 and 5 fall back to PORD): AMF (``ICNTL(7) = 2``) needs the fewest flops
(2.7e10, against 3.0e10 for AMD/QAMD and 3.3e10 for the automatic choice, PORD) and is
the fastest; the relative pivot threshold ``CNTL(1) = 0.1`` (MUMPS's default is 0.01)
costs nothing more and brings the relative residual of a solve from ~1e-7 to ~2e-8,
while ``1.0`` (partial pivoting) costs 60 % more.  The Jacobian's condition number is
about 1e11, so a threshold-pivoting LU has a larger backward error than SuperLU's
partial pivoting (6e-10); :meth:`MumpsFactor.solve` therefore applies one step of
iterative refinement against the factored matrix (one more triangular solve, about
1.5 % of the factorisation), which brings it to ~2e-10.

The MUMPS object is private to the solve: it lives on ``PETSc.COMM_SELF`` (the spectral
solver is serial, also under ``mpirun``), and its options are set under the private
prefix :data:`OPTIONS_PREFIX` only while it is set up, then removed, so neither the
options of the FE solver (``fe.petsc_options``, ``--petsc``) reach it nor do its own
remain in PETSc's options database.

Below :data:`MUMPS_MIN_UNKNOWNS`, and when petsc4py or its MUMPS is missing, SciPy's
SuperLU is used: small systems factor in tens of milliseconds either way, less than
importing petsc4py costs (0.5 s on a quiet machine).
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .. import progress
from ..errors import ConvergenceError

__all__ = ["factorize", "mumps_available", "MumpsFactor", "SuperLUFactor", "MUMPS_MIN_UNKNOWNS",
           "MUMPS_SINGULAR", "OPTIONS_PREFIX"]

#: Systems smaller than this are factored by SuperLU (faster than importing petsc4py).
MUMPS_MIN_UNKNOWNS = 2000
#: PETSc options prefix of the spectral LU (set only during the factorisation).
OPTIONS_PREFIX = "fem_hopper_spectral_lu_"
#: MUMPS's ``INFOG(1)`` for a singular matrix: structurally (-6), numerically (-10).
MUMPS_SINGULAR = (-6, -10)
#: MUMPS controls, chosen by measurement (module docstring).
MUMPS_OPTIONS = {"mat_mumps_icntl_7": 2, "mat_mumps_cntl_1": 0.1}

_available = None


def mumps_available():
    """True when petsc4py imports and its PETSc was built with MUMPS (checked once)."""
    global _available
    if _available is None:
        try:
            from petsc4py import PETSc
        except ImportError:
            _available = False
        else:
            _available = bool(PETSc.Sys.hasExternalPackage("mumps"))
    return _available


class SuperLUFactor:
    """SciPy's SuperLU (COLAMD ordering, partial pivoting) of a sparse matrix."""

    backend = "superlu"

    def __init__(self, J):
        with np.errstate(all="ignore"):
            self._lu = spla.splu(sp.csc_matrix(J), permc_spec="COLAMD")

    def solve(self, b, refine=True):
        """``J^-1 b`` (``refine`` is accepted for the interface: partial pivoting needs none)."""
        return self._lu.solve(np.asarray(b, dtype=float))


class MumpsFactor:
    """MUMPS LU of a sparse matrix through petsc4py (``KSPPREONLY`` + ``PCLU``), serial.

    Raises:
        ZeroDivisionError: the matrix is singular (``INFOG(1)`` in :data:`MUMPS_SINGULAR`).
        RuntimeError: any other failure of MUMPS (``INFOG(1) < 0``: memory, workspace)
            or of PETSc (``PETSc.Error``).
    """

    backend = "mumps"

    def __init__(self, J):
        from petsc4py import PETSc

        J = sp.csr_matrix(J)
        self._J = J
        self._A = PETSc.Mat().createAIJ(size=J.shape, csr=(J.indptr, J.indices, J.data),
                                        comm=PETSc.COMM_SELF)
        self._ksp = ksp = PETSc.KSP().create(PETSc.COMM_SELF)
        ksp.setOptionsPrefix(OPTIONS_PREFIX)
        ksp.setOperators(self._A)
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("lu")
        pc.setFactorSolverType("mumps")
        pc.setFactorSetUpSolverType()
        # MUMPS reads its options under the factor's prefix, which PETSc 3.18 leaves
        # empty at the first factorisation of a matrix (the global options would apply).
        pc.getFactorMatrix().setOptionsPrefix(OPTIONS_PREFIX)
        # petsc4py 3.18's Mat.setMumpsIcntl before the analysis is overwritten by the
        # defaults, so the controls go through the options database, under the prefix.
        opts = PETSc.Options()
        for key, value in MUMPS_OPTIONS.items():
            opts.setValue(OPTIONS_PREFIX + key, value)
        try:
            ksp.setUp()
        finally:
            for key in MUMPS_OPTIONS:
                opts.delValue(OPTIONS_PREFIX + key)
        info = pc.getFactorMatrix().getMumpsInfog(1)
        if info in MUMPS_SINGULAR:
            kind = "structurally" if info == -6 else "numerically"
            raise ZeroDivisionError(f"MUMPS INFOG(1) = {info}: {kind} singular")
        if info < 0:
            raise RuntimeError(f"MUMPS error INFOG(1) = {info}")
        self._b, self._x = self._A.createVecs()

    def close(self):
        """Free the PETSc objects now (also on garbage collection, :meth:`__del__`).

        petsc4py 3.18 does not free a KSP, its matrix and factor when the Python wrappers
        are collected: without this every factorisation stayed resident, and a chart's
        long continuation grew until it was killed
        (``tests/test_massflow_memory.py`` checks the resident set stays flat).
        """
        for name in ("_ksp", "_A", "_b", "_x"):
            obj = self.__dict__.pop(name, None)
            if obj is not None:
                try:
                    obj.destroy()
                except Exception:  # PETSc already finalized at interpreter exit
                    pass

    __del__ = close

    def _apply(self, b):
        self._b.setArray(b)
        self._ksp.solve(self._b, self._x)
        return self._x.getArray().copy()

    def solve(self, b, refine=True):
        """``J^-1 b``, with one step of iterative refinement unless ``refine`` is False
        (a preconditioner of another matrix gains nothing from it)."""
        b = np.asarray(b, dtype=float)
        x = self._apply(b)
        return x + self._apply(b - self._J @ x) if refine else x


def factorize(J, label="spectral", step=None, backend="auto"):
    """LU factorisation of the sparse square ``J``: an object with ``.solve(b, refine=True)``.

    Args:
        J: scipy sparse matrix.
        label: names the solve in error messages.
        step: Newton step, for error messages.
        backend: ``"auto"`` (MUMPS from :data:`MUMPS_MIN_UNKNOWNS` unknowns when
            available), ``"mumps"`` or ``"superlu"``.

    Raises:
        ConvergenceError: the matrix is singular (one line, naming the solve and step).
        Any other failure of MUMPS falls back to SuperLU (with a progress line).
    """
    if backend == "auto":
        big = J.shape[0] >= MUMPS_MIN_UNKNOWNS
        backend = "mumps" if big and mumps_available() else "superlu"
    where = f" at Newton step {step}" if step is not None else ""
    if backend == "mumps":
        try:
            return MumpsFactor(J)
        except ZeroDivisionError as exc:
            raise ConvergenceError(f"{label}: singular Jacobian{where} ({exc})") from None
        except RuntimeError as exc:  # PETSc.Error is a RuntimeError too
            message = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
            progress.report(f"{label}: MUMPS failed ({message}); factoring with SuperLU")
    try:
        return SuperLUFactor(J)
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise ConvergenceError(f"{label}: singular Jacobian{where} ({exc})") from None
