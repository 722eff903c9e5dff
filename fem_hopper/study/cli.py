"""The ``fem-hopper converge`` sub-command: its options and what it runs."""

from .measure import QUANTITIES
from .plan import CURVATURE_H, FE_COARSEST, FE_RATIO, SPECTRAL_START

__all__ = ["add_converge_parser", "run_converge"]


def add_converge_parser(sub, finite_float):
    """Register ``converge`` on the command line's sub-parsers."""
    p = sub.add_parser(
        "converge",
        help="convergence study: FE and spectral ladders against a reference",
        description="Solve the scene on ladders of resolutions (FE: one mesh per level shared by "
        "every degree, mesh size divided by --ratio per level, the P(k+1) solve serving as the "
        "P(k) error estimate; spectral: each grid the previous one's estimate grid, the first "
        "from the generic guess) and "
        "measure each level against the most accurate solution the scene admits (radial for a "
        "vertical cone, spectral beyond the finest level for analytic sections, else the FE "
        "solution one level finer than the ladder; any section, star-shaped or not), printed "
        "with its own estimated error and flagged where it is not clearly more accurate than "
        "the finest level. Writes DIR/convergence.json, "
        ".csv, .md and .png with fitted rates.",
    )
    p.add_argument("scene", metavar="SCENE.toml", help="scene file")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the convergence files")
    p.add_argument("--methods", nargs="+", choices=("fe", "spectral"),
                   help="ladder methods (default: every method the scene admits)")
    p.add_argument("--degrees", nargs="+", type=int, default=[1, 2, 3], metavar="K",
                   help="FE degrees 1 to 4, one ladder each (default 1 2 3)")
    p.add_argument("--levels", type=int, default=4, metavar="N", help="levels per ladder (default 4)")
    p.add_argument("--budget", type=finite_float, metavar="SECONDS",
                   help="stop a ladder when its next level would take the study past SECONDS")
    p.add_argument("--quantities", nargs="+", choices=QUANTITIES, default=list(QUANTITIES),
                   help="measured quantities (default: all)")
    p.add_argument("--coarsest", type=finite_float, default=FE_COARSEST, metavar="H",
                   help=f"FE mesh size of the coarsest level (default {FE_COARSEST:.4g})")
    p.add_argument("--ratio", type=finite_float, default=FE_RATIO, metavar="R",
                   help=f"FE mesh size ratio between levels (default sqrt 2 = {FE_RATIO:.4g})")
    p.add_argument("--curvature-h", type=finite_float, default=CURVATURE_H, metavar="H0",
                   help="fe.curvature_points holds at mesh size H0 and scales as H0/h on the "
                        f"ladder, so the walls' curvature sizing follows h (default {CURVATURE_H:g})")
    p.add_argument("--isoparametric", action="store_true",
                   help="FE: one mesh per level and degree with geometry of that degree (as run "
                        "meshes), each degree with its own P(k+1) estimate, instead of one mesh "
                        "per level with the highest degree's geometry whose P(k+1) level is the "
                        "P(k) estimate")
    p.add_argument("--spectral-start", type=int, nargs=2, metavar=("N", "M"),
                   help="spectral grid of the coarsest level (default {} {}; 8 1 on cones)".format(
                       *SPECTRAL_START))
    p.add_argument("--spectral-step", type=int, nargs=2, metavar=("DN", "DM"),
                   help="spectral grid step per level (default: each level the error estimate's "
                        "richer grid of the one before, 3 more nodes in theta, 12 or more in phi; "
                        "DM even)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    return p


def run_converge(args):
    """Run the study of ``args`` and write its files; prints the table's reference line."""
    from .. import progress
    from ..errors import InputError
    from ..scene import load_scene
    from .bar import StudyProgress
    from .converge import converge_scene
    from .files import doubtful_text, write_study

    if args.budget is not None and args.budget <= 0:
        raise InputError(f"--budget = {args.budget:g}: must be positive")
    if not 0 < args.coarsest <= 1:
        raise InputError(f"--coarsest = {args.coarsest:g}: must lie in (0, 1]")
    if not 0 < args.curvature_h <= 1:
        raise InputError(f"--curvature-h = {args.curvature_h:g}: must lie in (0, 1]")
    if args.ratio <= 1:
        raise InputError(f"--ratio = {args.ratio:g}: must be greater than 1")
    if args.spectral_start and (min(args.spectral_start) < 1 or args.spectral_start[1] % 2 == 0):
        raise InputError("--spectral-start: need N >= 1 and an odd M")
    if args.spectral_step and (min(args.spectral_step) < 0 or args.spectral_step[1] % 2 == 1
                               or max(args.spectral_step) == 0):
        raise InputError("--spectral-step: need steps >= 0, not both 0, and an even DM")
    scene = load_scene(args.scene, args.overrides)
    quiet = args.quiet or scene.quiet or progress.is_quiet()
    bar = StudyProgress(quiet)
    try:
        study = converge_scene(scene, methods=args.methods, degrees=tuple(args.degrees),
                               levels=args.levels, budget=args.budget, quantities=args.quantities,
                               quiet=quiet, fe_coarsest=args.coarsest, fe_ratio=args.ratio,
                               fe_curvature_h=args.curvature_h,
                               fe_isoparametric=args.isoparametric,
                               spectral_start=args.spectral_start,
                               spectral_step=args.spectral_step, bar=bar)
        paths = write_study(study, args.out)
        ref = study["reference"]
        est = ", ".join(f"{k} {v:.1e}" for k, v in ref["estimate"].items() if v is not None)
        bar.note(f"reference {ref['description']}, estimated error {est}")
        bar.note(f"wrote {', '.join(paths.values())}")
    finally:
        bar.close()
    for q, d in ref["doubtful"].items():
        progress.warn(f"converge: {ref['description']}: {doubtful_text(ref, q, d)}")
    for s in study["skipped"]:
        progress.warn(f"converge: {s['level']} not solved: {s['reason']}")
    return 0
