"""Each demo runs at its small (CI) size and writes a non-trivial figure."""

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_demo(script, out, *args):
    env = dict(os.environ, FEM_HOPPER_QUIET="1", MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "demos", script), "--out", str(out), *args],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    return proc.stdout


def assert_figure(path):
    import matplotlib.image as mpimg

    assert path.exists(), path
    img = mpimg.imread(path)
    # a blank or single-colour canvas has no spread; a plot has lines, text and colour maps
    assert img.shape[0] > 300 and img[..., :3].std() > 0.05


def test_radial_profiles(tmp_path):
    out = run_demo("radial_profiles.py", tmp_path)
    assert_figure(tmp_path / "fig1_radial.png")
    assert "0.21809923" in out and "0.26766486" in out  # P(0), both laws


@pytest.mark.parametrize("script, figure, extra", [
    ("flow_figure.py", "flow.png", ["--hopper", "square"]),
    ("flow_figure.py", "flow.png", ["--hopper", "nozzle"]),
    ("wall_stress.py", "fig4_wall_stress.png", []),
    ("tilted_cone.py", "fig6_tilted_cone.png", []),
    ("python_api.py", "api_profile.png", []),
    ("hopper_volume.py", "hopper_volume.png", [])])
def test_flow_demos(tmp_path, script, figure, extra):
    run_demo(script, tmp_path, "--small", *extra)
    assert_figure(tmp_path / figure)


def test_mass_flow_chart(tmp_path):
    out = run_demo("mass_flow_chart.py", tmp_path, "--small")
    assert_figure(tmp_path / "chart.png")
    assert (tmp_path / "chart.csv").exists() and (tmp_path / "chart.json").exists()
    assert "0.50000" in out and "0.57735" in out  # von Mises sin(delta), Matsuoka-Nakai tan(delta)


def test_open_with_pyvista(tmp_path):
    env = dict(os.environ, FEM_HOPPER_QUIET="1", PYTHONPATH=ROOT)
    proc = subprocess.run([sys.executable, "-m", "fem_hopper", "run", "demos/cone_mn.toml", "--out",
                           str(tmp_path), "--set", "output.fields=true"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = subprocess.run([sys.executable, "demos/open_with_pyvista.py", str(tmp_path)], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "agrees with the VTU file: True" in out.stdout
    assert_figure(tmp_path / "pyvista_P.png")
