"""Design-chart curves ``theta_w*(mu_w)`` and their files (``chart.csv``, ``chart.json``).

One curve per (section family, law, delta).  Its points are the limits ``mu_w*`` at
the requested half-angles, computed in increasing ``theta_w`` with continuation along
the curve: each point starts from the previous point's last solution at 0.98 of the
extrapolated limit (then from its accepted solutions below 0.97 of its limit, if that
fails), re-solved at the new half-angle, so a point costs a few solves
instead of a walk from ``mu_w = 0``.  Read as a chart, a point ``(mu_w*, theta_w)``
says: a hopper of this section, half-angle and material discharges in mass flow when
its wall friction is below ``mu_w*``; equivalently, at wall friction ``mu_w*`` the
limiting half-angle is ``theta_w``.
"""

import csv
import json
import math
import os
import time

from .. import progress
from ..output.results import _jsonable
from ..errors import HopperError
from ..materials import make_material
from .branch import FAILURES, RadialBranch, SpectralBranch
from .criterion import CRITERION
from .limit import mu_w_limit
from .sections import parse_section

__all__ = ["curve", "compute_chart", "write_chart", "CSV_COLUMNS"]

#: A continuation start must keep at least this flow margin (see :func:`curve`).
MIN_START_MARGIN = 1e-4

CSV_COLUMNS = ("shape", "model", "delta_deg", "theta_w_deg", "mu_w_limit", "phi_w_deg", "method",
               "extrapolated", "solves")


def _branch(section, material, n_theta, n_phi):
    if section.kind == "cone":
        return RadialBranch(material)
    return SpectralBranch(section, material, n_theta, n_phi)


def curve(section, material, thetas_deg, tol=1e-4, n_theta=14, n_phi=21):
    """The points of one curve (list of dicts, ``theta_w_deg`` ascending).

    A half-angle without any mass-flow solution (not even a frictionless wall) gives a
    point with ``mu_w_limit = None``.
    """
    branch = _branch(section, material, n_theta, n_phi)
    points, previous = [], None
    for theta_deg in sorted(float(t) for t in thetas_deg):
        theta = math.radians(theta_deg)
        start, step = None, None
        if previous is not None:
            # Extrapolate the curve to guess this point's limit; start a little below
            # it from the previous point's last solution.
            guess = previous.value
            if len(points) > 1 and points[-2]["mu_w_limit"] is not None:
                slope = (previous.value - points[-2]["mu_w_limit"]) / (
                    points[-1]["theta_w_deg"] - points[-2]["theta_w_deg"])
                guess = previous.value + slope * (theta_deg - points[-1]["theta_w_deg"])
            near = min(guess, previous.value)
            seeds = [(near - 0.02 * abs(near), previous.states[-1])]
            seeds += [(c.mu_w, c) for c in previous.states[::-1] if c.mu_w <= 0.97 * previous.value][:2]
            for mu, c in seeds:
                try:
                    s = branch.solve(theta, mu, c.u)
                except (ValueError, *FAILURES):
                    continue
                # Not the discrete branch whose wall sits at A_rr = 0 (margin ~1e-9, L ~ 0
                # at the wall: a stopped zone), which a solve from a state near the
                # previous limit can land on.
                if s.margin > MIN_START_MARGIN:
                    start, step = s, max(0.5 * (guess - s.mu_w), 0.5 * tol)
                    break
        t0 = time.perf_counter()
        try:
            try:
                limit = mu_w_limit(branch, theta, tol=tol, start=start, step=step)
            except HopperError:
                if start is None:
                    raise
                limit = mu_w_limit(branch, theta, tol=tol)  # afresh from a frictionless wall
        except HopperError as exc:
            progress.report(f"chart: {section.label} {material.name}: no limit at theta_w = "
                            f"{theta_deg:g} deg ({exc})")
            points.append({"theta_w_deg": theta_deg, "mu_w_limit": None, "phi_w_deg": None,
                           "extrapolated": None, "solves": branch.solves})
            previous = None
            continue
        previous = limit
        points.append({"theta_w_deg": theta_deg, "mu_w_limit": limit.value,
                       "phi_w_deg": math.degrees(math.atan(limit.value)),
                       "extrapolated": limit.stalled, "solves": limit.solves})
        progress.report(f"chart: {section.label} {material.name} theta_w = {theta_deg:g} deg: "
                        f"mu_w* = {limit.value:.5f} ({limit.solves} solves, "
                        f"{time.perf_counter() - t0:.2g} s)")
    return {"shape": section.label, "section": {"kind": section.kind, **section.params},
            "model": material.name, "delta_deg": material.delta_deg, "method": branch.method,
            "grid": None if branch.method == "radial" else [n_theta, n_phi], "points": points}


def compute_chart(shapes, models, deltas_deg, thetas_deg, tol=1e-4, n_theta=14, n_phi=21,
                  calibration="paper"):
    """Every curve of a chart (shape x law x delta) as a JSON-ready dict."""
    sections = [parse_section(s) for s in shapes]
    t0 = time.perf_counter()
    curves = []
    for section in sections:
        for model in models:
            for delta in deltas_deg:
                material = make_material(model, delta_deg=float(delta), calibration=calibration)
                progress.report(f"chart: {section.label}, {model}, delta = {float(delta):g} deg")
                curves.append(curve(section, material, thetas_deg, tol, n_theta, n_phi))
    return {"criterion": CRITERION, "tol": tol, "calibration": calibration,
            "seconds": time.perf_counter() - t0, "curves": curves}


def rows(chart):
    """The CSV rows of a chart (one per point), in :data:`CSV_COLUMNS` order."""
    out = []
    for c in chart["curves"]:
        for p in c["points"]:
            out.append({"shape": c["shape"], "model": c["model"], "delta_deg": c["delta_deg"],
                        "method": c["method"], **p})
    return out


def write_chart(chart, out_dir, figure=True):
    """Write ``chart.json``, ``chart.csv`` and (``figure``) ``chart.png``; returns the paths."""
    os.makedirs(out_dir, exist_ok=True)
    paths = [os.path.join(out_dir, "chart.json"), os.path.join(out_dir, "chart.csv")]
    with open(paths[0], "w") as fh:
        json.dump(_jsonable(chart), fh, indent=1)
    with open(paths[1], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        w.writeheader()
        for r in rows(chart):
            w.writerow({k: ("" if r[k] is None else repr(r[k]) if isinstance(r[k], float) else r[k])
                        for k in CSV_COLUMNS})
    if figure:
        from .plot import plot_chart
        paths.append(plot_chart(chart, os.path.join(out_dir, "chart.png")))
    return paths
