"""Initial guesses of the Newton solve: the radial cone solution, or the previous cycle's.

The discrete problem does not depend on the guess (:func:`fem_hopper.fem.problem.build_problem`);
a good guess only shortens the path to its solution.
"""

import math

import numpy as np

from .solution import columns_from_fields

__all__ = ["radial_guess", "transferred_guess"]


def radial_guess(u, radial, material, axis=(0.0, 0.0)):
    """Fill ``u`` with the radial solution ``radial`` of a cone, interpolated at the nodes;
    nodes outside that cone take the value on its wall along their ray."""
    R = math.tan(radial.theta_w) * (1.0 - 1e-12)

    def values(x):
        X, Y = x[0] - axis[0], x[1] - axis[1]
        rho = np.hypot(X, Y)
        s = np.minimum(1.0, R / np.maximum(rho, 1e-300))  # clamp to the guess cone's wall
        f = radial.evaluate(X * s, Y * s)
        return columns_from_fields(material, f["T"], f["v"], f["L"])

    u.interpolate(values)
    u.x.scatter_forward()


def transferred_guess(previous):
    """Guess filler: the previous cycle's solution at the new mesh's nodes (collective),
    or interpolated element by element when it lives on the same mesh."""

    def fill(u):
        previous_u = getattr(previous, "u", None)
        if previous_u is not None and previous_u.function_space.mesh is u.function_space.mesh:
            # The same mesh (a continuation's secant prediction, the next degree): the
            # element-wise interpolation needs no point search, which on coarse curved
            # cells can pick a cell whose pull-back does not converge (dolfinx raises).
            u.interpolate(previous_u)
            u.x.scatter_forward()
            return
        comm = u.function_space.mesh.comm
        x = u.function_space.tabulate_dof_coordinates()[:, :2]
        counts = comm.allgather(len(x))
        everything = np.concatenate(comm.allgather(x))
        start = int(np.sum(counts[: comm.rank]))
        values = previous.nodal_columns(everything, tolerance=np.inf)[start: start + len(x)]
        u.x.array[:] = values.ravel()
        u.x.scatter_forward()

    return fill
