"""The Python API: fem_hopper.solve / load_scene / run_scene, Solution methods, quiet."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import fem_hopper

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONE = os.path.join(ROOT, "demos", "cone_mn.toml")


def test_import_is_light_and_exports_the_api():
    code = ("import sys, fem_hopper; heavy = [m for m in ('numpy', 'scipy', 'matplotlib', "
            "'dolfinx', 'gmsh') if m in sys.modules]; print(heavy, sorted(fem_hopper.__all__))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=ROOT), check=True).stdout
    assert out.startswith("[]")
    for name in ("solve", "load_scene", "run_scene", "Solution", "__version__"):
        assert name in out
    assert fem_hopper.Solution is __import__("fem_hopper.solution").solution.Solution


def test_solve_accepts_a_path_a_dict_and_a_scene():
    by_path = fem_hopper.solve(CONE)
    scene = fem_hopper.load_scene(CONE)
    by_scene = fem_hopper.solve(scene)
    by_dict = fem_hopper.solve({"hopper": {"shape": "cone", "theta_w_deg": 30.0},
                                "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3}})
    points = [(0.0, 0.0), (0.2, 0.1)]
    ref = by_path.probes(points)
    assert by_path.method == "radial" and by_path.scene["material"]["model"] == "mn"
    for other in (by_scene, by_dict):
        assert np.allclose([p["P"] for p in other.probes(points)], [p["P"] for p in ref], rtol=1e-12)
    assert ref[0]["P"] == pytest.approx(0.2676648570, abs=1e-9)  # README's P(0), MN
    # mean_stress and evaluate agree with the probes
    P = by_path.mean_stress(np.array([0.2]), np.array([0.1]))
    assert P[0] == pytest.approx(ref[1]["P"], rel=1e-14)
    f = by_path.evaluate(np.array([0.2]), np.array([0.1]))
    assert np.allclose(f["v"][0], ref[1]["v"]) and f["T"].shape == (1, 3, 3)
    # overrides as with --set, on a path or on a Scene
    for source in (CONE, scene):
        vm = fem_hopper.solve(source, overrides=['material.model="vm"'])
        assert vm.probes([(0, 0)])[0]["P"] == pytest.approx(0.2180992293, abs=1e-9)
        assert vm.scene.data == fem_hopper.load_scene(CONE, ['material.model="vm"']).data


def test_wall_and_write(tmp_path):
    sol = fem_hopper.solve(CONE, overrides=["output.wall=true"])
    wall = sol.wall(n=32)
    # a cone: the wall normal stress is the same all round
    assert wall["normal_stress"].shape == (32,) and np.ptp(wall["normal_stress"]) < 1e-10
    files = sol.write(tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "summary.json" in files and "wall_mn.vtp" in files
    assert summary["schema_version"] == 1 and summary["fem_hopper_version"] == fem_hopper.__version__
    assert summary["wall"]["max"] == pytest.approx(wall["normal_stress"].max(), rel=1e-9)


def test_run_scene(tmp_path):
    solutions, files = fem_hopper.run_scene(CONE, tmp_path, overrides=["output.compare_models=true"])
    assert set(solutions) == {"mn", "vm"} and "summary.json" in files


def test_bad_input_is_an_input_error():
    with pytest.raises(fem_hopper.InputError, match="scene"):
        fem_hopper.solve(42)
    with pytest.raises(fem_hopper.InputError, match="hopper.shape"):
        fem_hopper.solve({"hopper": {"shape": "hexagon"}})
    with pytest.raises(fem_hopper.InputError, match="not found"):
        fem_hopper.solve(os.path.join(ROOT, "no_such_scene.toml"))


def test_quiet_is_honoured_from_python(capfd):
    scene = {"hopper": {"shape": "cone", "theta_w_deg": 30.0}, "output": {"fields": True}}
    import tempfile

    with tempfile.TemporaryDirectory() as out:
        fem_hopper.run_scene({**scene, "solver": {"quiet": False}}, out, quiet=None)
        loud = capfd.readouterr()
        fem_hopper.run_scene({**scene, "solver": {"quiet": True}}, out)
        silent = capfd.readouterr()
    assert "[fem-hopper]" in loud.err and loud.out == ""
    assert silent.err == "" and silent.out == ""


def test_missing_dependency_is_one_line(monkeypatch):
    from fem_hopper import _dependencies

    assert _dependencies.missing(["numpy", "no_such_module_xyz"]) == ["no_such_module_xyz"]
    monkeypatch.setitem(_dependencies.REQUIRED, "no_such_module_xyz", "python3-xyz")
    with pytest.raises(ImportError) as info:
        _dependencies.check_dependencies()
    assert "\n" not in str(info.value) and "python3-xyz" in str(info.value)


def test_wall_extremes_in_kpa(tmp_path):
    sol = fem_hopper.solve(CONE, overrides=["output.wall=true", "units.bulk_density=1600",
                                            "units.height=2"])
    sol.write(tmp_path)
    wall = json.loads((tmp_path / "summary.json").read_text())["wall"]
    kpa = 1600 * 9.81 * 2 / 1e3
    for key in ("min", "max", "shear_max"):
        assert wall[f"{key}_kpa"] == pytest.approx(wall[key] * kpa, rel=1e-12)
