"""What a ``run`` summary says about mass flow: ``min L / mean L`` always, the limit on request.

``summary.json`` gets ``min_L_over_mean_L`` for every method (radial: on 201 angles of
the profile; spectral: on its collocation nodes; FE: on the mesh nodes, from the
solver's own check), and with ``output.mass_flow = true``

    "mass_flow": {"mu_w_limit": ..., "margin": mu_w_limit - mu_w, "criterion": "...", ...}

located at the scene's half-angle and material: by :mod:`.limit` on the radial branch
for a vertical cone; otherwise by :mod:`.window` on the spectral branch of the scene's
section (the scene's ``spectral.n_theta``, ``n_phi`` or :data:`DEFAULT_GRID`), with an
``error`` estimate from the richer grid and the ``criterion`` that ended the branch.
"""

import math

from .. import progress
from ..errors import HopperError
from ..spectral.solver import richer_grid
from .branch import RadialBranch, SpectralBranch
from .criterion import CRITERION
from .limit import mu_w_limit
from .window import BRANCH_END, locate_mu_w, unresolved

__all__ = ["mass_flow_fields", "min_L_over_mean_L", "mass_flow_record"]

#: The spectral grid of a summary's limit when the scene gives none.  With the window
#: fit (:mod:`.window`) it locates the p = 20 square's limit (von Mises, theta_w = 30 deg)
#: within 4e-4 of the richer grid (17, 33) and of (18, 29), (22, 37)
#: (``bench/results/mass_flow.md``); the result carries that estimate as ``error``.
DEFAULT_GRID = (14, 21)


def min_L_over_mean_L(solution):
    """The rigidity ratio of a solution of any method (None if it cannot be evaluated)."""
    try:
        return solution.min_L_over_mean_L()
    except (NotImplementedError, KeyError):  # e.g. a synthetic Solution without one
        return None


def mass_flow_record(scene, material):
    """The ``mass_flow`` table for ``scene`` solved with ``material``."""
    mu_w = scene.mu_w
    record = {"mu_w_limit": None, "margin": None, "criterion": CRITERION}
    if scene.tilt_deg != 0.0:
        record["note"] = "not computed: the limit is located for vertical hoppers only"
        return record
    if not scene.is_star_shaped():
        record["note"] = "not computed: the section is not star-shaped (no spectral branch)"
        return record
    shape = scene.shape()
    theta = float(shape.nominal_half_angle)
    if shape.cone_half_angle is not None:
        branch = RadialBranch(material)
    else:
        opts = scene.data["spectral"]
        grid = (opts["n_theta"] or DEFAULT_GRID[0], opts["n_phi"] or DEFAULT_GRID[1])
        branch = SpectralBranch(lambda _theta: shape, material, *grid)
        record["grid"] = list(grid)
    progress.report(f"mass flow: locating the limit mu_w* ({branch.method}, {material.name})")
    try:
        if branch.method == "radial":
            limit = mu_w_limit(branch, theta)
        else:
            fine = richer_grid(*grid, False)
            limit = locate_mu_w(branch, theta, richer=SpectralBranch(lambda _theta: shape, material, *fine))
    except HopperError as exc:
        record["note"] = f"not located: {' '.join(str(exc).split())}"
        return record
    record.update({"method": branch.method, "extrapolated": limit.stalled, "solves": limit.solves})
    if branch.method != "radial":
        record.update({"criterion": limit.criterion, "error": limit.error, "richer_grid": list(fine)})
        if limit.criterion == BRANCH_END:
            record.update({"note": "not located: the branch ends before its margin vanishes",
                           "lower_bound": limit.value})
            return record
        doubt = unresolved(material, limit)
        if doubt:
            record.update({"note": f"not located: mu_w* = {limit.value:.4g}, {doubt}",
                           "unresolved_mu_w_limit": limit.value})
            progress.warn(f"mass flow: the limit is not located ({record['note']})")
            return record
    record.update({"mu_w_limit": limit.value, "margin": limit.value - mu_w,
                   "phi_w_limit_deg": math.degrees(math.atan(limit.value))})
    if limit.value < mu_w:
        progress.warn(f"material.mu_w = {mu_w:g} is beyond the mass-flow limit mu_w* = {limit.value:.4g}")
    return record


def mass_flow_fields(scene, solution):
    """Entries added to a summary record: ``min_L_over_mean_L`` and, when asked, ``mass_flow``."""
    out = {"min_L_over_mean_L": min_L_over_mean_L(solution)}
    if scene["output"].get("mass_flow"):
        out["mass_flow"] = mass_flow_record(scene, solution.material)
    return out
