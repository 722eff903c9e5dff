"""The wall-friction limit of a pyramidal hopper, for the messages of a failed solve.

No closed form is known for a non-circular section.  Two facts bound it:

* the algebraic bound of the material (:func:`~fem_hopper.radial.relations.wall_friction_bound`:
  von Mises ``sin delta``, Matsuoka-Nakai ``sqrt((k - 9) / (k - 3))``): no wall
  anywhere carries a larger friction ratio in a passive state, so beyond it no
  section has a solution;
* the mass-flow limits of the right cones with the section's smallest and largest
  wall half-angles (:func:`fem_hopper.massflow.mu_w_limit` on the radial branch, the
  algorithm of the charts and summaries), for scale: a
  non-circular section's own limit lies *below* them (the spectral branch of
  :mod:`fem_hopper.massflow` locates the p = 20 square's, von Mises, delta = theta_w =
  30 deg, at 0.399 against the cone's 0.5 and the 41 deg cone's 0.4845,
  ``bench/results/mass_flow.md``).

A failed FE or spectral solve near these values is then reported as what it most
probably is, naming ``mu_w`` and the limit, rather than as a numerical accident.  A
section whose plastic multiplier ``L`` turns negative (a dead zone) below the cones'
limits (an oblong nozzle's far end, where the flow slows) is reported as having its
own limit below the given ``mu_w``, with the cones' limits for scale.

A converged section solution is also checked against the mass-flow criterion itself
(:func:`check_mass_flow`): beyond the section's limit the radial flow direction
``-A_rr/|A|`` turns negative somewhere, and a discrete solution that still converges
there (a coarse mesh's spurious branch, with a large error estimate) is refused.
"""

import contextlib
import math

__all__ = ["section_limits", "limit_hint", "explained", "explained_scene", "check_mass_flow",
           "margin_points"]


def section_limits(material, half_angles_deg, resolution=1e-4):
    """``{"bound": b, "cones": (mu_hi, mu_lo), "half_angles_deg": (lo, hi)}``.

    ``cones`` are the mass-flow limits of the cones with the largest and the smallest
    wall half-angle (``None`` where the radial branch gives no answer).
    """
    from .errors import HopperError
    from .massflow.branch import RadialBranch
    from .massflow.limit import mu_w_limit
    from .radial.relations import wall_friction_bound

    lo, hi = (float(a) for a in half_angles_deg)

    def limit(angle):
        try:
            return mu_w_limit(RadialBranch(material), math.radians(angle), tol=resolution).value
        except HopperError:
            return None

    at_hi = limit(hi)
    # a cone (or a near-circular section): one limit serves both ends
    cones = [at_hi, at_hi if hi - lo < 1e-9 * max(hi, 1.0) else limit(lo)]
    return {"bound": wall_friction_bound(material), "cones": tuple(cones),
            "half_angles_deg": (lo, hi)}


def limit_hint(material, mu_w, half_angles_deg, dead_zone=False):
    """One clause naming ``mu_w`` and the limit, to append to a failure message ('' if far).

    Args:
        dead_zone: the failure is a plastic multiplier that is not positive; then a
            clause is given below the cones' limits too (the section's own limit is
            then below ``mu_w``).
    """
    try:
        limits = section_limits(material, half_angles_deg)
    except Exception:  # noqa: BLE001 - a hint must never hide the original error
        return ""
    lo, hi = limits["half_angles_deg"]
    at_hi, at_lo = limits["cones"]
    known = [c for c in (at_hi, at_lo) if c is not None]
    if not known:
        return ""
    smallest = min(known)
    cones = [f"below {c:.4g} at {angle:.3g} deg" for angle, c in ((lo, at_lo), (hi, at_hi))
             if c is not None]
    if abs(hi - lo) < 0.05:
        cones = cones[:1]
    cones = " and ".join(cones)
    bound = f"the law's bound {limits['bound']:.4g}"
    if dead_zone and mu_w < smallest and hi - lo >= 0.05:
        # a non-circular section stops below its cones' limits (module docstring)
        return (f"; material.mu_w = {mu_w:g} is probably beyond this section's own wall-friction "
                f"limit, which lies below those of the right cones of its wall half-angles "
                f"(mu_w {cones}; {bound}); try a smaller mu_w")
    if mu_w >= 0.8 * smallest:
        where = "beyond" if mu_w >= smallest else "near"
        return (f"; material.mu_w = {mu_w:g} is {where} the wall-friction limit: right cones of "
                f"this section's wall half-angles flow only for mu_w {cones} ({bound}); try a "
                "smaller mu_w")
    if dead_zone:
        # L < 0 below the cones' limits: the section's own limit is lower than theirs
        return (f"; material.mu_w = {mu_w:g} is probably beyond this section's own wall-friction "
                f"limit, which lies below those of the right cones of its wall half-angles "
                f"(mu_w {cones}; {bound}); try a smaller mu_w")
    return ""


@contextlib.contextmanager
def explained(material, mu_w, half_angles_deg):
    """Append :func:`limit_hint` to a no-solution, non-physical or convergence failure.

    An exception that already carries the hint (``limit_explained``) passes unchanged,
    so nested solves explain a failure once.
    """
    from .errors import ConvergenceError, NoSolutionError, NotPhysicalError

    try:
        yield
    except (ConvergenceError, NoSolutionError, NotPhysicalError) as exc:
        if getattr(exc, "limit_explained", False):
            raise
        message = str(exc)
        hint = limit_hint(material, mu_w, half_angles_deg,
                          dead_zone=isinstance(exc, NotPhysicalError)
                          and "plastic multiplier" in message)
        if not hint:
            raise
        if isinstance(exc, NoSolutionError) and "radial solution" in message:
            # the cone of the initial guess, not the section, is what the radial
            # solver spoke about
            message = ("no solution: the solve starts from the radial solution of a cone of the "
                       "section's mean half-angle, which does not exist at this wall friction")
        new = type(exc)(message + hint)
        new.limit_explained = True
        raise new from None


def explained_scene(scene):
    """:func:`explained` for a scene's material, wall friction and section."""
    return explained(scene.material(), scene.mu_w, scene.outline().wall_half_angles())


def margin_points(outline, n=40, inner=0.995, max_wall_points=200):
    """Sample points of the section for :func:`check_mass_flow`: ``(X, Y)`` arrays.

    The wall polygon scaled toward the axis point by ``n`` fractions up to ``inner``
    (the margin falls first at the wall) and an ``n x n`` grid, both kept where
    inside, so that a section that is not star-shaped is covered too.  In a section
    star-shaped about its axis point the scaled polygon lies inside by construction
    and only the grid is tested (the point-in-polygon test against the fine
    polygonisation was half the cost of the check: 9157 points against 4096 vertices
    on the p = 20 square).
    """
    import numpy as np

    poly = outline.polygon()
    poly = poly[::max(1, -(-len(poly) // max_wall_points))]
    axis = np.asarray(outline.axis, dtype=float)
    frac = np.linspace(0.0, inner, n)[1:, None, None]
    ring = np.vstack([axis[None], (axis + frac * (poly - axis)).reshape(-1, 2)])
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], n + 2)[1:-1], np.linspace(lo[1], hi[1], n + 2)[1:-1])
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    if outline.is_star_shaped():  # every ray from the axis meets the wall once
        points = np.vstack([ring, _inside(outline, grid)])
    else:
        points = _inside(outline, np.vstack([ring, grid]))
    return points[:, 0], points[:, 1]


def _inside(outline, points):
    import numpy as np

    return points[np.asarray(outline.contains(points[:, 0], points[:, 1]), dtype=bool)]


def check_mass_flow(scene, solution, method):
    """NotPhysicalError if a section solution is not a mass-flow solution.

    Converging radial flow with a positive plastic multiplier needs ``A_rr(T) < 0``
    everywhere (``V_rr = 2 V_r = L A_rr``): the flow margin ``min -A_rr/|A|``
    (:func:`fem_hopper.massflow.criterion.flow_margin`) on :func:`margin_points` must be
    positive.  A negative margin is a solution beyond the section's wall-friction
    limit; the message names ``mu_w`` and the limits (:func:`limit_hint`).  Collective
    under MPI (the FE evaluation is).

    Returns:
        ``(margin, min L / mean L)`` on the sample points.
    """
    from .errors import NotPhysicalError
    from .massflow.criterion import margin_at

    margin, ratio = margin_at(solution, *margin_points(scene.outline()))
    if margin < 0.0:
        mu_w = scene.mu_w
        hint = limit_hint(solution.material, mu_w, scene.outline().wall_half_angles(),
                          dead_zone=True)
        error = NotPhysicalError(
            f"{method}: not a mass-flow solution: the radial flow direction turns outward in "
            f"part of the section (flow margin min -A_rr/|A| = {margin:.2g} < 0; min L / mean "
            f"L = {ratio:.2g}), as beyond the wall-friction limit"
            + (hint or f"; material.mu_w = {mu_w:g}: try a smaller mu_w"))
        error.limit_explained = True
        raise error
    return margin, ratio
