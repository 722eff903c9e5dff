# %% [markdown]
# # A tilted conical hopper: the paper's Fig. 6
#
# The experiment of Wambaugh & Behringer compared in the paper: a conical hopper of
# half-angle theta_w = 24 deg filled with Ottawa sand (mu = tan delta = 0.42, wall
# friction mu_w = 0.34), tilted from vertical by an angle eps about e2.  Gravity is then
# g = -(sin eps, 0, cos eps) in the hopper frame; the flow loses its axisymmetry and a
# secondary circulation appears.  We report, as the paper does, the ratio of the radial
# velocity v_r to the azimuthal velocity v_phi at a wall point (phi = 90 deg, the side
# of the hopper, where v_phi is largest) against eps, for both laws.  Boundary
# conditions: impenetrability and Coulomb friction on the wall, v3(0, 0) = -1.
#
# Run:
#     .venv/bin/python demos/tilted_cone.py [--small] [--method spectral|fe] [--out results/tilted]

# %%
import argparse
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from fem_hopper.frames import plane_to_sphere, vector_to_spherical  # noqa: E402
from fem_hopper.scene import load_scene  # noqa: E402
from fem_hopper.solve import solve  # noqa: E402

parser = argparse.ArgumentParser(description="The paper's Fig. 6")
parser.add_argument("--out", default="results/tilted")
parser.add_argument("--small", action="store_true", help="fewer tilts, coarse resolution (CI)")
parser.add_argument("--method", choices=("fe", "spectral"), default="spectral")
args, _ = parser.parse_known_args()
here = os.path.dirname(os.path.abspath(__file__))
tilts = [2.0, 6.0] if args.small else [1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0]
overrides = [f'solver.method="{args.method}"']
if args.small:
    overrides += ["fe.degree=2", "fe.mesh_size=0.12", "spectral.n_theta=12", "spectral.n_phi=21"]

# %% The wall point: phi = 90 deg on the wall, a hair inside the cross-section
theta_w = math.radians(24.0)
X, Y = np.array([0.0]), np.array([math.tan(theta_w) * (1 - 1e-9)])
_, theta, phi = plane_to_sphere(X, Y)

# %% Solve for each tilt and law
ratio = {"vm": [], "mn": []}
for model in ratio:
    for eps in tilts:
        scene = load_scene(os.path.join(here, "tilted_cone.toml"),
                           overrides + [f'material.model="{model}"', f"hopper.tilt_deg={eps}"])
        v = solve(scene).evaluate(X, Y)["v"]
        v_r, _, v_phi = vector_to_spherical(v, theta, phi)[0]
        ratio[model].append(v_r / v_phi)
        print(f"{model} eps = {eps:5.1f} deg: v_r = {v_r: .5f}, v_phi = {v_phi: .3e}, "
              f"v_r/v_phi = {v_r / v_phi: .4g}")

# %% Plot |v_r / v_phi| against the tilt (log scale: it diverges as eps -> 0)
fig, ax = plt.subplots(figsize=(6, 4.2))
for model, style in (("vm", ":o"), ("mn", "--s")):
    ax.semilogy(tilts, np.abs(ratio[model]), style,
                label={"vm": "von Mises", "mn": "Matsuoka-Nakai"}[model])
ax.set_xlabel("tilt eps [deg]")
ax.set_ylabel("|v_r / v_phi| at the wall, phi = 90 deg")
ax.set_title("tilted cone: theta_w = 24 deg, mu = 0.42, mu_w = 0.34")
ax.grid(alpha=0.3, which="both")
ax.legend()
fig.tight_layout()
os.makedirs(args.out, exist_ok=True)
path = os.path.join(args.out, "fig6_tilted_cone.png")
fig.savefig(path, dpi=110)
print("wrote", path)
