"""The compiled-form cache serves every run after set-up (issue 9, item 5).

FFCx compiles a form once per signature (``ufl.Form.signature()``, the cache key), so
"nothing left to compile" is checked on the signatures ``compat.form`` is asked for: a
solve with other scene numbers, and a full adaptive run after ``fem_hopper.warmup``,
must ask for no signature that was not compiled before.  The timings themselves are
measured by ``bench/bench_cold_start.py`` (no timing assertions here).
"""

import math

import pytest

pytest.importorskip("dolfinx")

from fem_hopper import compat  # noqa: E402
from fem_hopper.fem import solve_fe  # noqa: E402
from fem_hopper.geometry.shapes import PNorm  # noqa: E402
from fem_hopper.materials import make_material  # noqa: E402


@pytest.fixture
def signatures(monkeypatch):
    """``(call stack in fem_hopper, signature)`` of every form compiled through
    ``compat.form``, in order."""
    import traceback

    seen = []
    original = compat.form

    def recording(ufl_form, *args, **kwargs):
        stack = tuple(f"{f.filename}:{f.lineno}" for f in traceback.extract_stack()
                      if "fem_hopper" in f.filename and "tests" not in f.filename)
        seen.append((stack, ufl_form.signature()))
        return original(ufl_form, *args, **kwargs)

    monkeypatch.setattr(compat, "form", recording)
    return seen


@pytest.mark.parametrize("model", ["vm", "mn"])
def test_scene_numbers_do_not_change_the_compiled_forms(signatures, model):
    """Wall friction, friction angle and tilt are Constants in the forms (and the error
    indicator's norms): where the second solve compiles a form from the same place as
    the first (Newton may take another path, e.g. Gauss-Newton steps in the estimate's
    solve), it is the same form."""
    solve_fe(PNorm(30.0, 8), make_material(model, 30.0), 0.2, degree=1, mesh_size=0.2)
    first = {}
    for stack, sig in signatures:
        first.setdefault(stack, set()).add(sig)
    signatures.clear()
    tilt = math.radians(3.0)
    solve_fe(PNorm(30.0, 8), make_material(model, 33.0), 0.25, degree=1, mesh_size=0.2,
             gravity=(math.sin(tilt), 0.0, -math.cos(tilt)))
    common = [(stack, sig) for stack, sig in signatures if stack in first]
    assert len(common) >= 15  # every problem, check and estimate form
    assert all(sig in first[stack] for stack, sig in common)


def test_warm_up_covers_the_adaptive_run(signatures, tmp_path):
    """One coarse single-mesh run (``fem_hopper.warmup``, what ``make setup`` does for the
    demo) compiles every form of the scene's full adaptive run and its output files."""
    from fem_hopper import cli
    from fem_hopper.warmup import warm_up

    scene = tmp_path / "square.toml"
    scene.write_text('[hopper]\nshape = "pnorm"\np = 8\ntheta_w_deg = 30.0\n'
                     '[material]\nmodel = "mn"\ndelta_deg = 30.0\nmu_w = 0.3\n'
                     # a target two refinements away and a small budget: a few cycles,
                     # ending short of the target (accepted: max_error); the budget allows for the
                     # quarter sector (the p-norm square's corner inside the wall, twice the
                     # eighth's area)
                     '[solver]\nmethod = "fe"\nmax_error = 1.0\n'
                     '[fe]\ndegree = 1\nmesh_size = 0.3\n'
                     'target_error = 0.1\nwall_target_error = 0.2\nmax_dofs = 12000\n'
                     '[output]\nfields = true\nfigures = false\n'
                     'compare_models = false\n')
    status, _ = warm_up(scene)
    assert status == 0
    warmed = {sig for _, sig in signatures}
    signatures.clear()
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    import json

    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert len(summary["info"]["cycles"]) >= 2  # the adaptive loop did run
    assert signatures and {sig for _, sig in signatures} <= warmed


@pytest.mark.slow
def test_study_warm_up_covers_the_study(signatures, tmp_path):
    """``fem_hopper.warmup``'s study step (two coarse FE levels) compiles every form of a
    finer ``fem-hopper converge`` of the scene: P1 and P2 on the cubic shared geometry,
    the P4 estimate, the study's samples."""
    from fem_hopper import cli
    from fem_hopper.warmup import warm_up_study

    scene = tmp_path / "square.toml"
    scene.write_text('[hopper]\nshape = "pnorm"\np = 8\ntheta_w_deg = 30.0\n'
                     '[material]\nmodel = "mn"\ndelta_deg = 30.0\nmu_w = 0.3\n')
    status, _ = warm_up_study(scene)
    assert status == 0
    warmed = {sig for _, sig in signatures}
    signatures.clear()
    assert cli.main(["converge", str(scene), "--out", str(tmp_path / "out"), "--quiet",
                     "--methods", "fe", "--levels", "2", "--coarsest", "0.25"]) == 0
    assert signatures and {sig for _, sig in signatures} <= warmed
