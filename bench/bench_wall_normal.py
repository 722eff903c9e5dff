"""Benchmark: the wall normal of the FE wall conditions, facet normal against exact.

Run from the project root:  ``.venv/bin/python bench/bench_wall_normal.py``

The paper's p = 20 square (theta_w = delta = 30 deg, mu_w = 0.3), both laws, on its
90-degree symmetry sector:

* one uniform mesh (``mesh_size = 0.05``, 24 curvature points, cubic geometry), P3 and
  P4 fields, the wall conditions written with the cubic cells' facet normal (as before
  :mod:`fem_hopper.fem.wall_normal`) and with the exact normal: the wall normal
  stress ``s_N`` against the spectral solution at ``--spectral N,M`` on 4096 wall
  points (RMS and maximum, relative to the spectral peak), its RMS over the azimuths
  within 5 degrees of the corners, and the error of the located peak;
* the default adaptive run (``fe.target_error = 1e-4``, wall ``1e-3``) with each
  normal: its estimate of the peak's error (P3 against its P4 companion) beside the
  true error.

Writes ``bench/results/wall_normal.json`` and ``bench/results/wall_normal.md`` with the
machine and the versions.
"""

import argparse
import json
import os
import platform
import time

import numpy as np

from fem_hopper import post, progress
from fem_hopper.fem import solve_fe, wall_normal
from fem_hopper.fem.symmetry import choose_reduction
from fem_hopper.geometry.mesh import build_mesh
from fem_hopper.geometry.shapes import PNorm
from fem_hopper.materials import make_material
from fem_hopper.spectral import solve_spectral

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
GRAVITY = np.array([0.0, 0.0, -1.0])
WALL_SAMPLES = 4096
#: half-width (degrees) of the azimuth band about each corner of the square
CORNER_BAND = 5.0


def _facet_normal_only():
    """The wall conditions and the estimate's wall terms with the facet normal (this
    process only): no outline gets the exact one."""
    wall_normal.uses_exact_normal = lambda outline: False


def _wall_errors(solution, reference, shape, peak_ref):
    sN, sN_ref = (post.sample_wall(f, shape, n=WALL_SAMPLES) for f in (solution, reference))
    err = np.abs(sN["normal_stress"] - sN_ref["normal_stress"]) / peak_ref
    phi = np.degrees(np.arctan2(sN["Y"], sN["X"])) % 90.0
    corner = np.abs(phi - 45.0) <= CORNER_BAND
    peak = post.peak_wall_normal_stress(solution, shape)["value"]
    return {"wall_rms": float(np.sqrt(np.mean(err**2))), "wall_max": float(err.max()),
            "corner_rms": float(np.sqrt(np.mean(err[corner]**2))), "peak_error": float(abs(peak / peak_ref - 1))}


def run(laws, grid, normals):
    shape = PNorm(30.0, 20)
    outline = shape.planar_outline()
    sector = choose_reduction(outline, GRAVITY, "auto").sector
    rows = []
    for law in laws:
        material = make_material(law, 30.0)
        reference = solve_spectral(shape, material, 0.3, GRAVITY, n_theta=grid[0], n_phi=grid[1], estimate=False)
        peak_ref = post.peak_wall_normal_stress(reference, shape)["value"]
        for degree in (3, 4):
            mesh_data = build_mesh(outline, mesh_size=0.05, order=3, curvature_points=24, sector=sector)
            t0 = time.perf_counter()
            fe = solve_fe(shape, material, 0.3, degree=degree, mesh_data=mesh_data, symmetry="auto", estimate=False)
            rows.append({"law": law, "normal": normals, "run": f"uniform h = 0.05, P{degree}",
                         "dofs": fe.info["dofs"], "seconds": time.perf_counter() - t0,
                         **_wall_errors(fe, reference, shape, peak_ref)})
        t0 = time.perf_counter()
        fe = solve_fe(shape, material, 0.3, symmetry="auto", target_error=1e-4, wall_target_error=1e-3)
        row = {"law": law, "normal": normals, "run": "default adaptive", "dofs": fe.info["dofs"],
               "seconds": time.perf_counter() - t0, **_wall_errors(fe, reference, shape, peak_ref),
               "peak_estimate": fe.info["accuracy"]["wall_max"]}
        row["peak_effectivity"] = row["peak_estimate"] / row["peak_error"]
        rows.append(row)
    return rows


def machine():
    import dolfinx

    return {"machine": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "dolfinx": dolfinx.__version__, "numpy": np.__version__,
            "date": time.strftime("%Y-%m-%d %H:%M"), "load_average": os.getloadavg()[0]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--laws", default="vm,mn")
    ap.add_argument("--spectral", default="30,81", help="spectral reference N,M")
    ap.add_argument("--normal", choices=("exact", "facet"), default="exact",
                    help="facet: the wall conditions with the cubic cells' facet normal")
    ap.add_argument("--append", action="store_true", help="add the rows to the results file")
    args = ap.parse_args()
    progress.set_quiet(True)
    if args.normal == "facet":
        _facet_normal_only()
    grid = tuple(int(a) for a in args.spectral.split(","))
    rows = run(args.laws.split(","), grid, args.normal)
    path = os.path.join(RESULTS, "wall_normal.json")
    old = json.load(open(path))["rows"] if args.append and os.path.exists(path) else []
    meta = machine()
    for row in rows:
        row["machine"] = meta
    rows = old + rows
    with open(path, "w") as f:
        json.dump({"spectral": list(grid), "rows": rows}, f, indent=1)
    lines = ["# Wall normal of the FE wall conditions: facet normal against exact (p = 20 square)", "",
             f"`bench/bench_wall_normal.py` (module docstring: the runs).  Reference: the spectral "
             f"solution at {grid}.  Errors of s_N relative to the spectral peak; corner: azimuths "
             f"within {CORNER_BAND:g} deg of the corners.", "",
             "| law | normal | run | dofs | s | wall RMS | wall max | corner RMS | peak error | peak estimate | estimate / error | machine |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        m = r["machine"]
        est = (f"{r['peak_estimate']:.2e} | {r['peak_effectivity']:.2f}" if "peak_estimate" in r else "- | -")
        lines.append(f"| {r['law']} | {r['normal']} | {r['run']} | {r['dofs']} | {r['seconds']:.1f} | "
                     f"{r['wall_rms']:.2e} | {r['wall_max']:.2e} | {r['corner_rms']:.2e} | {r['peak_error']:.2e} | "
                     f"{est} | {m['date']}, load {m['load_average']:.1f}, dolfinx {m['dolfinx']} |")
    with open(os.path.join(RESULTS, "wall_normal.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
