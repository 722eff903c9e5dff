"""The command line: JSON shapes of the contract, exit status 2 with one-line reasons."""

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_cli(*args, cwd=ROOT):
    env = dict(os.environ, PYTHONPATH=ROOT, FEM_HOPPER_QUIET="1")
    return subprocess.run([sys.executable, "-m", "fem_hopper", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def assert_clean_failure(proc, *words):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("fem-hopper: error:")
    assert "Traceback" not in proc.stderr
    for w in words:
        assert w in lines[0], lines[0]


def test_help():
    proc = run_cli("--help")
    assert proc.returncode == 0 and "radial" in proc.stdout and "run" in proc.stdout
    for cmd, options in (("radial", ("--model", "--delta", "--theta-w", "--mu-w", "--json")),
                         ("compare", ("--methods", "SCENE.toml"))):
        proc = run_cli(cmd, "--help")
        assert proc.returncode == 0
        assert all(o in proc.stdout for o in options), proc.stdout


def test_run_help_lists_every_scene_key():
    """`run --help` is generated from the scene schema: every table.key is there."""
    from fem_hopper.scene import schema

    proc = run_cli("run", "--help")
    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())  # argparse wraps the epilog
    missing = [f"{t}.{k}" for t, opts in schema().items() for k in opts if f"{t}.{k} =" not in text]
    assert not missing, missing


def test_radial_json_shape():
    proc = run_cli("radial", "--model", "mn", "--delta", "30", "--theta-w", "30", "--mu-w", "0.3",
                   "--points", "11", "--json", "-")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    for key in ("model", "delta_deg", "theta_w_deg", "mu_w", "theta", "T_rr", "T_rt", "T_tt",
                "T_pp", "P", "V_r", "V_z", "solve_seconds"):
        assert key in data
    assert len(data["theta"]) == 11 and data["theta"][0] == 0.0
    assert data["theta"][-1] == pytest.approx(0.5235987755982988)
    assert data["V_r"][0] == pytest.approx(-1.0)
    assert data["P"][0] == pytest.approx(0.2676648570, abs=1e-9)


@pytest.mark.parametrize("args, words", [
    (["radial", "--model", "vm", "--delta", "60", "--theta-w", "30", "--mu-w", "0.3"], ["60"]),
    (["radial", "--model", "mn", "--delta", "30", "--theta-w", "30", "--mu-w", "-0.1"], ["mu"]),
    (["radial", "--model", "mn", "--delta", "30", "--theta-w", "95", "--mu-w", "0.3"], ["theta"]),
    (["radial", "--model", "mn", "--delta", "nan", "--theta-w", "30", "--mu-w", "0.3"], ["delta"]),
    (["radial", "--model", "mn", "--delta", "30", "--theta-w", "30", "--mu-w", "5"], ["mu_w"]),
    (["radial", "--model", "mn"], ["required"]),
])
def test_radial_bad_input(args, words):
    assert_clean_failure(run_cli(*args), *words)


def test_run_radial_scene(tmp_path):
    scene = tmp_path / "cone.toml"
    scene.write_text('[hopper]\nshape = "cone"\ntheta_w_deg = 30\n[material]\nmodel = "vm"\n'
                     'delta_deg = 30\nmu_w = 0.3\n[output]\nprobes = [[0.0, 0.0], [0.2, 0.1]]\n')
    out = tmp_path / "out"
    proc = run_cli("run", str(scene), "--out", str(out), "--set", "material.model=mn")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "radial"
    assert summary["scene"]["material"]["model"] == "mn"
    p0 = summary["probes"][0]
    assert p0["P"] == pytest.approx(0.2676648570, abs=1e-9)
    assert p0["v"][2] == pytest.approx(-1.0, abs=1e-12)
    assert len(p0["T"]) == 3 and all(len(row) == 3 for row in p0["T"])
    assert (out / "summary.txt").exists()
    assert not (out / "flow.png").exists()  # not asked for


@pytest.mark.parametrize("scene_text, extra, words", [
    ('[hopper]\nshape = "cone"\ntheta_w_deg = 100\n', [], ["hopper.theta_w_deg"]),
    ('[material]\nmodel = "vm"\ndelta_deg = 65\n', [], ["delta"]),
    ('[material]\nmu_w = -0.2\n', [], ["material.mu_w"]),
    ('[hopper]\ncolour = "red"\n', [], ["hopper.colour"]),
    ('[hopper]\nshape = "pnorm"\n', ["--method", "radial"], ["hopper.shape"]),
    ('', ["--set", "material.mu_w=3.0"], ["mu_w"]),
    ('', ["--set", "nonsense"], ["--set"]),
])
def test_run_bad_scene(tmp_path, scene_text, extra, words):
    scene = tmp_path / "s.toml"
    scene.write_text(scene_text)
    out = tmp_path / "out"
    proc = run_cli("run", str(scene), "--out", str(out), *extra)
    assert_clean_failure(proc, *words)
    assert not (out / "summary.json").exists()


def test_failed_run_removes_stale_summary(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    scene = tmp_path / "s.toml"
    scene.write_text('[material]\nmu_w = 3.0\n')
    assert_clean_failure(run_cli("run", str(scene), "--out", str(out)))
    assert not (out / "summary.json").exists()


def test_outline_command(tmp_path):
    png = tmp_path / "o.png"
    proc = run_cli("outline", "meshes/chamfered_square.dxf", "--units", "mm", "--height", "500",
                   "--png", str(png), "--json", "-")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert len(data["corners"]) == 8
    assert data["symmetry"]["rotation_order"] == 4
    assert png.stat().st_size > 10000
    assert_clean_failure(run_cli("outline", "meshes/transition_wall.step", "--units", "mm",
                                 "--png", str(png)), "not self-similar")
    assert_clean_failure(run_cli("outline", "meshes/square.dxf", "--png", str(png)), "--units")


def test_compare_command(tmp_path):
    proc = run_cli("compare", "demos/cone_mn.toml", "--methods", "radial", "spectral",
                   "--set", "spectral.n_theta=16", "--json", "-")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["reference"] == "radial" and data["method"] == "spectral"
    assert set(data["seconds"]) == {"radial", "spectral"}
    d = data["differences"]
    assert d["P_max"] < 1e-8 and d["v_max"] < 1e-7  # the two agree to ~1e-10 at n = 16
    assert len(d["probes"]) == 3 and all(p["P_rel"] < 1e-8 for p in d["probes"])
    coarse = json.loads(run_cli("compare", "demos/cone_mn.toml", "--methods", "radial", "spectral",
                                "--set", "spectral.n_theta=6", "--json", "-").stdout)
    assert coarse["differences"]["P_max"] > 10 * d["P_max"]  # the norms see the error
