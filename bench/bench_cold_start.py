"""Benchmark: the first ``make demo`` after ``make setup`` (the issue's cold-start target).

Run from the project root:  ``.venv/bin/python bench/bench_cold_start.py [--cold-demo]``

With dolfinx's compiled-form cache emptied into a temporary folder (``XDG_CACHE_HOME``,
which dolfinx's JIT ``cache_dir`` follows on 0.5 and 0.9), it runs as subprocesses

1. ``--cold-demo`` only: the demo on the empty cache (what a first run without
   ``make setup`` costs; its own empty cache);
2. set-up's warm-up, ``python -m fem_hopper.warmup demos/square_mn.toml`` (the Makefile's
   ``.venv/.forms`` step);
3. the demo, ``fem-hopper run demos/square_mn.toml --out DIR`` (``make demo``): the target
   is its ``total_seconds`` in ``summary.json`` <= 10 s;
4. the demo again (everything cached: what is left is the solve itself).

For each: wall and CPU seconds (children's user + system: the machine may be shared, the
load average is recorded; ``total_cpu_seconds`` of the summary is the solve's own CPU
time), the compiled modules the step added to the cache (the demo
after the warm-up must add none), ``total_seconds`` and the per-law split of the solve
(``info``: mesh, compile, assemble, solve, estimate seconds; adaptive cycles).

Results: a section per platform (OS and dolfinx version) in ``bench/results/cold_start.md``
(``--results``), other platforms' sections are kept; ``tools/check-debian13.sh --demo``
runs this inside the Debian 13 root and merges its section back.
"""

import argparse
import glob
import json
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join("demos", "square_mn.toml")
TARGET_SECONDS = 10.0


def _children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _modules(cache):
    return set(glob.glob(os.path.join(cache, "fenics", "libffcx_*.so")))


def _step(name, argv, cache, summary=None):
    env = dict(os.environ, XDG_CACHE_HOME=cache, MPLBACKEND="Agg")
    before, cpu0, t0 = _modules(cache), _children_cpu(), time.perf_counter()
    load = os.getloadavg()[0]
    run = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    if run.returncode:
        sys.exit(f"bench_cold_start: {name} failed (exit {run.returncode}):\n{run.stderr[-2000:]}")
    row = {"step": name, "wall_seconds": wall, "cpu_seconds": cpu, "load_before": load,
           "compiled_modules": len(_modules(cache) - before)}
    if summary:
        with open(summary) as f:
            s = json.load(f)
        row["total_seconds"] = s["total_seconds"]
        row["total_cpu_seconds"] = s.get("total_cpu_seconds")
        row["laws"] = {}
        for model, info in _infos(s).items():
            row["laws"][model] = {k: info.get(k) for k in (
                "mesh_seconds", "compile_seconds", "assemble_seconds", "solve_seconds",
                "estimate_seconds", "total_seconds", "dofs")}
            row["laws"][model]["cycles"] = len(info.get("cycles", []))
            row["laws"][model]["dofs"] = info.get("dofs") or s.get("dofs")
        row["accuracy"] = {k: s["accuracy"].get(k) for k in ("P", "v", "wall_max", "resolved")}
    print(f"{name}: wall {wall:.1f} s, cpu {cpu:.1f} s, {row['compiled_modules']} modules compiled"
          + (f", total_seconds {row['total_seconds']:.1f}" if summary else ""), flush=True)
    return row


def _infos(summary):
    """Per-law solver info: the main law's ``info``; the other's is in its own file."""
    return {summary["scene"]["material"]["model"]: summary.get("info", {})}


def measure(cold_demo=False):
    exe = sys.executable
    demo = lambda out: [exe, "-m", "fem_hopper", "run", SCENE, "--out", out]  # noqa: E731
    rows = []
    with tempfile.TemporaryDirectory(prefix="fem_hopper-cold-") as tmp:
        if cold_demo:
            cold = os.path.join(tmp, "cold-cache")
            out = os.path.join(tmp, "cold-demo")
            rows.append(_step("demo, empty cache (no set-up)", demo(out), cold,
                              os.path.join(out, "summary.json")))
            shutil.rmtree(cold, ignore_errors=True)
        cache = os.path.join(tmp, "cache")
        rows.append(_step("set-up warm-up (python -m fem_hopper.warmup)",
                          [exe, "-m", "fem_hopper.warmup", SCENE], cache))
        for name, sub in (("first make demo after set-up", "demo1"), ("demo again", "demo2")):
            out = os.path.join(tmp, sub)
            rows.append(_step(name, demo(out), cache, os.path.join(out, "summary.json")))
    return rows


def platform_label():
    import dolfinx

    os_name = platform.platform()
    try:
        with open("/etc/os-release") as f:
            fields = dict(line.rstrip().split("=", 1) for line in f if "=" in line)
        os_name = fields.get("PRETTY_NAME", os_name).strip('"')
    except OSError:
        pass
    return f"{os_name}, dolfinx {dolfinx.__version__}"


def versions():
    import dolfinx
    import ffcx
    import numpy
    import ufl

    return (f"python {platform.python_version()}, dolfinx {dolfinx.__version__}, ffcx "
            f"{ffcx.__version__}, ufl {ufl.__version__}, numpy {numpy.__version__}; "
            f"{platform.machine()}, {os.cpu_count()} CPUs, {platform.platform()}")


def section(rows, label, commit):
    lines = [f"<!-- platform: {label} -->", f"## {label}", "",
             f"Commit `{commit}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {versions()}.",
             "", "| step | wall s | CPU s | load | modules compiled | total_seconds | total_cpu_seconds |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        total = f"{r['total_seconds']:.1f}" if "total_seconds" in r else ""
        cpu = f"{r['total_cpu_seconds']:.1f}" if r.get("total_cpu_seconds") is not None else ""
        lines.append(f"| {r['step']} | {r['wall_seconds']:.1f} | {r['cpu_seconds']:.1f} | "
                     f"{r['load_before']:.1f} | {r['compiled_modules']} | {total} | {cpu} |")
    first = next((r for r in rows if r["step"].startswith("first make demo")), None)
    if first:
        met = "met" if first["total_seconds"] <= TARGET_SECONDS else "NOT met"
        cpu = first.get("total_cpu_seconds")
        lines += ["", f"Target `total_seconds` <= {TARGET_SECONDS:g} s for the first demo after "
                  f"set-up: {met} ({first['total_seconds']:.1f} s wall"
                  + (f", {cpu:.1f} s CPU" if cpu is not None else "")
                  + f"; the machine's load average was {first['load_before']:.1f} on "
                  f"{os.cpu_count()} CPUs)."]
        for model, t in first.get("laws", {}).items():
            lines.append(f"Where the {model} solve's time went: " + ", ".join(
                f"{k.replace('_seconds', '')} {v:.1f} s" for k, v in t.items()
                if k.endswith("_seconds") and v is not None)
                + f" ({t['cycles']} adaptive cycles, {t['dofs']} dofs).")
        lines.append(f"Accuracy record of the demo: {json.dumps(first.get('accuracy'))}.")
    return "\n".join(lines) + "\n"


def merge(path, text, label):
    """Replace the section of ``label`` in the results file, keep the others."""
    head = ("# Cold start: the first `make demo` after `make setup`\n\n"
            "From `bench/bench_cold_start.py` (see its docstring); one section per platform.\n\n")
    old = open(path).read() if os.path.exists(path) else head
    pattern = re.compile(rf"<!-- platform: {re.escape(label)} -->\n.*?(?=<!-- platform: |\Z)", re.S)
    new = pattern.sub(lambda m: text + "\n", old) if pattern.search(old) else old.rstrip("\n") + "\n\n" + text
    with open(path, "w") as f:
        f.write(new)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cold-demo", action="store_true",
                        help="also time the demo on an empty cache without the warm-up")
    parser.add_argument("--results", default=os.path.join(ROOT, "bench", "results", "cold_start.md"))
    args = parser.parse_args(argv)
    rows = measure(args.cold_demo)
    label = platform_label()
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                capture_output=True, text=True).stdout.strip() or "unknown"
    except OSError:
        commit = "unknown"
    text = section(rows, label, commit)
    merge(args.results, text, label)
    with open(os.path.splitext(args.results)[0] + ".json", "a") as f:
        f.write(json.dumps({"platform": label, "commit": commit, "rows": rows}) + "\n")
    print(text)


if __name__ == "__main__":
    main()
