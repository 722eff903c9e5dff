"""A results folder from solved scenes: ``summary.json`` (contract), ``summary.txt``,
and, when the scene's ``[output]`` asks, wall samples, fields and figures.

Everything is written into a hidden staging folder first and moved into place at the
end, ``summary.json`` last: a failed or interrupted run never leaves a half-written
result that looks complete.
"""

import json
import os
import shutil
import tempfile

import numpy as np

from .. import post, progress
from ..errors import InputError
from ..parallel import is_root

__all__ = ["write_results", "collect_law", "write_collected", "lagrange_folder", "summary_record",
           "SCHEMA_VERSION"]

# Version of the summary.json layout (docs/formats.md, section 4.1): raised when a key
# changes meaning or disappears; adding keys keeps it.
SCHEMA_VERSION = 1

#: Hidden folder of the results folder that the FE files are written into first
LAGRANGE_FOLDER = ".partial-lagrange"


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def summary_record(scene, solution, seconds=None, cpu_seconds=None):
    """The contract's summary for one solution (``seconds``, ``cpu_seconds``: wall and
    CPU time of solving every law of the run)."""
    from .. import __version__

    info = dict(solution.info)
    record = {
        "schema_version": SCHEMA_VERSION,
        "fem_hopper_version": __version__,
        "method": info.pop("method", solution.method),
        "scene": scene.data,
        "probes": solution.probes(scene.probes()),
        "dofs": info.pop("dofs", None),
        "newton_iterations": info.pop("newton_iterations", None),
        "solve_seconds": info.pop("solve_seconds", seconds),
        # the solver's estimate of its own error (relative L2 of P and v, peak wall stress)
        "accuracy": info.pop("accuracy", None),
    }
    if seconds is not None:
        record["total_seconds"] = seconds
    if cpu_seconds is not None:
        record["total_cpu_seconds"] = cpu_seconds
    from ..massflow.summary import mass_flow_fields  # min L / mean L; the limit if asked
    record.update(mass_flow_fields(scene, solution))
    record["info"] = info
    return _jsonable(record)


def _summary_text(summaries, units):
    lines = []
    for model, s in summaries.items():
        sc = s["scene"]
        h, m = sc["hopper"], sc["material"]
        lines.append(f"fem-hopper result: {model.upper()} by method {s['method']}")
        lines.append(f"  hopper: {h['shape']}, "
                     + (f"file {h['file']} ({h['units']})" if h["shape"] == "outline"
                        else f"theta_w = {h['theta_w_deg']:g} deg")
                     + (f", p = {h['p']:g}" if h["shape"] == "pnorm" else "")
                     + (f", tilt = {h['tilt_deg']:g} deg" if h["tilt_deg"] else ""))
        lines.append(f"  material: delta = {m['delta_deg']:g} deg, mu_w = {m['mu_w']:g}")
        extra = [f"{k} = {s[k]}" for k in ("dofs", "newton_iterations") if s.get(k) is not None]
        if s.get("solve_seconds") is not None:
            extra.append(f"solve {s['solve_seconds']:.3g} s")
        if extra:
            lines.append("  " + ", ".join(extra))
        acc = s.get("accuracy")
        if acc:
            lines.append("  estimated relative errors: P {P:.2g}, v {v:.2g}, wall max {wall_max:.2g}"
                         .format(**acc) + ("" if acc.get("resolved", True)
                                           else "  (NOT RESOLVED to the target)"))
            if "probe_max" in acc:
                lines.append(f"  estimated error at the probes: at most {acc['probe_max']:.2g}")
        rigid = (s.get("info") or {}).get("checks", {}).get("near_rigid")
        if rigid:
            lines.append("  a region of the section barely deforms: min L / mean L = "
                         f"{rigid['min_L_over_mean_L']:.2g} (near the mass-flow limit)")
        if s.get("flow_rate") is not None:
            lines.append(f"  dimensionless discharge Q = -int v3 dA = {s['flow_rate']:.6g}")
        lines.append("  probes (plane x3 = 1, rho g = 1, v3(0,0) = -1):")
        lines.append("        X        Y            P          v1          v2          v3")
        for p in s["probes"]:
            v = p["v"]
            lines.append(f"  {p['X']:8.4f} {p['Y']:8.4f} {p['P']:12.8f} {v[0]:11.3e} {v[1]:11.3e}"
                         f" {v[2]:11.8f}")
        if units is not None:
            lines.append(f"  at h = {units.height:g} m, rho_b = {units.bulk_density:g} kg/m^3: "
                         f"P(axis) = {units.stress_kpa(s['probes'][0]['P']):.4g} kPa"
                         if s["probes"] else "")
        if "wall" in s:
            w = s["wall"]
            lines.append(f"  wall normal stress: min {w['min']:.6g}, max {w['max']:.6g}"
                         + (f" ({w['min_kpa']:.4g} to {w['max_kpa']:.4g} kPa)"
                            if "max_kpa" in w else "")
                         + " at (X, Y) = ({:.4g}, {:.4g})".format(*w["max_at"]))
            lines.append(f"  wall shear stress: max {w['shear_max']:.6g}"
                         + (f" ({w['shear_max_kpa']:.4g} kPa)" if "shear_max_kpa" in w else ""))
        lines.append("")
    return "\n".join(lines)


def _mesh_samples(solution, polar_samples=None):
    """Fields at the FE mesh's own points (None for methods without a mesh).

    The stream function comes from the polar samples (ray integration needs a
    star-shaped section), interpolated linearly onto the mesh points; without them the
    mesh files carry no ``psi``.
    """
    if not hasattr(solution, "output_points"):
        return None
    indicator = getattr(solution, "error_indicator", None)
    ids = solution.owned_cell_ids().astype(float)
    # per cell: its global index and eta_K of the error estimate (sub-triangles carry
    # their cell's values)
    columns = ids[:, None] if indicator is None else np.column_stack([ids, indicator])
    X, Y, triangles, values = solution.output_points(columns)
    cell_fields = {"parent_cell": np.rint(values[:, 0]).astype(np.int64)}
    if indicator is not None:
        cell_fields["error_indicator"] = np.sqrt(np.maximum(values[:, 1], 0.0))
    f = solution.evaluate(X, Y)
    samples = {"X": X, "Y": Y, "T": f["T"], "v": f["v"], "L": f["L"],
               "P": post.mean_stress(f["T"]), "V_z": post.vertical_velocity(f["v"]),
               "secondary_speed": post.secondary_speed(X, Y, f["v"]), "triangles": triangles,
               "cell_fields": cell_fields}
    if polar_samples is not None:
        from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

        pts = np.column_stack([polar_samples["X"].ravel(), polar_samples["Y"].ravel()])
        psi = polar_samples["psi"].ravel()
        q = np.column_stack([np.ravel(X), np.ravel(Y)])
        values = LinearNDInterpolator(pts, psi)(q)
        outside = ~np.isfinite(values)  # beyond the grid's outer ring, next to the wall
        if np.any(outside):
            values[outside] = NearestNDInterpolator(pts, psi)(q[outside])
        samples["psi"] = values.reshape(np.shape(X))
    return samples


def _velocity_scale(summary):
    """m/s per unit of the dimensionless velocity at ``units.height``, or None."""
    return (summary.get("units") or {}).get("velocity_scale_m_s")


def versions():
    """Versions of fem_hopper and of the libraries that computed a result."""
    import platform
    import sys

    from .. import __version__

    out = {"fem_hopper": __version__, "python": platform.python_version(),
           "numpy": np.__version__}
    for name in ("dolfinx", "petsc4py", "gmsh", "scipy"):
        module = sys.modules.get(name)
        if module is not None and hasattr(module, "__version__"):
            out[name] = module.__version__
    return out


def _metadata(summary, model, frame=None):
    """What travels with every field file: scene, law, method, accuracy, versions, frame."""
    return _jsonable({
        "schema_version": SCHEMA_VERSION, "model": model, "method": summary["method"],
        "scene": summary["scene"], "accuracy": summary.get("accuracy"), "versions": versions(),
        "frame": None if frame is None else frame.name,
        "coordinates": None if frame is None else frame.description,
        "scaling": "dimensionless fields: rho g = 1 at unit height, v3(0, 0) = -1",
        "units": summary.get("units"),
    })


def write_results(scene, solutions, out_dir, seconds=None, cpu_seconds=None):
    """Write the results folder.

    Collective under MPI: every rank evaluates (the FE solution is distributed), only
    rank 0 writes.

    Args:
        scene: the :class:`~fem_hopper.scene.Scene` solved.
        solutions: dict model name -> Solution; the scene's own model first.
        out_dir: folder to create or update.
        seconds: total wall time, for the summary.
        cpu_seconds: CPU time of this process over the same span (on a shared machine
            the steadier measure of the work).

    Returns:
        list of written file names.
    """
    fe = [sol for sol in solutions.values() if sol.method == "fe"]
    lagrange = lagrange_folder(scene, out_dir, bool(fe), fe[0].comm if fe else None)
    try:
        collected = {model: collect_law(scene, model, sol, lagrange) for model, sol in solutions.items()}
    except BaseException:
        if lagrange is not None and is_root():
            shutil.rmtree(lagrange, ignore_errors=True)
        raise
    return write_collected(scene, collected, out_dir, seconds, cpu_seconds, lagrange)


def collect_law(scene, model, solution, lagrange=None):
    """What the results folder needs of one law's solution, as plain data.

    The summary record (without the run's timings), the wall samples, the field samples
    and, into the folder ``lagrange`` (:func:`lagrange_folder`), the FE solution's
    degree-k files.  Nothing returned refers to the solver's objects, so a law solved
    in another process (:mod:`fem_hopper.run`) hands over this instead of its solution.
    Collective under MPI.

    Returns:
        dict with ``summary``, and ``wall``, ``sample``, ``mesh`` where the scene's
        ``[output]`` asks for them.
    """
    out = scene["output"]
    units = scene.units()
    # Polar sampling (grids, psi, the discharge quadrature) needs theta < C(phi); other
    # outlines are sampled on the FE mesh and along the outline itself.
    star = scene.is_star_shaped()
    section = scene.section()
    shape = section.polar_shape() if star else None
    law_scene = scene.with_material(model) if model != scene["material"]["model"] else scene
    s = summary_record(law_scene, solution)
    s["flow_rate"] = solution.flow_rate()
    if units is not None:
        s["units"] = {"bulk_density_kg_m3": units.bulk_density, "gravity_m_s2": units.gravity,
                      "height_m": units.height,
                      "probe_P_kPa": [units.stress_kpa(p["P"]) for p in s["probes"]]}
        vs = units.velocity_scale(s["flow_rate"]) if s["flow_rate"] else None
        if vs is not None:
            s["units"]["velocity_scale_m_s"] = vs
    law = {"summary": s}
    if out["wall"] or out["figures"]:
        progress.report(f"{model}: sampling wall stresses")
        w = post.sample_wall(solution, section, n=out["wall_points"])
        law["wall"] = w
        peak = post.peak_wall_normal_stress(solution, section, n=out["wall_points"])
        s["wall"] = {"min": float(w["normal_stress"].min()), "max": peak["value"],
                     "max_at": [peak["X"], peak["Y"]],
                     "shear_max": float(w["shear_stress"].max())}
        if units is not None:
            for key in ("min", "max", "shear_max"):
                s["wall"][f"{key}_kpa"] = float(units.stress_kpa(s["wall"][key]))
    volume = out["volume"] is not None
    if out["fields"] or out["figures"] or volume:
        progress.report(f"{model}: sampling fields")
        polar = post.sample_polar(solution, shape, *out["grid"]) if star else None
        mesh = _mesh_samples(solution, polar) if (out["fields"] or polar is None) else None
        if polar is None and mesh is None:
            raise InputError("output: fields of a non-star-shaped outline need the fe method")
        # figures and the volume: the polar grid where there is one (smooth and
        # compact), the FE sub-triangulation otherwise
        law["sample"] = polar if polar is not None else mesh
        if out["fields"]:
            law["mesh"] = mesh if mesh is not None else polar
    if lagrange is not None and solution.method == "fe":
        _lagrange_files(model, solution, s, lagrange)
    return law


def _with_timings(summary, seconds, cpu_seconds):
    """``summary`` with the run's wall and CPU seconds after its accuracy (contract order)."""
    out = {}
    for key, value in summary.items():
        out[key] = seconds if key == "solve_seconds" and value is None else value
        if key == "accuracy":
            if seconds is not None:
                out["total_seconds"] = seconds
            if cpu_seconds is not None:
                out["total_cpu_seconds"] = cpu_seconds
    return out


def write_collected(scene, collected, out_dir, seconds=None, cpu_seconds=None, lagrange=None):
    """Write the results folder from :func:`collect_law`'s records (dict model -> record,
    the scene's own model first) and the run's timings; rank 0 writes.

    Returns:
        list of written file names (empty on other ranks).
    """
    if not is_root():
        return []
    summaries = {m: _with_timings(law["summary"], seconds, cpu_seconds) for m, law in collected.items()}
    pick = lambda key: {m: law[key] for m, law in collected.items() if key in law}  # noqa: E731
    return _write(out_dir, scene, summaries, pick("sample"), pick("wall"), pick("mesh"), scene.units(),
                  lagrange)


def _write_volume(stage, scene, model, f, keep, tri, arrays, units, summary):
    """``volume_<model>.vtu``: the hopper between two heights (hopper frame)."""
    from .volume import volume_grid, write_volume

    v = scene["output"]["volume"]
    q = summary.get("flow_rate")
    per_unit = units.velocity_scale(q, height=1.0) if (units is not None and q) else None
    points, cells, data = volume_grid(np.ravel(f["X"])[keep], np.ravel(f["Y"])[keep], tri, arrays,
                                      v["z_outlet"], v["z_rim"], v.get("layers", 24), units,
                                      per_unit)
    name = f"volume_{model}.vtu"
    meta = _metadata(summary, model)
    meta["coordinates"] = ("hopper frame: apex at the origin, e3 up the axis, heights "
                           + ("in metres" if units is not None else "in units of the section's height"))
    write_volume(os.path.join(stage, name), points, cells, data, meta)
    return name


def _frame(scene):
    from .frame import output_frame

    return output_frame(scene)


def lagrange_folder(scene, out_dir, fe=True, comm=None):
    """The hidden folder of ``out_dir`` for the FE solutions' degree-k VTK files and
    checkpoints, created empty (collective over ``comm``, default this process alone), or
    None when the scene asks no fields or no law is solved by FE (``fe``).
    :func:`_write` empties it into place."""
    if not (scene["output"]["fields"] and fe):
        return None
    folder = os.path.join(out_dir, LAGRANGE_FOLDER)
    if comm is None or comm.rank == 0:
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(folder)
    if comm is not None:
        comm.barrier()
    return folder


def _lagrange_files(model, sol, summary, folder):
    """One FE solution's degree-k VTK file and checkpoint, into ``folder`` (collective)."""
    from ..fem.checkpoint import save_checkpoint, write_lagrange_vtk

    comm = sol.comm
    degree = sol.info.get("degree")
    stem = f"fields_{model}_P{degree}"
    meta = _metadata(summary, model)
    write_lagrange_vtk(sol, os.path.join(folder, stem + ".pvd"))
    save_checkpoint(sol, os.path.join(folder, f"solution_{model}.npz"), meta)
    comm.barrier()
    if comm.rank == 0:  # dolfinx writes no field data: the metadata goes into each piece
        import pyvista

        from .fields import _set_metadata

        meta["coordinates"] = "hopper frame, the solved (sector) mesh on the plane x3 = 1"
        for name in sorted(os.listdir(folder)):
            if name.startswith(stem + "_p") and name.endswith(".vtu"):
                piece = pyvista.read(os.path.join(folder, name))
                _set_metadata(piece, meta)
                piece.save(os.path.join(folder, name))


def _write(out_dir, scene, summaries, samples, walls, meshes, units, lagrange=None):
    from .fields import (clean_triangulation, field_arrays, unit_arrays, write_vtu,
                         write_wall_vtp, write_xdmf)

    frame = _frame(scene)
    os.makedirs(out_dir, exist_ok=True)
    stage = tempfile.mkdtemp(prefix=".partial-", dir=out_dir)
    written = []
    try:
        for model, w in (walls.items() if scene["output"]["wall"] else ()):
            name = f"wall_{model}.csv"
            cols = [w["phi"], w["arclength"], w["X"], w["Y"], w["normal_stress"],
                    w["normal_stress_unit_r"], w["shear_stress"]]
            header = "phi_rad,arclength,X,Y,normal_stress,normal_stress_unit_r,shear_stress"
            if units is not None:
                cols.append(units.stress_kpa(w["normal_stress"]))
                header += ",normal_stress_kPa"
            np.savetxt(os.path.join(stage, name), np.column_stack(cols), delimiter=",",
                       header=header, comments="")
            arrays = {k: w[k] for k in ("normal_stress", "shear_stress", "normal_stress_unit_r",
                                        "v", "N", "phi", "arclength")}
            if units is not None:
                arrays.update(unit_arrays(arrays, units, _velocity_scale(summaries[model])))
            write_wall_vtp(os.path.join(stage, f"wall_{model}.vtp"), frame.points(w["X"], w["Y"]),
                           arrays, _metadata(summaries[model], model, frame))
            written += [name, f"wall_{model}.vtp"]
        for model, f in (samples.items() if scene["output"]["volume"] is not None else ()):
            keep, tri, _ = clean_triangulation(f["X"], f["Y"], f["triangles"])
            arrays = {k: v[keep] for k, v in field_arrays(f).items()}
            written.append(_write_volume(stage, scene, model, f, keep, tri, arrays, units,
                                         summaries[model]))
        for model, f in meshes.items():
            keep, tri, kept = clean_triangulation(f["X"], f["Y"], f["triangles"])
            arrays = {k: v[keep] for k, v in field_arrays(f).items()}
            cells = {k: np.asarray(v)[kept] for k, v in f.get("cell_fields", {}).items()}
            if units is not None:
                arrays.update(unit_arrays(arrays, units, _velocity_scale(summaries[model])))
            points = frame.points(np.ravel(f["X"])[keep], np.ravel(f["Y"])[keep])
            meta = _metadata(summaries[model], model, frame)
            stem = f"fields_{model}"
            write_xdmf(os.path.join(stage, stem + ".xdmf"), points, tri, arrays, cells, meta)
            write_vtu(os.path.join(stage, stem + ".vtu"), points, tri, arrays, cells, meta)
            written += [stem + ".xdmf", stem + ".h5", stem + ".vtu"]
        if scene["output"]["figures"]:
            from .figures import flow_figure, wall_figure
            models = list(summaries)
            paths = flow_figure([samples[m] for m in models], os.path.join(stage, "flow.png"),
                                titles=models, units=units)
            paths += wall_figure([walls[m] for m in models], os.path.join(stage, "wall.png"),
                                 titles=models, units=units)
            written += [os.path.basename(p) for p in paths]

        main_model = next(iter(summaries))
        summary = dict(summaries[main_model])
        if len(summaries) > 1:
            summary["models"] = {m: {"method": s["method"], "probes": s["probes"],
                                     "flow_rate": s["flow_rate"], "wall": s.get("wall")}
                                 for m, s in summaries.items()}
        with open(os.path.join(stage, "summary.txt"), "w") as f:
            f.write(_summary_text(summaries, units))
        written.append("summary.txt")
        with open(os.path.join(stage, "summary.json"), "w") as f:
            json.dump(_jsonable(summary), f, indent=1)
        if lagrange is not None:
            for name in sorted(os.listdir(lagrange)):
                os.replace(os.path.join(lagrange, name), os.path.join(stage, name))
                written.append(name)
        for name in written:
            os.replace(os.path.join(stage, name), os.path.join(out_dir, name))
        # summary.json last: its presence means the folder is complete
        os.replace(os.path.join(stage, "summary.json"), os.path.join(out_dir, "summary.json"))
        written.append("summary.json")
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if lagrange is not None:
            shutil.rmtree(lagrange, ignore_errors=True)
    return written
