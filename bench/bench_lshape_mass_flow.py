"""Benchmark: the mass-flow record of a section that is not star-shaped (the L-shape).

Run from the project root:  ``.venv/bin/python bench/bench_lshape_mass_flow.py``
(about 20 minutes on one core; ``--mesh-sizes 0.2`` for one coarse mesh;
``--degree 3 --append`` adds P3 rows, its richer branch P4, to the results).

``meshes/l_shape.dxf`` with every corner rounded (``hopper.corner_radius = 10`` mm),
Matsuoka-Nakai, ``delta = 30 deg``, the scene's ``mu_w = 0.1``: the ``mass_flow`` table
that ``output.mass_flow = true`` adds to a ``run`` summary
(:func:`fem_hopper.massflow.summary.mass_flow_record`: the window on the FE P2 branch of
the scene's mesh, P3 on it for the estimate, then the branch continued toward the
located value), one row per ``fe.mesh_size``: the window's value and estimated error,
the fold where the continued branch turns back (if one is located), the lower bound
(the largest mu_w whose state deforms everywhere), its margin and ``min L / mean L``,
solves and seconds.  What it shows: whether the lower bound and the
window's value move with the mesh.  Results: ``bench/results/lshape_mass_flow.md`` and
``.json``.
"""

import argparse
import json
import os
import platform
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

MESH_SIZES = (0.2, 0.1, 0.05)


def record_at(h, degree):
    from bench_corner_fillet import outline_scene  # this folder's: the benches' outline scene

    from fem_hopper.massflow.summary import mass_flow_record

    scene = outline_scene(0.1, {"mesh_size": h}, corner_radius=10.0, file="meshes/l_shape.dxf")
    t = time.perf_counter()
    record = mass_flow_record(scene, scene.material(), fe_degree=degree)
    record["seconds"] = time.perf_counter() - t
    record["run_at"] = f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load {os.getloadavg()[0]:.1f}"
    return record


def _g(x, fmt=".4g"):
    return "-" if x is None else format(x, fmt)


def main():
    import dolfinx
    import numpy

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh-sizes", type=float, nargs="+", default=list(MESH_SIZES))
    parser.add_argument("--degree", type=int, default=2)
    parser.add_argument("--append", action="store_true", help="keep the rows already recorded")
    args = parser.parse_args()
    base = os.path.join(ROOT, "bench", "results", "lshape_mass_flow")
    rows = []
    if args.append and os.path.exists(base + ".json"):
        with open(base + ".json") as f:
            rows = json.load(f)["rows"]
    for h in args.mesh_sizes:
        rows.append(record_at(h, args.degree))
        print(json.dumps(rows[-1]), flush=True)
    stamp = (f"`bench/bench_lshape_mass_flow.py`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"{platform.platform()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}; "
             f"dolfinx {dolfinx.__version__}, numpy {numpy.__version__}.")
    lines = ["# The L-shape's mass-flow record (not star-shaped: the FE branch)", "", stamp, "",
             "`meshes/l_shape.dxf`, `hopper.corner_radius = 10` mm, MN, delta = 30 deg, mu_w = 0.1, "
             "`output.mass_flow = true`: the window on the P2 branch of the scene's mesh (P3 its "
             "estimate), continued toward the value.", "",
             "| degree | fe.mesh_size | cells | window value | its error | fold | its fit error | "
             "lower bound | margin there | min L / mean L there | solves | seconds |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        value = r.get("mu_w_limit") or r.get("unresolved_mu_w_limit") or r.get("window_value")
        lines.append(f"| P{r['degree']} | {r['mesh_size']} | {r.get('cells', '-')} | {_g(value)} | {_g(r.get('error'), '.2g')} | "
                     f"{_g(r.get('fold_mu_w'))} | {_g(r.get('fold_fit_error'), '.1g')} | {_g(r.get('lower_bound'))} | {_g(r.get('margin_at_lower_bound'), '.3g')} | "
                     f"{_g(r.get('min_L_over_mean_L_at_lower_bound'), '.3g')} | {r.get('solves', '-')} | "
                     f"{r['seconds']:.0f} |")
    lines += ["", "Notes:", ""] + [f"- P{r['degree']}, h = {r['mesh_size']}: {r.get('note', 'located')}"
                                   for r in rows] + [""]
    with open(base + ".md", "w") as f:
        f.write("\n".join(lines))
    with open(base + ".json", "w") as f:
        json.dump({"stamp": stamp, "rows": rows}, f, indent=1)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
