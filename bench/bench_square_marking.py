"""Where the adaptive loop of the hard-cases grid's p-norm square puts its cells.

Run from the project root::

    python3 bench/bench_square_marking.py [P] [45] [KEY=VALUE ...]

The grid's scene (MN, delta 30, theta_w 30, mu_w 0.3, p = ``P``, default 50; P2,
``fe.target_error = 3e-3``, ``fe.wall_target_error = 3e-2``, ``fe.max_dofs = 30000``,
``KEY=VALUE`` FE settings over these, JSON values) is solved with the indicator of each
cycle logged (:func:`fem_hopper.fem.adapt.refined_sizes` and ``budgeted_sizes``
wrapped in this process).  Printed per cycle: the cells, the share of ``sum eta^2``, the
largest pointwise wall indicator and the cells the next mesh would have, by region (the
axis ``r < 0.15``, within 0.15 of a corner, other wall cells, the rest) and by distance
from the corner's tip, with and without the axis sizes
(:func:`fem_hopper.fem.adapt.axis_sizes`).  ``45`` meshes the smallest sector (the choice
before session 8) instead of the sector rule's.  Prints only (the numbers are quoted in
``bench/results/hard_cases_sections.md``).
"""

import json
import math
import sys
import time

import numpy as np


def main(argv):
    import fem_hopper
    from fem_hopper.fem import adapt, symmetry

    p = float(argv[0]) if argv and "=" not in argv[0] and argv[0] != "45" else 50.0
    fe = {"degree": 2, "target_error": 3e-3, "wall_target_error": 3e-2, "max_dofs": 30000}
    for kv in (a for a in argv if "=" in a):
        key, value = kv.split("=", 1)
        fe[key] = json.loads(value)
    if "45" in argv:
        symmetry._cuts_off_the_far_wall = lambda outline, smallest: smallest
    scene = {"hopper": {"shape": "pnorm", "p": p, "theta_w_deg": 30.0},
             "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3},
             "solver": {"method": "fe"}, "fe": fe}
    # the tip of the rounded corner at 45 deg: rho = tan C(pi/4), C = theta_w 2^(1/2 - 1/p)
    tip = math.tan(math.radians(30.0) * 2 ** (0.5 - 1 / p)) / math.sqrt(2) * np.ones(2)
    log = []
    refined, budgeted = adapt.refined_sizes, adapt.budgeted_sizes

    def logged_refined(indicator, h, degree, target, max_size, wall_indicator=None, wall_target=None):
        out = refined(indicator, h, degree, target, max_size, wall_indicator, wall_target)
        log.append({"eta": np.asarray(indicator), "wall": np.asarray(wall_indicator), "h_ind": out})
        return out

    def logged_budgeted(points, h, h_new, dofs_per_cell, max_dofs, ratio=1.0):
        log[-1].update(points=np.asarray(points), h=np.asarray(h), h_new=np.asarray(h_new),
                       dofs_per_cell=dofs_per_cell)
        return budgeted(points, h, h_new, dofs_per_cell, max_dofs, ratio)

    adapt.refined_sizes, adapt.budgeted_sizes = logged_refined, logged_budgeted
    t0, c0 = time.perf_counter(), time.process_time()
    sol = fem_hopper.fem.solve_scene(fem_hopper.load_scene(scene))
    info = sol.info
    print(f"p = {p:g}, fe {fe}: {time.perf_counter() - t0:.1f} s wall, {time.process_time() - c0:.1f} s "
          f"CPU, sector {[round(math.degrees(a)) for a in info['symmetry']['sector']]} deg")
    for c in info["cycles"]:
        print("  cycle:", {k: c.get(k) for k in ("cells", "dofs", "h_min", "estimate")})
    for i, entry in enumerate(e for e in log if "points" in e):
        points, h, h_new, eta = entry["points"], entry["h"], entry["h_new"], entry["eta"]
        r = np.hypot(points[:, 0], points[:, 1])
        to_tip = np.min([np.hypot(points[:, 0] - sx * tip[0], points[:, 1] - sy * tip[1])
                         for sx in (1, -1) for sy in (1, -1)], axis=0)
        on_wall, total = entry["wall"] > 0, eta.sum()
        new, new_no_axis = (h / h_new) ** 2, (h / entry["h_ind"]) ** 2
        print(f"  marking after cycle {i + 1}: {len(h)} cells, sum eta^2 {total:.3e}, next mesh "
              f"{new.sum():.0f} cells ({new_no_axis.sum():.0f} without the axis sizes), "
              f"{entry['dofs_per_cell']:.1f} dofs per cell")
        region = np.where(r < 0.15, "axis", np.where(to_tip < 0.15, "corner",
                                                     np.where(on_wall, "wall", "rest")))
        groups = [(name, region == name) for name in ("axis", "corner", "wall", "rest")]
        bins = (0, 0.005, 0.01, 0.02, 0.04, 0.08, 0.15, np.inf)
        groups += [(f"tip [{a:g}, {b:g})", (to_tip >= a) & (to_tip < b)) for a, b in zip(bins[:-1], bins[1:])]
        for name, m in groups:
            if not m.any():
                continue
            wall_max = math.sqrt(entry["wall"][m & on_wall].max()) if (m & on_wall).any() else 0.0
            print(f"    {name:18s} cells {m.sum():5d} eta^2 share {eta[m].sum() / total:6.3f} h "
                  f"{h[m].min():.1e}..{h[m].max():.1e} wall indicator max {wall_max:.2e} "
                  f"next {new[m].sum():6.0f} cells ({new_no_axis[m].sum():6.0f} without the axis sizes)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
