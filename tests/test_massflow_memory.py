"""Memory of the 2-D mass-flow limits: bounded by the estimate, and refused beyond the limit.

An MN rectangle chart once grew to 20 GB and was killed: petsc4py did not free the
PETSc objects of a discarded MUMPS factorisation, so every Newton step's factorisation
stayed resident.  These tests check that factorisations are freed, that a whole MN 2:1
rectangle point (factored by MUMPS) peaks below the estimate of
:mod:`fem_hopper.massflow.memory`, and that a chart whose grids exceed
``chart.max_memory_gb`` is refused in one line (exit 2) before any solve.
"""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from fem_hopper.errors import InputError
from fem_hopper.massflow.branch import SpectralBranch
from fem_hopper.massflow.chart import compute_chart
from fem_hopper.massflow.memory import estimate_bytes
from fem_hopper.massflow.sections import parse_section
from fem_hopper.materials import make_material
from fem_hopper.spectral import linear

needs_mumps = pytest.mark.skipif(not linear.mumps_available(), reason="petsc4py without MUMPS")


def _rss_mb():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) / 1024.0
    pytest.skip("no /proc/self/status")


@needs_mumps
def test_discarded_mumps_factorisations_are_freed():
    """Twelve factorisations of a matrix whose factors take ~50 MB leave the RSS flat."""
    n = 2000
    J = (sp.random(n, n, density=0.01, random_state=0) + 10.0 * sp.identity(n)).tocsr()
    b = np.ones(n)
    f = linear.factorize(J, backend="mumps")
    f.solve(b)
    del f
    before = _rss_mb()
    for _ in range(12):
        f = linear.factorize(J, backend="mumps")
        assert np.linalg.norm(J @ f.solve(b) - b) <= 1e-9 * np.linalg.norm(b)
    f.close()
    f.close()  # idempotent
    assert _rss_mb() - before < 100.0


_POINT = """
import json, math
from fem_hopper.massflow.branch import SpectralBranch
from fem_hopper.massflow.sections import parse_section
from fem_hopper.massflow.window import locate_mu_w
from fem_hopper.materials import make_material
from fem_hopper.spectral import linear
linear.MUMPS_MIN_UNKNOWNS = 0  # MUMPS (whose factors leaked) at this small grid too
branch = SpectralBranch(parse_section("rect:2"), make_material("mn", delta_deg=30.0), 12, 33)
lim = locate_mu_w(branch, math.radians(30.0))
# VmHWM, not ru_maxrss: Linux keeps ru_maxrss across fork and exec, so a child of a
# large pytest process would report the parent's resident set
hwm = [line for line in open("/proc/self/status") if line.startswith("VmHWM:")][0]
print(json.dumps({"value": lim.value, "criterion": lim.criterion, "solves": lim.solves,
                  "unknowns": branch._disc.unknowns, "peak_bytes": int(hwm.split()[1]) * 1024}))
"""


@needs_mumps
def test_mn_rectangle_point_runs_within_its_memory_estimate():
    """The MN 2:1 rectangle's limit at theta_w = 30 deg (grid (12, 33), ~26 solves) peaks
    below :func:`~fem_hopper.massflow.memory.estimate_bytes` (before the fix: 1.3 GB+)."""
    env = dict(os.environ, OMP_NUM_THREADS="1", FEM_HOPPER_QUIET="1")
    out = subprocess.run([sys.executable, "-c", _POINT], capture_output=True, text=True, env=env,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["criterion"].startswith("radial flow direction")
    assert 0.45 < res["value"] < 0.58  # below the MN cone's tan(30 deg)
    assert res["solves"] >= 10
    assert res["peak_bytes"] <= estimate_bytes(res["unknowns"])


def test_branch_refuses_a_grid_beyond_its_memory_limit():
    branch = SpectralBranch(parse_section("rect:4"), make_material("mn", delta_deg=30.0), 14, 41,
                            max_memory_gb=0.1)
    with pytest.raises(InputError, match=r"needs about 0\.45 GB \(2899 unknowns.*max_memory_gb = 0\.1"):
        branch.start(math.radians(30.0))
    assert branch.solves == 0


def test_chart_refuses_every_section_before_any_solve(monkeypatch):
    solved = []
    monkeypatch.setattr("fem_hopper.massflow.chart.curve", lambda *a, **k: solved.append(a) or {})
    with pytest.raises(InputError, match=r"chart: rect 4:1: the spectral grid \(14, 41\) with its richer "
                                         r"grid \(17, 53\) needs about 0\.52 GB"):
        compute_chart(["cone", "square:20", "rect:4"], ["mn"], [30.0], [30.0], max_memory_gb=0.5)
    assert not solved
    # the square's grids fit in 0.5 GB
    compute_chart(["square:20"], ["mn"], [30.0], [30.0], max_memory_gb=0.5)
    assert len(solved) == 1


@pytest.mark.parametrize("how", ["option", "scene"])
def test_cli_chart_memory_guard_is_one_line_exit_2(tmp_path, how):
    args = [sys.executable, "-m", "fem_hopper", "chart", "--out", str(tmp_path / "out"),
            "--shapes", "rect:2", "--models", "mn", "--theta-w", "30"]
    if how == "option":
        args += ["--max-memory-gb", "0.3"]
    else:
        scene = tmp_path / "chart.toml"
        scene.write_text("[chart]\nmax_memory_gb = 0.3\n")
        args.insert(4, str(scene))
    out = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fem-hopper: error: chart: rect 2:1: the spectral grid")
    assert "GB" in lines[0] and "max_memory_gb = 0.3" in lines[0]
    assert not (tmp_path / "out" / "chart.json").exists()
