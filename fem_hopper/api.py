"""The Python API: a scene in, a :class:`~fem_hopper.solution.Solution` out.

:func:`solve` accepts what a user has at hand (a TOML path, a dict shaped like the TOML
file, or a :class:`~fem_hopper.scene.Scene`), honours ``solver.quiet`` and returns the
solution of the scene's own law; :func:`run_scene` is ``fem-hopper run`` from Python
(both laws when ``output.compare_models``, the results folder written).  These are the
names ``fem_hopper`` exports; the command line is built on the same functions.
"""

import contextlib
import os

from . import progress
from ._dependencies import check_dependencies
from .errors import InputError
from .scene import Scene, scene_from_dict
from .scene import load_scene as _load_scene_file

__all__ = ["solve", "load_scene", "run_scene"]


def load_scene(scene, overrides=()):
    """A validated :class:`~fem_hopper.scene.Scene` from a path, a dict or a Scene.

    Args:
        scene: path of a TOML scene file (``str`` or ``os.PathLike``), a dict of tables
            as in the file (``{"hopper": {...}, "material": {...}}``; relative file names
            are resolved against the current directory), or a Scene.
        overrides: ``"table.key=value"`` strings, as ``fem-hopper run --set``.

    Raises:
        InputError: an unknown key, a value out of range, a missing or invalid file.
    """
    if isinstance(scene, Scene):
        if not overrides:
            return scene
        # re-validate the resolved tables: unset keys and the derived material.mu
        # (delta_deg holds it) are left out, as in a file
        raw = {table: {k: v for k, v in entries.items() if v is not None}
               for table, entries in scene.data.items()}
        raw["material"].pop("mu", None)
        return scene_from_dict(raw, overrides, base_dir=scene.base_dir)
    if isinstance(scene, dict):
        return scene_from_dict(scene, overrides, base_dir=os.getcwd())
    if isinstance(scene, (str, os.PathLike)):
        return _load_scene_file(os.fspath(scene), overrides)
    raise InputError(f"scene: expected a file name, a dict or a Scene, got {type(scene).__name__}")


@contextlib.contextmanager
def _progress(scene, quiet):
    """Progress lines as the scene (or the caller) asks, restored afterwards."""
    before = progress.is_quiet()
    progress.set_quiet(before or scene.quiet if quiet is None else quiet)
    try:
        yield
    finally:
        progress.set_quiet(before)


def solve(scene, method=None, overrides=(), quiet=None):
    """Solve a scene for its own law (``material.model``).

    Args:
        scene: a path, a dict or a Scene (see :func:`load_scene`).
        method: ``"auto"``, ``"radial"``, ``"spectral"`` or ``"fe"``; default the
            scene's ``solver.method``.
        overrides: ``"table.key=value"`` strings applied to the scene.
        quiet: ``True`` silences the progress lines on stderr, ``False`` shows them;
            default the scene's ``solver.quiet`` (or ``FEM_HOPPER_QUIET``).

    Returns:
        the :class:`~fem_hopper.solution.Solution`; ``solution.scene`` is the resolved
        scene, so ``solution.wall()`` and ``solution.write(dir)`` need no more input.

    Raises:
        HopperError: bad input (:class:`~fem_hopper.errors.InputError`), no solution,
            no convergence or a non-physical result, each with a one-line message.
    """
    from .solve import solve as _solve

    check_dependencies()
    scene = load_scene(scene, overrides)
    with _progress(scene, quiet):
        return _solve(scene, method)


def run_scene(scene, out_dir, overrides=(), quiet=None, jobs=1):
    """Solve ``scene`` as ``fem-hopper run`` does and write the results folder ``out_dir``.

    ``jobs = 2`` solves the two laws of ``output.compare_models`` side by side, von
    Mises in a spawned worker (:mod:`fem_hopper.run`; the calling script needs an
    ``if __name__ == "__main__":`` guard); its Solution then stays in the worker.

    Returns:
        ``(solutions, files)``: dict model -> Solution (both laws with
        ``output.compare_models``, unless one was solved in a worker) and the names of
        the files written.
    """
    from .run import run_scene as _run_scene

    check_dependencies()
    scene = load_scene(scene, overrides)
    with _progress(scene, quiet):
        return _run_scene(scene, out_dir, jobs=jobs)
