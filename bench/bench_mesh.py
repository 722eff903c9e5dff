"""Benchmark of the cross-section meshes: geometric error of the mesh vs gmsh wall time.

Run from the project root::

    python3 bench/bench_mesh.py [--out bench/results]

For each outline and geometry order: mesh size, cells, gmsh seconds (geometry +
generate + setOrder, on rank 0), the area error ``|area(mesh) - area(outline)|``
(integral of 1 over the curved mesh) and the largest distance of a wall node from the
exact wall.  Prints the tables and writes ``mesh.md`` and ``mesh.json`` with the machine
and the library versions.
"""

import argparse
import json
import math
import os
import platform
import sys
import time

import numpy as np


from fem_hopper.geometry.mesh import build_mesh  # noqa: E402
from fem_hopper.geometry.outline import outline_from_shape, polygon_outline  # noqa: E402
from fem_hopper.geometry.shapes import Cone, PNorm  # noqa: E402


def wall_error(md, shape):
    if shape is None:
        return 0.0
    x = md.mesh.geometry.x
    dev = np.hypot(x[:, 0], x[:, 1]) - shape.rho(np.arctan2(x[:, 1], x[:, 0]))
    return float(np.max(np.abs(dev[np.abs(dev) < 1e-6]), initial=0.0))


def cases():
    cone, pnorm = Cone(30.0), PNorm(30.0, 20.0)
    L = polygon_outline([(-0.8, -0.2), (0.2, -0.2), (0.2, 0.2), (-0.4, 0.2), (-0.4, 0.8),
                         (-0.8, 0.8)])
    yield "disk 30deg", outline_from_shape(cone), cone, {}
    t0 = time.perf_counter()
    o = outline_from_shape(pnorm)
    print(f"pnorm p=20 outline: {o.source['spline_points']} spline points, radial error "
          f"{o.source['spline_error']:.2e}, {time.perf_counter() - t0:.2f} s")
    yield "pnorm p=20", o, pnorm, {}
    yield "pnorm p=20 curv24", o, pnorm, {"curvature_points": 24}
    yield "L-shape corners", L, None, {"corner_size_ratio": 0.1}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results"))
    args = ap.parse_args()
    import dolfinx
    import gmsh

    rows = []
    for name, outline, shape, extra in cases():
        extra = dict(extra)
        ratio = extra.pop("corner_size_ratio", None)
        for order in (1, 2, 3):
            for h in (0.2, 0.1, 0.05, 0.025):
                t0 = time.perf_counter()
                md = build_mesh(outline, mesh_size=h, order=order,
                                corner_size=None if ratio is None else ratio * h, **extra)
                total = time.perf_counter() - t0
                err = abs(md.area() - outline.area())
                rows.append({"outline": name, "order": order, "mesh_size": h,
                             "cells": md.info["cells"], "h_min": md.info["h_min"],
                             "gmsh_seconds": md.info["mesh_seconds"], "total_seconds": total,
                             "area_error": err, "wall_node_error": wall_error(md, shape)})
    header = "| outline | order | h | cells | h_min | gmsh s | total s | area error | wall node error |"
    lines = [header, "|" + "---|" * 9]
    for r in rows:
        lines.append(f"| {r['outline']} | {r['order']} | {r['mesh_size']} | {r['cells']} | "
                     f"{r['h_min']:.3g} | {r['gmsh_seconds']:.3f} | {r['total_seconds']:.3f} | "
                     f"{r['area_error']:.2e} | {r['wall_node_error']:.1e} |")
    machine = {"platform": platform.platform(), "processor": platform.processor(),
               "cpus": os.cpu_count(), "python": sys.version.split()[0],
               "dolfinx": dolfinx.__version__, "gmsh": gmsh.__version__,
               "numpy": np.__version__, "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    text = "\n".join(lines)
    print(text)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "mesh.md"), "w") as fh:
        fh.write("# Cross-section meshes: geometric error vs gmsh time\n\n")
        fh.write("Area error = |integral of 1 over the curved mesh - exact outline area|; wall "
                 "node error = largest distance of a wall node from rho = tan C(phi).\n\n")
        fh.write(f"Machine: {json.dumps(machine)}\n\n{text}\n")
    with open(os.path.join(args.out, "mesh.json"), "w") as fh:
        json.dump({"machine": machine, "rows": rows}, fh, indent=1)
    return 0 if all(math.isfinite(r["area_error"]) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
