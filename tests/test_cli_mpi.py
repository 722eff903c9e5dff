"""`mpirun -n 2 fem-hopper run` writes the same complete results folder as a serial run."""

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


ARGS = ["run", "demos/square_mn.toml", "--method", "fe", "--set", "fe.degree=2",
        "--set", "fe.mesh_size=0.15", "--set", "output.compare_models=false", "--quiet",
        "--set", "fe.target_error=0"]


@pytest.mark.mpi
def test_parallel_run_matches_serial(tmp_path, mpirun):
    serial = subprocess.run([sys.executable, "-m", "fem_hopper", *ARGS, "--out", str(tmp_path / "s")],
                            cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert serial.returncode == 0, serial.stderr
    par = mpirun(["-m", "fem_hopper", *ARGS, "--out", tmp_path / "p"])
    assert par.returncode == 0, par.stderr[-3000:]
    s = json.loads((tmp_path / "s" / "summary.json").read_text())
    p = json.loads((tmp_path / "p" / "summary.json").read_text())
    for a, b in zip(s["probes"], p["probes"]):
        assert b["P"] == pytest.approx(a["P"], abs=1e-10)
        assert b["v"] == pytest.approx(a["v"], abs=1e-10)
    assert p["flow_rate"] == pytest.approx(s["flow_rate"], abs=1e-10)
    assert p["wall"]["max"] == pytest.approx(s["wall"]["max"], abs=1e-10)
    for name in ("fields_mn.xdmf", "fields_mn.h5", "flow.png", "wall.png", "wall_mn.csv"):
        assert (tmp_path / "p" / name).exists()


@pytest.mark.mpi
def test_parallel_iterative_solver_matches_direct(tmp_path, mpirun):
    base = ["run", "demos/cone_mn.toml", "--method", "fe", "--set", "fe.degree=2",
            "--set", "fe.mesh_size=0.1", "--quiet", "--set", "fe.target_error=0"]
    out = {}
    for solver in ("mumps", "iterative"):
        proc = mpirun(["-m", "fem_hopper", *base, "--set", f'fe.linear_solver="{solver}"',
                       "--out", tmp_path / solver])
        assert proc.returncode == 0, proc.stderr[-3000:]
        out[solver] = json.loads((tmp_path / solver / "summary.json").read_text())
    for a, b in zip(out["mumps"]["probes"], out["iterative"]["probes"]):
        assert b["P"] == pytest.approx(a["P"], abs=1e-8)
        assert b["v"] == pytest.approx(a["v"], abs=1e-8)
