"""MUMPS factorisations of the FE Hessian that run out of workspace (``fem/mumps.py``).

The default 4:1 slot run once stopped at its sixth cycle because MUMPS's LDL^T of the
P4 estimate's Hessian delayed 92 927 pivots and ran out of the workspace reserved at
the analysis (``INFOG(1) = -9`` with ``ICNTL(14) = 100``), reported as "linear solve
failed".  The same failure at CI size: the P2 Hessian of the slot's quarter, its corner
graded down to 1e-6, delays enough pivots (more than 100, asserted) that an
``ICNTL(14)`` of 0 cannot hold them (graded to 1e-5 only, the Hessian with the 1/h wall
weight of ``fem/forms.py`` fits in no margin).
"""

import logging
import os

import pytest

pytest.importorskip("dolfinx")

from fem_hopper.errors import ConvergenceError  # noqa: E402
from fem_hopper.fem import mumps  # noqa: E402

logging.getLogger("ffcx").setLevel(logging.WARNING)
logging.getLogger("UFL").setLevel(logging.WARNING)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NO_MARGIN = "-mat_mumps_icntl_14 0"


@pytest.fixture(scope="module")
def slot_problem():
    """``make(petsc_options)``: the P2 problem on the corner-graded slot quarter, set up
    at the radial guess scaled to the flux target; its Newton correction is solved."""
    import dolfinx

    from fem_hopper import compat
    from fem_hopper.fem import forms
    from fem_hopper.fem.guess import radial_guess
    from fem_hopper.fem.problem import build_problem
    from fem_hopper.fem.symmetry import choose_reduction
    from fem_hopper.geometry.mesh import build_mesh
    from fem_hopper.radial import solve_radial
    from fem_hopper.scene import scene_from_dict

    scene = scene_from_dict({
        "hopper": {"shape": "outline", "file": "meshes/slot.csv", "units": "mm", "height": 500},
        "solver": {"method": "fe"}}, base_dir=ROOT)
    domain, material, gravity = scene.section(), scene.material(), scene.gravity()
    outline = domain.planar_outline()
    reduction = choose_reduction(outline, gravity, "auto")
    mesh_data = build_mesh(outline, mesh_size=0.06, order=2, corner_size=1e-6,
                           sector=reduction.sector)
    mesh = mesh_data.mesh
    V = compat.function_space(mesh, compat.lagrange_element(mesh, 2, shape=(forms.N_FIELDS,)))
    u = dolfinx.fem.Function(V)
    radial_guess(u, solve_radial(material, domain.mean_half_angle, scene.mu_w), material)
    guess = u.x.array.copy()
    made = []

    def make(petsc_options):
        u.x.array[:] = guess
        problem = build_problem(u, mesh_data, material, gravity, scene.mu_w, 6)
        flux = compat.assemble_scalar(compat.form(forms.flux_functional(u, problem.measures[0])),
                                      mesh.comm)
        u.x.array.reshape(-1, forms.N_FIELDS)[:, 6:10] *= problem.flux_target / flux
        problem.setup(snes_type="newtonls", hessian="exact", petsc_options=petsc_options)
        made.append(problem)
        z = problem.initial_vector().copy()
        dz = z.duplicate()
        ok = problem.newton_correction(z, dz)
        residual = problem.f.duplicate()
        problem._A.mult(dz, residual)
        residual.axpy(1.0, problem.f)  # the correction solves A dz = -f
        return problem, ok, residual.norm() / problem.f.norm()

    yield make
    for problem in made:
        problem.destroy()


def test_workspace_retry_factors_the_graded_slot_hessian(slot_problem):
    """Without a margin MUMPS runs out of workspace on the graded corner (INFOG(1) = -9,
    the failure of the slot run); the retry with a larger ICNTL(14) factors the matrix
    and the Newton correction solves its system."""
    problem, ok, relative_residual = slot_problem(NO_MARGIN)
    factor = problem.snes.getKSP().getPC().getFactorMatrix()
    assert ok and problem.factor_failure is None
    assert factor.getMumpsInfog(1) == 0 and factor.getMumpsIcntl(14) > 0
    assert factor.getMumpsInfog(13) > 100  # delayed pivots: why the estimate fell short
    assert relative_residual < 1e-8


def test_failed_factorisation_is_named(slot_problem, monkeypatch):
    """Where the retries cannot help (none allowed here), the failure names MUMPS's code
    instead of the generic "linear solve failed"."""
    monkeypatch.setattr(mumps, "MAX_WORKSPACE_PERCENT", 0)
    problem, ok, _ = slot_problem(NO_MARGIN)
    assert not ok
    assert problem.factor_failure.startswith("MUMPS ran out of workspace (INFOG(1) = -9, INFOG(2) = ")
    assert "ICNTL(14) = 0 %" in problem.factor_failure


def test_estimate_whose_factorisation_fails_says_so(monkeypatch):
    """An adaptive run whose P(k+1) Hessian MUMPS cannot factor stops naming MUMPS's
    code: refining the whole mesh (the remedy for a P(k) solution far from its
    companion) would only make the matrix larger."""
    from fem_hopper.fem import cycle, solve_fe
    from fem_hopper.geometry.shapes import Cone
    from fem_hopper.materials import make_material

    real = cycle.enriched_solution
    failure = mumps.mumps_failure(-9, 774191, 800)

    def failing(*args, **kwargs):
        u1, info = real(*args, **kwargs)
        return u1, dict(info, converged=False, reason=-3, factor_failure=failure)

    monkeypatch.setattr(cycle, "enriched_solution", failing)
    with pytest.raises(ConvergenceError) as raised:
        solve_fe(Cone(30.0), make_material("vm", 30.0), 0.3, degree=1, mesh_size=0.2,
                 symmetry="auto", target_error=1e-2, max_dofs=20000)
    message = str(raised.value)
    assert "error estimate failed on" in message and failure in message
    assert "not trustworthy" not in message and "\n" not in message
