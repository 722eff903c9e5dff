"""Benchmark: does part of the L-shape stop deforming, whatever the mesh and its corners?

Run from the project root:  ``.venv/bin/python bench/bench_lshape_dead_zone.py``
(about 25 minutes on one core).

``meshes/l_shape.dxf`` (not star-shaped; its far arm reaches half-angles of 48.5 deg)
with every corner rounded (``hopper.corner_radius = 10`` mm, so that no corner
singularity, re-entrant or convex, can be what the solver meets), Matsuoka-Nakai,
``delta = 30 deg``, FE P2 on one mesh each (``fe.target_error = 0``) of ``h = 0.1,
0.05, 0.025``, at ``mu_w = 0.05, 0.1, 0.12, 0.14, 0.16``: for each, ``min L / mean L``
(the plastic multiplier's smallest value against its mean: 0 where the material stops
deforming) and the P estimate, or the run's one-line refusal.

The question it answers: the default L-shape run (``mu_w = 0.3``) is refused because
the friction path's multiplier collapses (``fem/continuation.py``); is that collapse a
property of the section (a dead zone: no fully plastic similarity flow, so no accuracy
target can be met) or of a mesh or a corner?  Results: ``bench/results/lshape_dead_zone.md``
and ``.json``.
"""

import json
import os
import platform
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

MESH_SIZES = (0.1, 0.05, 0.025)
MU_W = (0.05, 0.1, 0.12, 0.14, 0.16)


def solve_at(h, mu_w):
    from bench_corner_fillet import solve  # this folder's: the outline scene of both benches

    from fem_hopper.errors import HopperError

    t = time.perf_counter()
    try:
        sol, seconds = solve(mu_w, {"target_error": 0, "degree": 2, "mesh_size": h},
                             corner_radius=10.0, file="meshes/l_shape.dxf")
    except HopperError as e:
        return {"h": h, "mu_w": mu_w, "refused": str(e), "seconds": time.perf_counter() - t}
    return {"h": h, "mu_w": mu_w, "cells": sol.info["cells"],
            "min_L_over_mean_L": sol.info["checks"]["min_L_over_mean_L"],
            "estimate_P": sol.info["accuracy"]["P"], "seconds": seconds}


def main():
    import dolfinx
    import numpy

    rows = []
    for h in MESH_SIZES:
        for mu_w in MU_W:
            rows.append(solve_at(h, mu_w))
            print(rows[-1], flush=True)
    stamp = (f"`bench/bench_lshape_dead_zone.py`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"{platform.platform()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}; "
             f"dolfinx {dolfinx.__version__}, numpy {numpy.__version__}.")
    lines = ["# The L-shape, corners rounded: min L / mean L against mu_w on three meshes", "", stamp, "",
             "`meshes/l_shape.dxf` with `hopper.corner_radius = 10` mm, MN, delta = 30 deg, P2, "
             "one mesh each (`fe.target_error = 0`). Cells: min L / mean L (P estimate), or "
             "refused.", "",
             "| h | cells | " + " | ".join(f"mu_w = {m}" for m in MU_W) + " |",
             "|---|---|" + "---|" * len(MU_W)]
    for h in MESH_SIZES:
        cells = next((r["cells"] for r in rows if r["h"] == h and "cells" in r), "-")
        cols = []
        for mu_w in MU_W:
            r = next(r for r in rows if r["h"] == h and r["mu_w"] == mu_w)
            cols.append("refused" if "refused" in r else
                        f"{r['min_L_over_mean_L']:.3g} ({r['estimate_P']:.1e})")
        lines.append(f"| {h} | {cells} | " + " | ".join(cols) + " |")
    lines += ["", "Refusals:", ""]
    lines += [f"- h = {r['h']}, mu_w = {r['mu_w']} ({r['seconds']:.0f} s): {r['refused']}"
              for r in rows if "refused" in r]
    lines.append("")
    base = os.path.join(ROOT, "bench", "results", "lshape_dead_zone")
    with open(base + ".json", "w") as f:
        json.dump({"run": stamp, "rows": rows}, f, indent=1)
    with open(base + ".md", "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
