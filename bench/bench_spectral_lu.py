"""Benchmark: the sparse LU of the spectral Jacobian, SuperLU against MUMPS orderings.

Run from the project root:  ``.venv/bin/python bench/bench_spectral_lu.py``

The matrix: the last Jacobian factored in the solve of the square p = 20 (MN,
theta_w = delta = 30, mu_w = 0.3) at (26, 45), 5903 unknowns.  Rows: SciPy's SuperLU
(COLAMD), and MUMPS through :class:`fem_hopper.spectral.linear.MumpsFactor` with the
orderings ``ICNTL(7)`` and pivot thresholds ``CNTL(1)`` of its docstring's table: CPU
time of the factorisation (best of 2), MUMPS's flop count (``RINFOG(3)``) and entries
in the factors (``INFOG(29)``), the ordering MUMPS really used (``INFOG(7)``), and the
relative residual ``|J x - b| / |b|`` of one solve without and with the refinement
step.  Also the time to import petsc4py (a fresh interpreter), which
:data:`~fem_hopper.spectral.linear.MUMPS_MIN_UNKNOWNS` weighs.  Writes
``bench/results/spectral_lu.md``.
"""

import os
import platform
import subprocess
import sys
import time

import numpy as np

from fem_hopper import progress
from fem_hopper.geometry.shapes import PNorm
from fem_hopper.materials import make_material
from fem_hopper.spectral import linear, newton, solve_spectral

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ORDERINGS = [({}, "default (7: auto)"), ({"mat_mumps_icntl_7": 0}, "0 (AMD)"),
             ({"mat_mumps_icntl_7": 6}, "6 (QAMD)"), ({"mat_mumps_icntl_7": 2}, "2 (AMF)"),
             ({"mat_mumps_icntl_7": 2, "mat_mumps_cntl_1": 0.1}, "2 (AMF), CNTL(1) = 0.1"),
             ({"mat_mumps_icntl_7": 2, "mat_mumps_cntl_1": 1.0}, "2 (AMF), CNTL(1) = 1.0")]


def final_jacobian():
    """The last matrix the solve of the square at (26, 45) factors."""
    seen = []
    original = newton._factorize

    def keep(J, it, label):
        seen.append(J.copy())
        return original(J, it, label)

    newton._factorize = keep
    try:
        solve_spectral(PNorm(30.0, 20), make_material("mn", 30.0), 0.3, n_theta=26, n_phi=45, estimate=False)
    finally:
        newton._factorize = original
    return seen[-1]


def _residual(J, x, b):
    return float(np.linalg.norm(J @ x - b) / np.linalg.norm(b))


def main():
    progress.set_quiet(True)
    J = final_jacobian()
    b = np.random.default_rng(0).standard_normal(J.shape[0])
    rows = []
    cpu = []
    for _ in range(2):
        c0 = time.process_time()
        f = linear.factorize(J, backend="superlu")
        cpu.append(time.process_time() - c0)
    x = f.solve(b)
    rows.append(["SuperLU (COLAMD)", f"{min(cpu):.2f}", "", f"{f._lu.L.nnz + f._lu.U.nnz:.2e}", "",
                 f"{_residual(J, x, b):.1e}", ""])
    saved = dict(linear.MUMPS_OPTIONS)
    try:
        for options, name in ORDERINGS:
            linear.MUMPS_OPTIONS.clear()
            linear.MUMPS_OPTIONS.update(options)
            cpu = []
            for _ in range(2):
                c0 = time.process_time()
                f = linear.factorize(J, backend="mumps")
                cpu.append(time.process_time() - c0)
            F = f._ksp.getPC().getFactorMatrix()
            rows.append([f"MUMPS {name}", f"{min(cpu):.2f}", f"{F.getMumpsRinfog(3):.2e}",
                         f"{F.getMumpsInfog(29):.2e}", str(F.getMumpsInfog(7)),
                         f"{_residual(J, f.solve(b, refine=False), b):.1e}", f"{_residual(J, f.solve(b), b):.1e}"])
            print(rows[-1], flush=True)
    finally:
        linear.MUMPS_OPTIONS.clear()
        linear.MUMPS_OPTIONS.update(saved)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "from petsc4py import PETSc; PETSc.COMM_SELF.getSize()"], check=True)
    import_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    import_s -= time.perf_counter() - t0
    lines = ["# The sparse LU of the spectral Jacobian", "",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} "
             f"(shared: CPU times are inflated by the load); {time.strftime('%Y-%m-%d %H:%M')}.", "",
             f"Matrix: the last Jacobian factored by the square p = 20 (MN) at (26, 45): {J.shape[0]} "
             f"unknowns, {J.nnz} nonzeros.  CPU: best of 2 factorisations.  Residual: |J x - b| / |b| "
             "for a random b, one solve, and with the refinement step of `MumpsFactor.solve`.", "",
             "| factorisation | CPU (s) | flops | entries in factors | INFOG(7) | residual | refined |",
             "|---|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines += ["", f"Importing petsc4py (and initialising PETSc) in a fresh interpreter: {import_s:.2f} s.",
              "INFOG(7): the ordering used (0 AMD, 2 AMF, 4 PORD, 6 QAMD); Debian's MUMPS has "
              "neither SCOTCH (3) nor METIS (5)."]
    with open(os.path.join(ROOT, "bench", "results", "spectral_lu.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
