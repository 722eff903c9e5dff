"""Benchmark: is the FE solver's stated accuracy true, and what does it cost?

Run from the project root:  ``.venv/bin/python bench/bench_accuracy.py [--cases square,cone,cone4,slot,lshape]``

* ``square``: the paper's p = 20 square (theta_w = 30, delta = 30, mu_w = 0.3), both
  laws, default adaptive run (``fe.target_error = 1e-4``, ``fe.wall_target_error =
  1e-3``) with the 73 probes as its probes (each held to the target, as a scene's
  ``output.probes``; ``--no-probe-targets``: the L2 targets alone) against the spectral
  solution at ``--spectral N,M``: worst relative P and
  worst v difference over 73 probes, relative difference of the peak wall stress
  (each located between wall samples, ``post.peak_wall_normal_stress``).
* ``square50``: the same at p = 50 (the issue's "default FE 11 % low at the wall peak"),
  against the spectral solution at ``--spectral50 N,M``; not in the default ``--cases``.
* ``cone``: MN cone, ``fe.target_error = 1e-6`` as a scene runs it (the degree the
  solver chooses for that target on a round wall, P4; or ``--degree``): true relative L2
  errors against the radial solution beside the estimate.
* ``cone4``: the same at ``fe.degree = 4`` (P4 fields on cubic geometry, a P5 estimate):
  the issue's cone row, met at that degree (``--degree`` does not change it).
* ``slot``: the 4:1 slot outline (``meshes/slot.csv``, 600 x 150 mm at 500 mm), default
  run, against a run with a 10x smaller target.
* ``lshape``: ``meshes/l_shape.dxf``, default run, against a run with a 4x smaller
  target (a "4x finer" solution in the error measure).

Writes ``bench/results/accuracy.json`` and ``bench/results/accuracy.md`` with the
machine and the versions.
"""

import argparse
import json
import logging
import math
import os
import platform
import time

import numpy as np

logging.disable(logging.INFO)

from fem_hopper import post, progress  # noqa: E402
from fem_hopper.fem import solve_fe  # noqa: E402
from fem_hopper.geometry.shapes import PNorm  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import solve_radial  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")


def _probes(boundary, rho):
    phi = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    pts = [(0.0, 0.0)]
    for frac in (0.3, 0.6, 0.8):
        r = frac * rho(phi)
        pts += list(zip(r * np.cos(phi), r * np.sin(phi)))
    return np.array(pts)


def _compare(sol, ref, pts, boundary):
    f, e = sol.evaluate(pts[:, 0], pts[:, 1]), ref.evaluate(pts[:, 0], pts[:, 1])
    P, P_ref = (np.trace(a["T"], axis1=-2, axis2=-1) / 3 for a in (f, e))
    w, w_ref = (post.peak_wall_normal_stress(s, boundary)["value"] for s in (sol, ref))
    return {"P_rel": float(np.max(np.abs(P / P_ref - 1))),
            "v_diff": float(np.max(np.abs(f["v"] - e["v"]))),
            "wall_max_rel": float(abs(w / w_ref - 1))}


def _row(case, sol, truth, seconds, cpu_seconds=None):
    i = sol.info
    return {"case": case, "dofs": i["dofs"], "cycles": len(i["cycles"]),
            "solve_seconds": i["solve_seconds"], "estimate_seconds": i["estimate_seconds"],
            "total_seconds": seconds, "cpu_seconds": cpu_seconds,
            "cycle_table": [{k: c.get(k) for k in ("cells", "dofs", "h_min", "estimate", "seconds",
                                                   "estimate_seconds")} for c in i["cycles"]],
            "estimate": {k: i["accuracy"][k] for k in ("P", "v", "wall_max", "probe_max")
                         if k in i["accuracy"]},
            "resolved": i["accuracy"]["resolved"], "true": truth}


def square(spectral_nm, p=20, laws=("vm", "mn"), probe_targets=True, degree=None):
    from fem_hopper.spectral import solve_spectral

    shape = PNorm(30.0, p)
    pts = _probes(shape, shape.rho)
    rows = []
    for law in laws:
        mat = make_material(law, 30.0)
        ref = solve_spectral(shape, mat, 0.3, np.array([0.0, 0.0, -1.0]),
                             n_theta=spectral_nm[0], n_phi=spectral_nm[1])
        t0, c0 = time.perf_counter(), time.process_time()
        # the 73 probes are the run's probes, as `output.probes` of a scene: each is held
        # to the target (its own P(k+1) estimate), as the "at every probe" asks
        sol = solve_fe(shape, mat, 0.3, symmetry="auto", target_error=1e-4, wall_target_error=1e-3,
                       probes=pts if probe_targets else None, **_degree(degree))
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
        case = (f"square p={p} {law}" + ("" if degree is None else f" P{degree}")
                + ("" if probe_targets else " (L2 targets only)"))
        rows.append(_row(case, sol, _compare(sol, ref, pts, shape), seconds, cpu))
    return rows


def _degree(degree):
    return {} if degree is None else {"degree": int(degree)}


def cone(degree=None):
    """The MN cone at ``fe.target_error = 1e-6`` as a scene runs it: without ``degree``
    the degree the solver chooses for the target (``fem/options.py``, chosen_degree)."""
    from fem_hopper.scene import scene_from_dict
    from fem_hopper.solve import solve

    mat = make_material("mn", 30.0)
    scene = scene_from_dict({"hopper": {"shape": "cone", "theta_w_deg": 30.0},
                             "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3},
                             "solver": {"method": "fe", "quiet": True},
                             "fe": {"target_error": 1e-6, "wall_target_error": 1e-5, **_degree(degree)}})
    t0, c0 = time.perf_counter(), time.process_time()
    sol = solve(scene)
    cpu = time.process_time() - c0
    exact = solve_radial(mat, math.radians(30.0), 0.3)
    eP, ev = sol.errors_against(lambda X, Y: exact.evaluate(X, Y, clamp=True))
    return [_row("cone mn target 1e-6" + ("" if degree is None else f" P{degree}"), sol, {"P_l2": float(eP), "v_l2": float(ev)},
                 time.perf_counter() - t0, cpu)]


def _outline_case(name, file, degree=None):
    from fem_hopper.scene import scene_from_dict

    def scene(**fe):
        return scene_from_dict({
            "hopper": {"shape": "outline", "file": f"meshes/{file}", "units": "mm", "height": 500},
            "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3},
            "solver": {"method": "fe"}, "fe": dict(fe, **_degree(degree))}, base_dir=ROOT)

    from fem_hopper.fem import solve_scene

    t0, c0 = time.perf_counter(), time.process_time()
    sol = solve_scene(scene())
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    fine = solve_scene(scene(target_error=2.5e-5, wall_target_error=2.5e-4))
    outline = scene().outline()
    poly = outline.polygon()
    rng = np.random.default_rng(3)
    cand = rng.uniform(poly.min(axis=0), poly.max(axis=0), size=(2000, 2))
    # probes a little inside: 0.97 of the way from the axis keeps them off the wall
    cand = cand[outline.contains(cand[:, 0], cand[:, 1])
                & outline.contains(cand[:, 0] / 0.97, cand[:, 1] / 0.97)]
    pts = np.vstack([[0.0, 0.0], cand[:60]])
    return [_row(name, sol, _compare(sol, fine, pts, outline), seconds, cpu)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="square,cone,cone4,slot,lshape")
    ap.add_argument("--spectral", default="30,57", help="spectral reference N,M for the square")
    ap.add_argument("--spectral50", default="34,121", help="spectral reference N,M for p = 50")
    ap.add_argument("--degree", type=int, default=None,
                    help="FE degree of every case (default: the package's fe.degree)")
    ap.add_argument("--output", default="accuracy",
                    help="name of the result files in bench/results (NAME plus .md and .json)")
    ap.add_argument("--no-probe-targets", action="store_true",
                    help="the squares without their probes as targets (the L2 targets alone)")
    args = ap.parse_args()
    progress.set_quiet(True)
    cases = args.cases.split(",")
    rows = []
    if "square" in cases:
        rows += square(tuple(int(x) for x in args.spectral.split(",")),
                       probe_targets=not args.no_probe_targets, degree=args.degree)
    if "square50" in cases:
        rows += square(tuple(int(x) for x in args.spectral50.split(",")), p=50,
                       probe_targets=not args.no_probe_targets, degree=args.degree)
    if "cone" in cases:
        rows += cone(args.degree)
    if "cone4" in cases:
        rows += cone(4)
    if "slot" in cases:
        rows += _outline_case("slot 4:1 (slot.csv)", "slot.csv", args.degree)
    if "lshape" in cases:
        rows += _outline_case("L-shape (l_shape.dxf)", "l_shape.dxf", args.degree)
    import dolfinx

    meta = {"machine": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "dolfinx": dolfinx.__version__, "numpy": np.__version__,
            "date": time.strftime("%Y-%m-%d %H:%M"), "load_average": os.getloadavg()}
    os.makedirs(RESULTS, exist_ok=True)
    with open(os.path.join(RESULTS, args.output + ".json"), "w") as f:
        json.dump({"meta": meta, "rows": rows}, f, indent=1)
    lines = ["# FE accuracy: estimate against truth, and cost", "",
             f"Machine: {meta['machine']}, {meta['cpus']} cores, load {meta['load_average'][0]:.1f}; "
             f"dolfinx {meta['dolfinx']}, numpy {meta['numpy']}; {meta['date']}.", "",
             "| case | dofs | cycles | est P | est v | est wall | est probes | true | resolved | solve s "
             "| total s | CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        e = r["estimate"]
        true = ", ".join(f"{k} {v:.2g}" for k, v in r["true"].items())
        lines.append(f"| {r['case']} | {r['dofs']} | {r['cycles']} | {e['P']:.2g} | {e['v']:.2g} | "
                     f"{e['wall_max']:.2g} | "
                     + (f"{e['probe_max']:.2g}" if "probe_max" in e else "-")
                     + f" | {true} | {r['resolved']} | {r['solve_seconds']:.1f} | "
                     f"{r['total_seconds']:.1f} | "
                     + ("-" if r.get("cpu_seconds") is None else f"{r['cpu_seconds']:.1f}") + " |")
    with open(os.path.join(RESULTS, args.output + ".md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
