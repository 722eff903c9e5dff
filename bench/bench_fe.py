"""Benchmark of the finite-element solver: error against wall time, P1/P2/P3.

Run from the project root:  ``python3 bench/bench_fe.py [--quick]``
(``mpirun -n 2 python3 bench/bench_fe.py`` runs the same on two ranks).

* Cone (theta_w = 30, delta = 30, mu_w = 0.3, both laws): errors against the exact
  radial solution, max over interior probes of ``|P/P_radial - 1|`` and of
  ``|v - v_radial|`` (``|v3(0,0)| = 1``), for P1, P2, P3 and a sequence of mesh sizes.
* The p = 20 square against the spectral solver is a convergence study of
  ``fem-hopper converge`` (``bench/bench_converge.py``), not repeated here.

Every row gives the dofs and the time split (mesh, form compilation, assembly, solve
and total wall time).  Form compilation is JIT-cached: a first run of each degree pays
it (reported in ``compile``), later runs do not.  Writes ``bench/results/fe.json`` and
``bench/results/fe.md`` with the machine and the versions.
"""

import argparse
import json
import logging
import math
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
logging.disable(logging.INFO)  # ffcx build chatter

from fem_hopper.fem import solve_fe  # noqa: E402
from fem_hopper.geometry.shapes import Cone  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import solve_radial  # noqa: E402

CONE_PROBES = np.array([[0.0, 0.0], [0.2, 0.1], [-0.3, 0.2], [0.1, -0.4], [0.45, 0.0], [0.0, 0.5]])
CONE_LEVELS = {1: (0.1, 0.05, 0.025), 2: (0.2, 0.1, 0.05, 0.035), 3: (0.2, 0.1, 0.08, 0.06, 0.04)}
QUICK_LEVELS = {1: (0.1, 0.05), 2: (0.1, 0.05), 3: (0.1, 0.06)}


def _errors(sol, ref_T, ref_v, pts):
    f = sol.evaluate(pts[:, 0], pts[:, 1])
    P = np.trace(f["T"], axis1=-2, axis2=-1) / 3
    P_ref = np.trace(ref_T, axis1=-2, axis2=-1) / 3
    return float(np.max(np.abs(P / P_ref - 1))), float(np.max(np.abs(f["v"] - ref_v)))


def _row(kind, law, degree, h, sol, wall, eP, ev):
    i = sol.info
    row = {"case": kind, "law": law, "degree": degree, "mesh_size": h, "dofs": i["dofs"],
           "newton_iterations": i["newton_iterations"], "error_P": eP, "error_v": ev,
           "mesh": i["mesh_seconds"], "compile": i["compile_seconds"], "assemble": i["assemble_seconds"],
           "solve": i["solve_seconds"], "wall": wall, "wall_without_compile": wall - i["compile_seconds"],
           "path": len(i["continuation"]) or 1}
    if sol.comm.rank == 0:
        print(f"{kind:6s} {law} P{degree} h={h:<6g} dofs {row['dofs']:7d} its {row['newton_iterations']:2d}  "
              f"err P {eP:.2e} v {ev:.2e}  mesh {row['mesh']:.2f} compile {row['compile']:.2f} "
              f"assemble {row['assemble']:.2f} solve {row['solve']:.2f} wall {wall:.2f}s", flush=True)
    return row


def bench_cone(levels, laws):
    rows = []
    for law in laws:
        mat = make_material(law, 30.0)
        ref = solve_radial(mat, math.radians(30.0), 0.3).evaluate(CONE_PROBES[:, 0], CONE_PROBES[:, 1])
        for degree, sizes in levels.items():
            for h in sizes:
                t0 = time.perf_counter()
                sol = solve_fe(Cone(30.0), mat, 0.3, degree=degree, mesh_size=h)
                wall = time.perf_counter() - t0
                rows.append(_row("cone", law, degree, h, sol, wall, *_errors(sol, ref["T"], ref["v"], CONE_PROBES)))
    return rows


def _machine():
    import dolfinx
    from mpi4py import MPI
    from petsc4py import PETSc

    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "ranks": MPI.COMM_WORLD.size, "python": platform.python_version(),
            "dolfinx": dolfinx.__version__, "petsc": ".".join(map(str, PETSc.Sys.getVersion())),
            "numpy": np.__version__, "load_average_at_start": os.getloadavg()[0]}


def _markdown(result):
    mach = result["machine"]
    out = ["# Finite-element solver: error against wall time", "",
           f"Machine: {mach['platform']}, {mach['cpus']} CPUs, {mach['ranks']} MPI rank(s); "
           f"Python {mach['python']}, dolfinx {mach['dolfinx']}, PETSc {mach['petsc']}, numpy {mach['numpy']}; "
           f"load average at start {mach.get('load_average_at_start', float('nan')):.2f} (other jobs slow the times).",
           "", "Errors: max over probes of |P/P_ref - 1| and |v - v_ref| (|v3(0,0)| = 1).  Times in "
           "seconds: mesh (gmsh + distribution), compile (FFCx JIT; ~0 when cached), assemble "
           "(residual, Hessian, objective), solve (SNES incl. assembly and MUMPS), wall (whole call).", "",
           "| case | law | k | h | dofs | Newton | err P | err v | mesh | compile | assemble | solve | wall | wall - compile |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        out.append(f"| {r['case']} | {r['law']} | {r['degree']} | {r['mesh_size']:g} | {r['dofs']} | "
                   f"{r['newton_iterations']} | {r['error_P']:.2e} | {r['error_v']:.2e} | {r['mesh']:.2f} | "
                   f"{r['compile']:.2f} | {r['assemble']:.2f} | {r['solve']:.2f} | {r['wall']:.2f} | "
                   f"{r['wall_without_compile']:.2f} |")
    goal = [r for r in result["rows"] if r["case"] == "cone" and r["degree"] >= 2 and r["error_P"] <= 1e-4]
    if goal:
        best = min(goal, key=lambda r: r["wall_without_compile"])
        out += ["", f"Performance goal (cone, P2+, P error <= 1e-4): fastest P{best['degree']} h = "
                f"{best['mesh_size']:g} ({best['law']}), {best['wall_without_compile']:.2f} s wall without "
                "compilation."]
    return "\n".join(out) + "\n"


def main():
    from mpi4py import MPI

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two meshes per degree")
    ap.add_argument("--laws", default="vm,mn")
    args = ap.parse_args()
    levels = QUICK_LEVELS if args.quick else CONE_LEVELS
    rows = bench_cone(levels, args.laws.split(","))
    result = {"machine": _machine(), "rows": rows}
    if MPI.COMM_WORLD.rank == 0:
        here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
        os.makedirs(here, exist_ok=True)
        with open(os.path.join(here, "fe.json"), "w") as f:
            json.dump(result, f, indent=1)
        with open(os.path.join(here, "fe.md"), "w") as f:
            f.write(_markdown(result))
        print(_markdown(result))


if __name__ == "__main__":
    main()
