"""Benchmark: sharp corners with wall friction, and the same corners rounded (``hopper.corner_radius``).

Run from the project root:  ``.venv/bin/python bench/bench_corner_fillet.py [--quick]``
(about 6 minutes; ``--quick`` skips the uniform-refinement study, about 1 minute).

The chamfered square (``meshes/chamfered_square.dxf``: 400 mm with 60 mm chamfers, eight
135 deg corners off the section's mirror lines, 500 mm above the apex), Matsuoka-Nakai,
``delta = 30 deg``, FE P2, in process:

1. *Uniform refinement, sharp corners* (``fe.target_error = 0``): the relative L2 error
   of P and v against a P3 solution on ``h = 0.0075`` for P2 on ``h = 0.06, 0.03,
   0.015``, at ``mu_w = 0.3`` and (the control) ``mu_w = 0``, with each run's own
   estimate.  Does the discrete solution converge at the corners?
2. *The fields near a corner*: P on circles of radius 0.01, 0.005, 0.002 (plane
   ``x3 = 1``; x 500 mm in the drawing) about the corner (0.4, 0.28), over its 135 deg
   wedge, for ``fe.corner_size = 0.002`` and ``0.0005`` (``h = 0.03``): the largest
   relative difference between the two.
3. *Adaptive runs* at the hard-cases grid's settings (P2, ``target_error = 3e-3``,
   ``wall_target_error = 3e-2``, ``max_dofs = 30000``): sharp, and rounded with radii
   20, 10, 5 and 3 mm; outcome, cycles, the last estimate, seconds, flow rate and P at
   the axis.

4. *A regular octagon* (``--octagon``: the same 135 deg corners, but on the section's
   mirror lines; apothem 200 mm at 500 mm, a CSV written to a temporary folder):
   uniform P2 on ``h = 0.06, 0.03`` against P3 on ``h = 0.015``, ``mu_w = 0.3``.

Results: ``bench/results/corner_fillet.md`` and ``.json`` (``--octagon`` alone adds its
section to the recorded results).
"""

import argparse
import json
import os
import platform
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

CORNER = (0.4, 0.28)
WEDGE_DEG = np.linspace(137.0, 268.0, 9)  # inside the corner's 135 deg wedge
GRID_FE = {"degree": 2, "target_error": 3e-3, "wall_target_error": 3e-2, "max_dofs": 30000}
RADII_MM = (20.0, 10.0, 5.0, 3.0)


def outline_scene(mu_w, fe, corner_radius=None, file="meshes/chamfered_square.dxf"):
    """The benches' outline scene: MN, delta = 30 deg, the drawing in mm at 500 mm."""
    from fem_hopper.scene import scene_from_dict

    hopper = {"shape": "outline", "file": file, "units": "mm", "height": 500.0}
    if corner_radius is not None:
        hopper["corner_radius"] = corner_radius
    return scene_from_dict({"hopper": hopper,
                            "material": {"model": "mn", "delta_deg": 30.0, "mu_w": mu_w},
                            "solver": {"method": "fe", "quiet": True}, "fe": fe}, base_dir=ROOT)


def solve(mu_w, fe, corner_radius=None, file="meshes/chamfered_square.dxf"):
    from fem_hopper.fem import solve_scene

    scene = outline_scene(mu_w, fe, corner_radius, file)
    t = time.perf_counter()
    sol = solve_scene(scene)
    return sol, time.perf_counter() - t


def _P(fields):
    return np.trace(fields["T"], axis1=-2, axis2=-1) / 3


def ladder(mu_w, reference_h, mesh_sizes, file="meshes/chamfered_square.dxf"):
    """P2 on ``mesh_sizes`` against P3 on ``reference_h``: relative L2 errors and estimates."""
    reference, t_ref = solve(mu_w, {"target_error": 0, "degree": 3, "mesh_size": reference_h},
                             file=file)
    rows = []
    for h in mesh_sizes:
        sol, t = solve(mu_w, {"target_error": 0, "degree": 2, "mesh_size": h}, file=file)
        e_P, e_v = sol.errors_against(reference.evaluate)
        acc = sol.info["accuracy"]
        rows.append({"h": h, "cells": sol.info["cells"], "error_P": e_P, "error_v": e_v,
                     "estimate_P": acc["P"], "estimate_v": acc["v"], "seconds": t})
        print(f"mu_w {mu_w} h {h}: P {e_P:.2e} (est {acc['P']:.2e})", flush=True)
    return {"mu_w": mu_w, "reference_seconds": t_ref, "reference_estimate_P":
            reference.info["accuracy"]["P"], "rows": rows}


def near_corner():
    out = {}
    angles = np.radians(WEDGE_DEG)
    for corner_size in (0.002, 0.0005):
        sol, t = solve(0.3, {"target_error": 0, "degree": 2, "mesh_size": 0.03,
                             "corner_size": corner_size})
        out[corner_size] = {rho: _P(sol.evaluate(CORNER[0] + rho * np.cos(angles),
                                                 CORNER[1] + rho * np.sin(angles))).tolist()
                            for rho in (0.01, 0.005, 0.002)}
        print(f"corner_size {corner_size}: {t:.1f} s", flush=True)
    diff = {rho: float(np.max(np.abs(np.array(out[0.0005][rho]) / np.array(out[0.002][rho]) - 1)))
            for rho in (0.01, 0.005, 0.002)}
    return {"P": {str(k): {str(r): v for r, v in d.items()} for k, d in out.items()},
            "largest_relative_difference": {str(r): d for r, d in diff.items()}}


def adaptive():
    rows = []
    for radius in (None,) + RADII_MM:
        sol, t = solve(0.3, dict(GRID_FE), radius)
        acc = sol.info["accuracy"]
        rows.append({"corner_radius_mm": radius, "resolved": bool(acc["resolved"]),
                     "cycles": [c["cells"] for c in sol.info["cycles"]],
                     "P": acc["P"], "v": acc["v"], "wall_max": acc["wall_max"],
                     "seconds": t, "flow_rate": sol.flow_rate(),
                     "P_axis": float(_P(sol.evaluate(0.0, 0.0))),
                     "stopped": acc.get("stopped", "")})
        print(f"radius {radius}: resolved {acc['resolved']} in {t:.1f} s", flush=True)
    return rows


def octagon():
    import tempfile

    radius = 200.0 / np.cos(np.pi / 8)  # apothem 200 mm, the chamfered square's half-side
    angles = np.pi / 8 + np.arange(8) * np.pi / 4
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "octagon.csv")
        np.savetxt(path, np.column_stack([radius * np.cos(angles), radius * np.sin(angles)]),
                   delimiter=",")
        return ladder(0.3, 0.015, (0.06, 0.03), file=path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the uniform-refinement study")
    ap.add_argument("--octagon", action="store_true",
                    help="only the octagon study, added to the recorded results")
    ap.add_argument("--render", action="store_true",
                    help="only rewrite the table from bench/results/corner_fillet.json")
    args = ap.parse_args()
    base = os.path.join(ROOT, "bench", "results", "corner_fillet")
    if args.render or args.octagon:
        with open(base + ".json") as f:
            results = json.load(f)
        if args.octagon:
            import dolfinx

            results["octagon"] = octagon()
            results["octagon"]["run"] = (
                f"`--octagon`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; load "
                f"{os.getloadavg()[0]:.1f}; dolfinx {dolfinx.__version__}")
            with open(base + ".json", "w") as f:
                json.dump(results, f, indent=1)
        render(results, base)
        return
    import dolfinx

    sizes = (0.06, 0.03, 0.015)
    results = {"uniform": [] if args.quick else [ladder(0.3, 0.0075, sizes), ladder(0.0, 0.0075, sizes)],
               "near_corner": near_corner(), "adaptive": adaptive()}
    results["run"] = (f"`bench/bench_corner_fillet.py{' --quick' if args.quick else ''}`, "
                      f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {platform.platform()}, "
                      f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}; dolfinx "
                      f"{dolfinx.__version__}, numpy {np.__version__}.")
    with open(base + ".json", "w") as f:
        json.dump(results, f, indent=1)
    render(results, base)


def render(results, base):
    stamp = results["run"]
    lines = ["# Sharp corners with wall friction, and rounded ones (`hopper.corner_radius`)", "",
             stamp, "", "The chamfered square (`meshes/chamfered_square.dxf`, eight 135 deg corners "
             "off its mirror lines), Matsuoka-Nakai, delta = 30 deg, FE P2.", ""]
    if results["uniform"]:
        lines += ["## 1. Uniform refinement, sharp corners", "",
                  "Relative L2 errors against P3 on h = 0.0075 (`fe.target_error = 0`).", "",
                  "| mu_w | h | cells | error P | estimate P | error v | estimate v | s |",
                  "|---|---|---|---|---|---|---|---|"]
        for study in results["uniform"]:
            for r in study["rows"]:
                lines.append(f"| {study['mu_w']} | {r['h']} | {r['cells']} | {r['error_P']:.2e} | "
                             f"{r['estimate_P']:.2e} | {r['error_v']:.2e} | {r['estimate_v']:.2e} | "
                             f"{r['seconds']:.1f} |")
        lines += ["", "References' own P estimates: " + ", ".join(
            f"mu_w {s['mu_w']}: {s['reference_estimate_P']:.2e} ({s['reference_seconds']:.0f} s)"
            for s in results["uniform"]), ""]
    near = results["near_corner"]
    lines += ["## 2. P near the corner (0.4, 0.28), mu_w = 0.3, h = 0.03", "",
              f"Over the wedge at {', '.join(f'{a:.0f}' for a in WEDGE_DEG)} deg:", "",
              "| distance from the corner | P, corner_size 0.002 | P, corner_size 0.0005 | largest relative difference |",
              "|---|---|---|---|"]
    for rho, d in near["largest_relative_difference"].items():
        a, b = near["P"]["0.002"][rho], near["P"]["0.0005"][rho]
        lines.append(f"| {rho} | {min(a):.4f}..{max(a):.4f} | {min(b):.4f}..{max(b):.4f} | {d:.1%} |")
    lines += ["", "## 3. Adaptive runs (P2, targets 3e-3 / wall 3e-2, max_dofs 30 000), mu_w = 0.3", "",
              "| corner radius | resolved | cells per cycle | P | v | wall max | s | flow rate | P(0, 0) | stopped |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results["adaptive"]:
        radius = "sharp" if r["corner_radius_mm"] is None else f"{r['corner_radius_mm']:g} mm"
        lines.append(f"| {radius} | {'yes' if r['resolved'] else 'no'} | "
                     f"{', '.join(map(str, r['cycles']))} | {r['P']:.2e} | {r['v']:.2e} | "
                     f"{r['wall_max']:.2e} | {r['seconds']:.1f} | {r['flow_rate']:.5f} | "
                     f"{r['P_axis']:.5f} | {r['stopped'].split(';')[0].split(':')[0]} |")
    if results.get("octagon"):
        octa = results["octagon"]
        lines += ["", "## 4. A regular octagon: 135 deg corners on the mirror lines, mu_w = 0.3", "",
                  f"Relative L2 errors against P3 on h = 0.015 (its own P estimate "
                  f"{octa['reference_estimate_P']:.2e}); {octa['run']}.", "",
                  "| h | cells | error P | estimate P | error v | s |", "|---|---|---|---|---|---|"]
        for r in octa["rows"]:
            lines.append(f"| {r['h']} | {r['cells']} | {r['error_P']:.2e} | {r['estimate_P']:.2e} | "
                         f"{r['error_v']:.2e} | {r['seconds']:.1f} |")
    lines.append("")
    with open(base + ".md", "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
