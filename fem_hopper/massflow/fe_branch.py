"""The finite-element solver seen as a branch in ``mu_w``: an independent limit.

The spectral branch (:mod:`.branch`) locates a 2-D section's limit on one Chebyshev-
Fourier grid; this branch locates it with the other discretisation of the product: one
fixed mesh of the scene's section (its ``[fe]`` mesh options and symmetry sector),
Newton at each ``mu_w`` from the secant prediction through the last two states, and the
state's flow margin on the same sample points as every other section solution
(:func:`fem_hopper.friction_limit.margin_points`).  The window locator (:mod:`.window`)
works on it unchanged; its ``richer`` branch is the next degree on the same mesh (the
hierarchical companion of the FE error estimate, :mod:`fem_hopper.fem.estimate`).

What it shows (``bench/bench_mass_flow.py --sections fe_limit``): on the p = 20 square
(von Mises, theta_w = delta = 30 deg) P3 with P4 locates 0.3992 +- 1.0e-3 and P2 with P3
0.3999 +- 0.055, where the spectral branch gives 0.3990 +- 4e-4: the window method
agrees across discretisations (tested at P2).

Sections without a spectral branch (not star-shaped).  A ``run`` summary's limit uses
this branch there (:mod:`.summary`: the window, then the branch continued to its lower
bound and fold).  Sharp corners make it mesh-dependent: on the sharp L-shape (MN, P2)
the walk on h = 0.06 ended at mu_w = 0.229 with the margin still 0.28 (the far arm's
multiplier collapsing), while on h = 0.08 it reached the window and located 0.415 +-
0.008 (one-off runs, 2026-12-24); with the corners rounded (``hopper.corner_radius``)
the continued branch turns back on every mesh of ``bench/results/lshape_mass_flow.md``,
at 0.139, 0.142, 0.1291 for P2 on h = 0.2, 0.1, 0.05 and at 0.1291 for P3 on h = 0.1.
"""

from .branch import State

__all__ = ["FEBranch"]


class FEBranch:
    """FE solutions of one scene's section, at its half-angle, on one fixed mesh.

    Args:
        scene: the validated scene (section, gravity, ``[fe]`` mesh options).
        material: the law (the scene's, or the other one of ``compare_models``).
        degree: Lagrange degree of the fields (the mesh's geometry follows it).
    """

    method = "fe"
    max_step = 0.05
    extrapolate = True

    def __init__(self, scene, material, degree=2, mesh_data=None):
        from ..fem.options import geometry_order
        from ..fem.shared_mesh import fixed_mesh

        self.scene, self.material, self.degree = scene, material, int(degree)
        self.mesh_data = mesh_data if mesh_data is not None else fixed_mesh(scene, geometry_order(self.degree))
        self.solves = 0
        self.n_theta, self.n_phi = None, None  # no spectral grid (a chart records these)

    def richer(self):
        """The next degree on the same mesh (the limit's error estimate, :mod:`.window`)."""
        from ..fem.options import geometry_order

        same = geometry_order(self.degree + 1) == geometry_order(self.degree)
        return FEBranch(self.scene, self.material, self.degree + 1, self.mesh_data if same else None)

    def _state(self, theta_w, mu_w, initial, max_iterations):
        from .. import progress
        from ..fem.continuation import LOCAL
        from ..fem.solver import solve_fe
        from ..friction_limit import margin_points
        from .criterion import margin_at

        opts, scene = self.scene.data["fe"], self.scene
        # From a guess (the secant through the last two states, or another branch's
        # state) exact Newton first, then Gauss-Newton globalisation at this mu_w (exact
        # Newton's line search creeps from a neighbour 0.015 away: 12 steps, residual
        # 5e-2 -> 5e-4 on the p = 20 square, a one-off run); no friction path: a failure halves the
        # window's step instead.  The first state is the solver's own full solve.
        continuation = True if initial is None else LOCAL
        # One line per located limit, not per Newton step; the solver's own warnings
        # (near-rigid states along the walk) are the window's business: the margin and
        # min L / mean L of each state say it.
        with progress.silenced(), progress.collected_warnings():
            sol = solve_fe(scene.section(), self.material, mu_w, gravity=scene.gravity(), degree=self.degree,
                           quadrature_degree=opts["quadrature_degree"], snes_type=opts["snes_type"],
                           linear_solver=opts["linear_solver"], petsc_options=opts["petsc_options"],
                           rtol=opts["rtol"], atol=opts["atol"], max_iterations=max_iterations,
                           continuation=continuation, symmetry=opts["symmetry"], estimate=False,
                           mesh_data=self.mesh_data, initial=initial)
        margin, ratio = margin_at(sol, *margin_points(scene.outline()))
        return State(theta_w, mu_w, sol, margin, ratio, sol)

    def start(self, theta_w, mu_w=0.0):
        """The first point: the FE solver's own solve (radial guess, continuation if needed)."""
        self.solves += 1
        return self._state(theta_w, mu_w, None, self.scene.data["fe"]["max_iterations"])

    def solve(self, theta_w, mu_w, guess, max_iterations=None):
        """Newton from ``guess`` (an FE solution of this section, on any mesh and degree);
        ``max_iterations``: exact Newton's steps (default the scene's ``fe.max_iterations``)."""
        self.solves += 1
        return self._state(theta_w, mu_w, guess, max_iterations or self.scene.data["fe"]["max_iterations"])

    @staticmethod
    def adopt(state):
        """The guess on this branch from another branch's state: its solution (interpolated)."""
        return state.solution

    @staticmethod
    def predict(a, b, frac):
        """Secant predictor ``b + frac (b - a)`` of the fields (both on one mesh and
        degree, else ``b``'s solution): an FE solution to start Newton from."""
        from types import SimpleNamespace

        from ..fem.solution import FESolution

        sa, sb = a.solution, b.solution
        if sa.mesh is not sb.mesh or sa.u.x.array.shape != sb.u.x.array.shape:
            return sb
        u = sb.u.copy()
        u.x.array[:] = sb.u.x.array + frac * (sb.u.x.array - sa.u.x.array)
        mesh_data = SimpleNamespace(mesh=sb.mesh, facet_tags=sb.facet_tags, wall_tag=sb.wall_tag)
        return FESolution(sb.material, u, mesh_data, sb.outline, {}, sb.reduction)
