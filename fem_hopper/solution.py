"""One interface for the result of every method.

A :class:`Solution` answers ``T_bar``, ``v_bar`` and ``L`` at points ``(X, Y)`` of the
plane ``x3 = 1`` in Cartesian hopper-frame components, with the velocity scaled so that
``v_bar3(0, 0) = -1`` (the contract's normalisation).  Post-processing and output use
only this interface, never a solver's internals.
"""

import numpy as np

__all__ = ["Solution", "polar_flow_rate"]


class Solution:
    """Base class: solvers subclass it and implement :meth:`evaluate`.

    Attributes:
        method: ``"radial"``, ``"spectral"`` or ``"fe"``.
        material: the :class:`~fem_hopper.materials.Material` solved for.
        info: solver statistics for ``summary.json`` (``dofs``,
            ``newton_iterations``, ``solve_seconds``, timings, continuation path...).
        scene: the :class:`~fem_hopper.scene.Scene` solved (set by
            :func:`fem_hopper.solve`; ``None`` for a solver called directly).
    """

    method = ""

    def __init__(self, material, info=None):
        self.material = material
        self.info = dict(info or {})
        self.scene = None

    def evaluate(self, X, Y):
        """Fields at points of the plane ``x3 = 1``.

        Args:
            X, Y: arrays of the same shape ``S``.

        Returns:
            dict with ``"T"`` of shape ``S + (3, 3)``, ``"v"`` of shape ``S + (3,)`` and
            ``"L"`` of shape ``S`` (the similarity multiplier at the ray, scaled with
            the velocity).
        """
        raise NotImplementedError

    def flow_rate(self):
        """Dimensionless discharge ``Q = -integral_Omega v_bar3 dX dY`` over the section.

        The same through every horizontal section (similarity), so it sets the
        velocity scale of physical units.  Each method integrates its own
        discretisation (the FE field exactly, polar fields by :func:`polar_flow_rate`);
        collective under MPI.
        """
        raise NotImplementedError

    def min_L_over_mean_L(self):
        """Smallest plastic multiplier over its mean, on the method's own nodes.

        1 in a uniformly deforming section; near 0 where part of the material barely
        deforms (the mass-flow limit, ``docs/equations.md`` section 9).
        """
        raise NotImplementedError

    def mean_stress(self, X, Y):
        """Mean stress ``P = tr T / 3`` at points ``(X, Y)`` of the plane (shape of X)."""
        T = self.evaluate(X, Y)["T"]
        return np.trace(T, axis1=-2, axis2=-1) / 3.0

    def probes(self, points):
        """Probe records of ``summary.json`` for a list of ``(X, Y)`` points.

        Returns:
            list of dicts with ``X``, ``Y``, ``T`` (3x3 list), ``P`` and ``v`` (3 list).
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if pts.size == 0:
            return []
        f = self.evaluate(pts[:, 0], pts[:, 1])
        out = []
        for k, (x, y) in enumerate(pts):
            T = f["T"][k]
            out.append({"X": float(x), "Y": float(y), "T": T.tolist(),
                        "P": float(np.trace(T) / 3.0), "v": f["v"][k].tolist()})
        return out

    def _scene(self, what):
        if self.scene is None:
            from .errors import InputError
            raise InputError(f"Solution.{what}: this solution has no scene "
                             "(solve it with fem_hopper.solve)")
        return self.scene

    def wall(self, n=256):
        """Wall tractions along the circumference of the cross-section at unit height.

        Args:
            n: number of wall points.

        Returns:
            dict of arrays (:func:`fem_hopper.post.sample_wall`): ``phi``, ``arclength``,
            ``X``, ``Y``, ``N``, ``normal_stress`` (s_N), ``normal_stress_unit_r``,
            ``shear_stress``, ``v``.
        """
        from .post import sample_wall

        return sample_wall(self, self._scene("wall").section(), n=n)

    def write(self, out_dir, seconds=None):
        """Write the results folder of this solution (as ``fem-hopper run``, one law).

        Returns:
            list of the file names written into ``out_dir``.
        """
        from . import progress
        from .output.results import write_results

        scene = self._scene("write")
        before = progress.is_quiet()
        progress.set_quiet(before or scene.quiet)  # solver.quiet, as for the solve
        try:
            return write_results(scene, {scene["material"]["model"]: self}, out_dir,
                                 seconds if seconds is not None else self.info.get("solve_seconds"))
        finally:
            progress.set_quiet(before)


def polar_flow_rate(solution, shape, n_rho=48, n_phi=256):
    """``-integral v3`` over a star-shaped section ``rho < rho_w(phi)`` by quadrature.

    Gauss-Legendre in the radial fraction, the trapezoid rule (spectral for periodic
    integrands) in ``phi``: for the smooth radial and spectral fields the error is at
    rounding level.
    """
    xg, wg = np.polynomial.legendre.leggauss(n_rho)
    s = 0.5 * (xg + 1.0)
    ws = 0.5 * wg
    phi = np.linspace(-np.pi, np.pi, n_phi, endpoint=False)
    rho_wall = shape.rho(phi)
    R = np.outer(s, rho_wall)
    v = solution.evaluate(R * np.cos(phi), R * np.sin(phi))["v"]
    integrand = -v[..., 2] * np.outer(s, rho_wall**2)  # rho drho = s rho_w^2 ds
    return float(np.sum(ws[:, None] * integrand) * (2 * np.pi / n_phi))
