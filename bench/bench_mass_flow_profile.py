"""Where one 2-D chart point spends its CPU (issue 13's full-chart target), writing
bench/results/mass_flow_profile.md.

Run from the project root:  ``python bench/bench_mass_flow_profile.py [--law mn] [--shape rect:2]``

One chart point (theta_w = 30 deg, delta = 30 deg, the chart's grids with the richer
grid's estimate), located by :func:`fem_hopper.massflow.window.locate_mu_w`: CPU of the
solves on each grid, the number and CPU of the LU factorisations, and, on the same
grid's Jacobian, what a factorisation that kept MUMPS's symbolic analysis (numeric
factorisation only, the same matrix pattern) would cost against a full one: the bound
on what reusing the analysis along the continuation can save.
"""

import argparse
import math
import os
import platform
import time

import numpy as np
import scipy.sparse as sp

import fem_hopper.spectral.linear as linear
import fem_hopper.spectral.newton as newton_module
from fem_hopper.massflow.branch import SpectralBranch
from fem_hopper.massflow.memory import section_grids
from fem_hopper.massflow.sections import parse_section
from fem_hopper.massflow.window import locate_mu_w
from fem_hopper.materials import make_material

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", "mass_flow_profile.md")
TW30 = math.radians(30.0)


def _counting(stats):
    """``factorize`` that counts its calls and CPU (patched into the Newton module)."""
    original = linear.factorize

    def factorize(J, *args, **kwargs):
        c0 = time.process_time()
        try:
            return original(J, *args, **kwargs)
        finally:
            stats["factorizations"] += 1
            stats["factor_cpu"] += time.process_time() - c0

    return factorize


def _timed_solves(branch):
    """Wrap ``branch.solve`` to sum its CPU in ``branch.cpu``."""
    solve, branch.cpu = branch.solve, 0.0

    def timed(*args, **kwargs):
        c0 = time.process_time()
        try:
            return solve(*args, **kwargs)
        finally:
            branch.cpu += time.process_time() - c0

    branch.solve = timed


def numeric_only_refactor(J, repeats=3):
    """``(full factorisation CPU, numeric-only refactorisation CPU)`` of ``J`` by MUMPS."""
    J = sp.csr_matrix(J)
    J.sort_indices()
    full = []
    for _ in range(repeats):
        c0 = time.process_time()
        f = linear.MumpsFactor(J)
        full.append(time.process_time() - c0)
    numeric = []
    for k in range(repeats):
        c0 = time.process_time()
        f._A.zeroEntries()
        f._A.setValuesCSR(J.indptr, J.indices, J.data * (1.0 + 1e-3 * (k + 1)))
        f._A.assemble()
        f._ksp.setOperators(f._A)
        f._ksp.setUp()  # same pattern: PETSc redoes only the numeric factorisation
        numeric.append(time.process_time() - c0)
    f.close()
    return min(full), min(numeric)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--law", default="mn", choices=("vm", "mn"))
    ap.add_argument("--shape", default="rect:2")
    args = ap.parse_args()
    m, section = make_material(args.law, delta_deg=30.0), parse_section(args.shape)
    grid, rich = section_grids(section, 14, 21, True)
    branch, richer = SpectralBranch(section, m, *grid), SpectralBranch(section, m, *rich)
    _timed_solves(branch)
    _timed_solves(richer)
    stats = {"factorizations": 0, "factor_cpu": 0.0}
    newton_module.factorize = _counting(stats)
    load0, c0, t0 = os.getloadavg(), time.process_time(), time.perf_counter()
    lim = locate_mu_w(branch, TW30, richer=richer)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    newton_module.factorize = linear.factorize
    state = lim.window[-1]
    shape = section(TW30)
    from fem_hopper.spectral.solver import Problem

    prob = Problem(m, state.mu_w, shape.C, shape.dC, branch._scene.g, branch._scene.stress_scale)
    J = branch._disc.jacobian(state.u, prob, branch._disc.points(prob.C, prob.dC, prob.gravity))
    full, numeric = numeric_only_refactor(J)
    n = J.shape[0]
    lines = [f"# One chart point's CPU: {section.label}, {args.law}, theta_w = delta = 30 deg", "",
             f"Machine: {platform.platform()}, {os.cpu_count()} CPUs, numpy {np.__version__}; load at start "
             f"{load0[0]:.1f}, at end {os.getloadavg()[0]:.1f}.", "",
             "| quantity | value |", "|---|---|",
             f"| located mu_w* (error) | {lim.value:.5f} ({lim.error if lim.error is None else f'{lim.error:.2g}'}) |",
             f"| grids | {tuple(grid)} + richer {tuple(rich)} |",
             f"| point CPU / wall | {cpu:.1f} s / {wall:.1f} s |",
             f"| solves on the grid / CPU | {branch.solves} / {branch.cpu:.1f} s |",
             f"| solves on the richer grid / CPU | {richer.solves} / {richer.cpu:.1f} s |",
             f"| LU factorisations / CPU | {stats['factorizations']} / {stats['factor_cpu']:.1f} s |",
             f"| one MUMPS factorisation, {n} unknowns (window's last Jacobian): full | {full:.3f} s |",
             f"| the same, numeric only (symbolic analysis kept) | {numeric:.3f} s |",
             f"| bound on the saving of reusing the analysis on this grid | "
             f"{(full - numeric) / full:.0%} of a factorisation |"]
    with open(OUT, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
