"""Fields for ParaView and pyvista: XDMF (+HDF5) and VTK unstructured grids.

Every method's result is written the same way: point fields on a triangulation of the
cross-section, placed in 3-D on the plane ``x3 = 1`` of the hopper frame (so several
sections or the hopper wall can be shown together).  The FE solver hands over its
mesh's vertices and cells; the radial and spectral solvers a triangulated polar grid.
Named, collapsed fields: ``P``, ``T`` (3x3 tensor), ``T_11`` ... ``T_33``, ``v``
(Cartesian velocity), ``V_z``, ``secondary_speed``, ``psi``, ``L``.
"""

import os

import numpy as np

__all__ = ["write_xdmf", "write_vtu", "field_arrays"]

_COMPONENTS = ("1", "2", "3")


def field_arrays(samples):
    """Flatten sampled fields (``fem_hopper.post.sample_polar`` layout) to point arrays."""
    n = samples["X"].size
    T = samples["T"].reshape(n, 3, 3)
    out = {
        "P": samples["P"].reshape(n),
        "T": T.reshape(n, 9),
        "v": samples["v"].reshape(n, 3),
        "V_z": samples["V_z"].reshape(n),
        "secondary_speed": samples["secondary_speed"].reshape(n),
        "L": np.asarray(samples["L"]).reshape(n),
    }
    if "psi" in samples:
        out["psi"] = samples["psi"].reshape(n)
    for i in range(3):
        for j in range(i, 3):
            out[f"T_{_COMPONENTS[i]}{_COMPONENTS[j]}"] = T[:, i, j]
    return out


def _points3(X, Y):
    X = np.asarray(X, dtype=float).ravel()
    return np.column_stack([X, np.asarray(Y, dtype=float).ravel(), np.ones_like(X)])


def write_xdmf(path, X, Y, triangles, fields, cell_fields=None):
    """Write ``path`` (.xdmf) and its heavy data ``path`` with .h5.

    Args:
        X, Y: point coordinates on the plane x3 = 1.
        triangles: ``(m, 3)`` vertex indices.
        fields: name -> array of shape ``(n,)``, ``(n, 3)`` or ``(n, 9)``.
        cell_fields: name -> array of shape ``(m,)`` (one value per triangle).
    """
    cell_fields = cell_fields or {}
    import h5py

    h5_path = os.path.splitext(path)[0] + ".h5"
    h5_name = os.path.basename(h5_path)
    pts = _points3(X, Y)
    tri = np.asarray(triangles, dtype=np.int64)
    with h5py.File(h5_path, "w") as h5:
        h5["mesh/geometry"] = pts
        h5["mesh/topology"] = tri
        for name, values in {**fields, **cell_fields}.items():
            h5[f"fields/{name}"] = np.asarray(values, dtype=float)
    lines = ['<?xml version="1.0"?>', '<Xdmf Version="3.0">', " <Domain>",
             # a one-step temporal collection: what ParaView's and pyvista's XDMF readers expect
             '  <Grid Name="fields" GridType="Collection" CollectionType="Temporal">',
             '  <Grid Name="cross_section" GridType="Uniform">',
             '   <Time Value="0"/>',
             f'   <Topology TopologyType="Triangle" NumberOfElements="{len(tri)}" NodesPerElement="3">',
             f'    <DataItem Dimensions="{len(tri)} 3" NumberType="Int" Precision="8" Format="HDF">'
             f"{h5_name}:/mesh/topology</DataItem>",
             "   </Topology>",
             '   <Geometry GeometryType="XYZ">',
             f'    <DataItem Dimensions="{len(pts)} 3" NumberType="Float" Precision="8" Format="HDF">'
             f"{h5_name}:/mesh/geometry</DataItem>",
             "   </Geometry>"]
    for name, values in fields.items():
        values = np.asarray(values)
        width = 1 if values.ndim == 1 else values.shape[1]
        kind = {1: "Scalar", 3: "Vector", 9: "Tensor"}[width]
        lines += [f'   <Attribute Name="{name}" AttributeType="{kind}" Center="Node">',
                  f'    <DataItem Dimensions="{len(values)} {width}" NumberType="Float" '
                  f'Precision="8" Format="HDF">{h5_name}:/fields/{name}</DataItem>',
                  "   </Attribute>"]
    for name, values in cell_fields.items():
        lines += [f'   <Attribute Name="{name}" AttributeType="Scalar" Center="Cell">',
                  f'    <DataItem Dimensions="{len(values)} 1" NumberType="Float" '
                  f'Precision="8" Format="HDF">{h5_name}:/fields/{name}</DataItem>',
                  "   </Attribute>"]
    lines += ["  </Grid>", "  </Grid>", " </Domain>", "</Xdmf>"]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path, h5_path


def write_vtu(path, X, Y, triangles, fields, cell_fields=None):
    """The same fields as a VTK unstructured grid (pyvista), readable by ParaView."""
    import pyvista

    pts = _points3(X, Y)
    tri = np.asarray(triangles, dtype=np.int64)
    cells = np.hstack([np.full((len(tri), 1), 3, dtype=np.int64), tri]).ravel()
    grid = pyvista.UnstructuredGrid(cells, np.full(len(tri), 5, dtype=np.uint8), pts)
    for name, values in fields.items():
        grid.point_data[name] = np.asarray(values, dtype=float)
    for name, values in (cell_fields or {}).items():
        grid.cell_data[name] = np.asarray(values, dtype=float)
    grid.save(path)
    return path
