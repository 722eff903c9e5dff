"""What a ``run`` summary says about mass flow: ``min L / mean L`` always, the limit on request.

``summary.json`` gets ``min_L_over_mean_L`` for every method (radial: on 201 angles of
the profile; spectral: on its collocation nodes; FE: on the mesh nodes, from the
solver's own check), and with ``output.mass_flow = true``

    "mass_flow": {"mu_w_limit": ..., "margin": mu_w_limit - mu_w, "criterion": "...", ...}

located at the scene's half-angle and material: by :mod:`.limit` on the radial branch
for a vertical cone; by :mod:`.window` on the spectral branch of the scene's section
(the scene's ``spectral.n_theta``, ``n_phi`` or :data:`DEFAULT_GRID`) for any other
star-shaped section, with an ``error`` estimate from the richer grid and the
``criterion`` that ended the branch; and for a section that is not star-shaped (no
spectral branch) by the same window on the FE branch (:mod:`.fe_branch`: P2 on the
scene's ``fe.mesh_size`` mesh, P3 on it the richer branch), continued toward the
located value (:func:`.window.approach`).  Its last state deforming everywhere is a
``lower_bound`` (mass flow is found up to it), and where the continued branch turns
back (:func:`.window.fold_ahead`) the fold is ``fold_mu_w``: this mesh's branch has no
solution beyond it.

Why the continuation (the L-shape, corners rounded 10 mm, MN, delta = 30 deg;
``bench/bench_lshape_mass_flow.py``, ``bench/results/lshape_mass_flow.md``): its
margin falls fast at first and bends, so the window's fit extrapolates to 0.19 to 0.2
with an estimated error of a quarter to a third of that (not a located limit), while
the branch, continued, turns back with its margin still about 0.05 (a fold: the
vertices of ``mu_w(m)`` through its last states converge, as they do where the margin
goes like ``sqrt(mu_f - mu_w)``).  The fold is not reported as ``mu_w_limit``: one
mesh gives no estimate of its discretisation error.  The bench finds it, for P2, at
0.1390, 0.1423, 0.1291 on h = 0.2, 0.1, 0.05 (480, 628, 1374 cells; 4.4 to 11 min each,
on one core) and, for P3 on h = 0.1, at 0.1291 (20 min): the two finest
discretisations agree to 4e-5, the coarser P2 meshes are off by up to 0.013, and a
single run cannot tell which kind it is.  What holds on every discretisation is the
lower bound: mass flow found up to 0.129 at least.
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


def mass_flow_record(scene, material, fe_degree=None, fe_solves=None):
    """The ``mass_flow`` table for ``scene`` solved with ``material``.

    ``fe_degree``, ``fe_solves``: the FE branch's degree and continuation budget for a
    section that is not star-shaped (default :data:`FE_DEGREE`,
    :data:`FE_APPROACH_SOLVES`; studies and tests vary them)."""
    mu_w = scene.mu_w
    record = {"mu_w_limit": None, "margin": None, "criterion": CRITERION}
    if scene.tilt_deg != 0.0:
        record["note"] = "not computed: the limit is located for vertical hoppers only"
        return record
    if not scene.is_star_shaped():
        return _fe_record(scene, material, record, fe_degree or FE_DEGREE, fe_solves or FE_APPROACH_SOLVES)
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
    return _located(record, mu_w, limit.value)


#: Lagrange degree of the FE branch of a section that is not star-shaped (its richer
#: branch is the next degree on the same mesh).
FE_DEGREE = 2
#: Solves of the FE continuation beyond the window (failed ones count: near the branch
#: end each costs a full Gauss-Newton descent); it stops sooner at a located fold.
FE_APPROACH_SOLVES = 24


def _fe_record(scene, material, record, degree, solves):
    """The ``mass_flow`` table of a section without a spectral branch: the FE window,
    then the FE branch continued toward its value (the last state deforming everywhere
    is the ``lower_bound``)."""
    from .fe_branch import FEBranch
    from .window import FOLD, approach, deforms, fold_ahead

    branch = FEBranch(scene, material, degree)
    record.update({"method": "fe", "degree": degree, "mesh_size": scene.data["fe"]["mesh_size"],
                   "cells": branch.mesh_data.mesh.topology.index_map(2).size_global})
    progress.report(f"mass flow: locating the limit mu_w* (fe P{degree} branch, {material.name})")
    try:
        limit = locate_mu_w(branch, math.nan, richer=branch.richer())
    except HopperError as exc:
        record["note"] = f"not located: {' '.join(str(exc).split())}"
        return record
    trail = []
    if limit.criterion != BRANCH_END:
        # the walk's accepted states (the last two window states, then its own) are
        # what fold_ahead reads: only the states nearest the end decide it
        approach(branch, limit, 1.0, max_solves=solves, trail=trail,
                 until=lambda walked: fold_ahead(walked) is not None)
    record.update({"criterion": limit.criterion, "error": limit.error, "solves": branch.solves,
                   "extrapolated": limit.stalled, "window_value": limit.value})
    deforming = [s for s in [*limit.states, *trail] if deforms(s)]
    if deforming:
        last = max(deforming, key=lambda s: s.mu_w)
        record.update({"lower_bound": last.mu_w, "margin_at_lower_bound": last.margin,
                       "min_L_over_mean_L_at_lower_bound": last.ratio})
    found = (f"; mass flow found up to mu_w = {record['lower_bound']:.5g}" if deforming else "")
    fold = fold_ahead(deforming)
    if fold is not None:
        # The branch's own end on this mesh, not a located limit: no discretisation
        # estimate of where the fold sits (bench/results/lshape_mass_flow.md per mesh).
        record.update({"criterion": FOLD, "fold_mu_w": fold[0], "fold_fit_error": fold[1],
                       "note": f"not located: the FE branch turns back at mu_w = {fold[0]:.5g} "
                               f"(a fold, +- {fold[1]:.1g}) on this mesh{found}"})
    elif limit.criterion == BRANCH_END:
        record["note"] = "not located: the branch ends before its margin vanishes" + found
    elif (doubt := unresolved(material, limit)):
        record.update({"note": f"not located: mu_w* = {limit.value:.4g}, {doubt}{found}",
                       "unresolved_mu_w_limit": limit.value})
    else:
        return _located(record, scene.mu_w, limit.value)
    progress.warn(f"mass flow: the limit is not located ({record['note']})")
    return record


def _located(record, mu_w, value):
    record.update({"mu_w_limit": value, "margin": value - mu_w,
                   "phi_w_limit_deg": math.degrees(math.atan(value))})
    if value < mu_w:
        progress.warn(f"material.mu_w = {mu_w:g} is beyond the mass-flow limit mu_w* = {value:.4g}")
    return record


def mass_flow_fields(scene, solution):
    """Entries added to a summary record: ``min_L_over_mean_L`` and, when asked, ``mass_flow``."""
    out = {"min_L_over_mean_L": min_L_over_mean_L(solution)}
    if scene["output"].get("mass_flow"):
        out["mass_flow"] = mass_flow_record(scene, solution.material)
    return out
