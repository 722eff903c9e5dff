"""One solver seen as a branch of solutions in ``(theta_w, mu_w)``: solve from a guess.

:mod:`.limit` walks along ``mu_w`` (and from one ``theta_w`` to the next) by calling
:meth:`solve` with the previous unknowns as the guess.  Both branches keep one fixed
set of unknowns in a mapped polar variable (``theta / theta_w`` for the cone,
``Theta = theta_ref theta / C(phi)`` on the spectral grid), so the unknowns of one
point are a good guess for a neighbouring point, also in ``theta_w``.

* :class:`RadialBranch`: the cone, by the radial collocation (one Newton solve per
  point, a few milliseconds); the grid is refined by the Chebyshev tail as in
  :mod:`fem_hopper.radial.existence`.
* :class:`SpectralBranch`: any star-shaped section, by the Chebyshev-Fourier solver on
  one fixed grid (the limit of the discrete branch converges with the grid; pick the
  grid with ``n_theta, n_phi``).  The first point comes from
  :func:`~fem_hopper.spectral.solve_spectral` (with its homotopy from the cone); the
  others are single Newton solves from the predicted unknowns.
"""


import numpy as np

from .. import progress
from ..errors import ConvergenceError, NotPhysicalError
from .criterion import direction_margin, flow_margin, rigidity_ratio
from .memory import check_grids

__all__ = ["FAILURES", "State", "RadialBranch", "SpectralBranch"]

FAILURES = (ConvergenceError, NotPhysicalError, FloatingPointError, np.linalg.LinAlgError)


class State:
    """One converged point: parameters, unknowns, margin, rigidity ratio, solution."""

    def __init__(self, theta_w, mu_w, u, margin, ratio, solution):
        self.theta_w, self.mu_w, self.u = float(theta_w), float(mu_w), u
        self.margin, self.ratio, self.solution = float(margin), float(ratio), solution


class RadialBranch:
    """Radial solutions of a right cone (``shape(theta_w)`` is ignored: a cone)."""

    method = "radial"
    #: Largest step in ``mu_w`` of a walk (one Newton solve from the secant prediction).
    max_step = 0.15
    #: The radial solver follows the branch to within the tolerance of the limit.
    extrapolate = False

    def __init__(self, material, tol=1e-12, samples=201):
        self.material, self.tol, self.samples = material, tol, samples
        self.solves = 0

    def _state(self, sol, u):
        # One law evaluation gives both L and the margin (the tensor is built once).
        f, A = sol.fields_and_direction(np.linspace(0.0, sol.theta_w, self.samples))
        return State(sol.theta_w, sol.mu_w, (u, sol.info["n"]), direction_margin(A),
                     rigidity_ratio(f["L"]), sol)

    def start(self, theta_w, mu_w=0.0):
        """The solution from the radial solver's own guess (continuation if needed)."""
        from ..radial.collocation import nodal_values, starting_n
        from ..radial.existence import solve_path

        n = starting_n(theta_w)
        sol, _ = solve_path(self.material, theta_w, mu_w, n, self.tol)
        self.solves += 1
        n = sol.info["n"]
        return self._state(sol, nodal_values(sol, n))

    def solve(self, theta_w, mu_w, guess):
        """Newton from ``guess`` (unknowns, grid); refine once if the tail asks for it."""
        from ..radial.collocation import MAX_N, next_n, nodal_values, solve_at, stress_tail
        from ..radial.existence import PATH_TAIL

        u, n = guess
        self.solves += 1
        with np.errstate(all="ignore"):
            sol, u = solve_at(self.material, theta_w, mu_w, n, self.tol, u0=u, maxit=10)
            tail = stress_tail(sol.coefficients)
            if tail > PATH_TAIL and n < MAX_N:
                m = next_n(n, tail, 0.01 * PATH_TAIL)
                sol, u = solve_at(self.material, theta_w, mu_w, m, self.tol, u0=nodal_values(sol, m),
                                  maxit=10)
                n = m
        return self._state(sol, u)

    @staticmethod
    def predict(a, b, frac):
        """Secant predictor ``b + frac (b - a)`` of the unknowns (same grid only)."""
        (ua, na), (ub, nb) = a.u, b.u
        return b.u if na != nb else (ub + frac * (ub - ua), nb)


class SpectralBranch:
    """Spectral solutions of a section family ``shape(theta_w)`` on a fixed grid."""

    method = "spectral"
    #: Largest step in ``mu_w``: the coupled stress-velocity system needs shorter steps.
    max_step = 0.05
    #: Near the limit the wall velocity falls steeply to zero and fixed-grid solves fail
    #: before the gap closes: stop on a converged extrapolation of the margin.
    extrapolate = True

    def __init__(self, shape, material, n_theta=14, n_phi=21, tol=1e-9, max_memory_gb=None):
        from .memory import DEFAULT_MAX_MEMORY_GB

        self.shape, self.material = shape, material
        self.n_theta, self.n_phi, self.tol = n_theta, n_phi, tol
        #: Refuse a grid whose estimated memory exceeds this (:mod:`.memory`).
        self.max_memory_gb = DEFAULT_MAX_MEMORY_GB if max_memory_gb is None else float(max_memory_gb)
        self.solves = 0
        self._scene = None

    def _state(self, theta_w, mu_w, u, shape):
        from ..spectral.equations import spherical_tensor
        from ..spectral.solution import SpectralSolution

        disc = self._disc
        vals = disc.split(u)
        T = spherical_tensor(vals)
        L = vals[9] * self.material.polynomial_factor(T)
        sol = SpectralSolution(self.material, shape, disc, u, self._scene.g, mu_w,
                               {"n_theta": disc.N, "n_phi": disc.M, "unknowns": disc.unknowns})
        return State(theta_w, mu_w, u, flow_margin(self.material, T), rigidity_ratio(L), sol)

    def _setup(self, shape, mu_w):
        """Scene (symmetry, maps, scales) of ``shape`` and this branch's grid for it."""
        from ..spectral.scene import Scene

        self._scene = Scene(shape, self.material, mu_w, np.array([0.0, 0.0, -1.0]), "auto", 0.0, -1.0,
                             "radial")
        n_theta = max(self.n_theta, self._scene.n_min)
        n_phi = self.n_phi if self._scene.reduction.axisymmetric else max(self.n_phi, self._scene.m_min)
        check_grids(shape, [(n_theta, n_phi)], self.max_memory_gb, f"mass flow ({shape.name})",
                    key="max_memory_gb")  # before the grid allocates
        return n_theta, n_phi

    def start(self, theta_w, mu_w=0.0):
        """The first point: the spectral solver's own solve, homotopy from the cone included.

        A section family with a ``homotopy(theta_w)`` (paths ``s -> shape``, e.g. a
        rectangle's aspect ratio from the square, where the solver's shape blend from the
        mean cone stalls) starts on a path's first shape and follows it
        (:meth:`_follow`), trying the paths in turn.
        """
        from ..spectral.solver import _solve_grid

        shape = self.shape(theta_w)
        grid = self._setup(shape, mu_w)
        self.solves += 1
        families = getattr(self.shape, "homotopy", None)
        if families is not None:
            u, paths = None, families(theta_w)
            for k, family in enumerate(paths):  # the first path that reaches the section
                try:
                    u = self._follow(theta_w, mu_w, family, grid)
                    break
                except FAILURES:
                    if k == len(paths) - 1:
                        raise
                    self._scene = None
                    grid = self._setup(shape, mu_w)
        else:
            sol = _solve_grid(self._scene, *grid, self.tol, 30, True)
            self._disc, u = sol._disc, sol.u
        return self._state(theta_w, mu_w, u, shape)

    def _follow(self, theta_w, mu_w, family, grid, first_step=0.25, min_step=1.0 / 64):
        """Unknowns at ``family(1)`` by continuation in ``s`` from the solver's solve of ``family(0)``.

        The first shape is solved on its own scene; its unknowns (nodal values in the
        mapped ``theta / C(phi)``, the same symmetry reduction) start the path on the
        target's grid.  Steps grow after a success, halve after a failure.
        """
        from ..spectral.scene import Scene
        from ..spectral.solver import _solve_grid

        target_scene = self._scene
        first = Scene(family(0.0), self.material, mu_w, target_scene.g, "auto", 0.0, -1.0, "radial")
        u = _solve_grid(first, *grid, self.tol, 30, True).u
        self._disc = target_scene.discretization(*grid)
        s, ds, previous = 0.0, first_step, None
        u = self._newton(family(0.0), mu_w, u).u
        while s < 1.0:
            s_new = min(1.0, s + ds)
            guess = u if previous is None else u + (s_new - s) / (s - previous[0]) * (u - previous[1])
            self.solves += 1
            try:
                res = self._newton(family(s_new), mu_w, guess)
            except FAILURES:
                ds *= 0.5
                if ds < min_step:
                    raise ConvergenceError(f"spectral: continuation from {family(0.0).name} stalled at "
                                           f"s = {s:.3g} of the section family") from None
                continue
            previous, (s, u) = (s, u), (s_new, res.u)
            ds = min(1.0, 1.5 * ds)
            progress.report(f"mass flow: section family s = {s:.3g}")
        return u

    def _newton(self, shape, mu_w, guess, max_iterations=12):
        """Newton on the fixed grid for the wall ``shape``, checked physical (else raises)."""
        from ..spectral.continuation import check_physical, newton_at
        from ..spectral.scene import Problem

        problem = Problem(self.material, mu_w, shape.C, shape.dC, self._scene.g, self._scene.stress_scale)
        # one line per point from the chart, not per Newton step
        with progress.silenced(), np.errstate(all="ignore"):
            res = newton_at(self._disc, problem, guess, self.tol, max_iterations)
        reason = check_physical(self._disc, problem, res.u, self.material.polynomial_factor)
        if reason:
            raise NotPhysicalError(f"spectral: {reason}")
        return res

    def solve(self, theta_w, mu_w, guess, max_iterations=12):
        """Newton on the fixed grid from ``guess``; the wall is ``shape(theta_w)``."""
        shape = self.shape(theta_w)
        self.solves += 1
        res = self._newton(shape, mu_w, guess, max_iterations)
        return self._state(theta_w, mu_w, res.u, shape)

    def adopt(self, state):
        """Unknowns on this branch's grid interpolated from ``state`` of another grid.

        The first call sets the grid up (scene of the state's section, no solve).
        """
        from ..spectral.guesses import interpolated_guess

        if self._scene is None:
            grid = self._setup(self.shape(state.theta_w), 0.0)
            self._disc = self._scene.discretization(*grid)
        return interpolated_guess(self._disc, self.material, state.solution)

    @staticmethod
    def predict(a, b, frac):
        """Secant predictor ``b + frac (b - a)`` of the unknowns."""
        return b.u + frac * (b.u - a.u)
