"""The cross-section protocol: what every consumer may ask of a hopper's section.

A hopper's cross-section is either an analytic shape
(:class:`~fem_hopper.geometry.shapes.Shape`: cone, p-norm square, nozzle, any
``C(phi)``) or an outline read from a drawing
(:class:`~fem_hopper.geometry.outline.PlanarOutline`).  Both answer the same
questions, so solvers, post-processing and output never test which kind they hold:

``planar_outline()``
    The wall as exact pieces (lines, arcs, B-splines) on the plane ``x3 = 1``, for
    the mesher and for sampling the wall.
``polar_shape()``
    The section as ``theta < C(phi)`` (``C``, ``dC``, ``rho``, symmetry flags), for
    the polar methods (spectral, the polar grids of post-processing); raises
    :class:`~fem_hopper.errors.InputError` for an outline that is not star-shaped.
``is_star_shaped()``
    Whether ``polar_shape()`` exists.
``cone_half_angle``
    The half-angle in radians when the section is a circle about the axis (then the
    radial solution is exact), else ``None``.
``mean_half_angle``
    A cone of comparable size (radians): the start of continuation and guesses.
``name``, ``describe()``
    For messages and summaries.

Shapes add what the polar methods need (``azimuth_breaks()``, ``corner_sharpness``,
``deformation_from_cone()``, ``nominal_half_angle``).  :func:`is_section` checks the
protocol; a new kind of section implements these members and nothing else changes.
"""

__all__ = ["SECTION_MEMBERS", "is_section"]

SECTION_MEMBERS = ("planar_outline", "polar_shape", "is_star_shaped", "cone_half_angle",
                   "mean_half_angle", "name")


def is_section(obj):
    """Whether ``obj`` offers every member of the cross-section protocol."""
    return all(hasattr(obj, m) for m in SECTION_MEMBERS)
