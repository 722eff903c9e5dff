"""Benchmark: the resident memory of adaptive FE runs per dof, behind ``fem/memory.py``.

Run from the project root:  ``.venv/bin/python bench/bench_memory.py``

Each case runs in its own process (``--case``, internal): a demo scene with ``--set``
overrides, solved in process after the imports; printed are the dofs of each cycle, the
dofs the memory budget allowed after it (``memory_dofs``), the process's resident memory
at the start of the solve and its peak (``VmHWM``), and their difference per dof of the
last mesh.  The cases: the MN square of ``make demo`` (P3, two cycles) and the MN cone at
``fe.target_error = 1e-6``, ``fe.degree = 3`` (four cycles, about 300 000 dofs, 1.5 min).
Prints only.
"""

import argparse
import subprocess
import sys
import time

CASES = (("demos/square_mn.toml",), ("demos/cone_mn.toml", "fe.target_error=1e-6", "fe.degree=3"))


def _status_bytes(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    return None


def case(scene, overrides):
    import importlib

    from fem_hopper import api

    for module in ("dolfinx", "gmsh"):  # the imports' memory is the baseline
        importlib.import_module(module)

    base = _status_bytes("VmRSS")
    t0 = time.perf_counter()
    sol = api.solve(scene, method="fe", quiet=True, overrides=overrides)
    peak = _status_bytes("VmHWM")  # the adaptive run reset it at its start
    cycles = sol.info["cycles"]
    print(f"| {' '.join([scene] + list(overrides))} | {[c['dofs'] for c in cycles]} | "
          f"{[c.get('memory_dofs') for c in cycles]} | {base / 1e9:.2f} | {peak / 1e9:.2f} | "
          f"{(peak - base) / cycles[-1]['dofs'] / 1e3:.1f} | {time.perf_counter() - t0:.1f} |",
          flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        return case(args.case[0], args.case[1:])
    print("| case | dofs per cycle | memory_dofs | start GB | peak GB | kB per dof | s |")
    print("|---|---|---|---|---|---|---|")
    for scene, *overrides in CASES:
        subprocess.run([sys.executable, __file__, "--case", scene, *overrides], check=True)


if __name__ == "__main__":
    main()
