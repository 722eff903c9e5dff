"""Benchmark: what accuracy the spectral solver reaches on the nozzle, per second.

Run from the project root:  ``.venv/bin/python bench/bench_spectral_nozzle.py [--law mn]``

The nozzle (``Nozzle(30)``: two circles joined by their common tangents, theta_w =
delta = 30 deg, mu_w = 0.3) has a C1 wall: its curvature jumps where the arcs meet the
flat walls.  The solver's Fourier basis in ``phi`` is global, so these azimuths limit
the Fourier decay to an algebraic rate; the solver's map flat at the breaks
(:class:`fem_hopper.spectral.collocation.SegmentMap`) raises that rate (``M^-2`` to
about ``M^-4``), it does not make it geometric.  This benchmark measures it: two chains
of grids (``M`` refined at fixed ``N``, ``N`` at fixed ``M``), each grid solved alone (generic guess, grid sequencing, ``estimate=False``: the cost
of one standalone solve), the worst relative probe difference of ``P`` and ``|v|``
(``bench/bench_spectral.py``'s probes) against the finest grid and between successive
grids, the fitted rate in ``M`` (algebraic: slope of ``log difference`` against
``log M``; geometric: against ``M``) and, from that fit, the ``M`` that 1e-6 would need.
One more solve at the middle grid of the ``M`` chain without the break map and the
corner clustering (``phi_stretch = 1``) says what the node placement buys.

Writes ``bench/results/spectral_nozzle.json`` and ``spectral_nozzle.md``.
"""

import argparse
import json
import math
import os
import platform
import time

import numpy as np

from bench_spectral import NOZZLE_PROBES
from fem_hopper import progress
from fem_hopper.errors import ConvergenceError
from fem_hopper.geometry.shapes import Nozzle
from fem_hopper.materials import make_material
from fem_hopper.spectral.solver import solve_spectral

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
#: two chains: M at fixed N (the Fourier direction, where the junctions act) and N at
#: fixed M (the Chebyshev direction); the last grid of each is its reference
M_CHAIN = [(26, 33), (26, 49), (26, 65), (26, 81), (26, 97)]
N_CHAIN = [(18, 65), (22, 65), (26, 65), (30, 65), (34, 65)]  # (14, 65) stalls alone
TARGET = 1e-6
#: what the measurements say (written from the run of 2026-12-17 10:12 recorded in
#: bench/results/spectral_nozzle.json; rerun ``--markdown-only`` after editing it)
CONCLUSION = """What this says (the run recorded in `spectral_nozzle.json`):

- The velocity converges in M, algebraically: at N = 26 its worst probe against (26, 97)
  is 1.1e-4, 4.7e-5, 6.4e-6, 1.5e-6 at M = 33, 49, 65, 81 (about M^-7 from M = 49 to
  65, faster than the M^-4 the solver's break map promises; the last value, one step
  below its reference, reads low).
- P does not: refining M at N = 26 leaves successive grids 3e-4 apart, and (26, 97) (35
  Newton steps) is 1.4e-3 from every coarser M. Refining N at M = 65 brings P down
  algebraically, about N^-4 over the last grids (differences to the next grid 4.6e-4,
  2.3e-4, 1.3e-4 from N = 22 to 30), not geometrically; presumably because the map
  Theta = theta_w theta / C(phi) carries the wall's curvature jumps into the interior,
  so the fields are only finitely smooth in Theta too near the lines Phi = phi_k.
- The node placement matters but does not change the kind of convergence: without the
  break map (`phi_stretch = 1`) (26, 65) is 7.3e-3 off the (26, 97) reference, with it
  1.4e-3.
- Accuracy per second: (22, 57), the speed table's grid, 2.4-2.8 s of CPU, is within
  2.5e-4 in P of (30, 81); (30, 65) is within 1.3e-4 of (34, 65) for 9.4 s of CPU. At
  the measured N^-4, 1e-6 in P needs N of about 100, some 3 x 10^4 unknowns at M = 65,
  three times the largest grid here, which already took 11.8 s of CPU.

So the issue's nozzle target (1e-6 in 3 s) is not met by this method, and no choice of
grid or of the existing stretching options meets it. What could: a map flatter at the
breaks (phi - phi_k ~ (tau - tau_k)^5 instead of ^3, `spectral/collocation.py`
`SegmentMap`, not tried here) for the Fourier direction, and for the theta direction a
discretisation that does not carry the wall's kink into the interior (one spectral
element per smooth wall piece)."""


def _solve(law, grid, **kw):
    t0, c0 = time.perf_counter(), time.process_time()
    sol = solve_spectral(Nozzle(30.0), make_material(law, 30.0), 0.3, (0.0, 0.0, -1.0),
                         n_theta=grid[0], n_phi=grid[1], estimate=False, **kw)
    return sol, time.perf_counter() - t0, time.process_time() - c0


def _probes(sol):
    p = NOZZLE_PROBES * math.tan(math.radians(30.0))
    f = sol.evaluate(p[:, 0], p[:, 1])
    return np.trace(f["T"], axis1=-2, axis2=-1) / 3.0, f["v"]


def _difference(a, b):
    (P, v), (Pr, vr) = a, b
    eP = float(np.max(np.abs(P / Pr - 1.0)))
    ev = float(np.max(np.linalg.norm(v - vr, axis=-1) / np.linalg.norm(vr, axis=-1)))
    return max(eP, ev), eP, ev


def _chain(law, grids):
    """Solve every grid alone; one whose standalone solve fails (the solver's own coarse
    grid stalls) is solved from the previous grid's solution and marked so."""
    rows, prev = [], None
    for grid in grids:
        try:
            sol, wall, cpu = _solve(law, grid)
            start = "alone"
        except ConvergenceError as exc:
            if prev is None:
                raise
            print(f"{grid}: {exc}; from the previous grid", flush=True)
            sol, wall, cpu = _solve(law, grid, initial=prev)
            start = "from the previous grid"
        rows.append({"grid": list(grid), "unknowns": sol.info["unknowns"], "seconds": wall,
                     "cpu_seconds": cpu, "newton_iterations": sol.info["newton_iterations"],
                     "start": start, "_values": _probes(sol)})
        print(json.dumps({k: v for k, v in rows[-1].items() if k != "_values"}), flush=True)
        prev = sol
    for i, row in enumerate(rows[:-1]):
        row["vs_finest"], row["vs_finest_P"], row["vs_finest_v"] = _difference(row["_values"], rows[-1]["_values"])
        row["vs_next"] = _difference(row["_values"], rows[i + 1]["_values"])[0]
    return rows


def _fit(rows, axis):
    """Rates of the difference to the next grid in the refined direction (index ``axis``)."""
    x = np.array([r["grid"][axis] for r in rows[:-1]], float)
    d = np.array([r["vs_next"] for r in rows[:-1]])
    algebraic = float(np.polyfit(np.log(x), np.log(d), 1)[0])
    geometric = float(np.polyfit(x, np.log10(d), 1)[0])
    a, b = np.polyfit(np.log(x[-3:]), np.log(d[-3:]), 1)
    needed = float(math.exp((math.log(TARGET) - b) / a)) if a < 0 else float("inf")
    return {"algebraic": algebraic, "per_decade": -1.0 / geometric if geometric < 0 else float("inf"),
            "needed": needed}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--law", default="mn", choices=("mn", "vm"))
    ap.add_argument("--markdown-only", action="store_true",
                    help="rewrite spectral_nozzle.md from spectral_nozzle.json (no solves)")
    args = ap.parse_args()
    if args.markdown_only:
        with open(os.path.join(RESULTS, "spectral_nozzle.json")) as f:
            return write_markdown(json.load(f))
    progress.set_quiet(True)
    _solve(args.law, M_CHAIN[0])  # warm-up: imports, petsc4py
    chains = {"M": _chain(args.law, M_CHAIN), "N": _chain(args.law, N_CHAIN)}
    fits = {d: _fit(rows, 1 if d == "M" else 0) for d, rows in chains.items()}
    mid = M_CHAIN[2]
    plain, wall, cpu = _solve(args.law, mid, phi_stretch=1.0)
    reference = chains["M"][-1]["_values"]
    unclustered = {"grid": list(mid), "seconds": wall, "cpu_seconds": cpu,
                   "vs_finest": _difference(_probes(plain), reference)[0]}
    for rows in chains.values():
        for r in rows:
            del r["_values"]
    out = {"law": args.law, "chains": chains, "fits": fits, "unclustered": unclustered,
           "machine": platform.platform(), "numpy": np.__version__,
           "date": time.strftime("%Y-%m-%d %H:%M"), "load_average": os.getloadavg()[0]}
    with open(os.path.join(RESULTS, "spectral_nozzle.json"), "w") as f:
        json.dump(out, f, indent=1)
    write_markdown(out)


def write_markdown(out):
    """``spectral_nozzle.md`` from the record of :func:`main`."""
    lines = ["# Spectral solver on the nozzle: accuracy per second", "",
             f"Machine: {out['machine']}, numpy {out['numpy']}, {out['date']}, load average "
             f"{out['load_average']:.1f} at the end (2 shared cores: wall times inflated; CPU is the "
             f"quiet-machine proxy). Law {out['law']}, theta_w = delta = 30 deg, mu_w = 0.3; "
             "`bench/bench_spectral_nozzle.py`.", "",
             "Each chain refines one direction; differences are the worst probe's relative "
             "difference of P and |v| against the chain's finest grid and against the next grid.", ""]
    for d, rows in out['chains'].items():
        f = out['fits'][d]
        lines += [f"## {d} refined", "",
                  "| grid (N, M) | unknowns | Newton | wall | CPU | vs finest (P, v) | vs next grid |",
                  "|---|---|---|---|---|---|---|"]
        for r in rows:
            vs = (f"{r['vs_finest']:.1e} (P {r['vs_finest_P']:.1e}, v {r['vs_finest_v']:.1e})"
                  if "vs_finest" in r else "reference")
            nxt = f"{r['vs_next']:.1e}" if "vs_next" in r else "-"
            start = "" if r["start"] == "alone" else " (from the previous grid: alone it stalls)"
            lines.append(f"| ({r['grid'][0]}, {r['grid'][1]}){start} | {r['unknowns']} | "
                         f"{r['newton_iterations']} | {r['seconds']:.2f} s | {r['cpu_seconds']:.2f} s | "
                         f"{vs} | {nxt} |")
        if f["algebraic"] < 0:
            lines += ["", f"Difference to the next grid against {d}: algebraic fit `{d}^{f['algebraic']:.2f}`, "
                      f"geometric fit a factor 10 per {f['per_decade']:.1f} nodes; 1e-6 extrapolated "
                      f"(algebraic fit of the last three) at {d} = {f['needed']:.0f}.", ""]
        else:
            lines += ["", f"Difference to the next grid against {d}: it does not fall (fitted "
                      f"`{d}^{f['algebraic']:.2f}`): refining {d} alone does not converge the worst probe here.", ""]
    lines += [
              f"Without the break map and clustering (`phi_stretch = 1`) at {tuple(out['unclustered']['grid'])}: "
              f"{out['unclustered']['vs_finest']:.1e} against the finest grid in {out['unclustered']['cpu_seconds']:.2f} s CPU.",
              "", CONCLUSION]
    with open(os.path.join(RESULTS, "spectral_nozzle.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
