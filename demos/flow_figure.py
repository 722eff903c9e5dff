# %% [markdown]
# # Flow in a square and in an oblong hopper: the paper's Figs. 3 and 5
#
# Solves the similarity equations (paper eqs. 20-39, in the planar form of
# `docs/equations.md`) on the cross-section of a pyramidal hopper, for von Mises and
# Matsuoka-Nakai (delta = 30 deg, wall friction mu_w = 0.3):
# * `--hopper square` (Fig. 3): the "square" `C(phi) = theta_w / (|cos phi|^p +
#   |sin phi|^p)^(1/p)`, p = 20, theta_w = 30 deg (scene demos/square_mn.toml);
# * `--hopper nozzle` (Fig. 5): the oblong nozzle, our documented reconstruction of the
#   paper's Fig. 2 right (fem_hopper.geometry.shapes.Nozzle; scene demos/nozzle.toml).
# Boundary conditions on the wall: impenetrability v.N = 0 and Coulomb friction
# s_T = -mu_w s_N v/|v|; velocity normalised by v3(0, 0) = -1.
# Rows of the figure: mean stress P, vertical velocity Vz scaled to a minimum of -1,
# secondary speed |v - (v.e_r)e_r| with the streamlines psi = const.
#
# Run (from the project root):
#     .venv/bin/python demos/flow_figure.py [--hopper square|nozzle]   # full resolution
#     .venv/bin/python demos/flow_figure.py --small                    # coarse, as in CI
# Writes results/<hopper>/flow.png, wall.png and the rest of a results folder.

# %%
import argparse
import os

from fem_hopper.run import run_scene  # noqa: E402
from fem_hopper.scene import load_scene  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
parser.add_argument("--hopper", choices=("square", "nozzle"), default="square")
parser.add_argument("--out", help="results folder (default results/<hopper>)")
parser.add_argument("--small", action="store_true", help="coarse resolution (CI)")
parser.add_argument("--method", choices=("fe", "spectral"), default="fe")
args, _ = parser.parse_known_args()
out = args.out or os.path.join("results", args.hopper)
scene_file, corner = {"square": ("square_mn.toml", (0.4, 0.4)), "nozzle": ("nozzle.toml", (0.4, 0.0))}[args.hopper]

here = os.path.dirname(os.path.abspath(__file__))
overrides = [f'solver.method="{args.method}"', "output.compare_models=true"]
if args.small:
    overrides += ["fe.degree=2", "fe.mesh_size=0.12", "fe.target_error=0", "spectral.n_theta=14", "spectral.n_phi=25",
                  "output.grid=[21, 96]"]

# %% Solve both laws through the same pipeline as `fem-hopper run`
scene = load_scene(os.path.join(here, scene_file), overrides)
solutions, files = run_scene(scene, out)

# %% A small table: mean stress on the axis and near the wall, and the strength of the circulation
print(f"{'law':>4} {'method':>8} {'P(0,0)':>12} {'P' + str(corner):>12} {'max |w|':>10}")
import numpy as np  # noqa: E402
from fem_hopper import post  # noqa: E402

for model, sol in solutions.items():
    f = post.sample_polar(sol, scene.shape(), 21, 96)
    P = sol.mean_stress(np.array([0.0, corner[0]]), np.array([0.0, corner[1]]))
    print(f"{model:>4} {sol.method:>8} {P[0]:12.6f} {P[1]:12.6f} {f['secondary_speed'].max():10.3e}")
print("wrote", ", ".join(os.path.join(out, f) for f in files if f.endswith(".png")))
