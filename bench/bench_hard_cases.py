"""Benchmark of hard physical cases: each either solves with its accuracy estimate met, or
exits 2 naming the parameter and the limit.

Run from the project root::

    python3 bench/bench_hard_cases.py [--full] [--only radial|sections] [--jobs 2]
        [--case REGEX --label NAME]

Every case is what ``fem-hopper`` does for a user, classified:

* ``solved``: exit 0 and the solver's own estimate meets its target (radial: the
  command refuses an unresolved profile, so exit 0 is resolved; FE/spectral:
  ``accuracy.resolved``);
* ``solved, estimate not met``: exit 0 with ``resolved: false`` (a warning was printed);
* ``refused``: exit 2 with one line naming a parameter (``mu_w``, ``delta``, ...) and a
  number (the limit);
* ``refused, estimate too large``: exit 2 because an adaptive run stopped with an
  estimated error above ``solver.max_error`` (the budget, e.g. ``fe.max_dofs``, is named);
* ``FAILED``: anything else (a traceback, another exit status, a refusal that names no
  parameter); ``TIMEOUT``: stopped after ``--timeout`` seconds.

Right cones run in-process (``fem_hopper.cli.main`` with the case's argv, its stdout and
stderr captured, any other exception a FAILED row) on a pool of ``--jobs`` processes,
so the ~1000 cases of ``--full`` take minutes; every ``--cli-sample``-th case is run
again as a subprocess to check that the command's exit status and message agree.
Against physics: a solved cone is compared with the independent shooting solver
(:func:`fem_hopper.radial.shoot_radial`), and each line (model, delta, theta_w) of
the grid is checked for consistency (the solved mu_w form one interval; a quoted
limit lies between the largest solved and the smallest refused mu_w).

Sections (FE, spectral) run ``fem-hopper run`` as a subprocess each.  The default grid
is reduced (FE at degree 2 with ``fe.target_error = 1e-3``, a few points per axis);
``--full`` runs the grid of issue 10 (VM delta to 59, MN delta to the verified 88,
theta_w 5..60, mu_w 0..1, p 2..50, tilt to 20, aspect ratios to 6, every shipped
outline) with the FE settings of ``--fe KEY=VALUE`` (default: those of the reduced
grid, recorded in the table header).  Writes ``hard_cases[_<part>].md`` and ``.json``
with the machine and versions.  ``--case REGEX`` runs only the cases whose name matches
(to re-run a few rows of a long grid); its tables are written as
``hard_cases[_<part>]_<label>`` so that the whole grid's tables are not overwritten;
``bench/hard_cases_merge.py sections LABEL "when, commit, load"`` then puts those rows
into the whole grid's tables, marked ``[LABEL]`` with the note as legend.
``--logs DIR`` keeps each section case's timestamped progress lines.
"""

import argparse
import contextlib
import io
import json
import math
import multiprocessing
import os
import platform
import re
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from types import SimpleNamespace

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MESHES = os.path.join(ROOT, "meshes")
PARAMETERS = ("mu_w", "delta", "theta_w", "hopper.", "fe.", "spectral.", "material.", "solver.")
REDUCED_FE = {"degree": 2, "target_error": 1e-3, "wall_target_error": 1e-2, "max_dofs": 60000}
SHOOTING_TOL = 1e-6  # relative difference in P accepted between collocation and shooting


# -- the grid ------------------------------------------------------------------------
def radial_cases(full):
    deltas = {"vm": (20, 40, 59) if not full else (10, 20, 30, 40, 50, 55, 59),
              "mn": (20, 50, 80, 88) if not full else (10, 20, 30, 40, 50, 60, 70, 80, 85, 88)}
    thetas = (5, 30, 60) if not full else (5, 10, 20, 30, 40, 50, 60)
    mus = (0.0, 0.3, 0.6, 1.0) if not full else (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)
    for model, ds in deltas.items():
        for d in ds:
            for t in thetas:
                for mu in mus:
                    yield {"case": f"radial {model} delta={d} theta_w={t} mu_w={mu}",
                           "params": {"model": model, "delta": d, "theta_w": t, "mu_w": mu},
                           "argv": ["radial", "--model", model, "--delta", str(d), "--theta-w",
                                    str(t), "--mu-w", str(mu), "--points", "9", "--json", "-"]}


def _scene(hopper, model="mn", delta=30.0, mu_w=0.3, method="fe", fe=None):
    lines = ["[hopper]"] + [f"{k} = {json.dumps(v)}" for k, v in hopper.items()]
    lines += ["[material]", f'model = "{model}"', f"delta_deg = {delta}", f"mu_w = {mu_w}",
              "[solver]", f'method = "{method}"', "[output]", "probes = [[0.0, 0.0]]"]
    if method == "fe" and fe:
        lines += ["[fe]"] + [f"{k} = {json.dumps(v)}" for k, v in fe.items()]
    return "\n".join(lines) + "\n"


def section_cases(full, fe):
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
        hopper = {"shape": "outline", "file": os.path.join(MESHES, name), "units": "mm",
                  "height": 500.0}
        if name.startswith("inkscape_"):  # drawn on a page: apex at its centre (meshes/README.md)
            hopper["apex"] = [300.0, -300.0]
        yield f"outline {name}", _scene(hopper, fe=fe)
    if full:  # sharp corners given a 10 mm radius (hopper.corner_radius, geometry/fillet.py)
        for name in ("chamfered_square.dxf", "slot.dxf", "l_shape.dxf"):
            hopper = {"shape": "outline", "file": os.path.join(MESHES, name), "units": "mm",
                      "height": 500.0, "corner_radius": 10.0}
            yield f"outline {name} corner_radius=10", _scene(hopper, fe=fe)


# -- outcome of one command ------------------------------------------------------------
def classify(proc, summary):
    if proc is None:
        return "TIMEOUT", "stopped by the benchmark's --timeout"
    err = [ln for ln in proc.stderr.splitlines() if ln.startswith("fem-hopper: error:")]
    if proc.returncode == 0:
        acc = (summary or {}).get("accuracy")
        if acc is None or acc.get("resolved", True):
            return "solved", ""
        # the warning says why (a budget: "the next mesh would need about N dofs > fe.max_dofs")
        why = [ln.split("not met", 1)[1].strip(" :") for ln in proc.stderr.splitlines()
               if "warning:" in ln and "not met" in ln]
        return "solved, estimate not met", "P {P:.2g}, v {v:.2g}".format(**acc) + (
            f"; {why[0][:200]}" if why else "")
    if proc.returncode == 2 and len(err) == 1 and "solver.max_error" in err[0]:
        # an adaptive run stopped far short of its target: no result, and said so
        return "refused, estimate too large", err[0][len("fem-hopper: error: "):]
    if (proc.returncode == 2 and len(err) == 1 and "Traceback" not in proc.stderr
            and any(p in err[0] for p in PARAMETERS) and re.search(r"\d", err[0])):
        return "refused", err[0][len("fem-hopper: error: "):]
    last = err[0] if err else (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
    return "FAILED", last[:300]


def _env():
    return dict(os.environ, PYTHONPATH=ROOT, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")


def run_subprocess(args, scene_text, work, timeout, log=None):
    """``fem-hopper ARGS`` (or ``run`` of ``scene_text``) as a user runs it.

    With ``log`` (a file path) the run prints its progress lines (no ``--quiet``) and its
    stderr is written there, each line prefixed with the seconds since the start, so that
    a slow case shows where its time went.
    """
    summary = None
    if scene_text is not None:
        path = os.path.join(work, "scene.toml")
        with open(path, "w") as f:
            f.write(scene_text)
        args = ["run", path, "--out", os.path.join(work, "out")] + ([] if log else ["--quiet"])
    t0 = time.perf_counter()
    cpu0 = _children_cpu()
    # its own process group, killed whole at the timeout: subprocess.run's kill of the
    # child alone left the benchmark waiting on pipes (nozzle offset 5: 639 s for 200)
    out_file = tempfile.TemporaryFile("w+") if log else subprocess.PIPE
    child = subprocess.Popen([sys.executable, "-m", "fem_hopper", *args], env=_env(), cwd=work,
                             stdout=out_file, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
    stderr_lines = []
    if log:  # stderr read line by line as it comes, stdout into a file
        reader = threading.Thread(target=_timestamped, args=(child.stderr, t0, stderr_lines, log))
        reader.start()
    try:
        if log:
            child.wait(timeout=timeout)
        else:
            stdout, stderr = child.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(child.pid, signal.SIGKILL)
        if log:
            child.wait()
            reader.join()
        else:
            child.communicate()
        return None, None, (time.perf_counter() - t0, _children_cpu() - cpu0)
    if log:
        reader.join()
        out_file.seek(0)
        stdout, stderr = out_file.read(), "".join(stderr_lines)
        out_file.close()
    seconds = (time.perf_counter() - t0, _children_cpu() - cpu0)
    proc = SimpleNamespace(returncode=child.returncode, stdout=stdout, stderr=stderr)
    if scene_text is not None and proc.returncode == 0:
        with open(os.path.join(work, "out", "summary.json")) as f:
            summary = json.load(f)
    return proc, summary, seconds


def _timestamped(stream, t0, lines, log):
    """Copy ``stream`` to ``lines`` and to the file ``log`` with elapsed seconds in front."""
    with open(log, "w") as f:
        for line in stream:
            lines.append(line)
            f.write(f"[{time.perf_counter() - t0:8.1f} s] {line}")
            f.flush()


def _children_cpu():
    """CPU seconds (user + system) of this process's waited-for children so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


class _Timeout(BaseException):
    """Raised by SIGALRM in a worker: not an error any layer of the command catches."""


def _alarm(signum, frame):
    raise _Timeout()


def run_in_process(argv, timeout):
    """``fem_hopper.cli.main(argv)`` with its output captured: ``(proc, seconds)``.

    ``proc`` has the ``returncode``, ``stdout`` and ``stderr`` a subprocess would have;
    an exception escaping ``main`` (a subprocess would print its traceback and exit 1)
    is written to ``stderr`` with exit 1; ``None`` after ``timeout`` seconds.
    """
    from fem_hopper.cli import main

    out, err = io.StringIO(), io.StringIO()
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(max(1, math.ceil(timeout)))
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(list(argv))
    except _Timeout:
        return None, time.perf_counter() - t0
    except BaseException:  # noqa: BLE001 - exactly what the command line would not survive
        err.write(traceback.format_exc())
        status = 1
    finally:
        signal.alarm(0)
    return SimpleNamespace(returncode=status, stdout=out.getvalue(),
                           stderr=err.getvalue()), time.perf_counter() - t0


def shooting_check(params, stdout):
    """Compare the command's profile with :func:`shoot_radial`: ``(agrees, text)``.

    ``agrees`` is None when shooting gives no answer (its secant may not converge where
    the wall condition is very steep in the axis stress): no verdict then.
    """
    import numpy as np

    from fem_hopper.materials import make_material
    from fem_hopper.radial import shoot_radial

    profile = json.loads(stdout)
    theta, P = np.array(profile["theta"]), np.array(profile["P"])
    material = make_material(params["model"], delta_deg=params["delta"])
    try:
        shot = shoot_radial(material, math.radians(params["theta_w"]), params["mu_w"], theta,
                            rtol=1e-11, Trr0_guess=profile["T_rr"][0])
    except Exception as exc:  # noqa: BLE001 - a verdict of the check, not of the case
        return None, f"shooting: no answer ({type(exc).__name__})"
    diff = float(np.max(np.abs(shot["P"] - P)) / np.max(np.abs(P)))
    return diff <= SHOOTING_TOL, f"shooting dP {diff:.1e}"


def radial_worker(task):
    """One right-cone case in this process (pool worker)."""
    case, timeout, shooting = task
    proc, seconds = run_in_process(case["argv"], timeout)
    outcome, detail = classify(proc, None)
    row = {"case": case["case"], "params": case["params"], "outcome": outcome,
           "detail": detail, "seconds": seconds}
    if outcome == "solved" and shooting:
        agrees, row["detail"] = shooting_check(case["params"], proc.stdout)
        if agrees is False:
            row["outcome"] = "solved, shooting disagrees"
    return row


def cli_sample(cases, rows, every, timeout):
    """Run every ``every``-th case as a subprocess: rows of disagreeing outcomes."""
    checked, disagree = 0, []
    for case, row in list(zip(cases, rows))[::every]:
        with tempfile.TemporaryDirectory() as work:
            proc, _, _ = run_subprocess(case["argv"], None, work, timeout)
        outcome, detail = classify(proc, None)
        checked += 1
        same = outcome == row["outcome"].split(",")[0] and (
            outcome != "refused" or detail == row["detail"])
        if not same:
            disagree.append(f"{case['case']}: in-process {row['outcome']}, CLI {outcome} {detail}")
    return checked, disagree


# -- physics of the radial grid ------------------------------------------------------
_LIMIT = re.compile(r"about mu_w = ([0-9.e+-]+)|must stay below ([0-9.e+-]+)")


def quoted_limit(detail):
    m = _LIMIT.search(detail)
    return float(m.group(1) or m.group(2)) if m else None


def consistency(rows):
    """Notes on each grid line (model, delta, theta_w) whose outcomes contradict physics."""
    lines = {}
    for r in rows:
        p = r["params"]
        lines.setdefault((p["model"], p["delta"], p["theta_w"]), []).append(r)
    notes, limits = [], {}
    for key, line in sorted(lines.items()):
        line.sort(key=lambda r: r["params"]["mu_w"])
        solved = [i for i, r in enumerate(line) if r["outcome"] == "solved"]
        label = "{} delta={} theta_w={}".format(*key)
        if solved and solved != list(range(solved[0], solved[-1] + 1)):
            notes.append(f"{label}: solved mu_w not one interval")
        top = line[solved[-1]]["params"]["mu_w"] if solved else None
        for r in line:
            limit = quoted_limit(r["detail"]) if r["outcome"] == "refused" else None
            if limit is None:
                continue
            if "about" in r["detail"]:  # the continuation's limit of this cone
                limits.setdefault(key, limit)
            if top is not None and limit < top:
                notes.append(f"{label}: quoted limit {limit:g} below the solved mu_w = {top:g}")
            if limit > r["params"]["mu_w"]:
                notes.append(f"{label}: quoted limit {limit:g} above the refused "
                             f"mu_w = {r['params']['mu_w']:g}")
    return notes, limits


def limits_table(limits):
    """Markdown: the continuation's quoted mass-flow limit against delta, per theta_w."""
    models = sorted({k[0] for k in limits})
    out = []
    for model in models:
        deltas = sorted({k[1] for k in limits if k[0] == model})
        thetas = sorted({k[2] for k in limits if k[0] == model})
        out += [f"Quoted mass-flow limits, {model} (rows theta_w, columns delta; - where no "
                "refusal quoted one):", "",
                "| theta_w | " + " | ".join(str(d) for d in deltas) + " |",
                "|---" * (len(deltas) + 1) + "|"]
        for t in thetas:
            cells = [f"{limits[(model, d, t)]:.4g}" if (model, d, t) in limits else "-"
                     for d in deltas]
            out.append(f"| {t} | " + " | ".join(cells) + " |")
        out.append("")
    return out


# -- the run -----------------------------------------------------------------------------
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


def selected(cases, pattern, name=lambda c: c):
    """The cases whose name matches ``pattern`` (all without one)."""
    return [c for c in cases if pattern is None or re.search(pattern, name(c))]


def run_radial(args, print_row):
    cases = selected(list(radial_cases(args.full)), args.case, lambda c: c["case"])
    tasks = [(c, args.timeout, not args.no_shooting) for c in cases]
    t0 = time.perf_counter()
    rows = []
    # fork: the workers inherit the imported package; one task at a time each, so a
    # slow case does not hold back a batch
    with multiprocessing.get_context("fork").Pool(max(1, args.jobs)) as pool:
        for row in pool.imap(radial_worker, tasks, chunksize=1):
            rows.append(row)
            print_row(row)
    wall = time.perf_counter() - t0
    checked, disagree = cli_sample(cases, rows, args.cli_sample, args.timeout) \
        if args.cli_sample else (0, [])
    notes, limits = consistency(rows)
    header = [f"Right cones in-process (`fem_hopper.cli.main`, {args.jobs} worker processes): "
              f"{len(rows)} cases in {wall:.0f} s wall. Solved cones compared with the "
              f"shooting solver (P to {SHOOTING_TOL:g} relative)"
              + (" [skipped: --no-shooting]" if args.no_shooting else "") + ".",
              f"CLI sample (every {args.cli_sample}th case as a subprocess): {checked} run, "
              f"{len(disagree)} disagree" + "".join(f"\n- {d}" for d in disagree), "",
              "Consistency of each (model, delta, theta_w) line: "
              + ("no contradiction." if not notes else "".join(f"\n- {n}" for n in notes)), ""]
    return rows, header + limits_table(limits), {"wall_seconds": wall, "cli_checked": checked,
                                                 "cli_disagree": disagree, "notes": notes}


def run_sections(args, print_row):
    # the reduced grid's FE settings unless --fe gives others (--full without --fe: defaults)
    fe = dict({} if args.full else REDUCED_FE, **_fe_settings(args.fe)) or None
    rows = []
    for name, text in selected(section_cases(args.full, fe), args.case, lambda c: c[0]):
        with tempfile.TemporaryDirectory() as work:
            log = None
            if args.logs:
                os.makedirs(args.logs, exist_ok=True)
                log = os.path.join(args.logs, re.sub(r"[^A-Za-z0-9.=_-]+", "_", name) + ".log")
            proc, summary, (seconds, cpu) = run_subprocess(None, text, work, args.timeout, log)
        outcome, detail = classify(proc, summary)
        rows.append({"case": name, "outcome": outcome, "detail": detail, "seconds": seconds,
                     "cpu_seconds": cpu})
        print_row(rows[-1])
    settings = ", ".join(f"fe.{k} = {v}" for k, v in (fe or {}).items()) or "the FE defaults"
    return rows, [f"Sections: `fem-hopper run` per case as a subprocess, timeout "
                  f"{args.timeout:g} s, FE settings: {settings}.", ""], {"fe": fe}


def _fe_settings(pairs):
    out = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        out[key.strip()] = json.loads(value)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--full", action="store_true", help="the whole grid of issue 10")
    parser.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    parser.add_argument("--only", choices=("radial", "sections"), help="one part of the grid")
    parser.add_argument("--timeout", type=float, default=3600.0, help="seconds per case")
    parser.add_argument("--jobs", type=int, default=2, help="processes for the right cones")
    parser.add_argument("--cli-sample", type=int, default=25, metavar="K",
                        help="run every K-th right cone also as a subprocess (0: none)")
    parser.add_argument("--no-shooting", action="store_true",
                        help="skip the shooting cross-check of solved cones")
    parser.add_argument("--fe", action="append", default=[], metavar="KEY=VALUE",
                        help="FE setting of the sections (JSON value), repeatable")
    parser.add_argument("--case", metavar="REGEX",
                        help="only the cases whose name matches (e.g. 'inkscape_')")
    parser.add_argument("--logs", metavar="DIR",
                        help="sections: keep each case's progress lines (timestamped) in DIR")
    parser.add_argument("--label", default="rerun",
                        help="suffix of the tables of a --case run (default: rerun)")
    args = parser.parse_args()

    stem = "hard_cases" + (f"_{args.only}" if args.only else "")
    if args.case is not None:  # a few rows: never overwrite the whole grid's tables
        stem += f"_{args.label}"
    done = []

    def print_row(r):
        print(f"{r['case']:45s} {r['outcome']:26s} {r['seconds']:7.2f} s  {r['detail'][:110]}",
              flush=True)
        done.append(r)
        # a long run stopped early still leaves its rows, labelled as partial
        write_tables(args, stem, done, ["PARTIAL: the run was still going (or was stopped) after "
                                        f"{len(done)} cases; command line: "
                                        f"`{' '.join(sys.argv[1:])}`.", ""], {})

    rows, header, extra = [], [], {}
    for part, runner in (("radial", run_radial), ("sections", run_sections)):
        if args.only in (None, part):
            part_rows, part_header, extra[part] = runner(args, print_row)
            rows += part_rows
            header += part_header
    counts = write_tables(args, stem, rows, header, extra)
    bad = ("FAILED", "TIMEOUT", "solved, shooting disagrees")
    return 1 if any(counts.get(b) for b in bad) else 0


def write_tables(args, stem, rows, header, extra):
    """The JSON and Markdown tables named ``stem`` in ``args.out``; returns the outcome counts."""
    counts = {}
    for r in rows:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    info = machine()
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, stem + ".json"), "w") as f:
        json.dump({"machine": info, "full": args.full, "rows": rows, "counts": counts,
                   **extra}, f, indent=1)
    lines = ["# Hard cases benchmark", "",
             "Machine: " + ", ".join(f"{k} {v}" for k, v in info.items()), "",
             "Grid: full (issue 10)." if args.full else
             "Grid: REDUCED (default; `--full` for the grid of issue 10).",
             *([f"Only the cases matching `--case {args.case}`."] if args.case else []),
             "Times are wall clock of each case on 2 cores shared with other work; sections also "
             "give the CPU seconds of the command (its process, user + system).", "",
             *header,
             "Outcomes: " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())), "",
             "| case | outcome | seconds (wall / CPU) | message / estimate / check |",
             "|---|---|---|---|"]
    for r in rows:
        cpu = f" / {r['cpu_seconds']:.1f}" if r.get("cpu_seconds") is not None else ""
        lines.append(f"| {r['case']} | {r['outcome']} | {r['seconds']:.2f}{cpu} | "
                     f"{r['detail'].replace('|', '/')} |")
    with open(os.path.join(args.out, stem + ".md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return counts


if __name__ == "__main__":
    sys.exit(main())
