"""Errors of a solution against a reference, and the rates fitted to a ladder.

Every quantity is measured as the solvers' own error estimates measure it
(:func:`fem_hopper.spectral.accuracy.sample_differences`, the one definition), so the study's error and a
result's ``accuracy`` record are directly comparable:

* ``P``: relative L2 difference of the mean stress over the cross-section on x3 = 1;
* ``v``: relative L2 difference of the velocity (each normalised by ``v3(0, 0) = -1``);
* ``wall_max``: relative difference of the peak wall normal stress;
* ``flow_rate``: relative difference of ``Q = -int v3 dX dY``
  (:meth:`~fem_hopper.solution.Solution.flow_rate`, each method integrating its own
  discretisation), the discharge that sets physical velocities.

The L2 norms integrate over the section with the polar rule of the solvers' estimates
on a star-shaped section, and with :func:`~.quadrature.planar_quadrature` on one that is
not (the L-shape), where ``theta < C(phi)`` does not exist.

A solution is reduced to its :func:`samples` once, so a ladder never holds more than one
solution in memory.
"""

import math

import numpy as np

from .plan import by_ladder

__all__ = ["QUANTITIES", "Sampler", "errors", "fit_rates"]

QUANTITIES = ("P", "v", "wall_max", "flow_rate")


class Sampler:
    """The quadrature of the cross-section and the wall samples, fixed for a study: the
    solvers' own measure (:func:`~fem_hopper.spectral.accuracy.field_samples` and
    :func:`~fem_hopper.spectral.accuracy.sample_differences`), applied once per solution.

    Args:
        section: the cross-section (:meth:`Scene.section`), star-shaped or not.
        wall_points: samples of the wall normal stress for its peak.
    """

    def __init__(self, section, wall_points=512):
        from ..spectral.accuracy import cross_section_quadrature

        self.wall_points = int(wall_points)
        if section.is_star_shaped():
            self.shape = section.polar_shape()
            self.quadrature = cross_section_quadrature(self.shape)
        else:
            from .quadrature import planar_quadrature

            # the wall peak needs only the outline's pieces (any section)
            self.shape = section.planar_outline()
            self.quadrature = planar_quadrature(self.shape)

    def samples(self, solution):
        """What the errors need of ``solution``: ``P``, ``v`` at the quadrature points,
        the peak wall normal stress and the flow rate."""
        from ..spectral.accuracy import field_samples

        return field_samples(solution, self.shape, self.wall_points, self.quadrature)

    def errors(self, samples, reference):
        """Relative errors per quantity of ``samples`` against ``reference`` samples."""
        from ..spectral.accuracy import sample_differences

        return sample_differences(samples, reference, self.quadrature[2])


def errors(sampler, solution, reference_samples):
    """Shortcut: :meth:`Sampler.errors` of ``solution``."""
    return sampler.errors(sampler.samples(solution), reference_samples)


def _slope(x, y):
    return float(np.polyfit(np.asarray(x, float), np.asarray(y, float), 1)[0])


def fit_rates(rows, quantities, last=3):
    """Rates of every ladder (method, degree) and quantity, over its ``last`` finest levels.

    FE (algebraic): ``rate_h``, the slope of ``log error`` against ``log h`` (the ladder's
    mesh size ``fe.mesh_size``, as in the measurements of docs/equations.md section 8.2,
    which predicts ``k`` for P and v), with the local rates between successive levels,
    and ``slope_dofs`` against ``log dofs`` (the curvature sizing makes coarse meshes
    finer than ``h``, so dofs do not scale as ``h^-2`` there).  Spectral (geometric): ``slope_level`` of
    ``log10 error`` per ladder level and ``factor`` = the error's reduction per level.

    Returns:
        list of dicts ``{method, degree, quantity, levels, ...}``; a quantity with fewer
        than two levels, or errors at round-off (< 1e-13), gets no rate.
    """
    out = []
    for (method, degree), ladder in by_ladder([r for r in rows if r.get("errors")]).items():
        ladder = sorted(ladder, key=lambda r: r["dofs"])
        for q in quantities:
            pts = [(r["dofs"], r["level"], r["resolution"] if method == "fe" else 0.0,
                    r["errors"][q]) for r in ladder if r["errors"][q] > 1e-13]
            pts = pts[-last:]
            rec = {"method": method, "degree": degree, "quantity": q, "levels": len(pts)}
            if len(pts) >= 2:
                dofs, level, h, err = (np.array(c, dtype=float) for c in zip(*pts))
                if method == "fe":
                    rec.update(rate_h=_slope(np.log(h), np.log(err)),
                               slope_dofs=_slope(np.log(dofs), np.log(err)),
                               local_rate_h=[float(math.log(err[i + 1] / err[i]) / math.log(h[i + 1] / h[i]))
                                             for i in range(len(err) - 1)])
                else:
                    s = _slope(level, np.log10(err))
                    rec.update(slope_level=s, factor=float(10.0 ** -s),
                               slope_dofs=_slope(dofs, np.log10(err)))
            out.append(rec)
    return out
