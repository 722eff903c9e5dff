"""Benchmark of the mass-flow limits (issue 13's targets), writing bench/results/mass_flow.md.

Run from the project root:  ``python bench/bench_mass_flow.py [--sections cone,square,trend,full]``

* ``cone``: the cone curve, 40 points (theta_w 10..55 deg), von Mises, delta = 30 deg,
  radial branch (target <= 2 s).
* ``square``: the square p = 20 curve, 15 points (theta_w 15..43 deg), von Mises,
  spectral branch on the chart's default grid (14, 21), each point located from the
  resolved window (:mod:`fem_hopper.massflow.window`) with its error estimate on the
  richer grid (17, 33), continuing along the curve (target <= 120 s).
* ``grids``: the square's window limit at theta_w = 30 deg on (12, 17) .. (22, 37)
  without the estimate: which grid resolves it to 1e-3.
* ``trend``: at theta_w = 30 deg, delta = 30 deg, both laws: the p-norm square for
  p = 2, 8, 20, 50 (p = 2 against the radial cone) and rectangles of aspect ratio 2, 4.
* ``slots``: the slot -> wedge trend: rectangles of aspect ratio 1, 2, 4, 6 at
  theta_w = 30 deg, both laws, one chart point each (beside the cone).
* ``slot_ends``: the radial limits of the cones of the slots' end half-angles
  ``atan(A tan theta_w)`` (A = 1 .. 20, theta_w = 30 deg, both laws), beside ``slots``.
* ``bracket``: the located limits of the square p = 20 and the 2:1, 4:1 rectangles
  (theta_w = 30 deg, the chart's grids, both laws): continuation from the window to
  0.99 and 1.01 of each.
* ``bracket_squares``: the bracket of the chart's located limit by
  :func:`fem_hopper.massflow.window.approach` (the test's definition: states deforming
  everywhere on the margin's trend) for the p = 2 and p = 4 squares (theta_w = 30 deg,
  the chart's grids (14, 21) + (17, 33), both laws); ``bracket_cones`` the p = 2
  pyramid at 35-45 deg; ``bracket_grids`` the von Mises p = 4 square on (14, 21),
  (24, 13), (24, 21) each alone (no richer grid).
* ``fe``: an independent check at one point: the flow margin and min L / mean L of the
  FE solution (default mesh, P3) and of the spectral ones at mu_w = 0.36 on the same
  sample points (:func:`fem_hopper.massflow.criterion.section_margin`).
* ``figure``: ``docs/fig_mass_flow.png`` (README) from the cone curves, the square
  curve measured by ``square`` and the stored ``full`` chart's 2-D curves, judged by the
  chart's present rule (``window.unresolved``).
* ``full``: the full chart (cone, square p = 20, 2:1 and 4:1 rectangles, both laws,
  delta = 30 deg, 8 half-angles) (target <= 15 min); ``--shapes rect:2`` etc. runs a
  part (``full_parts``), and the parts that cover the chart are recorded as ``full``.

Timings are wall time on a shared, loaded machine (recorded with the versions).
"""

import argparse
import itertools
import json
import math
import os
import platform
import resource
import time

import numpy as np
import scipy

from fem_hopper import progress
from fem_hopper.geometry.shapes import PNorm
from fem_hopper.massflow.branch import RadialBranch, SpectralBranch
from fem_hopper.massflow.chart import compute_chart, curve
from fem_hopper.massflow.limit import mu_w_limit
from fem_hopper.massflow.sections import parse_section
from fem_hopper.massflow.window import locate_mu_w, unresolved
from fem_hopper.materials import make_material
from fem_hopper.spectral.solver import richer_grid

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
MESHES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "meshes")
TW30 = math.radians(30.0)


_CPU = {}


def _peak_rss_mb():
    """The peak resident set so far of this process or its largest finished worker (MB;
    Linux reports ``ru_maxrss`` in kB)."""
    return max(resource.getrusage(who).ru_maxrss for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)) / 1024.0


def _timed(fn, *args, **kw):
    """``(result, wall seconds)``; the process CPU seconds of the call go to ``_CPU[fn]``."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn(*args, **kw)
    _CPU[fn.__name__] = time.process_time() - c0
    return out, time.perf_counter() - t0


def bench_cone(repeats=3):
    """The cone curve, ``repeats`` times (the same solves each time): on the shared machine
    the CPU seconds of one run vary by +-30 % with the load, so all are recorded and the
    smallest is the measurement."""
    vm = make_material("vm", delta_deg=30.0)
    thetas = list(np.linspace(10.0, 55.0, 40))
    runs = [_timed(curve, parse_section("cone"), vm, thetas) + (_CPU["curve"],) for _ in range(repeats)]
    c = runs[0][0]
    return {"points": len(thetas), "seconds": min(r[1] for r in runs), "cpu_seconds": min(r[2] for r in runs),
            "cpu_seconds_runs": [r[2] for r in runs], "load": os.getloadavg()[0],
            "solves": sum(p["solves"] for p in c["points"]), "curve": c}


def bench_square():
    vm = make_material("vm", delta_deg=30.0)
    thetas = list(np.linspace(15.0, 43.0, 15))
    c, seconds = _timed(curve, parse_section("square:20"), vm, thetas)
    return {"points": len(thetas), "seconds": seconds, "cpu_seconds": _CPU["curve"],
            "solves": sum(p["solves"] or 0 for p in c["points"]), "curve": c,
            "peak_rss_mb": _peak_rss_mb()}


def _locate(make, model, grid, theta=TW30, estimate=True):
    """Window-located limit (:mod:`fem_hopper.massflow.window`) on ``grid`` (+ its richer grid)."""
    m = make_material(model, delta_deg=30.0)
    richer = SpectralBranch(make, m, *richer_grid(*grid, grid[1] == 1)) if estimate else None
    lim, s = _timed(locate_mu_w, SpectralBranch(make, m, *grid), theta, richer=richer)
    return {"grid": list(grid), "mu_w_limit": lim.value, "coarse": lim.coarse_value, "error": lim.error,
            "fit_error": lim.fit_error, "grid_error": lim.grid_error, "criterion": lim.criterion,
            "lowest_margin": lim.below.margin, "last_mu_w": lim.below.mu_w, "solves": lim.solves,
            "seconds": s}


def bench_grids():
    """The square's window-located limit (VM, theta_w = 30 deg) against the grid."""
    grids = []
    for grid in ((12, 17), (14, 21), (17, 33), (18, 29), (22, 37)):
        grids.append(_locate(lambda t: PNorm(math.degrees(t), 20.0), "vm", grid, estimate=False))
        progress.report(f"bench: square grid {grid}: {grids[-1]['mu_w_limit']:.5f}")
        yield {"grids": grids}


def bench_trend():
    rows = []
    for model in ("vm", "mn"):
        m = make_material(model, delta_deg=30.0)
        cone = mu_w_limit(RadialBranch(m), TW30).value
        rows.append({"model": model, "shape": "cone (radial)", "mu_w_limit": cone})
        cases = [(f"square p={p:g}", lambda t, p=p: PNorm(math.degrees(t), p), (12, 1) if p == 2 else (14, 21))
                 for p in (2.0, 8.0, 20.0, 50.0)]
        cases += [(f"rect {a:g}:1", parse_section(f"rect:{a:g}"), (14, 41)) for a in (2.0, 4.0)]
        for label, make, grid in cases:
            try:
                rows.append({"model": model, "shape": label, **_locate(make, model, grid)})
            except Exception as exc:  # a failed case is a row, not the end of the study
                rows.append({"model": model, "shape": label, "grid": list(grid), "mu_w_limit": None,
                             "error": None, "note": " ".join(str(exc).split())[:160]})
            progress.report(f"bench: trend {model} {label}: {rows[-1]['mu_w_limit']}")
            yield {"rows": rows}


def bench_slots():
    """Slot -> wedge trend: rectangles of aspect ratio 1, 2, 4, 6 (superellipse p = 20 on the
    plane x3 = 1) at theta_w = 30 deg, delta = 30 deg, both laws, each one chart point
    (its default grids, error estimate from the richer grid), beside the cone."""
    rows = []
    for model in ("vm", "mn"):
        m = make_material(model, delta_deg=30.0)
        rows.append({"model": model, "shape": "cone (radial)", "mu_w_limit": mu_w_limit(RadialBranch(m), TW30).value})
        for a in (1.0, 2.0, 4.0, 6.0):
            section = parse_section(f"rect:{a:g}")
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                c = curve(section, m, [30.0])
                p = c["points"][0]
                row = {"model": model, "shape": section.label, "grid": c["grid"], "richer_grid": c["richer_grid"],
                       "mu_w_limit": p["mu_w_limit"], "lower_bound": p.get("lower_bound"),
                       "unresolved_mu_w_limit": p.get("unresolved_mu_w_limit"),
                       "error": p.get("error"), "criterion": p.get("criterion"), "solves": p["solves"],
                       "note": p.get("note", "")}
            except Exception as exc:  # a failed case is a row, not the end of the study
                row = {"model": model, "shape": section.label, "mu_w_limit": None,
                       "note": " ".join(str(exc).split())[:160]}
            row.update({"seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0,
                        "peak_rss_mb": _peak_rss_mb()})
            rows.append(row)
            progress.report(f"bench: slots {model} {section.label}: {row}")
            yield {"rows": rows}


#: Aspect ratios of ``slot_ends``: the chart's slots and on toward the wedge.
SLOT_END_ASPECTS = (1.0, 2.0, 4.0, 6.0, 8.0, 12.0, 20.0)


def bench_slot_ends():
    """The cones of the slots' end half-angle ``C(0) = atan(A tan theta_w)`` (theta_w = 30 deg):
    radial limits, both laws; as ``A`` grows they tend to the wedge's horizontal end walls."""
    rows = []
    for model in ("vm", "mn"):
        m = make_material(model, delta_deg=30.0)
        for a in SLOT_END_ASPECTS:
            end = math.atan(a * math.tan(TW30))
            try:
                value = mu_w_limit(RadialBranch(m), end).value
            except Exception as exc:  # beyond the radial solver's range: a row, not the end
                value = None
                progress.report(f"bench: slot_ends {model} {a:g}: {exc}")
            rows.append({"model": model, "aspect": a, "end_half_angle_deg": math.degrees(end),
                         "end_cone_mu_w_limit": value})
    return {"rows": rows}


#: The bracket's cases: (label, section, grid); the grids are the chart's defaults.
BRACKET_CASES = (("square p=20", "square:20", (14, 21)), ("rect 2:1", "rect:2", (14, 41)),
                 ("rect 4:1", "rect:4", (14, 41)))


def bench_bracket(own_grid=False):
    """The located limits (theta_w = 30 deg, both laws): solves at 0.99 and 1.01 mu_w*.

    Square p = 20 and the 2:1 and 4:1 rectangles on the chart's grids (a branch end,
    a lower bound only, is recorded as such and not bracketed).  From the window's
    lowest-margin state, by a continuation in small steps (the approach a user's run
    takes).  ``own_grid``: the reference is the root of the solves' own grid
    (``coarse_value``), not the richer grid's answer: the window's states lie on the
    coarse grid's branch, whose root differs by the grid error (0.543 against 0.508 for
    the Matsuoka-Nakai 2:1), so 0.99 of the answer can lie below the whole window.
    """
    from fem_hopper.massflow.branch import FAILURES
    from fem_hopper.massflow.window import BRANCH_END
    from fem_hopper.spectral.solver import richer_grid as _richer

    rows = []
    for (label, text, grid), model in itertools.product(BRACKET_CASES, ("vm", "mn")):
        m = make_material(model, delta_deg=30.0)
        make = parse_section(text)
        t0, c0 = time.perf_counter(), time.process_time()
        branch = SpectralBranch(make, m, *grid)
        richer = SpectralBranch(make, m, *_richer(*grid, False))
        lim = locate_mu_w(branch, TW30, richer=richer)
        row = {"model": model, "shape": label, "grid": list(grid), "mu_w_limit": lim.value, "error": lim.error,
               "coarse_mu_w_limit": lim.coarse_value}
        reference = lim.coarse_value if own_grid else lim.value
        if lim.criterion == BRANCH_END:
            row.update({"branch_end": True, "seconds": time.perf_counter() - t0,
                        "cpu_seconds": time.process_time() - c0})
            rows.append(row)
            progress.report(f"bench: bracket {model} {label}: branch end {lim.value:.5f}")
            yield {"rows": rows}
            continue
        for key, factor in (("below", 0.99), ("above", 1.01)):
            target = factor * reference
            # The last two accepted states below the target start the continuation.
            states = sorted((s for s in lim.states if s.mu_w < target), key=lambda s: s.mu_w)[-2:]
            step, reached = 0.25 * (target - states[-1].mu_w), None
            while step > 1e-4 and reached is None:
                a, b = states[-2], states[-1]
                mu = min(target, b.mu_w + step)
                try:
                    s = branch.solve(TW30, mu, branch.predict(a, b, (mu - b.mu_w) / (b.mu_w - a.mu_w)),
                                     max_iterations=30)
                except FAILURES:
                    step *= 0.5
                    continue
                states.append(s)
                if mu == target:
                    reached = s
            row[key] = ({"margin": reached.margin, "min_L_over_mean_L": reached.ratio} if reached else
                        {"failed": f"no converged solution beyond mu_w = {states[-1].mu_w:.5f} "
                                   f"(margin {states[-1].margin:.3g})"})
        row.update({"seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0})
        rows.append(row)
        progress.report(f"bench: bracket {model}: {row}")
        yield {"rows": rows}


def bench_bracket_squares(cases=(("square:2", 30.0), ("square:4", 30.0)), models=("vm", "mn"), grids=None):
    """0.99 and 1.01 of the chart's located limit by ``window.approach``: p = 2 and p = 4 squares.

    ``cases``: ``(shape, theta_w_deg)``; ``bracket_cones`` runs the p = 2 pyramid at wider
    half-angles (beside the radial limit).  ``grids``: instead of the chart's grids with
    the richer grid's estimate, each of these grids alone (``bracket_grids``).
    """
    from fem_hopper.massflow.memory import section_grids
    from fem_hopper.massflow.window import approach, deforms, direct_solves, unresolved

    rows = []
    for (text, theta_deg), model, given in itertools.product(cases, models, grids or [None]):
        m, section, tw = make_material(model, delta_deg=30.0), parse_section(text), math.radians(theta_deg)
        grid, rich = section_grids(section, 14, 21, True) if given is None else (given, None)
        t0, c0 = time.perf_counter(), time.process_time()
        branch = SpectralBranch(section, m, *grid)
        lim = locate_mu_w(branch, tw, richer=None if rich is None else SpectralBranch(section, m, *rich))
        row = {"model": model, "shape": section.label, "theta_w_deg": theta_deg, "grid": list(grid),
               "mu_w_limit": lim.value, "error": lim.error, "coarse_mu_w_limit": lim.coarse_value,
               "unresolved": unresolved(m, lim), "radial_mu_w_limit": mu_w_limit(RadialBranch(m), tw).value}
        for key, factor in (("below", 0.99), ("above", 1.01)):
            s, last = approach(branch, lim, factor)
            row[key] = ({"margin": s.margin, "min_L_over_mean_L": s.ratio} if s is not None else
                        {"failed": f"no state deforming everywhere beyond mu_w = {last.mu_w:.5f} "
                                   f"(= {last.mu_w / lim.value:.4f} mu_w*, margin {last.margin:.3g})"})
        # Direct solves at 1.01 mu_w* from the window's last states: the largest margin
        # found, and whether any deforms everywhere.
        found = direct_solves(branch, lim, 1.01)
        best = max((got.margin for got in found), default=None)
        direct_deforms = any(deforms(got) for got in found)
        row["direct_above_max_margin"] = best
        row["direct_above_deforms"] = direct_deforms
        row["bracketed"] = bool("margin" in row["below"] and "failed" in row["above"] and not direct_deforms)
        row.update({"seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0})
        rows.append(row)
        progress.report(f"bench: bracket {model} {text} {theta_deg:g} deg: {row}")
        yield {"rows": rows, "load": os.getloadavg()}


def bench_fe():
    """The flow margin at mu_w = 0.36 (square p = 20, VM, theta_w = 30 deg): spectral vs FE."""
    from fem_hopper.massflow.criterion import section_margin
    from fem_hopper.scene import scene_from_dict
    from fem_hopper.solve import solve

    vm, mu, shape = make_material("vm", delta_deg=30.0), 0.36, PNorm(30.0, 20.0)
    rows = []
    for grid in ((14, 21), (18, 29)):
        branch = SpectralBranch(lambda t: shape, vm, *grid)
        s, prev = branch.start(TW30, 0.0), None
        for m in np.arange(0.01, mu + 1e-9, 0.01):  # the walk the chart's window starts with
            guess = s.u if prev is None else branch.predict(prev, s, (m - s.mu_w) / (s.mu_w - prev.mu_w))
            prev, s = s, branch.solve(TW30, m, guess, max_iterations=20)
        margin, ratio = section_margin(s.solution, shape)
        rows.append({"method": f"spectral {grid}", "margin": margin, "min_L_over_mean_L": ratio,
                     "margin_at_nodes": s.margin})
        yield {"mu_w": mu, "rows": rows}
    scene = scene_from_dict({"hopper": {"shape": "pnorm", "p": 20, "theta_w_deg": 30.0},
                             "material": {"model": "vm", "delta_deg": 30.0, "mu_w": mu},
                             "solver": {"method": "fe"}})
    sol, seconds = _timed(solve, scene)
    margin, ratio = section_margin(sol, shape)
    rows.append({"method": "fe (default mesh, P3)", "margin": margin, "min_L_over_mean_L": ratio,
                 "seconds": seconds})
    yield {"mu_w": mu, "rows": rows}


def bench_fe_limit():
    """The FE branch's located limit (``massflow.fe_branch``, the window of ``massflow.window``
    with the next degree as its error estimate) against the spectral one: the p = 20 square
    (VM, theta_w = delta = 30 deg) at P2 and P3 on the default first mesh, and the L-shape
    (MN, not star-shaped: no spectral branch), the limit an ``output.mass_flow`` summary of
    it reports."""
    from fem_hopper.massflow.fe_branch import FEBranch
    from fem_hopper.scene import scene_from_dict

    cases = [("square p=20 vm", {"shape": "pnorm", "p": 20, "theta_w_deg": 30.0}, "vm", 2),
             ("square p=20 vm", {"shape": "pnorm", "p": 20, "theta_w_deg": 30.0}, "vm", 3),
             ("l_shape.dxf mn", {"shape": "outline", "file": os.path.join(MESHES, "l_shape.dxf"),
                                 "units": "mm", "height": 500.0}, "mn", 2)]
    rows = []
    for label, hopper, model, degree in cases:
        scene = scene_from_dict({"hopper": hopper, "material": {"model": model, "delta_deg": 30.0, "mu_w": 0.3},
                                 "solver": {"method": "fe"}, "fe": {"degree": degree}})
        t0, c0 = time.perf_counter(), time.process_time()
        branch = FEBranch(scene, scene.material(), degree)
        richer = branch.richer()
        limit = locate_mu_w(branch, float(scene.section().mean_half_angle), richer=richer)
        rows.append({"case": label, "degree": degree, "mu_w_limit": limit.value, "error": limit.error,
                     "coarse_value": limit.coarse_value, "criterion": limit.criterion,
                     "unresolved": unresolved(scene.material(), limit) if limit.error is not None else None,
                     "solves": branch.solves, "richer_solves": richer.solves,
                     "seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0,
                     "states": [(s.mu_w, s.margin, s.ratio) for s in limit.states]})
        yield {"rows": rows, "load": os.getloadavg()}


def bench_figure():
    """``docs/fig_mass_flow.png``: the cone curves of both laws, the square curve and the full
    chart's other 2-D curves (when ``full`` was run)."""
    from fem_hopper.massflow.plot import plot_chart

    res = json.load(open(os.path.join(OUT, "mass_flow.json")))
    thetas = list(np.linspace(10.0, 55.0, 19))
    curves = [curve(parse_section("cone"), make_material(m, delta_deg=30.0), thetas) for m in ("vm", "mn")]
    curves += [res["square"]["curve"]] if "square" in res else []
    # The full chart's 2-D curves (rectangles, Matsuoka-Nakai), when measured.
    curves += [_judged(c) for c in res.get("full", {}).get("chart", {}).get("curves", [])
               if c["method"] != "radial" and not ("square" in res and c["shape"] == "square p=20"
                                                   and c["model"] == "vm")]
    path = os.path.join(os.path.dirname(OUT), "..", "docs", "fig_mass_flow.png")
    plot_chart({"curves": curves}, os.path.normpath(path))
    return {"path": "docs/fig_mass_flow.png", "curves": [(c["shape"], c["model"]) for c in curves]}


def _judged(stored):
    """A stored 2-D curve with the chart's present rule (``window.unresolved``) applied to
    its points: a full chart measured before the rule existed drew limits above the law's
    wall-friction bound or with errors above 5 % of the value (the MN 4:1 rectangle's
    0.944 +- 0.65 at 35 deg); they are kept as ``unresolved_mu_w_limit``, not drawn.  The
    rule reads only the value, its estimated error and the law's bound, all stored."""
    from types import SimpleNamespace

    material = make_material(stored["model"], delta_deg=stored.get("delta_deg", 30.0))
    points = []
    for point in stored["points"]:
        point = dict(point)
        value = point.get("mu_w_limit")
        doubt = None if value is None else unresolved(material, SimpleNamespace(value=value, error=point.get("error")))
        if doubt:
            point.update(mu_w_limit=None, phi_w_deg=None, unresolved_mu_w_limit=value, note=doubt)
        points.append(point)
    return dict(stored, points=points)


FULL_SHAPES = ("cone", "square:20", "rect:2", "rect:4")
FULL_THETAS = (10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0)


def bench_full(shapes=FULL_SHAPES, jobs=2):
    """The full chart in one ``compute_chart`` call with ``jobs`` worker processes (the
    chart command's own parallelism: whole curves side by side); with ``--shapes`` a part
    of it (``full_parts``, one entry per run).  Wall seconds of the chart; CPU seconds
    summed over the curves (each measured in its worker)."""
    load0 = os.getloadavg()
    chart = compute_chart(list(shapes), ["vm", "mn"], [30.0], list(FULL_THETAS), jobs=jobs)
    curves_cpu = [{"shape": c["shape"], "model": c["model"], "cpu_seconds": c["cpu_seconds"],
                   "seconds": c["seconds"]} for c in chart["curves"]]
    return {"shapes": list(shapes), "jobs": chart["jobs"], "seconds": chart["seconds"],
            "cpu_seconds": chart["cpu_seconds"], "curves_cpu": curves_cpu, "chart": chart,
            "peak_rss_mb": _peak_rss_mb(), "load": [load0, os.getloadavg()]}


def combine_full_parts(parts):
    """The full chart's record from parts that together cover :data:`FULL_SHAPES` (else None)."""
    by_shape = {}
    for part in parts.values():
        for shape in part["shapes"]:
            by_shape[shape] = part
    if not set(FULL_SHAPES) <= set(by_shape):
        return None
    used = list({id(p): p for p in by_shape.values()}.values())
    curves = [c for p in used for c in p["chart"]["curves"]]
    order = {s: k for k, s in enumerate(parse_section(x).label for x in FULL_SHAPES)}
    curves.sort(key=lambda c: (order[c["shape"]], c["model"] != "vm"))
    return {"parts": [p["shapes"] for p in used], "seconds": max(p["seconds"] for p in used),
            "cpu_seconds": sum(p["cpu_seconds"] for p in used),
            "curves_cpu": [c for p in used for c in p["curves_cpu"]],
            "peak_rss_mb": max(p["peak_rss_mb"] for p in used), "chart": {"curves": curves}}


def _fmt(x, f="{:.5f}"):
    return "-" if x is None else f.format(x)


def _table_head(caption, columns):
    """The lines that open a markdown table: a blank line, the caption, the header rows."""
    return ["", caption, "", "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]


def write_markdown(res, path):
    meta = res["meta"]
    lines = ["# Mass-flow limits: benchmark (`bench/bench_mass_flow.py`)", "",
             f"Machine: {meta['machine']}, {meta['cpus']} CPUs (shared with other jobs: wall times "
             f"are upper bounds); Python {meta['python']}, numpy {meta['numpy']}, scipy {meta['scipy']}.",
             "", *[f"Note: {n}" for n in res.get("notes", [])],
             "", "| case | target | measured |", "|---|---|---|"]
    if "cone" in res:
        c = res["cone"]
        runs = (f"; runs {', '.join(f'{x:.2f}' for x in c['cpu_seconds_runs'])} s CPU at load {c['load']:.0f}"
                if "cpu_seconds_runs" in c else "")
        lines.append(f"| cone curve, {c['points']} points, VM, delta 30 | <= 2 s | {c['seconds']:.2f} s wall, "
                     f"{c['cpu_seconds']:.2f} s CPU ({c['solves']} solves{runs}) |")
    if "square" in res:
        c = res["square"]
        lines.append(f"| square p = 20 curve, {c['points']} points, VM, spectral {tuple(c['curve']['grid'])} "
                     f"+ estimate on {tuple(c['curve']['richer_grid'])} | <= 120 s | "
                     f"{c['seconds']:.0f} s wall, {c['cpu_seconds']:.0f} s CPU ({c['solves']} solves)"
                     + (f", peak RSS {c['peak_rss_mb']:.0f} MB" if "peak_rss_mb" in c else "") + " |")
    if "full" in res:
        f = res["full"]
        how = (f" (parts {', '.join('+'.join(p) for p in f['parts'])} run side by side: wall of the longest, "
               "CPU summed)" if "parts" in f else f" ({f['jobs']} worker processes, `chart --jobs {f['jobs']}`; "
               "CPU summed over the curves)" if "jobs" in f else "")
        lines.append(f"| full chart (cone, square p=20, 2:1, 4:1; both laws; delta 30; 8 points) | <= 15 min | "
                     f"{f['seconds'] / 60:.1f} min wall, {f['cpu_seconds'] / 60:.1f} min CPU"
                     + (f", peak RSS {f['peak_rss_mb']:.0f} MB" if "peak_rss_mb" in f else "") + how + " |")
    if "grids" in res:
        lines += ["", "Square p = 20, VM, delta = theta_w = 30 deg: the window-located limit against the "
                  "spectral grid (no richer-grid estimate; fit = spread of the window's quadratics)", "",
                  "| grid | mu_w* | fit error | lowest margin (at mu_w) | solves | s |", "|---|---|---|---|---|---|"]
        for g in res["grids"]["grids"]:
            lines.append(f"| {tuple(g['grid'])} | {g['mu_w_limit']:.5f} | {_fmt(g['fit_error'], '{:.1e}')} | "
                         f"{g['lowest_margin']:.3f} ({g['last_mu_w']:.4f}) | {g['solves']} | {g['seconds']:.0f} |")
    if "square" in res:
        c = res["square"]["curve"]
        lines += ["", f"Square p = 20 curve (VM, delta 30), grid {tuple(c['grid'])}, error estimate from "
                  f"{tuple(c['richer_grid'])}: theta_w -> mu_w*", "",
                  "| theta_w [deg] | mu_w* | phi_w* [deg] | error (fit + grid) | criterion | solves |",
                  "|---|---|---|---|---|---|"]
        for p in c["points"]:
            crit = (p.get("criterion") or "-").split(":")[0]
            val = _fmt(p["mu_w_limit"]) if p["mu_w_limit"] is not None else (
                f">= {p['lower_bound']:.4f}" if p.get("lower_bound") is not None else "-")
            lines.append(f"| {p['theta_w_deg']:.1f} | {val} | {_fmt(p['phi_w_deg'], '{:.2f}')} | "
                         f"{_fmt(p.get('error'), '{:.1e}')} | {crit} | {p['solves']} |")
    if "trend" in res:
        lines += ["", "Trend at theta_w = 30 deg, delta = 30 deg (spectral grid and its richer grid's estimate)", "",
                  "| law | section | grid | mu_w* | error | criterion / note |", "|---|---|---|---|---|---|"]
        for r in res["trend"]["rows"]:
            note = (r.get("criterion") or "").split(":")[0] or r.get("note", "")
            lines.append(f"| {r['model']} | {r['shape']} | {tuple(r['grid']) if 'grid' in r else '-'} | "
                         f"{_fmt(r['mu_w_limit'])} | {_fmt(r.get('error'), '{:.1e}')} | {note} |")
    if "slots" in res:
        lines += _table_head("Slot -> wedge trend at theta_w = 30 deg, delta = 30 deg: rectangles of aspect ratio A "
                             "(superellipse p = 20 on the plane x3 = 1), one chart point each (`>=`: branch end, "
                             "a lower bound)",
                             ("law", "section", "grids", "mu_w*", "error", "criterion", "solves", "CPU s"))
        from fem_hopper.massflow.window import MAX_RELATIVE_ERROR

        for r in res["slots"]["rows"]:
            val = (_fmt(r["mu_w_limit"]) if r["mu_w_limit"] is not None else
                   f">= {r['lower_bound']:.4f}" if r.get("lower_bound") is not None else
                   f"({r['unresolved_mu_w_limit']:.5f}: unresolved)" if r.get("unresolved_mu_w_limit") is not None
                   else "-")
            if r["mu_w_limit"] is not None and (r.get("error") or 0) > MAX_RELATIVE_ERROR * r["mu_w_limit"]:
                val += " (unresolved: error above 5 %, not drawn by the chart)"
            grids = f"{tuple(r['grid'])} + {tuple(r['richer_grid'])}" if r.get("grid") else "-"
            crit = (r.get("criterion") or "").split(":")[0] or r.get("note", "")
            cpu = _fmt(r.get("cpu_seconds"), "{:.0f}")
            lines.append(f"| {r['model']} | {r['shape']} | {grids} | {val} | {_fmt(r.get('error'), '{:.1e}')} | "
                         f"{crit} | {r.get('solves', '-')} | {cpu} |")
    if "slot_ends" in res:
        lines += ["", "The slots' end cones (theta_w = 30 deg, delta = 30 deg): radial limit of the cone of "
                  "half-angle C(0) = atan(A tan theta_w), the slot's end walls' angle", "",
                  "| A | end half-angle [deg] | VM end cone mu_w* | MN end cone mu_w* |", "|---|---|---|---|"]
        by = {(r["model"], r["aspect"]): r for r in res["slot_ends"]["rows"]}
        for a in sorted({r["aspect"] for r in res["slot_ends"]["rows"]}):
            vm, mn = by[("vm", a)], by[("mn", a)]
            lines.append(f"| {a:g} | {vm['end_half_angle_deg']:.2f} | {_fmt(vm['end_cone_mu_w_limit'])} | "
                         f"{_fmt(mn['end_cone_mu_w_limit'])} |")
    for key in ("bracket_squares", "bracket_cones", "bracket_grids"):
        if key not in res:
            continue
        where = ("each grid alone, no richer grid: grid in the section column" if key == "bracket_grids"
                 else "grids (14, 21) + (17, 33)")
        lines += ["", f"`{key}`: bracketing of the chart's located limit ({where}) by "
                  "`window.approach`: states deforming everywhere on the margin's trend, toward 0.99 and 1.01 "
                  "mu_w*; direct solves at 1.01 mu_w* from the window's last states (largest margin; the "
                  "discrete branch with A_rr = 0 at the wall has margins ~1e-8; deforming everywhere: margin >= "
                  "1e-3 and min L / mean L >= 1e-6)", "",
                  "| law | section | theta_w | mu_w* (error) | radial cone | at 0.99 | at 1.01 | direct at 1.01 | "
                  "bracketed | CPU s |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r in res[key]["rows"]:
            def cell(x):
                return (f"margin {x['margin']:.3g}, min L / mean L {x['min_L_over_mean_L']:.3g}"
                        if "margin" in x else x["failed"])
            note = f" ({r['unresolved']})" if r.get("unresolved") else ""
            label = f"{r['shape']} {tuple(r['grid'])}" if key == "bracket_grids" else r["shape"]
            lines.append(f"| {r['model']} | {label} | {r.get('theta_w_deg', 30.0):g} | "
                         f"{r['mu_w_limit']:.5f} ({_fmt(r['error'], '{:.1e}')}){note} | "
                         f"{_fmt(r.get('radial_mu_w_limit'))} | "
                         f"{cell(r['below'])} | {cell(r['above'])} | {_fmt(r['direct_above_max_margin'], '{:.2g}')}"
                         f"{' (deforms)' if r.get('direct_above_deforms') else ''} | "
                         f"{'yes' if r['bracketed'] else 'no'} | {_fmt(r.get('cpu_seconds'), '{:.0f}')} |")
        lines.append(f"\nLoad during the run: {res[key].get('load')}")
    for key, title in (("bracket", "0.99 and 1.01 mu_w* (the answer, richer grid)"),
                       ("bracket_own_grid", "0.99 and 1.01 of the located grid's own root (coarse mu_w*, shown)")):
        if key not in res:
            continue
        lines += ["", f"Bracketing at theta_w = 30 deg on the chart's grids: continuation from the window to {title}",
                  "", "| law | section | mu_w* (error) | at 0.99 | at 1.01 | CPU s |",
                  "|---|---|---|---|---|---|"]
        for r in res[key]["rows"]:
            if key == "bracket_own_grid" and "coarse_mu_w_limit" in r and not r.get("branch_end"):
                r = dict(r, mu_w_limit=r["coarse_mu_w_limit"])
            def cell(x):
                return (f"margin {x['margin']:.3g}, min L / mean L {x['min_L_over_mean_L']:.3g}"
                        if "margin" in x else x["failed"])
            if r.get("branch_end"):
                lines.append(f"| {r['model']} | {r.get('shape', 'square p=20')} | >= {r['mu_w_limit']:.5f} "
                             f"(branch end) | - | - | {_fmt(r.get('cpu_seconds'), '{:.0f}')} |")
                continue
            lines.append(f"| {r['model']} | {r.get('shape', 'square p=20')} | {r['mu_w_limit']:.5f} "
                         f"({_fmt(r['error'], '{:.1e}')}) | {cell(r['below'])} | {cell(r['above'])} | "
                         f"{_fmt(r.get('cpu_seconds'), '{:.0f}')} |")
    if "fe" in res:
        lines += ["", f"Independent check (square p = 20, VM, theta_w = 30 deg, mu_w = {res['fe']['mu_w']}): the "
                  "flow margin and min L / mean L on the same 6400 sample points of the section", "",
                  "| method | margin | min L / mean L |", "|---|---|---|"]
        for r in res["fe"]["rows"]:
            lines.append(f"| {r['method']} | {r['margin']:.4f} | {r['min_L_over_mean_L']:.3g} |")
    if "full" in res:
        lines += ["", "Full chart (delta 30): mu_w* per half-angle (`>=`: branch end, a lower bound)", ""]
        curves = res["full"]["chart"]["curves"]
        thetas = [p["theta_w_deg"] for p in curves[0]["points"]]
        lines += ["| curve | " + " | ".join(f"{t:g}" for t in thetas) + " |",
                  "|---|" + "---|" * len(thetas)]
        for c in curves:
            cells = [(_fmt(p["mu_w_limit"], "{:.4f}") if p["mu_w_limit"] is not None else
                      f">= {p['lower_bound']:.3f}" if p.get("lower_bound") is not None else "-") for p in c["points"]]
            lines.append(f"| {c['shape']} {c['model']} | " + " | ".join(cells) + " |")
        if "curves_cpu" in res["full"]:
            lines += ["", "CPU seconds per curve: " + ", ".join(
                f"{c['shape']} {c['model']} {c['cpu_seconds']:.0f}" for c in res["full"]["curves_cpu"])]
    if "full" not in res and "full_incomplete" in res:
        f = res["full_incomplete"]
        lines += ["", f"Full chart, not completed ({f['when']}): the parts' points so far, from their progress "
                  "lines (`>=`: branch end, a lower bound; `none`: no solution found at that half-angle)", ""]
        thetas = list(FULL_THETAS)
        lines += ["| curve | " + " | ".join(f"{t:g}" for t in thetas) + " |", "|---|" + "---|" * len(thetas)]
        for name, cells in f["curves"].items():
            lines.append(f"| {name} | " + " | ".join(cells.get(f"{t:g}", "") for t in thetas) + " |")
        lines += ["", "CPU seconds per completed curve: " + ", ".join(f"{k} {v:.0f}" for k, v in f["cpu_seconds"].items())]
    if "fe_limit" in res:
        lines += _table_head("`fe_limit`: the FE branch's located limit (window fit; error from the next degree on "
                             "the same mesh, the default first mesh h = 0.06) against the spectral square's "
                             "0.3990 +- 4e-4 ((14, 21) + (17, 33)); the L-shape has no spectral branch",
                             ("case", "P", "mu_w*", "error", "P(k) root", "criterion", "solves (k / k+1)",
                              "s (wall / CPU)"))
        for r in res["fe_limit"]["rows"]:
            value = (f">= {r['mu_w_limit']:.4f}" if r["criterion"].startswith("branch end") else f"{r['mu_w_limit']:.5f}")
            note = f" ({r['unresolved']})" if r.get("unresolved") else ""
            lines.append(f"| {r['case']} | {r['degree']} | {value}{note} | {_fmt(r['error'], '{:.1e}')} | "
                         f"{r['coarse_value']:.5f} | {r['criterion'][:40]} | {r['solves']} / {r['richer_solves']} | "
                         f"{r['seconds']:.0f} / {r['cpu_seconds']:.0f} |")
    if "cone" in res:
        lines += ["", "Cone curve (VM, delta 30), every 4th point", "", "| theta_w [deg] | mu_w* |", "|---|---|"]
        for p in res["cone"]["curve"]["points"][::4]:
            lines.append(f"| {p['theta_w_deg']:.2f} | {_fmt(p['mu_w_limit'])} |")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sections", default="cone,square,trend",
                    help="comma-separated: cone,square,grids,trend,slots,slot_ends,bracket,bracket_squares,bracket_cones,bracket_grids,fe,fe_limit,figure,full")
    ap.add_argument("--shapes", default=None,
                    help="full: only these comma-separated shapes of the chart (a part, recorded in "
                         "full_parts; the parts that cover the chart are combined into full)")
    ap.add_argument("--jobs", type=int, default=2, help="full: worker processes (curves side by side)")
    args = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    jpath = os.path.join(OUT, "mass_flow.json")
    res = json.load(open(jpath)) if os.path.exists(jpath) else {}
    meta = res["meta"] = {"machine": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
                   "numpy": np.__version__, "scipy": scipy.__version__}
    from fem_hopper.output.results import _jsonable

    sections = {"cone": bench_cone, "square": bench_square, "grids": bench_grids, "trend": bench_trend,
                "slots": bench_slots, "slot_ends": bench_slot_ends, "bracket_own_grid": lambda: bench_bracket(own_grid=True),
                "full": bench_full, "bracket": bench_bracket, "bracket_squares": bench_bracket_squares,
                "bracket_cones": lambda: bench_bracket_squares((("square:2", 35.0), ("square:2", 40.0),
                                                                ("square:2", 45.0))),
                "bracket_grids": lambda: bench_bracket_squares((("square:4", 30.0),), ("vm",),
                                                               [(14, 21), (24, 13), (24, 21)]), "figure": bench_figure, "fe": bench_fe,
                "fe_limit": bench_fe_limit}
    for name in args.sections.split(","):
        part = name == "full" and args.shapes is not None
        out = (bench_full(tuple(args.shapes.split(",")) if part else FULL_SHAPES, jobs=args.jobs)
               if name == "full" else sections[name]())
        for partial in (out if hasattr(out, "__next__") else [out]):  # generators: save every step
            # Several runs may share the file (sections run in parallel): merge into the latest.
            res = json.load(open(jpath)) if os.path.exists(jpath) else res
            res["meta"] = meta
            if part:
                res.setdefault("full_parts", {})[args.shapes] = partial
                combined = combine_full_parts(res["full_parts"])
                if combined is not None:
                    res["full"] = combined
            else:
                res[name] = partial
            with open(jpath, "w") as fh:
                json.dump(_jsonable(res), fh, indent=1)
            write_markdown(res, os.path.join(OUT, "mass_flow.md"))
        progress.report(f"bench: {name} done")


if __name__ == "__main__":
    main()
