"""Benchmark: speed of the reference solvers (the issue's speed table), with profiles.

Run from the project root:  ``.venv/bin/python bench/bench_speed.py [--repeat 3] [--skip-fe] [--only radial]``

``--only radial`` measures the radial rows and profile only and replaces just those rows
of ``speed.md`` / ``speed.json`` (the other rows and their machine line stay as they
were measured); ``--only converge`` likewise replaces the converge row from the current
``bench/results/converge.json``; ``--only nozzle`` the paragraph on
``bench/results/spectral_nozzle_grids.json`` (``bench/bench_spectral_nozzle_grids.py``).

* spectral, at a grid within 1e-6 of a richer one, both laws (``estimate=False``, radial
  guess, grid sequencing as the solver does it): median wall and CPU time of the
  solve, Newton steps, and for the square the median time of one Jacobian assembly;

  - square p = 20 (theta_w = delta = 30, mu_w = 0.3) at (26, 45);
  - the tilted cone of Fig. 6 (theta_w = 24, mu = 0.42, mu_w = 0.34, tilt 8 deg) at
    (24, 39) (VM) and (18, 25) (MN);
  - the nozzle (theta_w = delta = 30, mu_w = 0.3) at (22, 57): it does not reach
    1e-6 (``docs/equations.md``, section 7.2, and the row's check say by how much).

  The check: one solve on a richer grid (square (32, 57), tilted (30, 53), nozzle
  (30, 81)) and the worst relative difference over the probes of
  ``bench/bench_spectral.py`` of P and of |v| (vector difference over the reference's
  |v| at that probe);
* radial, both laws (delta = theta_w = 30, mu_w = 0.3): median and slowest of 50 solves
  after a warm-up (import and first call excluded), each interleaved with a solve from
  the closed guess (the same solver with Newton started from the guess's direct
  closure, as before the unclosed start) for a comparison under the same load;
* ``fem-hopper converge`` on the square demo: the total of ``bench/results/converge.json``
  (``bench/bench_converge.py``), when present;
* PETSc's ``-log_view`` of the FE solve of the square demo at CI size
  (``fe.mesh_size = 0.1``, one mesh) to ``bench/results/fe_log_view.txt``, its top events
  in the table.

Every solve is timed after a warm-up solve (imports, petsc4py's initialisation).
cProfile listings (CPU time) of one solve of each spectral case (MN) go to
``bench/results/spectral_profile.txt``, of 20 radial solves to ``radial_profile.txt``;
the table to ``bench/results/speed.md`` and ``speed.json`` with the machine, the versions
and the load average (the machine may be shared: the load is recorded because it
inflates every time here; the CPU time is the better proxy for a quiet machine).
"""

import argparse
import cProfile
import io
import json
import math
import os
import platform
import pstats
import re
import statistics
import time

import numpy as np

from bench_spectral import CONE_PROBES, NOZZLE_PROBES, PROBES
from fem_hopper import progress
from fem_hopper.frames import gravity_vector
from fem_hopper.geometry.shapes import Cone, Nozzle, PNorm
from fem_hopper.materials import make_material
from fem_hopper.radial import solve_radial
from fem_hopper.spectral import linear
from fem_hopper.spectral.scene import Scene
from fem_hopper.spectral.solver import solve_spectral

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
TARGET = 1e-6
_T24 = math.tan(math.radians(24.0)) / math.tan(math.radians(30.0))
#: name -> scene, probes (plane x3 = 1), grid per law, the richer grid of the check
CASES = {
    "square p=20": dict(shape=PNorm(30.0, 20), material=lambda law: make_material(law, 30.0),
                        mu_w=0.3, gravity=(0.0, 0.0, -1.0), probes=PROBES,
                        grid={"mn": (26, 45), "vm": (26, 45)}, richer=(32, 57)),
    "tilted cone (Fig. 6, 8 deg)": dict(shape=Cone(24.0), material=lambda law: make_material(law, mu=0.42),
                                        mu_w=0.34, gravity=tuple(gravity_vector(8.0)), probes=CONE_PROBES * _T24,
                                        grid={"mn": (18, 25), "vm": (24, 39)}, richer=(30, 53)),
    "nozzle": dict(shape=Nozzle(30.0), material=lambda law: make_material(law, 30.0), mu_w=0.3,
                   gravity=(0.0, 0.0, -1.0), probes=NOZZLE_PROBES * math.tan(math.radians(30.0)),
                   grid={"mn": (22, 57), "vm": (22, 57)}, richer=(30, 81)),
}


def _profile_text(fn, title):
    pr = cProfile.Profile(time.process_time)
    pr.enable()
    fn()
    pr.disable()
    out = io.StringIO()
    stats = pstats.Stats(pr, stream=out)
    stats.sort_stats("cumulative").print_stats(25)
    stats.sort_stats("tottime").print_stats(12)
    return f"## {title} (CPU time)\n" + out.getvalue()


def _write_profiles(path, sections):
    with open(path, "w") as f:
        f.write(f"# {os.path.basename(path)}: {platform.platform()}, load {os.getloadavg()[0]:.1f}\n\n")
        f.write("\n".join(sections))


def _solve(case, law, grid):
    c = CASES[case]
    return solve_spectral(c["shape"], c["material"](law), c["mu_w"], c["gravity"], n_theta=grid[0],
                          n_phi=grid[1], estimate=False)


def _probe_values(sol, probes):
    f = sol.evaluate(probes[:, 0], probes[:, 1])
    return np.trace(f["T"], axis1=-2, axis2=-1) / 3.0, f["v"]


def spectral_case(case, law, repeat):
    """Timings of one case and law at its grid, and the check against the richer grid."""
    c = CASES[case]
    grid = c["grid"][law]
    seconds, cpu, sol = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        sol = _solve(case, law, grid)
        seconds.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    richer = _solve(case, law, c["richer"])
    P, v = _probe_values(sol, c["probes"])
    P_ref, v_ref = _probe_values(richer, c["probes"])
    error_P = float(np.max(np.abs(P / P_ref - 1.0)))
    error_v = float(np.max(np.linalg.norm(v - v_ref, axis=-1) / np.linalg.norm(v_ref, axis=-1)))
    row = {"case": f"spectral {case} {law} {grid}", "median_s": statistics.median(seconds),
           "all_s": seconds, "cpu_s": statistics.median(cpu),
           "newton_iterations": sol.info["newton_iterations"], "unknowns": sol.info["unknowns"],
           "richer_grid": list(c["richer"]), "error_P": error_P, "error_v": error_v,
           "within_target": max(error_P, error_v) <= TARGET}
    if case.startswith("square"):
        scene = Scene(c["shape"], c["material"](law), c["mu_w"], np.array(c["gravity"]), "auto", 0.0, -1.0,
                       "radial")
        problem = scene.problem()
        pts = sol._disc.points(problem.C, problem.dC, problem.gravity)
        jac = []
        for _ in range(5):
            t0 = time.perf_counter()
            sol._disc.jacobian(sol.u, problem, pts)
            jac.append(time.perf_counter() - t0)
        row["jacobian_s"] = statistics.median(jac)
    print(json.dumps(row), flush=True)
    return row


def radial(law, n=50):
    """``n`` timed solves, each beside one from the closed guess (the same solver with
    Newton started from the guess's direct closure, as before the unclosed start,
    ``collocation.UNCLOSED_K_MAX = 0``): interleaved, so both see the same load."""
    from fem_hopper.radial import collocation

    mat = make_material(law, 30.0)
    solve_radial(mat, math.radians(30.0), 0.3)
    seconds, cpu, closed = [], [], []
    k_max = collocation.UNCLOSED_K_MAX
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        solve_radial(mat, math.radians(30.0), 0.3)
        seconds.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        collocation.UNCLOSED_K_MAX = 0.0
        try:
            c0 = time.process_time()
            solve_radial(mat, math.radians(30.0), 0.3)
            closed.append(time.process_time() - c0)
        finally:
            collocation.UNCLOSED_K_MAX = k_max
    return {"case": f"radial {law}", "median_s": statistics.median(seconds), "slowest_s": max(seconds),
            "cpu_s": statistics.median(cpu), "cpu_min_s": min(cpu), "closed_cpu_s": statistics.median(closed),
            "closed_cpu_min_s": min(closed), "load_average": os.getloadavg()[0]}


def _radial_line(r):
    fastest = f", CPU fastest {r['cpu_min_s'] * 1e3:.2f} ms" if "cpu_min_s" in r else ""
    tracked = (f"; closed guess: CPU {r['closed_cpu_s'] * 1e3:.2f} ms, fastest "
               f"{r['closed_cpu_min_s'] * 1e3:.2f} ms" if "closed_cpu_s" in r else "")
    load = f", load {r['load_average']:.1f}" if "load_average" in r else ""
    return (f"| {r['case']} | {r['median_s'] * 1e3:.2f} ms | {r['cpu_s'] * 1e3:.2f} ms | "
            f"slowest {r['slowest_s'] * 1e3:.2f} ms{fastest}{tracked}{load} | <= 2 ms |")


CONVERGE_ROW = "| fem-hopper converge, square demo, FE P1-P3 + spectral, 4 levels | "


def _converge_record():
    """The square study's totals from ``bench/results/converge.json``, or None."""
    path = os.path.join(RESULTS, "converge.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        square = json.load(f)["studies"].get("square")
    if not square:
        return None
    return {"seconds": square["seconds"], "cpu_seconds": square.get("cpu_seconds"),
            "load_average": square["machine"]["load_average"]}


def _converge_line(converge):
    return (CONVERGE_ROW + f"{converge['seconds']:.0f} s | "
            + ("" if converge.get("cpu_seconds") is None else f"{converge['cpu_seconds']:.0f} s")
            + f" | load {converge['load_average']:.1f} (from bench/results/converge.json) | <= 60 s |")


NOZZLE_NOTE = "Nozzle grids at 1e-6"


def _nozzle_lines():
    """The paragraph on ``bench/results/spectral_nozzle_grids.json`` (both directions
    refined, ``bench/bench_spectral_nozzle_grids.py``), or no lines."""
    path = os.path.join(RESULTS, "spectral_nozzle_grids.json")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        data = json.load(f)
    parts = []
    for r in data["grids"]:
        d = r.get("vs_previous")
        parts.append(f"{tuple(r['grid'])}: {r['unknowns']} unknowns, {r['cpu_s']:.1f} s CPU (load "
                     f"{r['load']:.0f})" + (f", vs the grid before P {d['P']:.1e}, v {d['v']:.1e}" if d else ""))
    met = [r for r in data["grids"] if r.get("vs_previous") and max(r["vs_previous"].values()) <= TARGET]
    verdict = ("no grid measured is within 1e-6 of the one before it (not met)" if not met else
               f"first within 1e-6 of the grid before it: {tuple(met[0]['grid'])}")
    return ["", f"{NOZZLE_NOTE} ({data['law']}, {data['date']}, `bench/bench_spectral_nozzle_grids.py`, "
            f"both directions refined): " + "; ".join(parts) + f". So {verdict}: P stays about 3e-4 "
            "apart from grid to grid while v converges; `bench/results/spectral_nozzle.md` says why "
            "(the wall's curvature jumps limit the convergence to algebraic rates)."]


def nozzle_only():
    """Replace only the nozzle paragraph of speed.md from spectral_nozzle_grids.json."""
    def rewrite(lines):
        lines = [line for line in lines if not line.startswith(NOZZLE_NOTE)]
        end = next(i for i, line in enumerate(lines) if line.startswith("Profiles:"))
        at = end
        while at and not lines[at - 1]:
            at -= 1
        return lines[:at] + _nozzle_lines() + [""] + lines[end:]

    _replace_in_results(lambda data: None, rewrite)


def _radial_profile():
    mat = make_material("mn", 30.0)
    _write_profiles(os.path.join(RESULTS, "radial_profile.txt"),
                    [_profile_text(lambda: [solve_radial(mat, math.radians(30.0), 0.3) for _ in range(20)],
                                   "20 radial solves, mn")])


def _replace_in_results(update, rewrite):
    """Apply ``update`` to speed.json's dict and ``rewrite`` to speed.md's lines, in place."""
    path = os.path.join(RESULTS, "speed.json")
    with open(path) as f:
        data = json.load(f)
    update(data)
    with open(path, "w") as f:
        json.dump(data, f, indent=1)
    md = os.path.join(RESULTS, "speed.md")
    with open(md) as f:
        lines = rewrite(f.read().splitlines())
    with open(md, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def converge_only():
    """Replace only the converge row of speed.md / speed.json from converge.json."""
    converge = _converge_record()

    def update(data):
        data["converge_square"] = converge

    def rewrite(lines):
        return [(_converge_line(converge) if converge else "") if line.startswith(CONVERGE_ROW) else line
                for line in lines]

    _replace_in_results(update, rewrite)


def radial_only():
    """Measure the radial rows and profile; replace only those rows of speed.md / speed.json."""
    rows = [radial("vm"), radial("mn")]
    _radial_profile()
    meta = {"machine": platform.platform(), "numpy": np.__version__,
            "date": time.strftime("%Y-%m-%d %H:%M"), "load_average": os.getloadavg()[0]}

    def update(data):
        data["rows"] = rows + [r for r in data["rows"] if not r["case"].startswith("radial")]
        data["radial_meta"] = meta

    def rewrite(lines):
        new = {r["case"]: _radial_line(r) for r in rows}
        lines = [new.get(line.split("|")[1].strip(), line) if line.startswith("| radial ") else line
                 for line in lines if not line.startswith("Radial rows:")]
        note = (f"Radial rows: {meta['date']}, numpy {meta['numpy']}, load average {meta['load_average']:.1f} "
                f"(`bench/bench_speed.py --only radial`; CPU fastest: the least loaded of the 50 solves; "
                f"closed guess: the same solver with Newton started from the guess's direct closure, as before "
                f"the unclosed start, timed interleaved).")
        at = lines.index("| case | median wall | CPU | other | target |")
        return lines[:at] + [note, ""] + lines[at:]

    _replace_in_results(update, rewrite)


FE_OVERRIDES = ["fe.mesh_size=0.1", "fe.target_error=0"]


def fe_log_view(path, top=12):
    """PETSc's -log_view of the FE solve of the square demo at CI size; its top events.

    Logging starts before the solve (``PETSc.Log.begin``; ``--petsc "-log_view"`` would
    come too late, the log is set up when PETSc starts) and the ASCII report goes to
    ``path``.  Returns the events of the main stage by time, with their share.
    """
    from petsc4py import PETSc

    import fem_hopper

    PETSc.Log.begin()
    t0 = time.perf_counter()
    sol = fem_hopper.solve(os.path.join(ROOT, "demos", "square_mn.toml"), overrides=FE_OVERRIDES, quiet=True)
    seconds = time.perf_counter() - t0
    viewer = PETSc.Viewer().createASCII(path, comm=PETSc.COMM_WORLD)
    PETSc.Log.view(viewer)
    viewer.destroy()
    with open(path) as f:
        text = f.read()
    with open(path, "w") as f:
        f.write(f"# PETSc -log_view of fem_hopper.solve('demos/square_mn.toml', overrides={FE_OVERRIDES}): "
                f"{seconds:.1f} s wall, {sol.info.get('dofs', '?')} dofs, load {os.getloadavg()[0]:.1f}\n"
                + text)
    events = []
    stage = text.split("Event Stage 0", 1)[-1].split("Event Stage 1", 1)[0]
    for line in stage.splitlines():
        # "Name  count ratio  time ratio  flop ratio ..."; PETSc's %T is of the time since
        # PETSc started (the whole benchmark here), so the share is of the FE solve.
        m = re.match(r"^(\w+)\s+(\d+)\s+[\d.]+\s+([\d.eE+-]+)\s+[\d.]+\s+([\d.eE+-]+)\s", line)
        if m:
            events.append({"event": m.group(1), "count": int(m.group(2)), "seconds": float(m.group(3)),
                           "flop": float(m.group(4)), "share": float(m.group(3)) / seconds})
    events.sort(key=lambda e: -e["seconds"])
    return {"seconds": seconds, "dofs": sol.info.get("dofs"), "events": events[:top]}


def _table(meta, rows, converge, fe):
    lines = ["# Speed of the reference solvers", "",
             f"Machine: {meta['machine']}, {meta['cpus']} cores, load average {meta['load_average_start']:.1f} "
             f"at start, {meta['load_average_end']:.1f} at end (the machine was shared: wall times are "
             f"inflated by the load); numpy {meta['numpy']}, scipy {meta['scipy']}, PETSc {meta['petsc']} "
             f"(spectral LU: {meta['spectral_lu']}); {meta['date']}.", "",
             "CPU: median process CPU time, what a quiet machine would take (roughly: the load "
             "also costs cache).  Spectral rows: the solve at the grid shown (grid sequencing "
             "and continuation included), and the worst relative difference over the probes "
             "of P and |v| to the solve on the richer grid (the check that the grid is within "
             "1e-6).", "",
             "| case | median wall | CPU | other | target |", "|---|---|---|---|---|"]
    for r in rows:
        if r["case"].startswith("radial"):
            lines.append(_radial_line(r))
        else:
            jac = f", Jacobian {r['jacobian_s']:.3f} s" if "jacobian_s" in r else ""
            lines.append(f"| {r['case']} | {r['median_s']:.2f} s | {r['cpu_s']:.2f} s | {r['unknowns']} "
                         f"unknowns, {r['newton_iterations']} Newton steps{jac}; vs {tuple(r['richer_grid'])}: "
                         f"P {r['error_P']:.1e}, v {r['error_v']:.1e} "
                         f"({'within' if r['within_target'] else 'NOT within'} 1e-6) | <= 3 s at 1e-6 |")
    if converge:
        lines.append(_converge_line(converge))
    if fe:
        lines += ["", f"## PETSc -log_view: FE solve of the square demo at CI size ({', '.join(FE_OVERRIDES)})",
                  "", f"{fe['seconds']:.1f} s wall, {fe['dofs']} dofs; the full report is "
                  "`bench/results/fe_log_view.txt`.  Top events of the main stage (nested events "
                  "overlap: SNESSolve contains SNESJacobianEval, KSPSolve, ...; share of the solve's "
                  "wall time, the rest is meshing, form compilation, assembly of the estimate and "
                  "Python):", "",
                  "| event | count | seconds | share of the solve | flop |", "|---|---|---|---|---|"]
        lines += [f"| {e['event']} | {e['count']} | {e['seconds']:.3f} | {100 * e['share']:.0f} % | "
                  f"{e['flop']:.2e} |" for e in fe["events"]]
    lines += _nozzle_lines()
    lines += ["", "Profiles: `bench/results/spectral_profile.txt`, `bench/results/radial_profile.txt`."]
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-fe", action="store_true", help="no FE -log_view (keeps the old report)")
    ap.add_argument("--only", choices=["all", "radial", "converge", "nozzle"], default="all")
    args = ap.parse_args()
    progress.set_quiet(True)
    if args.only != "all":
        {"radial": radial_only, "converge": converge_only, "nozzle": nozzle_only}[args.only]()
        return
    import scipy

    meta = {"machine": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "date": time.strftime("%Y-%m-%d %H:%M"),
            "load_average_start": os.getloadavg()[0], "petsc": "absent",
            "spectral_lu": f"MUMPS from {linear.MUMPS_MIN_UNKNOWNS} unknowns, else SuperLU"
            if linear.mumps_available() else "SuperLU (no petsc4py/MUMPS)"}
    if linear.mumps_available():
        from petsc4py import PETSc

        meta["petsc"] = ".".join(map(str, PETSc.Sys.getVersion()))
    rows = [radial("vm"), radial("mn")]
    _solve("square p=20", "mn", (12, 17))  # warm-up: imports, petsc4py's initialisation
    rows += [spectral_case(case, law, args.repeat) for case in CASES for law in ("mn", "vm")]
    meta["load_average_end"] = os.getloadavg()[0]
    _write_profiles(os.path.join(RESULTS, "spectral_profile.txt"),
                    [_profile_text(lambda c=case: _solve(c, "mn", CASES[c]["grid"]["mn"]),
                                   f"spectral {case} mn {CASES[case]['grid']['mn']}") for case in CASES])
    _radial_profile()
    fe = None if args.skip_fe else fe_log_view(os.path.join(RESULTS, "fe_log_view.txt"))
    converge = _converge_record()
    with open(os.path.join(RESULTS, "speed.json"), "w") as f:
        json.dump({"meta": meta, "rows": rows, "converge_square": converge, "fe_log_view": fe}, f, indent=1)
    lines = _table(meta, rows, converge, fe)
    with open(os.path.join(RESULTS, "speed.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
