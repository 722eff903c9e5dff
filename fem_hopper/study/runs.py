"""The solves of a study, each done once: shared FE meshes and a chained spectral ladder.

FE (:class:`FELevels`): every degree of a level is solved on one mesh
(:func:`~fem_hopper.fem.shared_mesh.fixed_mesh`, geometry of the highest degree), the
highest degree first.  The error estimate of P(k) is a P(k+1) solve on the same mesh
(:mod:`fem_hopper.fem.estimate`); the P(k+1) level *is* that solve (the same discrete
problem, converged to the full solve's tighter tolerance), so it is handed to the
solver as the estimate's companion instead of being solved again.  Only the highest
degree solves its own P(k+1).  A P2 or P3 level's Newton starts from the same degree's
solution on the level before (at its nodes); the coarsest level and P1 from the radial
guess.

Spectral (:class:`SpectralChain`): the estimate of the grid ``G`` is the solve on
:func:`~fem_hopper.spectral.solver.richer_grid` ``(G)`` started from the solution on
``G``.  When that grid is the next level's, the next level is solved exactly so (and
once); the finest level's richer solve is the reference, whose own estimate is one more
richer solve.  Each estimate record is the solver's own
(:func:`fem_hopper.spectral.accuracy.accuracy_record`).
"""

import time

from ..fem.options import geometry_order
from .plan import variant

__all__ = ["FELevels", "SpectralChain"]


class FELevels:
    """FE solves of one study, mesh once per level.

    Args:
        degrees: the study's FE degrees (the mesh's geometry order is their maximum, at
            most :data:`~fem_hopper.fem.options.MAX_GEOMETRY_ORDER`).
        isoparametric: instead, one mesh per level and degree with geometry of that degree
            (as ``fem-hopper run`` meshes), each degree with its own P(k+1) estimate solve.
    """

    def __init__(self, degrees, isoparametric=False):
        self.order = geometry_order(max(degrees))
        self.isoparametric = bool(isoparametric)
        self._level = None      # (level index, MeshData)
        self._previous = None   # the last FE solution of the current level (its companion)
        self._coarser = {}      # degree -> that degree's solution on the previous level

    def solve(self, level, scene):
        """Solve ``level`` (a :class:`~.plan.Level`); returns ``(solution, mesh_seconds)``."""
        from ..fem.shared_mesh import fixed_mesh
        from ..fem.solver import solve_scene

        level_scene = level.scene(scene)
        mesh_seconds = 0.0
        key = (level.level, level.degree if self.isoparametric else None)
        if self._level is None or self._level[0] != key:
            self.release()
            t0 = time.perf_counter()
            order = geometry_order(level.degree) if self.isoparametric else self.order
            self._level = (key, fixed_mesh(level_scene, order))
            mesh_seconds = time.perf_counter() - t0
        mesh_data = self._level[1]
        prev = self._previous
        companion = prev if prev is not None and prev.info["degree"] == level.degree + 1 else None
        self._previous = None  # a failed solve must not leave a stale companion
        # P2 and P3: the same degree one level coarser is the guess, exact Newton from it
        # (square demo: 2-4 steps instead of 6, the study 56 s CPU instead of 67); P1
        # levels differ by their 15-25 % errors, outside that basin (16 steps instead of
        # 7 at h = 0.05, the globalised path after the direct attempt), so P1 starts from
        # the radial guess
        coarser = self._coarser.pop(level.degree, None)
        initial = coarser if (coarser is not None and coarser[0] == level.level - 1
                              and level.degree >= 2) else None
        sol = solve_scene(level_scene, mesh_data=mesh_data, enriched=companion,
                          initial=None if initial is None else initial[1])
        sol.info["mesh_seconds"] = mesh_seconds
        self._previous = sol
        if level.degree >= 2:
            self._coarser[level.degree] = (level.level, sol)
        return sol, mesh_seconds

    def release(self):
        """Drop the current level's mesh and companion (its solutions stay, as the next
        level's guesses)."""
        self._level, self._previous = None, None


class SpectralChain:
    """Spectral solves of one study: the ladder's grids, the estimates' richer grids and
    the reference, every grid solved once.

    Args:
        scene: the study's scene; ``sampler``: the study's :class:`~.measure.Sampler`.
    """

    def __init__(self, scene, sampler):
        self.scene = scene
        self.sampler = sampler
        self.target = scene.data["spectral"]["target_error"]
        self.wall_points = scene.data["output"]["wall_points"]
        self._last = None  # (row or None, solution) of the finest grid solved so far
        self._pending = False  # its estimate still waits for its companion

    def _solve(self, grid, initial):
        from ..spectral import solve_scene

        s = variant(self.scene, solver={"method": "spectral"},
                    spectral={"n_theta": grid[0], "n_phi": grid[1], "guess": "generic"})
        # from a coarser solution exactly as the solver's own estimate solves its richer
        # grid; the first grid from the generic guess with the solver's grid sequencing
        return solve_scene(s, initial=initial, estimate=False, coarse_grid=initial is None)

    def _estimate(self, companion):
        """Fill the estimate of the last grid from its richer ``companion``."""
        from ..spectral.accuracy import accuracy_record

        row, sol = self._last
        record = accuracy_record(sol, companion, self.target, self.wall_points)
        sol.info["accuracy"] = record
        if row is not None:
            row["estimate"] = _estimate_of(record)
        self._pending = False
        return record

    def _richer(self):
        from ..spectral.solver import richer_grid

        sol = self._last[1]
        return list(richer_grid(sol.info["n_theta"], sol.info["n_phi"], sol.info["n_phi"] == 1))

    def solve_level(self, level):
        """Solve ``level``; the previous level's estimate is completed on the way."""
        initial = None
        if self._last is not None:
            initial = self._last[1]
            if self._richer() != list(level.resolution):  # an explicit step: its own estimate
                self._estimate(self._solve(self._richer(), initial))
        sol = self._solve(level.resolution, initial)
        if self._pending:
            self._estimate(sol)
        return sol

    def keep(self, row, sol):
        """``sol`` (of ``row``) is the finest grid solved so far."""
        self._last, self._pending = (row, sol), True

    def complete(self):
        """Solve the finest level's estimate grid if its estimate is still open (a study
        whose reference is not spectral)."""
        if self._pending:
            t0, c0 = time.perf_counter(), time.process_time()
            self._estimate(self._solve(self._richer(), self._last[1]))
            row = self._last[0]  # the estimate is part of that level's run
            row["seconds"] += time.perf_counter() - t0
            row["cpu_seconds"] = row.get("cpu_seconds", 0.0) + time.process_time() - c0

    @property
    def finest(self):
        return None if self._last is None else self._last[1]

    def reference(self):
        """The richer grid of the finest level, from it, with its own estimate.

        Returns:
            ``(solution, description, estimate)`` as :func:`~.reference.solve_reference`.
        """
        grid = self._richer()
        ref = self._solve(grid, self._last[1])
        self._estimate(ref)
        self._last = (None, ref)
        grid_2 = self._richer()
        self._estimate(self._solve(grid_2, ref))
        description = "spectral ({}, {}), the finest level's estimate grid".format(*grid)
        return ref, description, _estimate_of(ref.info["accuracy"])


def _estimate_of(record):
    from .measure import QUANTITIES

    return {q: (float(record[q]) if q in record else None) for q in QUANTITIES}
