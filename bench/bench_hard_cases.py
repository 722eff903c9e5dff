"""Benchmark of hard physical cases: each either solves with its accuracy estimate met, or
exits 2 naming the parameter and the limit.

Run from the project root::

    python3 bench/bench_hard_cases.py [--full] [--out bench/results]

Every case runs ``fem-hopper`` as a user would (a subprocess, ``--quiet``) and is
classified:

* ``solved``: exit 0 and the solver's own estimate meets its target (radial: always
  resolved or refused; FE/spectral: ``accuracy.resolved``);
* ``solved, estimate not met``: exit 0 with ``resolved: false`` (a warning was printed);
* ``refused``: exit 2 with one line naming a parameter (``mu_w``, ``delta``, ...) and a
  number (the limit);
* ``FAILED``: anything else (a traceback, another exit status, a refusal that names no
  parameter); ``TIMEOUT``: stopped after ``--timeout`` seconds.

The default grid is reduced (FE at degree 2 with ``fe.target_error = 1e-3``, a few
points per axis) so that it runs in minutes on 2 shared cores; ``--full`` runs the grid
of issue 10 (VM delta to 59, MN delta to 88, theta_w 5..60, mu_w 0..limit, p 2..50,
tilt to 20, aspect ratios to 6, every shipped outline) at the default FE accuracy.
Writes ``hard_cases.md`` and ``hard_cases.json`` (``hard_cases_<part>.*`` with
``--only``) with the machine and versions.
"""

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MESHES = os.path.join(ROOT, "meshes")
PARAMETERS = ("mu_w", "delta", "theta_w", "hopper.", "fe.", "spectral.", "material.")


def radial_cases(full):
    deltas = {"vm": (20, 40, 59) if not full else (10, 20, 30, 40, 50, 55, 59),
              "mn": (20, 50, 80, 88) if not full else (10, 20, 30, 40, 50, 60, 70, 80, 85, 88)}
    thetas = (5, 30, 60) if not full else (5, 10, 20, 30, 40, 50, 60)
    mus = (0.0, 0.3, 0.6, 1.0) if not full else (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)
    for model, ds in deltas.items():
        for d in ds:
            for t in thetas:
                for mu in mus:
                    yield (f"radial {model} delta={d} theta_w={t} mu_w={mu}",
                           ["radial", "--model", model, "--delta", str(d), "--theta-w", str(t),
                            "--mu-w", str(mu), "--points", "5", "--json", "-"], None)


def _scene(hopper, model="mn", delta=30.0, mu_w=0.3, method="fe", fe=None):
    lines = ["[hopper]"] + [f"{k} = {json.dumps(v)}" for k, v in hopper.items()]
    lines += ["[material]", f'model = "{model}"', f"delta_deg = {delta}", f"mu_w = {mu_w}",
              "[solver]", f'method = "{method}"', "[output]", "probes = [[0.0, 0.0]]"]
    if method == "fe" and fe:
        lines += ["[fe]"] + [f"{k} = {json.dumps(v)}" for k, v in fe.items()]
    return "\n".join(lines) + "\n"


def section_cases(full):
    fe = None if full else {"degree": 2, "target_error": 1e-3, "wall_target_error": 1e-2,
                            "max_dofs": 60000}
    square = {"shape": "pnorm", "p": 20, "theta_w_deg": 30.0}
    ps = (2, 20, 50) if not full else (2, 4, 8, 20, 35, 50)
    for p in ps:
        yield f"pnorm p={p} mn mu_w=0.3", _scene(dict(square, p=p), fe=fe)
    mus = (0.0, 0.45, 0.7) if not full else (0.0, 0.2, 0.3, 0.4, 0.45, 0.48, 0.5, 0.7)
    for mu in mus:
        yield f"square vm mu_w={mu}", _scene(square, model="vm", mu_w=mu, fe=fe)
    for t in ((20,) if not full else (5, 10, 20)):
        yield f"square mn tilt={t}", _scene(dict(square, tilt_deg=float(t)), fe=fe)
    for offset in ((4.0,) if not full else (1.0, 2.0, 4.0, 5.0)):
        # oblong nozzle: length (offset + 1 + ratio) over width 2, aspect up to ~3 here
        yield f"nozzle offset={offset}", _scene({"shape": "nozzle", "theta_w_deg": 20.0,
                                                 "ratio": 0.5, "offset": offset}, fe=fe)
    if full:
        yield "spectral square vm", _scene(square, model="vm", method="spectral")
        yield "spectral square mn mu_w=0.45", _scene(square, mu_w=0.45, method="spectral")
    outlines = ("rounded_square.dxf", "l_shape.dxf", "slot.dxf") if not full else sorted(
        f for f in os.listdir(MESHES) if f.endswith((".dxf", ".svg", ".csv"))
        and not f.startswith(("transition", "offset_pyramid")))
    for name in outlines:
        yield f"outline {name}", _scene({"shape": "outline", "file": os.path.join(MESHES, name),
                                         "units": "mm", "height": 500.0}, fe=fe)


def classify(proc, summary):
    if proc is None:
        return "TIMEOUT", "stopped by the benchmark's --timeout"
    err = [ln for ln in proc.stderr.splitlines() if ln.startswith("fem-hopper: error:")]
    if proc.returncode == 0:
        acc = (summary or {}).get("accuracy")
        if acc is None or acc.get("resolved", True):
            return "solved", ""
        return "solved, estimate not met", "P {P:.2g}, v {v:.2g}".format(**acc)
    if (proc.returncode == 2 and len(err) == 1 and "Traceback" not in proc.stderr
            and any(p in err[0] for p in PARAMETERS) and re.search(r"\d", err[0])):
        return "refused", err[0][len("fem-hopper: error: "):]
    last = err[0] if err else (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
    return "FAILED", last[:300]


def run_case(args, scene_text, work, timeout):
    env = dict(os.environ, PYTHONPATH=ROOT, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    summary = None
    if scene_text is not None:
        path = os.path.join(work, "scene.toml")
        with open(path, "w") as f:
            f.write(scene_text)
        out = os.path.join(work, "out")
        args = ["run", path, "--out", out, "--quiet"]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, "-m", "fem_hopper", *args], env=env, cwd=work,
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, None, time.perf_counter() - t0
    seconds = time.perf_counter() - t0
    if scene_text is not None and proc.returncode == 0:
        with open(os.path.join(work, "out", "summary.json")) as f:
            summary = json.load(f)
    return proc, summary, seconds


def machine():
    import numpy
    import scipy
    versions = {"python": platform.python_version(), "numpy": numpy.__version__,
                "scipy": scipy.__version__}
    try:
        import dolfinx
        versions["dolfinx"] = dolfinx.__version__
    except ImportError:
        pass
    return {"platform": platform.platform(), "cpu_count": os.cpu_count(), **versions}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--full", action="store_true", help="the whole grid of issue 10")
    parser.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    parser.add_argument("--only", choices=("radial", "sections"), help="one part of the grid")
    parser.add_argument("--timeout", type=float, default=3600.0, help="seconds per case")
    args = parser.parse_args()
    cases = []
    if args.only in (None, "radial"):
        cases += list(radial_cases(args.full))
    if args.only in (None, "sections"):
        cases += [(name, None, text) for name, text in section_cases(args.full)]
    rows = []
    for name, cli_args, scene_text in cases:
        with tempfile.TemporaryDirectory() as work:
            proc, summary, seconds = run_case(cli_args, scene_text, work, args.timeout)
        outcome, detail = classify(proc, summary)
        rows.append({"case": name, "outcome": outcome, "detail": detail, "seconds": seconds})
        print(f"{name:45s} {outcome:26s} {seconds:7.2f} s  {detail[:110]}", flush=True)
    counts = {}
    for r in rows:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    info = machine()
    os.makedirs(args.out, exist_ok=True)
    stem = "hard_cases" + (f"_{args.only}" if args.only else "")
    with open(os.path.join(args.out, stem + ".json"), "w") as f:
        json.dump({"machine": info, "full": args.full, "rows": rows, "counts": counts}, f, indent=1)
    lines = ["# Hard cases benchmark", "",
             "Machine: " + ", ".join(f"{k} {v}" for k, v in info.items()), "",
             ("Grid: full (issue 10)." if args.full else
              "Grid: REDUCED (default; `--full` for the grid of issue 10): FE at degree 2, "
              "fe.target_error = 1e-3, fe.wall_target_error = 1e-2, fe.max_dofs = 60000."),
             "Times are wall clock of the whole command on 2 cores shared with other work.", "",
             "Outcomes: " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())), "",
             "| case | outcome | seconds | message / estimate |", "|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['outcome']} | {r['seconds']:.2f} | "
                     f"{r['detail'].replace('|', '/')} |")
    with open(os.path.join(args.out, stem + ".md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return 1 if counts.get("FAILED") or counts.get("TIMEOUT") else 0


if __name__ == "__main__":
    sys.exit(main())
