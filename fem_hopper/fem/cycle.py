"""One cycle of the finite-element driver's loop: solve on a mesh, estimate, decide what next.

:class:`Cycles` holds what a run of :func:`fem_hopper.fem.solver.solve_fe` carries from
one mesh to the next (the list ``info["cycles"]``, the Newton counts, residual histories
and continuation paths, the timings) and does the work of each mesh:

* :meth:`Cycles.solve`: Newton with continuation (:mod:`.continuation`) from the guess,
  started on the flux constraint; then ``(v, Lhat)`` scaled so that ``v3(0, 0) = -1``,
  and the physical checks (:func:`.checks.physical_check`: ``T`` positive definite and
  ``L > 0`` at every node, else ``NotPhysicalError``).  No convergence raises
  ``ConvergenceError`` with the SNES reason.
* :meth:`Cycles.conclude`: the error estimate (:mod:`.estimate`: the P(k+1) solve on the
  same mesh, or the companion the caller gives), the record of the cycle, the friction
  sign judged against the estimate (:func:`.checks.check_friction`), and the decision:
  stop (the targets met; one mesh; ``_MAX_CYCLES`` cycles; the estimate stopped
  improving: neither of the last two cycles missed the targets by less than 0.8 times
  the one before them; the budget spent, ``max_dofs`` or the dofs the machine's memory
  holds (:mod:`.memory`): no next mesh within it refines enough,
  :func:`.adapt.budgeted_sizes`), or go on with the sizes the indicators ask
  for (:mod:`.adapt`; the axis refinement of a symmetry sector kept).  It makes the
  next mesh: one that gmsh makes beyond ``max_dofs`` (the cell count of a size map is
  a model) is cut again with the model calibrated by it, and the run stops on the
  budget when that does not bring it within.

Marking-only estimates.  A cycle of an adaptive run whose predecessor missed the targets
by more than twice :data:`~.estimate.MARKING_MARGIN` (a cycle divides the miss by 1.5-3
on the p = 20 square), and which is not the last the loop allows, only marks cells: its
P(k+1) solve stops at the looser :data:`~.estimate.MARKING_FRACTION`.  The solve is
finished to :data:`~.estimate.CHORD_FRACTION` from where it stopped whenever the loop
would stop on it, or when the looser estimate misses the targets by less than
``MARKING_MARGIN`` (it cannot tell whether they are met); the cycle then says
``finished``.

A failed estimate.  When the P(k+1) solve does not converge from the P(k) solution, the
P(k) solution is far from its companion, so its error is large: an adaptive run records
the cycle (``estimate_failed``), refines the whole mesh (every cell halved) and goes on
from that solution; a single mesh raises ``ConvergenceError``.  When MUMPS could not
factor the P(k+1) Hessian (:mod:`.mumps`: after its workspace retries), the cause is
the linear algebra, which a finer mesh only makes harder: ``ConvergenceError`` naming it.
"""

import math
import time
from dataclasses import dataclass

import numpy as np

from .. import compat, progress
from ..errors import ConvergenceError
from . import adapt, forms
from .checks import check_friction, physical_check, velocity_scale as _velocity_scale_of
from .continuation import Attempts, solve_with_continuation, stall_message
from .estimate import (CHORD_FRACTION, MARKING_FRACTION, MARKING_MARGIN, accuracy_record,
                       enriched_solution)
from .memory import MemoryBudget
from .petsc_options import snes_reason
from .problem import build_problem
from .solution import FESolution

__all__ = ["Cycles", "MeshSolve"]

_MAX_CYCLES = 8
#: A mesh gmsh made beyond ``max_dofs`` is cut again at most this many times
_RECUTS = 2
_ONE_MESH = "one mesh (fe.target_error = 0)"
_TIMINGS = ("mesh_seconds", "compile_seconds", "assemble_seconds", "solve_seconds",
            "estimate_seconds")


def _solve_on_mesh(mesh_data, material, mu_w, gravity, degree, quadrature, settings, snes_type,
                   continuation, fill_guess, close, guess_scale, jit_options):
    """Newton (with continuation) on one mesh; ``u`` in the canonical velocity scale."""
    import dolfinx

    mesh = mesh_data.mesh
    V = compat.function_space(mesh, compat.lagrange_element(mesh, degree, shape=(forms.N_FIELDS,)))
    u = dolfinx.fem.Function(V, name="fields")
    fill_guess(u)
    problem = build_problem(u, mesh_data, material, gravity, mu_w, quadrature, jit_options)
    # start on the constraint: the guess's (v, Lhat) scaled to the canonical flux (the
    # equations are homogeneous of degree one in them); guess_scale then perturbs that
    # start for the tests of guess invariance
    flux = compat.assemble_scalar(compat.form(forms.flux_functional(u, problem.measures[0])),
                                  mesh.comm)
    scale = guess_scale * (problem.flux_target / flux if flux < 0 else 1.0)
    u.x.array.reshape(-1, forms.N_FIELDS)[:, 6:10] *= scale
    u.x.scatter_forward()
    guess = u.x.array.copy()
    attempts = Attempts(problem, problem.mu_w, u, settings, material)
    try:
        ok, reason = solve_with_continuation(attempts, mu_w, snes_type, continuation, guess, close)
    finally:
        problem.destroy()
    if not ok:
        given = settings.get("petsc_options")
        stall, collapsed = stall_message(attempts, mu_w)
        # a collapsed multiplier is the physics (continuation.py): no SNES type or mesh
        # size cures it, so the usual advice would mislead
        advice = "" if collapsed and not given else (
            "; " + (f"the PETSc options given (fe.petsc_options = {given!r}) are a likely "
                    "cause; " if given else "")
            + "try another fe.snes_type, fe.linear_solver or a finer fe.mesh_size"
            + ("" if continuation else ", or fe.continuation = true"))
        raise ConvergenceError(
            f"fe: Newton did not converge ({problem.factor_failure or snes_reason(reason)}) after "
            f"{len(attempts.path)} attempt(s), {attempts.iterations} Newton steps on "
            f"{mesh_data.info.get('cells', '?')} cells" + stall + advice)
    return u, problem, attempts


def _normalise(u, mesh):
    """Scale ``(v, Lhat)`` so that ``v3(0, 0) = -1``; returns the factor."""
    velocity_scale = _velocity_scale_of(u, mesh)
    u.x.array.reshape(-1, forms.N_FIELDS)[:, 6:10] *= velocity_scale  # degree 1 in (v, Lhat)
    u.x.scatter_forward()
    return velocity_scale


def _cycles_end(adaptive, cycles):
    """Why the adaptive loop may not go on after ``cycles`` (None: it may)."""
    if not adaptive:
        return _ONE_MESH
    return f"{_MAX_CYCLES} adaptive cycles" if len(cycles) >= _MAX_CYCLES else None


def _miss(estimate, accuracy):
    """How far an estimate is from the targets (1: just met)."""
    wall = estimate["wall_max"] / accuracy["wall_target"] if accuracy["wall_target"] else 0.0
    worst = max(estimate["P"], estimate["v"], estimate.get("probe_max", 0.0))
    return max(worst / accuracy["target"], wall)


def _estimate_entry(accuracy):
    """The estimates a cycle lists in ``info["cycles"]``."""
    return {k: accuracy[k] for k in ("P", "v", "wall_max", "probe_max") if k in accuracy}


@dataclass
class MeshSolve:
    """The P(k) solve of one cycle and what the loop reports of it."""

    mesh_data: object
    u: object  #: the fields, normalised to ``v3(0, 0) = -1``
    solution: FESolution
    velocity_scale: float  #: the normalising factor of ``(v, Lhat)``
    flux_target: float
    flow_rate: float  #: over the whole cross-section
    checks: dict
    record: dict  #: this cycle's entry of ``info["cycles"]`` (cells, dofs, ...)
    t_start: float  #: ``perf_counter`` at the start of the cycle (meshing included)
    accuracy: dict = None
    indicator: object = None
    wall_indicator: object = None


class Cycles:
    """The cycles of one run of :func:`~fem_hopper.fem.solver.solve_fe` (module docstring).

    Args (keyword only, as :func:`~fem_hopper.fem.solver.solve_fe` has them):
        material, mu_w, gravity, outline, reduction: the problem (``reduction``: the
            symmetry sector, or None).
        degree, quadrature: the Lagrange degree and the quadrature degree.
        settings, snes_type, continuation, guess_scale, jit_options: Newton's.
        estimate, enriched, wall_points: the error estimate's.
        adaptive, judge, wall_target_error: whether the mesh is adapted, and the
            accuracies ``resolved`` is judged against (``inf``: no wall target).
        mesh_size, max_dofs, axis_size: the largest edge, the budget and the axis
            refinement of the next meshes.
        probes: ``(n, 2)`` points of the whole section held to the target, or None.
        comm: the run's communicator, for the memory budget.
    """

    def __init__(self, *, material, mu_w, gravity, outline, reduction, degree, quadrature,
                 settings, snes_type, continuation, guess_scale, jit_options, estimate, enriched,
                 wall_points, adaptive, judge, wall_target_error, mesh_size, max_dofs, axis_size,
                 comm, probes=None):
        self.material, self.mu_w, self.gravity = material, mu_w, gravity
        self.outline, self.reduction = outline, reduction
        self.degree, self.quadrature = degree, quadrature
        self.settings, self.snes_type, self.continuation = settings, snes_type, continuation
        self.guess_scale, self.jit_options = guess_scale, jit_options
        self.estimate, self.enriched, self.wall_points = estimate, enriched, wall_points
        self.adaptive, self.judge, self.wall_target_error = adaptive, judge, wall_target_error
        self.mesh_size, self.max_dofs, self.axis_size = mesh_size, max_dofs, axis_size
        self.probes = self.sector_probes = None
        if probes is not None:
            self.probes = np.asarray(probes, dtype=float).reshape(-1, 2)
            # where the probes lie on the meshed sector, for the refinement around them
            self.sector_probes = self.probes if reduction is None else np.column_stack(
                reduction.to_sector(self.probes[:, 0], self.probes[:, 1])[:2])
        self.targets = {"target": judge,
                        "wall_target": wall_target_error if math.isfinite(wall_target_error)
                        else None}
        self.cycles = []  #: ``info["cycles"]``
        self.totals = {key: 0.0 for key in _TIMINGS}
        self.iterations, self.history, self.path = 0, [], []
        #: meshed to predicted cells of the last mesh made from sizes (adapt.budgeted_sizes)
        self.mesh_ratio = 1.0
        #: what the cycles take of the machine's memory (adaptive runs only)
        self.memory = MemoryBudget(comm) if adaptive else None
        self.meshing_started = None  #: when the next mesh's meshing began

    def _flow_rate(self, velocity_scale, flux_target):
        # Q = -int v3 dX dY over the whole cross-section (the constraint: exact on the mesh)
        return -velocity_scale * flux_target * (1 if self.reduction is None else self.reduction.order)

    # -- the P(k) solve --------------------------------------------------------------
    def solve(self, mesh_data, fill_guess, close, t_start):
        """Newton on ``mesh_data`` from ``fill_guess`` (``close``: exact Newton first),
        normalised and checked -> :class:`MeshSolve`."""
        u, problem, attempts = _solve_on_mesh(
            mesh_data, self.material, self.mu_w, self.gravity, self.degree, self.quadrature,
            self.settings, self.snes_type, self.continuation, fill_guess, close,
            self.guess_scale, self.jit_options)
        for key in ("compile_seconds", "assemble_seconds", "solve_seconds"):
            self.totals[key] += attempts.timings[key]
        self.iterations += attempts.iterations
        self.history += attempts.history
        self.path += attempts.path if len(attempts.path) > 1 else []
        _, ds_wall, _ = problem.measures
        velocity_scale = _normalise(u, mesh_data.mesh)
        checks = physical_check(self.material, u, ds_wall)
        dofs = int(u.function_space.dofmap.index_map.size_global * forms.N_FIELDS + 1)
        record = {"cells": int(mesh_data.info.get("cells", 0)), "dofs": dofs,
                  "h_min": float(mesh_data.info.get("h_min", 0.0)),
                  "newton_iterations": attempts.iterations,
                  # the steps that assembled and factorised a Hessian, and the chord
                  # steps that reused one (fem/problem.py)
                  "hessians": dict(problem.hessians)}
        return MeshSolve(mesh_data, u, FESolution(self.material, u, mesh_data, self.outline, {},
                                                  self.reduction),
                         velocity_scale, problem.flux_target,
                         self._flow_rate(velocity_scale, problem.flux_target), checks, record,
                         t_start)

    # -- the estimate and the decision -----------------------------------------------
    def conclude(self, step, mesher):
        """Estimate ``step``'s error, record the cycle and decide what next.

        Args:
            step: this cycle's :class:`MeshSolve`.
            mesher: ``mesher(size_map, t_start) -> MeshData``, the next mesh's maker.

        Returns:
            ``(stop, why, next_mesh)``: whether the loop stops (``why``: the reason when
            the targets are not met), else the next mesh, within ``max_dofs``
            (:meth:`_mesh_within_budget`; :attr:`meshing_started`: when its meshing began).
        """
        est = u1 = scale_1 = None
        if self.estimate:
            t_est = time.perf_counter()
            if self.enriched is None:
                progress.report(f"fe: error estimate (P{self.degree + 1} on the same mesh)")
                u1, est = self._enriched_solve(step, 1.0 / step.velocity_scale,
                                               fraction=self._fraction(),
                                               fallback=lambda: self._fallback(step))
                if not est["converged"]:
                    return self._estimate_failed(step, est, t_est, mesher)
                scale_1, companion, flow_rate_1 = self._companion(step, u1)
            else:  # the P(k+1) solve of this mesh, done by the caller
                companion, flow_rate_1 = self.enriched, self.enriched.info["flow_rate"]
            self._record(step, companion, est, flow_rate_1)
            self.totals["estimate_seconds"] += time.perf_counter() - t_est
            step.record["estimate_seconds"] = time.perf_counter() - t_est
            step.record["estimate"] = _estimate_entry(step.accuracy)
            step.record["estimate_newton_steps"] = est["newton_steps"] if est else 0
        step.record["seconds"] = time.perf_counter() - step.t_start
        self.cycles.append(step.record)
        stop, why, plan = self._next_step(step)
        loose = est is not None and est["fraction"] > CHORD_FRACTION
        if loose and (stop or _miss(step.accuracy, step.accuracy) <= MARKING_MARGIN):
            # the loop may report or stop on this estimate, or the looser solve cannot
            # tell whether the targets are met: finish the P(k+1) solve from where it stopped
            self._finish(step, u1, scale_1)
            loose = False
            stop, why, plan = self._next_step(step)
        next_mesh = None
        if not stop:
            next_mesh, why = self._mesh_within_budget(step, plan, mesher)
            stop = next_mesh is None
            if stop and loose:  # the run stops on this estimate after all
                self._finish(step, u1, scale_1)
                why = None if step.accuracy["resolved"] else why
        check_friction(step.checks, step.accuracy)
        return stop, why, next_mesh

    def _mesh_within_budget(self, step, plan, mesher):
        """The next mesh, made from ``plan`` (:class:`.adapt.Refinement`) and cut again
        while gmsh's mesh is beyond the plan's budget (``max_dofs``, or less where the
        memory holds less: :meth:`_budget`; at most :data:`_RECUTS` times):
        ``(MeshData, None)`` or ``(None, why)``.  Each mesh made calibrates the cell model
        of the next prediction (:attr:`mesh_ratio`)."""
        self.meshing_started = time.perf_counter()
        for attempt in range(_RECUTS + 1):
            mesh_data = mesher(plan.size_map(), time.perf_counter())
            cells = int(mesh_data.info.get("cells", 0))
            self.mesh_ratio = plan.ratio(cells)
            if plan.fits(cells):
                return mesh_data, None
            dofs = cells * plan.dofs_per_cell
            step.record.setdefault("next_mesh_recut_from_dofs", []).append(round(dofs))
            recut, why = plan.recut(cells) if attempt < _RECUTS else (None, None)
            if recut is None:
                return None, (f"the next mesh came out with about {dofs:.3g} dofs > {plan.limit}"
                              + (f" ({why})" if why else f", cut {_RECUTS} times"))
            progress.report(f"fe: {cells} cells, about {dofs:.3g} dofs > {plan.limit}: cut again")
            plan = recut

    def _fraction(self):
        """The bound of this cycle's P(k+1) solve: marking only while far from the targets."""
        # a cycle far from the targets (the previous one missed them by more than twice
        # the margin: a cycle divides the miss by 1.5-3 on the p = 20 square) only marks
        # cells: a looser P(k+1) solve, finished whenever the loop could report or stop on it
        previous = [c["estimate"] for c in self.cycles if c.get("estimate")]
        return (MARKING_FRACTION if self.adaptive and len(self.cycles) + 1 < _MAX_CYCLES and (
            not previous or _miss(previous[-1], self.targets) > 2 * MARKING_MARGIN)
            else CHORD_FRACTION)

    def _halved_mesh(self, step):
        """``(Refinement, None)`` of ``step``'s mesh with every cell halved, the remedy of
        a failed estimate, or ``(None, why not)`` (one mesh, the cycles or the budget)."""
        why = _cycles_end(self.adaptive, self.cycles + [step.record])
        if why:
            return None, why
        max_dofs, limit = self._budget(step)
        return adapt.halved_sizes(
            step.mesh_data.mesh, self.mesh_size, step.record["dofs"] / max(step.record["cells"], 1),
            max_dofs, self.mesh_ratio, limit)

    def _fallback(self, step):
        """Whether a P(k+1) solve whose Newton corrections diverge hopelessly goes on to
        the globalised fallback (:func:`~.estimate.enriched_solution`): not when the whole
        mesh can be refined instead, nor when it diverged so on the previous mesh too
        (the square at von Mises mu_w = 0.45, P2: 7e15 on 334 cells, 4.5e18 on 1461,
        whose fallbacks took 40 s and 150 s before the refusal)."""
        return not self._previous_hopeless() and self._halved_mesh(step)[0] is None

    def _previous_hopeless(self):
        """Whether the last cycle's P(k+1) corrections diverged hopelessly."""
        return bool(self.cycles and self.cycles[-1].get("estimate_hopeless"))

    def _enriched_solve(self, step, velocity_scale, **kwargs):
        return enriched_solution(step.u, step.mesh_data, self.material, self.gravity, self.mu_w,
                                 self.settings, self.jit_options, velocity_scale=velocity_scale,
                                 **kwargs)

    def _companion(self, step, u1):
        """``(scale, FESolution, flow rate)`` of the P(k+1) fields ``u1``, normalised."""
        scale_1 = _normalise(u1, step.mesh_data.mesh)
        companion = FESolution(self.material, u1, step.mesh_data, self.outline, {}, self.reduction)
        return scale_1, companion, self._flow_rate(scale_1, step.flux_target)

    def _record(self, step, companion, est, flow_rate_1):
        """The accuracy record and indicators of ``step`` against its P(k+1) companion."""
        step.accuracy, step.indicator, step.wall_indicator = accuracy_record(
            step.solution, companion, step.mesh_data, self.outline, 2 * (self.degree + 1) + 2,
            self.judge, self.wall_target_error, self.wall_points, self.probes)
        accuracy = step.accuracy
        accuracy["flow_rate"] = abs(step.flow_rate - flow_rate_1) / abs(flow_rate_1)
        accuracy["companion"] = "given" if est is None else "solved"
        if est is not None:  # how the P(k+1) problem was solved (estimate.py)
            accuracy["estimate_solve"] = {key: est[key] for key in (
                "solve", "newton_steps", "chord_steps", "chord_ratio", "contraction",
                "newton_iterations", "fraction")}
            self.totals["compile_seconds"] += est["compile_seconds"]
        progress.report("fe: estimated relative errors P {P:.2e}, v {v:.2e}, wall max "
                        "{wall_max:.2e}".format(**accuracy)
                        + (" (marking only)" if est and est["fraction"] > CHORD_FRACTION else ""))

    def _finish(self, step, u1, scale_1):
        """Finish a marking-only P(k+1) solve to ``CHORD_FRACTION`` and record it again."""
        t_est = time.perf_counter()
        u1, est = self._enriched_solve(step, 1.0 / scale_1, start=u1)
        if not est["converged"]:
            raise ConvergenceError(
                f"fe: the P{self.degree + 1} solve of the error estimate did not converge "
                f"({est['factor_failure'] or snes_reason(est['reason'])}) from its own looser "
                "solution")
        _, companion, flow_rate_1 = self._companion(step, u1)
        self._record(step, companion, est, flow_rate_1)
        self.totals["estimate_seconds"] += time.perf_counter() - t_est
        record = step.record
        record.update(estimate=_estimate_entry(step.accuracy),
                      finished=True,
                      estimate_seconds=record["estimate_seconds"] + time.perf_counter() - t_est,
                      estimate_newton_steps=record["estimate_newton_steps"] + est["newton_steps"],
                      seconds=time.perf_counter() - step.t_start)

    def _estimate_failed(self, step, est, t_est, mesher):
        """Record a cycle whose P(k+1) solve failed -> ``(False, None, next mesh)``, every cell halved;
        raises ConvergenceError where the loop cannot refine."""
        cause = (f"its Newton corrections diverged, a chord {est['contraction']:.1e} times "
                 "its step" if est.get("hopeless") else snes_reason(est["reason"]))
        failure = (f"the P{self.degree + 1} solve of the error estimate did not converge "
                   f"({cause}) from the P{self.degree} solution")
        self.totals["estimate_seconds"] += time.perf_counter() - t_est
        if est.get("factor_failure"):
            # the linear algebra failed, not the P(k) solution: a finer mesh cannot help
            raise ConvergenceError(
                f"fe: the P{self.degree + 1} solve of the error estimate failed on "
                f"{step.record['cells']} cells: {est['factor_failure']}; the estimate cannot "
                "be computed on this mesh (a smaller fe.max_dofs stops the adaptive run before it)")
        step.record.update(estimate=None, estimate_failed=failure,
                           estimate_hopeless=bool(est.get("hopeless")),
                           seconds=time.perf_counter() - step.t_start)
        if est.get("hopeless") and self._previous_hopeless():
            self.cycles.append(step.record)
            raise ConvergenceError(
                f"fe: {failure}, as on the previous mesh (whose every cell this one halved): "
                f"the P{self.degree} solution is not trustworthy; try a finer fe.mesh_size")
        # so far from its P(k+1) companion, the P(k) solution's error is large: an
        # adaptive run refines the whole mesh and tries again
        plan, why = self._halved_mesh(step)
        self.cycles.append(step.record)
        if plan is not None:
            progress.report(f"fe: {failure}: refining the whole mesh")
            next_mesh, why = self._mesh_within_budget(step, plan, mesher)
            if next_mesh is not None:
                return False, None, next_mesh
        raise ConvergenceError(
            f"fe: {failure}: the P{self.degree} solution is not trustworthy "
            f"({why}); try a finer fe.mesh_size")

    def _next_step(self, step):
        """``(stop, why, Refinement of the next mesh)`` after the last of the cycles."""
        accuracy, cycles = step.accuracy, self.cycles
        resolved = accuracy is not None and accuracy["resolved"]
        why = None if resolved else _cycles_end(self.adaptive, cycles)
        if resolved or why:
            return True, why, None
        points, h, eta, eta_wall = adapt.gathered_cells(step.mesh_data.mesh, step.indicator,
                                                        step.wall_indicator)
        progress_ratio = [_miss(c["estimate"], accuracy) for c in cycles[-3:] if c.get("estimate")]
        if len(progress_ratio) == 3 and min(progress_ratio[1:]) > 0.8 * progress_ratio[0]:
            return True, "the estimate stopped improving under refinement" + self._located(
                accuracy, points, eta, True), None
        h_new = adapt.refined_sizes(eta, h, self.degree, self.judge, self.mesh_size, eta_wall,
                                    accuracy["wall_target"] or math.inf)
        if self.axis_size is not None:
            h_new = np.minimum(h_new, adapt.axis_sizes(points, self.axis_size))
        if accuracy.get("probes"):
            errors = [max(e["P"], e["v"]) for e in accuracy["probes"]]
            h_new = np.minimum(h_new, adapt.probe_sizes(points, h, self.sector_probes, errors,
                                                        self.degree, self.judge))
        max_dofs, limit = self._budget(step)
        plan, why = adapt.budgeted_sizes(
            points, h, h_new, step.record["dofs"] / max(step.record["cells"], 1), max_dofs,
            self.mesh_ratio, limit)
        if plan is None:
            why += self._located(accuracy, points, eta, False)
        elif plan.asked is not None:
            step.record["next_mesh_cut_from_dofs"] = plan.asked
            progress.report(f"fe: the next mesh would need about {plan.asked:.3g} dofs > {limit}: "
                            "cut to the budget, the cells asked to refine most first")
        return plan is None, why, plan

    def _budget(self, step):
        """``(max dofs, words)`` of the next mesh: ``max_dofs``, or less where the memory
        measured on ``step`` allows less (:mod:`.memory`)."""
        allowed, words = self.memory.allowed_dofs(step.record["dofs"]) if self.memory else (None, None)
        step.record["memory_dofs"] = allowed
        if allowed is not None and allowed < self.max_dofs:
            return allowed, words
        return self.max_dofs, None

    def _located(self, accuracy, points, eta, stalled):
        """Words on where the unmet estimate sits, recorded as ``accuracy["error_at_junctions"]``
        (:func:`.adapt.error_at_junctions`)."""
        where, words = adapt.error_at_junctions(points, eta, self.outline, stalled)
        if where is not None:
            accuracy["error_at_junctions"] = where
        return words
