"""Results folders of FE solves: mesh fields with psi (star-shaped), and non-star outlines."""

import json
import os

import h5py
import numpy as np
import pytest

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
    # psi = 0 on the wall (the ray integration starts there): the mesh's boundary nodes,
    # found from the written triangles (edges used once), carry psi = 0 up to the chord
    # error of the polar sampling grid psi is interpolated from (2.4e-4 of max |psi| here)
    with h5py.File(tmp_path / "fields_mn.h5") as h5:
        tri = h5["mesh/topology"][...]
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    unique, count = np.unique(edges, axis=0, return_counts=True)
    boundary = np.unique(unique[count == 1])
    assert len(boundary) >= 16
    assert np.abs(psi[boundary]).max() <= 1e-3 * np.abs(psi).max()


def test_non_star_outline_results(tmp_path):
    # mu_w = 0.1: at the default 0.3 the L-shape's far arm stagnates and its error
    # estimate cannot be computed (tests/test_fe_outline.py); here its results are the point
    scene = scene_from_dict({"hopper": {"shape": "outline", "file": "meshes/l_shape.dxf",
                                        "units": "mm", "height": 500},
                             "material": {"mu_w": 0.1},
                             "fe": {"degree": 2, "mesh_size": 0.1, "target_error": 0}}, base_dir=ROOT)
    assert not scene.is_star_shaped()
    solutions, files = run_scene(scene, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["method"] == "fe"
    assert summary["wall"]["min"] > 0
    with h5py.File(tmp_path / "fields_mn.h5") as h5:
        assert "psi" not in h5["fields"] and "P" in h5["fields"]
        pts, tri = h5["mesh/geometry"][...], h5["mesh/topology"][...]
        v3 = h5["fields/v"][...][:, 2]
    # the summary's discharge against the written field, integrated on its linear
    # sub-triangulation (second order in the sub-cell size: not exact, independent)
    a, b, c = (pts[tri[:, i], :2] for i in range(3))
    area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    Q_written = -np.sum(area * v3[tri].mean(axis=1))
    assert summary["flow_rate"] == pytest.approx(Q_written, rel=5e-3)
    assert (tmp_path / "flow.png").stat().st_size > 10000
