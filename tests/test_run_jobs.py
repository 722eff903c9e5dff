"""``compare_models`` with ``jobs = 2``: von Mises in a spawned worker beside Matsuoka-Nakai.

The folder must be the one the serial run writes (same files, same numbers to the
rounding of the linear algebra), and a failure in the worker must reach the caller as
the same one-line error.
"""

import copy
import json

import pytest

from fem_hopper.cli import main
from fem_hopper.errors import InputError
from fem_hopper.run import _solve_side_by_side, run_scene
from fem_hopper.scene import Scene, scene_from_dict

SQUARE = {"hopper": {"shape": "pnorm", "p": 4}, "solver": {"method": "fe", "quiet": True},
          "fe": {"degree": 2, "mesh_size": 0.25, "target_error": 0},
          "output": {"compare_models": True, "fields": True, "wall": True, "figures": False,
                     "probes": [[0.0, 0.0], [0.2, 0.1]]}}


def _numbers(summary):
    """Probe values, discharge and wall extremes of both laws."""
    out = []
    for model in ("mn", "vm"):
        law = summary["models"][model]
        out += [p["P"] for p in law["probes"]] + [c for p in law["probes"] for c in p["v"]]
        out += [law["flow_rate"], law["wall"]["max"], law["wall"]["min"]]
    return out


def test_laws_side_by_side_write_the_serial_folder(tmp_path):
    scene = scene_from_dict(SQUARE)
    _, serial_files = run_scene(scene, tmp_path / "serial", jobs=1)
    solutions, files = run_scene(scene, tmp_path / "jobs", jobs=2)
    assert sorted(files) == sorted(serial_files)
    assert {"solution_vm.npz", "fields_vm.xdmf", "wall_vm.csv", "solution_mn.npz"} <= set(files)
    assert list(solutions) == ["mn"]  # von Mises' solution stayed in its worker
    serial = json.loads((tmp_path / "serial" / "summary.json").read_text())
    jobs = json.loads((tmp_path / "jobs" / "summary.json").read_text())
    # the worker runs one BLAS thread where this process may run two: rounding only
    assert _numbers(jobs) == pytest.approx(_numbers(serial), rel=1e-9, abs=1e-12)
    assert jobs["accuracy"] == serial["accuracy"] or \
        jobs["accuracy"]["P"] == pytest.approx(serial["accuracy"]["P"], rel=1e-6)
    assert list(jobs) == list(serial)  # the contract's keys, in the same order
    assert jobs["total_seconds"] > 0 and jobs["total_cpu_seconds"] > 0


def test_an_error_in_the_worker_reaches_the_caller(tmp_path):
    scene = scene_from_dict(SQUARE)
    data = copy.deepcopy(scene.with_material("vm").data)
    data["fe"]["max_dofs"] = 100  # refused before meshing: "fe.max_dofs"
    scenes = {"mn": scene, "vm": Scene(data, scene.base_dir)}
    with pytest.raises(InputError, match="max_dofs"):
        _solve_side_by_side(scenes, str(tmp_path))


def test_run_jobs_on_the_command_line(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text('[hopper]\nshape = "pnorm"\np = 4\n[solver]\nmethod = "fe"\n'
                    '[fe]\ndegree = 2\nmesh_size = 0.25\ntarget_error = 0\n'
                    '[output]\ncompare_models = true\nfigures = false\nfields = false\n')
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--jobs", "2", "--quiet"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert set(summary["models"]) == {"mn", "vm"}


def test_a_worker_that_dies_is_an_error_not_a_hang():
    """A worker process killed mid-call (here it aborts; in life, for want of memory)
    gives a one-line HopperError; its value and its own errors come back as such."""
    import math
    import os

    from fem_hopper.errors import HopperError
    from fem_hopper.workers import Worker

    with Worker(math.sqrt, (4.0,), "a square root") as worker:
        assert worker.result() == 2.0
    with Worker(scene_from_dict, ("not a table",), "a scene") as worker:
        with pytest.raises(InputError, match="expected a table of tables"):
            worker.result()
    with Worker(os.abort, (), "an abort") as worker:
        with pytest.raises(HopperError, match="an abort in a worker process ended without a result "
                                              r"\(killed by signal 6\)"):
            worker.result()


def test_limited_threads_lowers_and_restores_openblas():
    """The parent's BLAS threads while it computes beside a worker (workers.limited_threads)."""
    import ctypes

    import numpy

    from fem_hopper.workers import _loaded_libraries, limited_threads

    assert numpy.ones(2).sum() == 2.0  # numpy loads OpenBLAS
    paths = _loaded_libraries("libopenblas")
    if not paths:
        pytest.skip("numpy is not linked against OpenBLAS here")
    lib = ctypes.CDLL(paths[0])
    lib.openblas_set_num_threads(2)
    if lib.openblas_get_num_threads() < 2:
        pytest.skip("OpenBLAS runs one thread on this machine")
    with limited_threads(1):
        assert lib.openblas_get_num_threads() == 1
    assert lib.openblas_get_num_threads() == 2
