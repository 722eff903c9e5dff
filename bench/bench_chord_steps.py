"""Benchmark: chord steps in the FE Newton solve (``fem/problem.py``) on the demo's MN solve.

Run from the project root:  ``.venv/bin/python bench/bench_chord_steps.py [--repeat 3]``

The MN square of ``make demo`` (``demos/square_mn.toml``, one law, in process after the
imports, ``OPENBLAS_NUM_THREADS=1`` advised), each variant ``--repeat`` times, alternated:

* ``chords``: the code as it is;
* ``exact``: no chord steps (``REUSE_AFTER_FRESH = 0``): a fresh Hessian at every step;
* ``exact, GMRES 1e-13``: no chords, GMRES on the MUMPS factorisation to a relative 1e-13
  (is the linear solve what keeps exact Newton from its quadratic rate?);
* ``exact, slip smoothing x100``: no chords, ``SLIP_REGULARISATION`` 100 times larger
  (is it the smoothed friction direction?);
* ``chords, MUMPS BLR``: block low-rank factorisation (``ICNTL(35) = 1``, ``CNTL(7) =
  1e-12``).

For each: the residual norms of the last mesh's exact phase, the Hessians factorised and
reused (all cycles), the solve's seconds (median) and the P estimate.  Also the outline's
self-intersection check (``geometry/loops.py``) on the demo's section.  Results:
``bench/results/chord_steps.md``.
"""

import argparse
import os
import platform
import statistics
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

VARIANTS = (
    ("chords", {}, ""),
    ("exact", {"REUSE_AFTER_FRESH": 0.0}, ""),
    ("exact, GMRES 1e-13", {"REUSE_AFTER_FRESH": 0.0},
     "-ksp_type gmres -ksp_pc_side right -ksp_rtol 1e-13 -ksp_atol 1e-30 -ksp_max_it 20"),
    ("exact, slip smoothing x100", {"REUSE_AFTER_FRESH": 0.0, "slip": 100.0}, ""),
    ("chords, MUMPS BLR", {}, "-mat_mumps_icntl_35 1 -mat_mumps_cntl_7 1e-12"),
)


def _scene(petsc):
    from fem_hopper.scene import load_scene

    scene = load_scene(os.path.join(ROOT, "demos", "square_mn.toml"))
    data = scene.data
    data["output"]["compare_models"] = False
    if petsc:
        data.setdefault("fe", {})["petsc_options"] = petsc
    return type(scene)(data, scene.base_dir)


def run(settings, petsc):
    from fem_hopper.fem import forms, problem
    from fem_hopper.solve import solve

    saved = (problem.REUSE_AFTER_FRESH, forms.SLIP_REGULARISATION)
    problem.REUSE_AFTER_FRESH = settings.get("REUSE_AFTER_FRESH", saved[0])
    forms.SLIP_REGULARISATION = saved[1] * settings.get("slip", 1.0)
    try:
        t0 = time.perf_counter()
        sol = solve(_scene(petsc))
        seconds = time.perf_counter() - t0
    finally:
        problem.REUSE_AFTER_FRESH, forms.SLIP_REGULARISATION = saved
    info = sol.info
    hessians = {k: sum(c["hessians"][k] for c in info["cycles"]) for k in ("factorised", "reused")}
    return {"seconds": seconds, "last_exact_phase": info["residual_history"][-1],
            "hessians": hessians, "P": info["accuracy"]["P"]}


def validation_seconds():
    from fem_hopper.geometry.loops import self_intersection
    from fem_hopper.geometry.outline import outline_from_shape
    from fem_hopper.geometry.shapes import PNorm

    outline = outline_from_shape(PNorm(30.0, 20))
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        self_intersection(outline, 1e-7 * outline.size)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    import dolfinx
    import numpy

    rows = {name: [] for name, _, _ in VARIANTS}
    for _ in range(args.repeat):
        for name, settings, petsc in VARIANTS:
            rows[name].append(run(settings, petsc))
            print(name, f"{rows[name][-1]['seconds']:.2f} s", flush=True)
    check = validation_seconds()
    lines = ["# Chord steps in the FE Newton solve: the demo's MN square", "",
             f"`bench/bench_chord_steps.py --repeat {args.repeat}`, "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {platform.platform()}, "
             f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}; dolfinx {dolfinx.__version__}, "
             f"numpy {numpy.__version__}; OPENBLAS_NUM_THREADS="
             f"{os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}.", "",
             "| variant | solve s (median; all) | P3 solves' Hessians factorised / reused (the estimate's own apart) | last mesh's exact phase: residual norms | P estimate |",
             "|---|---|---|---|---|"]
    for name, _, _ in VARIANTS:
        r = rows[name]
        secs = [x["seconds"] for x in r]
        h = r[0]["hessians"]
        hist = ", ".join(f"{x:.2g}" for x in r[0]["last_exact_phase"])
        lines.append(f"| {name} | {statistics.median(secs):.2f} ({', '.join(f'{s:.2f}' for s in secs)}) "
                     f"| {h['factorised']} / {h['reused']} | {hist} | {r[0]['P']:.6e} |")
    lines += ["", f"Outline self-intersection check of the demo's p = 20 square (sweep in x, "
              f"`geometry/loops.py`): {check * 1e3:.1f} ms (median of 5).", ""]
    path = os.path.join(ROOT, "bench", "results", "chord_steps.md")
    with open(path, "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
