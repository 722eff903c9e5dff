"""One interface for the result of every method.

A :class:`Solution` answers ``T_bar``, ``v_bar`` and ``L`` at points ``(X, Y)`` of the
plane ``x3 = 1`` in Cartesian hopper-frame components, with the velocity scaled so that
``v_bar3(0, 0) = -1`` (the contract's normalisation).  Post-processing and output use
only this interface, never a solver's internals.
"""

import numpy as np

__all__ = ["Solution"]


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
