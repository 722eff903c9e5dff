"""From a validated scene to a :class:`~fem_hopper.solution.Solution`.

This module owns the choice of method: the registry of solvers and what
``method = "auto"`` means.  Solvers live in their own modules and are imported only
when used, so a radial solve never loads dolfinx.
"""

import importlib

from .errors import InputError

__all__ = ["REGISTRY", "resolve_method", "solve"]

# method name -> module providing ``solve_scene(scene) -> Solution``
REGISTRY = {
    "radial": "fem_hopper.radial",
    "spectral": "fem_hopper.spectral",
    "fe": "fem_hopper.fem",
}


def resolve_method(scene, method=None):
    """The method that will solve ``scene``.

    ``auto`` sends a vertical right cone to the radial solver (milliseconds, exact to
    1e-10) and every other scene to the finite-element solver, which accepts any
    outline.
    """
    method = method or scene.method
    if method == "auto":
        return "radial" if scene.is_vertical_cone else "fe"
    if method not in REGISTRY:
        raise InputError(f"solver.method = {method!r}: expected one of auto, {', '.join(REGISTRY)}")
    return method


def _load(method):
    name = REGISTRY[method]
    try:
        module = importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name or (exc.name and name.startswith(exc.name)):
            raise InputError(
                f"solver.method = {method!r}: this method is not available in this build") from None
        raise InputError(
            f"solver.method = {method!r}: needs the Python module {exc.name!r}, "
            "which is not installed (run 'make setup')") from None
    if not hasattr(module, "solve_scene"):
        raise InputError(f"solver.method = {method!r}: this method is not available in this build")
    return module


def solve(scene, method=None):
    """Solve ``scene`` with ``method`` (default: the scene's ``solver.method``).

    A section solver's failure near the wall-friction limit is reported as that by the
    section solvers' own ``solve_scene`` (:func:`fem_hopper.friction_limit.explained_scene`,
    naming ``mu_w`` and the limit), so that studies calling them directly get it too; the
    radial solver's own messages already name its limit.
    """
    method = resolve_method(scene, method)
    solution = _load(method).solve_scene(scene)
    solution.info.setdefault("method", method)
    solution.scene = scene  # what Solution.wall and Solution.write need to know
    return solution
