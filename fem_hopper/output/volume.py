"""The 3-D hopper between two heights, from the similarity solution on one section.

A similarity solution is known everywhere once it is known on the plane ``x3 = 1``: the
point ``x = z (X, Y, 1)`` at height ``z`` above the apex lies on the ray through
``(X, Y, 1)``, where stresses scale with the distance from the apex and velocities with
its inverse square (``docs/equations.md``)::

    T(x) = z T_bar(X, Y),        v(x) = v_bar(X, Y) / z^2

(``rho g = 1``, ``v3(0, 0) = -1`` at ``z = 1``).  With ``[units]`` the same in kPa,
``rho_b g z T_bar``, and m/s, ``c v_bar / z^2`` with ``c = discharge / (rho_b Q)``
(:meth:`fem_hopper.post.Units.velocity_scale`).  The section's triangulation is swept
along the rays into ``layers`` layers of wedge cells between ``z_outlet`` and ``z_rim``,
so the wall nodes lie on the hopper's wall and ParaView's Stream Tracer follows the
grains (with the secondary circulation) through the real hopper.
"""

import numpy as np

__all__ = ["volume_grid", "write_volume"]

VTK_WEDGE = 13


def volume_grid(X, Y, triangles, fields, z_outlet, z_rim, layers=24, units=None,
                velocity_scale_per_unit=None):
    """Points, wedge cells and point fields of the swept hopper.

    Args:
        X, Y: section points on the plane x3 = 1 (no duplicates).
        triangles: ``(m, 3)`` counter-clockwise triangles.
        fields: dimensionless section arrays ``P``, ``T`` (9), ``v`` (3), ``L``...
        z_outlet, z_rim: heights above the apex (metres with ``units``).
        layers: wedge layers between them.
        units: optional :class:`fem_hopper.post.Units`.
        velocity_scale_per_unit: ``discharge / (rho_b Q)`` [m^3/s] when known.

    Returns:
        ``(points, cells, point_data)``: ``(n (layers+1), 3)`` points, ``(m layers, 6)``
        wedge node indices, dict of arrays.
    """
    X = np.asarray(X, dtype=float).ravel()
    Y = np.asarray(Y, dtype=float).ravel()
    tri = np.asarray(triangles, dtype=np.int64)
    n = len(X)
    z = np.linspace(z_outlet, z_rim, layers + 1)
    zz = np.repeat(z, n)  # height of every point, layer by layer
    points = np.column_stack([np.tile(X, layers + 1) * zz, np.tile(Y, layers + 1) * zz, zz])
    # a wedge: the triangle on the lower layer, then the same one on the upper layer
    cells = np.concatenate([np.hstack([tri + k * n, tri + (k + 1) * n]) for k in range(layers)])
    stress = {"P": 1, "T": 1}  # scale with z
    velocity = {"v": 2, "V_z": 2, "secondary_speed": 2}  # scale with z^-2
    data = {}
    for name, values in fields.items():
        values = np.asarray(values, dtype=float)
        tiled = np.concatenate([values] * (layers + 1))
        factor = None
        if name in stress:
            factor = zz
        elif name in velocity:
            factor = zz ** -2.0
        if factor is None:  # psi, L: not part of the volume output
            continue
        data[name] = tiled * (factor if tiled.ndim == 1 else factor[:, None])
    data["height"] = zz
    if units is not None:
        for name in ("P", "T"):
            data[f"{name}_kPa"] = units.stress_kpa(data[name], height=1.0)
        if velocity_scale_per_unit is not None:
            for name in ("v", "V_z", "secondary_speed"):
                data[f"{name}_m_s"] = data[name] * velocity_scale_per_unit
    return points, cells, data


def write_volume(path, points, cells, point_data, metadata=None):
    """Write the swept hopper as a VTK unstructured grid of wedges (``.vtu``)."""
    import pyvista

    from .fields import save_dataset

    cells = np.asarray(cells, dtype=np.int64)
    vtk_cells = np.hstack([np.full((len(cells), 1), 6, dtype=np.int64), cells]).ravel()
    grid = pyvista.UnstructuredGrid(vtk_cells, np.full(len(cells), VTK_WEDGE, dtype=np.uint8),
                                    np.asarray(points, dtype=float))
    return save_dataset(grid, path, point_data, "P", metadata)
