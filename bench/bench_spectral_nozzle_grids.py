"""Benchmark: spectral grids refined in both directions on the nozzle, against the 1e-6 target.

Run from the project root:
``.venv/bin/python bench/bench_spectral_nozzle_grids.py [--law mn] [22x57 30x81 38x97]``

The speed table's nozzle row (``bench/bench_speed.py``) solves (22, 57) and compares it
with (30, 81); this refines both directions together (each grid solved alone from the
generic start with grid sequencing, ``estimate=False``, as that row's solve) and
reports every grid's CPU time and the worst relative probe difference of ``P`` and
``|v|`` (``bench/bench_spectral.py``'s nozzle probes) to the grid before it, i.e. how
far each grid is from meeting "1e-6 at every probe".  ``bench_spectral_nozzle.py``
refines one direction at a time.  Writes ``bench/results/spectral_nozzle_grids.json``
(one record per grid, with the load average: the machine may be shared).
"""

import argparse
import json
import math
import os
import platform
import time

import numpy as np

from bench_spectral import NOZZLE_PROBES
from fem_hopper import progress
from fem_hopper.geometry.shapes import Nozzle
from fem_hopper.materials import make_material
from fem_hopper.spectral.solver import solve_spectral

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--law", default="mn", choices=("mn", "vm"))
    ap.add_argument("grids", nargs="*", default=["22x57", "30x81", "38x97"])
    args = ap.parse_args()
    progress.set_quiet(True)
    probes = NOZZLE_PROBES * math.tan(math.radians(30.0))
    records, previous = [], None
    for text in args.grids:
        grid = tuple(int(g) for g in text.split("x"))
        t0, c0 = time.perf_counter(), time.process_time()
        sol = solve_spectral(Nozzle(30.0), make_material(args.law, 30.0), 0.3, (0.0, 0.0, -1.0),
                             n_theta=grid[0], n_phi=grid[1], estimate=False)
        record = {"grid": list(grid), "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
                  "unknowns": sol.info["unknowns"], "newton": sol.info["newton_iterations"],
                  "load": os.getloadavg()[0]}
        f = sol.evaluate(probes[:, 0], probes[:, 1])
        P, v = np.trace(f["T"], axis1=-2, axis2=-1) / 3.0, f["v"]
        if previous is not None:
            P0, v0 = previous
            record["vs_previous"] = {"P": float(np.max(np.abs(P0 / P - 1.0))),
                                     "v": float(np.max(np.linalg.norm(v0 - v, axis=-1)
                                                       / np.linalg.norm(v, axis=-1)))}
        previous = P, v
        records.append(record)
        print(json.dumps(record), flush=True)
    with open(os.path.join(RESULTS, "spectral_nozzle_grids.json"), "w") as f:
        json.dump({"machine": platform.platform(), "numpy": np.__version__, "law": args.law,
                   "date": time.strftime("%Y-%m-%d %H:%M"), "grids": records}, f, indent=1)


if __name__ == "__main__":
    main()
