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
    """

    method = ""

    def __init__(self, material, info=None):
        self.material = material
        self.info = dict(info or {})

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

    def mean_stress(self, X, Y):
        T = self.evaluate(X, Y)["T"]
        return np.trace(T, axis1=-2, axis2=-1) / 3.0

    def probes(self, points):
        """Probe records of ``summary.json`` for a list of ``(X, Y)`` points."""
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
