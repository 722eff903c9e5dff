"""The ``fem-hopper`` command line (see ``docs/formats.md``).

Sub-commands:

* ``radial``: the right-cone (Jenike-type) solution as JSON;
* ``run``: a scene file to a results folder with ``summary.json``;
* ``compare``: the same scene by two methods, their differences and timings;
* ``outline``: what was understood from a CAD outline (figure and summary);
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
import tempfile
import time

from .errors import HopperError, InputError

__all__ = ["main", "build_parser"]

EXIT_FAILURE = 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2."""

    def error(self, message):
        raise InputError(f"{self.prog}: {message}")


def _finite_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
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

    lines = ["scene keys (table.key = default: meaning):"]
    for table, options in schema().items():
        for key, opt in options.items():
            lines.append(f"  {table}.{key} = {opt.default!r}: {opt.doc}")
    return "\n".join(lines)


def build_parser():
    parser = _Parser(
        prog="fem-hopper",
        description="Steady slow granular flow through converging hoppers: similarity solutions "
        "(stress ~ r, velocity ~ r^-2) for von Mises and Matsuoka-Nakai materials.",
    )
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
                        help="angle of internal friction in degrees (mu = tan delta)")
    radial.add_argument("--theta-w", type=_finite_float, required=True, metavar="DEG",
                        help="wall half-angle of the cone in degrees")
    radial.add_argument("--mu-w", type=_finite_float, required=True, metavar="MU",
                        help="coefficient of wall friction")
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
    outline.add_argument("--mesh-size", type=_finite_float, metavar="H",
                         help="mesh size on the plane x3 = 1 (default: 1/15 of the outline size)")
    outline.add_argument("--png", default="outline.png", metavar="FILE", help="figure (default outline.png)")
    _add_json(outline, "the summary")
    from .massflow.command import add_chart_parser  # the chart command lives with its package
    add_chart_parser(sub, _add_overrides)
    return parser


# ---------------------------------------------------------------------------------
def _write_json(data, path):
    """Write JSON atomically: a reader never sees a half-written file."""
    text = json.dumps(data, indent=1)
    if path == "-":
        sys.stdout.write(text + "\n")
        return
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=".json")
    with os.fdopen(fd, "w") as f:
        f.write(text + "\n")
    os.replace(tmp, path)


def _cmd_radial(args):
    from .materials import make_material
    from .radial import solve_radial

    if args.points < 2:
        raise InputError(f"--points = {args.points}: need at least 2")
    if not (0.0 < args.theta_w < 90.0):
        raise InputError(f"--theta-w = {args.theta_w:g}: wall half-angle must lie in (0, 90) degrees")
    if args.mu_w < 0.0:
        raise InputError(f"--mu-w = {args.mu_w:g}: wall friction must not be negative")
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
    _write_json(out, args.json)
    return 0


def _cmd_run(args):
    from . import progress
    from .run import run_scene
    from .scene import load_scene

    overrides = list(args.overrides)
    if args.method:
        overrides.append(f"solver.method=\"{args.method}\"")
    if args.petsc:
        overrides.append("fe.petsc_options=" + json.dumps(args.petsc))
    scene = load_scene(args.scene, overrides)
    progress.set_quiet(args.quiet or scene.quiet or progress.is_quiet())
    run_scene(scene, args.out)
    return 0


def _cmd_compare(args):
    from . import progress
    from .compare import compare_scene
    from .scene import load_scene

    scene = load_scene(args.scene, args.overrides)
    progress.set_quiet(args.quiet or scene.quiet or progress.is_quiet())
    result = compare_scene(scene, tuple(args.methods) if args.methods else None)
    if _is_root():
        from .output.results import _jsonable
        _write_json(_jsonable(result), args.json)
    return 0


def _cmd_outline(args):
    from .geometry.describe import describe_outline
    from .geometry.symmetry import detect_symmetry
    from .geometry.cad import read_outline

    outline = read_outline(args.file, args.units, height=args.height,
                           apex=tuple(args.apex) if args.apex else (0.0, 0.0), outlet=args.outlet,
                           z_rim=args.z_rim, z_outlet=args.z_outlet, layer=args.layer,
                           spline=args.spline)
    summary = describe_outline(outline, png_path=args.png, mesh_size=args.mesh_size)
    summary["symmetry"] = detect_symmetry(outline).as_dict()
    from .output.results import _jsonable
    _write_json(_jsonable(summary), args.json)
    return 0


def _is_root():
    mpi = sys.modules.get("mpi4py.MPI")
    return mpi is None or mpi.COMM_WORLD.rank == 0


def _cmd_chart(args):
    from .massflow.command import run_chart
    return run_chart(args)


COMMANDS = {"radial": _cmd_radial, "run": _cmd_run, "compare": _cmd_compare,
            "outline": _cmd_outline, "chart": _cmd_chart}


def main(argv=None):
    """Entry point of ``fem-hopper``; returns the exit status."""
    parser = build_parser()
    # The JIT compiler chain (ffcx -> cffi -> distutils) logs every compiler command at
    # INFO on the root logger; a command line shows only our own progress lines.
    logging.getLogger().addFilter(lambda record: record.levelno >= logging.WARNING)
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_FAILURE
        return COMMANDS[args.command](args)
    except HopperError as exc:
        message = " ".join(str(exc).split())
        print(f"fem-hopper: error: {message}", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
