"""From a validated scene to a :class:`~fem_hopper.solution.Solution`.

This module owns the choice of method: the registry of solvers and what
``method = "auto"`` means.  Solvers live in their own modules and are imported only
when used, so a radial solve never loads dolfinx.
"""

import importlib

from .errors import ConvergenceError, InputError

__all__ = ["REGISTRY", "resolve_method", "solve", "check_accuracy"]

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
    radial solver's own messages already name its limit.  A converged section
    solution is then checked against the mass-flow criterion
    (:func:`fem_hopper.friction_limit.check_mass_flow`): one that is not a mass-flow
    solution (beyond the section's limit) raises NotPhysicalError naming ``mu_w``; one
    whose estimate is far from its target (:func:`check_accuracy`) gets the same hint
    near the limit.
    """
    method = resolve_method(scene, method)
    solution = _load(method).solve_scene(scene)
    if method != "radial":  # the radial solver decides existence on a resolved profile
        from .friction_limit import check_mass_flow, explained_scene
        margin, _ = check_mass_flow(scene, solution, method)
        solution.info.setdefault("checks", {})["flow_margin"] = margin
        # near the limit an unresolved state is the likely cause: say so, as for a failed solve
        with explained_scene(scene):
            check_accuracy(scene, solution, method)
    solution.info.setdefault("method", method)
    solution.scene = scene  # what Solution.wall and Solution.write need to know
    return solution


def _adaptive(scene, method):
    """Whether the scene asks ``method`` for an accuracy (not for one given mesh or grid)."""
    if method == "fe":
        return scene["fe"]["target_error"] > 0
    grid = scene["spectral"]
    return grid["n_theta"] is None or (grid["n_phi"] is None and not scene.is_vertical_cone)


def check_accuracy(scene, solution, method):
    """ConvergenceError for an adaptive run that stopped far short of its target.

    An estimate between the target and ``solver.max_error`` is a result with
    ``resolved: false`` and a warning line (the solver printed it); above
    ``solver.max_error`` (default 1e-2: the answer may be wrong in its first digits)
    it is no result.  One mesh or grid given by the user (``fe.target_error = 0``,
    ``spectral.n_theta`` and ``n_phi``) is reported whatever its estimate: that is the
    resolution asked for.
    """
    accuracy = solution.info.get("accuracy")
    if not accuracy or accuracy.get("resolved", True) or not _adaptive(scene, method):
        return
    limit = scene["solver"]["max_error"]
    if max(accuracy["P"], accuracy["v"]) <= limit:
        return
    budget = "fe.max_dofs" if method == "fe" else "spectral.max_unknowns"
    raise ConvergenceError(
        f"{method}: estimated relative errors P {accuracy['P']:.2g}, v {accuracy['v']:.2g} exceed "
        f"solver.max_error = {limit:g} (stopped: {accuracy.get('stopped', 'target not met')}): "
        f"not a result; raise {budget}, or set solver.max_error to accept it")
