# %% [markdown]
# # A tilted conical hopper: the paper's Fig. 6
#
# The experiment of Wambaugh & Behringer compared in the paper: a conical hopper of
# half-angle theta_w = 24 deg filled with Ottawa sand (mu = tan delta = 0.42, wall
# friction mu_w = 0.34), tilted from vertical by an angle eps about e2.  Gravity is then
# g = -(sin eps, 0, cos eps) in the hopper frame; the flow loses its axisymmetry and a
# secondary circulation appears.  We report, as the paper does, the ratio of the radial
# velocity v_r to the azimuthal velocity v_phi at a wall point (phi = 90 deg, the side
# of the hopper: v_phi is odd in phi, zero on the mirror plane, and its wall value peaks
# close to 90 deg, printed below) against eps, for both laws.  The paper does not say
# which wall point; the sign of v_phi differs between the laws (VM: towards the steep
# side phi = 0, MN: towards the shallow side phi = 180 deg), so the plot shows |v_r/v_phi|.  Boundary
# conditions: impenetrability and Coulomb friction on the wall, v3(0, 0) = -1.
#
# Run:
#     .venv/bin/python demos/tilted_cone.py [--small] [--method spectral|fe] [--out results/tilted]

# %%
import argparse
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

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
    overrides += ["fe.degree=2", "fe.mesh_size=0.12", "fe.target_error=0", "spectral.n_theta=12", "spectral.n_phi=21"]
else:
    # The tilted cone is analytic: at (18, 25) the ratio is converged to ~1e-6
    # (bench/results/spectral.md, tilted-cone table); the defaults (26, 45) cost 10x more.
    overrides += ["spectral.n_theta=18", "spectral.n_phi=25"]

# %% The wall point: phi = 90 deg on the wall, a hair inside the cross-section
theta_w = math.radians(24.0)
X, Y = np.array([0.0]), np.array([math.tan(theta_w) * (1 - 1e-9)])
_, theta, phi = plane_to_sphere(X, Y)

# %% Solve for each tilt and law
# The spectral sweep is a continuation in tilt: each tilt starts Newton from the
# previous tilt's solution (a few Newton steps instead of a homotopy from the cone).
# We also record where on the wall |v_phi| peaks, to check that phi = 90 deg is the
# natural measuring point (v_phi is odd in phi, so it vanishes at phi = 0 and 180).
from fem_hopper import spectral  # noqa: E402

phi_wall = np.linspace(0.0, math.pi, 181)[1:-1]
Xw = math.tan(theta_w) * (1 - 1e-9) * np.cos(phi_wall)
Yw = math.tan(theta_w) * (1 - 1e-9) * np.sin(phi_wall)
ratio = {"vm": [], "mn": []}
for model in ratio:
    previous = None
    for eps in tilts:
        scene = load_scene(os.path.join(here, "tilted_cone.toml"),
                           overrides + [f'material.model="{model}"', f"hopper.tilt_deg={eps}"])
        if args.method == "spectral":
            sol = spectral.solve_scene(scene, initial=previous)
            previous = sol
        else:
            sol = solve(scene)
        v = sol.evaluate(X, Y)["v"]
        v_r, _, v_phi = vector_to_spherical(v, theta, phi)[0]
        ratio[model].append(v_r / v_phi)
        vw = sol.evaluate(Xw, Yw)["v"]
        _, th_w, ph_w = plane_to_sphere(Xw, Yw)
        vphi_w = vector_to_spherical(vw, th_w, ph_w)[:, 2]
        peak = math.degrees(phi_wall[int(np.argmax(np.abs(vphi_w)))])
        print(f"{model} eps = {eps:5.1f} deg: v_r = {v_r: .5f}, v_phi = {v_phi: .3e}, "
              f"v_r/v_phi = {v_r / v_phi: .4g}  (|v_phi| on the wall peaks at phi = {peak:.0f} deg)",
              flush=True)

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
table = os.path.join(args.out, "fig6_ratios.csv")
with open(table, "w") as f:
    f.write("tilt_deg,ratio_vm,ratio_mn\n")
    for k, eps in enumerate(tilts):
        f.write(f"{eps:g},{ratio['vm'][k]:.8g},{ratio['mn'][k]:.8g}\n")
print("wrote", table)
