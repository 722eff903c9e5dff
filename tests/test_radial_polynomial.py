"""The compiled polynomials of the radial relations (``fem_hopper.radial.polynomial``) are
the laws' relations: values and derivatives against the nested arithmetic of
``fem_hopper.materials`` with complex-step derivatives, at random stress states."""

import numpy as np
import pytest

from fem_hopper.materials import make_material
from fem_hopper.radial.polynomial import relations_and_derivatives
from fem_hopper.radial.relations import solver_relations


def _complex_step(material, X, h=1e-30):
    F = np.array(solver_relations(material, *X))
    G = np.empty((2, 4, X.shape[1]))
    for k in range(4):
        Xc = X.astype(complex)
        Xc[k] += 1j * h
        G[:, k] = np.array(solver_relations(material, *Xc)).imag / h
    return F, G


@pytest.mark.parametrize("law, delta, calibration", [
    ("vm", 30.0, "paper"), ("vm", 55.0, "paper"), ("mn", 30.0, "paper"), ("mn", 70.0, "paper"),
    ("mn", 45.0, "triaxial")])
def test_compiled_relations_are_the_laws(law, delta, calibration):
    material = make_material(law, delta, calibration=calibration)
    rng = np.random.default_rng(7)
    X = np.abs(rng.normal(size=(4, 50))) + 0.05
    X[1] *= -0.5  # shear of either size, negative as at the wall
    F, G = relations_and_derivatives(material, X)
    F_ref, G_ref = _complex_step(material, X)
    assert F.shape == (2, 50) and G.shape == (2, 4, 50)
    for a, b in ((F, F_ref), (G, G_ref)):
        scale = np.abs(b).max(axis=-1, keepdims=True)
        assert np.all(np.abs(a - b) <= 1e-13 * scale)


def test_compiled_relations_follow_the_parameter():
    """Two friction angles of one law: each its own coefficients (the cache key)."""
    X = np.array([[0.2], [-0.1], [0.6], [0.5]])
    a = relations_and_derivatives(make_material("mn", 30.0), X)[0]
    b = relations_and_derivatives(make_material("mn", 40.0), X)[0]
    assert abs(a[1, 0] - b[1, 0]) > 1e-3 * abs(a[1, 0])
    assert np.allclose(b, _complex_step(make_material("mn", 40.0), X)[0], rtol=1e-13, atol=0)


@pytest.mark.parametrize("law", ["vm", "mn"])
def test_compiled_flow_direction_is_the_laws(law):
    from fem_hopper.radial.polynomial import flow_direction_rr
    from fem_hopper.radial.relations import reduced_tensor

    material = make_material(law, 35.0)
    X = np.abs(np.random.default_rng(3).normal(size=(4, 30))) + 0.05
    X[1] *= -0.5
    ref = material.flow_direction_polynomial(reduced_tensor(*X))[0][0]
    assert np.all(np.abs(flow_direction_rr(material, X) - ref) <= 1e-14 * np.abs(ref).max())
