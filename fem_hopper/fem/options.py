"""Scene options of the ``[fe]`` table (light: imported by the scene validator)."""

from ..options import Option

__all__ = ["OPTIONS", "DEFAULT_DEGREE", "DEFAULT_MESH_SIZE", "DEFAULT_TARGET_ERROR",
           "DEFAULT_MAX_DOFS", "DEFAULT_WALL_TARGET_ERROR", "DEGREES", "MAX_GEOMETRY_ORDER",
           "TIGHT_TARGET", "ROUND_WALL", "geometry_order", "chosen_degree"]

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


#: ``fe.target_error`` at or below which a round wall is solved with P4 (:func:`chosen_degree`)
TIGHT_TARGET = 1e-5
#: the largest :meth:`~fem_hopper.geometry.outline.PlanarOutline.curvature_spread` of a
#: "round" wall: circles (cones, tilted or not) are 1, the p = 3 square 2.16
ROUND_WALL = 1.5


def chosen_degree(degree, target_error, outline):
    """The fields' degree of a run: ``degree`` if the scene gives one (1-4), else 3, or 4
    for a target of :data:`TIGHT_TARGET` or tighter on a round wall (one smooth piece,
    :data:`ROUND_WALL`).

    Why (``bench/results/accuracy.md``, session 11): on the cone at ``target_error =
    1e-6`` P4 meets the target in 2 cycles, 46 831 dofs, 4.3 s of solve (11.3 s in all),
    where P3 needs 3 cycles, 257 441 dofs, 17.9 s (42.6 s in all); on the p = 20 square
    at 1e-5 P4 is slower than P3 (MN 51.6 s against 39.9 s, VM 19.7 s against 15.8 s):
    there the peak wall stress sits at the rounded corners, where the cubic geometry
    that P4 fields share (:func:`geometry_order`), not the fields' degree, limits.  At
    the default target P4 is not faster either (the square: VM 10.4 s, MN 13.3 s against
    5.4 s and 8.2 s).  Walls between (the p = 3 and p = 4 squares, spread 2.2 and 3.4)
    were not measured and keep P3.
    """
    if degree:
        return int(degree)
    if target_error and target_error <= TIGHT_TARGET and outline.curvature_spread() <= ROUND_WALL:
        return 4
    return DEFAULT_DEGREE


def _positive_or_none(x):
    return x is None or x > 0


OPTIONS = {
    "degree": Option(int, 0, "Lagrange degree k of all ten fields and of the geometry "
                     f"(at most 3 for the geometry); 0: chosen, {DEFAULT_DEGREE}, or 4 when "
                     f"target_error <= {TIGHT_TARGET:g} on a round wall (a cone's circle)",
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
    "max_dofs": Option(int, DEFAULT_MAX_DOFS, "budget of the adaptive run (unknowns of the last mesh)",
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
