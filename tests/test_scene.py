"""Scene schema: defaults, validation messages naming the key, --set overrides."""

import pytest

from fem_hopper.errors import InputError
from fem_hopper.scene import load_scene, scene_from_dict


def test_defaults_fill_every_table():
    scene = scene_from_dict({})
    assert scene["hopper"]["shape"] == "cone"
    assert scene["material"]["model"] == "mn"
    assert scene.method == "auto"
    assert scene.probes() == [(0.0, 0.0)]
    assert scene.is_vertical_cone


def test_overrides_are_typed():
    scene = scene_from_dict({"material": {"mu_w": 0.3}},
                            ["material.mu_w=0.25", "hopper.shape=pnorm", "hopper.p=8"])
    assert scene.mu_w == 0.25
    assert scene["hopper"]["shape"] == "pnorm"
    assert scene["hopper"]["p"] == 8.0 and isinstance(scene["hopper"]["p"], float)
    assert not scene.is_vertical_cone


@pytest.mark.parametrize("raw, overrides, key", [
    ({"hopper": {"theta_w_deg": 95}}, [], "hopper.theta_w_deg"),
    ({"hopper": {"shape": "banana"}}, [], "hopper.shape"),
    ({"material": {"mu_w": -0.1}}, [], "material.mu_w"),
    ({"material": {"model": "vm", "delta_deg": 60}}, [], "material.delta_deg"),
    ({"material": {"colour": "red"}}, [], "material.colour"),
    ({"nonsense": {}}, [], "nonsense"),
    ({}, ["solver.method=magic"], "solver.method"),
    ({}, ["output.probes=[[0, 0, 1]]"], "output.probes"),
    ({}, ["material.mu_w"], "material.mu_w"),
    ({"hopper": {"theta_w_deg": "thirty"}}, [], "hopper.theta_w_deg"),
])
def test_bad_values_name_the_key(raw, overrides, key):
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        scene_from_dict(raw, overrides)


def test_load_scene_file(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[hopper]\nshape = "pnorm"\np = 20\n[material]\nmodel = "vm"\n'
                    '[output]\nprobes = [[0.0, 0.0], [0.2, 0.1]]\n')
    scene = load_scene(path)
    assert scene.material().name == "vm"
    assert scene.shape().p == 20
    assert scene.probes() == [(0.0, 0.0), (0.2, 0.1)]
    with pytest.raises(InputError, match="not found"):
        load_scene(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[hopper\n")
    with pytest.raises(InputError, match="TOML"):
        load_scene(tmp_path / "bad.toml")


def test_gravity_of_tilted_scene():
    import numpy as np
    g = scene_from_dict({"hopper": {"tilt_deg": 90 - 1e-9}}).gravity()
    assert np.allclose(g, [-1, 0, 0], atol=1e-8)
    assert np.allclose(scene_from_dict({}).gravity(), [0, 0, -1])


def test_mu_instead_of_delta():
    import math
    scene = scene_from_dict({"material": {"mu": 0.42}})
    assert math.isclose(scene["material"]["delta_deg"], math.degrees(math.atan(0.42)))
    assert math.isclose(scene.material().mu, 0.42)
    with pytest.raises(InputError, match="material.mu"):
        scene_from_dict({"material": {"mu": 0.42, "delta_deg": 30}})
    with pytest.raises(InputError, match="material.mu"):
        scene_from_dict({"material": {"mu": -0.1}})


def test_output_defaults_depend_on_table_presence():
    full = scene_from_dict({})
    assert full["output"]["fields"] and full["output"]["figures"] and full["output"]["wall"]
    lean = scene_from_dict({"output": {"probes": [[0.0, 0.0]]}})
    assert not (lean["output"]["fields"] or lean["output"]["figures"] or lean["output"]["wall"])


def test_outline_scene(tmp_path):
    import math
    import os
    import shutil

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    shutil.copy(os.path.join(root, "meshes", "square.dxf"), tmp_path / "square.dxf")
    shutil.copy(os.path.join(root, "meshes", "l_shape.dxf"), tmp_path / "l_shape.dxf")
    path = tmp_path / "s.toml"
    path.write_text('[hopper]\nshape = "outline"\nfile = "square.dxf"\nunits = "mm"\nheight = 500\n')
    scene = load_scene(path)            # the drawing is found beside the scene file
    shape = scene.shape()
    assert shape.rotation_order == 4 and shape.mirror
    assert math.isclose(shape.rho(0.0), 0.4, rel_tol=1e-12)
    assert math.isclose(scene.outline().area(), 0.64, rel_tol=1e-12)
    l_scene = load_scene(path, ['hopper.file="l_shape.dxf"'])
    assert not l_scene.is_star_shaped()
    with pytest.raises(InputError, match="star-shaped"):
        l_scene.shape()
    with pytest.raises(InputError, match="hopper.units"):
        scene_from_dict({"hopper": {"shape": "outline", "file": "square.dxf"}})
