"""Results folders of FE solves: mesh fields with psi (star-shaped), and non-star outlines."""

import json
import os

import h5py
import numpy as np

from fem_hopper.run import run_scene
from fem_hopper.scene import scene_from_dict

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_square_fields_on_the_mesh_carry_psi(tmp_path):
    scene = scene_from_dict({"hopper": {"shape": "pnorm", "p": 4}, "solver": {"method": "fe"},
                             "fe": {"degree": 2, "mesh_size": 0.15, "target_error": 0}})
    solutions, files = run_scene(scene, tmp_path)
    assert {"fields_mn.xdmf", "flow.png", "wall.png", "summary.json"} <= set(files)
    with h5py.File(tmp_path / "fields_mn.h5") as h5:
        pts, P, psi = h5["mesh/geometry"][...], h5["fields/P"][...], h5["fields/psi"][...]
    ref = solutions["mn"].evaluate(pts[:, 0], pts[:, 1])
    assert np.allclose(P, np.trace(ref["T"], axis1=1, axis2=2) / 3, atol=1e-12)
    # four circulation cells: psi changes sign, is small against the axial flux, zero at the wall
    assert psi.min() < 0 < psi.max() and np.abs(psi).max() < 1e-2
    r = np.hypot(pts[:, 0], pts[:, 1])
    wall = r > 0.98 * np.max(r)
    assert np.abs(psi[wall]).max() < 0.2 * np.abs(psi).max()


def test_non_star_outline_results(tmp_path):
    scene = scene_from_dict({"hopper": {"shape": "outline", "file": "meshes/l_shape.dxf",
                                        "units": "mm", "height": 500},
                             "fe": {"degree": 2, "mesh_size": 0.1, "target_error": 0}}, base_dir=ROOT)
    assert not scene.is_star_shaped()
    solutions, files = run_scene(scene, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["method"] == "fe"
    assert summary["flow_rate"] == solutions["mn"].info["flow_rate"] > 0
    assert summary["wall"]["min"] > 0
    with h5py.File(tmp_path / "fields_mn.h5") as h5:
        assert "psi" not in h5["fields"] and "P" in h5["fields"]
    assert (tmp_path / "flow.png").stat().st_size > 10000
