"""Design-chart curves ``theta_w*(mu_w)`` and their files (``chart.csv``, ``chart.json``).

One curve per (section family, law, delta).  Its points are the limits ``mu_w*`` at
the requested half-angles, computed in increasing ``theta_w`` with continuation along
the curve, so that a point costs a few solves instead of a walk from ``mu_w = 0``:
for the cone each walk starts from the previous point's last solution at 0.98 of the
extrapolated limit; for 2-D sections the previous point's window states (:mod:`.window`),
shifted by the curve's secant in ``(theta_w, mu_w*)``, predict the new point's window,
and each point carries its criterion and (with ``estimate``) an error estimate from a
richer grid.  Read as a chart, a point ``(mu_w*, theta_w)``
says: a hopper of this section, half-angle and material discharges in mass flow when
its wall friction is below ``mu_w*``; equivalently, at wall friction ``mu_w*`` the
limiting half-angle is ``theta_w``.
"""

import csv
import json
import math
import os
import time

import numpy as np

from .. import progress
from ..output.results import _jsonable
from ..errors import HopperError
from .branch import FAILURES, RadialBranch, SpectralBranch
from .criterion import CRITERION
from .limit import mu_w_limit
from .memory import DEFAULT_MAX_MEMORY_GB, check_grids, section_grids
from .sections import parse_section
from .window import BRANCH_END, locate_mu_w, unresolved

__all__ = ["curve", "check_memory", "compute_chart", "write_chart", "CSV_COLUMNS"]

#: Solves of a 2-D point that follows a branch end (itself only a lower bound).
END_SOLVES = 8
#: A continuation start must keep at least this flow margin (see :func:`curve`).
MIN_START_MARGIN = 1e-4

CSV_COLUMNS = ("shape", "model", "delta_deg", "theta_w_deg", "mu_w_limit", "phi_w_deg", "method",
               "extrapolated", "solves", "error", "criterion")


def curve(section, material, thetas_deg, tol=1e-4, n_theta=14, n_phi=21, estimate=True,
          max_memory_gb=DEFAULT_MAX_MEMORY_GB):
    """The points of one curve (list of dicts, ``theta_w_deg`` ascending).

    A half-angle without any mass-flow solution (not even a frictionless wall) gives a
    point with ``mu_w_limit = None``.  ``estimate``: 2-D points carry an error estimate
    from a richer grid (:mod:`.window`).

    Raises:
        InputError: a 2-D section's grids need more than ``max_memory_gb`` (estimated
            before any solve, :mod:`.memory`).
    """
    if section.kind == "cone":
        return _radial_curve(section, material, thetas_deg, tol)
    check_memory(section, thetas_deg, n_theta, n_phi, estimate, max_memory_gb)
    return _spectral_curve(section, material, thetas_deg, n_theta, n_phi, estimate, max_memory_gb)


def check_memory(section, thetas_deg, n_theta, n_phi, estimate, max_memory_gb):
    """Refuse (InputError) a 2-D curve whose grids need more than ``max_memory_gb``.

    Returns:
        the curve's estimated peak bytes (0 for a cone, whose memory is negligible).
    """
    if section.kind == "cone":
        return 0.0
    shape = section(math.radians(float(min(thetas_deg))))
    return check_grids(shape, section_grids(section, n_theta, n_phi, estimate), max_memory_gb,
                       f"chart: {section.label}")


def _report(section, material, theta_deg, limit, seconds, doubt=None):
    err = "" if getattr(limit, "error", None) is None else f" +- {limit.error:.1e}"
    value = (f"mu_w* >= {limit.value:.5f} (branch end: a lower bound)" if limit.criterion == BRANCH_END
             else f"not located: mu_w* = {limit.value:.5f}{err}, {doubt}" if doubt
             else f"mu_w* = {limit.value:.5f}{err}")
    progress.report(f"chart: {section.label} {material.name} theta_w = {theta_deg:g} deg: {value} "
                    f"({limit.solves} solves, {seconds:.2g} s)")


def _failed(section, material, theta_deg, exc, solves):
    progress.report(f"chart: {section.label} {material.name}: no limit at theta_w = {theta_deg:g} deg ({exc})")
    return {"theta_w_deg": theta_deg, "mu_w_limit": None, "phi_w_deg": None, "extrapolated": None,
            "solves": solves, "criterion": None, "error": None, "note": " ".join(str(exc).split())[:200]}


def _point(theta_deg, limit, doubt=None):
    """A curve point; a branch end is no limit (``mu_w_limit`` None), only its lower bound;
    nor is an unresolved point (``doubt``: why), kept as ``unresolved_mu_w_limit``."""
    end = limit.criterion == BRANCH_END or doubt is not None
    point = {"theta_w_deg": theta_deg, "mu_w_limit": None if end else limit.value,
             "phi_w_deg": None if end else math.degrees(math.atan(limit.value)),
             "extrapolated": limit.stalled, "solves": limit.solves, "criterion": limit.criterion,
             "error": getattr(limit, "error", None)}
    if hasattr(limit, "fit_error"):
        point.update({"fit_error": limit.fit_error, "grid_error": limit.grid_error,
                      "coarse_mu_w_limit": None if end else limit.coarse_value})
    if doubt is not None:
        point.update({"unresolved_mu_w_limit": limit.value, "note": doubt})
    elif end:
        point["lower_bound"] = limit.value
    return point


def _spectral_curve(section, material, thetas_deg, n_theta, n_phi, estimate, max_memory_gb):
    """Continuation along the curve: each half-angle starts from the previous one's window.

    The predictors of a half-angle are the previous point's window states, their
    ``mu_w`` shifted by the secant of the curve ``mu_w*(theta_w)`` through the last two
    located points, their unknowns extrapolated by the secant in ``theta_w`` (or taken
    as they are); the branch's own start (homotopy from the cone) only when none of
    them converges into the window.
    """
    grids = section_grids(section, n_theta, n_phi, estimate)
    branch = SpectralBranch(section, material, *grids[0], max_memory_gb=max_memory_gb)
    richer = SpectralBranch(section, material, *grids[1], max_memory_gb=max_memory_gb) if estimate else None
    points, located, end = [], [], None  # located: (theta_w, limit) of the A_rr = 0 roots, in order
    for theta_deg in sorted(float(t) for t in thetas_deg):
        theta = math.radians(theta_deg)
        # After a branch end its last two states start the next walk (no homotopy).
        seeds = _seeds(located, theta) if end is None else [(s.mu_w, [s.u]) for s in end.states[-2:]]
        t0, s0 = time.perf_counter(), branch.solves
        try:
            # Past a branch end the answer is only a lower bound: a short walk will do.
            limit = locate_mu_w(branch, theta, seeds=seeds, richer=richer,
                                max_solves=40 if end is None else END_SOLVES)
            if seeds and limit.criterion == BRANCH_END and len(limit.states) < 2:
                limit = locate_mu_w(branch, theta, richer=richer)  # afresh from a frictionless wall
        except HopperError as exc:
            points.append(_failed(section, material, theta_deg, exc, branch.solves - s0))
            located, end = [], None
            continue
        end = limit if limit.criterion == BRANCH_END else None
        doubt = None if end is not None else unresolved(material, limit)
        if end is None and doubt is None:
            located.append((theta, limit))
        elif doubt:
            located = []  # no secant through a point that is not located
        points.append(_point(theta_deg, limit, doubt))
        _report(section, material, theta_deg, limit, time.perf_counter() - t0, doubt)
    grid = [branch.n_theta, branch.n_phi]
    return {"shape": section.label, "section": {"kind": section.kind, **section.params},
            "model": material.name, "delta_deg": material.delta_deg, "method": branch.method,
            "grid": grid, "richer_grid": None if richer is None else [richer.n_theta, richer.n_phi],
            "points": points}


def _seeds(located, theta):
    """Predicted window states at ``theta`` from the last located points (see :func:`_spectral_curve`)."""
    if not located:
        return []
    tp, prev = located[-1]
    if len(located) < 2:
        return [(w.mu_w, [w.u]) for w in prev.window]
    tpp, pp = located[-2]
    frac = (theta - tp) / (tp - tpp)
    shift = frac * (prev.value - pp.value)
    seeds = []
    for k, w in enumerate(prev.window):
        guesses = [w.u]
        # A fresh start between the two points may have set up a larger grid (the
        # section's minimum azimuth nodes grow with theta_w): extrapolate on one grid only.
        if k < len(pp.window) and np.shape(pp.window[k].u) == np.shape(w.u):
            guesses.insert(0, w.u + frac * (w.u - pp.window[k].u))
        seeds.append((w.mu_w + shift, guesses))
    return seeds


def _radial_curve(section, material, thetas_deg, tol):
    """The cone: each point's walk starts from the previous point's last solution."""
    branch = RadialBranch(material)
    points, previous = [], None
    for theta_deg in sorted(float(t) for t in thetas_deg):
        theta = math.radians(theta_deg)
        start, step = None, None
        t0, s0 = time.perf_counter(), branch.solves  # the seed solves count too
        if previous is not None:
            # Extrapolate the curve to guess this point's limit; start a little below
            # it from the previous point's last solution.
            guess = previous.value
            if len(points) > 1 and points[-2]["mu_w_limit"] is not None:
                slope = (previous.value - points[-2]["mu_w_limit"]) / (
                    points[-1]["theta_w_deg"] - points[-2]["theta_w_deg"])
                guess = previous.value + slope * (theta_deg - points[-1]["theta_w_deg"])
            near = min(guess, previous.value)
            seeds = [(near - 0.02 * abs(near), previous.states[-1])]
            seeds += [(c.mu_w, c) for c in previous.states[::-1] if c.mu_w <= 0.97 * previous.value][:2]
            for mu, c in seeds:
                try:
                    s = branch.solve(theta, mu, c.u)
                except (ValueError, *FAILURES):
                    continue
                if s.margin > MIN_START_MARGIN:
                    start, step = s, max(0.5 * (guess - s.mu_w), 0.5 * tol)
                    break
        try:
            try:
                limit = mu_w_limit(branch, theta, tol=tol, start=start, step=step)
            except HopperError:
                if start is None:
                    raise
                limit = mu_w_limit(branch, theta, tol=tol)  # afresh from a frictionless wall
        except HopperError as exc:
            points.append(_failed(section, material, theta_deg, exc, branch.solves - s0))
            previous = None
            continue
        previous = limit
        limit.solves = branch.solves - s0
        points.append(_point(theta_deg, limit))
        _report(section, material, theta_deg, limit, time.perf_counter() - t0)
    return {"shape": section.label, "section": {"kind": section.kind, **section.params},
            "model": material.name, "delta_deg": material.delta_deg, "method": branch.method,
            "grid": None, "points": points}


def compute_chart(shapes, models, deltas_deg, thetas_deg, tol=1e-4, n_theta=14, n_phi=21,
                  calibration="paper", estimate=True, max_memory_gb=DEFAULT_MAX_MEMORY_GB, jobs=1):
    """Every curve of a chart (shape x law x delta) as a JSON-ready dict (see :func:`curve`).

    Every section's memory estimate is checked before the first solve.  ``jobs``: worker
    processes computing whole curves side by side (:mod:`.jobs`; the chart of
    ``jobs = 1``, to rounding).  The chart records its wall ``seconds`` and the curves' summed
    ``cpu_seconds``; each curve its own.  Workers run only as many at once as their
    memory estimates fit into the memory this process may use.
    """
    from .jobs import map_curves, worker_count
    from .memory import process_memory_bytes

    sections = [parse_section(s) for s in shapes]
    need = max(check_memory(section, thetas_deg, n_theta, n_phi, estimate, max_memory_gb)
               for section in sections)
    tasks = [(shape, model, float(delta), list(thetas_deg), tol, n_theta, n_phi, calibration, estimate,
              max_memory_gb) for shape in shapes for model in models for delta in deltas_deg]
    jobs, available = worker_count(jobs, tasks), process_memory_bytes()
    if jobs > 1 and need * jobs > available:
        fit = max(1, int(available // need))
        progress.report(f"chart: {jobs} workers of about {need / 1e9:.2g} GB each do not fit into "
                        f"{available / 1e9:.3g} GB: {fit} instead")
        jobs = fit
    t0 = time.perf_counter()
    curves = map_curves(tasks, jobs)
    return {"criterion": CRITERION, "tol": tol, "calibration": calibration,
            "seconds": time.perf_counter() - t0, "cpu_seconds": math.fsum(c["cpu_seconds"] for c in curves),
            "jobs": jobs, "curves": curves}


def rows(chart):
    """The CSV rows of a chart (one per point), in :data:`CSV_COLUMNS` order."""
    out = []
    for c in chart["curves"]:
        for p in c["points"]:
            out.append({"shape": c["shape"], "model": c["model"], "delta_deg": c["delta_deg"],
                        "method": c["method"], **p})
    return out


def write_chart(chart, out_dir, figure=True):
    """Write ``chart.json``, ``chart.csv`` and (``figure``) ``chart.png``; returns the paths."""
    os.makedirs(out_dir, exist_ok=True)
    paths = [os.path.join(out_dir, "chart.json"), os.path.join(out_dir, "chart.csv")]
    with open(paths[0], "w") as fh:
        json.dump(_jsonable(chart), fh, indent=1)
    with open(paths[1], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        w.writeheader()
        for r in rows(chart):
            w.writerow({k: ("" if r[k] is None else repr(r[k]) if isinstance(r[k], float) else r[k])
                        for k in CSV_COLUMNS})
    if figure:
        from .plot import plot_chart
        paths.append(plot_chart(chart, os.path.join(out_dir, "chart.png")))
    return paths
