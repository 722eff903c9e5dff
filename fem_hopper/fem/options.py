"""Scene options of the ``[fe]`` table (light: imported by the scene validator)."""

import math

from ..options import Option

__all__ = ["OPTIONS", "DEFAULT_DEGREE", "DEFAULT_MESH_SIZE", "DEFAULT_TARGET_ERROR",
           "DEFAULT_MAX_DOFS", "DEFAULT_WALL_TARGET_ERROR", "DEGREES", "MAX_GEOMETRY_ORDER",
           "TIGHT_TARGET", "VERY_TIGHT_TARGET", "ROUND_WALL", "geometry_order",
           "chosen_degree"]

DEFAULT_DEGREE = 3
DEFAULT_MESH_SIZE = 0.06
DEFAULT_TARGET_ERROR = 1e-4
DEFAULT_WALL_TARGET_ERROR = 1e-3
DEFAULT_MAX_DOFS = 400_000
#: the Lagrange degrees of the fields
DEGREES = (1, 2, 3, 4)
#: the highest degree of curved triangles dolfinx reads from gmsh (its gmsh reader maps
#: the 3-node, 6-node and 10-node triangles only, in 0.5 and in 0.9 alike)
MAX_GEOMETRY_ORDER = 3


def geometry_order(degree):
    """The geometry's degree for fields of ``degree``: the same up to
    :data:`MAX_GEOMETRY_ORDER`, which P4 fields share.  The curved wall's position is
    then exact to ``O(h^4)`` against the fields' ``O(h^5)`` interpolation error; on the
    cone at ``fe.target_error = 1e-6`` the P4 estimate (P4 and P5 share the geometry, so
    it cannot see a geometry error) equals the true error of P against the radial
    solution to 2e-3 of itself (``bench/bench_accuracy.py --cases cone4``: 5.63e-7 and
    5.62e-7): the geometry's error is not what limits P there.  It does limit the
    velocity below about 1e-8 (``tests/test_fe.py::TestConvergenceP4``)."""
    return min(int(degree), MAX_GEOMETRY_ORDER)


#: ``fe.target_error`` at or below which a smooth, round-ish wall is solved with P4
#: (:func:`chosen_degree`) ...
TIGHT_TARGET = 1e-5
#: ... when its :meth:`~fem_hopper.geometry.outline.PlanarOutline.curvature_spread` is
#: at most this (circles 1, the p = 4 square 3.4, p = 8 6.4, p = 20 17 to 24; at 1e-5
#: the measured crossover lies between 3.4 and 6.4) ...
ROUND_WALL = 5.0
#: ... and at or below this target on any wall of one smooth piece
VERY_TIGHT_TARGET = 1e-6


def chosen_degree(degree, target_error, outline):
    """The fields' degree of a run: ``degree`` if the scene gives one (1-4), else 3, or 4
    for tight targets on smooth walls: ``target_error <=`` :data:`TIGHT_TARGET` on a
    wall of spread at most :data:`ROUND_WALL`, or ``<=`` :data:`VERY_TIGHT_TARGET` on
    any wall of one smooth piece (no corners, no joints).

    Measured (VM, theta_w = delta = 30 deg, mu_w = 0.3, wall target 10x the target, L2
    targets, one process on a quiet machine, seconds of the whole solve; session 13,
    ``bench/bench_degree.py``, recorded in ``bench/results/accuracy.md``):

    ============  ======  ======  =========  ======  =======
    target        cone    p = 3   p = 4      p = 8   p = 20
    ============  ======  ======  =========  ======  =======
    1e-6, P3      42.6*   21.5    59.3       68.0    101.5
    1e-6, P4      11.3*   7.0     9.0        12.3    21.0
    1e-5, P3                      8.8 (8.6)  9.9     14.1
    1e-5, P4                      4.4 (7.9)  10.0    14.9
    ============  ======  ======  =========  ======  =======

    (* the MN cone, ``bench/bench_accuracy.py``, session 11; in brackets MN.)  At 1e-5
    P4 stops paying between p = 4 and p = 8 (spread 3.4 and 6.4), and on the p = 20
    square it is slower for Matsuoka-Nakai (51.6 s against 39.9 s, wall target 1e-4,
    session 11): the peak wall stress sits at the rounded corners, where the cubic
    geometry P4 fields share (:func:`geometry_order`), not the fields' degree, limits.  At the default 1e-4 P3 is the faster (the square: VM
    5.4 s, MN 8.2 s against 10.4 s and 13.3 s with P4).
    """
    if degree:
        return int(degree)
    if target_error and target_error <= TIGHT_TARGET:
        spread = outline.curvature_spread()
        if spread <= ROUND_WALL or (target_error <= VERY_TIGHT_TARGET and math.isfinite(spread)):
            return 4
    return DEFAULT_DEGREE


def _positive_or_none(x):
    return x is None or x > 0


OPTIONS = {
    "degree": Option(int, 0, "Lagrange degree k of all ten fields and of the geometry "
                     f"(at most 3 for the geometry); 0: chosen, {DEFAULT_DEGREE}, or 4 for "
                     f"target_error <= {TIGHT_TARGET:g} on a smooth wall (no corners or joints; "
                     f"curvature spread <= {ROUND_WALL:g}, any below {VERY_TIGHT_TARGET:g})",
                     choices=(0,) + DEGREES),
    "mesh_size": Option(float, DEFAULT_MESH_SIZE, "target edge length on the plane x3 = 1",
                        check=lambda x: 0 < x <= 1, requirement="must lie in (0, 1]"),
    "target_error": Option(float, DEFAULT_TARGET_ERROR,
                           "relative L2 accuracy of P and v, and of P and v at every output probe: "
                           "the mesh is adapted until the error estimates meet it and "
                           "wall_target_error (0: one mesh, estimate only)",
                           check=lambda x: 0 <= x < 1, requirement="must lie in [0, 1)"),
    "wall_target_error": Option(float, DEFAULT_WALL_TARGET_ERROR,
                                "relative accuracy of the peak wall normal stress (a pointwise value "
                                "at a corner: it converges more slowly than the L2 errors)",
                                check=lambda x: 0 < x < 1, requirement="must lie in (0, 1)"),
    "max_dofs": Option(int, DEFAULT_MAX_DOFS, ("budget of the adaptive run (unknowns of the last mesh); the machine's memory "
                        "can allow fewer: after each cycle the next mesh gets no more dofs than 80 % of "
                        "the memory left holds at the bytes per dof measured (the reason then names "
                        "the memory), and a first mesh that surely cannot fit (10 kB per dof) is "
                        "refused before meshing"),
                       check=lambda x: x >= 1000, requirement="must be at least 1000"),
    "corner_size": Option(float, None, "edge length at the outline's corners (default: mesh_size)",
                          check=_positive_or_none, requirement="must be positive"),
    "wall_size": Option(float, None, "edge length along the wall (default: mesh_size)",
                        check=_positive_or_none, requirement="must be positive"),
    "curvature_points": Option(int, 24, "elements per 2 pi of wall curvature (0: off; resolves rounded corners)",
                               check=lambda x: x == 0 or x >= 3, requirement="must be 0 or at least 3"),
    "quadrature_degree": Option(int, 0, "quadrature degree (0: derived, 2 degree + 2)",
                                check=lambda x: 0 <= x <= 30, requirement="must lie in [0, 30]"),
    "snes_type": Option(str, "newtonls", "Newton globalisation: line search or trust region",
                        choices=("newtonls", "newtontr")),
    "linear_solver": Option(str, "mumps", "Newton's linear solver: direct (MUMPS) or iterative (GMRES, Schwarz)",
                            choices=("mumps", "iterative")),
    "petsc_options": Option(str, "", "PETSc options passed through, e.g. \"-snes_monitor -ksp_type gmres\""),
    "rtol": Option(float, 1e-10, "SNES relative tolerance on the residual norm",
                   check=lambda x: 0 < x < 1, requirement="must lie in (0, 1)"),
    "atol": Option(float, 1e-12, "SNES absolute tolerance on the residual norm",
                   check=lambda x: x > 0, requirement="must be positive"),
    "max_iterations": Option(int, 30, "Newton steps allowed per solve",
                             check=lambda x: x >= 1, requirement="must be at least 1"),
    "continuation": Option(bool, True, "continue in wall friction when the direct Newton solve fails"),
    "symmetry": Option(str, "auto",
                       "mirror symmetry of outline and gravity: solve on a sector between mirror lines "
                       "(auto: the smallest, or twice it where one of its cuts would meet the wall at a "
                       "corner of the outline) or not (none)",
                       choices=("auto", "none")),
}
