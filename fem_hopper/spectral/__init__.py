"""Chebyshev-Fourier reference solver for pyramidal hoppers (the paper's method).

Solves the full similarity system (paper eqs. 20-39) for all ten fields
``Trr, Trt, Ttt, Trp, Ttp, Tpp, Vr, Vt, Vp, L`` in the paper's spherical variables on
the mapped cap ``Theta = theta_w theta / C(phi)``: Chebyshev-Gauss-Radau collocation
in ``Theta``, Fourier collocation in ``Phi`` over the smallest period of the scene
(mirror parity halves it), Newton with the exact sparse Jacobian.

Modules: :mod:`.collocation` (1-D matrices), :mod:`.equations` (pointwise residual and
the wall conditions), :mod:`.discretization` (grid, reductions, Jacobian assembly),
:mod:`.newton`, :mod:`.solver` (grid choice, guess, continuation, physical checks),
:mod:`.accuracy` (the error estimate in ``info["accuracy"]``), :mod:`.solution`
(interpolation on the plane x3 = 1), :mod:`.options` (scene keys).

Convergence is geometric for analytic walls (cone, p-norm with even integer p, any
smooth ``C``).  The nozzle reconstruction is only C^1 at its four tangent points (its
curvature jumps there), which plain Fourier resolves like ``M^-2``; the solver then
collocates in a variable ``tau`` whose map ``phi(tau)`` is flat at the tangent points
(:class:`~.collocation.SegmentMap`), which raises the algebraic order (measured in
``bench/bench_spectral.py``).
"""

from ..errors import InputError

__all__ = ["solve_scene", "solve_spectral", "SpectralSolution"]


def __getattr__(name):
    # Lazy: the scene validator imports ``fem_hopper.spectral.options``, which runs this
    # file; scipy is loaded only when a solve is asked for.
    if name == "solve_spectral":
        from .solver import solve_spectral
        return solve_spectral
    if name == "SpectralSolution":
        from .solution import SpectralSolution
        return SpectralSolution
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def solve_scene(scene, initial=None, estimate=True, coarse_grid=True):
    """Solve a validated :class:`~fem_hopper.scene.Scene` with its ``[spectral]`` options.

    Args:
        scene: the scene.
        initial: optional solution of a nearby scene (e.g. the previous point of a sweep
            in tilt) to start Newton from; continuation from the cone remains the fallback.
        estimate, coarse_grid: as in :func:`~.solver.solve_spectral` (a study that solves
            the estimate's richer grid itself turns the estimate off).
    """
    from ..friction_limit import explained_scene
    from .solver import solve_spectral

    opts = scene.data["spectral"]
    with explained_scene(scene):
        sol = _solve(scene, opts, initial, solve_spectral, estimate=estimate,
                     coarse_grid=coarse_grid)
    # Probes outside the hopper are an input error, not an extrapolation.
    probes = scene.probes()
    if probes:
        import numpy as np
        pts = np.asarray(probes, dtype=float)
        try:
            sol.evaluate(pts[:, 0], pts[:, 1])
        except InputError as exc:
            raise InputError(f"output.probes: {exc}") from None
    return sol


def _solve(scene, opts, initial, solve_spectral, **given):
    return solve_spectral(
        scene.shape(), scene.material(), scene.mu_w, scene.gravity(),
        n_theta=opts["n_theta"], n_phi=opts["n_phi"], tol=opts["tol"],
        max_iterations=opts["max_iterations"], continuation=opts["continuation"],
        symmetry=opts["symmetry"], phi_stretch=opts["phi_stretch"],
        theta_stretch=opts["theta_stretch"], initial=initial, guess=opts["guess"],
        target_error=opts["target_error"], max_unknowns=opts["max_unknowns"],
        wall_points=scene.data["output"]["wall_points"], **given)
