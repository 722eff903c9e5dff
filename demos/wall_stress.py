# %% [markdown]
# # Normal stress on the hopper walls: the paper's Fig. 4
#
# The wall normal stress s_N = N.T N along the circumference of the square p = 20
# hopper (left) and of the oblong nozzle (right), von Mises beside Matsuoka-Nakai
# (delta = 30 deg, theta_w = 30 deg, mu_w = 0.3), against the azimuth phi.  N is the
# interior unit normal of the wall; stresses at unit height above the apex, rho g = 1
# (multiply by rho g h for a section at height h).  Radial (Jenike) theory has no such
# variation: this is the information silo designers need for corner loads.
#
# Run:
#     .venv/bin/python demos/wall_stress.py [--small] [--out results/wall]

# %%
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fem_hopper import post  # noqa: E402
from fem_hopper.scene import load_scene  # noqa: E402
from fem_hopper.solve import solve  # noqa: E402

parser = argparse.ArgumentParser(description="The paper's Fig. 4")
parser.add_argument("--out", default="results/wall")
parser.add_argument("--small", action="store_true", help="coarse resolution (CI)")
parser.add_argument("--method", choices=("fe", "spectral"), default="fe")
args, _ = parser.parse_known_args()
here = os.path.dirname(os.path.abspath(__file__))
overrides = [f'solver.method="{args.method}"']
if args.small:
    overrides += ["fe.degree=2", "fe.mesh_size=0.12", "fe.target_error=0", "spectral.n_theta=14", "spectral.n_phi=25"]

# %% Solve both hoppers for both laws and sample the wall
walls = {}
for name, scene_file in (("square p = 20", "square_mn.toml"), ("nozzle", "nozzle.toml")):
    for model in ("vm", "mn"):
        scene = load_scene(os.path.join(here, scene_file), overrides + [f'material.model="{model}"'])
        walls[name, model] = post.sample_wall(solve(scene), scene.shape(), n=360)

# %% Plot against the azimuth, as in the paper
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
for ax, name in zip(axes, ("square p = 20", "nozzle")):
    for model, style in (("vm", ":"), ("mn", "--")):
        w = walls[name, model]
        order = np.argsort(w["phi"])
        ax.plot(np.degrees(w["phi"][order]), w["normal_stress"][order], style,
                label={"vm": "von Mises", "mn": "Matsuoka-Nakai"}[model])
    ax.set_title(name)
    ax.set_xlabel("azimuth phi [deg]")
    ax.set_ylabel("wall normal stress s_N (rho g = 1, unit height)")
    ax.grid(alpha=0.3)
    ax.legend()
fig.tight_layout()
os.makedirs(args.out, exist_ok=True)
path = os.path.join(args.out, "fig4_wall_stress.png")
fig.savefig(path, dpi=110)

# %% The numbers a designer reads off: extremes and where they are
for (name, model), w in walls.items():
    k = int(np.argmax(w["normal_stress"]))
    print(f"{name:14s} {model}: s_N min {w['normal_stress'].min():.4f}, max {w['normal_stress'].max():.4f}"
          f" at phi = {np.degrees(w['phi'][k]):6.1f} deg")
print("wrote", path)
