"""Benchmark: speed of the reference solvers (the issue's speed table), with profiles.

Run from the project root:  ``.venv/bin/python bench/bench_speed.py [--repeat 3] [--only radial]``

``--only radial`` measures the radial rows and profile only and replaces just those rows
of ``speed.md`` / ``speed.json`` (the spectral rows and their machine line stay as they
were measured).

* spectral, square p = 20 at the default grid (26, 45), both laws: median wall time of
  the solve (``estimate=False``, radial guess), Newton steps, LU factorisations, and the
  median time of one Jacobian assembly at the solution;
* radial, both laws (delta = theta_w = 30, mu_w = 0.3): median and slowest of 50 solves
  after a warm-up (import and first call excluded);
* ``fem-hopper converge`` on the square demo: the total of ``bench/results/converge.json``
  (``bench/bench_converge.py``), when present.

cProfile listings (cumulative time, 30 lines) of one spectral square solve and of 20
radial solves go to ``bench/results/spectral_profile.txt`` and
``radial_profile.txt``; the table to ``bench/results/speed.md`` and ``speed.json`` with
the machine, the versions and the load average (the machine may be shared: the load is
recorded because it inflates every time here).
"""

import argparse
import cProfile
import io
import json
import math
import os
import platform
import pstats
import statistics
import time

import numpy as np

from fem_hopper import progress
from fem_hopper.geometry.shapes import PNorm
from fem_hopper.materials import make_material
from fem_hopper.radial import solve_radial
from fem_hopper.spectral.solver import _Scene, solve_spectral

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
GRID = (26, 45)


def _profile(fn, path):
    pr = cProfile.Profile()
    pr.enable()
    fn()
    pr.disable()
    out = io.StringIO()
    pstats.Stats(pr, stream=out).sort_stats("cumulative").print_stats(30)
    with open(path, "w") as f:
        f.write(f"# {os.path.basename(path)}: {platform.platform()}, load {os.getloadavg()[0]:.1f}\n")
        f.write(out.getvalue())


def spectral_square(law, repeat):
    shape, mat = PNorm(30.0, 20), make_material(law, 30.0)
    seconds, cpu, sol = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        sol = solve_spectral(shape, mat, 0.3, n_theta=GRID[0], n_phi=GRID[1], estimate=False)
        seconds.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    scene = _Scene(shape, mat, 0.3, np.array([0.0, 0.0, -1.0]), "auto", 0.0, -1.0, "radial")
    problem = scene.problem()
    pts = sol._disc.points(problem.C, problem.dC, problem.gravity)
    jac = []
    for _ in range(5):
        t0 = time.perf_counter()
        sol._disc.jacobian(sol.u, problem, pts)
        jac.append(time.perf_counter() - t0)
    return {"case": f"spectral square p=20 {law} {GRID}", "median_s": statistics.median(seconds),
            "all_s": seconds, "cpu_s": statistics.median(cpu), "newton_iterations": sol.info["newton_iterations"],
            "unknowns": sol.info["unknowns"], "jacobian_s": statistics.median(jac)}


def radial(law, n=50):
    mat = make_material(law, 30.0)
    solve_radial(mat, math.radians(30.0), 0.3)
    seconds, cpu = [], []
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        solve_radial(mat, math.radians(30.0), 0.3)
        seconds.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return {"case": f"radial {law}", "median_s": statistics.median(seconds), "slowest_s": max(seconds),
            "cpu_s": statistics.median(cpu), "cpu_min_s": min(cpu), "load_average": os.getloadavg()[0]}


def _radial_line(r):
    fastest = f", CPU fastest {r['cpu_min_s'] * 1e3:.2f} ms" if "cpu_min_s" in r else ""
    load = f", load {r['load_average']:.1f}" if "load_average" in r else ""
    return (f"| {r['case']} | {r['median_s'] * 1e3:.2f} ms | {r['cpu_s'] * 1e3:.2f} ms | "
            f"slowest {r['slowest_s'] * 1e3:.2f} ms{fastest}{load} | <= 2 ms |")


def radial_only():
    """Measure the radial rows and profile; replace only those rows of speed.md / speed.json."""
    rows = [radial("vm"), radial("mn")]
    mat = make_material("mn", 30.0)
    _profile(lambda: [solve_radial(mat, math.radians(30.0), 0.3) for _ in range(20)],
             os.path.join(RESULTS, "radial_profile.txt"))
    path = os.path.join(RESULTS, "speed.json")
    with open(path) as f:
        data = json.load(f)
    data["rows"] = rows + [r for r in data["rows"] if not r["case"].startswith("radial")]
    data["radial_meta"] = {"machine": platform.platform(), "numpy": np.__version__,
                           "date": time.strftime("%Y-%m-%d %H:%M"), "load_average": os.getloadavg()[0]}
    with open(path, "w") as f:
        json.dump(data, f, indent=1)
    md = os.path.join(RESULTS, "speed.md")
    with open(md) as f:
        lines = f.read().splitlines()
    new = {r["case"]: _radial_line(r) for r in rows}
    lines = [new.get(line.split("|")[1].strip(), line) if line.startswith("| radial ") else line
             for line in lines]
    meta = data["radial_meta"]
    note = (f"Radial rows: {meta['date']}, numpy {meta['numpy']}, load average {meta['load_average']:.1f} "
            f"(`bench/bench_speed.py --only radial`; CPU fastest: the least loaded of the 50 solves).")
    lines = [line for line in lines if not line.startswith("Radial rows:")]
    lines.insert(lines.index("| case | median wall | CPU | other | target |"), note)
    lines.insert(lines.index(note) + 1, "")
    with open(md, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", choices=["all", "radial"], default="all")
    args = ap.parse_args()
    progress.set_quiet(True)
    if args.only == "radial":
        radial_only()
        return
    import scipy

    meta = {"machine": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "date": time.strftime("%Y-%m-%d %H:%M"),
            "load_average_start": os.getloadavg()[0]}
    rows = [radial("vm"), radial("mn")]
    rows += [spectral_square(law, args.repeat) for law in ("mn", "vm")]
    meta["load_average_end"] = os.getloadavg()[0]
    mat = make_material("mn", 30.0)
    _profile(lambda: solve_spectral(PNorm(30.0, 20), mat, 0.3, n_theta=GRID[0], n_phi=GRID[1],
                                    estimate=False), os.path.join(RESULTS, "spectral_profile.txt"))
    _profile(lambda: [solve_radial(mat, math.radians(30.0), 0.3) for _ in range(20)],
             os.path.join(RESULTS, "radial_profile.txt"))
    converge = None
    path = os.path.join(RESULTS, "converge.json")
    if os.path.exists(path):
        with open(path) as f:
            square = json.load(f)["studies"].get("square")
        if square:
            converge = {"seconds": square["seconds"], "load_average": square["machine"]["load_average"]}
    with open(os.path.join(RESULTS, "speed.json"), "w") as f:
        json.dump({"meta": meta, "rows": rows, "converge_square": converge}, f, indent=1)
    lines = ["# Speed of the reference solvers", "",
             f"Machine: {meta['machine']}, {meta['cpus']} cores, load average {meta['load_average_start']:.1f} "
             f"at start, {meta['load_average_end']:.1f} at end (the machine was shared: times are inflated "
             f"by the load); numpy {meta['numpy']}, scipy {meta['scipy']}; {meta['date']}.", "",
             "CPU: median process CPU time, what a quiet machine would take (roughly: the load "
             "also costs cache).", "",
             "| case | median wall | CPU | other | target |", "|---|---|---|---|---|"]
    for r in rows:
        if r["case"].startswith("radial"):
            lines.append(_radial_line(r))
        else:
            lines.append(f"| {r['case']} | {r['median_s']:.2f} s | {r['cpu_s']:.2f} s | {r['unknowns']} unknowns, "
                         f"{r['newton_iterations']} Newton steps, Jacobian {r['jacobian_s']:.3f} s | <= 3 s |")
    if converge:
        lines.append(f"| fem-hopper converge, square demo, FE P1-P3 + spectral, 4 levels | "
                     f"{converge['seconds']:.0f} s | | load {converge['load_average']:.1f} | <= 60 s |")
    lines += ["", "Profiles: `bench/results/spectral_profile.txt`, `bench/results/radial_profile.txt`."]
    with open(os.path.join(RESULTS, "speed.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
