"""``mpirun -n 2`` gives the serial finite-element answer (to 1e-10).

Also under MPI: a probe just outside the curved mesh is evaluated by exactly one rank
(its nearest cell), and ``output_points`` gathers the same sub-triangulation.

The parallel run solves a cone scene (Matsuoka-Nakai, P2) in a subprocess on two ranks
(MUMPS distributed, evaluation collective) and prints probe values from rank 0; the
serial solve in this process must agree.
"""

import json
import math
import textwrap

import numpy as np
import pytest

pytest.importorskip("dolfinx")

from fem_hopper.fem import solve_fe  # noqa: E402
from fem_hopper.geometry.shapes import Cone  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402

_R_OUT = math.tan(math.radians(30.0)) + 1e-3  # just outside the curved mesh: nearest-cell evaluation
PROBES = [[0.0, 0.0], [0.2, 0.1], [-0.3, 0.2], [0.1, -0.4], [0.5, 0.0],
          [_R_OUT * math.cos(0.3), _R_OUT * math.sin(0.3)]]
CASE = dict(degree=2, mesh_size=0.1)


@pytest.mark.mpi
@pytest.mark.parametrize("linear_solver", ["mumps"])
def test_two_ranks_match_serial(tmp_path, linear_solver, mpirun):
    script = tmp_path / "fe_par.py"
    script.write_text(textwrap.dedent(f"""
        import json, logging
        logging.disable(logging.INFO)
        import numpy as np
        from fem_hopper.fem import solve_fe
        from fem_hopper.geometry.shapes import Cone
        from fem_hopper.materials import make_material
        sol = solve_fe(Cone(30.0), make_material("mn", 30.0), 0.3, linear_solver={linear_solver!r},
                       **{CASE!r})
        pts = np.array({PROBES!r})
        f = sol.evaluate(pts[:, 0], pts[:, 1])
        X, Y, tri = sol.output_points()
        P = np.trace(sol.evaluate(X, Y)["T"], axis1=1, axis2=2) / 3
        if sol.comm.rank == 0:
            print("RESULT", json.dumps(dict(T=f["T"].tolist(), v=f["v"].tolist(), L=f["L"].tolist(),
                                            ranks=sol.info["ranks"], dofs=sol.info["dofs"],
                                            X=X.tolist(), Y=Y.tolist(), tri=tri.tolist(),
                                            P=P.tolist())))
    """))
    proc = mpirun([script], timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    assert len(lines) == 1, proc.stdout[-2000:]
    par = json.loads(lines[0][len("RESULT"):])
    serial = solve_fe(Cone(30.0), make_material("mn", 30.0), 0.3, linear_solver=linear_solver, **CASE)
    pts = np.array(PROBES)
    f = serial.evaluate(pts[:, 0], pts[:, 1])
    assert par["ranks"] == 2 and par["dofs"] == serial.info["dofs"]
    assert np.max(np.abs(np.array(par["T"]) - f["T"])) <= 1e-10
    assert np.max(np.abs(np.array(par["v"]) - f["v"])) <= 1e-10
    assert np.max(np.abs(np.array(par["L"]) - f["L"]) / np.abs(f["L"])) <= 1e-10
    # the point outside the mesh is evaluated once (not summed over ranks), as in serial
    from fem_hopper import compat

    out = np.array([PROBES[-1] + [0.0]])
    assert compat.owned_colliding_cells(serial.mesh, serial._tree, out)[0] < 0
    # the output mesh is gathered in the serial numbering; the fields agree on it
    X, Y, tri = serial.output_points()
    def canonical(t):  # the cells come rank by rank: compare the sets of triangles
        t = np.sort(np.asarray(t), axis=1)
        return t[np.lexsort(t.T[::-1])]

    assert np.array_equal(canonical(par["tri"]), canonical(tri))
    assert np.max(np.abs(np.array(par["X"]) - X)) + np.max(np.abs(np.array(par["Y"]) - Y)) == 0
    P = np.trace(serial.evaluate(X, Y)["T"], axis1=1, axis2=2) / 3
    assert np.max(np.abs(np.array(par["P"]) - P)) <= 1e-10


@pytest.mark.mpi
def test_coarse_curved_cells_read_on_two_ranks(tmp_path, mpirun):
    """The coarse-curved-cell evaluation (``tests/test_fe_outline.py``: points whose
    first cell's pull-back diverges are retried cell by cell) on two ranks: collective,
    and the same linear field reproduced as in serial."""
    script = tmp_path / "curved_par.py"
    script.write_text(textwrap.dedent("""
        import json, logging, sys
        logging.disable(logging.INFO)
        sys.path.insert(0, "tests")
        from mpi4py import MPI
        from test_fe_outline import linear_field_errors
        out = linear_field_errors()
        if MPI.COMM_WORLD.rank == 0:
            print("RESULT", json.dumps(out))
    """))
    proc = mpirun([script], timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    assert len(lines) == 1, proc.stdout[-2000:]
    inside, anywhere, scale = json.loads(lines[0][len("RESULT"):])
    assert inside < 1e-10 and anywhere < 1e-4 * scale
