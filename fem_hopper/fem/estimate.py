"""A posteriori error estimate of a finite-element solution: the hierarchical P(k+1) solution.

Estimator.  On the same mesh (same curved geometry), the P_k solution ``u_k`` is
interpolated (exactly: P_k is a subspace of P_(k+1) on the same cells) into the blocked
P_(k+1) space, and the discrete problem of :func:`fem_hopper.fem.problem.build_problem`
is solved there by Newton corrections from it (:func:`enriched_solution`).

Why a few Newton corrections are enough.  ``u_k`` differs from the P_(k+1) solution
``u_(k+1)`` by ``d = O(h^k)``, the very difference being estimated.  Newton converges
quadratically, so after one exact-Hessian correction from ``u_k`` the remaining error
is ``O(C d^2) = O(h^(2k))``, far below ``d``: the estimate changes by a relative
``O(C d)``, not by its own size.  Whether that holds on a given mesh is measured, not
assumed (``C`` is large at the corners of the p = 20 square, where the slip is small):
after each exact step, chord corrections (the same factorised matrix, the residual at the
new point: one residual assembly and one back-substitution each) continue while they
contract by ``CONTRACTION``; their measured rate bounds the error left (a geometric
series), and the solve ends when that bound is below ``CHORD_FRACTION`` (1 %) of the total
correction, else another exact step is taken (at most ``NEWTON_STEPS``; none after a step
whose chord is larger than the step itself: Newton diverging from this start).  Only if
that fails does the fallback run: a short direct SNES attempt, then the globalised
solve (Gauss-Newton descent, then exact Newton): on the sharp corners of a p = 50 square
exact Newton with a line search creeps (a few per cent per step) where the descent
converges in a few steps (the progress lines of ``fem-hopper run`` show the steps).  The record says which
was used (``accuracy["estimate_solve"]``).  An adaptive cycle whose estimate only marks
cells for refinement stops at the looser :data:`MARKING_FRACTION`; the driver finishes
the solve to ``CHORD_FRACTION`` (from where it stopped) before it reports an estimate or
stops on one, and whenever the looser one misses the targets by less than
:data:`MARKING_MARGIN` (``fraction`` in the record says which bound the reported
estimate met: always ``CHORD_FRACTION``).  Before, SNES solved the P_(k+1) problem to a
relative residual of 1e-7 with a line search (a residual norm that says little about the
estimated quantities).  On the p = 20 MN square a single correction was not enough (the
corners' slow contraction), hence the chord check rather than a fixed single step;
``tests/test_fe_accuracy.py::test_estimate_companion_by_newton_corrections_is_the_full_solve``
checks that the accepted corrections (cone) and the fallback (coarse square) give
estimates within ``CHORD_FRACTION`` of the fully converged companion's.  A P(k+1)
problem whose corrections do not converge (the coarse P2 square at ``mu_w = 0.45``, near
the friction limit) makes an adaptive run refine the whole mesh (:mod:`.cycle`); where
they diverge hopelessly (a chord :data:`HOPELESS_CONTRACTION` times its step) and the
whole mesh can be refined, the fallback is skipped, and the same again on the halved
mesh refuses the run (that square: refused in 34 s instead of 244 s, the same message).
The estimates are

* ``e_P = |P_k - P_(k+1)|_L2 / |P_(k+1)|_L2`` and ``e_v`` likewise for the velocity
  (both fields normalised by their own ``v3(0, 0) = -1``, as results are reported);
* ``e_w = |max s_N,k - max s_N,(k+1)| / max s_N,(k+1)``, the peak wall normal stress of
  each solution located between wall samples (:func:`fem_hopper.post.peak_wall_normal_stress`:
  compared on even samples alone, two solutions can agree there while their narrow
  corner peaks do not: ``docs/equations.md`` section 8.2);
* per cell ``eta_K^2 = |P_k - P_(k+1)|^2_K / |P_(k+1)|^2 + |v_k - v_(k+1)|^2_K /
  |v_(k+1)|^2 + |s_N,k - s_N,(k+1)|^2_(dK on the wall) / |s_N,(k+1)|^2_wall``, the
  indicator that drives adaptive refinement (:mod:`.adapt`).

Why it is honest: with ``e_k`` the true error, ``|u_k - u_(k+1)|`` lies between
``e_k - e_(k+1)`` and ``e_k + e_(k+1)``, so the effectivity is within ``1 -/+ r`` of one
where ``r = e_(k+1)/e_k`` (saturation: the richer space is clearly better).  On smooth
solutions ``r`` is well below 1 (one more order per step of ``h``); it approaches 1
only where both spaces are limited by the same singularity (a re-entrant corner), which
is where the adaptive loop refines until it no longer matters.  Tests measure the
effectivity on cones against the exact radial solution (``tests/test_fe_accuracy.py``).
Geometry errors (curved walls approximated to degree ``k``) are shared by both
solutions and not seen: they are of higher order than the field errors.
"""

import time

import numpy as np
import ufl

from .. import compat, post, progress
from . import forms
from .continuation import Attempts
from .problem import build_problem
from .wall_normal import wall_unit_normal

__all__ = ["ESTIMATOR", "CHORD_FRACTION", "MARKING_FRACTION", "MARKING_MARGIN", "enriched_solution",
           "probe_errors", "accuracy_record"]

ESTIMATOR = "hierarchical P(k+1) solution on the same mesh"
#: the solve ends once the error left (bounded from the chord corrections) is below this
#: fraction of the total correction (the estimate then changes by less than that share)
CHORD_FRACTION = 0.01
#: the looser bound of an estimate that only marks cells for refinement, on the first
#: adaptive cycle and those after one that missed the targets by more than twice
#: :data:`MARKING_MARGIN` (the driver, :mod:`.cycle`): on the p = 20
#: MN square such a cycle's solve could stop one exact Newton step (a P4 Hessian assembly
#: and factorisation) earlier; a marking off by a few per cent costs at most a cycle
MARKING_FRACTION = 0.05
#: a marking-only estimate that misses the targets by less than this factor is finished
#: to CHORD_FRACTION before the adaptive loop decides on it: a pointwise quantity (the
#: peak wall stress) was once 2.4 times the fraction off, so within this margin the
#: looser estimate cannot tell a met target from a missed one
MARKING_MARGIN = 2.0
#: chord corrections continue while each is below this fraction of the one before (the
#: error left is then bounded by the geometric series); chord steps per Newton step
CONTRACTION = 0.2
CHORD_STEPS = 4
#: exact Newton corrections before the fallback to the full SNES solve
NEWTON_STEPS = 4
# The fallback SNES solve stops once its residual fell by this factor; a coarse P1 start
# far from the P2 solution needs many steps, up to the cap: with the wall residuals
# weighted by 1/h the coarse 4:1 slot (P2, h = 0.1, 78 cells) needs more than the 12 that
# were enough before (tests/test_fe_accuracy.py::test_coarse_slot_says_it_is_not_resolved)
_ENRICHED_RTOL = 1e-7
_ENRICHED_STEPS = 50
# Steps of the fallback's direct exact-Newton attempt before the globalised solve
_DIRECT_FALLBACK_STEPS = 4
#: a chord this many times larger than its exact step says Newton from ``u_k`` is
#: hopeless, not slow: the square's P3 companion at von Mises mu_w = 0.45 (P2, 334
#: cells) 7e15, the coarse L-shape's 1e24, where the globalised fallback then took
#: 40 s and 150 s and failed or met the refusal anyway (the run before this rule:
#: bench/results/hard_cases_logs/weighted11/square_vm_mu_w=0.45_before_the_rule.log);
#: the fallback converges the
#: p = 50 square's 3e2 to 4e3 and the slot's 1.5 to 3.  With ``fallback=False`` (an
#: adaptive cycle that can refine the whole mesh instead) such a solve stops there.
HOPELESS_CONTRACTION = 1e6


def enriched_solution(u_k, mesh_data, material, gravity, mu_w, settings, jit_options=None,
                      velocity_scale=1.0, fraction=CHORD_FRACTION, start=None, fallback=True):
    """Solve the same discrete problem in P_(k+1) from ``u_k`` times ``velocity_scale`` in
    ``(v, Lhat)`` (the factor back to the canonical flux when ``u_k`` was normalised).

    Newton corrections with chord checks (module docstring), the SNES solve as a fallback.

    Args:
        fraction: the chord check's bound on the error left over the total correction:
            :data:`CHORD_FRACTION` for an estimate that is reported,
            :data:`MARKING_FRACTION` for one that only marks cells (the adaptive driver
            finishes such a solve, ``start``, before it reports or stops on it).
        start: a P_(k+1) Function on the same mesh (an earlier, looser solve of this
            problem) to continue from instead of ``u_k``, whose degree it must exceed by one.
        fallback: whether corrections whose chord exceeded :data:`HOPELESS_CONTRACTION`
            times their step go on to the globalised solve (False: the solve stops,
            ``info["hopeless"]``, for a caller that has a cheaper remedy); a callable is
            asked only then (the adaptive driver's answer gathers the mesh's cells).

    Returns:
        ``(u1, info)``: the P_(k+1) Function and ``{"solve", "newton_steps",
        "chord_steps", "chord_ratio", "newton_iterations", "seconds", "converged",
        "reason", "compile_seconds", "fraction", "factor_failure"}``; ``solve`` is
        ``"newton"`` (the corrections) or ``"snes"`` (the fallback, solved to its own
        tolerance: ``fraction`` is then :data:`CHORD_FRACTION`); ``factor_failure``:
        why MUMPS could not factor the last Hessian of a failed solve (else None).
    """
    import dolfinx

    t0 = time.perf_counter()
    mesh = mesh_data.mesh
    k = compat.element_degree(u_k.function_space)
    V1 = compat.function_space(mesh, compat.lagrange_element(mesh, k + 1, shape=(forms.N_FIELDS,)))
    u1 = dolfinx.fem.Function(V1, name="fields_enriched")
    u1.interpolate(u_k if start is None else start)
    u1.x.array.reshape(-1, forms.N_FIELDS)[:, 6:10] *= velocity_scale
    u1.x.scatter_forward()
    start = u1.x.array.copy()
    problem = build_problem(u1, mesh_data, material, gravity, mu_w, 2 * (k + 1) + 2, jit_options)
    try:
        info = _newton_corrections(problem, settings, fraction)
        # the bound the solve met, not the one asked: a marking solve whose last chord
        # already met CHORD_FRACTION needs no finishing (the driver would take another
        # exact P(k+1) step for nothing: cycle 2 of the MN square, 8.3e-3 met)
        ratio = info["chord_ratio"]
        info["fraction"] = (CHORD_FRACTION if info["converged"] and ratio is not None
                            and ratio <= CHORD_FRACTION else fraction)
        info["hopeless"] = bool(not info["converged"]
                                and (info["contraction"] or 0.0) > HOPELESS_CONTRACTION)
        if not info["converged"] and not (info["hopeless"] and not (
                fallback() if callable(fallback) else fallback)):
            # the corrections did not contract: the globalised solve, never the friction
            # path (a P(k+1) problem that needs it says u_k is not trustworthy)
            attempts = Attempts(problem, problem.mu_w, u1,
                                dict(settings, rtol=max(settings["rtol"], _ENRICHED_RTOL),
                                     max_iterations=_ENRICHED_STEPS))
            # the exact Hessian's line search from here creeps (residual falling ~10 % per
            # step on the p = 50 square) where Gauss-Newton descent converges in two steps:
            # a short direct attempt, then the globalised solve
            ok, reason = attempts.run(float(mu_w), "newtonls", start, max_iterations=_DIRECT_FALLBACK_STEPS)
            if not ok:
                ok, reason = attempts.globalised(float(mu_w), "newtonls", start)
            info.update(solve="snes", fraction=CHORD_FRACTION,
                        newton_iterations=info["newton_steps"] + attempts.iterations,
                        converged=bool(ok and np.all(np.isfinite(u1.x.array))), reason=int(reason))
        info["compile_seconds"] = problem.timings["compile_seconds"]
        # a failed factorisation is the cause, not the distance from u_k (fem/mumps.py)
        info["factor_failure"] = None if info["converged"] else problem.factor_failure
    finally:
        problem.destroy()
    info["seconds"] = time.perf_counter() - t0
    return u1, info


def _field_norms(vec, n_local, comm):
    """Euclidean and maximum norms of the stress and the velocity coefficients of an
    augmented vector (the maximum catches a correction concentrated at a corner, where
    the peak wall stress is read, which the Euclidean norm dilutes)."""
    from mpi4py import MPI

    nodes = vec.getArray(readonly=True)[:n_local].reshape(-1, forms.N_FIELDS)
    groups = (nodes[:, :6], nodes[:, 6:9])
    # buffer reductions: the pickled ``allreduce`` applies MAX to whole arrays, which fails
    squares = np.array([np.sum(g ** 2) for g in groups])
    peaks = np.array([np.max(np.abs(g), initial=0.0) for g in groups])
    comm.Allreduce(MPI.IN_PLACE, squares, op=MPI.SUM)
    comm.Allreduce(MPI.IN_PLACE, peaks, op=MPI.MAX)
    return np.concatenate([np.sqrt(squares), peaks])


def _newton_corrections(problem, settings, fraction=CHORD_FRACTION):
    """Exact Newton corrections from the Function's values, each followed by chord steps.

    After an exact Newton step, chord corrections (the same factorised matrix, the new
    residual: one residual assembly and one back-substitution each) continue while they
    contract by at least :data:`CONTRACTION` per step, the measured rate ``rho`` (per
    field group, Euclidean and maximum norms).  The error left after a chord correction
    ``c`` is then at most ``c rho / (1 - rho)`` (a geometric series); once that is below
    :data:`CHORD_FRACTION` of the total correction the solve ends (``chord_ratio``).  A
    chord that contracts less is discarded and a new exact step taken (Newton not yet in
    its fast regime: measured, a slowly converging P3 from the coarse P2 square stopped
    5 % off when accepted on a small chord alone).  A looser ``fraction``
    (:func:`enriched_solution`) is enough to end the solve once an exact step's chords
    have stopped: they go on toward :data:`CHORD_FRACTION` while they contract, but no
    new exact step is taken for it.  The Function holds the result.
    """
    comm, n_local = problem.comm, problem.n_local
    problem.setup(snes_type="newtonls", hessian="exact", **settings)
    z0 = problem.initial_vector().copy()
    z, dz, total = z0.copy(), z0.duplicate(), z0.duplicate()
    info = {"solve": "newton", "newton_steps": 0, "chord_steps": 0, "chord_ratio": None,
            "contraction": None, "converged": False, "reason": 0, "residual": None}

    def relative(norms):
        z.copy(total)
        total.axpy(-1.0, z0)
        return float(np.max(norms / np.maximum(_field_norms(total, n_local, comm), 1e-300)))

    try:
        while not info["converged"] and info["newton_steps"] < NEWTON_STEPS:
            if not problem.newton_correction(z, dz):
                break
            info["residual"] = problem.f.norm()
            info["newton_steps"] += 1
            previous = _field_norms(dz, n_local, comm)
            z.axpy(1.0, dz)
            for _ in range(CHORD_STEPS):
                if not problem.newton_correction(z, dz, new_jacobian=False):
                    break
                chord = _field_norms(dz, n_local, comm)
                rho = float(np.max(chord / np.maximum(previous, 1e-300)))
                info["contraction"] = rho
                if rho > 1.0:
                    # the exact step made the next correction larger: Newton is not in its
                    # convergent regime from this start (the p = 50 square's sharp corners:
                    # 3e2 to 4e3), so further exact steps only cost; the globalised fallback
                    info["diverged"] = True
                if rho > CONTRACTION:
                    progress.report(f"fe: estimate Newton step {info['newton_steps']}: chord "
                                    f"discarded, contraction {rho:.2e} (per group "
                                    + " ".join(f"{r:.1e}" for r in chord / np.maximum(previous, 1e-300))
                                    + ")")
                    break  # discarded: a new exact step
                z.axpy(1.0, dz)
                info["chord_steps"] += 1
                info["chord_ratio"] = relative(chord * rho / (1.0 - rho))
                progress.report(f"fe: estimate Newton step {info['newton_steps']}, chord "
                                f"{info['chord_steps']}: contraction {rho:.2e}, error left / "
                                f"total correction <= {info['chord_ratio']:.2e}")
                if info["chord_ratio"] <= min(fraction, CHORD_FRACTION):
                    break
                previous = chord
            # a looser bound met: its chords went on (cheap) toward CHORD_FRACTION while
            # they contracted, but no new exact step is taken for it (MN square, cycle 2:
            # 1.3e-2 after one chord, then a whole exact P4 step to finish it)
            if info["chord_ratio"] is not None and info["chord_ratio"] <= fraction:
                info["converged"] = bool(np.all(np.isfinite(z.getArray(readonly=True))))
            if info.get("diverged"):
                break
        problem.set_state(z)
    finally:
        problem.destroy_snes()
        for vec in (z0, z, dz, total):
            vec.destroy()
    info["newton_iterations"] = info["newton_steps"]
    info["reason"] = 1 if info["converged"] else -5
    return info


def _l2_pair(a, b, dx, comm):
    """``(|a - b|^2, |b|^2)`` integrated over ``dx`` (scalars or vectors)."""
    diff = compat.assemble_scalar(compat.form(ufl.inner(a - b, a - b) * dx), comm)
    ref = compat.assemble_scalar(compat.form(ufl.inner(b, b) * dx), comm)
    return diff, ref


def _mean_stress(u):
    return (u[0] + u[3] + u[5]) / 3


def _velocity(u):
    return ufl.as_vector([u[6], u[7], u[8]])


def probe_errors(solution_k, solution_1, probes):
    """Estimated errors at the probes: ``(P, v)`` arrays, relative to ``|P|`` there and to
    the axis speed (both solutions have ``v3(0, 0) = -1``); collective."""
    probes = np.asarray(probes, dtype=float).reshape(-1, 2)
    fk, f1 = (s.evaluate(probes[:, 0], probes[:, 1]) for s in (solution_k, solution_1))
    Pk, P1 = (np.trace(f["T"], axis1=-2, axis2=-1) / 3 for f in (fk, f1))
    return np.abs(Pk - P1) / np.abs(P1), np.linalg.norm(fk["v"] - f1["v"], axis=-1)


def accuracy_record(solution_k, solution_1, mesh_data, boundary, quadrature_degree,
                    target=None, wall_target=None, wall_points=512, probes=None):
    """Estimates and the per-cell indicator from the P_k and P_(k+1) solutions.

    Both solutions are :class:`~fem_hopper.fem.solution.FESolution` objects normalised
    to ``v3(0, 0) = -1`` on the same mesh.

    Args:
        boundary: the outline (or shape) whose wall is sampled for the peak ``s_N``.
        target: the L2 accuracy asked for P and v; ``wall_target`` that of the
            peak wall stress (default ``target``); ``resolved`` when both are met,
            and ``target`` at every probe.
        probes: ``(n, 2)`` points of the plane where the result reports P and v (the
            scene's probes); their estimates go into ``record["probes"]``
            (:func:`probe_errors`) and ``probe_max``.

    Returns:
        ``(record, indicator, wall_indicator)``: the ``accuracy`` record of
        ``summary.json``, ``eta_K^2`` on the owned cells, and for cells on the wall the
        squared relative pointwise wall-stress error ``mean (s_N,k - s_N,(k+1))^2 /
        max s_N^2`` over their wall facets (0 elsewhere), which drives the refinement
        for the peak wall stress.
    """
    mesh = mesh_data.mesh
    comm = mesh.comm
    uk, u1 = solution_k.u, solution_1.u
    md = {"quadrature_degree": int(quadrature_degree)}
    dx = ufl.Measure("dx", domain=mesh, metadata=md)
    ds = ufl.Measure("ds", domain=mesh, subdomain_data=mesh_data.facet_tags, metadata=md)
    ds_wall = ds(mesh_data.wall_tag)
    dP, nP = _l2_pair(_mean_stress(uk), _mean_stress(u1), dx, comm)
    dv, nv = _l2_pair(_velocity(uk), _velocity(u1), dx, comm)
    x = ufl.SpatialCoordinate(mesh)
    # the normal of the wall conditions the solutions satisfy (exact where the wall is smooth)
    n = wall_unit_normal(mesh_data, compat.element_degree(uk.function_space) + 1)
    sN_k = forms.wall_traction(forms.stress_tensor(uk), _velocity(uk), x, n)[1]
    sN_1 = forms.wall_traction(forms.stress_tensor(u1), _velocity(u1), x, n)[1]
    dw, nw = _l2_pair(sN_k, sN_1, ds_wall, comm)

    peak_k, peak_1 = (post.peak_wall_normal_stress(s, boundary, n=wall_points)["value"]
                      for s in (solution_k, solution_1))

    DG0 = compat.function_space(mesh, compat.dg0_element(mesh))
    w = ufl.TestFunction(DG0)
    dPk, dvk = _mean_stress(uk) - _mean_stress(u1), _velocity(uk) - _velocity(u1)
    # the three parts assembled apart and normalised here: the norms baked into one form
    # made a new form, compiled anew (about 1 s), at every estimate
    wall_sq = _per_cell((sN_k - sN_1) ** 2 * w * ds_wall, DG0)
    indicator = (_per_cell(ufl.inner(dPk, dPk) * w * dx, DG0) / nP
                 + _per_cell(ufl.inner(dvk, dvk) * w * dx, DG0) / nv + wall_sq / nw)
    # pointwise wall error: mean squared s_N difference on the cell's wall facets
    wall_len = _per_cell(w * ds_wall, DG0)
    on_wall = wall_len > 0
    wall_indicator = np.zeros_like(indicator)
    wall_indicator[on_wall] = wall_sq[on_wall] / wall_len[on_wall] / peak_1**2

    record = {
        "P": float(np.sqrt(dP / nP)),
        "v": float(np.sqrt(dv / nv)),
        "wall_max": abs(peak_k - peak_1) / abs(peak_1),
        "wall_l2": float(np.sqrt(dw / nw)),
        "method": ESTIMATOR,
        "target": target,
    }
    worst = max(record["P"], record["v"])
    if probes is not None and len(probes):
        eP, ev = probe_errors(solution_k, solution_1, probes)
        record["probes"] = [{"P": float(a), "v": float(b)} for a, b in zip(eP, ev)]
        record["probe_max"] = float(max(eP.max(), ev.max()))
        worst = max(worst, record["probe_max"])
    wall_target = target if wall_target is None else wall_target
    record["resolved"] = bool(target is None or (worst <= target and record["wall_max"] <= wall_target))
    # None: the peak wall stress is reported, not targeted (JSON has no infinity)
    record["wall_target"] = wall_target if wall_target is None or np.isfinite(wall_target) else None
    return record, indicator, wall_indicator


def _per_cell(linear_form, DG0):
    """Values of a linear form on DG0 at this rank's owned cells, in cell order."""
    compiled = compat.form(linear_form)
    vec = compat.assemble_vector(compat.create_vector(compiled), compiled)
    mesh = DG0.mesh
    n_owned = compat.owned_cells(mesh)
    with vec.localForm() as local:  # owned and ghost entries, in the local dof numbering
        values = local.getArray(readonly=True).copy()
    vec.destroy()
    dofs = compat.dofmap_array(DG0)[:n_owned, 0]
    if np.any(dofs >= compat.owned_size(DG0)):  # an owned cell's value lives on its owner's entry
        raise RuntimeError("DG0 dof of an owned cell is a ghost")
    return values[dofs]
