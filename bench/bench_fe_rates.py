"""Benchmark: the FE convergence rates on the cone that docs/equations.md section 8 tabulates.

Run from the project root:  ``.venv/bin/python bench/bench_fe_rates.py``

The cone of ``tests/test_fe.py``'s convergence classes (theta_w = delta = 30 deg,
mu_w = 0.3, half-disk sector, single meshes h = 0.1, 0.07, 0.05, 0.035), P2 and P3,
both laws: relative L2 errors of P and v against the exact radial solution, the
rate fitted over the four meshes and the local rate between the two finest, and the
effectivity (estimate / true error) of every result.  The test asserts the rates
against the theory's bounds; this script records the numbers the documentation quotes.
Writes ``bench/results/fe_rates.json`` and ``bench/results/fe_rates.md``.
"""

import json
import logging
import math
import os
import platform
import time

import numpy as np

logging.disable(logging.INFO)

from fem_hopper import progress  # noqa: E402
from fem_hopper.fem import solve_fe  # noqa: E402
from fem_hopper.geometry.shapes import Cone  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import solve_radial  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
SIZES = (0.1, 0.07, 0.05, 0.035)


def study(degree, law):
    material = make_material(law, 30.0)
    exact = solve_radial(material, math.radians(30.0), 0.3)
    rows = []
    for h in SIZES:
        t0 = time.perf_counter()
        sol = solve_fe(Cone(30.0), material, 0.3, degree=degree, mesh_size=h, symmetry="auto")
        e_P, e_v = sol.errors_against(lambda X, Y: exact.evaluate(X, Y, clamp=True))
        acc = sol.info["accuracy"]
        rows.append({"h": h, "dofs": sol.info["dofs"], "P": e_P, "v": e_v,
                     "effectivity_P": acc["P"] / e_P, "effectivity_v": acc["v"] / e_v,
                     "seconds": time.perf_counter() - t0})
    log_h = np.log(SIZES)
    rates = {}
    for q in ("P", "v"):
        log_e = np.log([r[q] for r in rows])
        rates[q] = {"fitted": float(np.polyfit(log_h, log_e, 1)[0]),
                    "finest_local": float((log_e[-1] - log_e[-2]) / (log_h[-1] - log_h[-2]))}
    return {"degree": degree, "law": law, "rows": rows, "rates": rates}


def main():
    progress.set_quiet(True)
    meta = {"machine": platform.platform(), "cpus": os.cpu_count(),
            "python": platform.python_version(), "numpy": np.__version__,
            "load_average": os.getloadavg()}
    try:
        import dolfinx
        meta["dolfinx"] = dolfinx.__version__
    except ImportError:
        pass
    studies = [study(k, law) for k in (2, 3) for law in ("vm", "mn")]
    os.makedirs(RESULTS, exist_ok=True)
    with open(os.path.join(RESULTS, "fe_rates.json"), "w") as f:
        json.dump({"machine": meta, "studies": studies}, f, indent=1)
    lines = ["# FE convergence rates on the cone (`bench/bench_fe_rates.py`)", "",
             f"Machine: {meta}", "",
             "| element | law | P fitted (finest local) | v fitted (finest local) | "
             "effectivity P, v (min-max) | finest error P, v |", "|---|---|---|---|---|---|"]
    for s in studies:
        r, rows = s["rates"], s["rows"]
        eff = [x[k] for x in rows for k in ("effectivity_P", "effectivity_v")]
        lines.append(f"| P{s['degree']} | {s['law']} | {r['P']['fitted']:.2f} "
                     f"({r['P']['finest_local']:.2f}) | {r['v']['fitted']:.2f} "
                     f"({r['v']['finest_local']:.2f}) | {min(eff):.2f}-{max(eff):.2f} | "
                     f"{rows[-1]['P']:.2g}, {rows[-1]['v']:.2g} |")
    with open(os.path.join(RESULTS, "fe_rates.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
