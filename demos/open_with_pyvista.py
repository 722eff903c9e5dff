# %% [markdown]
# # Opening a fem_hopper result with pyvista
#
# What it does: reads the fields a `fem-hopper run` wrote (`fields_<model>.vtu` and, via
# meshio, the XDMF+HDF5 pair `fields_<model>.xdmf`), lists the named fields, prints the range of
# mean stress, vertical velocity and secondary speed, and draws the mean stress with
# matplotlib from the pyvista mesh (no display needed).
#
# Run:
#     .venv/bin/fem-hopper run demos/cone_mn.toml --out results/cone --set output.fields=true
#     .venv/bin/python demos/open_with_pyvista.py results/cone
#
# The same files open in ParaView (File > Open, fields_mn.xdmf with the Xdmf3 reader, or
# fields_mn.vtu); the cross-section sits on the plane x3 = 1 of the hopper frame.

# %%
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pyvista  # noqa: E402

folder = sys.argv[1] if len(sys.argv) > 1 else "results/square"
files = sorted(glob.glob(os.path.join(folder, "fields_*.vtu")))
if not files:
    sys.exit(f"no fields_*.vtu in {folder}: run fem-hopper with output.fields = true first")

# %% Read each result and summarise its fields
for path in files:
    grid = pyvista.read(path)
    print(f"{path}: {grid.n_points} points, {grid.n_cells} cells")
    print("  fields:", ", ".join(grid.point_data.keys()))
    for name in ("P", "V_z", "secondary_speed", "psi"):
        if name in grid.point_data:
            values = grid.point_data[name]
            print(f"  {name:16s} min {values.min(): .6g}  max {values.max(): .6g}")
    xdmf = path[:-4] + ".xdmf"
    if os.path.exists(xdmf):
        # pyvista's own XDMF reader needs a time step; meshio reads the file as it is
        try:
            import meshio
        except ImportError:
            print("  (meshio not installed: XDMF not compared)")
        else:
            same = pyvista.from_meshio(meshio.read(xdmf))
            print(f"  {xdmf}: P agrees with the VTU file:",
                  bool(np.allclose(same.point_data["P"], grid.point_data["P"])))

# %% Draw the mean stress of the first result from the pyvista mesh
grid = pyvista.read(files[0])
tri = grid.cells.reshape(-1, 4)[:, 1:]
fig, ax = plt.subplots(figsize=(5, 4.5))
c = ax.tripcolor(grid.points[:, 0], grid.points[:, 1], tri, grid.point_data["P"], shading="gouraud")
fig.colorbar(c, ax=ax, label="mean stress P")
ax.set_aspect("equal")
ax.set_title(os.path.basename(files[0]))
out = os.path.join(folder, "pyvista_P.png")
fig.savefig(out, dpi=100)
print("wrote", out)
