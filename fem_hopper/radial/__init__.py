"""Radial similarity solutions in a vertical right cone (paper Section 3, eqs. 12-19).

The package splits the work in six (and the result class):

* :mod:`.relations`: the algebraic relations from :mod:`fem_hopper.materials` (flow
  rule ``A_tt = A_pp`` and yield condition on the reduced tensor), the passive ratio,
  the wall-friction bound, the physical test and the accepted input ranges;
* :mod:`.closure`: the pointwise solution of the relations on the passive branch
  (Newton node by node, and its tracking along a path);
* :mod:`.system`: the parity Chebyshev grid, the collocated equations and their
  Newton solve;
* :mod:`.collocation`: the initial guess, the physical check, :func:`solve_radial`
  and its accuracy estimate (:func:`estimate_accuracy`, ``info["accuracy"]``);
* :mod:`.result`: :class:`RadialSolution`, the Chebyshev series of a solution;
* :mod:`.existence`: continuation with an adaptive grid, :func:`mass_flow_limit` and
  the no-solution messages;
* :mod:`.shooting`: the independent cross-check (:func:`shoot_radial`,
  :func:`shooting_mass_flow_limit`), which shares only :mod:`.relations` and :mod:`.closure` with the rest.

The equations and conventions are those of ``docs/equations.md`` ("Radial solutions
in a cone").  Importing the package loads numpy and scipy only (no dolfinx).
"""

from ..errors import InputError
from .collocation import DEFAULT_N, RadialSolution, estimate_accuracy, solve_radial
from .existence import mass_flow_limit
from .relations import passive_ratio, reduced_relations, reduced_tensor, wall_friction_bound
from .shooting import shoot_radial, shooting_mass_flow_limit

__all__ = [
    "reduced_tensor",
    "reduced_relations",
    "passive_ratio",
    "RadialSolution",
    "solve_radial",
    "shoot_radial",
    "mass_flow_limit",
    "wall_friction_bound",
    "solve_scene",
    "DEFAULT_N",
    "estimate_accuracy",
    "shooting_mass_flow_limit",
]


def solve_scene(scene):
    """Radial solution for a scene: a vertical cone only.

    Raises:
        InputError: the scene's hopper is not a cone, or is tilted.
    """
    theta_w = scene.section().cone_half_angle
    if theta_w is None:
        raise InputError(f"hopper.shape = {scene['hopper']['shape']!r}: the radial method needs a cone")
    if scene.tilt_deg != 0.0:
        raise InputError(f"hopper.tilt_deg = {scene.tilt_deg:g}: the radial method needs a vertical cone")
    return solve_radial(scene.material(), theta_w, scene.mu_w)
