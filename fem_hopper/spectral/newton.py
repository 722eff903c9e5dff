"""Newton's method with a sparse direct solve and a backtracking line search.

Globalisation: the full step is tried first; while the residual 2-norm does not
decrease by the Armijo factor the step is halved (down to ``min_step``).  Near the
solution the exact Jacobian gives quadratic convergence, so the stopping test is on
the max-norm of the (already scaled, dimensionless) residual.

Linear solves: the sparse LU factorisation (:mod:`.linear`: MUMPS through petsc4py for
large systems, else SuperLU) dominates the cost, so a factorisation is kept and reused
as the preconditioner of GMRES on the *current* exact Jacobian (also across the steps
of a continuation).  The Newton step is solved to a relative
tolerance of 1e-9, so convergence stays (nearly) quadratic; the matrix is refactored only
when the stale factor no longer makes GMRES converge within a few dozen iterations.
"""

import inspect
import time

import numpy as np
import scipy.sparse.linalg as spla

from .. import progress
from ..errors import ConvergenceError
from .linear import factorize

__all__ = ["NewtonResult", "newton"]


class NewtonResult:
    """Outcome of :func:`newton`: ``u``, ``iterations``, ``residual_norm`` (max-norm),
    ``history`` (max-norm per iterate), ``seconds``, ``factorizations`` and the last
    ``factor`` (reusable as a preconditioner)."""

    def __init__(self, u, iterations, residual_norm, history, seconds, factor, factorizations):
        self.u = u
        self.iterations = iterations
        self.residual_norm = residual_norm
        self.history = history
        self.seconds = seconds
        self.factor = factor
        self.factorizations = factorizations


_GMRES_RTOL = "rtol" if "rtol" in inspect.signature(spla.gmres).parameters else "tol"


def _factorize(J, it, label):
    return factorize(J, label=label, step=it)


def _preconditioned_step(J, R, factor, maxiter=60, rtol=1e-9):
    """Newton step by GMRES on ``J`` preconditioned with a (stale) LU; None if it fails.

    Acceptance is decided on the true linear residual ``|J delta + R| <= 10 rtol |R|``.
    """
    pre = spla.LinearOperator(J.shape, matvec=lambda b: factor.solve(b, refine=False), dtype=float)
    kwargs = {_GMRES_RTOL: rtol, "atol": 0.0}
    with np.errstate(all="ignore"):
        delta, _ = spla.gmres(J, -R, M=pre, restart=maxiter, maxiter=1, **kwargs)
    if not np.all(np.isfinite(delta)):
        return None
    if np.linalg.norm(J @ delta + R) > 10 * rtol * np.linalg.norm(R):
        return None
    return delta


#: A line search that fails with the residual already within this factor of the tolerance
#: has met the residual's rounding floor, which grows with the grid: the p = 20 square
#: (MN, mu_w = 0.45) on (30, 55) stalls at max |R| = 1.1e-12 against tol = 1e-12, and
#: the failure sent the estimate's grid through a p-continuation from the cone: the run
#: took 170 s instead of 12 s (rows [junctions12] and [roundoff12] of
#: ``bench/results/hard_cases_sections.md``).  Accepted as converged.
ROUNDOFF_SLACK = 10.0


def newton(residual, jacobian, u0, tol=1e-12, max_iterations=30, min_step=1.0 / 256, label="spectral",
           factor=None):
    """Solve ``residual(u) = 0``.

    Args:
        residual: ``u -> R(u)``.
        jacobian: ``u -> dR/du`` as a scipy sparse matrix.
        u0: initial guess.
        tol: convergence when ``max |R| <= tol`` (or ``<= ROUNDOFF_SLACK tol`` when the
            line search can no longer reduce it).
        max_iterations: Newton steps allowed.
        min_step: smallest line-search step before giving up.
        label: names the solve in error messages.
        factor: optional LU factorisation of a nearby Jacobian, used as preconditioner.

    Raises:
        ConvergenceError: no convergence in ``max_iterations``, a failed line search, a
            singular Jacobian or a non-finite residual.
    """
    t0 = time.perf_counter()
    u = np.array(u0, dtype=float)
    R = residual(u)
    norm2 = np.linalg.norm(R)
    history = [float(np.max(np.abs(R)))]
    factorizations = 0
    if not np.isfinite(norm2):
        raise ConvergenceError(f"{label}: the initial guess gives a non-finite residual")
    for it in range(1, max_iterations + 1):
        if history[-1] <= tol:
            return NewtonResult(u, it - 1, history[-1], history, time.perf_counter() - t0,
                                factor, factorizations)
        J = jacobian(u)
        delta = _preconditioned_step(J, R, factor) if factor is not None else None
        if delta is None:
            factor = _factorize(J, it, label)
            factorizations += 1
            delta = factor.solve(-R)
        if not np.all(np.isfinite(delta)):
            raise ConvergenceError(f"{label}: non-finite Newton step at iteration {it}")
        step = 1.0
        while True:
            trial = u + step * delta
            with np.errstate(all="ignore"):
                R_trial = residual(trial)
            n_trial = np.linalg.norm(R_trial)
            if np.isfinite(n_trial) and n_trial <= (1.0 - 1e-4 * step) * norm2:
                break
            step *= 0.5
            if step < min_step:
                if history[-1] <= ROUNDOFF_SLACK * tol:
                    # at the residual's rounding floor: no step can reduce it further
                    return NewtonResult(u, it - 1, history[-1], history, time.perf_counter() - t0,
                                        factor, factorizations)
                raise ConvergenceError(
                    f"{label}: line search failed at Newton step {it} "
                    f"(residual {history[-1]:.3g})")
        u, R, norm2 = trial, R_trial, n_trial
        history.append(float(np.max(np.abs(R))))
        progress.report(f"{label}: Newton {it}: residual {history[-1]:.3e} (step {step:g})")
    if history[-1] <= tol:
        return NewtonResult(u, max_iterations, history[-1], history, time.perf_counter() - t0,
                            factor, factorizations)
    raise ConvergenceError(
        f"{label}: no convergence in {max_iterations} Newton steps (residual {history[-1]:.3g}, "
        f"tolerance {tol:.3g}); raise spectral.max_iterations or use continuation")
