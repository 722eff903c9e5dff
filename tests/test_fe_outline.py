"""Finite elements on CAD outlines: the drawn cone, the square pyramid in three formats,
and the non-star-shaped L-shape (FE only).

Files: ``meshes/README.md`` (millimetres, the section 500 mm above the apex).
"""

import logging
import math
import os

import numpy as np
import pytest

pytest.importorskip("dolfinx")

from fem_hopper.errors import ConvergenceError  # noqa: E402
from fem_hopper.fem import solve_fe, solve_scene  # noqa: E402
from fem_hopper.geometry.shapes import Cone  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402
from fem_hopper.radial import solve_radial  # noqa: E402
from fem_hopper.scene import scene_from_dict  # noqa: E402

logging.getLogger("ffcx").setLevel(logging.WARNING)
logging.getLogger("UFL").setLevel(logging.WARNING)

DELTA, MU_W = 30.0, 0.3
PROBES = np.array([[0.0, 0.0], [0.2, 0.1], [-0.3, 0.2], [0.1, -0.35]])
_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _outline_scene(name, mu_w=MU_W, corner_radius=None, **fe):
    hopper = {"shape": "outline", "file": f"meshes/{name}", "units": "mm", "height": 500}
    if corner_radius is not None:
        hopper["corner_radius"] = corner_radius
    return scene_from_dict({
        "hopper": hopper,
        "material": {"model": "mn", "delta_deg": DELTA, "mu_w": mu_w},
        "solver": {"method": "fe"}, "fe": {"target_error": 0, **fe}}, base_dir=_ROOT)


def _P(f):
    return np.trace(f["T"], axis1=-2, axis2=-1) / 3


def test_circle_dxf_is_the_cone():
    """circle.dxf (radius 500 tan 30 mm at 500 mm): at the default P3, h = 0.06 the radial
    solution to 1e-4 in P and v; at P2, h = 0.1 the same discrete solution as Cone(30)
    (identical meshes: the outline's exact arc is the cone's wall)."""
    mat = make_material("mn", DELTA)
    radial = solve_radial(mat, math.radians(30.0), MU_W)
    e = radial.evaluate(PROBES[:, 0], PROBES[:, 1])
    sol = solve_scene(_outline_scene("circle.dxf"))
    f = sol.evaluate(PROBES[:, 0], PROBES[:, 1])
    assert np.max(np.abs(_P(f) / _P(e) - 1)) <= 1e-4
    assert np.max(np.abs(f["v"] - e["v"])) <= 1e-4
    assert not sol.info["continuation"]  # the drawn circle gets the exact radial guess
    assert sol.info["symmetry"]["order"] == 2  # the scene default: the half plane
    coarse = solve_scene(_outline_scene("circle.dxf", degree=2, mesh_size=0.1, symmetry="none"))
    cone = solve_fe(Cone(30.0), mat, MU_W, degree=2, mesh_size=0.1)
    a, b = coarse.evaluate(PROBES[:, 0], PROBES[:, 1]), cone.evaluate(PROBES[:, 0], PROBES[:, 1])
    assert np.max(np.abs(a["T"] - b["T"])) <= 1e-10 and np.max(np.abs(a["v"] - b["v"])) <= 1e-10
    # and the coarse error is 10x the default one: the check above is not vacuous
    assert np.max(np.abs(_P(a) / _P(e) - 1)) > 10 * np.max(np.abs(_P(f) / _P(e) - 1))


def test_square_pyramid_in_three_formats():
    """square.dxf / .csv / .step: the same outline, mesh and solution (to 1e-10).

    The four 90 degree corners: Newton converges with the corners refined
    (``fe.corner_size``); the velocity there runs along the corner's ray (zero
    secondary speed, it is tangent to both walls) while the mean stress grows toward
    the corner as the corner mesh is refined (a weak stress singularity); the interior
    probes converge: P2 (h = 0.1, corner 0.02) is within its own error estimate of
    P3 (h = 0.06, corner 0.01) at the interior probes.
    Unreduced (symmetry = "none"): the P2 eighth sector is 1% off at the axis, the
    sector's corner (``test_fe.py`` covers the reduction).
    """
    kw = dict(degree=2, mesh_size=0.1, corner_size=0.02, symmetry="none")
    sols = {ext: solve_scene(_outline_scene(f"square.{ext}", **kw))
            for ext in ("dxf", "csv", "step")}
    vals = {k: s.evaluate(PROBES[:, 0], PROBES[:, 1]) for k, s in sols.items()}
    for ext in ("csv", "step"):
        assert sols[ext].info["dofs"] == sols["dxf"].info["dofs"]
        assert np.max(np.abs(vals[ext]["T"] - vals["dxf"]["T"])) <= 1e-10
        assert np.max(np.abs(vals[ext]["v"] - vals["dxf"]["v"])) <= 1e-10
    fine = solve_scene(_outline_scene("square.dxf", degree=3, mesh_size=0.06, corner_size=0.01,
                                      symmetry="none"))
    f = fine.evaluate(PROBES[:, 0], PROBES[:, 1])
    # the interior probes of the coarse solution are within its own estimated (relative L2)
    # error of the fine one: the estimate is not optimistic there
    acc = sols["dxf"].info["accuracy"]
    assert np.max(np.abs(_P(vals["dxf"]) / _P(f) - 1)) <= acc["P"]
    assert np.max(np.abs(vals["dxf"]["v"] - f["v"])) <= acc["v"] * np.max(np.abs(f["v"]))
    # at the corner (0.4, 0.4): flow along the corner ray, stress rising toward it
    d = np.array([0.05, 0.01, 0.002])
    X = Y = 0.4 - d / math.sqrt(2)
    c = fine.evaluate(X, Y)
    secondary = np.hypot(c["v"][:, 0] - X * c["v"][:, 2], c["v"][:, 1] - Y * c["v"][:, 2])
    assert secondary[-1] < 1e-3 < secondary[0]
    assert np.all(np.diff(_P(c)) > 0)
    for sol in (sols["dxf"], fine):
        assert sol.info["checks"]["min_stress_eigenvalue"] > 0 and sol.info["checks"]["min_L"] > 0


def test_l_shape_is_refused_where_its_far_arm_stagnates():
    """l_shape.dxf (not star-shaped, one re-entrant corner; FE only).  At mu_w = 0.3 the
    arm far from the axis (half-angles to 48.5 degrees) carries almost no flow: with plain
    L2 wall terms Newton converged to a state whose plastic multiplier fell with
    refinement (this test's earlier version asserted it), approached only by a
    near-rigid (dead) zone.  With the wall residuals
    weighted by 1/h (fem/forms.py) the P3 companion of the error estimate does not
    converge from that state, and the run refuses, naming the estimate.  At mu_w = 0.1
    the same mesh gives a physical state whose estimate says how far from resolved it is,
    with the far arm flowing much slower than the axis."""
    with pytest.raises(ConvergenceError, match="error estimate did not converge"):
        solve_scene(_outline_scene("l_shape.dxf", degree=2, mesh_size=0.1))
    low = solve_scene(_outline_scene("l_shape.dxf", mu_w=0.1, degree=2, mesh_size=0.1))
    checks, acc = low.info["checks"], low.info["accuracy"]
    assert checks["min_stress_eigenvalue"] > 0 and checks["min_L"] > 0
    assert checks["friction_sign_violation"] < 1e-3
    assert not acc["resolved"] and 0.01 < acc["P"] < 1 and 0.01 < acc["v"] < 1
    v = low.evaluate(np.array([-0.6, 0.0]), np.array([0.6, 0.0]))["v"][:, 2]
    assert v[1] < 0 and 0 < v[0] / v[1] < 0.5  # measured 0.24


def test_rounded_chamfers_meet_the_target_the_sharp_ones_cannot():
    """With wall friction the FE solutions do not converge at the chamfered square's 135
    degree corners (off its mirror lines): at P2 its estimate stalls near 6e-3 under refinement
    (``bench/bench_corner_fillet.py``).  Rounded with ``hopper.corner_radius = 10`` mm
    (``geometry/fillet.py``) the adaptive run meets 3e-3 in P and v and 3e-2 in the wall
    peak (measured: 2 cycles, P 1.6e-3, wall max 2.9e-2), deforming everywhere."""
    sol = solve_scene(_outline_scene("chamfered_square.dxf", corner_radius=10.0, degree=2, target_error=3e-3,
                                     wall_target_error=3e-2, max_dofs=30000))
    acc, checks = sol.info["accuracy"], sol.info["checks"]
    assert acc["resolved"] and acc["P"] <= 3e-3 and acc["v"] <= 3e-3 and acc["wall_max"] <= 3e-2
    assert checks["min_L_over_mean_L"] > 0.5 and checks["friction_sign_violation"] < 1e-3
    assert sol.info["symmetry"]["order"] == 8  # the rounded outline keeps its mirror group


def test_sharp_chamfers_do_not_converge_but_their_estimate_stays_honest():
    """A user's outline with sharp corners (the chamfered square, 135 degrees, mu_w = 0.3):
    against a finer, higher-degree solution (P3 on h = 0.015) the P2 error of P does not
    fall from h = 0.06 to 0.03 (measured 1.03e-2, 9.2e-3: the corners do not converge,
    ``geometry/fillet.py``), and the stated estimate stays within a factor 3 of it
    (measured effectivity P 0.58, 0.81; v 1.23, 0.76)."""
    def solve(h, degree):
        return solve_scene(_outline_scene("chamfered_square.dxf", degree=degree, mesh_size=h))

    reference = solve(0.015, 3)
    errors = []
    for h in (0.06, 0.03):
        sol = solve(h, 2)
        e_P, e_v = sol.errors_against(reference.evaluate)
        acc = sol.info["accuracy"]
        assert 1 / 3 <= acc["P"] / e_P <= 3 and 1 / 3 <= acc["v"] / e_v <= 3
        errors.append(e_P)
    assert errors[1] > 0.7 * errors[0] and errors[1] > 5e-3  # a P2 rate would give 0.25x


def linear_field_errors():
    """``(max error inside the outline, max error anywhere, max value)`` of a linear field
    on the rounded L-shape's h = 0.2 P2 mesh read at the nodes of its P3-geometry mesh
    (collective: every rank gets the same numbers)."""
    import dolfinx

    from fem_hopper import compat
    from fem_hopper.fem import forms
    from fem_hopper.fem.shared_mesh import fixed_mesh
    from fem_hopper.fem.solution import FESolution

    scene = _outline_scene("l_shape.dxf", mu_w=0.1, corner_radius=10.0, mesh_size=0.2)
    coarse, other = fixed_mesh(scene, 2), fixed_mesh(scene, 3)
    V = compat.function_space(coarse.mesh, compat.lagrange_element(coarse.mesh, 2, shape=(forms.N_FIELDS,)))
    u = dolfinx.fem.Function(V)
    weights = np.arange(1.0, forms.N_FIELDS + 1.0)
    u.interpolate(lambda x: weights[:, None] * (1.0 + 2.0 * x[0] - 3.0 * x[1])[None, :])
    field = FESolution(scene.material(), u, coarse, scene.section().planar_outline(), {})
    W = compat.function_space(other.mesh, compat.lagrange_element(other.mesh, 3, shape=(forms.N_FIELDS,)))
    comm = other.mesh.comm
    x = np.concatenate(comm.allgather(W.tabulate_dof_coordinates()[:, :2]))
    values = field.nodal_columns(x, tolerance=np.inf)
    expected = weights[None, :] * (1.0 + 2.0 * x[:, 0] - 3.0 * x[:, 1])[:, None]
    inside = np.asarray(scene.section().planar_outline().contains(x[:, 0], x[:, 1]), dtype=bool)
    error = np.abs(values - expected)
    return float(error[inside].max()), float(error.max()), float(np.abs(expected).max())


def test_a_field_on_coarse_curved_cells_is_read_anywhere_in_them():
    """The rounded L-shape on a coarse mesh (h = 0.2: its 10 mm fillets make strongly
    curved P2 cells) read at the nodes of the P3-geometry mesh of the same outline, as
    the next degree's guess is: the first cell found for some nodes holds them only on
    its nodes' convex hull and its pull-back diverges (dolfinx raised), another cell
    holding them, or the point moved a little toward a cell's midpoint, gives the
    value.  A linear field is reproduced exactly inside the outline
    (``tests/test_fe_mpi.py`` reads it on two ranks)."""
    inside, anywhere, scale = linear_field_errors()
    assert inside < 1e-10
    # wall nodes outside the coarse cells are read a hundredth of the way toward a
    # cell's midpoint at most: the linear field moves by its gradient times that.
    assert anywhere < 1e-4 * scale  # measured 2e-7 of it
