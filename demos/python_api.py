# %% [markdown]
# # The Python API: solve a hopper, probe it, read the wall, write the results
#
# Solves the paper's square hopper (p-norm outline, p = 20, wall half-angle 30 deg) for
# a Matsuoka-Nakai material (delta = 30 deg, wall friction mu_w = 0.3) by finite
# elements, using only the package's public API (`fem_hopper.solve`, `Solution`).
# Boundary conditions on the wall: impenetrability v.N = 0 and Coulomb friction
# s_T = -mu_w s_N v/|v|; velocity normalised by v3(0, 0) = -1; stresses at unit height
# with rho g = 1, and in kPa for a 1600 kg/m^3 material 2 m above the apex.
#
# Run (from the project root):
#     .venv/bin/python demos/python_api.py            # the default adaptive solve
#     .venv/bin/python demos/python_api.py --small    # one coarse P2 mesh, as in CI
# Writes results/python_api/ (the folder `fem-hopper run` writes) and api_profile.png.

# %%
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fem_hopper  # noqa: E402

parser = argparse.ArgumentParser(description="fem_hopper's Python API on the square hopper")
parser.add_argument("--out", default=os.path.join("results", "python_api"), help="results folder")
parser.add_argument("--small", action="store_true", help="coarse resolution (CI)")
args, _ = parser.parse_known_args()

# %% [markdown]
# A scene is a path, a dict shaped like the TOML file, or a `fem_hopper.Scene`.

# %%
scene = {
    "hopper": {"shape": "pnorm", "p": 20, "theta_w_deg": 30.0},
    "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3},
    "solver": {"method": "fe", "quiet": True},
    "units": {"bulk_density": 1600.0, "height": 2.0, "discharge": 5.0},
    "output": {"fields": True, "wall": True, "figures": False},
}
if args.small:
    scene["fe"] = {"degree": 2, "mesh_size": 0.12, "target_error": 0}
solution = fem_hopper.solve(scene)
print(f"method {solution.method}, {solution.info['dofs']} unknowns, "
      f"estimated errors {solution.info['accuracy']}")

# %% Probes: stress tensor, mean stress and velocity at points of the plane x3 = 1
for probe in solution.probes([(0.0, 0.0), (0.2, 0.2), (0.4, 0.4)]):
    print(f"P({probe['X']:.1f}, {probe['Y']:.1f}) = {probe['P']:.6f}, v = "
          + ", ".join(f"{c:.4f}" for c in probe["v"]))

# %% Mean stress along the diagonal and wall normal stress around the circumference
s = np.linspace(0.0, 0.56, 57)
P_diagonal = solution.mean_stress(s, s)
wall = solution.wall(n=256)
units = solution.scene.units()
kpa = units.stress_kpa(1.0)  # kPa per unit of dimensionless stress at units.height
print(f"wall normal stress: {wall['normal_stress'].min() * kpa:.2f} .. "
      f"{wall['normal_stress'].max() * kpa:.2f} kPa at h = {units.height:g} m")

fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
a1.plot(np.hypot(s, s), P_diagonal * kpa)
a1.set_xlabel(r"distance from the axis along the diagonal, $\sqrt{X^2+Y^2}$")
a1.set_ylabel(r"mean stress $P$ [kPa]")
a2.plot(np.degrees(wall["phi"]), wall["normal_stress"] * kpa, label=r"$s_N$")
a2.plot(np.degrees(wall["phi"]), wall["shear_stress"] * kpa, label=r"$|s_T|$")
a2.set_xlabel(r"azimuth $\varphi$ [deg]")
a2.set_ylabel("wall traction [kPa]")
a2.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
for a in (a1, a2):
    a.grid(alpha=0.3)

# %% Write the results folder (summary.json, fields for ParaView/dolfinx, wall polyline)
files = solution.write(args.out)
path = os.path.join(args.out, "api_profile.png")
fig.savefig(path, dpi=200)
print("wrote", path, "and", ", ".join(files))

# %% [markdown]
# The checkpoint `solution_mn.npz` reloads into a dolfinx Function of the same P_k
# space (the solved sector of the symmetric square); it equals the solution.

# %%
from mpi4py import MPI  # noqa: E402

u, meta = fem_hopper.load_checkpoint(os.path.join(args.out, "solution_mn.npz"), MPI.COMM_WORLD)
X, Y = np.array([0.1, 0.3, 0.45]), np.array([0.05, 0.1, 0.2])  # inside the solved sector
reloaded = fem_hopper.evaluate_function(u, X, Y)[:, 8]  # fields T11..T33, v1, v2, v3, Lhat
direct = solution.evaluate(X, Y)["v"][:, 2]
print(f"reloaded P{meta['degree']} checkpoint: v3 differs from the solution by "
      f"{np.max(np.abs(reloaded - direct)):.1e} at {len(X)} points")
