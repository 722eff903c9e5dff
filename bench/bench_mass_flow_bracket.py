"""The bracket of the located 2-D limit with grid refinement during the approach (issue 13).

Run from the project root:  ``python bench/bench_mass_flow_bracket.py``

For each case (von Mises, delta = 30 deg) the limit is located as the chart does
(:func:`fem_hopper.massflow.window.locate_mu_w` on the chart's grid with the richer
grid's estimate), then :func:`~fem_hopper.massflow.window.approach` walks toward 0.99
and 1.01 mu_w* from the window's states, moving onto the richer grid and then onto
:func:`~fem_hopper.massflow.window.polar_refinements` when a grid's branch ends.
Recorded: how far each grid got (mu_w / mu_w*, margin, min L / mean L), CPU seconds,
direct solves at 1.01 mu_w* on the last grid, the limit located on the last grid alone,
the secant root of the last grid's margins, and, beside it, the radial cone's state at
0.99 of its own limit (what a resolved solution's min L / mean L is there).

Writes ``bench/results/mass_flow_bracket.json`` and ``.md``.
"""

import json
import math
import os
import time

import numpy as np

from fem_hopper import progress
from fem_hopper.massflow.branch import FAILURES, RadialBranch, SpectralBranch
from fem_hopper.massflow.limit import mu_w_limit
from fem_hopper.massflow.memory import section_grids
from fem_hopper.massflow.sections import parse_section
from fem_hopper.massflow.window import (DEFORMING, MIN_RATIO, approach, deforms, direct_solves,
                                        locate_mu_w, polar_refinements)
from fem_hopper.materials import make_material

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")

#: (section, theta_w in degrees, polar node counts of the refinements); on the p = 20
#: square grids beyond n_theta = 32 are left out of the default run for their cost.
CASES = (("square:20", 30.0, (24, 32)), ("square:2", 40.0, (24, 32, 40, 48, 64)))


def _grid(state):
    return (state.solution.info["n_theta"], state.solution.info["n_phi"])


def _walk(branch, richer, limit, factor, max_solves):
    trail, c0 = [], time.process_time()
    reached, last = approach(branch, limit, factor, max_solves=max_solves, richer=richer, trail=trail)
    grids = {}
    for s in trail:  # the furthest accepted state of each grid
        grids[_grid(s)] = {"mu_w": s.mu_w, "of_limit": s.mu_w / limit.value, "margin": s.margin,
                           "min_L_over_mean_L": s.ratio}
    out = {"reached": reached is not None, "cpu_seconds": time.process_time() - c0,
           "last": {"grid": _grid(last), "mu_w": last.mu_w, "of_limit": last.mu_w / limit.value,
                    "margin": last.margin, "min_L_over_mean_L": last.ratio},
           "grids": [{"grid": g, **v} for g, v in grids.items()]}
    if reached is not None:
        out["at_target"] = {"margin": reached.margin, "min_L_over_mean_L": reached.ratio,
                            "deforms": deforms(reached)}
    finest = [s for s in trail if _grid(s) == _grid(last)]
    if len(finest) >= 3:
        # The line through all the last grid's states (the last steps are ~1e-5 apart: a
        # secant through two of them is all rounding).  The margin steepens toward the
        # limit (dm/dmu_w -4.5 to -4.7 on the p = 20 square), so this root is an upper bound.
        c = np.polyfit([s.mu_w for s in finest], [s.margin for s in finest], 1)
        out["margin_line_root"], out["margin_slope"] = -c[1] / c[0], c[0]
    return out, finest


def bench_case(text, theta_deg, n_thetas, max_solves=200):
    m, section, tw = make_material("vm", delta_deg=30.0), parse_section(text), math.radians(theta_deg)
    grid, rich = section_grids(section, 14, 21, True)
    c0 = time.process_time()
    branch, richer = SpectralBranch(section, m, *grid), SpectralBranch(section, m, *rich)
    limit = locate_mu_w(branch, tw, richer=richer)
    row = {"section": text, "theta_w_deg": theta_deg, "grid": grid, "richer_grid": rich,
           "mu_w_limit": limit.value, "error": limit.error, "locate_cpu_seconds": time.process_time() - c0}
    refinements = polar_refinements(section, m, rich, n_thetas)
    chain = [richer, *refinements]
    row["below"], _ = _walk(branch, chain, limit, 0.99, max_solves)
    row["above"], finest = _walk(branch, chain, limit, 1.01, max_solves)
    fine = {b.n_theta: b for b in chain}.get(row["above"]["last"]["grid"][0])  # distinct n_theta
    if fine is not None and len(finest) >= 2:
        found = direct_solves(fine, limit, 1.01, states=finest[-3:])
        row["direct_above"] = [{"margin": s.margin, "min_L_over_mean_L": s.ratio, "deforms": deforms(s)}
                               for s in found]
    c1 = time.process_time()
    own = locate_mu_w(SpectralBranch(section, m, refinements[-1].n_theta, rich[1]), tw)
    row["finest_grid_alone"] = {"grid": _grid(own.below), "mu_w_limit": own.value, "fit_error": own.fit_error,
                                "criterion": own.criterion, "cpu_seconds": time.process_time() - c1}
    cone = RadialBranch(m)
    cl = mu_w_limit(cone, tw)
    k = max(i for i, s in enumerate(cl.states) if s.mu_w < 0.99 * cl.value)
    try:
        s = cone.solve(tw, 0.99 * cl.value, cl.states[k].u)
        row["radial_cone_at_099"] = {"mu_w_limit": cl.value, "margin": s.margin, "min_L_over_mean_L": s.ratio}
    except FAILURES as exc:
        row["radial_cone_at_099"] = {"mu_w_limit": cl.value, "failed": str(exc)}
    row["cpu_seconds"] = time.process_time() - c0
    row["bracketed"] = bool(row["below"]["reached"] and row["below"]["at_target"]["deforms"]
                            and not row["above"]["reached"]
                            and not any(d["deforms"] for d in row.get("direct_above", [])))
    return row


def write_markdown(rows, path):
    lines = ["# Bracket of the located 2-D limit with grid refinement (`bench/bench_mass_flow_bracket.py`)", "",
             f"Von Mises, delta = 30 deg.  Deforming everywhere: margin >= {DEFORMING:g} and min L / mean L >= "
             f"{MIN_RATIO:g} (`window.deforms`).  The approach walks from the chart's located limit's window "
             "toward 0.99 and 1.01 mu_w*, moving onto the richer grid and then onto more polar nodes when "
             "a grid's branch ends (`window.approach(richer=...)`).  CPU seconds (process time).", ""]
    for r in rows:
        lines += [f"## {r['section']} at theta_w = {r['theta_w_deg']:g} deg", "",
                  f"Located (chart grids {tuple(r['grid'])} + {tuple(r['richer_grid'])}): mu_w* = "
                  f"{r['mu_w_limit']:.5f} (error {r['error']:.1e}), {r['locate_cpu_seconds']:.1f} s CPU.  "
                  f"Bracketed: {'yes' if r['bracketed'] else 'no'}; total {r['cpu_seconds']:.0f} s CPU.", "",
                  "| toward | grid | furthest mu_w | of mu_w* | margin | min L / mean L |", "|---|---|---|---|---|---|"]
        for key, factor in (("below", 0.99), ("above", 1.01)):
            for g in r[key]["grids"]:
                lines.append(f"| {factor} | {tuple(g['grid'])} | {g['mu_w']:.5f} | {g['of_limit']:.4f} | "
                             f"{g['margin']:.4f} | {g['min_L_over_mean_L']:.2e} |")
        for key, factor in (("below", 0.99), ("above", 1.01)):
            w = r[key]
            tail = (f"reached, margin {w['at_target']['margin']:.3g}, min L / mean L "
                    f"{w['at_target']['min_L_over_mean_L']:.2g}" if w["reached"] else "not reached")
            root = (f", root of the line through the last grid's margins {w['margin_line_root']:.5f} "
                    f"(slope {w['margin_slope']:.2f}; an upper bound where the margin steepens)"
                    if "margin_line_root" in w else "")
            lines.append(f"\nToward {factor} mu_w*: {tail}; {w['cpu_seconds']:.0f} s CPU{root}.")
        if "direct_above" in r:
            lines.append(f"\nDirect solves at 1.01 mu_w* on {tuple(r['above']['last']['grid'])}: "
                         + (", ".join(f"margin {d['margin']:.2g} (deforms: {d['deforms']})" for d in r["direct_above"])
                            or "none converged") + ".")
        f = r["finest_grid_alone"]
        lines.append(f"\nLocated on {tuple(f['grid'])} alone: mu_w* = {f['mu_w_limit']:.5f} (fit error "
                     f"{f['fit_error'] if f['fit_error'] is None else format(f['fit_error'], '.1e')}), "
                     f"{f['cpu_seconds']:.0f} s CPU.")
        c = r["radial_cone_at_099"]
        lines.append(f"\nRadial cone at this half-angle, at 0.99 of its limit {c['mu_w_limit']:.5f}: "
                     + (f"margin {c['margin']:.3g}, min L / mean L {c['min_L_over_mean_L']:.2g}." if "margin" in c
                        else c["failed"]) + "\n")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main():
    from fem_hopper.output.results import _jsonable

    progress.set_quiet(True)
    rows = []
    for text, theta, n_thetas in CASES:
        rows.append(bench_case(text, theta, n_thetas))
        with open(os.path.join(OUT, "mass_flow_bracket.json"), "w") as fh:
            json.dump(_jsonable({"load": os.getloadavg(), "rows": rows}), fh, indent=1)
        write_markdown(rows, os.path.join(OUT, "mass_flow_bracket.md"))
        print(f"bench: bracket {text} {theta:g} deg done ({rows[-1]['cpu_seconds']:.0f} s CPU)", flush=True)


if __name__ == "__main__":
    main()
