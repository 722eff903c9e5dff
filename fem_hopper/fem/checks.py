"""Physical checks of a converged FE solution and its velocity normalisation.

After convergence: ``T`` positive definite and ``L > 0`` at every node, and the wall
traction opposing the slip (``NotPhysicalError``); see :mod:`.cycle` and :mod:`.solver`.
"""

import numpy as np

from .. import compat
from ..errors import InputError, NotPhysicalError
from . import forms
from .solution import multiplier, tensor_from_columns

__all__ = ["physical_check", "check_friction", "velocity_scale", "plastic_range"]

_FRICTION_TOL = 1e-3  # allowed relative wall traction along the slip


def plastic_range(material, u):
    """``(smallest stress eigenvalue, min L, mean L)`` over the nodes of ``u`` (collective)."""
    from mpi4py import MPI

    comm = u.function_space.mesh.comm
    n_owned = compat.owned_size(u.function_space) // forms.N_FIELDS
    nodes = u.x.array.reshape(-1, forms.N_FIELDS)[:n_owned]
    T = tensor_from_columns(nodes)
    eig = np.linalg.eigvalsh(T).min(axis=1) if len(T) else np.array([np.inf])
    L = multiplier(material, T, nodes[:, 9]) if len(T) else np.array([np.inf])
    eig_min = comm.allreduce(float(eig.min()), op=MPI.MIN)
    L_min = comm.allreduce(float(L.min()), op=MPI.MIN)
    L_mean = (comm.allreduce(float(np.sum(L[np.isfinite(L)])), op=MPI.SUM)
              / max(comm.allreduce(int(np.sum(np.isfinite(L))), op=MPI.SUM), 1))
    return eig_min, L_min, L_mean


def physical_check(material, u, ds_wall):
    """Raise NotPhysicalError unless T > 0 and L > 0 at the nodes; measure the friction sign.

    The wall traction's component along the slip is returned (``friction_sign_violation``,
    relative) and judged by :func:`check_friction` once the error estimate is known.
    """
    comm = u.function_space.mesh.comm
    eig_min, L_min, L_mean = plastic_range(material, u)
    if eig_min <= 0:
        raise NotPhysicalError(f"fe: stress not positive definite (smallest eigenvalue {eig_min:.3g})")
    if L_min <= 0:
        raise NotPhysicalError(
            f"fe: plastic multiplier L not positive (min {L_min:.3g}, mean {L_mean:.3g}): part of "
            "the section stops deforming (a dead zone): not a fully plastic similarity flow; this "
            "happens near the mass-flow limit, which a smaller material.mu_w or wall half-angle "
            "moves away from")
    wrong, scale = forms.friction_sign_functionals(u, ds_wall)
    wrong = compat.assemble_scalar(compat.form(wrong), comm)
    scale = compat.assemble_scalar(compat.form(scale), comm)
    return {"min_stress_eigenvalue": eig_min, "min_L": L_min, "min_L_over_mean_L": L_min / L_mean,
            "friction_sign_violation": wrong / scale if scale > 0 else 0.0}


def check_friction(checks, accuracy):
    """Coulomb friction must oppose the slip: a traction along it beyond the discretisation
    error of the wall traction (3x its estimate, at least ``_FRICTION_TOL``) is not physical."""
    tol = _FRICTION_TOL if accuracy is None else max(_FRICTION_TOL, 3 * accuracy["wall_l2"])
    violation = checks["friction_sign_violation"]
    if violation > tol:
        raise NotPhysicalError(
            f"fe: wall traction along the slip (relative {violation:.3g} > {tol:.3g}, the wall "
            "traction's estimated error): friction sign violated")


def velocity_scale(u, mesh):
    """``-1 / v3(0, 0)`` (collective)."""
    from mpi4py import MPI

    tree = compat.bounding_box_tree(mesh)
    cells = compat.owned_colliding_cells(mesh, tree, np.zeros((1, 3)))
    v3 = 0.0
    found = int(cells[0] >= 0)
    if found:
        v3 = float(compat.eval_function(u, np.zeros((1, 3)), cells)[0, 8])
    found = mesh.comm.allreduce(found, op=MPI.SUM)
    if found == 0:
        raise InputError("hopper: the axis point (0, 0) is not inside the cross-section")
    v3 = mesh.comm.allreduce(v3 if cells[0] >= 0 else 0.0, op=MPI.SUM) / found
    if not (v3 < 0):
        raise NotPhysicalError(f"fe: material does not flow toward the apex on the axis (v3(0,0) = {v3:.3g})")
    return -1.0 / v3
