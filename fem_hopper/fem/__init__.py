"""Finite elements on the hopper's cross-section ``x3 = 1`` (dolfinx + PETSc SNES).

``forms`` holds the UFL least-squares formulation, ``problem`` the bordered Newton
system and its SNES, ``continuation`` the Newton attempts, ``solver`` the driver
(input checks, guess, meshing, the adaptive loop), ``cycle`` one cycle of that loop
(solve, estimate, the next mesh's sizes), ``estimate`` the P(k+1) error estimate,
``adapt`` the new mesh sizes, ``solution`` the
:class:`~fem_hopper.fem.solution.FESolution`, and ``checkpoint`` its degree-k VTK
output and reloadable checkpoint.
Importing this package is cheap; dolfinx is loaded when a solve starts.
"""

__all__ = ["solve_scene", "solve_fe"]


def solve_scene(scene):
    """Solve a validated scene by finite elements -> ``FESolution``."""
    from .solver import solve_scene as _solve_scene

    return _solve_scene(scene)


def solve_fe(domain, material, mu_w, **kwargs):
    """Lower-level entry point; see :func:`fem_hopper.fem.solver.solve_fe`."""
    from .solver import solve_fe as _solve_fe

    return _solve_fe(domain, material, mu_w, **kwargs)
