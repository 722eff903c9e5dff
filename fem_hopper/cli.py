"""The ``fem-hopper`` command line (see ``docs/formats.md``).

Sub-commands:

* ``radial``: the right-cone (Jenike-type) solution as JSON;
* ``run``: a scene file to a results folder with ``summary.json``;
* ``compare``: the same scene by two methods, their differences and timings;
* ``outline``: what was understood from a CAD outline (figure and summary);
* ``converge``: a convergence study of FE and spectral ladders (``fem_hopper.study``).
* ``chart``: mass-flow design charts (:mod:`fem_hopper.massflow`).

Every failure the user can cause or meet (bad input, no solution, no convergence, a
non-physical result) ends with one line ``fem-hopper: error: ...`` on stderr and exit
status 2; nothing half-written is left looking like a result.
"""

import argparse
import json
import logging
import math
import os
import sys
import time

from . import limits, progress
from .errors import HopperError, InputError
from .output.paths import prepare_file, prepare_out_dir, write_json
from .parallel import is_root

__all__ = ["main", "build_parser"]

EXIT_FAILURE = 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2."""

    def error(self, message):
        # main() prints "fem-hopper: error: ..."; name only the sub-command here
        command = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        raise InputError(f"{command}: {message}" if command else message)


def _finite_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _jobs(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0 (0: every core), not {value}")
    return value


def _add_overrides(parser):
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scene key, e.g. --set material.mu_w=0.25 (repeatable)")
    parser.add_argument("--quiet", action="store_true", help="no progress messages on stderr")


def _add_json(parser, what="the JSON"):
    parser.add_argument("--json", default="-", metavar="FILE",
                        help=f"write {what} to FILE ('-' for stdout, the default)")


def _scene_keys_help():
    """The scene's tables and keys with defaults, from the one schema (scene.py)."""
    from .scene import schema

    lines = ["scene keys (table.key = default: meaning [accepted values]):"]
    for table, options in schema().items():
        for key, opt in options.items():
            accepted = " | ".join(map(str, opt.choices)) if opt.choices else opt.requirement
            lines.append(f"  {table}.{key} = {opt.default!r}: {opt.doc}"
                         + (f" [{accepted}]" if accepted else ""))
    return "\n".join(lines)


def build_parser():
    parser = _Parser(
        prog="fem-hopper",
        description="Steady slow granular flow through converging hoppers: similarity solutions "
        "(stress ~ r, velocity ~ r^-2) for von Mises and Matsuoka-Nakai materials.",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"fem-hopper {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    radial = sub.add_parser(
        "radial",
        help="radial solution in a right circular cone (paper Section 3)",
        description="Radial (Jenike-type) similarity solution in the cone theta < theta_w: stresses "
        "T_rr, T_rt, T_tt, T_pp at r = 1 (rho g = 1) and V_r normalised to V_r(0) = -1, as JSON.",
    )
    radial.add_argument("--model", choices=("vm", "mn"), required=True,
                        help="von Mises (vm) or Matsuoka-Nakai (mn)")
    radial.add_argument("--delta", type=_finite_float, required=True, metavar="DEG",
                        help="angle of internal friction in degrees (mu = tan delta): von Mises "
                        f"below {limits.VM_DELTA_MAX_DEG:g}, Matsuoka-Nakai up to "
                        f"{limits.MN_DELTA_MAX_DEG:g}")
    radial.add_argument("--theta-w", type=_finite_float, required=True, metavar="DEG",
                        help="wall half-angle of the cone in degrees, in "
                        f"(0, {limits.THETA_W_MAX_DEG:g})")
    radial.add_argument("--mu-w", type=_finite_float, required=True, metavar="MU",
                        help="coefficient of wall friction, >= 0 and below the mass-flow limit")
    radial.add_argument("--calibration", choices=("paper", "triaxial"), default="paper",
                        help="Matsuoka-Nakai constant: paper 9(1+mu^2) (default) or triaxial 9+8mu^2")
    radial.add_argument("--points", type=int, default=101, metavar="N",
                        help="number of equispaced angles in the output (default 101)")
    _add_json(radial)

    run = sub.add_parser(
        "run",
        help="solve a scene file and write a results folder",
        description="Solve the hopper described by a scene (TOML) file and write DIR/summary.json "
        "with probe values on the plane x3 = 1. Methods: auto (radial for vertical cones, else fe), "
        "radial, spectral, fe.",
        epilog=_scene_keys_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("scene", metavar="SCENE.toml", help="scene file (see docs/formats.md)")
    run.add_argument("--out", required=True, metavar="DIR", help="results folder")
    run.add_argument("--method", choices=("auto", "radial", "spectral", "fe"),
                     help="override solver.method")
    run.add_argument("--petsc", metavar="OPTIONS",
                     help="PETSc options for the fe method, e.g. \"-snes_monitor -ksp_type gmres\"")
    run.add_argument("--json", metavar="FILE",
                     help="also write summary.json's content to FILE ('-' for stdout)")
    run.add_argument("--jobs", type=_jobs, default=0, metavar="N",
                     help="processes for the two laws of output.compare_models: 2 or more solves "
                     "von Mises in a worker beside Matsuoka-Nakai (default 0: 2 when this process "
                     "may use two cores or more, 1 under mpirun; the results are those of 1, to "
                     "rounding)")
    _add_overrides(run)

    compare = sub.add_parser(
        "compare",
        help="solve a scene by two methods and report their differences",
        description="Solve the scene with two methods (default: radial and fe for a vertical cone, "
        "spectral and fe otherwise) and report differences at the probes and in norms over the "
        "cross-section (P relative to max P, v relative to |v3(0,0)| = 1), with timings, as JSON.",
    )
    compare.add_argument("scene", metavar="SCENE.toml", help="scene file")
    compare.add_argument("--methods", nargs=2, metavar=("REFERENCE", "METHOD"),
                         choices=("radial", "spectral", "fe"), help="the two methods")
    _add_overrides(compare)
    _add_json(compare, "the differences")

    outline = sub.add_parser(
        "outline",
        help="show what was understood from a CAD outline",
        description="Read a hopper cross-section (DXF, SVG, CSV/TXT point list, STEP/IGES/BREP), "
        "place it on the plane x3 = 1 (scaled by its height above the apex), validate it and "
        "report the wall half-angle range, corners, symmetry and the FE mesh; draws a PNG.",
    )
    outline.add_argument("file", metavar="FILE", help="the drawing")
    outline.add_argument("--units", required=True, choices=("mm", "cm", "m", "inch", "in", "ft"),
                         help="units of the drawing")
    outline.add_argument("--height", type=_finite_float, metavar="H",
                         help="height of the drawing plane above the apex (drawing units)")
    outline.add_argument("--apex", type=_finite_float, nargs=2, metavar=("X", "Y"),
                         help="apex's foot in the drawing plane (default 0 0)")
    outline.add_argument("--outlet", metavar="FILE",
                         help="second (outlet) section of the same hopper: apex computed")
    outline.add_argument("--z-rim", type=_finite_float, metavar="Z", help="height of FILE's section")
    outline.add_argument("--z-outlet", type=_finite_float, metavar="Z", help="height of the outlet")
    outline.add_argument("--layer", help="DXF layer holding the outline")
    outline.add_argument("--spline", action="store_true", help="point lists are a periodic spline")
    outline.add_argument("--corner-radius", type=_finite_float, metavar="R",
                         help="round every sharp corner with a tangent fillet of radius R "
                              "(drawing units; the scene's hopper.corner_radius)")
    outline.add_argument("--mesh-size", type=_finite_float, metavar="H",
                         help="mesh size on the plane x3 = 1 (default: 1/15 of the outline size)")
    outline.add_argument("--png", default="outline.png", metavar="FILE",
                         help="figure (default outline.png; \"\" for none)")
    _add_json(outline, "the summary")

    from .study.cli import add_converge_parser
    add_converge_parser(sub, _finite_float)

    from .massflow.command import add_chart_parser  # the chart command lives with its package
    add_chart_parser(sub, _add_overrides)
    return parser


# ---------------------------------------------------------------------------------
def _cmd_radial(args):
    from .materials import make_material
    from .radial import solve_radial

    if args.points < 2:
        raise InputError(f"--points = {args.points}: need at least 2")
    limits.check_theta_w(args.theta_w, key="--theta-w")
    limits.check_delta(args.model, args.delta, key="--delta")
    if args.mu_w < 0.0:
        raise InputError(f"--mu-w = {args.mu_w:g}: wall friction must not be negative")
    if args.model == "vm" and args.calibration != "paper":
        raise InputError("--calibration applies to Matsuoka-Nakai (--model mn) only")
    prepare_file(args.json)
    material = make_material(args.model, delta_deg=args.delta,
                             calibration=args.calibration if args.model == "mn" else None)
    t0 = time.perf_counter()
    solution = solve_radial(material, math.radians(args.theta_w), args.mu_w)
    seconds = time.perf_counter() - t0
    out = {"model": args.model, "delta_deg": args.delta, "theta_w_deg": args.theta_w,
           "mu_w": args.mu_w}
    if args.model == "mn":
        out["calibration"] = args.calibration
    out.update(solution.profile(args.points))
    out["solve_seconds"] = seconds
    write_json(out, args.json)
    return 0


def _cmd_run(args):
    from .output.folder import check_out_dir, clear_results
    from .run import run_scene
    from .workers import default_jobs

    overrides = list(args.overrides)
    if args.method:
        overrides.append(f"solver.method=\"{args.method}\"")
    if args.petsc:
        overrides.append("fe.petsc_options=" + json.dumps(args.petsc))
    # every rank checks (so that all fail alike, none going on alone to a collective
    # solve); rank 0 clears, before the scene is read: an invalid scene must not leave
    # an older result looking like its own
    out = check_out_dir(args.out)
    if args.json:
        prepare_file(args.json)
    if is_root():
        clear_results(out)
    scene = _load_scene(args.scene, overrides)
    progress.set_quiet(args.quiet or scene.quiet or progress.is_quiet())
    try:
        run_scene(scene, args.out, jobs=args.jobs or default_jobs())
    except KeyboardInterrupt:
        raise _Interrupted(f"interrupted: no results written to {args.out}") from None
    if args.json and is_root():
        with open(os.path.join(args.out, "summary.json")) as f:
            write_json(json.load(f), args.json)
    return 0


def _load_scene(path, overrides):
    """Read and validate a scene; print the warnings of keys that do not apply."""
    from .scene import load_scene

    scene = load_scene(path, overrides)
    for note in scene.warnings:
        progress.warn(note)
    return scene


def _cmd_compare(args):
    from .compare import compare_scene

    prepare_file(args.json)
    scene = _load_scene(args.scene, args.overrides)
    progress.set_quiet(args.quiet or scene.quiet or progress.is_quiet())
    result = compare_scene(scene, tuple(args.methods) if args.methods else None)
    if is_root():
        from .output.results import _jsonable
        write_json(_jsonable(result), args.json)
    return 0


def _cmd_outline(args):
    from .geometry.describe import describe_outline
    from .geometry.symmetry import detect_symmetry
    from .geometry.cad import read_outline

    prepare_file(args.json)
    if args.png:  # an empty --png: no figure
        prepare_file(args.png, "--png", "outline.png")

    outline = read_outline(args.file, args.units, height=args.height,
                           apex=tuple(args.apex) if args.apex else (0.0, 0.0), outlet=args.outlet,
                           z_rim=args.z_rim, z_outlet=args.z_outlet, layer=args.layer,
                           spline=args.spline, corner_radius=args.corner_radius)
    summary = describe_outline(outline, png_path=args.png or None, mesh_size=args.mesh_size)
    summary["symmetry"] = detect_symmetry(outline).as_dict()
    from .output.results import _jsonable
    write_json(_jsonable(summary), args.json)
    return 0


def _cmd_converge(args):
    from .study.cli import run_converge

    prepare_out_dir(args.out, [f"convergence.{k}" for k in ("json", "csv", "md", "png")])
    return run_converge(args)


def _cmd_chart(args):
    from .massflow.command import run_chart

    prepare_out_dir(args.out, ["chart.json", "chart.csv", "chart.png"])
    return run_chart(args)


COMMANDS = {"radial": _cmd_radial, "run": _cmd_run, "compare": _cmd_compare,
            "outline": _cmd_outline, "converge": _cmd_converge,
            "chart": _cmd_chart}


from .__main__ import EXIT_INTERRUPTED  # noqa: E402 - 130, one definition (128 + SIGINT)


class _Interrupted(HopperError):
    """Ctrl-C: reported in one line with exit status 130."""


def _join_option_values(argv, options=("--petsc",)):
    """``--petsc "-snes_monitor"`` as ``--petsc=-snes_monitor``.

    argparse takes a value starting with ``-`` for an option of its own; PETSc
    options always start with one.
    """
    out, argv = [], list(argv)
    i = 0
    while i < len(argv):
        if argv[i] in options and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


#: seconds another rank waits before it exits with an error status (see _print_error)
_OTHER_RANK_EXIT_DELAY = 2.0


def _print_error(message):
    """One line on stderr, from rank 0 only (every rank meets the same error).

    The other ranks wait a moment before they exit: Open MPI 5's launcher (prterun)
    terminates the whole job when the first process exits with a non-zero status, and a
    rank that met the error a little sooner than rank 0 took rank 0's line with it
    (seen under Debian 13: the error was printed by no rank).
    """
    if is_root():
        print(f"fem-hopper: error: {' '.join(str(message).split())}", file=sys.stderr, flush=True)
    else:
        import time

        time.sleep(_OTHER_RANK_EXIT_DELAY)


def main(argv=None):
    """Entry point of ``fem-hopper``; returns the exit status."""
    parser = build_parser()
    # The JIT compiler chain (ffcx -> cffi -> distutils) logs every compiler command at
    # INFO on the root logger; a command line shows only our own progress lines.
    root = logging.getLogger()
    if _warnings_only not in root.filters:  # main() may run many times in one process
        root.addFilter(_warnings_only)
    quiet = progress.is_quiet()  # commands set it from --quiet and the scene: restored
    try:
        args = parser.parse_args(_join_option_values(sys.argv[1:] if argv is None else argv))
        if args.command is None:
            parser.print_help()
            return EXIT_FAILURE
        return COMMANDS[args.command](args)
    except _Interrupted as exc:
        _print_error(exc)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        _print_error("interrupted")
        return EXIT_INTERRUPTED
    except HopperError as exc:
        _print_error(exc)
        return EXIT_FAILURE
    except OSError as exc:
        if not exc.filename:
            raise  # not about a file the user named: keep the traceback
        # a file that the checks before the command could not foresee (a full disk,
        # a folder that refuses writes whatever its permission bits say)
        _print_error(f"cannot write or read {exc.filename}: {exc.strerror}")
        return EXIT_FAILURE
    except MemoryError:
        # what no estimate caught (the FE mesh and a given spectral grid are checked
        # before the solve): one line, not a traceback from inside the LU factorisation
        _print_error("out of memory: the problem does not fit this process's memory; use a "
                     "coarser discretisation (fe.mesh_size, fe.max_dofs, spectral.n_theta, "
                     "spectral.n_phi, spectral.max_unknowns)")
        return EXIT_FAILURE
    except ModuleNotFoundError as exc:
        if not _is_dependency(exc.name):
            raise  # one of ours: a bug, keep its traceback
        _print_error(_missing_module(exc.name))
        return EXIT_FAILURE
    finally:
        progress.set_quiet(quiet)


def _warnings_only(record):
    return record.levelno >= logging.WARNING


# optional dependencies and what needs them (imported lazily, where used)
_DEPENDENCIES = {
    "dolfinx": "the fe method", "ufl": "the fe method", "basix": "the fe method",
    "ffcx": "the fe method", "petsc4py": "the fe method", "mpi4py": "the fe method",
    "gmsh": "meshing (the fe method, fem-hopper outline)", "ezdxf": "reading DXF drawings",
    "svgelements": "reading SVG drawings", "OCC": "reading STEP/IGES/BREP models",
    "matplotlib": "figures", "h5py": "field files", "pyvista": "reading field files",
}


def _is_dependency(name):
    return bool(name) and name.split(".")[0] in _DEPENDENCIES


def _missing_module(name):
    top = name.split(".")[0]
    return (f"{_DEPENDENCIES[top]} needs the Python module {top!r}, which is not installed "
            "(run 'make setup')")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
