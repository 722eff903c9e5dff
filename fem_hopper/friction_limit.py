"""The wall-friction limit of a pyramidal hopper, for the messages of a failed solve.

No closed form is known for a non-circular section.  Two facts bound it:

* the algebraic bound of the material (:func:`~fem_hopper.radial.relations.wall_friction_bound`:
  von Mises ``sin delta``, Matsuoka-Nakai ``sqrt((k - 9) / (k - 3))``): no wall
  anywhere carries a larger friction ratio in a passive state, so beyond it no
  section has a solution;
* the mass-flow limits of the right cones with the section's smallest and largest
  wall half-angles (:func:`~fem_hopper.radial.mass_flow_limit`): a pyramidal hopper's
  limit is of the same size (the walls meet the cone's local state).

A failed FE or spectral solve near these values is then reported as what it most
probably is, naming ``mu_w`` and the limit, rather than as a numerical accident.  A
section whose plastic multiplier ``L`` turns negative (a dead zone) below the cones'
limits (an oblong nozzle's far end, where the flow slows) is reported as having its
own limit below the given ``mu_w``, with the cones' limits for scale.
"""

import contextlib
import math

__all__ = ["section_limits", "limit_hint", "explained", "explained_scene"]

def section_limits(material, half_angles_deg, resolution=1e-4):
    """``{"bound": b, "cones": (mu_hi, mu_lo), "half_angles_deg": (lo, hi)}``.

    ``cones`` are the mass-flow limits of the cones with the largest and the smallest
    wall half-angle (``None`` where the radial continuation gives no answer).
    """
    from .errors import HopperError
    from .radial import mass_flow_limit
    from .radial.relations import wall_friction_bound

    lo, hi = (float(a) for a in half_angles_deg)

    def limit(angle):
        try:
            return mass_flow_limit(material, math.radians(angle), resolution=resolution)
        except HopperError:
            return None

    at_hi = limit(hi)
    # a cone (or a near-circular section): one continuation serves both ends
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
