"""Benchmark of the Chebyshev-Fourier solver: wall time against error, both laws.

Run from the project root:  ``python3 bench/bench_spectral.py [--quick]``

* Cone (theta_w = 30, delta = 30, mu_w = 0.3): error of the spectral solution against
  the independent radial solver, max over probes of |P - P_radial| / P_radial(0) and
  of |v - v_radial|, for growing N.
* Square p = 20 (the paper's Fig. 3 case): error against the finest resolution of the
  sequence, relative max over probes, for growing (N, M).  The sequence is solved by
  grid sequencing (each level starts from the previous one; "seconds" is that level's
  own time, "cumulative" the total so far); the smallest resolution reaching 1e-6 is
  reported.  These sections time the solve alone (``estimate=False``).
* Nozzle (theta_w = 30, delta = 30, mu_w = 0.3): grid-sequenced levels with the
  azimuth map flat at the four tangent points, error against the finest; plain Fourier
  rows against the same reference.
* Tilted cone of Fig. 6 (theta_w = 24, mu = 0.42, mu_w = 0.34, tilt 8 deg): error of
  ``v_r / v_phi`` at the wall point phi = 90 deg and of P against the finest level.
* Error estimate (``info["accuracy"]``): estimate / true error of P, v and the peak
  wall stress on the cone (against the radial solver) and on the square at (11, 17),
  (14, 23), (20, 33) (against the (32, 57) solution), both laws.
* Adaptive grid: the square at the default ``spectral.target_error`` (1e-6) from
  scratch, every cycle (N, M, estimate, seconds).

``--only nozzle,tilted`` reruns some sections and keeps the others from the .json.
Writes ``bench/results/spectral.json`` and ``bench/results/spectral.md`` (results of
earlier runs for other laws are kept, so ``--laws vm`` and ``--laws mn`` can run apart).
"""

import argparse
import json
import math
import os
import platform
import time

import numpy as np


from fem_hopper.frames import gravity_vector, plane_to_sphere, vector_to_spherical  # noqa: E402
from fem_hopper.geometry.shapes import Cone, Nozzle, PNorm  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import solve_radial  # noqa: E402
from fem_hopper.spectral import solve_spectral  # noqa: E402

PROBES = np.array([[0.0, 0.0], [0.2, 0.1], [0.4, 0.0], [0.3, 0.3], [0.45, 0.3], [0.1, -0.35]])
CONE_PROBES = np.array([[0.0, 0.0], [0.2, 0.1], [0.4, 0.0], [-0.3, 0.3], [0.57, 0.0]])


def _fields(sol, pts):
    f = sol.evaluate(pts[:, 0], pts[:, 1])
    return np.trace(f["T"], axis1=-2, axis2=-1) / 3.0, f["v"]


def bench_cone(law, ns):
    mat = make_material(law, delta_deg=30.0)
    ref = solve_radial(mat, math.radians(30.0), 0.3)
    P_ref, v_ref = _fields(ref, CONE_PROBES)
    rows = []
    for n in ns:
        t0 = time.perf_counter()
        sol = solve_spectral(Cone(30.0), mat, 0.3, n_theta=n, estimate=False)
        dt = time.perf_counter() - t0
        P, v = _fields(sol, CONE_PROBES)
        rows.append({"n_theta": n, "n_phi": 1, "unknowns": sol.info["unknowns"], "seconds": dt,
                     "error_P": float(np.max(np.abs(P - P_ref)) / P_ref[0]),
                     "error_v": float(np.max(np.abs(v - v_ref))),
                     "residual": sol.info["residual_norm"]})
        print(f"cone {law} N={n:3d}  err P {rows[-1]['error_P']:.2e}  err v {rows[-1]['error_v']:.2e}"
              f"  {dt:.2f}s", flush=True)
    return rows


def bench_square(law, levels):
    mat = make_material(law, delta_deg=30.0)
    shape = PNorm(30.0, 20)
    sols, rows, sol, total = [], [], None, 0.0
    for n, m in levels:
        t0 = time.perf_counter()
        sol = solve_spectral(shape, mat, 0.3, n_theta=n, n_phi=m, initial=sol, estimate=False)
        dt = time.perf_counter() - t0
        total += dt
        P, v = _fields(sol, PROBES)
        sols.append((P, v))
        rows.append({"n_theta": n, "n_phi": m, "unknowns": sol.info["unknowns"], "seconds": dt,
                     "cumulative_seconds": total,
                     "newton_iterations": sol.info["newton_iterations"],
                     "residual": sol.info["residual_norm"],
                     "alpha": sol.info["normalisation_alpha"],
                     "phi_stretch": sol.info["phi_stretch"],
                     "P": P.tolist()})
        print(f"square {law} N={n:3d} M={m:3d} unknowns {sol.info['unknowns']:6d}  {dt:7.1f}s  "
              f"P {np.array2string(P, precision=10)}", flush=True)
    P_ref, v_ref = sols[-1]
    scale = np.max(np.abs(P_ref))
    for row, (P, v) in zip(rows, sols):
        row["error_P"] = float(np.max(np.abs(P - P_ref)) / scale)
        row["error_v"] = float(np.max(np.abs(v - v_ref)))
    return rows


NOZZLE_PROBES = np.array([[0.0, 0.0], [0.3, 0.1], [-0.3, 0.2], [0.7, 0.05], [0.2, 0.45],
                          [-0.5, -0.2], [0.9, 0.1]])  # times tan(theta_w)


def bench_nozzle(law, levels, plain_levels):
    """Nozzle (theta_w = 30): the tangent-point map against plain Fourier.

    Grid-sequenced levels with the map; the finest is the reference.  Plain Fourier
    (``phi_stretch = 1``) rows are measured against the same reference.
    """
    mat = make_material(law, delta_deg=30.0)
    shape = Nozzle(30.0)
    pts = NOZZLE_PROBES * math.tan(math.radians(30.0))
    rows, Ps, sol, total = [], [], None, 0.0
    for n, m in levels:
        t0 = time.perf_counter()
        sol = solve_spectral(shape, mat, 0.3, n_theta=n, n_phi=m, initial=sol, estimate=False)
        dt = time.perf_counter() - t0
        total += dt
        P, _ = _fields(sol, pts)
        Ps.append(P)
        rows.append({"map": "tangent", "n_theta": n, "n_phi": m, "unknowns": sol.info["unknowns"],
                     "seconds": dt, "cumulative_seconds": total,
                     "newton_iterations": sol.info["newton_iterations"],
                     "residual": sol.info["residual_norm"], "alpha": sol.info["normalisation_alpha"],
                     "P": P.tolist()})
        print(f"nozzle {law} N={n:3d} M={m:3d} {dt:7.1f}s P {np.array2string(P, precision=8)}", flush=True)
    P_ref = Ps[-1]
    scale = np.max(np.abs(P_ref))
    for row, P in zip(rows, Ps):
        row["error_P"] = float(np.max(np.abs(P - P_ref)) / scale)
    sol, total = None, 0.0
    for n, m in plain_levels:
        t0 = time.perf_counter()
        sol = solve_spectral(shape, mat, 0.3, n_theta=n, n_phi=m, initial=sol, phi_stretch=1.0,
                             estimate=False)
        dt = time.perf_counter() - t0
        total += dt
        P, _ = _fields(sol, pts)
        rows.append({"map": "none", "n_theta": n, "n_phi": m, "unknowns": sol.info["unknowns"],
                     "seconds": dt, "cumulative_seconds": total,
                     "newton_iterations": sol.info["newton_iterations"],
                     "residual": sol.info["residual_norm"], "alpha": sol.info["normalisation_alpha"],
                     "P": P.tolist(), "error_P": float(np.max(np.abs(P - P_ref)) / scale)})
        print(f"nozzle {law} plain N={n:3d} M={m:3d} {dt:7.1f}s err {rows[-1]['error_P']:.2e}", flush=True)
    return rows


def bench_tilted(law, levels, tilt=8.0):
    """Fig. 6 cone (theta_w = 24, mu = 0.42, mu_w = 0.34) tilted by ``tilt``: error of
    ``v_r / v_phi`` at the wall point phi = 90 deg and of P, against the finest level."""
    mat = make_material(law, mu=0.42)
    g = gravity_vector(tilt)
    th = math.radians(24.0)
    X, Y = np.array([0.0]), np.array([math.tan(th) * (1 - 1e-9)])
    _, theta, phi = plane_to_sphere(X, Y)
    pts = CONE_PROBES * math.tan(th) / math.tan(math.radians(30.0))
    rows, vals, sol, total = [], [], None, 0.0
    for n, m in levels:
        t0 = time.perf_counter()
        sol = solve_spectral(Cone(24.0), mat, 0.34, g, n_theta=n, n_phi=m, initial=sol,
                             estimate=False)
        dt = time.perf_counter() - t0
        total += dt
        v = sol.evaluate(X, Y)["v"]
        v_r, _, v_phi = vector_to_spherical(v, theta, phi)[0]
        P, _ = _fields(sol, pts)
        vals.append((float(v_r / v_phi), P))
        rows.append({"tilt_deg": tilt, "n_theta": n, "n_phi": m, "unknowns": sol.info["unknowns"],
                     "seconds": dt, "cumulative_seconds": total,
                     "newton_iterations": sol.info["newton_iterations"],
                     "residual": sol.info["residual_norm"], "ratio": float(v_r / v_phi)})
        print(f"tilted {law} N={n:3d} M={m:3d} {dt:6.1f}s v_r/v_phi {v_r / v_phi:.8g}", flush=True)
    r_ref, P_ref = vals[-1]
    for row, (r, P) in zip(rows, vals):
        row["error_ratio"] = abs(r - r_ref) / abs(r_ref)
        row["error_P"] = float(np.max(np.abs(P - P_ref)) / np.max(np.abs(P_ref)))
    return rows


KEYS = ("P", "v", "wall_max")


def bench_accuracy(law, cone_ns, square_levels, reference=(32, 57)):
    """Estimate / true error on the cone (radial reference) and on the square."""
    mat = make_material(law, delta_deg=30.0)
    rows = []
    exact = solve_radial(mat, math.radians(30.0), 0.3)
    for n in cone_ns:
        t0 = time.perf_counter()
        sol = solve_spectral(Cone(30.0), mat, 0.3, n_theta=n)
        rows.append(_effectivity_row("cone", sol, exact, time.perf_counter() - t0, Cone(30.0)))
    shape, sols, sol = PNorm(30.0, 20), {}, None
    for n, m in sorted(set(square_levels) | {tuple(reference)}):
        t0 = time.perf_counter()
        sol = solve_spectral(shape, mat, 0.3, n_theta=n, n_phi=m, initial=sol,
                             estimate=(n, m) != tuple(reference))
        sols[n, m] = (sol, time.perf_counter() - t0)
    ref = sols[tuple(reference)][0]
    for level in square_levels:
        sol, dt = sols[tuple(level)]
        rows.append(_effectivity_row("square p = 20", sol, ref, dt, shape, reference))
    for r in rows:
        print(f"accuracy {law} {r['case']} {r['n_theta']},{r['n_phi']}: effectivity "
              + " ".join(f"{e:.2f}" for e in r["effectivity"]), flush=True)
    return rows


def _effectivity_row(case, sol, ref, seconds, shape, reference=None):
    from fem_hopper.spectral.accuracy import relative_differences

    true = relative_differences(sol, ref, wall_points=512, shape=shape)
    acc = sol.info["accuracy"]
    return {"case": case, "n_theta": sol.info["n_theta"], "n_phi": sol.info["n_phi"],
            "richer_grid": acc["richer_grid"], "reference": reference or "radial",
            "true": list(true), "estimate": [acc[k] for k in KEYS],
            "effectivity": [acc[k] / t for k, t in zip(KEYS, true)], "seconds": seconds}


def bench_adaptive(law, target=None):
    """The square p = 20 from scratch at the default (or given) target: every cycle."""
    from fem_hopper.spectral.options import DEFAULT_MAX_UNKNOWNS, DEFAULT_TARGET_ERROR

    target = DEFAULT_TARGET_ERROR if target is None else target
    t0 = time.perf_counter()
    sol = solve_spectral(PNorm(30.0, 20), make_material(law, delta_deg=30.0), 0.3, target_error=target)
    out = {"target": target, "max_unknowns": DEFAULT_MAX_UNKNOWNS, "seconds": time.perf_counter() - t0,
           "cycles": sol.info["cycles"], "accuracy": sol.info["accuracy"],
           "grid": [sol.info["n_theta"], sol.info["n_phi"]]}
    print(f"adaptive {law}: {json.dumps(out)}", flush=True)
    return out


def _machine():
    import scipy
    info = {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count()}
    from fem_hopper.spectral import linear

    info["lu"] = (f"MUMPS from {linear.MUMPS_MIN_UNKNOWNS} unknowns, else SuperLU" if linear.mumps_available()
                  else "SuperLU")
    # Debian's numpy links the generic libblas.so.3; the alternatives system says which.
    import glob
    links = sorted(glob.glob("/etc/alternatives/libblas.so.3*"))
    info["blas"] = os.path.realpath(links[0]) if links else "see numpy.show_config()"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return info


def _table(header, rows):
    """Markdown table from a header list and rows of cell strings."""
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + \
        ["| " + " | ".join(r) + " |" for r in rows]


def _level_cells(r, *extra):
    return [str(r["n_theta"]), str(r["n_phi"]), str(r["unknowns"]), *extra,
            str(r["newton_iterations"]), f"{r['residual']:.1e}", f"{r['alpha']:.1e}",
            f"{r['seconds']:.1f}", f"{r['cumulative_seconds']:.1f}"]


LEVEL_HEADER = ["N", "M", "unknowns"]
LEVEL_TAIL = ["Newton", "residual", "alpha", "seconds", "cumulative"]


def _machine_line(m, load):
    return (f"Machine: {m.get('cpu', m['processor'])}, {m['cpus']} cores, {m['platform']}; "
            f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']} ({m.get('lu', 'SuperLU')}; "
            "numpy BLAS: "
            f"{m.get('blas', '?')}); load {load} at the start (shared machine: times are upper "
            "bounds).")


def _markdown(result):
    where = result.get("section_machine", {})

    def machine(section):
        w = where.get(section, {"machine": result["machine"], "load": result.get("load", "?")})
        return ["", _machine_line(w["machine"], w["load"]), ""]

    out = ["# Spectral solver benchmark", "",
           "## Cone, theta_w = 30, delta = 30, mu_w = 0.3 (error against the radial solver)"]
    out += machine("cone")
    out += _table(["law", "N", "unknowns", "error P (rel.)", "error v", "residual", "seconds"],
                  [[law, str(r["n_theta"]), str(r["unknowns"]), f"{r['error_P']:.2e}", f"{r['error_v']:.2e}",
                    f"{r['residual']:.1e}", f"{r['seconds']:.2f}"]
                   for law, rows in result["cone"].items() for r in rows])
    out += ["", "## Square p = 20, theta_w = 30, delta = 30, mu_w = 0.3 "
            "(error against the finest row; grid sequencing, time per level)"]
    out += machine("square")
    out += _table(["law"] + LEVEL_HEADER + ["error P (rel.)", "error v"] + LEVEL_TAIL,
                  [[law] + _level_cells(r, f"{r['error_P']:.2e}", f"{r['error_v']:.2e}")
                   for law, rows in result["square"].items() for r in rows])
    out += ["", "(The last row of each law is the reference, so its error is 0 by construction; "
            "the errors are maxima over probe points, unlike the L2 norms of the accuracy "
            "section.)", ""]
    for law, hit in result["reaching_1e-6"].items():
        out.append(f"- {law}: first resolution with relative P error <= 1e-6 at the probes: "
                   f"N = {hit['n_theta']}, M = {hit['n_phi']} ({hit['unknowns']} unknowns)." if hit else
                   f"- {law}: no resolution below the reference reached 1e-6.")
    if result.get("accuracy"):
        out += ["", "## Error estimate: estimate / true error (effectivity)"]
        out += machine("accuracy")
        out += ["Estimate: difference to the solution on the richer grid (N + 3, M + max(12, M/4)) "
                "(`fem_hopper/spectral/accuracy.py`).  True error: relative L2 over the cross-section "
                "of P and v, relative error of the peak wall normal stress (512 wall samples), against "
                "the radial solution (cone) or the (32, 57) solution (square).  Seconds: the solve "
                "and its estimate.", ""]
        out += _table(["law", "case", "N", "M", "richer grid", "true P", "true v", "true wall",
                       "eff. P", "eff. v", "eff. wall", "seconds"],
                      [[law, r["case"], str(r["n_theta"]), str(r["n_phi"]), str(tuple(r["richer_grid"])),
                        *(f"{x:.2e}" for x in r["true"]), *(f"{x:.2f}" for x in r["effectivity"]),
                        f"{r['seconds']:.1f}"]
                       for law, rows in result["accuracy"].items() for r in rows])
        out += ["", "The (32, 57) reference is itself within about 1e-7 in P and v and 1e-5 in the "
                "MN peak wall stress of the converged solution (continue the square table and the "
                "adaptive rows below): at most 2 % of the true errors above."]
    if result.get("adaptive"):
        out += ["", "## Adaptive grid: the square p = 20 at spectral.target_error, from scratch"]
        out += machine("adaptive")
        rows = []
        for law, a in result["adaptive"].items():
            for k, c in enumerate(a["cycles"]):
                e = c["estimate"]
                rows.append([law, str(k + 1), str(c["n_theta"]), str(c["n_phi"]), str(c["unknowns"]),
                             str(tuple(c["richer_grid"])), f"{e['P']:.1e}", f"{e['v']:.1e}",
                             f"{e['wall_max']:.1e}", f"{c['seconds']:.1f}"])
        out += _table(["law", "cycle", "N", "M", "unknowns", "richer grid", "est. P", "est. v",
                       "est. wall", "seconds"], rows)
        out.append("")
        for law, a in result["adaptive"].items():
            acc = a["accuracy"]
            out.append(f"- {law}: target {a['target']:g}, budget {a['max_unknowns']} unknowns: "
                       + ("resolved" if acc["resolved"] else f"NOT resolved ({acc.get('stopped')})")
                       + f" at N = {a['grid'][0]}, M = {a['grid'][1]} in {a['seconds']:.1f} s.")
    if result.get("nozzle"):
        out += ["", "## Nozzle, theta_w = 30, delta = 30, mu_w = 0.3 (error against the finest "
                "row with the tangent-point map; grid sequencing, time per level)"]
        out += machine("nozzle")
        out += _table(["law", "azimuth map"] + LEVEL_HEADER + ["error P (rel.)"] + LEVEL_TAIL,
                      [[law, r["map"]] + _level_cells(r, f"{r['error_P']:.2e}")
                       for law, rows in result["nozzle"].items() for r in rows])
        out += ["", "M counts Fourier nodes over the full period (mirror reduction: (M+1)/2 "
                "columns).  'tangent': SegmentMap flat at the four tangent points (phi' = 0 "
                "there); 'none': plain equispaced Fourier."]
    if result.get("tilted"):
        out += ["", "## Tilted cone (Fig. 6), theta_w = 24, mu = 0.42, mu_w = 0.34 (error against "
                "the finest row; grid sequencing)"]
        out += machine("tilted")
        out += _table(["law", "tilt", "N", "M", "unknowns", "v_r/v_phi at phi = 90", "error ratio (rel.)",
                       "error P (rel.)", "Newton", "seconds"],
                      [[law, f"{r['tilt_deg']:g}", str(r["n_theta"]), str(r["n_phi"]), str(r["unknowns"]),
                        f"{r['ratio']:.6g}", f"{r['error_ratio']:.1e}", f"{r['error_P']:.1e}",
                        str(r["newton_iterations"]), f"{r['seconds']:.1f}"]
                       for law, rows in result["tilted"].items() for r in rows])
    out.append("")
    from fem_hopper.spectral.scene import DEFAULT_WALL_STRETCH
    out.append("M counts Fourier nodes over the quarter period for the square (rotation + mirror "
               "reduction, so (M+1)/2 columns carry unknowns); nodes clustered at the corners by the "
               f"azimuth map with kappa = {result['square'][next(iter(result['square']))][0]['phi_stretch']} "
               f"and along the wall by the polar map with gamma = {DEFAULT_WALL_STRETCH}.")
    return "\n".join(out) + "\n"


def rewrite_markdown():
    """Regenerate ``spectral.md`` from ``spectral.json`` (no solving)."""
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "results", "spectral.json")) as f:
        result = json.load(f)
    with open(os.path.join(here, "results", "spectral.md"), "w") as f:
        f.write(_markdown(result))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes only (a smoke run)")
    ap.add_argument("--laws", default="vm,mn")
    ap.add_argument("--markdown-only", action="store_true", help="rewrite the .md from the .json")
    ap.add_argument("--only", default="cone,square,nozzle,tilted,accuracy,adaptive",
                    help="comma-separated sections to (re)run; the others are kept from the .json")
    args = ap.parse_args()
    if args.markdown_only:
        rewrite_markdown()
        return
    laws = args.laws.split(",")
    if args.quick:
        ns, levels = [8, 12, 16], [(8, 11), (11, 17), (14, 23)]
        nozzle_levels, plain_levels = [(10, 21), (14, 29), (18, 41)], [(14, 29)]
        tilted_levels = [(10, 11), (14, 17), (18, 25)]
        accuracy_levels, accuracy_reference = [(11, 17), (14, 23)], (23, 41)
    else:
        ns = [6, 8, 10, 12, 14, 16, 20, 24, 28]
        levels = [(11, 17), (14, 23), (20, 33), (26, 45), (32, 57)]
        nozzle_levels = [(14, 29), (18, 41), (22, 57), (26, 69), (30, 81)]
        plain_levels = [(14, 29), (18, 41), (22, 57)]
        tilted_levels = [(10, 11), (14, 17), (18, 25), (22, 33), (26, 45)]
        accuracy_levels, accuracy_reference = [(11, 17), (14, 23), (20, 33)], (32, 57)
    here = os.path.dirname(os.path.abspath(__file__))
    suffix = "_quick" if args.quick else ""
    path = os.path.join(here, "results", f"spectral{suffix}.json")
    result = {"cone": {}, "square": {}, "reaching_1e-6": {}, "nozzle": {}, "tilted": {},
              "accuracy": {}, "adaptive": {}}
    if os.path.exists(path):
        with open(path) as f:
            result.update(json.load(f))
    result.pop("default_solve", None)  # the default grid is now adaptive (section "adaptive")
    sections = ("cone", "square", "nozzle", "tilted", "accuracy", "adaptive")
    # Sections kept from an earlier run keep that run's machine and load.
    where = result.setdefault("section_machine", {})
    for name in sections:
        if result.get(name) and name not in where and "machine" in result:
            where[name] = {"machine": result["machine"], "load": result.get("load", "?")}
    result["machine"] = _machine()
    result["load"] = f"{os.getloadavg()[0]:.1f}"
    only = set(args.only.split(","))
    for name in sections:
        if name in only:
            where[name] = {"machine": result["machine"], "load": result["load"]}
    for law in laws if "cone" in only else ():
        result["cone"][law] = bench_cone(law, ns)
    for law in laws if "nozzle" in only else ():
        result["nozzle"][law] = bench_nozzle(law, nozzle_levels, plain_levels)
        _save(path, suffix, here, result)
    for law in laws if "tilted" in only else ():
        result["tilted"][law] = bench_tilted(law, tilted_levels)
        _save(path, suffix, here, result)
    for law in laws if "square" in only else ():
        rows = bench_square(law, levels)
        result["square"][law] = rows
        result["reaching_1e-6"][law] = next((r for r in rows[:-1] if r["error_P"] <= 1e-6), None)
        _save(path, suffix, here, result)
    for law in laws if "accuracy" in only else ():
        result["accuracy"][law] = bench_accuracy(law, [6, 8, 10, 12], accuracy_levels, accuracy_reference)
        _save(path, suffix, here, result)
    for law in laws if "adaptive" in only else ():
        result["adaptive"][law] = bench_adaptive(law, 1e-4 if args.quick else None)
        _save(path, suffix, here, result)
    _save(path, suffix, here, result)
    print(_markdown(result))


def _save(path, suffix, here, result):
    os.makedirs(os.path.join(here, "results"), exist_ok=True)
    with open(path, "w") as f:
        json.dump(result, f, indent=1)
    with open(os.path.join(here, "results", f"spectral{suffix}.md"), "w") as f:
        f.write(_markdown(result))


if __name__ == "__main__":
    main()
