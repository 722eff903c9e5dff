"""Benchmark: how gmsh's meshes compare with the cell model of the budget cut.

Run from the project root:  ``.venv/bin/python bench/bench_budget_cut.py [--offset 2]``

Solves the oblong nozzle of ``bench/bench_hard_cases.py`` (theta_w 20 deg, ratio 0.5,
``offset``; MN, delta 30 deg, mu_w 0.3) with that benchmark's FE settings (P2,
``fe.target_error = 3e-3``, ``fe.wall_target_error = 3e-2``, ``fe.max_dofs = 30000``) and
prints, for each refinement the loop plans (:func:`fem_hopper.fem.adapt.budgeted_sizes`,
wrapped in this process): the present cells, the calibration it was given, the cells the
model predicts for the sizes planned, whether they were cut to the budget, and the cells
and dofs gmsh then meshed (the next cycle's).  The numbers quoted in
``fem_hopper/fem/adapt.py`` come from this.  Prints only.
"""

import argparse

from fem_hopper import progress
from fem_hopper.fem import adapt
from fem_hopper.scene import scene_from_dict
from fem_hopper.solve import solve


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--offset", type=float, default=2.0)
    args = ap.parse_args()
    progress.set_quiet(True)
    plans = []
    budgeted = adapt.budgeted_sizes

    def logged(points, h, h_new, dofs_per_cell, max_dofs, ratio=1.0, limit=None):
        plan, why = budgeted(points, h, h_new, dofs_per_cell, max_dofs, ratio, limit)
        plans.append((len(h), ratio, adapt.predicted_cells(h, h_new), plan, why))
        return plan, why

    adapt.budgeted_sizes = logged
    scene = scene_from_dict({
        "hopper": {"shape": "nozzle", "theta_w_deg": 20.0, "ratio": 0.5, "offset": args.offset},
        "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3},
        "solver": {"method": "fe", "quiet": True},
        "fe": {"degree": 2, "target_error": 3e-3, "wall_target_error": 3e-2, "max_dofs": 30000}})
    cycles = solve(scene).info["cycles"]
    print("| from cells | calibration | model cells asked | cut | model cells planned | "
          "meshed cells, dofs |")
    print("|---|---|---|---|---|---|")
    for (cells, ratio, asked, plan, why), after in zip(plans, cycles[1:] + [None]):
        planned = f"{plan.model_cells:.0f}" if plan else f"none ({why})"
        meshed = f"{after['cells']}, {after['dofs']}" if after and plan else "-"
        print(f"| {cells} | {ratio:.3g} | {asked:.0f} | {bool(plan and plan.asked)} | {planned} | "
              f"{meshed} |")


if __name__ == "__main__":
    main()
