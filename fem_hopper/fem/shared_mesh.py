"""One mesh shared by several FE degrees (convergence studies).

A study solves P1, P2 and P3 on the same mesh of each level: the P(k+1) solution is
then the companion of the P(k) error estimate (:mod:`.estimate`), which
:func:`~.solver.solve_fe` takes instead of solving it again (``enriched``).  The mesh
carries the geometry of the highest degree, so all degrees see the same curved walls.
"""

import numpy as np

from ..errors import InputError
from .symmetry import axis_size, choose_reduction

__all__ = ["fixed_mesh", "check_given_mesh"]


def check_given_mesh(mesh_data, reduction, enriched, degree):
    """InputError unless ``mesh_data`` covers the sector ``reduction`` asks for and
    ``enriched`` (optional) is the P(degree+1) solution on that very mesh."""
    sector = None if reduction is None else tuple(reduction.sector)
    given = mesh_data.info.get("sector")
    if (sector is None) != (given is None) or (sector is not None and not np.allclose(sector, given)):
        raise InputError(f"fe: the given mesh covers the sector {given}, the symmetry needs {sector}")
    if enriched is not None and (enriched.mesh is not mesh_data.mesh
                                 or enriched.info.get("degree") != degree + 1):
        raise InputError(f"fe: the estimate's companion must be the P{degree + 1} solution "
                         "on the same mesh")


def fixed_mesh(scene, order):
    """The one mesh ``solve_fe`` would make for ``scene`` (its ``[fe]`` mesh options and
    symmetry sector), with geometry of ``order``: to be shared by several degrees."""
    from ..geometry.mesh import build_mesh

    opts = scene.data["fe"]
    outline = scene.section().planar_outline()
    reduction = choose_reduction(outline, scene.gravity(), opts["symmetry"])
    return build_mesh(outline, mesh_size=opts["mesh_size"], order=order,
                      corner_size=opts["corner_size"], wall_size=opts["wall_size"],
                      curvature_points=opts["curvature_points"] or None,
                      sector=None if reduction is None else reduction.sector,
                      axis_size=axis_size(reduction, opts["mesh_size"]))
