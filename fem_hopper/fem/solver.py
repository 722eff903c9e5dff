"""The finite-element driver: mesh, guess, Newton with continuation, estimate, adaptivity.

:func:`solve_fe` runs the whole pipeline on a shape or a planar outline and returns an
:class:`~fem_hopper.fem.solution.FESolution` whose ``info["accuracy"]`` holds its own
error estimate (:mod:`.estimate`).

Adaptivity (``target_error``): solve, estimate, and while the estimate misses the
target remesh the exact geometry with the sizes the indicator asks for
(:mod:`.adapt`), starting each Newton solve from the previous cycle's solution, until
the target is met or the next mesh would exceed ``max_dofs`` (then the result says
``resolved: false`` and a warning goes to stderr).  Every cycle is listed in
``info["cycles"]``.

Initial guess: the radial solution of the cone with the shape's mean half-angle (for a
general outline: the cone of equal cross-section area), interpolated at the nodes;
nodes outside that cone take the value on its wall along their ray.  The discrete
problem does not depend on it (:func:`fem_hopper.fem.problem.build_problem`).

Continuation, when the direct (exact) Newton solve fails, or at once for shapes other
than the cone, whose guess is only approximate (option ``continuation``):
first Gauss-Newton steps with a line search on the functional ``J`` (descent
directions even where the exact Hessian is indefinite) followed by exact Newton, then
a path in the wall friction from ``mu_w = 0`` to the target with the same two phases,
halving the step on failure.  Every attempt is recorded in ``info["continuation"]``.

Symmetry (option ``symmetry``, :mod:`.symmetry`): with ``"auto"`` the mesh is the
sector between adjacent mirror lines of outline and gravity (the half plane for a
single line, and for the cone; twice the smallest sector where one of its cuts would
meet the wall at a corner of the outline), with least-squares mirror conditions on the
cuts and the axis, a corner of such a sector, refined (:func:`.symmetry.axis_size`); the
result is evaluated on the whole cross-section through the group.

Physical checks after convergence: ``T`` positive definite and ``L > 0`` at every
node, and the wall traction opposing the slip (``NotPhysicalError``); a region that
barely deforms (``min L / mean L`` below :data:`NEAR_RIGID`) is reported, as a sign of
the mass-flow limit or of a spurious branch that the estimate must confirm or refute.
No convergence raises ``ConvergenceError`` with the SNES reason.
"""

import math
import time

import numpy as np

from .. import compat, progress
from ..errors import ConvergenceError, InputError
from ..friction_limit import explained_scene
from . import adapt, forms
from .checks import check_friction, physical_check, velocity_scale as _velocity_scale_of
from .continuation import Attempts, solve_with_continuation
from .estimate import (CHORD_FRACTION, MARKING_FRACTION, MARKING_MARGIN, accuracy_record,
                       enriched_solution)
from .guess import radial_guess, transferred_guess
from .options import (DEFAULT_DEGREE, DEFAULT_MAX_DOFS, DEFAULT_MESH_SIZE, DEFAULT_TARGET_ERROR,
                      DEFAULT_WALL_TARGET_ERROR)
from .petsc_options import snes_reason
from .problem import build_problem
from .solution import FESolution
from .shared_mesh import check_given_mesh
from .symmetry import axis_size as axis_size_of, choose_reduction

__all__ = ["solve_fe", "solve_scene", "NEAR_RIGID"]

_MAX_CYCLES = 8
_ONE_MESH = "one mesh (fe.target_error = 0)"
#: ``min L / mean L`` below which a region of the section is reported as barely deforming
NEAR_RIGID = 1e-3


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


# ---------------------------------------------------------------------------------
# One mesh, then the adaptive loop
# ---------------------------------------------------------------------------------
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
    attempts = Attempts(problem, problem.mu_w, u, settings)
    try:
        ok, reason = solve_with_continuation(attempts, mu_w, snes_type, continuation, guess, close)
    finally:
        problem.destroy()
    if not ok:
        given = settings.get("petsc_options")
        raise ConvergenceError(
            f"fe: Newton did not converge ({snes_reason(reason)}) after "
            f"{len(attempts.path)} attempt(s), {attempts.iterations} Newton steps on "
            f"{mesh_data.info.get('cells', '?')} cells; "
            + (f"the PETSc options given (fe.petsc_options = {given!r}) are a likely cause; "
               if given else "")
            + "try another fe.snes_type, fe.linear_solver or a finer fe.mesh_size"
            + ("" if continuation else ", or fe.continuation = true"))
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
    return max(estimate["P"] / accuracy["target"], estimate["v"] / accuracy["target"], wall)


def solve_fe(domain, material, mu_w, gravity=(0.0, 0.0, -1.0), degree=DEFAULT_DEGREE,
             mesh_size=DEFAULT_MESH_SIZE, corner_size=None, wall_size=None, curvature_points=24,
             quadrature_degree=0, snes_type="newtonls", linear_solver="mumps", petsc_options="",
             rtol=1e-10, atol=1e-12, max_iterations=30, continuation=True, symmetry="none",
             target_error=None, wall_target_error=None, max_dofs=DEFAULT_MAX_DOFS, estimate=True,
             wall_points=512, mesh_data=None, enriched=None, initial=None,
             guess_scale=1.0, comm=None, jit_options=None):
    """Solve the similarity equations by finite elements on the cross-section.

    Args:
        domain: a shape (:mod:`fem_hopper.geometry.shapes`) or a planar outline
            (:class:`~fem_hopper.geometry.outline.PlanarOutline`).
        material: a :mod:`fem_hopper.materials` material.
        mu_w: wall friction coefficient.
        gravity: unit vector ``rho g`` in the hopper frame (``scene.gravity()``).
        degree: Lagrange degree of the fields and of the geometry (1, 2, 3).
        mesh_size, corner_size, wall_size, curvature_points: mesh options (the first
            mesh of an adaptive run; ``mesh_size`` stays the largest edge length).
        quadrature_degree: 0 for the default ``2 degree + 2``.
        snes_type: ``"newtonls"`` or ``"newtontr"``.
        linear_solver: ``"mumps"`` or ``"iterative"``.
        petsc_options: PETSc options string passed through to this solve.
        rtol, atol, max_iterations: SNES tolerances.
        continuation: Gauss-Newton globalisation and a friction path when Newton fails.
        symmetry: ``"auto"``: solve on a sector the outline's and gravity's mirror
            symmetry allow (:mod:`.symmetry`: the smallest, or twice it where one of its
            cuts would meet the wall at a corner of the outline), results on the whole section;
            ``"none"``: the whole cross-section (the default here; scenes default to auto).
        target_error: relative L2 accuracy for ``P`` and ``v``; with a value the mesh is
            adapted until the estimate meets it (needs ``estimate``); ``None``: one mesh,
            whose ``resolved`` is judged against the scene defaults (1e-4, 1e-3 wall).
        wall_target_error: relative accuracy of the peak wall normal stress (default
            ``target_error``).
        max_dofs: budget of an adaptive run.
        estimate: compute ``info["accuracy"]`` (one P(k+1) solve per mesh).
        wall_points: wall samples for the peak wall stress of the estimate.
        mesh_data: a mesh of the domain made by :func:`~.shared_mesh.fixed_mesh` (one mesh, no
            adaptivity), shared by several degrees (convergence studies); its geometry
            order may exceed ``degree``.  None: meshed here with the mesh options.
        enriched: the P(k+1) :class:`FESolution` on that same ``mesh_data`` (another
            solve of this function), used as the estimate's companion instead of
            solving it again: the P(k+1) discrete problem is the same, solved to the
            tighter tolerance of a full solve.
        initial: an :class:`FESolution` of the same problem on another mesh of the same
            outline (the coarser level of a study's ladder): the guess is its values at
            this mesh's nodes (as an adaptive cycle starts from the one before), from
            which exact Newton starts directly (the globalised path if it fails),
            instead of the radial guess.
        guess_scale: multiplies the guess's velocity and multiplier (the result must
            not change: tests of the guess invariance).
        comm: MPI communicator (default COMM_WORLD).

    Returns:
        :class:`FESolution` with ``v3(0, 0) = -1``.

    Raises:
        InputError, ConvergenceError, NotPhysicalError.
    """
    from mpi4py import MPI

    from ..geometry.mesh import build_mesh
    from ..radial import solve_radial

    comm = MPI.COMM_WORLD if comm is None else comm
    degree, mesh_size, mu_w = int(degree), float(mesh_size), float(mu_w)
    gravity = _check_inputs(degree, mesh_size, mu_w, gravity)
    if target_error is not None and not (0 < float(target_error) < 1):
        raise InputError(f"fe.target_error = {target_error}: must lie in (0, 1)")
    if target_error is not None and not estimate:
        raise InputError("fe.target_error needs the error estimate (estimate = False given)")
    if mesh_data is not None and target_error is not None:
        raise InputError("fe: a given mesh is one mesh: no fe.target_error (adaptivity)")
    q = int(quadrature_degree) or 2 * degree + 2
    t_start = time.perf_counter()
    outline = domain.planar_outline()
    if np.linalg.norm(np.asarray(outline.axis, dtype=float)) > 1e-12 * outline.size:
        raise InputError("hopper: the outline's axis point must be the origin (0, 0)")
    reduction = choose_reduction(outline, gravity, symmetry)
    # at a sharp corner the wall stress is singular: its peak does not converge, so it is
    # estimated and reported but not a target of the adaptive loop
    sharp_corners = len(outline.corners())
    # what "resolved" is judged against: the targets, or the defaults for a single mesh
    adaptive = target_error is not None
    judge = float(target_error) if adaptive else DEFAULT_TARGET_ERROR
    if wall_target_error is None:
        wall_target_error = judge if adaptive else DEFAULT_WALL_TARGET_ERROR
    if sharp_corners:
        wall_target_error = math.inf
    cells, dofs = adapt.uniform_mesh_estimate(
        outline.area() / (1 if reduction is None else reduction.order), mesh_size, degree)
    if mesh_data is not None:
        check_given_mesh(mesh_data, reduction, enriched, degree)
    elif dofs > max_dofs:
        raise InputError(
            f"fe.mesh_size = {mesh_size:g}: the first mesh would have at least {cells:.2g} cells "
            f"({dofs:.2g} unknowns at degree {degree}), beyond fe.max_dofs = {max_dofs}; use a "
            "larger fe.mesh_size (the adaptive run refines where needed) or raise fe.max_dofs")
    axis_size = axis_size_of(reduction, mesh_size)
    mesh_options = dict(order=degree, corner_size=corner_size, wall_size=wall_size, comm=comm,
                        axis_size=axis_size,
                        curvature_points=curvature_points or None,
                        sector=None if reduction is None else reduction.sector)
    settings = dict(linear_solver=linear_solver, rtol=rtol, atol=atol,
                    max_iterations=max_iterations, petsc_options=petsc_options)

    theta_g = domain.mean_half_angle
    radial = solve_radial(material, theta_g, mu_w)
    fill_guess = lambda u: radial_guess(u, radial, material)  # noqa: E731
    # a cone's guess is its radial solution: exact Newton converges from it directly
    close = domain.cone_half_angle is not None
    if initial is not None:
        # the same discrete problem on a coarser mesh: its solution is within the
        # discretisation error of this one, the basin of exact Newton
        fill_guess, close = transferred_guess(initial), True
    size_map, cycles, totals = None, [], {"mesh_seconds": 0.0, "compile_seconds": 0.0,
                                          "assemble_seconds": 0.0, "solve_seconds": 0.0,
                                          "estimate_seconds": 0.0}

    def record(solution, companion, mesh_data, est, flow_rate, flow_rate_1):
        """The accuracy record and indicators of ``solution`` against its P(k+1) companion."""
        accuracy, indicator, wall_indicator = accuracy_record(
            solution, companion, mesh_data, outline, 2 * (degree + 1) + 2, judge,
            wall_target_error, wall_points)
        accuracy["flow_rate"] = abs(flow_rate - flow_rate_1) / abs(flow_rate_1)
        accuracy["companion"] = "given" if est is None else "solved"
        if est is not None:  # how the P(k+1) problem was solved (estimate.py)
            accuracy["estimate_solve"] = {key: est[key] for key in (
                "solve", "newton_steps", "chord_steps", "chord_ratio", "contraction",
                "newton_iterations", "fraction")}
            totals["compile_seconds"] += est["compile_seconds"]
        progress.report("fe: estimated relative errors P {P:.2e}, v {v:.2e}, wall max "
                        "{wall_max:.2e}".format(**accuracy)
                        + (" (marking only)" if est and est["fraction"] > CHORD_FRACTION else ""))
        return accuracy, indicator, wall_indicator

    def next_step(accuracy, cycles, mesh, indicator, wall_indicator):
        """``(stop, why, size map of the next mesh)`` after the last of ``cycles``."""
        resolved = accuracy is not None and accuracy["resolved"]
        why = None if resolved else _cycles_end(adaptive, cycles)
        if resolved or why:
            return True, why, None
        progress_ratio = [_miss(c["estimate"], accuracy) for c in cycles[-3:] if c.get("estimate")]
        if len(progress_ratio) == 3 and min(progress_ratio[1:]) > 0.8 * progress_ratio[0]:
            return True, "the estimate stopped improving under refinement", None
        points, h, eta, eta_wall = adapt.gathered_cells(mesh, indicator, wall_indicator)
        h_new = adapt.refined_sizes(eta, h, degree, float(target_error), mesh_size, eta_wall,
                                    accuracy["wall_target"] or math.inf)
        if axis_size is not None:
            h_new = np.minimum(h_new, adapt.axis_sizes(points, axis_size))
        size_map, why = adapt.budgeted_size_map(points, h, h_new, dofs / max(cycles[-1]["cells"], 1),
                                                max_dofs)
        return size_map is None, why, size_map

    targets = {"target": judge,
               "wall_target": wall_target_error if math.isfinite(wall_target_error) else None}
    iterations, history, path = 0, [], []
    stop_reason = None
    given_mesh = mesh_data
    while True:
        t_cycle = time.perf_counter()
        progress.report(f"fe: meshing (P{degree}, h = {mesh_size:g}"
                        + (", adapted" if size_map is not None else "")
                        + (", symmetry sector {:g}..{:g} deg".format(*np.degrees(reduction.sector))
                           if reduction is not None else "") + ")")
        if given_mesh is None:
            mesh_data = build_mesh(outline, mesh_size=mesh_size, size_map=size_map, **mesh_options)
        mesh_seconds = time.perf_counter() - t_cycle
        totals["mesh_seconds"] += mesh_seconds
        mesh = mesh_data.mesh
        progress.report(f"fe: {mesh_data.info.get('cells', '?')} cells in {mesh_seconds:.2f} s; "
                        "compiling forms (first time per degree and law: tens of seconds)")
        u, problem, attempts = _solve_on_mesh(mesh_data, material, mu_w, gravity, degree, q,
                                              settings, snes_type, continuation, fill_guess,
                                              close, guess_scale, jit_options)
        for key in ("compile_seconds", "assemble_seconds", "solve_seconds"):
            totals[key] += attempts.timings[key]
        iterations += attempts.iterations
        history += attempts.history
        path += attempts.path if len(attempts.path) > 1 else []
        dx, ds_wall, _ = problem.measures
        flux_target = problem.flux_target
        velocity_scale = _normalise(u, mesh)
        checks = physical_check(material, u, dx, ds_wall)
        dofs = int(u.function_space.dofmap.index_map.size_global * forms.N_FIELDS + 1)
        # Q = -int v3 dX dY over the whole cross-section (the constraint: exact on the mesh)
        flow_rate = -velocity_scale * flux_target * (1 if reduction is None else reduction.order)
        solution = FESolution(material, u, mesh_data, outline, {}, reduction)
        cycle = {"cells": int(mesh_data.info.get("cells", 0)), "dofs": dofs,
                 "h_min": float(mesh_data.info.get("h_min", 0.0)),
                 "newton_iterations": attempts.iterations}
        accuracy = indicator = wall_indicator = est = None
        if estimate:
            t_est = time.perf_counter()
            if enriched is None:
                progress.report(f"fe: error estimate (P{degree + 1} on the same mesh)")
                # a cycle far from the targets (the previous one missed them by more than
                # twice the margin: a cycle divides the miss by 1.5-3 on the p = 20
                # square) only marks cells: a looser P(k+1) solve, finished below
                # whenever the loop could report or stop on it
                previous = [c["estimate"] for c in cycles if c.get("estimate")]
                fraction = (MARKING_FRACTION if adaptive and len(cycles) + 1 < _MAX_CYCLES and (
                    not previous or _miss(previous[-1], targets)
                    > 2 * MARKING_MARGIN) else CHORD_FRACTION)
                u1, est = enriched_solution(u, mesh_data, material, gravity, mu_w, settings,
                                            jit_options, velocity_scale=1.0 / velocity_scale,
                                            fraction=fraction)
                if not est["converged"]:
                    failure = (f"the P{degree + 1} solve of the error estimate did not converge "
                               f"({snes_reason(est['reason'])}) from the P{degree} solution")
                    totals["estimate_seconds"] += time.perf_counter() - t_est
                    cycle.update(estimate=None, estimate_failed=failure,
                                 seconds=time.perf_counter() - t_cycle)
                    cycles.append(cycle)
                    # so far from its P(k+1) companion, the P(k) solution's error is large:
                    # an adaptive run refines the whole mesh and tries again
                    stop_reason = _cycles_end(adaptive, cycles)
                    size_map, stop_reason = (
                        (None, stop_reason) if stop_reason else
                        adapt.halved_size_map(mesh, mesh_size, dofs / max(cycle["cells"], 1), max_dofs))
                    if size_map is None:
                        raise ConvergenceError(
                            f"fe: {failure}: the P{degree} solution is not trustworthy "
                            f"({stop_reason}); try a finer fe.mesh_size")
                    progress.report(f"fe: {failure}: refining the whole mesh")
                    fill_guess, close = transferred_guess(solution), False
                    continue
                scale_1 = _normalise(u1, mesh)
                companion = FESolution(material, u1, mesh_data, outline, {}, reduction)
                flow_rate_1 = -scale_1 * flux_target * (1 if reduction is None else reduction.order)
            else:  # the P(k+1) solve of this mesh, done by the caller
                companion, flow_rate_1 = enriched, enriched.info["flow_rate"]
            accuracy, indicator, wall_indicator = record(solution, companion, mesh_data, est,
                                                         flow_rate, flow_rate_1)
            totals["estimate_seconds"] += time.perf_counter() - t_est
            cycle["estimate_seconds"] = time.perf_counter() - t_est
            cycle["estimate"] = {k: accuracy[k] for k in ("P", "v", "wall_max")}
            cycle["estimate_newton_steps"] = est["newton_steps"] if est else 0
        cycle["seconds"] = time.perf_counter() - t_cycle
        cycles.append(cycle)
        stop, stop_reason, size_map = next_step(accuracy, cycles, mesh, indicator, wall_indicator)
        if est is not None and est["fraction"] > CHORD_FRACTION and (
                stop or _miss(accuracy, accuracy) <= MARKING_MARGIN):
            # the loop may report or stop on this estimate, or the looser solve cannot
            # tell whether the targets are met: finish the P(k+1) solve from where it stopped
            t_est = time.perf_counter()
            u1, est = enriched_solution(u, mesh_data, material, gravity, mu_w, settings,
                                        jit_options, velocity_scale=1.0 / scale_1, start=u1)
            if not est["converged"]:
                raise ConvergenceError(
                    f"fe: the P{degree + 1} solve of the error estimate did not converge "
                    f"({snes_reason(est['reason'])}) from its own looser solution")
            scale_1 = _normalise(u1, mesh)
            companion = FESolution(material, u1, mesh_data, outline, {}, reduction)
            flow_rate_1 = -scale_1 * flux_target * (1 if reduction is None else reduction.order)
            accuracy, indicator, wall_indicator = record(solution, companion, mesh_data, est,
                                                         flow_rate, flow_rate_1)
            totals["estimate_seconds"] += time.perf_counter() - t_est
            cycle.update(estimate={k: accuracy[k] for k in ("P", "v", "wall_max")}, finished=True,
                         estimate_seconds=cycle["estimate_seconds"] + time.perf_counter() - t_est,
                         estimate_newton_steps=cycle["estimate_newton_steps"] + est["newton_steps"],
                         seconds=time.perf_counter() - t_cycle)
            stop, stop_reason, size_map = next_step(accuracy, cycles, mesh, indicator, wall_indicator)
        companion = None
        check_friction(checks, accuracy)
        if stop:
            break
        # from the previous cycle's solution, Gauss-Newton first: exact Newton stalls on
        # the refined corners at a residual of ~1e-7 (measured on the p = 20 square)
        fill_guess, close = transferred_guess(solution), False

    if accuracy is not None and sharp_corners:
        accuracy["wall_max_note"] = (f"{sharp_corners} sharp corner(s): the wall stress is singular "
                                     "there, so its peak is estimated but not targeted")
    if accuracy is not None and not accuracy["resolved"]:
        accuracy["stopped"] = stop_reason
        progress.warn(
            f"fe: accuracy target {judge:g} not met ({accuracy['stopped']}): estimated "
            "relative errors P {P:.2e}, v {v:.2e}, wall max {wall_max:.2e}".format(**accuracy))
    ratio = checks["min_L_over_mean_L"]
    if ratio < NEAR_RIGID:
        confirmed = accuracy is not None and accuracy["resolved"]
        checks["near_rigid"] = {"min_L_over_mean_L": ratio, "confirmed_by_estimate": confirmed}
        progress.warn(f"fe: a region of the section barely deforms: min L / mean L = {ratio:.2e}"
                      " (near the mass-flow limit"
                      + ("; confirmed by the error estimate)" if confirmed
                         else "; not confirmed by the error estimate: treat with care)"))
    info = {
        "method": "fe",
        "degree": degree,
        "mesh_size": mesh_size,
        "quadrature_degree": q,
        "dofs": dofs,
        "cells": cycle["cells"],
        "ranks": comm.size,
        "newton_iterations": iterations,
        "residual_history": history,
        "continuation": path,
        "guess_half_angle_deg": math.degrees(theta_g),
        "velocity_scale": velocity_scale,
        "flow_rate": flow_rate,
        "symmetry": None if reduction is None else {"sector": list(reduction.sector),
                                                     "order": reduction.order},
        **totals,
        "total_seconds": time.perf_counter() - t_start,
        "checks": checks,
        "snes_type": snes_type,
        "linear_solver": linear_solver,
        "cycles": cycles,
    }
    if accuracy is not None:
        info["accuracy"] = accuracy
        solution.error_indicator = indicator
    solution.info.update(info)
    return solution


def solve_scene(scene, mesh_data=None, enriched=None, initial=None):
    """Solve a validated scene with the ``[fe]`` options (``mesh_data``, ``enriched``,
    ``initial``: see :func:`solve_fe`)."""
    opts = scene.data["fe"]
    domain = scene.section()
    with explained_scene(scene):
        return _solve_scene_fe(scene, domain, opts, mesh_data=mesh_data, enriched=enriched,
                               initial=initial)


def _solve_scene_fe(scene, domain, opts, **given):
    return solve_fe(
        domain, scene.material(), scene.mu_w, gravity=scene.gravity(),
        degree=opts["degree"], mesh_size=opts["mesh_size"], corner_size=opts["corner_size"],
        wall_size=opts["wall_size"], curvature_points=opts["curvature_points"],
        quadrature_degree=opts["quadrature_degree"], snes_type=opts["snes_type"],
        linear_solver=opts["linear_solver"], petsc_options=opts["petsc_options"],
        rtol=opts["rtol"], atol=opts["atol"], max_iterations=opts["max_iterations"],
        continuation=opts["continuation"], symmetry=opts["symmetry"],
        target_error=opts["target_error"] or None, wall_target_error=opts["wall_target_error"],
        max_dofs=opts["max_dofs"], **given)
