"""True errors of the FE runs of the hard-cases grid's squares against the spectral solver.

Run from the project root::

    python3 bench/bench_square_truth.py [--quick]

Why.  After ``fe.symmetry = "auto"`` began doubling the p-norm square's sector (90 deg
instead of 45 deg, :func:`fem_hopper.fem.symmetry.choose_reduction`) the p = 50 row of
``bench_hard_cases.py`` ended "estimate not met".  Whether that is the estimate or the
solution, and whether the sector is the cause, needs the true error: each case here is
the grid's scene (MN or VM, delta 30, theta_w 30, P2, ``fe.target_error = 3e-3``,
``fe.wall_target_error = 3e-2``, ``fe.max_dofs = 30000`` unless the case says
otherwise) solved by ``fem_hopper.fem.solve_scene`` (no ``solver.max_error`` refusal,
so a refused row still gives its fields), and compared with the spectral solution of
the same scene on a given grid (its own estimate printed beside it):

* P and v: relative L2 differences over the whole section (a polar grid of 720 x 60
  points, area-weighted), the worst relative P;
* the peak wall normal stress, each located between 2048 wall samples
  (:func:`fem_hopper.post.peak_wall_normal_stress`), and ``P(0, 0)``.

The "45 deg" cases replace the sector rule by the smallest sector (the choice before
session 8), inside this process only: a comparison, not an option of the program.

``--unweighted`` reproduces the discrete problem before the boundary residuals were
weighted by ``(1/h_K)^(1/2)`` (:func:`fem_hopper.fem.forms.boundary_weight`, the module
docstring of :mod:`fem_hopper.fem.forms` says why): plain L2 wall and mirror-cut terms,
inside this process only, a comparison, not an option of the program.  Likewise
``--weight-length L`` (the wall weight ``(L/h_K)^(1/2)``: ``L = 0.06``, the default mesh
size, was the first experiment's) and ``--weight-cuts`` (the mirror cuts' residuals
weighted like the wall's): the two choices the forms module's docstring gives numbers for.
``--only REGEX`` keeps the cases whose name matches.

Writes ``bench/results/square_truth[_<comparison>].md`` and ``.json`` with the machine.
"""

import argparse
import json
import math
import os
import platform
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
BENCH_FE = {"degree": 2, "target_error": 3e-3, "wall_target_error": 3e-2, "max_dofs": 30000}

# (name, p, model, mu_w, tilt, sector, FE settings over BENCH_FE, spectral grid)
CASES = [
    ("p=50 mn", 50, "mn", 0.3, 0, "auto", {}, (32, 61)),
    ("p=50 mn", 50, "mn", 0.3, 0, "45", {}, (32, 61)),
    ("p=50 mn", 50, "mn", 0.3, 0, "auto", {"max_dofs": 100000}, (32, 61)),
    ("p=50 mn", 50, "mn", 0.3, 0, "45", {"target_error": 1e-3, "max_dofs": 100000}, (32, 61)),
    ("p=20 mn", 20, "mn", 0.3, 0, "auto", {"target_error": 1e-3, "max_dofs": 100000}, (28, 49)),
    ("p=20 mn", 20, "mn", 0.3, 0, "45", {"target_error": 1e-3, "max_dofs": 100000}, (28, 49)),
    ("p=20 vm mu_w=0.3", 20, "vm", 0.3, 0, "auto", {}, (28, 49)),
    ("p=20 vm mu_w=0.3", 20, "vm", 0.3, 0, "45", {}, (28, 49)),
    ("p=20 mn tilt=5", 20, "mn", 0.3, 5, "auto", {"max_dofs": 10000}, (30, 81)),
    ("p=20 mn tilt=5", 20, "mn", 0.3, 5, "auto", {}, (30, 81)),
    ("p=20 mn tilt=10", 20, "mn", 0.3, 10, "auto", {}, (30, 81)),
    ("p=20 mn tilt=10", 20, "mn", 0.3, 10, "auto", {"max_dofs": 60000}, (30, 81)),
]


def scene_dict(p, model, mu_w, tilt, method, options):
    hopper = {"shape": "pnorm", "p": float(p), "theta_w_deg": 30.0}
    if tilt:
        hopper["tilt_deg"] = float(tilt)
    return {"hopper": hopper, "material": {"model": model, "delta_deg": 30.0, "mu_w": mu_w},
            "solver": {"method": method}, method: options}


def solve_fe(p, model, mu_w, tilt, sector, fe):
    """The FE solution of the grid's scene and its CPU seconds."""
    from fem_hopper import fem, load_scene, progress
    from fem_hopper.fem import symmetry

    rule = symmetry._cuts_off_the_far_wall
    if sector == "45":  # the smallest sector, as before session 8
        symmetry._cuts_off_the_far_wall = lambda outline, smallest: smallest
    progress.set_quiet(True)
    try:
        c0 = time.process_time()
        sol = fem.solve_scene(load_scene(scene_dict(p, model, mu_w, tilt, "fe", fe)))
        return sol, time.process_time() - c0
    finally:
        symmetry._cuts_off_the_far_wall = rule


def true_errors(sol, ref, outline):
    """Differences of ``sol`` from ``ref`` (see the module docstring)."""
    from fem_hopper import post

    rho = outline.polar_shape().rho
    phi, frac = np.meshgrid(np.linspace(0, 2 * np.pi, 720, endpoint=False) + 1e-3,
                            (np.arange(60) + 0.5) / 60)
    r = frac * rho(phi)
    X, Y, w = (r * np.cos(phi)).ravel(), (r * np.sin(phi)).ravel(), (r * rho(phi)).ravel()
    f, g = sol.evaluate(X, Y), ref.evaluate(X, Y)
    P, P_ref = (np.trace(a["T"], axis1=-2, axis2=-1) / 3 for a in (f, g))
    peak, peak_ref = (post.peak_wall_normal_stress(s, outline, n=2048)["value"] for s in (sol, ref))
    origin = [s.evaluate(np.zeros(1), np.zeros(1)) for s in (sol, ref)]
    P0, P0_ref = (float(np.trace(o["T"][0]) / 3) for o in origin)
    return {"P": math.sqrt(np.sum(w * (P - P_ref) ** 2) / np.sum(w * P_ref ** 2)),
            "v": math.sqrt(np.sum(w[:, None] * (f["v"] - g["v"]) ** 2)
                           / np.sum(w[:, None] * g["v"] ** 2)),
            "P_max": float(np.max(np.abs(P - P_ref)) / np.max(np.abs(P_ref))),
            "wall_peak": peak, "wall_peak_ref": peak_ref, "wall_max": abs(peak / peak_ref - 1),
            "P00": P0, "P00_ref": P0_ref, "P00_rel": abs(P0 / P0_ref - 1)}


def vary_boundary_terms(unweighted=False, length=None, cuts=False):
    """The comparisons of ``--unweighted``, ``--weight-length`` and ``--weight-cuts``
    (this process only): plain L2 wall terms, the weight ``(length / h)^(1/2)``, or the
    mirror cuts' terms weighted like the wall's."""
    import ufl

    from fem_hopper.fem import forms

    if unweighted:
        forms.boundary_weight = lambda cell_size: 1
    elif length is not None:
        forms.boundary_weight = lambda cell_size: ufl.sqrt(length / cell_size)
    if cuts:
        plain = forms.residual_terms

        def with_cuts(*args, **kwargs):
            weight = forms.boundary_weight(kwargs["cell_size"])
            return [(name, weight * r if name.startswith("symmetry") else r, measure)
                    for name, r, measure in plain(*args, **kwargs)]

        forms.residual_terms = with_cuts


def run(cases):
    import fem_hopper

    refs, rows = {}, []
    for name, p, model, mu_w, tilt, sector, fe_over, grid in cases:
        key = (p, model, mu_w, tilt, grid)
        if key not in refs:
            c0 = time.process_time()
            ref = fem_hopper.solve(scene_dict(p, model, mu_w, tilt, "spectral",
                                              {"n_theta": grid[0], "n_phi": grid[1]}), quiet=True)
            refs[key] = (ref, time.process_time() - c0)
        ref, ref_cpu = refs[key]
        fe = dict(BENCH_FE, **fe_over)
        sol, cpu = solve_fe(p, model, mu_w, tilt, sector, fe)
        info, acc = sol.info, sol.info["accuracy"]
        row = {"case": name, "sector_deg": [round(math.degrees(a)) for a in info["symmetry"]["sector"]],
               "fe": fe, "cpu_seconds": cpu, "dofs": info["dofs"],
               "cycles": [{"cells": c["cells"], "dofs": c["dofs"], "h_min": c["h_min"],
                           "estimate": c.get("estimate")} for c in info["cycles"]],
               "estimate": {k: acc[k] for k in ("P", "v", "wall_max")},
               "resolved": acc["resolved"], "stopped": acc.get("stopped"),
               "spectral": {"grid": list(grid), "cpu_seconds": ref_cpu,
                            "estimate": {k: ref.info["accuracy"][k] for k in ("P", "v", "wall_max")}},
               "true": true_errors(sol, ref, sol.outline)}
        rows.append(row)
        print(_line(row), flush=True)
    return rows


def _line(r):
    e, t = r["estimate"], r["true"]
    cyc = " -> ".join(f"{c['cells']}" for c in r["cycles"])
    return (f"| {r['case']} | {r['sector_deg'][1] - r['sector_deg'][0]} | "
            f"{r['fe']['target_error']:g} / {r['fe']['max_dofs']} | {cyc} | {r['dofs']} | "
            f"{r['cpu_seconds']:.1f} | {'met' if r['resolved'] else 'not met'} | "
            f"{e['P']:.2e} / {t['P']:.2e} | {e['v']:.2e} / {t['v']:.2e} | "
            f"{e['wall_max']:.2e} / {t['wall_max']:.2e} | {t['wall_peak']:.4f} ({t['wall_peak_ref']:.4f}) | "
            f"{t['P00_rel']:.1e} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="only the two p = 50 rows at the bench's settings")
    parser.add_argument("--out", default=RESULTS)
    parser.add_argument("--unweighted", action="store_true",
                        help="comparison: plain L2 boundary residuals, as before the 1/h weight (docstring)")
    parser.add_argument("--weight-length", type=float, metavar="L",
                        help="comparison: the wall weight (L/h)^(1/2) instead of (1/h)^(1/2)")
    parser.add_argument("--weight-cuts", action="store_true",
                        help="comparison: the mirror cuts' residuals weighted like the wall's")
    parser.add_argument("--only", metavar="REGEX", help="only the cases whose name matches")
    args = parser.parse_args()
    import re
    import numpy
    import scipy

    t0 = time.perf_counter()
    cases = [c for c in (CASES[:2] if args.quick else CASES)
             if args.only is None or re.search(args.only, c[0])]
    vary_boundary_terms(args.unweighted, args.weight_length, args.weight_cuts)
    rows = run(cases)
    # (file suffix, title) of each comparison asked for
    parts = ([("_unweighted", "plain L2 boundary residuals, before the 1/h weight")] if args.unweighted
             else [(f"_length{args.weight_length:g}", f"the wall weight (L/h)^(1/2), L = {args.weight_length:g}")]
             if args.weight_length is not None else [])
    parts += [("_cuts", "the mirror cuts weighted like the wall")] if args.weight_cuts else []
    variant = "".join(suffix for suffix, _ in parts)
    stem = "square_truth" + variant
    machine = {"platform": platform.platform(), "cpu_count": os.cpu_count(),
               "python": platform.python_version(), "numpy": numpy.__version__,
               "scipy": scipy.__version__, "load_average": os.getloadavg()}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, stem + ".json"), "w") as f:
        json.dump({"machine": machine, "variant": variant or "program", "rows": rows, "wall_seconds": time.perf_counter() - t0}, f, indent=1)
    lines = ["# FE squares of the hard-cases grid against the spectral solver"
             + "".join(f" (COMPARISON: {title})" for _, title in parts), "",
             "Machine: " + ", ".join(f"{k} {v}" for k, v in machine.items()) + " (load at the end)", "",
             f"`python3 bench/bench_square_truth.py {' '.join(sys.argv[1:])}` (module docstring: "
             "scenes, measures). MN/VM, "
             "delta 30, theta_w 30, mu_w 0.3, P2, wall target 3e-2. Estimate / true: the FE's own "
             "estimate beside its difference from the spectral solution (grid and its own estimate "
             "in the JSON). CPU: the FE solve's process seconds.", "",
             "| case | sector (deg) | target / max_dofs | cells per cycle | dofs | CPU s | estimate "
             "| P est / true | v est / true | wall peak est / true | FE peak (spectral) | P(0,0) true |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    lines += [_line(r) for r in rows]
    with open(os.path.join(args.out, stem + ".md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
