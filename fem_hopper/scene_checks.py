"""Keys a scene gives that the run will not use: each becomes a warning on stderr.

A value that is valid but has no effect (``p`` on a cone, a discharge without a bulk
density, an ``[fe]`` table on a radial run) is silently ignored otherwise, and the user
believes it was applied.  The checks read the raw table (what was written) and the
resolved scene (what will run).
"""

__all__ = ["unused_keys"]

# keys of [hopper] that belong to one shape family
_SHAPE_KEYS = {
    "p": ("pnorm",),
    "ratio": ("nozzle",),
    "offset": ("nozzle",),
    "theta_w_deg": ("cone", "pnorm", "nozzle"),
}
_OUTLINE_KEYS = ("file", "units", "height", "apex", "outlet_file", "z_rim", "z_outlet", "layer",
                 "spline", "similarity_tol", "corner_radius")
# method-specific tables and the methods that read them
_METHOD_TABLES = {"fe": ("fe",), "spectral": ("spectral",), "radial": ("radial",)}


def _method(out):
    """The method the run will use: :func:`fem_hopper.solve.resolve_method`'s answer."""
    from .scene import Scene
    from .solve import resolve_method

    return resolve_method(Scene(out))


def unused_keys(raw, out):
    """Warnings (one line each) for the keys of ``raw`` that ``out`` will not use.

    Args:
        raw: the scene as written (after ``--set`` overrides).
        out: the resolved scene (defaults filled in).
    """
    notes = []
    hopper = raw.get("hopper", {})
    shape = out["hopper"]["shape"]
    for key, shapes in _SHAPE_KEYS.items():
        if key in hopper and shape not in shapes:
            notes.append(f"hopper.{key} does not apply to shape = {shape!r} (ignored)")
    if shape != "outline":
        for key in _OUTLINE_KEYS:
            if key in hopper:
                notes.append(f"hopper.{key} applies to shape = 'outline' only (ignored)")
    elif "outlet_file" in hopper:
        for key in ("height", "apex"):
            if key in hopper:
                notes.append(f"hopper.{key} is ignored with hopper.outlet_file: the apex is "
                             "computed from the two sections")
    units = raw.get("units", {})
    if out["units"]["bulk_density"] <= 0:
        for key in ("discharge", "height", "gravity"):
            if key in units:
                notes.append(f"units.{key} needs units.bulk_density > 0 (ignored: results are "
                             "dimensionless)")
    method = _method(out)
    if method == "radial" and "max_error" in raw.get("solver", {}):
        notes.append("solver.max_error does not apply to the radial method (ignored: it refuses "
                     "an unresolved profile itself)")
    for table, methods in _METHOD_TABLES.items():
        if table in raw and raw[table] and method not in methods:
            # name the keys: an override (--set, --petsc) is not a table the user wrote
            keys = ", ".join(f"{table}.{k}" for k in sorted(raw[table]))
            notes.append(f"[{table}] ({keys}) does not apply to this run (method {method!r}; "
                         "ignored)" + (" (--petsc is for the fe method)"
                                       if "petsc_options" in raw[table] else ""))
    return notes
