"""FE against the spectral reference on the oblong nozzle (issue 4): 1e-3 at the default
resolution, and closer than at a coarse resolution."""

import os

import pytest

from fem_hopper.compare import compare_solutions
from fem_hopper.scene import load_scene
from fem_hopper.solve import solve

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROBES = [[0.0, 0.0], [0.4, 0.0], [-0.3, 0.0], [0.2, 0.3], [0.5, 0.1], [-0.4, 0.2]]


@pytest.fixture(scope="module")
def reference():
    # (22, 57) is accurate to ~1e-4 in P on the nozzle (bench/results/spectral.md)
    scene = load_scene(os.path.join(ROOT, "demos", "nozzle.toml"),
                       ["spectral.n_theta=22", "spectral.n_phi=57"])
    return scene, solve(scene, "spectral")


def _worst(scene, ref, overrides):
    # one mesh each: this test is about the resolution ladder, not the adaptive loop
    fe = solve(load_scene(os.path.join(ROOT, "demos", "nozzle.toml"),
                          overrides + ["fe.target_error=0"]), "fe")
    d = compare_solutions(ref, fe, scene.shape(), PROBES)
    return max(p["P_rel"] for p in d["probes"]), max(p["v_diff"] for p in d["probes"])


def test_nozzle_matches_spectral_and_improves(reference):
    scene, ref = reference
    coarse_P, coarse_v = _worst(scene, ref, ["fe.degree=2", "fe.mesh_size=0.1"])
    fine_P, fine_v = _worst(scene, ref, [])  # the default resolution
    assert fine_P < 1e-3 and fine_v < 1e-3
    assert fine_P < 0.5 * coarse_P and fine_v < 0.5 * coarse_v
