"""The exact wall normal of the FE wall conditions (``fem_hopper/fem/wall_normal.py``):
its nearest-point projection, which outlines get it, and what it buys: a P4 wall stress
more accurate than P3's at the p = 20 square's corners, so that the P3 estimate of the
peak wall stress (P3 against its P4 companion) is honest there."""

import logging

import numpy as np
import pytest

from fem_hopper.geometry.fillet import round_corners
from fem_hopper.geometry.nearest import nearest_normals
from fem_hopper.geometry.outline import polygon_outline
from fem_hopper.geometry.outline_shape import piece_edges, wall_points_at
from fem_hopper.geometry.shapes import Cone, Nozzle, PNorm

logging.getLogger("ffcx").setLevel(logging.WARNING)
logging.getLogger("UFL").setLevel(logging.WARNING)

THETA_W, MU_W, DELTA = 30.0, 0.3, 30.0
GRAVITY = np.array([0.0, 0.0, -1.0])


def test_nearest_normal_of_points_off_a_circle_is_radial():
    outline = Cone(THETA_W).planar_outline()
    phi = np.linspace(0.0, 2 * np.pi, 97)
    for r in (1 - 1e-4, 1.0, 1 + 1e-4):
        radius = r * np.tan(np.radians(THETA_W))
        nX, nY, dist = nearest_normals(outline, radius * np.cos(phi), radius * np.sin(phi))
        assert np.max(np.hypot(nX - np.cos(phi), nY - np.sin(phi))) <= 1e-12
        assert np.allclose(dist, abs(r - 1) * np.tan(np.radians(THETA_W)), rtol=1e-6, atol=1e-14)


@pytest.mark.parametrize("shape", [PNorm(THETA_W, 20), Nozzle(THETA_W)], ids=["pnorm20", "nozzle"])
def test_nearest_normal_of_points_off_a_curved_wall_is_the_wall_normal(shape):
    """A point moved off the wall along the normal projects back onto the point it left."""
    s = np.linspace(0.0, piece_edges(shape)[-1], 1001, endpoint=False)
    X, Y, nX, nY, _ = wall_points_at(shape, s)
    for offset in (0.0, 1e-5, -1e-5):
        mX, mY, dist = nearest_normals(shape.planar_outline(), X + offset * nX, Y + offset * nY)
        assert np.max(np.hypot(mX - nX, mY - nY)) <= 1e-8
        assert np.max(np.abs(dist - abs(offset))) <= 1e-10


def test_smooth_curved_outlines_get_the_exact_normal_and_corners_keep_the_facet_normal():
    from fem_hopper.fem.wall_normal import uses_exact_normal

    square = polygon_outline([[1, 1], [-1, 1], [-1, -1], [1, -1]])
    assert uses_exact_normal(Cone(THETA_W).planar_outline())
    assert uses_exact_normal(PNorm(THETA_W, 20).planar_outline())
    assert uses_exact_normal(Nozzle(THETA_W).planar_outline())  # C1: curvature jumps only
    assert not uses_exact_normal(square)  # straight facets: their normal is exact
    assert uses_exact_normal(round_corners(square, 0.2))  # tangent arcs at the corners


# -- the FE wall stress on the p = 20 square (dolfinx) ---------------------------------------------

_REFERENCES = {}


def _reference(law):
    """The spectral solution at (30, 81): its wall peak is within 1e-7 of (38, 121)'s."""
    from fem_hopper.materials import make_material
    from fem_hopper.spectral import solve_spectral

    if law not in _REFERENCES:
        _REFERENCES[law] = solve_spectral(PNorm(THETA_W, 20), make_material(law, DELTA), MU_W, GRAVITY,
                                          n_theta=30, n_phi=81, estimate=False)
    return _REFERENCES[law]


def _corner_rms(solution, reference, shape):
    """RMS of the s_N error over the azimuths within 5 deg of the corners, relative to the
    reference peak."""
    from fem_hopper import post

    sN, sN_ref = (post.sample_wall(f, shape, n=2048) for f in (solution, reference))
    corner = np.abs(np.degrees(np.arctan2(sN["Y"], sN["X"])) % 90.0 - 45.0) <= 5.0
    peak = post.peak_wall_normal_stress(reference, shape)["value"]
    return float(np.sqrt(np.mean((sN["normal_stress"] - sN_ref["normal_stress"])[corner] ** 2)) / peak)


def _corner_errors(exact_normal, monkeypatch):
    pytest.importorskip("dolfinx")
    from fem_hopper.fem import solve_fe, wall_normal
    from fem_hopper.fem.symmetry import choose_reduction
    from fem_hopper.geometry.mesh import build_mesh
    from fem_hopper.materials import make_material

    if not exact_normal:
        monkeypatch.setattr(wall_normal, "uses_exact_normal", lambda outline: False)
    shape = PNorm(THETA_W, 20)
    outline = shape.planar_outline()
    sector = choose_reduction(outline, GRAVITY, "auto").sector
    mesh_data = build_mesh(outline, mesh_size=0.05, order=3, curvature_points=24, sector=sector)
    return [_corner_rms(solve_fe(shape, make_material("vm", DELTA), MU_W, degree=k, mesh_data=mesh_data,
                                 symmetry="auto", estimate=False), _reference("vm"), shape)
            for k in (3, 4)]


def test_exact_normal_makes_p4_wall_stress_better_than_p3_at_the_corners(monkeypatch):
    """VM, h = 0.05, cubic geometry: with the exact normal P4's corner error is a tenth
    of P3's (measured 4.0e-6 against 3.9e-5); with the facet normal P4 was the worse
    (5.4e-4 against 5.6e-5), which is what made the P3 estimate of the peak dishonest."""
    p3, p4 = _corner_errors(True, monkeypatch)
    assert p4 <= 0.2 * p3 and p3 <= 1e-4


def test_facet_normal_leaves_p4_wall_stress_worse_than_p3_at_the_corners(monkeypatch):
    """The mechanism the exact normal removes (the test above's contrast)."""
    p3, p4 = _corner_errors(False, monkeypatch)
    assert p4 >= 3 * p3


@pytest.mark.parametrize("law", ["vm", "mn"])
def test_peak_wall_stress_estimate_is_honest_on_the_square(law):
    """The default adaptive run's estimate of its peak wall stress error against the true
    error (the spectral peak): within [1/3, 3] (measured 0.99 VM, 0.98 MN; with the
    facet normal 0.50 and 0.34, bench/results/wall_normal.md)."""
    pytest.importorskip("dolfinx")
    from fem_hopper import post
    from fem_hopper.fem import solve_fe
    from fem_hopper.materials import make_material

    shape = PNorm(THETA_W, 20)
    sol = solve_fe(shape, make_material(law, DELTA), MU_W, symmetry="auto", target_error=1e-4,
                   wall_target_error=1e-3)
    peak, peak_ref = (post.peak_wall_normal_stress(s, shape)["value"] for s in (sol, _reference(law)))
    true = abs(peak / peak_ref - 1)
    estimate = sol.info["accuracy"]["wall_max"]
    assert sol.info["accuracy"]["resolved"] and true <= 1e-3
    assert 1 / 3 <= estimate / true <= 3, (estimate, true)
