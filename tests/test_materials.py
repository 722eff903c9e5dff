"""The material laws: identities, calibration, and agreement of numpy, complex and UFL."""

import math

import numpy as np
import pytest

from fem_hopper.errors import InputError
from fem_hopper.materials import (MatsuokaNakai, VonMises, cofactor, det, dev, make_material,
                                  trace)

RNG = np.random.default_rng(1)


def random_spd(n=None, scale=1.0):
    """Random symmetric positive-definite tensors, shape (3, 3) or (3, 3, n)."""
    k = 1 if n is None else n
    A = RNG.normal(size=(k, 3, 3))
    T = scale * (np.einsum("kij,klj->kil", A, A) + 0.5 * np.eye(3))
    T = np.moveaxis(T, 0, -1)
    return T[..., 0] if n is None else T


def on_yield_surface(material, T):
    """Scale the deviator of T so that T lies on the yield surface (bisection)."""
    p = np.trace(T) / 3
    D = T - p * np.eye(3)
    lo, hi = 0.0, 1.0
    while material.yield_function(p * np.eye(3) + hi * D) < 0:
        hi *= 2
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if material.yield_function(p * np.eye(3) + mid * D) < 0:
            lo = mid
        else:
            hi = mid
    return p * np.eye(3) + 0.5 * (lo + hi) * D


MATERIALS = [VonMises(delta_deg=30), MatsuokaNakai(delta_deg=30),
             MatsuokaNakai(delta_deg=35, calibration="triaxial")]


@pytest.mark.parametrize("material", MATERIALS, ids=repr)
class TestIdentities:
    def test_flow_direction_is_deviatoric(self, material):
        T = random_spd(50)
        A = material.flow_direction(T)
        assert np.max(np.abs(trace(A))) < 1e-12 * np.max(np.abs(T))

    def test_flow_direction_matches_linear_algebra(self, material):
        T = random_spd()
        A = np.array(material.flow_direction(T), dtype=float)
        if material.name == "vm":
            expected = T - np.trace(T) / 3 * np.eye(3)
        else:
            Ti = np.linalg.inv(T)
            expected = -(Ti - np.trace(Ti) / 3 * np.eye(3))
        assert np.allclose(A, expected, rtol=1e-12, atol=1e-14)

    def test_polynomial_form_is_positive_multiple(self, material):
        T = random_spd()
        A = np.array(material.flow_direction(T), dtype=float)
        B = np.array(material.flow_direction_polynomial(T), dtype=float)
        c = material.polynomial_factor(T)
        assert c > 0
        assert np.allclose(B, c * A, rtol=1e-12, atol=1e-14)

    def test_plastic_functions_are_the_three_methods(self, material):
        # The shared evaluation of the solvers' inner loops returns exactly what the
        # three separate methods do, on arrays and on complex input.
        T = random_spd(7) + 1e-3j * random_spd(7)
        A, yld, factor = material.plastic_functions(T)
        assert np.array_equal(np.array(A), np.array(material.flow_direction_polynomial(T)))
        assert np.array_equal(yld, material.yield_function(T))
        assert np.array_equal(np.asarray(factor), np.asarray(material.polynomial_factor(T)))

    def test_yield_is_homogeneous(self, material):
        T = random_spd()
        degree = 2 if material.name == "vm" else 3
        assert math.isclose(material.yield_function(2.5 * T),
                            2.5**degree * material.yield_function(T), rel_tol=1e-12)

    def test_isotropic_state_is_inside(self, material):
        assert material.yield_function(np.eye(3)) < 0

    def test_complex_step_derivative(self, material):
        # d f / d T_ij by complex step equals a central difference: the laws accept
        # complex input without loss (no abs, no conjugation).
        T = random_spd()
        h = 1e-30
        for i, j in [(0, 0), (0, 1), (1, 2), (2, 2)]:
            E = np.zeros((3, 3))
            E[i, j] = E[j, i] = 1.0
            d_cs = material.yield_function(T + 1j * h * E).imag / h
            e = 1e-6
            d_fd = (material.yield_function(T + e * E) - material.yield_function(T - e * E)) / (2 * e)
            assert math.isclose(d_cs, d_fd, rel_tol=1e-7, abs_tol=1e-9)

    def test_admissibility(self, material):
        T = random_spd()
        assert material.admissibility(T[None], np.array([1.0]))[0]
        bad = T.copy()
        bad[2, 2] = -10.0
        ok, reason = material.admissibility(bad[None], np.array([1.0]))
        assert not ok and "positive definite" in reason
        ok, reason = material.admissibility(T[None], np.array([-1.0]))
        assert not ok and "L" in reason


def test_mn_inverse_and_polynomial_yield_agree():
    m = MatsuokaNakai(delta_deg=30)
    T = random_spd(20)
    poly = m.yield_function(T) / det(T)
    inv = m.yield_function_inverse(T)
    assert np.allclose(poly, inv, rtol=1e-11, atol=1e-11)


def test_mn_yield_matches_invariants():
    m = MatsuokaNakai(delta_deg=25)
    T = random_spd()
    eig = np.linalg.eigvalsh(T)
    expected = eig.sum() * (1 / eig).sum() - 9 * (1 + m.mu**2)
    assert math.isclose(m.yield_function_inverse(T), expected, rel_tol=1e-12)


def test_cofactor_is_adjugate():
    T = random_spd()
    C = np.array(cofactor(T))
    assert np.allclose(C, det(T) * np.linalg.inv(T).T, rtol=1e-12)


@pytest.mark.parametrize("delta", [20.0, 30.0, 40.0])
def test_triaxial_calibration_meets_mohr_coulomb(delta):
    # Triaxial compression on the Mohr-Coulomb cone: s1 = 1, s2 = s3 = (1 - sin)/(1 + sin).
    s = math.sin(math.radians(delta))
    T = np.diag([1.0, (1 - s) / (1 + s), (1 - s) / (1 + s)])
    tri = MatsuokaNakai(delta_deg=delta, calibration="triaxial")
    paper = MatsuokaNakai(delta_deg=delta)
    assert abs(tri.yield_function_inverse(T)) < 1e-12
    # The paper's constant is larger: the same state is inside its yield surface.
    assert paper.yield_function_inverse(T) < 0


def test_von_mises_yield_surface_radius():
    m = VonMises(delta_deg=30)
    T = on_yield_surface(m, random_spd())
    p = np.trace(T) / 3
    assert math.isclose(np.sum(np.array(dev(T)) ** 2), 2 * m.s**2 * p**2, rel_tol=1e-10)


def test_parameters():
    assert math.isclose(make_material("mn", mu=0.5).delta_deg, math.degrees(math.atan(0.5)))
    assert math.isclose(make_material("vm", delta_deg=30).mu, math.tan(math.radians(30)))
    with pytest.raises(InputError, match="60"):
        VonMises(delta_deg=60)
    with pytest.raises(InputError, match="mu"):
        MatsuokaNakai(mu=-0.1)
    with pytest.raises(InputError, match="delta"):
        MatsuokaNakai(delta_deg=95)
    with pytest.raises(InputError, match="calibration"):
        MatsuokaNakai(delta_deg=30, calibration="foo")
    with pytest.raises(InputError, match="model"):
        make_material("drucker", delta_deg=30)
    assert MatsuokaNakai(delta_deg=89).k > 0  # MN is valid for every angle below 90


@pytest.mark.parametrize("material", MATERIALS, ids=repr)
def test_ufl_backend_agrees_with_numpy(material):
    """The same functions build UFL expressions; assembled over a unit square they equal numpy."""
    dolfinx = pytest.importorskip("dolfinx")
    import dolfinx.fem
    import dolfinx.mesh
    import ufl
    from mpi4py import MPI

    mesh = dolfinx.mesh.create_unit_square(MPI.COMM_SELF, 1, 1)
    T = random_spd()
    Tc = [[dolfinx.fem.Constant(mesh, float(T[i, j])) for j in range(3)] for i in range(3)]
    dx = ufl.dx(domain=mesh)

    def integrate(expr):
        return dolfinx.fem.assemble_scalar(dolfinx.fem.form(expr * dx))

    assert math.isclose(integrate(material.yield_function(Tc)), material.yield_function(T),
                        rel_tol=1e-12, abs_tol=1e-13)
    A_ufl = material.flow_direction_polynomial(Tc)
    A_np = material.flow_direction_polynomial(T)
    for i in range(3):
        for j in range(3):
            assert math.isclose(integrate(A_ufl[i][j]), float(A_np[i][j]), rel_tol=1e-12,
                                abs_tol=1e-13)
    # The nested-list form and a UFL matrix give the same result.
    from fem_hopper.materials import as_nested
    M = ufl.as_matrix(Tc)
    assert math.isclose(integrate(material.yield_function(as_nested(M))),
                        material.yield_function(T), rel_tol=1e-12, abs_tol=1e-13)


def test_numpy_arrays_act_pointwise():
    m = MatsuokaNakai(delta_deg=30)
    T = random_spd(7)
    f = m.yield_function(T)
    assert f.shape == (7,)
    for k in range(7):
        assert math.isclose(f[k], m.yield_function(T[:, :, k]), rel_tol=1e-13)


@pytest.mark.parametrize("material", [VonMises(delta_deg=40.0), MatsuokaNakai(delta_deg=40.0),
                                      MatsuokaNakai(delta_deg=40.0, calibration="triaxial")],
                         ids=["vm", "mn", "mn-triaxial"])
def test_declared_degrees_are_the_laws_homogeneity(material):
    """The solvers divide by P^yield_degree and P^flow_polynomial_degree: the declared
    degrees must be the ones the arithmetic has, f(cT) = c^d f(T) for every c > 0."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        T = random_spd().tolist()
        c = float(rng.uniform(0.2, 5.0))
        cT = [[c * x for x in row] for row in T]
        f, fc = material.yield_function(T), material.yield_function(cT)
        assert fc == pytest.approx(c ** material.yield_degree * f, rel=1e-11)
        A = np.array(material.flow_direction_polynomial(T), dtype=float)
        Ac = np.array(material.flow_direction_polynomial(cT), dtype=float)
        np.testing.assert_allclose(Ac, c ** material.flow_polynomial_degree * A, rtol=1e-11,
                                   atol=1e-14 * np.abs(Ac).max())
