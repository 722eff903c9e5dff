"""Fields for ParaView, pyvista, meshio and dolfinx: XDMF (+HDF5), VTU and the wall VTP.

Every method's result is written the same way: point fields on a triangulation of the
cross-section, placed in 3-D on the plane ``x3 = 1`` of the hopper frame (so several
sections or the hopper wall can be shown together).  The FE solver hands over its
mesh's vertices and cells; the radial and spectral solvers a triangulated polar grid.
Before writing, coincident points are merged (the polar grid's axis row is one point)
and every triangle is turned counter-clockwise seen from +x3 (:func:`clean_triangulation`).

Named, collapsed fields: ``P``, ``T`` (3x3 tensor), ``T_11`` ... ``T_33``, ``v``
(Cartesian velocity, the active vector), ``V_z``, ``secondary_speed``, ``psi``, ``L``;
with ``[units]`` also ``P_kPa``, ``T_kPa`` and, with a discharge, ``v_m_s``,
``V_z_m_s``, ``secondary_speed_m_s``.

The XDMF file has one uniform grid named ``mesh`` (the name dolfinx's
``XDMFFile.read_mesh`` looks for) whose first attribute is the integer cell attribute
``parent_cell`` (so ``read_meshtags(mesh, "mesh")`` reads it), and no temporal
collection, so meshio reads it too.  Scene, method, versions and accuracy travel as
JSON: an ``Information`` element and an HDF5 attribute of the XDMF, field data of the
VTU/VTP files.
"""

import json
import os
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["write_xdmf", "write_vtu", "write_wall_vtp", "save_dataset", "field_arrays",
           "unit_arrays", "clean_triangulation", "METADATA_KEY"]

_COMPONENTS = ("1", "2", "3")
METADATA_KEY = "fem_hopper"  # name of the JSON metadata in every file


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


def unit_arrays(arrays, units, velocity_scale=None):
    """Physical copies of dimensionless arrays, named with their units.

    Stresses (``P``, ``T``, ``normal_stress``, ``shear_stress``) times ``rho_b g h`` in
    kPa; velocities (``v``, ``V_z``, ``secondary_speed``) times ``velocity_scale`` in
    m/s (at the same height ``h``), when it is known.
    """
    out = {}
    for name in ("P", "T", "normal_stress", "shear_stress"):
        if name in arrays:
            out[f"{name}_kPa"] = units.stress_kpa(arrays[name])
    if velocity_scale is not None:
        for name in ("v", "V_z", "secondary_speed"):
            if name in arrays:
                out[f"{name}_m_s"] = np.asarray(arrays[name]) * velocity_scale
    return out


def clean_triangulation(X, Y, triangles, tolerance=1e-12):
    """Merge coincident points, drop collapsed triangles, orient all counter-clockwise.

    Args:
        X, Y: point coordinates on the plane.
        triangles: ``(m, 3)`` vertex indices.
        tolerance: points closer than this fraction of the section's size are one.

    Returns:
        ``(keep, triangles, kept_triangles)``: indices of the points kept (into X, Y and
        the point fields), the triangles in the new numbering, and the boolean mask of
        the input triangles kept (for cell fields).
    """
    X = np.asarray(X, dtype=float).ravel()
    Y = np.asarray(Y, dtype=float).ravel()
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    scale = max(float(np.max(np.abs(np.concatenate([X, Y])))) if X.size else 0.0, 1e-300)
    key = np.round(np.column_stack([X, Y]) / (scale * tolerance)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    # keep the points in their given order (a triangulation without duplicates is unchanged)
    order = np.argsort(first)
    keep = first[order]
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    tri = rank[inverse.ravel()][tri]
    distinct = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri = tri[distinct]
    x, y = X[keep], Y[keep]
    area2 = ((x[tri[:, 1]] - x[tri[:, 0]]) * (y[tri[:, 2]] - y[tri[:, 0]])
             - (x[tri[:, 2]] - x[tri[:, 0]]) * (y[tri[:, 1]] - y[tri[:, 0]]))
    flip = area2 < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    return keep, tri, distinct


def _kind(values):
    values = np.asarray(values)
    width = 1 if values.ndim == 1 else values.shape[1]
    return width, {1: "Scalar", 3: "Vector", 9: "Tensor"}[width]


def write_xdmf(path, points, triangles, fields, cell_fields=None, metadata=None):
    """Write ``path`` (.xdmf) and its heavy data ``path`` with .h5.

    Args:
        points: ``(n, 3)`` coordinates.
        triangles: ``(m, 3)`` vertex indices.
        fields: name -> array of shape ``(n,)``, ``(n, 3)`` or ``(n, 9)``.
        cell_fields: name -> array of shape ``(m,)``; ``parent_cell`` (integers) is
            written first, as the grid's mesh tags.
        metadata: JSON-able dict stored with the file.
    """
    import h5py

    cell_fields = dict(cell_fields or {})
    h5_path = os.path.splitext(path)[0] + ".h5"
    h5_name = os.path.basename(h5_path)
    pts = np.asarray(points, dtype=float)
    tri = np.asarray(triangles, dtype=np.int64)
    parent = np.asarray(cell_fields.pop("parent_cell", np.arange(len(tri))), dtype=np.int32)
    meta = json.dumps(metadata or {})
    with h5py.File(h5_path, "w") as h5:
        h5.attrs[METADATA_KEY] = meta
        h5["mesh/geometry"] = pts
        h5["mesh/topology"] = tri
        h5["mesh/parent_cell"] = parent
        for name, values in {**fields, **cell_fields}.items():
            h5[f"fields/{name}"] = np.asarray(values, dtype=float)

    def item(dims, kind, precision, ref):
        return (f'<DataItem Dimensions="{dims}" NumberType="{kind}" Precision="{precision}" '
                f'Format="HDF">{h5_name}:{ref}</DataItem>')

    lines = ['<?xml version="1.0"?>', '<Xdmf Version="3.0">', " <Domain>",
             '  <Grid Name="mesh" GridType="Uniform">',
             # meshio parses an Information element's text as its field data: an empty map
             f"   <Information Name={quoteattr(METADATA_KEY)} Value={quoteattr(meta)}>"
             "&lt;main/&gt;</Information>",
             f'   <Topology TopologyType="Triangle" NumberOfElements="{len(tri)}" NodesPerElement="3">',
             "    " + item(f"{len(tri)} 3", "Int", 8, "/mesh/topology"),
             "   </Topology>",
             '   <Geometry GeometryType="XYZ">',
             "    " + item(f"{len(pts)} 3", "Float", 8, "/mesh/geometry"),
             "   </Geometry>",
             # first attribute: what dolfinx's read_meshtags(mesh, "mesh") reads
             '   <Attribute Name="parent_cell" AttributeType="Scalar" Center="Cell">',
             "    " + item(f"{len(tri)}", "Int", 4, "/mesh/parent_cell"),
             "   </Attribute>"]
    for name, values in fields.items():
        width, kind = _kind(values)
        lines += [f'   <Attribute Name="{name}" AttributeType="{kind}" Center="Node">',
                  "    " + item(f"{len(values)} {width}", "Float", 8, f"/fields/{name}"),
                  "   </Attribute>"]
    for name, values in cell_fields.items():
        lines += [f'   <Attribute Name="{name}" AttributeType="Scalar" Center="Cell">',
                  "    " + item(f"{len(values)} 1", "Float", 8, f"/fields/{name}"),
                  "   </Attribute>"]
    lines += ["  </Grid>", " </Domain>", "</Xdmf>"]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path, h5_path


def _set_metadata(dataset, metadata):
    dataset.field_data[METADATA_KEY] = np.array([json.dumps(metadata or {})])


def write_vtu(path, points, triangles, fields, cell_fields=None, metadata=None):
    """The same fields as a VTK unstructured grid (pyvista), readable by ParaView."""
    import pyvista

    tri = np.asarray(triangles, dtype=np.int64)
    cells = np.hstack([np.full((len(tri), 1), 3, dtype=np.int64), tri]).ravel()
    grid = pyvista.UnstructuredGrid(cells, np.full(len(tri), 5, dtype=np.uint8),
                                    np.asarray(points, dtype=float))
    for name, values in (cell_fields or {}).items():
        grid.cell_data[name] = np.asarray(values)
    return save_dataset(grid, path, fields, "P", metadata)


def write_wall_vtp(path, points, fields, metadata=None):
    """The wall of the cross-section as a closed polyline (VTK PolyData).

    Args:
        points: ``(n, 3)`` wall points in order around the circumference.
        fields: name -> point array (``normal_stress``, ``shear_stress``, ``v`` ...).
    """
    import pyvista

    pts = np.asarray(points, dtype=float)
    n = len(pts)
    line = np.concatenate([[n + 1], np.arange(n), [0]])
    wall = pyvista.PolyData(pts, lines=line)
    return save_dataset(wall, path, fields, "normal_stress", metadata)


def save_dataset(dataset, path, point_fields, scalars, metadata=None):
    """Attach point fields (``v`` the active vector, ``scalars`` the active scalar when
    present) and the metadata to a pyvista dataset, and write it to ``path``."""
    for name, values in point_fields.items():
        dataset.point_data[name] = np.asarray(values, dtype=float)
    if "v" in point_fields:
        dataset.point_data.active_vectors_name = "v"
    if scalars in point_fields:
        dataset.point_data.active_scalars_name = scalars
    _set_metadata(dataset, metadata)
    dataset.save(path)
    return path
