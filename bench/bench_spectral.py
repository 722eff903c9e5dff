"""Benchmark of the Chebyshev-Fourier solver: wall time against error, both laws.

Run from the project root:  ``python3 bench/bench_spectral.py [--quick]``

* Cone (theta_w = 30, delta = 30, mu_w = 0.3): error of the spectral solution against
  the independent radial solver, max over probes of |P - P_radial| / P_radial(0) and
  of |v - v_radial|, for growing N.
* Square p = 20 (the paper's Fig. 3 case): error against the finest resolution of the
  sequence, relative max over probes, for growing (N, M).  The sequence is solved by
  grid sequencing (each level starts from the previous one; "seconds" is that level's
  own time, "cumulative" the total so far); the smallest resolution reaching 1e-6 is
  reported, and the default resolution is also timed as a solve from scratch (radial
  guess, continuation in p on the half-size grid, then the full grid).

* Nozzle (theta_w = 30, delta = 30, mu_w = 0.3): grid-sequenced levels with the
  azimuth map flat at the four tangent points, error against the finest; plain Fourier
  rows against the same reference.
* Tilted cone of Fig. 6 (theta_w = 24, mu = 0.42, mu_w = 0.34, tilt 8 deg): error of
  ``v_r / v_phi`` at the wall point phi = 90 deg and of P against the finest level.

``--only nozzle,tilted`` reruns some sections and keeps the others from the .json.
Writes ``bench/results/spectral.json`` and ``bench/results/spectral.md`` (results of
earlier runs for other laws are kept, so ``--laws vm`` and ``--laws mn`` can run apart).
"""

import argparse
import json
import math
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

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
        sol = solve_spectral(Cone(30.0), mat, 0.3, n_theta=n)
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
        sol = solve_spectral(shape, mat, 0.3, n_theta=n, n_phi=m, initial=sol)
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
        sol = solve_spectral(shape, mat, 0.3, n_theta=n, n_phi=m, initial=sol)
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
        sol = solve_spectral(shape, mat, 0.3, n_theta=n, n_phi=m, initial=sol, phi_stretch=1.0)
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
        sol = solve_spectral(Cone(24.0), mat, 0.34, g, n_theta=n, n_phi=m, initial=sol)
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


def _machine():
    import scipy
    info = {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count()}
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


def _markdown(result):
    m = result["machine"]
    out = ["# Spectral solver benchmark", "",
           f"Machine: {m.get('cpu', m['processor'])}, {m['cpus']} cores, {m['platform']}; "
           f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']} (SuperLU; numpy BLAS: {m.get('blas', '?')}).", "",
           "## Cone, theta_w = 30, delta = 30, mu_w = 0.3 (error against the radial solver)", "",
           "| law | N | unknowns | error P (rel.) | error v | residual | seconds |",
           "|---|---|---|---|---|---|---|"]
    for law, rows in result["cone"].items():
        for r in rows:
            out.append(f"| {law} | {r['n_theta']} | {r['unknowns']} | {r['error_P']:.2e} | "
                       f"{r['error_v']:.2e} | {r['residual']:.1e} | {r['seconds']:.2f} |")
    out += ["", "## Square p = 20, theta_w = 30, delta = 30, mu_w = 0.3 "
            "(error against the finest row; grid sequencing, time per level)", "",
            "| law | N | M | unknowns | error P (rel.) | error v | Newton | residual | alpha | seconds | cumulative |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for law, rows in result["square"].items():
        for r in rows:
            out.append(f"| {law} | {r['n_theta']} | {r['n_phi']} | {r['unknowns']} | {r['error_P']:.2e} | "
                       f"{r['error_v']:.2e} | {r['newton_iterations']} | {r['residual']:.1e} | "
                       f"{r['alpha']:.1e} | {r['seconds']:.1f} | {r['cumulative_seconds']:.1f} |")
    out.append("")
    out.append("(The last row of each law is the reference, so its error is 0 by construction.)")
    out.append("")
    for law, hit in result["reaching_1e-6"].items():
        if hit:
            out.append(f"- {law}: first resolution with relative P error <= 1e-6: N = {hit['n_theta']}, "
                       f"M = {hit['n_phi']} ({hit['unknowns']} unknowns), {hit['seconds']:.1f} s from the "
                       f"previous level, {hit['cumulative_seconds']:.1f} s for the whole sequence.")
        else:
            out.append(f"- {law}: no resolution below the reference reached 1e-6.")
    for law, d in result.get("default_solve", {}).items():
        out.append(f"- {law}: default resolution N = {d['n_theta']}, M = {d['n_phi']} solved from scratch "
                   f"in {d['seconds']:.1f} s (relative P error {d['error_P']:.2e}); path "
                   f"{json.dumps(d['continuation'])}.")
    if result.get("nozzle"):
        out += ["", "## Nozzle, theta_w = 30, delta = 30, mu_w = 0.3 (error against the finest "
                "row with the tangent-point map; grid sequencing, time per level)", "",
                "| law | azimuth map | N | M | unknowns | error P (rel.) | Newton | residual | alpha | seconds | cumulative |",
                "|---|---|---|---|---|---|---|---|---|---|---|"]
        for law, rows in result["nozzle"].items():
            for r in rows:
                out.append(f"| {law} | {r['map']} | {r['n_theta']} | {r['n_phi']} | {r['unknowns']} | "
                           f"{r['error_P']:.2e} | {r['newton_iterations']} | {r['residual']:.1e} | "
                           f"{r['alpha']:.1e} | {r['seconds']:.1f} | {r['cumulative_seconds']:.1f} |")
        out += ["", "M counts Fourier nodes over the full period (mirror reduction: (M+1)/2 "
                "columns).  'tangent': SegmentMap flat at the four tangent points (phi' = 0 "
                "there); 'none': plain equispaced Fourier."]
    if result.get("tilted"):
        out += ["", "## Tilted cone (Fig. 6), theta_w = 24, mu = 0.42, mu_w = 0.34 (error against "
                "the finest row; grid sequencing)", "",
                "| law | tilt | N | M | unknowns | v_r/v_phi at phi = 90 | error ratio (rel.) | error P (rel.) | Newton | seconds |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for law, rows in result["tilted"].items():
            for r in rows:
                out.append(f"| {law} | {r['tilt_deg']:g} | {r['n_theta']} | {r['n_phi']} | {r['unknowns']} | "
                           f"{r['ratio']:.6g} | {r['error_ratio']:.1e} | {r['error_P']:.1e} | "
                           f"{r['newton_iterations']} | {r['seconds']:.1f} |")
    out.append("")
    from fem_hopper.spectral.solver import DEFAULT_WALL_STRETCH
    out.append("M counts Fourier nodes over the quarter period (rotation + mirror reduction, "
               "so (M+1)/2 columns carry unknowns); nodes clustered at the corners by the "
               f"azimuth map with kappa = {result['square'][next(iter(result['square']))][0]['phi_stretch']} "
               f"and along the wall by the polar map with gamma = {DEFAULT_WALL_STRETCH}.  "
               f"The machine was shared with other jobs (load {result.get('load', '?')} on 2 cores at the "
               "start): times are upper bounds.")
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
    ap.add_argument("--no-default", action="store_true", help="skip the from-scratch default solve")
    ap.add_argument("--markdown-only", action="store_true", help="rewrite the .md from the .json")
    ap.add_argument("--only", default="cone,square,nozzle,tilted",
                    help="comma-separated sections to (re)run; the others are kept from the .json")
    args = ap.parse_args()
    if args.markdown_only:
        rewrite_markdown()
        return
    laws = args.laws.split(",")
    if args.quick:
        ns, levels = [8, 12, 16], [(8, 11), (11, 17), (14, 23)]
    else:
        ns = [6, 8, 10, 12, 14, 16, 20, 24, 28]
        levels = [(11, 17), (14, 23), (20, 33), (26, 45), (32, 57)]
    here = os.path.dirname(os.path.abspath(__file__))
    suffix = "_quick" if args.quick else ""
    path = os.path.join(here, "results", f"spectral{suffix}.json")
    result = {"cone": {}, "square": {}, "reaching_1e-6": {}, "default_solve": {}, "nozzle": {},
              "tilted": {}}
    if os.path.exists(path):
        with open(path) as f:
            result.update(json.load(f))
    result["machine"] = _machine()
    result["load"] = f"{os.getloadavg()[0]:.1f}"
    only = set(args.only.split(","))
    if args.quick:
        nozzle_levels, plain_levels = [(10, 21), (14, 29), (18, 41)], [(14, 29)]
        tilted_levels = [(10, 11), (14, 17), (18, 25)]
    else:
        nozzle_levels = [(14, 29), (18, 41), (22, 57), (26, 69), (30, 81)]
        plain_levels = [(14, 29), (18, 41), (22, 57)]
        tilted_levels = [(10, 11), (14, 17), (18, 25), (22, 33), (26, 45)]
    for law in laws if "cone" in only else ():
        result["cone"][law] = bench_cone(law, ns)
    for law in laws if "nozzle" in only else ():
        result["nozzle"][law] = bench_nozzle(law, nozzle_levels, plain_levels)
        _save(path, suffix, here, result)
    for law in laws if "tilted" in only else ():
        result["tilted"][law] = bench_tilted(law, tilted_levels)
        _save(path, suffix, here, result)
    from fem_hopper.spectral.options import OPTIONS
    n_def, m_def = OPTIONS["n_theta"].default, OPTIONS["n_phi"].default
    for law in laws if "square" in only else ():
        rows = bench_square(law, levels)
        result["square"][law] = rows
        hit = next((r for r in rows[:-1] if r["error_P"] <= 1e-6), None)
        result["reaching_1e-6"][law] = hit
        if not args.no_default and not args.quick:
            mat = make_material(law, delta_deg=30.0)
            t0 = time.perf_counter()
            sol = solve_spectral(PNorm(30.0, 20), mat, 0.3, n_theta=n_def, n_phi=m_def)
            dt = time.perf_counter() - t0
            P, _ = _fields(sol, PROBES)
            P_ref = np.array(rows[-1]["P"])
            result["default_solve"][law] = {
                "n_theta": n_def, "n_phi": m_def, "seconds": dt,
                "error_P": float(np.max(np.abs(P - P_ref)) / np.max(np.abs(P_ref))),
                "continuation": sol.info["continuation"]}
            print(f"default {law}: {dt:.1f}s, error {result['default_solve'][law]['error_P']:.2e}", flush=True)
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
