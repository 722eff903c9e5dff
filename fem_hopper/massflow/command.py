"""``fem-hopper chart``: mass-flow design charts from the command line or a ``[chart]`` table.

Registered by :func:`add_chart_parser` from :mod:`fem_hopper.cli`; every option has a
scene key of the same meaning in ``[chart]`` (:mod:`.options`), and a command-line
option overrides the scene.
"""


from ..errors import InputError
from ..limits import check_delta
from .options import OPTIONS

__all__ = ["add_chart_parser", "run_chart"]

_LISTS = {"shapes": str, "models": str, "deltas_deg": float, "theta_w_deg": float}


def add_chart_parser(sub, add_overrides):
    """Add the ``chart`` sub-command to the ``sub`` parsers of the main command line."""
    chart = sub.add_parser(
        "chart",
        help="mass-flow design chart: limiting half-angle against wall friction",
        description="Locate the mass-flow limit mu_w* (where the material next to the wall stops: "
        "min -A_rr/|A| reaches 0) at each half-angle, for each section family, law and delta, and "
        "write DIR/chart.json, chart.csv and chart.png (Jenike's axes: theta_w against "
        "phi_w = atan mu_w). Cones by the radial solver, other sections (star-shaped: "
        "theta < C(phi)) by the spectral solver. "
        "Every option has a key of the same name in the scene's [chart] table.",
    )
    chart.add_argument("scene", nargs="?", metavar="SCENE.toml", help="optional scene with a [chart] table")
    chart.add_argument("--out", required=True, metavar="DIR", help="results folder")
    chart.add_argument("--shapes", nargs="+", metavar="SHAPE",
                       help="cone, square:P (p-norm), rect:A[:P] (aspect ratio A), outline:PATH[:UNITS] (a CAD "
                       "outline, star-shaped about the drawing origin, scaled so that its nearest wall "
                       "point is at each theta_w); default: "
                       + " ".join(OPTIONS["shapes"].default))
    chart.add_argument("--models", nargs="+", choices=("vm", "mn"), help="laws (default: vm mn)")
    chart.add_argument("--deltas", nargs="+", type=float, metavar="DEG", dest="deltas_deg",
                       help="angles of internal friction (default 30)")
    chart.add_argument("--theta-w", nargs="+", type=float, metavar="DEG", dest="theta_w_deg",
                       help="half-angles of the curve points (default 10 20 30 40)")
    chart.add_argument("--tol", type=float, help="locate mu_w* to this width (default 1e-4)")
    chart.add_argument("--n-theta", type=int, help="spectral polar nodes of 2-D sections (default 14)")
    chart.add_argument("--n-phi", type=int, help="spectral azimuth nodes, odd (default 21)")
    chart.add_argument("--max-memory-gb", type=float, metavar="GB",
                       help="refuse grids whose estimated memory exceeds this (default "
                       f"{OPTIONS['max_memory_gb'].default:g})")
    chart.add_argument("--jobs", type=int, metavar="N",
                       help="worker processes computing whole curves side by side (default 0: every "
                       "core this process may use; the chart is the one of 1, to rounding)")
    chart.add_argument("--no-figure", action="store_true", help="skip chart.png")
    add_overrides(chart)


def _settings(args):
    """The ``[chart]`` settings: scene (if any), then command-line options, validated."""
    from ..scene import load_scene, scene_from_dict

    scene = (load_scene(args.scene, args.overrides) if args.scene
             else scene_from_dict({}, args.overrides))
    settings = dict(scene.data["chart"])
    for key in OPTIONS:
        value = getattr(args, key, None)
        if value is None:
            continue
        opt = OPTIONS[key]
        if (opt.check is not None and not opt.check(value)) or (
                opt.choices is not None and value not in opt.choices):
            flag = "--" + key.replace("_deg", "").replace("_", "-")
            raise InputError(f"{flag} {value}: {opt.requirement}")
        settings[key] = value
    if args.scene and getattr(args, "shapes", None) is None:
        # A scene's outline files are relative to the scene's folder (as hopper.file is).
        settings["shapes"] = [_scene_relative(text, scene.base_dir) for text in settings["shapes"]]
    return scene, settings


def _scene_relative(text, base_dir):
    """``outline:PATH[:UNITS]`` with a relative ``PATH`` joined to ``base_dir``; others as they are."""
    import os

    head = "outline:"
    text = str(text).strip()
    if not text.lower().startswith(head) or os.path.isabs(text[len(head):]):
        return text
    return head + os.path.join(base_dir, text[len(head):])


def run_chart(args):
    """Compute and write the chart; returns the exit status (0)."""
    from .. import progress
    from .chart import compute_chart, write_chart
    from ..workers import default_jobs
    from .sections import parse_section

    scene, s = _settings(args)
    progress.set_quiet(args.quiet or scene.quiet or progress.is_quiet())
    for text in s["shapes"]:
        parse_section(text)  # every shape checked before any solve
    for delta in s["deltas_deg"]:
        for model in s["models"]:  # every law's range, before any solve
            check_delta(model, delta, key="--deltas")
    chart = compute_chart(s["shapes"], s["models"], s["deltas_deg"], s["theta_w_deg"], tol=s["tol"],
                          n_theta=s["n_theta"], n_phi=s["n_phi"],
                          calibration=scene.data["material"]["calibration"],
                          max_memory_gb=s["max_memory_gb"], jobs=s["jobs"] or default_jobs())
    chart["settings"] = s
    for path in write_chart(chart, args.out, figure=not args.no_figure):
        progress.report(f"wrote {path}")
    found = sum(p["mu_w_limit"] is not None for c in chart["curves"] for p in c["points"])
    if found == 0:
        raise InputError("chart: no mass-flow limit found at any point (see chart.json)")
    return 0


