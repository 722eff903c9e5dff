"""Mass-flow design chart: where a hopper stops discharging as a whole (Jenike's chart).

Solves, for each section family (right cone; the paper's p-norm square; a 2:1
rectangle), each law (von Mises, Matsuoka-Nakai) and delta = 30 deg, the limiting wall
friction mu_w* at a list of half-angles theta_w: the largest wall friction for which the
similarity flow (stress ~ r, velocity ~ r^-2) moves everywhere, i.e. the flow margin
min -A_rr/|A| stays positive (docs/equations.md, section 9).  Boundary conditions of
every solve: Coulomb friction mu_w at the wall (opposing the slip), impenetrability,
regularity on the axis, gravity down the axis, v3 = -1 on the axis at unit height.
Writes chart.csv, chart.json and chart.png (theta_w against phi_w = atan mu_w, the
mass-flow side shaded) and prints the limits.

Run from the project root (the full chart takes many minutes on the 2-D sections)::

    python demos/mass_flow_chart.py [--out results/chart] [--small]

``--small`` (CI size, seconds): the cone curves of both laws and the p = 2 pyramid
(the cone, by the 2-D spectral solver) at two half-angles.
"""

# %%
import argparse

from fem_hopper.massflow.chart import compute_chart, write_chart

parser = argparse.ArgumentParser(description="Mass-flow design chart")
parser.add_argument("--out", default="results/chart", help="output folder")
parser.add_argument("--small", action="store_true", help="CI size: cones and the p = 2 pyramid")
args, _ = parser.parse_known_args()

# %% The chart's curves
if args.small:
    cone = compute_chart(["cone"], ["vm", "mn"], [30.0], [10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
    pyramid = compute_chart(["square:2"], ["vm"], [30.0], [20.0, 30.0], n_theta=12, n_phi=1)
    chart = dict(cone, curves=cone["curves"] + pyramid["curves"], seconds=cone["seconds"] + pyramid["seconds"])
else:
    chart = compute_chart(["cone", "square:20", "rect:2"], ["vm", "mn"], [30.0],
                          [10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0])

# %% Files and a table
for path in write_chart(chart, args.out):
    print(f"wrote {path}")
print(f"{'shape':>14} {'law':>4} {'theta_w':>8} {'mu_w*':>9} {'phi_w* (deg)':>12}")
for c in chart["curves"]:
    for p in c["points"]:
        if p.get("lower_bound") is not None:  # the branch ended before its margin vanished
            print(f"{c['shape']:>14} {c['model']:>4} {p['theta_w_deg']:8.1f} >= {p['lower_bound']:.4f} "
                  "(branch end: a lower bound)")
        elif p.get("unresolved_mu_w_limit") is not None:  # located, but not a limit to draw
            print(f"{c['shape']:>14} {c['model']:>4} {p['theta_w_deg']:8.1f}   not resolved: "
                  f"{p['unresolved_mu_w_limit']:.5f}, {p['note']}")
        elif p["mu_w_limit"] is None:
            print(f"{c['shape']:>14} {c['model']:>4} {p['theta_w_deg']:8.1f}   no mass flow")
        else:
            print(f"{c['shape']:>14} {c['model']:>4} {p['theta_w_deg']:8.1f} {p['mu_w_limit']:9.5f} "
                  f"{p['phi_w_deg']:12.3f}")
