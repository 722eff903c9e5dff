"""The finite-element driver: input checks, set-up, the adaptive loop and its record.

:func:`solve_fe` runs the whole pipeline on a shape or a planar outline and returns an
:class:`~fem_hopper.fem.solution.FESolution` whose ``info["accuracy"]`` holds its own
error estimate (:mod:`.estimate`); :func:`solve_scene` does so with a scene's options.

Adaptivity (``target_error``): solve, estimate, and while the estimate misses the
target remesh the exact geometry with the sizes the indicator asks for
(:mod:`.adapt`), starting each Newton solve from the previous cycle's solution, until
the target is met or the next mesh would exceed ``max_dofs`` (then the result says
``resolved: false`` and a warning goes to stderr).  Every cycle is listed in
``info["cycles"]``.  What a cycle does (the solve on one mesh, the estimate with its
marking-only solves and their finishing, a failed estimate refining the whole mesh,
the decision to stop or the next size map) is :mod:`.cycle`'s; this module meshes and
loops.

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
A path that stalls says how far it got, and, where the plastic multiplier of its states
collapsed (the default L-shape: a dead zone forming before the target ``mu_w``), that the
friction is probably beyond the section's limit (:mod:`.continuation`).

Symmetry (option ``symmetry``, :mod:`.symmetry`): with ``"auto"`` the mesh is the
sector between adjacent mirror lines of outline and gravity (the half plane for a
single line, and for the cone; twice the smallest sector where one of its cuts would
meet the wall at a corner of the outline), with least-squares mirror conditions on the
cuts and the axis, a corner of such a sector, refined (:func:`.symmetry.axis_size`); the
result is evaluated on the whole cross-section through the group.

Physical checks after convergence (:mod:`.checks`, on every cycle): ``T`` positive
definite and ``L > 0`` at every node, and the wall traction opposing the slip
(``NotPhysicalError``); a region of the final solution that barely deforms
(``min L / mean L`` below :data:`NEAR_RIGID`) is reported, as a sign of the mass-flow
limit or of a spurious branch that the estimate must confirm or refute.  No
convergence raises ``ConvergenceError`` with the SNES reason.
"""

import math
import time

import numpy as np

from .. import progress
from ..errors import InputError
from ..friction_limit import explained_scene
from . import adapt
from .cycle import Cycles
from .guess import radial_guess, transferred_guess
from .memory import first_mesh_memory
from .options import (DEGREES, DEFAULT_DEGREE, DEFAULT_MAX_DOFS, DEFAULT_MESH_SIZE,
                      DEFAULT_TARGET_ERROR, DEFAULT_WALL_TARGET_ERROR, chosen_degree, geometry_order)
from .shared_mesh import check_given_mesh
from .symmetry import axis_size as axis_size_of, choose_reduction

__all__ = ["solve_fe", "solve_scene", "NEAR_RIGID"]

#: ``min L / mean L`` below which a region of the section is reported as barely deforming
NEAR_RIGID = 1e-3


def _check_inputs(degree, mesh_size, mu_w, gravity, target_error, estimate, mesh_data):
    """The checks of the arguments alone -> gravity as a 3-vector."""
    if degree not in DEGREES:
        raise InputError(f"fe.degree = {degree}: expected one of " + ", ".join(map(str, DEGREES)))
    if not (mesh_size > 0 and math.isfinite(mesh_size)):
        raise InputError(f"fe.mesh_size = {mesh_size}: must be a positive length")
    if not (mu_w >= 0 and math.isfinite(mu_w)):
        raise InputError(f"material.mu_w = {mu_w}: wall friction must be a finite number >= 0")
    g = np.asarray(gravity, dtype=float).reshape(-1)
    if g.size != 3 or not np.all(np.isfinite(g)) or np.linalg.norm(g) == 0:
        raise InputError(f"gravity = {gravity!r}: expected a nonzero 3-vector")
    if target_error is not None and not (0 < float(target_error) < 1):
        raise InputError(f"fe.target_error = {target_error}: must lie in (0, 1)")
    if target_error is not None and not estimate:
        raise InputError("fe.target_error needs the error estimate (estimate = False given)")
    if mesh_data is not None and target_error is not None:
        raise InputError("fe: a given mesh is one mesh: no fe.target_error (adaptivity)")
    return g


def _check_first_mesh(outline, reduction, mesh_size, degree, max_dofs, mesh_data, enriched, comm):
    """A given mesh must fit the run; a mesh made here must fit ``max_dofs``."""
    cells, dofs = adapt.uniform_mesh_estimate(
        outline.area() / (1 if reduction is None else reduction.order), mesh_size, degree)
    if mesh_data is not None:
        check_given_mesh(mesh_data, reduction, enriched, degree)
    elif dofs > max_dofs:
        raise InputError(
            f"fe.mesh_size = {mesh_size:g}: the first mesh would have at least {cells:.2g} cells "
            f"({dofs:.2g} unknowns at degree {degree}), beyond fe.max_dofs = {max_dofs}; use a "
            "larger fe.mesh_size (the adaptive run refines where needed) or raise fe.max_dofs")
    else:
        why = first_mesh_memory(dofs, comm)
        if why:
            raise InputError(
                f"fe.mesh_size = {mesh_size:g}: the first mesh would have at least {cells:.2g} "
                f"cells ({dofs:.2g} unknowns at degree {degree}) and need {why}; use a larger "
                "fe.mesh_size (the adaptive run refines where needed)")


def _targets(target_error, wall_target_error, sharp_corners):
    """``(adaptive, judge, wall target)``: what "resolved" is judged against (the targets,
    or the defaults for a single mesh)."""
    adaptive = target_error is not None
    judge = float(target_error) if adaptive else DEFAULT_TARGET_ERROR
    if wall_target_error is None:
        wall_target_error = judge if adaptive else DEFAULT_WALL_TARGET_ERROR
    if sharp_corners:
        # at a sharp corner the wall stress is singular: its peak does not converge, so
        # it is estimated and reported but not a target of the adaptive loop
        wall_target_error = math.inf
    return adaptive, judge, wall_target_error


def _first_guess(domain, material, mu_w, initial):
    """``(fill_guess, close)`` of the first cycle: the radial solution of the guess cone,
    or the solution ``initial`` on another mesh; ``close``: exact Newton from it first."""
    from ..radial import solve_radial

    if initial is not None:
        # the same discrete problem on a coarser mesh: its solution is within the
        # discretisation error of this one, the basin of exact Newton
        return transferred_guess(initial), True
    radial = solve_radial(material, domain.mean_half_angle, mu_w)
    # a cone's guess is its radial solution: exact Newton converges from it directly
    return (lambda u: radial_guess(u, radial, material)), domain.cone_half_angle is not None


def _report_end(step, sharp_corners, stop_reason, judge):
    """Notes and warnings on the final cycle's accuracy and near-rigid regions."""
    accuracy, checks = step.accuracy, step.checks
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


def _cycle_mesh(outline, given, size_map, mesh_options, totals, t_cycle):
    """The mesh of a cycle: the one ``given``, else made with ``size_map`` (None: uniform)."""
    from ..geometry.mesh import build_mesh

    sector, mesh_size = mesh_options["sector"], mesh_options["mesh_size"]
    progress.report(f"fe: meshing (P{mesh_options['order']}, h = {mesh_size:g}"
                    + (", adapted" if size_map is not None else "")
                    + (", symmetry sector {:g}..{:g} deg".format(*np.degrees(sector))
                       if sector is not None else "") + ")")
    mesh_data = (build_mesh(outline, size_map=size_map, **mesh_options) if given is None
                 else given)
    mesh_seconds = time.perf_counter() - t_cycle
    totals["mesh_seconds"] += mesh_seconds
    progress.report(f"fe: {mesh_data.info.get('cells', '?')} cells in {mesh_seconds:.2f} s; "
                    "compiling forms (first time per degree and law: tens of seconds)")
    return mesh_data


def _info(step, run, comm, reduction, degree, mesh_size, q, theta_g, snes_type, linear_solver,
          t_start):
    """``solution.info`` of a run whose last cycle is ``step`` (``accuracy`` added apart)."""
    return {
        "method": "fe",
        "degree": degree,
        "mesh_size": mesh_size,
        "quadrature_degree": q,
        "dofs": step.record["dofs"],
        "cells": step.record["cells"],
        "ranks": comm.size,
        "newton_iterations": run.iterations,
        "residual_history": run.history,
        "continuation": run.path,
        "guess_half_angle_deg": math.degrees(theta_g),
        "velocity_scale": step.velocity_scale,
        "flow_rate": step.flow_rate,
        "symmetry": None if reduction is None else {"sector": list(reduction.sector),
                                                     "order": reduction.order},
        **run.totals,
        "total_seconds": time.perf_counter() - t_start,
        "checks": step.checks,
        "snes_type": snes_type,
        "linear_solver": linear_solver,
        "cycles": run.cycles,
    }


def solve_fe(domain, material, mu_w, gravity=(0.0, 0.0, -1.0), degree=DEFAULT_DEGREE,
             mesh_size=DEFAULT_MESH_SIZE, corner_size=None, wall_size=None, curvature_points=24,
             quadrature_degree=0, snes_type="newtonls", linear_solver="mumps", petsc_options="",
             rtol=1e-10, atol=1e-12, max_iterations=30, continuation=True, symmetry="none",
             target_error=None, wall_target_error=None, max_dofs=DEFAULT_MAX_DOFS, estimate=True,
             wall_points=512, probes=None, mesh_data=None, enriched=None, initial=None,
             guess_scale=1.0, comm=None, jit_options=None):
    """Solve the similarity equations by finite elements on the cross-section.

    Args:
        domain: a shape (:mod:`fem_hopper.geometry.shapes`) or a planar outline
            (:class:`~fem_hopper.geometry.outline.PlanarOutline`).
        material: a :mod:`fem_hopper.materials` material.
        mu_w: wall friction coefficient.
        gravity: unit vector ``rho g`` in the hopper frame (``scene.gravity()``).
        degree: Lagrange degree of the fields (1 to 4) and of the geometry (at most 3).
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
        probes: points ``(X, Y)`` of the plane where P and v are reported: each gets its
            own error estimate (``accuracy["probes"]``), held to ``target_error`` as
            well, with the cells around a probe that misses it refined
            (:func:`.adapt.probe_sizes`).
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

    comm = MPI.COMM_WORLD if comm is None else comm
    degree, mesh_size, mu_w = int(degree), float(mesh_size), float(mu_w)
    gravity = _check_inputs(degree, mesh_size, mu_w, gravity, target_error, estimate, mesh_data)
    q = int(quadrature_degree) or 2 * degree + 2
    t_start = time.perf_counter()
    outline = domain.planar_outline()
    if np.linalg.norm(np.asarray(outline.axis, dtype=float)) > 1e-12 * outline.size:
        raise InputError("hopper: the outline's axis point must be the origin (0, 0)")
    reduction = choose_reduction(outline, gravity, symmetry)
    sharp_corners = len(outline.corners())
    adaptive, judge, wall_target_error = _targets(target_error, wall_target_error, sharp_corners)
    _check_first_mesh(outline, reduction, mesh_size, degree, max_dofs, mesh_data, enriched, comm)
    axis_size = axis_size_of(reduction, mesh_size)
    mesh_options = dict(mesh_size=mesh_size, order=geometry_order(degree), corner_size=corner_size,
                        wall_size=wall_size, comm=comm, axis_size=axis_size,
                        curvature_points=curvature_points or None,
                        sector=None if reduction is None else reduction.sector)
    settings = dict(linear_solver=linear_solver, rtol=rtol, atol=atol,
                    max_iterations=max_iterations, petsc_options=petsc_options)
    fill_guess, close = _first_guess(domain, material, mu_w, initial)
    run = Cycles(material=material, mu_w=mu_w, gravity=gravity, outline=outline,
                 reduction=reduction, degree=degree, quadrature=q, settings=settings,
                 snes_type=snes_type, continuation=continuation, guess_scale=guess_scale,
                 jit_options=jit_options, estimate=estimate, enriched=enriched,
                 wall_points=wall_points, adaptive=adaptive, judge=judge,
                 wall_target_error=wall_target_error, mesh_size=mesh_size, max_dofs=max_dofs,
                 axis_size=axis_size, probes=probes, comm=comm)

    def mesher(size_map, t_start):
        return _cycle_mesh(outline, None, size_map, mesh_options, run.totals, t_start)

    t_cycle = time.perf_counter()
    next_mesh = _cycle_mesh(outline, mesh_data, None, mesh_options, run.totals, t_cycle)
    while True:
        step = run.solve(next_mesh, fill_guess, close, t_cycle)
        stop, stop_reason, next_mesh = run.conclude(step, mesher)
        if stop:
            break
        t_cycle = run.meshing_started
        # from the previous cycle's solution, Gauss-Newton first: exact Newton stalls on
        # the refined corners at a residual of ~1e-7 (measured on the p = 20 square)
        fill_guess, close = transferred_guess(step.solution), False

    _report_end(step, sharp_corners, stop_reason, judge)
    step.solution.info.update(_info(step, run, comm, reduction, degree, mesh_size, q,
                                    domain.mean_half_angle, snes_type, linear_solver, t_start))
    if step.accuracy is not None:
        step.solution.info["accuracy"] = step.accuracy
        step.solution.error_indicator = step.indicator
    return step.solution


def solve_scene(scene, mesh_data=None, enriched=None, initial=None):
    """Solve a validated scene with the ``[fe]`` options (``mesh_data``, ``enriched``,
    ``initial``: see :func:`solve_fe`)."""
    opts = scene.data["fe"]
    domain = scene.section()
    with explained_scene(scene):
        return _solve_scene_fe(scene, domain, opts, mesh_data=mesh_data, enriched=enriched,
                               initial=initial)


def _solve_scene_fe(scene, domain, opts, **given):
    degree = chosen_degree(opts["degree"], opts["target_error"], domain.planar_outline())
    return solve_fe(
        domain, scene.material(), scene.mu_w, gravity=scene.gravity(),
        degree=degree, mesh_size=opts["mesh_size"], corner_size=opts["corner_size"],
        wall_size=opts["wall_size"], curvature_points=opts["curvature_points"],
        quadrature_degree=opts["quadrature_degree"], snes_type=opts["snes_type"],
        linear_solver=opts["linear_solver"], petsc_options=opts["petsc_options"],
        rtol=opts["rtol"], atol=opts["atol"], max_iterations=opts["max_iterations"],
        continuation=opts["continuation"], symmetry=opts["symmetry"],
        target_error=opts["target_error"] or None, wall_target_error=opts["wall_target_error"],
        max_dofs=opts["max_dofs"], probes=scene.probes(), **given)
