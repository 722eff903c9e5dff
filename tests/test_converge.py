"""``fem-hopper converge``: the study's rates against theory, its reference, its files.

The cone (CI size): the FE P2 ladder's stress rate is the ``k = 2`` of
docs/equations.md section 8.2 within 0.2, the spectral ladder (from the generic guess,
so it really solves) decays geometrically, and the radial reference is more accurate
than every level.  The square: both methods run and every file is written.  The
L-shape (not star-shaped, a re-entrant corner): FE only, measured with the planar
quadrature against the FE level one finer than the ladder, and the study says where
that reference is not clearly more accurate than its finest level.
"""

import csv
import io
import json
import os
import sys

import pytest

import numpy as np

from fem_hopper import progress
from fem_hopper.errors import InputError
from fem_hopper.scene import scene_from_dict
from fem_hopper.study import converge_scene
from fem_hopper.study.files import write_study

from test_cli import ROOT, assert_clean_failure, run_cli

CONE = {"hopper": {"shape": "cone", "theta_w_deg": 30.0},
        "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.3},
        "output": {"probes": [[0.0, 0.0]]}}


@pytest.fixture(scope="module")
def cone_study():
    progress.set_quiet(True)
    # the meshes of docs/equations.md section 8.2's cone table: h halved from 0.1, the
    # curvature sizing (24 points at h = 0.1) with it
    return converge_scene(scene_from_dict(CONE), degrees=(2,), levels=3, fe_coarsest=0.1,
                          fe_ratio=2.0, fe_curvature_h=0.1, quiet=True)


def _rate(study, method, quantity, degree=None):
    return next(r for r in study["rates"]
                if (r["method"], r["degree"], r["quantity"]) == (method, degree, quantity))


def test_cone_reference_is_radial_and_more_accurate_than_every_level(cone_study):
    ref = cone_study["reference"]
    assert ref["kind"] == "radial"
    assert max(ref["estimate"][q] for q in ("P", "v", "wall_max", "flow_rate")) < 1e-10
    assert ref["doubtful"] == {}
    for r in cone_study["rows"]:
        for q in ("P", "v", "wall_max"):
            assert ref["estimate"][q] < 0.3 * r["errors"][q]


def test_cone_fe_stress_rate_matches_theory(cone_study):
    rows = [r for r in cone_study["rows"] if r["method"] == "fe"]
    assert [r["resolution"] for r in rows] == pytest.approx([0.1, 0.05, 0.025])
    rate = _rate(cone_study, "fe", "P", degree=2)
    # docs/equations.md 8.2: L2 rate k of the stresses; the finest pair is asymptotic
    assert rate["local_rate_h"][-1] == pytest.approx(2.0, abs=0.2)
    # the solver's own estimate is the study's error (effectivity near one on the cone)
    for r in rows:
        for q in ("P", "v"):
            assert 1 / 3 < r["estimate"][q] / r["errors"][q] < 3


def test_cone_spectral_decay_is_geometric(cone_study):
    rows = sorted((r for r in cone_study["rows"] if r["method"] == "spectral"),
                  key=lambda r: r["level"])
    assert len(rows) == 3 and all(r["newton_iterations"] > 0 for r in rows)  # really solved
    assert all(r["estimate"]["P"] is not None for r in rows)  # the finest one's too
    for q in ("P", "v", "wall_max"):
        errs = [r["errors"][q] for r in rows]
        # a fixed factor per level (3 more Chebyshev nodes): at least 10 each, within 10x
        factors = [a / b for a, b in zip(errs, errs[1:])]
        assert min(factors) > 10 and max(factors) / min(factors) < 10, (q, errs)
    assert _rate(cone_study, "spectral", "P")["factor"] > 10


def test_cone_files(cone_study, tmp_path):
    paths = write_study(cone_study, str(tmp_path), figure=False)
    md = open(paths["md"]).read()
    assert "radial collocation" in md and "fe P2" in md and "h^" in md
    rows = list(csv.DictReader(open(paths["csv"])))
    assert len(rows) == len(cone_study["rows"]) and float(rows[0]["error_P"]) > 0


def test_square_command_writes_every_file(tmp_path):
    out = tmp_path / "study"
    proc = run_cli("converge", "demos/square_mn.toml", "--out", str(out), "--degrees", "1",
                   "--levels", "2", "--coarsest", "0.3", "--spectral-start", "10", "13",
                   "--spectral-step", "2", "4", "--quiet")
    assert proc.returncode == 0, proc.stderr
    for ext in ("json", "csv", "md", "png"):
        assert (out / f"convergence.{ext}").stat().st_size > 0
    study = json.loads((out / "convergence.json").read_text())
    assert {r["method"] for r in study["rows"]} == {"fe", "spectral"}
    assert study["reference"]["kind"] == "spectral"
    for r in study["rows"]:
        assert r["dofs"] > 0 and r["seconds"] > 0 and r["newton_iterations"] is not None
        assert set(r["errors"]) == {"P", "v", "wall_max", "flow_rate"}
        assert r["estimate"]["P"] is not None
    # the spectral reference is more accurate than both levels
    assert study["reference"]["estimate"]["P"] < min(r["errors"]["P"] for r in study["rows"])


@pytest.mark.parametrize("args, words", [
    (["--levels", "1"], ["--levels"]),
    (["--degrees", "5"], ["--degrees"]),
    (["--methods", "radial"], ["--methods"]),
    (["--budget", "-1"], ["--budget"]),
    (["--spectral-start", "10", "12"], ["--spectral-start"]),
])
def test_bad_options(args, words):
    proc = run_cli("converge", os.path.join(ROOT, "demos", "cone_mn.toml"), "--out", "/tmp/x", *args)
    assert_clean_failure(proc, *words)


def test_budget_stops_a_ladder_before_the_next_level():
    progress.set_quiet(True)
    study = converge_scene(scene_from_dict(CONE), methods=("spectral",), levels=3, budget=1e-6,
                           quiet=True)
    # the first level has no prediction and runs; the others are predicted past the budget
    assert len(study["rows"]) == 1
    assert len(study["skipped"]) == 1 and "--budget" in study["skipped"][0]["reason"]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("tty, quiet, shown", [(False, False, False), (True, True, False),
                                               (True, False, True)])
def test_progress_has_one_channel_silent_off_a_terminal(monkeypatch, tty, quiet, shown):
    from fem_hopper.study.bar import StudyProgress

    err = _Terminal() if tty else io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    bar = StudyProgress(quiet)
    bar.start("fe P1 h=0.1", 3.0)
    bar.finish(1.0)
    bar.note("reference spectral (13, 25)")
    bar.close()
    assert ("reference spectral (13, 25)" in err.getvalue()) == shown, err.getvalue()
    assert (err.getvalue() != "") == shown


# mu_w = 0.1: at 0.3 the far arm stagnates and the finer reference's estimate cannot be
# computed (tests/test_fe_outline.py), so the study would fall back to Richardson
L_SHAPE = {"hopper": {"shape": "outline", "file": "meshes/l_shape.dxf", "units": "mm", "height": 500},
           "material": {"model": "mn", "delta_deg": 30.0, "mu_w": 0.1},
           "output": {"probes": [[0.0, 0.0]]}}


def test_planar_quadrature_integrates_over_the_l_shape():
    from fem_hopper.study.quadrature import planar_quadrature

    outline = scene_from_dict(L_SHAPE, base_dir=ROOT).outline()
    X, Y, w = planar_quadrature(outline)
    # the polygon (-0.8..0.2) x (-0.2..0.2) and (-0.8..-0.4) x (0.2..0.8): area 0.64,
    # int x^2 y^2 = 0.026012444...; degree-4 rule on straight triangles: exact
    assert w.sum() == pytest.approx(0.64, rel=1e-12)
    exact = (0.2**3 + 0.8**3) / 3 * 2 * 0.2**3 / 3 + (0.8**3 - 0.4**3) / 3 * (0.8**3 - 0.2**3) / 3
    assert np.sum(w * X**2 * Y**2) == pytest.approx(exact, rel=1e-10)
    assert np.all(w > 0) and np.all(outline.contains(X, Y))


def test_reference_flag_follows_its_estimate():
    from fem_hopper.study.reference import MARGIN, clearly_better

    rows = [{"errors": {"P": 1e-3, "v": 1e-4}}, {"errors": {"P": 1e-4, "v": 2e-5}}]
    flagged = clearly_better({"P": 0.5 * MARGIN * 1e-4, "v": 2 * MARGIN * 2e-5}, rows, ("P", "v"))
    assert flagged == {"v": (2 * MARGIN * 2e-5, 2e-5)}
    # no estimate of its own error: nothing says the reference is better
    assert clearly_better({"P": None, "v": 0.0}, rows, ("P", "v")) == {"P": (None, 1e-4)}


@pytest.fixture(scope="module")
def l_shape_study():
    progress.set_quiet(True)
    return converge_scene(scene_from_dict(L_SHAPE, base_dir=ROOT), degrees=(1,), levels=2,
                          fe_coarsest=0.2, fe_ratio=2.0, fe_curvature_h=0.2, quiet=True)


def test_l_shape_study_has_an_fe_reference_with_its_own_estimate(l_shape_study, tmp_path):
    study = l_shape_study
    assert study["methods"] == ["fe"]  # no spectral ladder on a section that is not star-shaped
    ref = study["reference"]
    assert ref["kind"] == "fe" and "h=0.05" in ref["description"]  # finer than the ladder's 0.1
    assert [r["resolution"] for r in study["rows"]] == pytest.approx([0.2, 0.1])
    for r in study["rows"]:
        for q in ("P", "v", "flow_rate"):
            assert 0 < r["errors"][q] < 1
    # the flag is exactly "estimate missing or above MARGIN x the smallest error"
    from fem_hopper.study.reference import MARGIN

    for q in study["quantities"]:
        e_ref = ref["estimate"][q]
        smallest = min(r["errors"][q] for r in study["rows"])
        assert (q in ref["doubtful"]) == (e_ref is None or e_ref > MARGIN * smallest), q
    # a P1 reference one level finer is not clearly better than its ladder here, and says so
    assert {"P", "v"} <= set(ref["doubtful"])
    md = open(write_study(study, str(tmp_path), figure=False)["md"]).read()
    assert f"its own estimated error: P {ref['estimate']['P']:.2e}" in md
    assert "not clearly more accurate than the finest level in P" in md


def test_spectral_is_refused_on_a_section_that_is_not_star_shaped():
    with pytest.raises(InputError, match="spectral does not apply"):
        converge_scene(scene_from_dict(L_SHAPE, base_dir=ROOT), methods=("spectral",), quiet=True)


def test_richardson_recovers_an_exact_power_law():
    from fem_hopper.study.reference import richardson

    w = np.array([0.5, 0.25, 0.25])
    exact = {"P": np.array([1.0, 2.0, 3.0]), "v": np.ones((3, 3)), "wall_max": 2.0, "flow_rate": 0.5}
    h, ratio, rate = 0.1, 2.0, 2

    def level(hh):
        return {k: x + 0.3 * hh**rate * (1 + 0 * np.asarray(x)) for k, x in exact.items()}

    fine = level(h / ratio)
    samples, estimate = richardson(level(h), fine, ratio, rate, w)
    for k in exact:
        assert np.allclose(samples[k], exact[k], rtol=1e-12, atol=1e-14)
    # its estimate is the size of the correction: the fine level's error here
    from fem_hopper.spectral.accuracy import sample_differences

    true = sample_differences(fine, exact, w)
    for q in ("P", "v", "wall_max", "flow_rate"):
        assert estimate[q] == pytest.approx(true[q], rel=1e-10)


def test_failed_fe_reference_falls_back_to_richardson(monkeypatch):
    from fem_hopper.errors import ConvergenceError
    from fem_hopper.study import reference

    def fail(*args, **kwargs):
        raise ConvergenceError("fe: the P2 solve of the error estimate did not converge")

    monkeypatch.setattr(reference, "solve_reference", fail)
    progress.set_quiet(True)
    study = converge_scene(scene_from_dict(L_SHAPE, base_dir=ROOT), degrees=(1,), levels=2,
                           fe_coarsest=0.2, fe_ratio=2.0, fe_curvature_h=0.2, quiet=True)
    ref = study["reference"]
    assert ref["kind"] == "richardson"
    assert "Richardson" in ref["description"] and "did not converge" in ref["description"]
    fine = max(study["rows"], key=lambda r: r["level"])
    for q in ("P", "v"):
        # the fine level's error against the extrapolation is the correction, which is
        # the extrapolation's own estimate: never "clearly more accurate"
        assert fine["errors"][q] == pytest.approx(ref["estimate"][q], rel=1e-6)
        assert q in ref["doubtful"]  # so the study says the reference is not clearly better


def test_doubtful_text_names_a_missing_estimate():
    from fem_hopper.study.files import doubtful_text

    ref = {"description": "fe P3 h=0.025"}
    missing = doubtful_text(ref, "flow_rate", {"reference_estimate": None, "smallest_error": 1e-6})
    assert "no estimate of its own error" in missing and "1.00e-06" in missing
    above = doubtful_text(ref, "P", {"reference_estimate": 2e-6, "smallest_error": 1e-6})
    assert "not clearly more accurate than the finest level in P" in above and "2.00e-06" in above
