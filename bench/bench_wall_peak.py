"""Benchmark: the peak wall normal stress, located against sampled, on the p = 20 square.

Run from the project root:  ``.venv/bin/python bench/bench_wall_peak.py``

Matsuoka-Nakai, ``theta_w = delta = 30 deg``, ``mu_w = 0.3`` (the demo scene):

* the spectral solution at (26, 45) and (34, 81): the located peak
  (:func:`fem_hopper.post.peak_wall_normal_stress`) against the largest of 512 even wall
  samples, i.e. how far even samples read the narrow corner peak low;
* FE P3 on one mesh (``mesh_size = 0.05``, ``curvature_points = 96``, symmetry sector):
  the estimated relative error of its peak against the true one (located peaks, the
  (34, 81) spectral peak as the truth).

Writes ``bench/results/wall_peak.md`` and ``.json`` with the machine and the versions.
"""

import json
import os
import platform
import time

import numpy as np

from fem_hopper import post, progress
from fem_hopper.fem import solve_fe
from fem_hopper.geometry.shapes import PNorm
from fem_hopper.materials import make_material
from fem_hopper.spectral import solve_spectral

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
GRIDS = ((26, 45), (34, 81))
FE_MESH = {"mesh_size": 0.05, "curvature_points": 96}


def main():
    progress.set_quiet(True)
    shape, material = PNorm(30.0, 20), make_material("mn", 30.0)
    spectral = []
    for grid in GRIDS:
        sol = solve_spectral(shape, material, 0.3, n_theta=grid[0], n_phi=grid[1], estimate=False)
        peak = post.peak_wall_normal_stress(sol, shape)
        sampled = float(post.sample_wall(sol, shape, n=512)["normal_stress"].max())
        spectral.append({"grid": list(grid), "located": peak["value"], "phi_deg": np.degrees(peak["phi"]),
                         "sampled_512": sampled, "sampled_low_by": 1.0 - sampled / peak["value"]})
    truth = spectral[-1]["located"]
    t0 = time.perf_counter()
    fe = solve_fe(shape, material, 0.3, degree=3, symmetry="auto", **FE_MESH)
    seconds = time.perf_counter() - t0
    peak = post.peak_wall_normal_stress(fe, shape)["value"]
    row = {"dofs": fe.info["dofs"], "seconds": seconds, "located": peak,
           "true_error": abs(peak / truth - 1), "estimate": fe.info["accuracy"]["wall_max"]}
    import dolfinx

    meta = {"machine": platform.platform(), "cpus": os.cpu_count(), "load_average": os.getloadavg()[0],
            "dolfinx": dolfinx.__version__, "numpy": np.__version__, "date": time.strftime("%Y-%m-%d %H:%M")}
    with open(os.path.join(RESULTS, "wall_peak.json"), "w") as f:
        json.dump({"meta": meta, "spectral": spectral, "fe": row}, f, indent=1)
    lines = ["# Peak wall normal stress: located against sampled (p = 20 square, MN)", "",
             f"Machine: {meta['machine']}, {meta['cpus']} cores, load {meta['load_average']:.1f}; "
             f"dolfinx {meta['dolfinx']}, numpy {meta['numpy']}; {meta['date']}.", "",
             "| spectral grid | located peak | at phi [deg] | max of 512 samples | samples low by |",
             "|---|---|---|---|---|"]
    lines += [f"| {tuple(s['grid'])} | {s['located']:.6f} | {s['phi_deg']:.3f} | {s['sampled_512']:.6f} | "
              f"{s['sampled_low_by']:.2%} |" for s in spectral]
    lines += ["", f"FE P3, {FE_MESH}, {row['dofs']} dofs ({row['seconds']:.1f} s): located peak "
              f"{row['located']:.6f}, true relative error {row['true_error']:.2e} against the (34, 81) "
              f"peak, estimated {row['estimate']:.2e}."]
    with open(os.path.join(RESULTS, "wall_peak.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
