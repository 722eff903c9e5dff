"""Benchmark: P3 against P4 at tight targets, the measurements behind ``fe.degree = 0``.

Run from the project root:  ``.venv/bin/python bench/bench_degree.py [--rows 4:1e-5:vm,...]``

Each row ``p:target:law`` solves the p-norm square (``p = 2`` is the cone's circle;
theta_w = delta = 30 deg, mu_w = 0.3, the wall target 10x the target, the scene's
default probes) at ``fe.degree = 3`` and ``4`` in this process and prints the seconds of
the whole solve, the cycles' dofs and the estimates: the table of
``fem_hopper/fem/options.py`` (``chosen_degree``) and of ``bench/results/accuracy.md``.
Set ``OPENBLAS_NUM_THREADS=1`` as those runs did.  Prints only: the rows are recorded by
hand with their date and load.
"""

import argparse
import time

from fem_hopper import progress
from fem_hopper.scene import scene_from_dict
from fem_hopper.solve import solve

#: The rows of the recorded table (session 13).
ROWS = ("3:1e-6:vm", "4:1e-6:vm", "8:1e-6:vm", "20:1e-6:vm", "4:1e-5:vm", "4:1e-5:mn", "8:1e-5:vm",
        "20:1e-5:vm")


def row(p, target, law):
    """``[(degree, seconds, dofs per cycle, accuracy record)]`` for P3 and P4."""
    out = []
    for degree in (3, 4):
        scene = scene_from_dict({"hopper": {"shape": "pnorm", "p": p}, "material": {"model": law},
                                 "solver": {"method": "fe", "quiet": True},
                                 "fe": {"degree": degree, "target_error": target,
                                        "wall_target_error": 10 * target}})
        t0 = time.perf_counter()
        sol = solve(scene)
        out.append((degree, time.perf_counter() - t0, [c["dofs"] for c in sol.info["cycles"]],
                    sol.info["accuracy"]))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=",".join(ROWS), help="comma-separated p:target:law")
    args = ap.parse_args()
    progress.set_quiet(True)
    print("| p | target | law | P3 s, dofs | P4 s, dofs | resolved |")
    print("|---|---|---|---|---|---|")
    for text in args.rows.split(","):
        p, target, law = text.split(":")
        (_, s3, d3, a3), (_, s4, d4, a4) = row(float(p), float(target), law)
        print(f"| {p} | {target} | {law} | {s3:.1f} s, {d3} | {s4:.1f} s, {d4} | "
              f"{a3['resolved']} / {a4['resolved']} |", flush=True)


if __name__ == "__main__":
    main()
