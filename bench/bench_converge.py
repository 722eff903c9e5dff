"""Benchmark: the convergence studies of ``fem-hopper converge`` on the demo scenes.

Run from the project root:  ``.venv/bin/python bench/bench_converge.py [--cases square,cone]``

* ``square``: ``demos/square_mn.toml`` (p = 20, Matsuoka-Nakai), FE P1-P3 and spectral,
  4 levels each, against the spectral reference beyond the finest spectral level (the
  issue's "converge on the square demo" case, timed as a whole);
* ``cone``: ``demos/cone_mn.toml``, the same ladders against the radial solution;
* ``lshape``: ``meshes/l_shape.dxf`` (not star-shaped, one re-entrant corner) at
  ``mu_w = 0.1`` (at the demo's 0.3 its far arm's plastic multiplier collapses along the
  friction path and the solve is refused as a dead zone, README's limitations), FE P1,
  3 levels from h = 0.2 (ratio 2), measured with the planar quadrature against the P1
  level one finer than the ladder (or, if that solve fails, the Richardson extrapolation
  of the ladder), whose estimate says whether it can measure the ladder.  P2 is left
  out: at h = 0.2 and 0.141 the meshes are alike (the corner sizing sets them), and at
  mu_w = 0.3, where this study ran before, its P3 estimate solve did not converge from
  h = 0.1 down (the arm tending to a rigid zone).

Each study is :func:`fem_hopper.study.converge_scene`, the function of the command (no
second implementation); its files go to ``bench/results/converge_<case>/`` and the
summary to ``bench/results/converge.json`` and ``converge.md`` with the machine and the
versions.  ``tools/readme_accuracy.py`` (run by ``make bench``) writes the README's
accuracy block from ``converge.json``.
"""

import argparse
import json
import logging
import os
import platform
import time

import numpy as np

logging.disable(logging.INFO)

from fem_hopper import progress  # noqa: E402
from fem_hopper.scene import load_scene  # noqa: E402
from fem_hopper.study import converge_scene, write_study  # noqa: E402
from fem_hopper.study.files import markdown  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
CASES = {"square": "demos/square_mn.toml", "cone": "demos/cone_mn.toml", "lshape": "meshes/l_shape.dxf"}
#: scene tables and study options of the cases that are no demo scene
LSHAPE = {"hopper": {"shape": "outline", "file": "meshes/l_shape.dxf", "units": "mm", "height": 500},
          "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.1},
          "output": {"probes": [[0.0, 0.0]]}}
OPTIONS = {"lshape": dict(degrees=(1,), levels=3, fe_coarsest=0.2, fe_ratio=2.0, fe_curvature_h=0.2)}


def _scene(case):
    if case == "lshape":
        from fem_hopper.scene import scene_from_dict

        return scene_from_dict(LSHAPE, base_dir=ROOT)
    return load_scene(os.path.join(ROOT, CASES[case]))


def machine():
    import dolfinx
    import scipy

    return {"machine": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "dolfinx": dolfinx.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "date": time.strftime("%Y-%m-%d %H:%M"), "load_average": os.getloadavg()[0]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="square,cone")
    ap.add_argument("--levels", type=int, default=4)
    args = ap.parse_args()
    progress.set_quiet(True)
    meta = machine()
    path = os.path.join(RESULTS, "converge.json")
    studies = {}
    if os.path.exists(path):  # keep the cases not rerun
        with open(path) as f:
            studies = json.load(f).get("studies", {})
    for case in args.cases.split(","):
        study = converge_scene(_scene(case), **{"levels": args.levels, **OPTIONS.get(case, {})},
                               quiet=True)
        study["machine"] = meta
        write_study(study, os.path.join(RESULTS, f"converge_{case}"))
        with open(os.path.join(RESULTS, f"converge_{case}", "convergence.json")) as f:
            studies[case] = json.load(f)
        print(f"{case}: {study['seconds']:.1f} s, {study['cpu_seconds']:.1f} s CPU")
    with open(path, "w") as f:
        json.dump({"studies": studies}, f, indent=1)
    lines = ["# Convergence studies (fem-hopper converge)", ""]
    for case, study in studies.items():
        m = study["machine"]
        lines += [f"## {case} ({CASES[case]})", "",
                  f"Machine: {m['machine']}, {m['cpus']} cores, load {m['load_average']:.1f} (shared with "
                  f"other jobs: times are upper bounds); dolfinx {m['dolfinx']}, numpy {m['numpy']}, "
                  f"scipy {m['scipy']}; {m['date']}.", "",
                  markdown(study).split("\n", 2)[2]]
    with open(os.path.join(RESULTS, "converge.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
