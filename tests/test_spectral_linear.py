"""The spectral solver's linear algebra: the assembled Jacobian and its factorisation.

The Jacobian (batched complex-step partials times the collocation operators) matches
central differences of the residual on every kind of grid.  MUMPS (through petsc4py)
and SuperLU solve the same Jacobians to the same answer, a whole solve does not depend
on which one factors, singular matrices become one-line ConvergenceErrors with either,
a missing or failing MUMPS degrades to SuperLU, and the PETSc options of the FE solver
neither reach the spectral factorisation nor are changed by it.
"""

import sys

import numpy as np
import pytest
import scipy.sparse as sp

from fem_hopper.errors import ConvergenceError
from fem_hopper.frames import gravity_vector
from fem_hopper.geometry.shapes import Cone, Nozzle, PNorm
from fem_hopper.materials import make_material
from fem_hopper.spectral import linear, solve_spectral
from fem_hopper.spectral.guesses import radial_guess
from fem_hopper.spectral.scene import Scene

needs_mumps = pytest.mark.skipif(not linear.mumps_available(), reason="petsc4py without MUMPS")

SHAPE = PNorm(30.0, 20)
GRID = (12, 17)


def _jacobian(law="mn"):
    """The Jacobian of the square p = 20 at its converged (12, 17) solution (1045 unknowns)."""
    mat = make_material(law, delta_deg=30.0)
    sol = solve_spectral(SHAPE, mat, 0.3, n_theta=GRID[0], n_phi=GRID[1], estimate=False)
    scene = Scene(SHAPE, mat, 0.3, np.array([0.0, 0.0, -1.0]), "auto", 0.0, -1.0, "radial")
    problem = scene.problem()
    disc = sol._disc
    return disc.jacobian(sol.u, problem, disc.points(problem.C, problem.dC, problem.gravity)), sol


@pytest.mark.parametrize("case", ["square", "tilted", "nozzle", "cone"])
def test_jacobian_matches_central_differences_of_the_residual(case):
    """``J w`` against ``(R(u + h w) - R(u - h w)) / 2h`` away from the solution.

    Covers the rotation+mirror reduction (square), the full period with a tilted
    gravity (no parity), the segment map with its row weights (nozzle) and the
    axisymmetric grid.
    """
    shape, law, gravity, grid = {
        "square": (PNorm(30.0, 20), "mn", (0.0, 0.0, -1.0), (8, 11)),
        "tilted": (Cone(24.0), "vm", tuple(gravity_vector(8.0)), (6, 7)),
        "nozzle": (Nozzle(30.0), "vm", (0.0, 0.0, -1.0), (6, 21)),
        "cone": (Cone(30.0), "mn", (0.0, 0.0, -1.0), (8, 1)),
    }[case]
    mat = make_material(law, delta_deg=30.0)
    scene = Scene(shape, mat, 0.3, np.array(gravity), "auto", 0.0, -1.0, "radial")
    disc = scene.discretization(*grid)
    problem = scene.problem()
    pts = disc.points(problem.C, problem.dC, problem.gravity)
    rng = np.random.default_rng(3)
    u = radial_guess(disc, mat, scene.radial, shape.mean_half_angle)
    u = u * (1.0 + 0.05 * rng.standard_normal(u.size))  # off the solution, no symmetry
    J = disc.jacobian(u, problem, pts)
    for _ in range(3):
        w = rng.standard_normal(u.size) * np.maximum(np.abs(u), 1e-3)
        h = 1e-6
        fd = (disc.residual(u + h * w, problem, pts) - disc.residual(u - h * w, problem, pts)) / (2 * h)
        assert np.linalg.norm(J @ w - fd) <= 1e-6 * np.linalg.norm(fd)


@needs_mumps
def test_mumps_and_superlu_solve_the_jacobian_alike():
    J, _ = _jacobian()
    b = np.random.default_rng(0).standard_normal(J.shape[0])
    x = {}
    for backend in ("mumps", "superlu"):
        f = linear.factorize(J, backend=backend)
        assert f.backend == backend
        x[backend] = f.solve(b)
        assert np.linalg.norm(J @ x[backend] - b) <= 1e-9 * np.linalg.norm(b)
    assert np.linalg.norm(x["mumps"] - x["superlu"]) <= 1e-6 * np.linalg.norm(x["superlu"])
    # without refinement (the preconditioner's use) it is still an LU of J
    rough = linear.factorize(J, backend="mumps").solve(b, refine=False)
    assert np.linalg.norm(J @ rough - b) <= 1e-5 * np.linalg.norm(b)


@needs_mumps
def test_a_solve_does_not_depend_on_the_factorisation(monkeypatch):
    X, Y = np.array([0.0, 0.2, 0.4, 0.45]), np.array([0.0, 0.1, 0.0, 0.3])
    mat = make_material("vm", delta_deg=30.0)
    ref = solve_spectral(SHAPE, mat, 0.3, n_theta=GRID[0], n_phi=GRID[1], estimate=False)
    made = []
    original = linear.MumpsFactor.__init__

    def counting(self, J):
        made.append(J.shape[0])
        original(self, J)

    monkeypatch.setattr(linear, "MUMPS_MIN_UNKNOWNS", 0)
    monkeypatch.setattr(linear.MumpsFactor, "__init__", counting)
    sol = solve_spectral(SHAPE, mat, 0.3, n_theta=GRID[0], n_phi=GRID[1], estimate=False)
    assert made and max(made) == sol.info["unknowns"]
    a, b = sol.evaluate(X, Y), ref.evaluate(X, Y)
    assert np.max(np.abs(a["T"] - b["T"])) <= 1e-10 * np.max(np.abs(b["T"]))
    assert np.max(np.abs(a["v"] - b["v"])) <= 1e-10
    assert sol.info["residual_norm"] <= 1e-12


@pytest.mark.parametrize("backend", ["mumps", "superlu"])
def test_singular_jacobian_is_a_one_line_convergence_error(backend):
    if backend == "mumps" and not linear.mumps_available():
        pytest.skip("petsc4py without MUMPS")
    regular = sp.random(300, 300, density=0.05, random_state=1) + 4.0 * sp.identity(300)
    # numerically singular (an exactly zero pivot with any pivoting), structurally not
    J = sp.block_diag([regular, np.array([[1.0, 2.0], [2.0, 4.0]])], format="lil")
    J[5, 300] = 1.0
    with pytest.raises(ConvergenceError) as err:
        linear.factorize(sp.csr_matrix(J), label="spectral", step=3, backend=backend)
    message = str(err.value)
    assert "\n" not in message and message.startswith("spectral: singular Jacobian at Newton step 3")
    J[300:, :] = 0.0  # structurally singular
    with pytest.raises(ConvergenceError, match="singular Jacobian"):
        linear.factorize(sp.csr_matrix(J), backend=backend)


def test_without_mumps_large_systems_use_superlu(monkeypatch):
    J = sp.identity(linear.MUMPS_MIN_UNKNOWNS + 10, format="csr") * 2.0
    monkeypatch.setattr(linear, "_available", None)
    monkeypatch.setitem(sys.modules, "petsc4py", None)  # import petsc4py now fails
    assert not linear.mumps_available()
    f = linear.factorize(J)
    assert f.backend == "superlu"
    assert np.allclose(f.solve(np.ones(J.shape[0])), 0.5)


def test_a_failing_mumps_degrades_to_superlu(monkeypatch):
    def out_of_memory(self, J):
        raise RuntimeError("MUMPS error INFOG(1) = -9")

    monkeypatch.setattr(linear.MumpsFactor, "__init__", out_of_memory)
    J = sp.identity(50, format="csr") * 4.0
    f = linear.factorize(J, backend="mumps")
    assert f.backend == "superlu" and np.allclose(f.solve(np.ones(50)), 0.25)


@needs_mumps
def test_fe_petsc_options_do_not_reach_the_spectral_factorisation():
    from petsc4py import PETSc

    J, _ = _jacobian("vm")
    opts = PETSc.Options()
    user = {"pc_type": "jacobi", "pc_factor_mat_solver_type": "superlu", "mat_mumps_icntl_7": "0",
            "ksp_type": "gmres"}
    for k, v in user.items():
        opts.setValue(k, v)
    try:
        f = linear.factorize(J, backend="mumps")
        pc = f._ksp.getPC()
        assert pc.getType() == "lu" and pc.getFactorSolverType() == "mumps"
        assert pc.getFactorMatrix().getMumpsInfog(7) == linear.MUMPS_OPTIONS["mat_mumps_icntl_7"]
        left = opts.getAll()
        assert not [k for k in left if k.startswith(linear.OPTIONS_PREFIX)]
        assert all(left.get(k) == v for k, v in user.items())
    finally:
        for k in user:
            opts.delValue(k)


def test_newton_accepts_the_rounding_floor_near_its_tolerance():
    """A residual that cannot fall below 2e-12 (a rounding floor): with tol = 1e-12 the
    failed line search there is convergence (within ROUNDOFF_SLACK of tol); with
    tol = 1e-14 it is still a failure, named as such."""
    from fem_hopper.spectral.newton import ROUNDOFF_SLACK, newton

    floor = 2e-12
    residual = lambda u: np.where(np.abs(u - 1.0) > floor, u - 1.0, floor)  # noqa: E731
    jacobian = lambda u: sp.identity(1, format="csc")  # noqa: E731
    res = newton(residual, jacobian, np.array([3.0]), tol=1e-12)
    assert abs(res.u[0] - 1.0) <= floor and res.residual_norm <= ROUNDOFF_SLACK * 1e-12
    with pytest.raises(ConvergenceError, match="line search failed"):
        newton(residual, jacobian, np.array([3.0]), tol=1e-14)
