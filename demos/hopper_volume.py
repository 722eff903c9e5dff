# %% [markdown]
# # The 3-D hopper: the similarity solution swept between outlet and rim, rendered with pyvista
#
# Solves the paper's square hopper (p-norm outline, p = 20, wall half-angle 30 deg),
# Matsuoka-Nakai, delta = 30 deg, mu_w = 0.3, by finite elements on the cross-section,
# and writes it as a 3-D volume between 0.3 m and 2 m above the apex
# (`[output] volume`): stress grows with the distance from the apex (T = z T_bar),
# velocity falls with its square (v = v_bar / z^2). Boundary conditions on the wall:
# impenetrability v.N = 0 and Coulomb friction s_T = -mu_w s_N v/|v|. Physical units:
# 1600 kg/m^3, 5 kg/s discharge.
#
# The render (off screen, no display needed): the hopper's wall coloured by the mean
# stress in kPa, cut open, with grain paths (streamlines of v, coloured by speed) from
# near the rim down to the outlet; and the cross-section fields at 2 m.
#
# Run (from the project root):
#     .venv/bin/python demos/hopper_volume.py            # default adaptive FE solve
#     .venv/bin/python demos/hopper_volume.py --small    # coarse P2 mesh, as in CI
# Writes results/hopper_volume/ (volume_mn.vtu for ParaView and the rest of a results
# folder) and hopper_volume.png, section_fields.png there.

# %%
import argparse
import os

import numpy as np
import pyvista

import fem_hopper

parser = argparse.ArgumentParser(description="the 3-D hopper rendered with pyvista")
parser.add_argument("--out", default=os.path.join("results", "hopper_volume"), help="results folder")
parser.add_argument("--small", action="store_true", help="coarse resolution (CI)")
args, _ = parser.parse_known_args()
pyvista.OFF_SCREEN = True

scene = {
    "hopper": {"shape": "pnorm", "p": 20, "theta_w_deg": 30.0},
    "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3},
    "solver": {"method": "fe", "quiet": True},
    "units": {"bulk_density": 1600.0, "height": 2.0, "discharge": 5.0},
    "output": {"fields": True, "wall": True, "volume": {"z_outlet": 0.3, "z_rim": 2.0, "layers": 24}},
}
if args.small:
    scene["fe"] = {"degree": 2, "mesh_size": 0.12, "target_error": 0}
    scene["output"]["volume"]["layers"] = 12

# %% Solve and write the results folder, volume included
solutions, files = fem_hopper.run_scene(scene, args.out)
volume = pyvista.read(os.path.join(args.out, "volume_mn.vtu"))
print(f"volume: {volume.n_points} points, {volume.n_cells} wedges, "
      f"P from {volume.point_data['P_kPa'].min():.2f} to {volume.point_data['P_kPa'].max():.2f} kPa")

# %% The wall (the volume's outer surface) cut open, and grain paths from the rim
surface = volume.extract_surface(algorithm="dataset_surface").compute_normals(
    cell_normals=True, point_normals=False, auto_orient_normals=True)
# the wall: faces that are not the horizontal outlet and rim; the half y > 0 (cut open)
keep = (np.abs(surface.cell_data["Normals"][:, 2]) < 0.95) & (surface.cell_centers().points[:, 1] > 0)
wall = surface.extract_cells(np.flatnonzero(keep))
r_rim = 0.9 * 2.0 * np.tan(np.radians(30.0))
seeds = pyvista.PolyData(np.array([[r * np.cos(a), r * np.sin(a), 1.95]
                                   for r in (0.3 * r_rim, 0.6 * r_rim, 0.9 * r_rim)
                                   for a in np.linspace(0, 2 * np.pi, 12, endpoint=False)]))
paths = volume.streamlines_from_source(seeds, vectors="v", integration_direction="forward",
                                       max_length=10.0, initial_step_length=0.01)

plotter = pyvista.Plotter(off_screen=True, window_size=(1400, 1100))
plotter.add_mesh(wall, scalars="P_kPa", cmap="viridis", show_edges=False,
                 scalar_bar_args={"title": "mean stress P [kPa]", "vertical": True})
if paths.n_points:
    plotter.add_mesh(paths.tube(radius=0.008), scalars="v_m_s", cmap="plasma",
                     scalar_bar_args={"title": "grain speed [m/s]", "vertical": True,
                                      "position_x": 0.05})
plotter.add_text("square hopper p = 20, Matsuoka-Nakai: wall stress (cut open) and grain paths",
                 font_size=11)
plotter.camera_position = [(3.2, -4.2, 2.6), (0.0, 0.0, 1.05), (0.0, 0.0, 1.0)]
png = os.path.join(args.out, "hopper_volume.png")
plotter.screenshot(png)
plotter.close()

# %% The cross-section fields as ParaView shows them: the field file at the plane x3 = 1
section = pyvista.read(os.path.join(args.out, "fields_mn.vtu"))
plotter = pyvista.Plotter(off_screen=True, shape=(1, 2), window_size=(1600, 800))
plotter.subplot(0, 0)
plotter.add_mesh(section, scalars="P_kPa", cmap="viridis",
                 scalar_bar_args={"title": "P [kPa] at h = 2 m"})
plotter.add_text("mean stress", font_size=11)
plotter.view_xy()
plotter.subplot(0, 1)
plotter.add_mesh(section, scalars="secondary_speed_m_s", cmap="magma",
                 scalar_bar_args={"title": "secondary speed [m/s] at h = 2 m"})
# the ray velocity w = (v1 - X v3, v2 - Y v3): the secondary circulation on the section
X, Y = section.points[:, 0], section.points[:, 1]
v = section.point_data["v"]
section.point_data["w"] = np.column_stack([v[:, 0] - X * v[:, 2], v[:, 1] - Y * v[:, 2], 0 * X])
plotter.add_mesh(section.glyph(orient="w", scale=False, factor=0.025, tolerance=0.03), color="white")
plotter.add_text("secondary speed; arrows: direction of the secondary motion w", font_size=11)
plotter.view_xy()
png2 = os.path.join(args.out, "section_fields.png")
plotter.screenshot(png2)
plotter.close()
print("wrote", png, "and", png2)
