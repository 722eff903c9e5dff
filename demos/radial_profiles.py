"""Radial flow in a right cone: the paper's Fig. 1 for von Mises and Matsuoka-Nakai.

Solves the radial similarity problem (paper Section 3, eqs. 12-19) in the vertical cone
of half-angle theta_w = 30 deg with delta = 30 deg and wall friction mu_w = 0.3:
stresses Trr, Trt, Ttt, Tpp and radial velocity Vr on [0, theta_w], with Trt(0) = 0 on
the axis, Coulomb friction -Trt(theta_w) = mu_w Ttt(theta_w) at the wall, Vr(0) = -1,
on the passive branch (Ttt > Trr).  Plots the mean stress P and the vertical velocity
Vz = Vr cos(theta) against theta for both laws and prints a small table.

Run from the project root (a few seconds)::

    python3 demos/radial_profiles.py [--out results/radial]
"""

# %%
import argparse
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import solve_radial  # noqa: E402

parser = argparse.ArgumentParser(description="Radial profiles of the paper's Fig. 1")
parser.add_argument("--out", default="results/radial", help="output folder for fig1_radial.png")
args, _ = parser.parse_known_args()

DELTA_DEG, THETA_W_DEG, MU_W = 30.0, 30.0, 0.3
theta_w = math.radians(THETA_W_DEG)

# %% Solve for both laws
solutions = {model: solve_radial(make_material(model, delta_deg=DELTA_DEG), theta_w, MU_W)
             for model in ("vm", "mn")}
theta = np.linspace(0.0, theta_w, 201)
fields = {model: sol.at(theta) for model, sol in solutions.items()}

# %% Figure 1: mean stress and vertical velocity against theta
labels = {"vm": "von Mises", "mn": "Matsuoka-Nakai"}
fig, (ax_p, ax_v) = plt.subplots(1, 2, figsize=(10, 4))
for model, f in fields.items():
    ax_p.plot(np.degrees(theta), f["P"], label=labels[model])
    ax_v.plot(np.degrees(theta), f["V_r"] * np.cos(theta), label=labels[model])
ax_p.set(xlabel="theta (deg)", ylabel="mean stress P = tr T / 3", title="average stress")
ax_v.set(xlabel="theta (deg)", ylabel="V_z = V_r cos(theta)", title="vertical velocity")
for ax in (ax_p, ax_v):
    ax.grid(True, alpha=0.3)
    ax.legend()
fig.suptitle(f"Radial solutions: delta = {DELTA_DEG:g} deg, theta_w = {THETA_W_DEG:g} deg, mu_w = {MU_W:g}")
fig.tight_layout()
os.makedirs(args.out, exist_ok=True)
path = os.path.join(args.out, "fig1_radial.png")
fig.savefig(path, dpi=120)
print(f"wrote {path}")

# %% Table at a few angles
angles = np.linspace(0.0, theta_w, 7)
tab = {model: sol.at(angles) for model, sol in solutions.items()}
print(f"{'theta (deg)':>11} {'P_vm':>12} {'P_mn':>12} {'Vz_vm':>12} {'Vz_mn':>12}")
for i, t in enumerate(angles):
    print(f"{math.degrees(t):11.2f} {tab['vm']['P'][i]:12.8f} {tab['mn']['P'][i]:12.8f} "
          f"{tab['vm']['V_r'][i] * math.cos(t):12.8f} {tab['mn']['V_r'][i] * math.cos(t):12.8f}")
