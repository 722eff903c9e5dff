"""Warm dolfinx's compiled-form cache with the forms a scene's run needs (``make setup``).

FFCx turns every UFL form into C on its first use and keeps the compiled library in
dolfinx's JIT cache (``$XDG_CACHE_HOME/fenics``, default ``~/.cache/fenics``); a later
form with the same signature is loaded in milliseconds instead of compiled in seconds.
A form's signature depends on the law, the element and quadrature degrees, the
geometry's degree and the boundary terms present (wall, symmetry cuts), never on the
scene's numbers: those enter as constants (:func:`fem_hopper.fem.problem.build_problem`,
the error indicator of :mod:`fem_hopper.fem.estimate`).  So one coarse, single-mesh run
of a scene compiles exactly what its full, adaptive run loads: the P(k) and P(k+1)
(error estimate) problems with their exact and Gauss-Newton Hessians, the physical
checks, the estimate's integrals and indicator, and the output's flux and checkpoint
spaces, for both laws when the scene compares them.

``make setup`` runs ``python -m fem_hopper.warmup demos/square_mn.toml`` so that the
first ``make demo`` compiles nothing (measured: ``bench/bench_cold_start.py``).

A convergence study (``fem-hopper converge``) solves other forms: every degree of a
level on one mesh whose geometry has the highest degree (P1 and P2 fields on a cubic
geometry, :mod:`fem_hopper.study.runs`), which no run of the scene compiles (21 s of
a cold study on the square demo).  :func:`warm_up_study` runs the scene's study on two
coarse levels, FE only (the spectral solver compiles nothing), which compiles the
same signatures as the full ladders; ``main`` does both unless ``--run-only``.
"""

import argparse
import sys
import tempfile
import time

__all__ = ["WARM_UP_OVERRIDES", "STUDY_ARGS", "warm_up", "warm_up_study", "main"]

#: The scene as the demo solves it, on one coarse mesh (no adaptive cycles: they reuse
#: the same forms), without figures (matplotlib compiles nothing).
WARM_UP_OVERRIDES = ("fe.mesh_size=0.3", "fe.target_error=0", "output.figures=false")


def warm_up(scene_path, overrides=()):
    """Run ``scene_path`` once on a coarse mesh into a temporary folder, quietly.

    The warning that the coarse mesh misses the accuracy target is expected and not
    printed; errors are (one ``fem-hopper: error:`` line).

    Returns:
        ``(status, seconds)``: the exit status of the run and its wall time.
    """
    from . import cli, progress

    t0 = time.perf_counter()
    sets = [a for o in (*WARM_UP_OVERRIDES, *overrides) for a in ("--set", o)]
    with tempfile.TemporaryDirectory(prefix="fem_hopper-warm-up-") as out:
        with progress.collected_warnings():
            status = cli.main(["run", str(scene_path), "--out", out, "--quiet", *sets])
    return status, time.perf_counter() - t0


#: The study of :func:`warm_up_study`: the FE ladders of every degree on two coarse
#: levels (the form signatures do not depend on the mesh size).
STUDY_ARGS = ("--methods", "fe", "--levels", "2", "--coarsest", "0.3")


def warm_up_study(scene_path, overrides=()):
    """Run ``fem-hopper converge`` of ``scene_path`` on two coarse FE levels, quietly.

    Returns:
        ``(status, seconds)`` as :func:`warm_up`.
    """
    from . import cli, progress

    t0 = time.perf_counter()
    sets = [a for o in overrides for a in ("--set", o)]
    with tempfile.TemporaryDirectory(prefix="fem_hopper-warm-up-") as out:
        with progress.collected_warnings():
            status = cli.main(["converge", str(scene_path), "--out", out, "--quiet",
                               *STUDY_ARGS, *sets])
    return status, time.perf_counter() - t0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m fem_hopper.warmup",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("scenes", nargs="+", help="scene files whose forms to compile")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="extra scene override (repeatable)")
    parser.add_argument("--run-only", action="store_true",
                        help="only the forms of `fem-hopper run`, not those of `converge`")
    args = parser.parse_args(argv)
    steps = [("run", warm_up)] + ([] if args.run_only else [("converge", warm_up_study)])
    for scene in args.scenes:
        for command, step in steps:
            status, seconds = step(scene, args.overrides)
            if status:
                return status
            print(f"fem_hopper.warmup: compiled the forms of `{command}` {scene} in {seconds:.0f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
