"""MUMPS factorisations of the bordered Hessian: a workspace retry, and failures named.

Why a retry. MUMPS reserves its main workspace at the analysis: the estimate of the
fronts plus ``ICNTL(14)`` per cent. The estimate assumes the pivots are taken in the
analysed order; MUMPS's LDL^T of this symmetric indefinite matrix delays every pivot
that fails the threshold test (``CNTL(1)``), and delayed pivots grow the fronts beyond
it. Measured once on the default 4:1 slot run (``meshes/slot.csv``, MN, P3, with the
plain L2 wall terms of the time), cycle 6: on 3240 cells graded from h = 0.06 down to
4e-5 at the corner, the P4 estimate's matrix (267 930 unknowns) delayed 92 927 pivots
and needed more than the 73 M entries estimated plus 100 %: ``INFOG(1) = -9``
(``INFOG(2) = 774 191`` entries missing), which PETSc reports as a failed preconditioner
and SNES as "linear solve failed" (reason -3), for the exact and the Gauss-Newton
Hessian alike, and the run stopped calling its P3 solution untrustworthy. The cycles
before delayed fewer pivots (40 482 on 1865 cells, 32 % beyond the estimate);
``tests/test_fe_mumps.py`` reproduces the failure at CI size. How many pivots are
delayed is known only during the numerical factorisation, so :func:`factorise` factors
afresh with ``ICNTL(14)`` doubled until it fits or :data:`MAX_WORKSPACE_PERCENT` is
reached (that matrix: 200 % fits, 126 M entries, relative residual of the solve 5.6e-11;
the failed attempt costs 22 s of CPU, the new factorisation 55 s). The raised value
stays on the factor for the next Newton steps of the same solve, and the problem asks
for it in its later SNES set-ups (:class:`~.problem.FluxConstrainedProblem`).

A factorisation that still fails is named (:func:`mumps_failure`) instead of the
generic SNES reason: out of workspace, out of memory (``INFOG(1) = -13``: more
workspace cannot help), numerically singular (-10) and the rest by their code.
"""

from petsc4py import PETSc

from .. import progress

__all__ = ["factorise", "mumps_failure", "WORKSPACE_CODES", "MAX_WORKSPACE_PERCENT"]

#: ``INFOG(1)`` of a workspace that ``ICNTL(14)`` sizes: the integer (-8) and the real
#: (-9) workspace, the send and receive buffers under MPI (-17, -20)
WORKSPACE_CODES = (-8, -9, -17, -20)
#: the largest ``ICNTL(14)`` a retry asks for (the estimate times 9: beyond that the
#: delayed pivots, not the margin, are the problem)
MAX_WORKSPACE_PERCENT = 800

_MEANING = {
    -8: "MUMPS ran out of integer workspace",
    -9: "MUMPS ran out of workspace",
    -10: "MUMPS found the matrix numerically singular",
    -13: "MUMPS could not allocate its memory (the machine's memory is exhausted)",
    -17: "MUMPS ran out of send-buffer workspace",
    -19: "MUMPS exceeded its memory limit ICNTL(23)",
    -20: "MUMPS ran out of receive-buffer workspace",
}


def _is_mumps(pc):
    """Whether ``pc`` is a direct factorisation by MUMPS (the default linear solver)."""
    return pc.getType() in ("cholesky", "lu") and pc.getFactorSolverType() == "mumps"


def _fresh_factor(ksp, pc, matrix, prefix, percent):
    """A new MUMPS factorisation of ``matrix`` (analysis and all) with ``ICNTL(14) = percent``.

    Not a numerical refactorisation of the failed one: PETSc 3.18's MUMPS interface
    skips the numerical phase of an instance whose last phase failed (``INFOG(1) < 0``),
    so the factor is reset and the option read afresh (the analysis is repeated: the
    slot's 55 s of CPU for both, against 60 s for analysis and factorisation with the
    same margin given from the start).  The raised value stays on the new factor for
    the next Newton steps of this solve; the options database gets its previous value.
    """
    opts, key = PETSc.Options(), prefix + "mat_mumps_icntl_14"
    previous = opts.getString(key, None)
    opts.setValue(key, str(percent))
    try:
        pc.reset()
        ksp.setOperators(matrix, matrix)
        pc.setUp()
    finally:
        if previous is None:
            opts.delValue(key)
        else:
            opts.setValue(key, previous)
    return pc.getFactorMatrix()


def mumps_failure(infog1, infog2, icntl14):
    """One phrase for a failed MUMPS factorisation: what went wrong, its code, the margin."""
    meaning = _MEANING.get(infog1, "MUMPS failed")
    detail = f"INFOG(1) = {infog1}, INFOG(2) = {infog2}"
    if infog1 in WORKSPACE_CODES:
        detail += f", with ICNTL(14) = {icntl14} %"
    return f"{meaning} ({detail})"


def factorise(ksp, matrix):
    """Factor ``matrix`` for ``ksp`` now (collective); retry MUMPS with more workspace.

    For a direct PC of MUMPS, a factorisation that runs out of workspace
    (:data:`WORKSPACE_CODES`) is repeated with ``ICNTL(14)`` doubled up to
    :data:`MAX_WORKSPACE_PERCENT` (module docstring).  Other PCs are left to the
    KSP solve.

    Returns:
        ``(failure, icntl14)``: ``failure`` None when the factorisation succeeded (or
        the PC is not MUMPS's), else the phrase of :func:`mumps_failure`; ``icntl14``
        the workspace margin of the last factorisation (None: not MUMPS).
    """
    ksp.setOperators(matrix, matrix)
    pc = ksp.getPC()
    if not _is_mumps(pc):
        return None, None  # set up by the KSP solve, as always
    pc.setUp()
    factor = pc.getFactorMatrix()
    code = factor.getMumpsInfog(1)
    while code in WORKSPACE_CODES and factor.getMumpsIcntl(14) < MAX_WORKSPACE_PERCENT:
        percent = min(2 * max(factor.getMumpsIcntl(14), 20), MAX_WORKSPACE_PERCENT)
        progress.report(f"fe: MUMPS ran out of workspace (INFOG(1) = {code}, INFOG(2) = "
                        f"{factor.getMumpsInfog(2)}, {factor.getMumpsInfog(13)} delayed pivots); "
                        f"factoring again with ICNTL(14) = {percent} %")
        factor = _fresh_factor(ksp, pc, matrix, factor.getOptionsPrefix() or "", percent)
        code = factor.getMumpsInfog(1)
    percent = factor.getMumpsIcntl(14)
    return (mumps_failure(code, factor.getMumpsInfog(2), percent) if code < 0 else None), percent
