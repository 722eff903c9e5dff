"""Benchmark of the radial (right-cone) solver: error vs n, its estimate, time per solve,
mass-flow limit.

Run from the project root::

    python3 bench/bench_radial.py [--out bench/results]

Prints the tables and writes ``radial.md`` and ``radial.json`` into the output folder,
with the machine and the library versions.  Errors are measured against the same solver
at ``n = 60`` (converged to rounding) and against the paper's reference ``P(0)``; the
effectivity of the accuracy estimate (``info["accuracy"]``) is estimate / measured
error.  The mass-flow limit over the friction angle is checked against the independent
shooting (``shooting_mass_flow_limit``).
"""

import argparse
import json
import math
import os
import platform
import statistics
import time

import numpy as np
import scipy


from fem_hopper.errors import HopperError  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import (DEFAULT_N, mass_flow_limit, shoot_radial, shooting_mass_flow_limit,  # noqa: E402
                               solve_radial)

REFERENCE_P0 = {"vm": 0.2180992293, "mn": 0.2676648570}
TW = math.radians(30.0)
MU_W = 0.3


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


def error_vs_n(model, ns):
    m = make_material(model, delta_deg=30.0)
    theta = np.linspace(0.0, TW, 201)
    fine = solve_radial(m, TW, MU_W, n=60)
    ref = fine.at(theta)
    rows = []
    for n in ns:
        sol, t = timed(lambda: solve_radial(m, TW, MU_W, n=n), 5)
        f = sol.at(theta)
        err = max(np.abs(f[k] - ref[k]).max() / np.abs(ref[k]).max() for k in ("P", "T_rt", "V_r"))
        true = sol.errors_against(fine)
        acc = sol.info["accuracy"]
        rows.append({"n": n, "max_rel_error": float(err),
                     "P0_minus_reference": float(f["P"][0] - REFERENCE_P0[model]),
                     "true": dict(zip(("P", "v", "wall_max"), true)),
                     "estimate": {k: acc[k] for k in ("P", "v", "wall_max")},
                     "newton_iterations": sol.info["newton_iterations"], "seconds": t})
    return rows


def default_solves():
    rows = []
    for model, cal in (("vm", "paper"), ("mn", "paper"), ("mn", "triaxial")):
        m = make_material(model, delta_deg=30.0, calibration=cal)
        for tw_deg, mu_w in ((30.0, 0.3), (30.0, 0.49), (45.0, 0.2), (45.0, 0.45), (60.0, 0.2)):
            tw = math.radians(tw_deg)
            sol, t = timed(lambda: solve_radial(m, tw, mu_w), 5)
            theta = np.linspace(0.0, tw, 9)
            row = {"model": model, "calibration": cal, "theta_w_deg": tw_deg, "mu_w": mu_w,
                   "n": sol.info["n"], "tail": sol.info["chebyshev_tail"],
                   "accuracy": sol.info["accuracy"],
                   "continuation": bool(sol.info.get("continuation")), "seconds": t,
                   "P0": float(sol.at(0.0)["P"])}
            if tw_deg <= 45.0:
                t0 = time.perf_counter()
                try:
                    shot = shoot_radial(m, tw, mu_w, theta)
                except HopperError as exc:  # shooting is ill-conditioned near the limit
                    row["shoot_failed"] = type(exc).__name__
                else:
                    f = sol.at(theta)
                    row["shoot_max_rel_diff"] = float(max(np.abs(f[k] - shot[k]).max() / np.abs(f[k]).max()
                                                          for k in ("T_rr", "T_rt", "T_tt", "T_pp", "V_r")))
                row["shoot_seconds"] = time.perf_counter() - t0
            rows.append(row)
    return rows


def limits():
    rows = []
    for model in ("vm", "mn"):
        m = make_material(model, delta_deg=30.0)
        for tw_deg in (10.0, 30.0, 45.0, 60.0, 70.0):
            t0 = time.perf_counter()
            try:
                lim = mass_flow_limit(m, math.radians(tw_deg))
            except Exception as exc:  # reported, not hidden: no radial solution at all
                lim = f"{type(exc).__name__}: {exc}"
            rows.append({"model": model, "theta_w_deg": tw_deg, "mu_w_limit": lim,
                         "seconds": time.perf_counter() - t0})
    return rows


def limits_over_delta(deltas=(70.0, 75.0, 80.0, 82.0, 85.0, 86.0, 87.0, 88.0), shoot=(70.0, 82.0, 88.0)):
    """Matsuoka-Nakai mass-flow limit at theta_w = 30 deg over delta; shooting at a few."""
    rows = []
    for d in deltas:
        m = make_material("mn", delta_deg=d)
        t0 = time.perf_counter()
        lim = mass_flow_limit(m, TW)
        row = {"delta_deg": d, "mu_w_limit": lim, "seconds": time.perf_counter() - t0}
        if d in shoot:
            start = float(solve_radial(m, TW, lim - 0.01).at(0.0)["T_rr"])
            t0 = time.perf_counter()
            row["shooting"] = shooting_mass_flow_limit(m, TW, start)[0]
            row["shooting_seconds"] = time.perf_counter() - t0
        rows.append(row)
    return rows


#: (model, delta, theta_w, mu_w): large and small friction angles, wide cones, near
#: the mass-flow limit (the brief's hard cases); "before" times are the author's.
HARD_CASES = [
    ("mn", 60.0, 30.0, 0.3), ("mn", 75.0, 30.0, 0.3), ("mn", 75.0, 45.0, 0.49),
    ("mn", 85.0, 10.0, 0.5), ("mn", 85.0, 30.0, 0.3), ("mn", 85.0, 30.0, 0.5),
    ("mn", 85.0, 45.0, 0.3), ("mn", 85.0, 60.0, 0.0), ("mn", 80.0, 10.0, 0.95),
    ("mn", 88.0, 30.0, 0.3), ("mn", 88.0, 30.0, 0.9), ("mn", 88.0, 45.0, 0.3),
    ("mn", 60.0, 60.0, 0.2), ("mn", 10.0, 30.0, 0.1), ("mn", 10.0, 30.0, 0.0),
    ("mn", 5.0, 10.0, 0.1), ("mn", 5.0, 30.0, 0.1),
    ("vm", 55.0, 30.0, 0.4), ("vm", 55.0, 45.0, 0.1), ("vm", 30.0, 60.0, 0.24),
    ("vm", 30.0, 60.0, 0.26), ("vm", 10.0, 30.0, 0.1), ("vm", 5.0, 5.0, 0.08), ("vm", 5.0, 30.0, 0.0),
]


def hard_cases():
    rows = []
    for model, delta, tw_deg, mu_w in HARD_CASES:
        m = make_material(model, delta_deg=delta)
        t0 = time.perf_counter()
        try:
            sol = solve_radial(m, math.radians(tw_deg), mu_w)
        except HopperError as exc:
            rows.append({"model": model, "delta_deg": delta, "theta_w_deg": tw_deg, "mu_w": mu_w,
                         "seconds": time.perf_counter() - t0, "outcome": f"{type(exc).__name__}: {exc}"})
            continue
        rows.append({"model": model, "delta_deg": delta, "theta_w_deg": tw_deg, "mu_w": mu_w,
                     "seconds": time.perf_counter() - t0, "outcome": "solved", "n": sol.info["n"],
                     "newton_iterations": sol.info["newton_iterations"], "tail": sol.info["chebyshev_tail"],
                     "accuracy": sol.info["accuracy"],
                     "continuation": bool(sol.info.get("continuation")), "P0": float(sol.at(0.0)["P"])})
    return rows


def environment():
    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__,
            "load_average_at_start": round(os.getloadavg()[0], 2),
            "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "unset")}


def _acc(acc):
    return f"{acc['P']:.0e} / {acc['v']:.0e} / {acc['wall_max']:.0e}"


def markdown(env, conv, solves, lims, hard, over_delta):
    out = ["# Radial solver benchmark", "",
           "Machine: " + ", ".join(f"{k} {v}" for k, v in env.items()), "",
           f"Fig. 1 case: delta = 30 deg, theta_w = 30 deg, mu_w = {MU_W}; default n = {DEFAULT_N}.", ""]
    for model, rows in conv.items():
        out += [f"## Error vs n ({model}; max relative error of P, T_rt, V_r vs n = 60)", "",
                "Effectivity: accuracy estimate / error against n = 60 of the same quantity "
                "(relative L2 of P and v over the section x3 = 1, wall normal stress).", "",
                "| n | max rel error | P(0) - reference | eff. P | eff. v | eff. wall | Newton its | seconds |",
                "|---|---|---|---|---|---|---|---|"]
        for r in rows:
            eff = [r["estimate"][k] / r["true"][k] if r["true"][k] > 0 else float("nan")
                   for k in ("P", "v", "wall_max")]
            out.append(f"| {r['n']} | {r['max_rel_error']:.2e} | {r['P0_minus_reference']:.2e} | "
                       f"{eff[0]:.3f} | {eff[1]:.3f} | {eff[2]:.3f} | "
                       f"{r['newton_iterations']} | {r['seconds'] * 1e3:.1f} ms |")
        out.append("")
    out += ["## Default solves (median of 5) and shooting cross-check", "",
            "| model | calib | theta_w | mu_w | n | est. P / v / wall | continuation | solve | P(0) | shoot diff "
            "| shoot time |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in solves:
        sd = f"{r['shoot_max_rel_diff']:.1e}" if "shoot_max_rel_diff" in r else r.get("shoot_failed", "-")
        st = f"{r['shoot_seconds']:.2f} s" if "shoot_seconds" in r else "-"
        out.append(f"| {r['model']} | {r['calibration']} | {r['theta_w_deg']:g} | {r['mu_w']:g} | {r['n']} | "
                   f"{_acc(r['accuracy'])} | {r['continuation']} | {r['seconds'] * 1e3:.1f} ms | {r['P0']:.10f} | "
                   f"{sd} | {st} |")
    out += ["", "## Hard cases (one solve each, default n; on a shared machine the times are upper "
            f"bounds: load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the end)", "",
            "Before the passive-branch Newton (author's report): MN delta = 60, theta_w = 30, "
            "mu_w = 0.3 took 4.6 s; delta = 75 took 120-220 s; delta <= 10 failed without a reason.", "",
            "| model | delta | theta_w | mu_w | time | n | Newton its | est. P / v / wall | continuation "
            "| P(0) / outcome |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for r in hard:
        if r["outcome"] == "solved":
            out.append(f"| {r['model']} | {r['delta_deg']:g} | {r['theta_w_deg']:g} | {r['mu_w']:g} | "
                       f"{r['seconds'] * 1e3:.0f} ms | {r['n']} | {r['newton_iterations']} | "
                       f"{_acc(r['accuracy'])} | {r['continuation']} | {r['P0']:.10g} |")
        else:
            out.append(f"| {r['model']} | {r['delta_deg']:g} | {r['theta_w_deg']:g} | {r['mu_w']:g} | "
                       f"{r['seconds'] * 1e3:.0f} ms | - | - | - | - | {r['outcome']} |")
    out += ["", "## Mass-flow limit (largest mu_w with a radial solution, delta = 30 deg)", "",
            "| model | theta_w | mu_w limit | seconds |", "|---|---|---|---|"]
    for r in lims:
        lim = r["mu_w_limit"]
        lim = f"{lim:.5f}" if isinstance(lim, float) else lim
        out.append(f"| {r['model']} | {r['theta_w_deg']:g} | {lim} | {r['seconds']:.2f} |")
    out += ["", "## Mass-flow limit over delta (Matsuoka-Nakai, theta_w = 30 deg)", "",
            "Continuation with the adaptive grid; shooting: the trajectory that first touches "
            "T_rr = T_tt (independent of the collocation).", "",
            "| delta | mu_w limit | seconds | shooting | shooting seconds |", "|---|---|---|---|---|"]
    for r in over_delta:
        sh = f"{r['shooting']:.7f} | {r['shooting_seconds']:.1f}" if "shooting" in r else "- | -"
        out.append(f"| {r['delta_deg']:g} | {r['mu_w_limit']:.7f} | {r['seconds']:.1f} | {sh} |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "results"))
    args = ap.parse_args()
    env = environment()
    conv = {model: error_vs_n(model, [6, 8, 10, 12, 14, 16, 20, 24, 32]) for model in ("vm", "mn")}
    solves = default_solves()
    lims = limits()
    hard = hard_cases()
    over_delta = limits_over_delta()
    text = markdown(env, conv, solves, lims, hard, over_delta)
    print(text)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "radial.md"), "w") as f:
        f.write(text)
    with open(os.path.join(args.out, "radial.json"), "w") as f:
        json.dump({"environment": env, "error_vs_n": conv, "default_solves": solves, "limits": lims,
                   "hard_cases": hard, "limits_over_delta": over_delta}, f, indent=1)


if __name__ == "__main__":
    main()
