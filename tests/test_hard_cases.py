"""Hard and malformed inputs of issue 10: each case a row (input, expected outcome, words).

Every row runs ``fem-hopper`` as a user would (a subprocess) at CI size and checks the
exit status, that a failure is exactly one line ``fem-hopper: error: ...`` without a
traceback, and the words the message (or a warning) must contain.  The CAD inputs that
crashed are rows of ``tests/test_outline_io.py`` (``CRASH_CASES``); one is repeated here
through the command line.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MESHES = os.path.join(ROOT, "meshes")
MPIRUN = shutil.which("mpirun.openmpi") or shutil.which("mpirun")

CONE = '[hopper]\nshape = "cone"\n[output]\nprobes = [[0.0, 0.0]]\n'
# one coarse P1 mesh, no adaptation: the cheapest FE run (the forms are cached after the first)
FE_CONE = ('[hopper]\nshape = "cone"\n[solver]\nmethod = "fe"\n'
           '[fe]\ndegree = 1\nmesh_size = 0.2\ntarget_error = 0\n[output]\nprobes = [[0.0, 0.0]]\n')
# adaptive, with a budget far too small for its target: stops at P ~ 9e-2
FE_ADAPTIVE_CONE = ('[hopper]\nshape = "cone"\n[solver]\nmethod = "fe"\n'
                    '[fe]\ndegree = 1\nmesh_size = 1\nmax_dofs = 1000\n[output]\nprobes = [[0.0, 0.0]]\n')
SQUARE = ('[hopper]\nshape = "pnorm"\np = 20\n[material]\nmodel = "vm"\nmu_w = 0.7\n'
          '[fe]\ndegree = 1\nmesh_size = 0.15\ntarget_error = 0\n[output]\nprobes = [[0.0, 0.0]]\n')

SPECTRAL_SQUARE = ('[hopper]\nshape = "pnorm"\np = 20\n[solver]\nmethod = "spectral"\n'
                   '[spectral]\nn_theta = {n_theta}\nn_phi = {n_phi}\n[output]\nprobes = [[0.0, 0.0]]\n')
PRLIMIT = shutil.which("prlimit") or "prlimit"


def run_cli(args, cwd, quiet=True, prefix=None, timeout=600):
    # one BLAS thread per process on 2 cores; Open MPI refuses root without the two flags
    env = dict(os.environ, PYTHONPATH=ROOT, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
               OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    if quiet:
        env["FEM_HOPPER_QUIET"] = "1"
    else:
        env.pop("FEM_HOPPER_QUIET", None)
    cmd = (prefix or [sys.executable, "-m", "fem_hopper"]) + list(args)
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def without_modules(*names):
    """A ``python -c`` prefix that makes ``names`` unimportable (a venv without them)."""
    block = "; ".join(f"sys.modules[{n!r}] = None" for n in names)
    return [sys.executable, "-c",
            f"import sys; {block}; from fem_hopper.cli import main; sys.exit(main(sys.argv[1:]))"]


@dataclass
class Case:
    """One row: files to write, the command line, the outcome and its words."""

    files: dict
    args: list
    status: int
    words: tuple = ()
    warnings: tuple = ()  # words of a warning line (status 0 rows)
    quiet: bool = True
    prefix: Optional[list] = None
    check: Optional[Callable] = None  # check(tmp_path, proc)
    marks: tuple = field(default_factory=tuple)


def _no_stray_tmp(tmp, proc):
    assert not [n for n in os.listdir(tmp / "dir") if n.startswith(".tmp-")]


def _no_solve(tmp, proc):
    assert "solving" not in proc.stderr, proc.stderr


def _no_newton(tmp, proc):
    assert "Newton" not in proc.stderr, proc.stderr


def _mode_follows_umask(path):
    mask = os.umask(0)
    os.umask(mask)
    assert os.stat(path).st_mode & 0o777 == 0o666 & ~mask, oct(os.stat(path).st_mode)


def _no_results(tmp, proc):
    assert not (tmp / "out" / "summary.json").exists()
    assert not (tmp / "out" / "summary.txt").exists()


def _two_models(tmp, proc):
    summary = json.loads((tmp / "out" / "summary.json").read_text())
    assert set(summary["models"]) == {"vm", "mn"}


def _rounded_summary(summary):
    assert summary["corners"] == [] and summary["pieces"] == {"line": 8, "arc": 8, "spline": 0}


def _bom(text):
    return b"\xef\xbb\xbf" + text.encode()


RADIAL = ["radial", "--theta-w", "30", "--mu-w", "0.3", "--points", "5"]

CASES = {
    # -- existence: the verified friction-angle range ----------------------------------
    "mn_delta_88_solved": Case({}, RADIAL + ["--model", "mn", "--delta", "88"], 0),
    "mn_delta_89_refused": Case({}, RADIAL + ["--model", "mn", "--delta", "89"], 2,
                                ("--delta", "88")),
    "vm_delta_60_refused": Case({}, RADIAL + ["--model", "vm", "--delta", "60"], 2, ("60",)),
    "radial_theta_w_85_refused": Case(
        {}, ["radial", "--model", "mn", "--delta", "30", "--theta-w", "85", "--mu-w", "0.3"], 2,
        ("--theta-w", "80")),
    "mn_beyond_law_bound_named": Case(  # the bound was quoted as 1 for every delta
        {}, ["radial", "--model", "mn", "--delta", "20", "--theta-w", "30", "--mu-w", "0.5",
             "--points", "5"], 2, ("mu_w = 0.5", "below 0.40715")),
    "mn_delta_88_wide_cone_near_limit": Case(  # issue 10: the false "beyond" at delta 88
        {}, ["radial", "--model", "mn", "--delta", "88", "--theta-w", "30", "--mu-w", "0.6",
             "--points", "5"], 0),
    # -- pyramidal hoppers at the wall-friction limit ----------------------------------
    "square_mu_w_0.7_fe": Case({"s.toml": SQUARE}, ["run", "s.toml", "--out", "out"], 2,
                               ("mu_w = 0.7", "wall-friction limit", "0.5")),
    "square_mu_w_0.7_spectral": Case(
        {"s.toml": SQUARE}, ["run", "s.toml", "--out", "out", "--method", "spectral"], 2,
        ("mu_w = 0.7", "wall-friction limit")),
    # beyond the square's limit (about 0.399) but below the cones' (0.5): on the eighth
    # sector the coarse solution's flow margin was negative (refused as "not a mass-flow
    # solution", checked by test_flow_margin_check_refuses_outward_flow_direction); on
    # the quarter sector (the corner inside the wall) no resolved state exists within
    # the budget: refused because its P(k+1) estimate diverges hopelessly on the first
    # mesh and on the halved one (fem/estimate.py, HOPELESS_CONTRACTION), naming mu_w and
    # the limit (before that rule: refused for its estimated error, or for a P(k+1)
    # estimate that did not converge within the budget)
    "square_beyond_its_own_limit": Case(
        {"s.toml": SQUARE.replace("mu_w = 0.7", "mu_w = 0.48").replace(
            "degree = 1\nmesh_size = 0.15\ntarget_error = 0",
            "degree = 2\nmesh_size = 0.06\ntarget_error = 0.003\nmax_dofs = 30000")},
        ["run", "s.toml", "--out", "out"], 2,
        ("not trustworthy", "material.mu_w = 0.48 is near the wall-friction limit",
         "below 0.5 at 30 deg"),
        check=_no_results),
    # -- an adaptive run far short of its target: no result (solver.max_error) --------
    "adaptive_run_far_from_target": Case(
        {"c.toml": FE_ADAPTIVE_CONE}, ["run", "c.toml", "--out", "out"], 2,
        ("solver.max_error = 0.01", "fe.max_dofs = 1000", "not a result"), check=_no_results),
    "adaptive_run_far_from_target_accepted": Case(
        {"c.toml": FE_ADAPTIVE_CONE},
        ["run", "c.toml", "--out", "out", "--set", "solver.max_error=1"], 0,
        warnings=("accuracy target", "not met", "fe.max_dofs")),
    # -- the output folder, checked before the solve ----------------------------------
    "run_jobs_negative": Case({"c.toml": CONE}, ["run", "c.toml", "--out", "out", "--jobs", "-1"], 2,
                              ("--jobs", "at least 0")),
    "out_is_a_file": Case({"c.toml": CONE, "out": "x"}, ["run", "c.toml", "--out", "out"], 2,
                          ("--out", "existing file")),
    "out_under_a_file": Case({"c.toml": CONE, "f": "x"}, ["run", "c.toml", "--out", "f/out"], 2,
                             ("--out", "is a file")),
    "chart_out_is_a_file": Case({"out": "x"}, ["chart", "--out", "out", "--shapes", "cone",
                                             "--models", "vm", "--theta-w", "20"], 2,
                                ("--out", "existing file")),  # a traceback after the chart
    "converge_out_under_a_file": Case({"c.toml": CONE, "f": "x"},
                                      ["converge", "c.toml", "--out", "f/out"], 2,
                                      ("--out", "is a file")),  # a traceback after the study
    "outline_png_under_a_file": Case(  # a NotADirectoryError traceback after the meshing
        {"f": "x"}, ["outline", os.path.join(MESHES, "square.dxf"), "--units", "mm", "--height",
                     "500", "--png", "f/o.png", "--json", "o.json"], 2, ("--png", "is an existing file")),
    "outline_png_is_a_folder": Case(  # matplotlib wrote d.png beside the folder
        {"d/keep": ""}, ["outline", os.path.join(MESHES, "square.dxf"), "--units", "mm", "--height",
                         "500", "--png", "d", "--json", "o.json"], 2, ("--png", "is a folder")),
    "outline_empty_png_no_figure": Case(  # wrote a hidden ".png"
        {}, ["outline", os.path.join(MESHES, "square.dxf"), "--units", "mm", "--height", "500",
             "--png", "", "--json", "o.json"], 0,
        check=lambda tmp, proc: sorted(os.listdir(tmp)) == ["o.json"] or pytest.fail(os.listdir(tmp))),
    "out_empty": Case({"c.toml": CONE}, ["run", "c.toml", "--out", ""], 2, ("--out", "empty")),
    # -- PETSc options ----------------------------------------------------------------
    "petsc_unknown_ksp_type": Case({"c.toml": FE_CONE},
                                   ["run", "c.toml", "--out", "out", "--petsc",
                                    "-ksp_type notakrylov"], 2, ("notakrylov", "fe.petsc_options")),
    "petsc_ilu_with_mumps": Case({"c.toml": FE_CONE},
                                 ["run", "c.toml", "--out", "out", "--petsc", "-pc_type ilu"], 2,
                                 ("ILU", "mumps", "-pc_factor_mat_solver_type")),
    "petsc_single_option": Case({"c.toml": FE_CONE},
                                ["run", "c.toml", "--out", "out", "--petsc", "-snes_monitor"], 0),
    "petsc_misspelled_reported": Case({"c.toml": FE_CONE},
                                      ["run", "c.toml", "--out", "out", "--petsc", "-snes_monitr"],
                                      0, warnings=("-snes_monitr", "not used")),
    "petsc_word_without_dash": Case({"c.toml": FE_CONE},
                                    ["run", "c.toml", "--out", "out", "--petsc", "gmres"], 2,
                                    ("fe.petsc_options", "'-'")),
    # an option that takes a value given without one: PETSc would ignore it silently
    "petsc_int_option_without_value": Case(
        {"c.toml": FE_CONE}, ["run", "c.toml", "--out", "out", "--petsc", "-snes_max_it"], 2,
        ("fe.petsc_options", "-snes_max_it needs a value", "50"), check=_no_newton),
    "petsc_factor_option_without_value": Case(  # read by MUMPS only when it factors
        {"c.toml": FE_CONE}, ["run", "c.toml", "--out", "out", "--petsc", "-mat_mumps_icntl_14"], 2,
        ("fe.petsc_options", "-mat_mumps_icntl_14 needs a value"), check=_no_newton),
    "petsc_real_option_without_value_in_scene": Case(  # -ksp_rtol: not read by preonly
        {"c.toml": FE_CONE.replace("[fe]\n", '[fe]\npetsc_options = "-snes_monitor -ksp_rtol"\n')},
        ["run", "c.toml", "--out", "out"], 2, ("fe.petsc_options", "-ksp_rtol needs a value"),
        check=_no_newton),
    "petsc_flags_and_viewers_without_value": Case(
        {"c.toml": FE_CONE},
        ["run", "c.toml", "--out", "out", "--petsc",
         "-snes_monitor -ksp_converged_reason -snes_converged_reason -ksp_view -snes_ksp_ew"], 0,
        check=lambda tmp, proc: all(w in proc.stdout for w in (
            "KSP Object", "Nonlinear fem_hopper_", "solve converged due to")) or pytest.fail(proc.stdout)),
    "newton_failure_advice": Case(
        {"c.toml": FE_CONE}, ["run", "c.toml", "--out", "out", "--petsc", "-snes_max_it 1"], 2,
        ("Newton did not converge", "fe.petsc_options", "likely cause"),
        check=lambda tmp, proc: "fe.continuation" not in proc.stderr),
    # -- scene files ------------------------------------------------------------------
    "scene_is_a_folder": Case({"d/x": ""}, ["run", "d", "--out", "out"], 2, ("d", "folder")),
    "scene_not_utf8": Case({"l.toml": b'[hopper]\nshape = "c\xf4ne"\n'},
                           ["run", "l.toml", "--out", "out"], 2, ("UTF-8", "line 2")),
    "scene_utf8_bom": Case({"b.toml": _bom(CONE)}, ["run", "b.toml", "--out", "out"], 2,
                           ("byte-order mark",)),
    "fine_mesh_refused_before_meshing": Case(
        {"c.toml": FE_CONE}, ["run", "c.toml", "--out", "out", "--set", "fe.mesh_size=1e-6"], 2,
        ("fe.mesh_size", "cells", "fe.max_dofs")),
    # a budget raised beyond the machine: the memory refuses the first mesh before meshing
    "fine_mesh_beyond_the_memory": Case(
        {"c.toml": FE_CONE}, ["run", "c.toml", "--out", "out", "--set", "fe.mesh_size=1e-5",
                              "--set", "fe.max_dofs=100000000000"], 2,
        ("fe.mesh_size", "cells", "GB of memory", "available")),
    "coarse_mesh_flagged": Case(
        {"c.toml": FE_CONE}, ["run", "c.toml", "--out", "out", "--set", "fe.mesh_size=1"], 0,
        warnings=("accuracy target", "not met")),
    # a given spectral grid was solved until the LU factorisation ran out of memory
    "spectral_grid_beyond_the_machine": Case(
        {"s.toml": SPECTRAL_SQUARE.format(n_theta=200, n_phi=401)},
        ["run", "s.toml", "--out", "out"], 2,
        ("spectral.n_theta = 200", "spectral.n_phi = 401", "GB", "use fewer nodes"),
        quiet=False, check=_no_newton),
    "spectral_grid_beyond_the_process_limit": Case(  # ulimit -v / prlimit --as is the limit
        {"s.toml": SPECTRAL_SQUARE.format(n_theta=40, n_phi=81)},
        ["run", "s.toml", "--out", "out"], 2, ("22232 unknowns", "2.5 GB this process may use"),
        quiet=False, check=_no_newton,
        prefix=[PRLIMIT, "--as=2500000000", "--", sys.executable, "-m", "fem_hopper"]),
    "radial_json_is_a_folder": Case({"dir/keep": ""}, RADIAL + ["--model", "mn", "--delta", "30",
                                                                 "--json", "dir"], 2,
                                    ("--json", "folder"), check=_no_stray_tmp),
    "run_json_is_a_folder_before_solve": Case(  # was found only after the solve
        {"c.toml": FE_CONE, "dir/keep": ""}, ["run", "c.toml", "--out", "out", "--json", "dir"], 2,
        ("--json", "folder"), quiet=False, check=_no_solve),
    "json_of_a_failed_run_not_left_stale": Case(  # the file of an earlier run was kept
        {"r.json": '{"P": "an earlier run"}'},
        ["radial", "--model", "mn", "--delta", "30", "--theta-w", "30", "--mu-w", "0.99",
         "--json", "r.json"], 2, ("mu_w = 0.99",),
        check=lambda tmp, proc: not (tmp / "r.json").exists() or pytest.fail("stale r.json")),
    "json_file_mode_follows_umask": Case(  # mkstemp's 0600 leaked into the result file
        {}, RADIAL + ["--model", "mn", "--delta", "30", "--json", "r.json"], 0,
        check=lambda tmp, proc: _mode_follows_umask(tmp / "r.json")),
    # -- missing optional modules -----------------------------------------------------
    "fe_without_dolfinx": Case({"c.toml": FE_CONE}, ["run", "c.toml", "--out", "out"], 2,
                               ("dolfinx", "make setup"),
                               prefix=without_modules("dolfinx", "ufl", "petsc4py")),
    "outline_without_gmsh": Case(
        {}, ["outline", os.path.join(MESHES, "square.csv"), "--units", "mm", "--height", "500",
             "--png", "o.png", "--json", "o.json"], 2, ("gmsh", "make setup"),
        prefix=without_modules("gmsh")),
    # a missing *required* module: was an ImportError raised while the package was
    # imported, before any handler (a traceback); the console script's own code here
    "console_script_without_numpy": Case(
        {}, RADIAL + ["--model", "mn", "--delta", "30"], 2, ("numpy", "make setup"),
        prefix=[sys.executable, "-c", "import sys; sys.modules['numpy'] = None; "
                "from fem_hopper.__main__ import entry; sys.exit(entry())"]),
    # python -S: no site-packages on sys.path (a venv without the system packages)
    "python_m_without_site_packages": Case(
        {}, RADIAL + ["--model", "mn", "--delta", "30"], 2,
        ("numpy", "scipy", "matplotlib", "make setup"), prefix=[sys.executable, "-S", "-m", "fem_hopper"]),
    # -- compare_models ---------------------------------------------------------------
    "compare_models_triaxial": Case(
        {"c.toml": CONE + 'compare_models = true\n[material]\nmodel = "mn"\n'
                          'calibration = "triaxial"\n'}, ["run", "c.toml", "--out", "out"], 0,
        check=_two_models),
    "compare_models_vm_with_triaxial": Case(
        {"c.toml": CONE + 'compare_models = true\n[material]\nmodel = "vm"\n'
                          'calibration = "triaxial"\n'}, ["run", "c.toml", "--out", "out"], 0,
        check=_two_models),
    "compare_models_second_law_first": Case(
        {"c.toml": CONE + 'compare_models = true\n[material]\nmodel = "mn"\ndelta_deg = 65\n'},
        ["run", "c.toml", "--out", "out"], 2, ("compare_models", "von Mises", "60"),
        quiet=False, check=_no_solve),
    "probe_outside_before_solve": Case(
        {"c.toml": CONE.replace("[[0.0, 0.0]]", "[[0.0, 0.0], [0.9, 0.0]]")},
        ["run", "c.toml", "--out", "out"], 2, ("output.probes", "0.9", "outside"),
        quiet=False, check=_no_solve),
    # -- keys that do not apply: warnings, and the run goes on ---------------------------
    "p_on_a_cone": Case({"c.toml": CONE.replace('shape = "cone"', 'shape = "cone"\np = 4')},
                        ["run", "c.toml", "--out", "out"], 0, warnings=("hopper.p", "cone")),
    "discharge_without_density": Case({"c.toml": CONE + "[units]\ndischarge = 5.0\n"},
                                      ["run", "c.toml", "--out", "out"], 0,
                                      warnings=("units.discharge", "bulk_density")),
    "fe_table_on_radial_run": Case({"c.toml": CONE + "[fe]\ndegree = 2\n"},
                                   ["run", "c.toml", "--out", "out"], 0,
                                   warnings=("[fe]", "radial")),
    "petsc_on_a_spectral_run": Case({"s.toml": SPECTRAL_SQUARE.format(n_theta=8, n_phi=13)},
                                    ["run", "s.toml", "--out", "out", "--petsc", "-ksp_type gmres"],
                                    0, warnings=("fe.petsc_options", "--petsc is for the fe method")),
    "max_error_on_radial_run": Case({"c.toml": CONE + "[solver]\nmax_error = 0.5\n"},
                                    ["run", "c.toml", "--out", "out"], 0,
                                    warnings=("solver.max_error", "radial")),
    "outline_off_its_apex_names_the_option": Case(  # drawn on a page: apex at its centre
        {}, ["outline", os.path.join(MESHES, "inkscape_square.svg"), "--units", "mm",
             "--height", "500", "--png", "o.png", "--json", "o.json"], 2,
        ("not strictly inside", "hopper.apex", "--apex")),
    "empty_scene": Case({"e.toml": ""}, ["run", "e.toml", "--out", "out"], 0,
                        warnings=("empty", "default")),
    "height_and_apex_with_outlet": Case(
        {"o.toml": '[hopper]\nshape = "outline"\nunits = "mm"\n'
                   f'file = "{os.path.join(MESHES, "offset_pyramid_rim.dxf")}"\n'
                   f'outlet_file = "{os.path.join(MESHES, "offset_pyramid_outlet.dxf")}"\n'
                   'z_rim = 500\nz_outlet = 150\nheight = 500\napex = [30.0, -20.0]\n'
                   '[solver]\nmethod = "fe"\n[fe]\ndegree = 1\nmesh_size = 0.2\n'
                   'target_error = 0\n[output]\nprobes = []\n'},
        ["run", "o.toml", "--out", "out"], 0, warnings=("hopper.height", "hopper.apex",
                                                        "outlet_file")),
    "corner_radius_too_large": Case(
        {"o.toml": '[hopper]\nshape = "outline"\nunits = "mm"\nheight = 500\ncorner_radius = 500\n'
                   f'file = "{os.path.join(MESHES, "chamfered_square.dxf")}"\n[solver]\n'
                   'method = "fe"\n'},
        ["run", "o.toml", "--out", "out"], 2,
        ("hopper.corner_radius = 500 mm", "too large", "102.4 mm"), check=_no_solve),
    "outline_with_corner_radius": Case(
        {}, ["outline", os.path.join(MESHES, "chamfered_square.dxf"), "--units", "mm",
             "--height", "500", "--corner-radius", "10", "--png", "", "--json", "o.json"], 0,
        check=lambda tmp, proc: _rounded_summary(json.loads((tmp / "o.json").read_text()))),
    "corner_radius_on_a_cone": Case({"c.toml": CONE.replace('"cone"\n', '"cone"\ncorner_radius = 5\n')},
                                    ["run", "c.toml", "--out", "out"], 0,
                                    warnings=("hopper.corner_radius", "outline")),
    # -- CAD (the rows of tests/test_outline_io.py CRASH_CASES, one through the CLI) -----
    "csv_spline_outline": Case({}, ["outline", os.path.join(MESHES, "square.csv"), "--units", "mm",
                                    "--height", "500", "--spline", "--png", "o.png",
                                    "--json", "o.json"], 0),
}


def _write(tmp, files):
    for name, content in files.items():
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)


def assert_outcome(proc, case):
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == case.status, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.startswith("fem-hopper: error:")]
    if case.status == 0:
        assert not lines, proc.stderr
        warnings = [ln for ln in proc.stderr.splitlines() if ln.startswith("fem-hopper: warning:")]
        for word in case.warnings:
            assert any(word in ln for ln in warnings), (word, proc.stderr)
        return
    errors = [ln for ln in proc.stderr.strip().splitlines() if not ln.startswith("[fem-hopper]")
              and not ln.startswith("fem-hopper: warning:")]
    assert len(errors) == 1 and len(lines) == 1, proc.stderr
    for word in case.words:
        assert word in lines[0], (word, lines[0])


@pytest.mark.parametrize("name", list(CASES))
def test_hard_case(tmp_path, name):
    case = CASES[name]
    _write(tmp_path, case.files)
    proc = run_cli(case.args, tmp_path, quiet=case.quiet, prefix=case.prefix)
    assert_outcome(proc, case)
    if case.check is not None:
        assert case.check(tmp_path, proc) is not False, proc.stderr


def test_dead_zone_names_mu_w_and_the_cones_limits():
    """An FE dead zone below the cones' limits (the oblong nozzle, offset 4, mu_w = 0.3:
    L < 0 at its far end, bench/results/hard_cases_sections.md) names mu_w and the limits."""
    from fem_hopper.errors import NotPhysicalError
    from fem_hopper.friction_limit import explained
    from fem_hopper.materials import make_material

    with pytest.raises(NotPhysicalError) as info:
        with explained(make_material("mn", delta_deg=30.0), 0.3, (20.0, 58.59)):
            raise NotPhysicalError("fe: plastic multiplier L not positive (min -0.000437)")
    message = str(info.value)
    # 0.49206: the 58.59 deg cone's limit (margin walk at tol 1e-6 and the radial
    # continuation at resolution 1e-6 agree to 3e-7)
    for words in ("material.mu_w = 0.3", "own wall-friction limit", "below 0.4921 at 58.6 deg",
                  "law's bound 0.5774"):
        assert words in message, (words, message)
    # explained once: an outer wrap (a nested solve) passes it unchanged
    with pytest.raises(NotPhysicalError) as again:
        with explained(make_material("mn", delta_deg=30.0), 0.3, (20.0, 58.59)):
            raise info.value
    assert str(again.value) == message


class _FakeSection:
    """A section solution whose stress is given: the flow margin test without a solve."""

    def __init__(self, model, T, accuracy=None):
        from fem_hopper.materials import make_material

        self.material = make_material(model, delta_deg=30.0)
        self._T = T
        self.info = {"accuracy": accuracy} if accuracy else {}

    def evaluate(self, X, Y):
        import numpy as np

        X = np.asarray(X, dtype=float)
        T = np.broadcast_to(self._T(X, Y), X.shape + (3, 3))
        return {"T": T, "v": np.zeros(X.shape + (3,)), "L": np.ones(X.shape)}


def _scene(text):
    from fem_hopper.scene import scene_from_dict
    import tomllib

    return scene_from_dict(tomllib.loads(text))


def test_flow_margin_check_refuses_outward_flow_direction():
    """check_mass_flow: a stress whose flow direction points outward somewhere (radial
    stress above the others, A_rr > 0) is refused naming mu_w; a converging-flow state
    (radial stress the smallest) passes with a positive margin."""
    import numpy as np

    from fem_hopper.errors import NotPhysicalError
    from fem_hopper.friction_limit import check_mass_flow

    scene = _scene('[hopper]\nshape = "pnorm"\np = 20\n[material]\nmodel = "vm"\nmu_w = 0.48\n')

    def state(radial_stress):
        def T(X, Y):
            # isotropic 1 plus radial_stress along the ray (X, Y, 1): Cartesian components
            e = np.stack([X, Y, np.ones_like(X)], axis=-1)
            e /= np.linalg.norm(e, axis=-1, keepdims=True)
            return np.eye(3) + radial_stress * e[..., :, None] * e[..., None, :]
        return T

    margin, ratio = check_mass_flow(scene, _FakeSection("vm", state(-0.5)), "fe")
    assert margin > 0.5 and ratio == 1.0
    with pytest.raises(NotPhysicalError) as info:
        check_mass_flow(scene, _FakeSection("vm", state(+0.5)), "fe")
    for words in ("fe: not a mass-flow solution", "material.mu_w = 0.48", "below 0.5 at 30 deg"):
        assert words in str(info.value), (words, str(info.value))


def test_margin_points_inside_and_up_to_the_wall():
    """margin_points (the flow-margin check's samples): every point inside the section,
    whether star-shaped (the scaled wall polygon is then not tested point by point) or
    not (the L-shape, where scaled wall points fall outside), and reaching to 0.5 % of
    the wall, where the margin falls first."""
    import numpy as np

    from fem_hopper.friction_limit import margin_points

    for text in ('[hopper]\nshape = "pnorm"\np = 20\n',
                 f'[hopper]\nshape = "outline"\nfile = "{os.path.join(MESHES, "l_shape.csv")}"\n'
                 'units = "mm"\nheight = 500.0\n'):
        outline = _scene(text).outline()
        X, Y = margin_points(outline)
        assert len(X) > 1000 and np.all(outline.contains(X, Y)), text
        wall = outline.polygon()
        near = np.min(np.hypot(X[:, None] - wall[None, :, 0], Y[:, None] - wall[None, :, 1]), axis=1)
        assert near.min() < 0.01 * outline.size, (text, near.min())


def test_accuracy_check_spares_a_given_grid():
    """check_accuracy refuses an adaptive run far off its target, not a grid the user gave."""
    from fem_hopper.errors import ConvergenceError
    from fem_hopper.solve import check_accuracy

    far = {"P": 0.05, "v": 0.002, "resolved": False, "stopped": "a budget"}
    square = '[hopper]\nshape = "pnorm"\np = 20\n'
    with pytest.raises(ConvergenceError, match="spectral.max_unknowns"):
        check_accuracy(_scene(square), _FakeSection("mn", None, far), "spectral")
    check_accuracy(_scene(square + '[spectral]\nn_theta = 12\nn_phi = 21\n'),
                   _FakeSection("mn", None, far), "spectral")
    check_accuracy(_scene(square + '[fe]\ntarget_error = 0\n'), _FakeSection("mn", None, far), "fe")
    check_accuracy(_scene(square + '[solver]\nmax_error = 0.1\n'), _FakeSection("mn", None, far), "fe")
    with pytest.raises(ConvergenceError, match="solver.max_error = 0.01"):
        check_accuracy(_scene(square), _FakeSection("mn", None, far), "fe")


def test_unwritable_out_folder(tmp_path, monkeypatch):
    """(As root every folder is writable: the permission answer is simulated.)"""
    from fem_hopper.errors import InputError
    from fem_hopper.output.folder import check_out_dir

    monkeypatch.setattr(os, "access", lambda path, mode: False)
    with pytest.raises(InputError, match="not writable"):
        check_out_dir(str(tmp_path / "out"))


def test_stale_results_never_mix(tmp_path):
    """A failed run leaves no result; a successful one leaves only its own files."""
    full = tmp_path / "full.toml"
    full.write_text('[hopper]\nshape = "cone"\n')  # no [output]: figures and wall written too
    assert run_cli(["run", "full.toml", "--out", "out"], tmp_path).returncode == 0
    assert (tmp_path / "out" / "flow.png").exists() and (tmp_path / "out" / "wall_mn.csv").exists()
    (tmp_path / "out" / "notes.txt").write_text("the user's own file")
    bad = tmp_path / "bad.toml"
    bad.write_text('[hopper]\nshape = "cone"\ntheta_w_deg = 95\n')
    assert_outcome(run_cli(["run", "bad.toml", "--out", "out"], tmp_path),
                   Case({}, [], 2, ("theta_w_deg",)))
    left = sorted(os.listdir(tmp_path / "out"))
    assert left == ["notes.txt"], left  # only what the user put there
    small = tmp_path / "small.toml"
    small.write_text(CONE)
    assert run_cli(["run", "small.toml", "--out", "out"], tmp_path).returncode == 0
    assert sorted(os.listdir(tmp_path / "out")) == ["notes.txt", "summary.json", "summary.txt"]


def test_os_error_naming_a_file_is_one_line(monkeypatch, capsys):
    """A write that the checks before a command could not foresee (a full disk, a folder
    refusing writes whatever its permission bits) is one line naming the file; an
    OSError naming no file stays a traceback (a bug)."""
    from fem_hopper import cli

    def full_disk(args):
        raise OSError(28, "No space left on device", "out/summary.json")

    monkeypatch.setitem(cli.COMMANDS, "radial", full_disk)
    assert cli.main(RADIAL + ["--model", "mn", "--delta", "30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["fem-hopper: error: cannot write or read out/summary.json: No space left on "
                   "device"], err
    monkeypatch.setitem(cli.COMMANDS, "radial", lambda args: os.close(-1))
    with pytest.raises(OSError):
        cli.main(RADIAL + ["--model", "mn", "--delta", "30"])


def test_memory_error_is_one_line(monkeypatch, capsys):
    """What no estimate caught: a MemoryError anywhere in a command is one line, exit 2."""
    from fem_hopper import cli

    def exhausted(args):
        raise MemoryError()

    monkeypatch.setitem(cli.COMMANDS, "radial", exhausted)
    assert cli.main(RADIAL + ["--model", "mn", "--delta", "30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fem-hopper: error: out of memory"), err
    assert "fe.mesh_size" in err[0] and "spectral.n_theta" in err[0]


def test_chart_and_study_files_never_stale(tmp_path):
    """chart / converge: a failed run removes the command's older files; a chart without
    its figure does not leave the old figure beside the new tables."""
    out = tmp_path / "out"
    out.mkdir()
    old = ["chart.json", "chart.csv", "chart.png", "convergence.json", "convergence.csv"]
    for name in old + ["notes.txt"]:
        (out / name).write_text("an earlier run")
    chart = ["chart", "--out", "out", "--shapes", "cone", "--models", "vm", "--theta-w", "20"]
    assert_outcome(run_cli(chart + ["--deltas", "65"], tmp_path), Case({}, [], 2, ("--deltas",)))
    (tmp_path / "bad.toml").write_text('[hopper]\nshape = "cone"\ntheta_w_deg = 95\n')
    assert_outcome(run_cli(["converge", "bad.toml", "--out", "out"], tmp_path),
                   Case({}, [], 2, ("theta_w_deg",)))
    assert sorted(os.listdir(out)) == ["notes.txt"]
    (out / "chart.png").write_text("an earlier figure")
    assert run_cli(chart + ["--no-figure"], tmp_path).returncode == 0
    assert sorted(os.listdir(out)) == ["chart.csv", "chart.json", "notes.txt"]


def test_ctrl_c_while_loading_is_one_line(monkeypatch, capsys):
    """Ctrl-C before the command runs (while the command line is imported): one line,
    exit 130 (it was a KeyboardInterrupt traceback)."""
    import types

    from fem_hopper.__main__ import entry

    class Loading(types.ModuleType):
        def __getattr__(self, name):
            raise KeyboardInterrupt()

    monkeypatch.setitem(sys.modules, "fem_hopper.cli", Loading("fem_hopper.cli"))
    assert entry() == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["fem-hopper: error: interrupted"], err


@pytest.mark.parametrize("laws", ["one", "side by side"])
def test_ctrl_c_exit_130(tmp_path, laws):
    """Ctrl-C during a solve: one line, exit 130, no result in the folder and, with the
    two laws of compare_models side by side (``--jobs 2``), no worker left running."""
    scene = tmp_path / "s.toml"
    scene.write_text('[hopper]\nshape = "pnorm"\np = 20\n[solver]\nmethod = "spectral"\n'
                     '[spectral]\nn_theta = 30\nn_phi = 57\n'
                     + ('[output]\ncompare_models = true\n' if laws != "one" else ""))
    mark = f"fem-hopper-test-{os.getpid()}-{time.time()}"
    env = dict(os.environ, PYTHONPATH=ROOT, OMP_NUM_THREADS="1", FEM_HOPPER_TEST_MARK=mark)
    proc = subprocess.Popen([sys.executable, "-m", "fem_hopper", "run", str(scene), "--out", "out",
                             "--jobs", "2"],
                            cwd=tmp_path, env=env, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # wait until the solve has started (its first progress line), then interrupt
    line = proc.stderr.readline()
    assert "solving" in line or line.startswith("[fem-hopper]"), line
    assert ("side by side" in line) == (laws != "one"), line
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    rest = proc.communicate(timeout=120)[1]
    assert proc.returncode == 130, rest
    errors = [ln for ln in rest.splitlines() if ln.startswith("fem-hopper: error:")]
    assert len(errors) == 1 and "interrupted" in errors[0], rest
    assert "Traceback" not in rest
    assert os.listdir(tmp_path / "out") == []
    time.sleep(1.0)
    assert not _processes_marked(mark)


def _processes_marked(mark):
    """PIDs of live processes whose environment holds ``FEM_HOPPER_TEST_MARK=mark``."""
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/environ", "rb") as f:
                if f"FEM_HOPPER_TEST_MARK={mark}".encode() in f.read().split(b"\0"):
                    found.append(int(pid))
        except OSError:
            pass
    return found


def test_help_states_ranges_and_defaults():
    proc = run_cli(["run", "--help"], ROOT)
    assert proc.returncode == 0
    for words in ("[must lie in [2, 50]]", "(0, 80) degrees", "Matsuoka-Nakai up to 88",
                  "default true when the scene has no [output] table"):
        assert words in proc.stdout, words
    proc = run_cli(["radial", "--help"], ROOT)
    assert "88" in proc.stdout and "80" in proc.stdout


@pytest.mark.mpi
@pytest.mark.skipif(MPIRUN is None, reason="no mpirun")
def test_error_printed_once_under_mpi(tmp_path):
    (tmp_path / "c.toml").write_text(FE_CONE)
    proc = run_cli(["-n", "2", sys.executable, "-m", "fem_hopper", "run", "c.toml", "--out", "out",
                    "--petsc", "-ksp_type notakrylov"], tmp_path, prefix=[MPIRUN])
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("fem-hopper: error:")]
    assert len(errors) == 1 and "notakrylov" in errors[0], proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.mpi
@pytest.mark.skipif(MPIRUN is None, reason="no mpirun")
def test_scene_messages_printed_once_under_mpi(tmp_path):
    """Before MPI is loaded (scene validation, the --out check) every rank took itself for
    rank 0: each error and warning was printed once per rank."""
    (tmp_path / "c.toml").write_text(FE_CONE.replace('shape = "cone"', 'shape = "cone"\np = 4'))
    mpi = ["-n", "2", sys.executable, "-m", "fem_hopper", "run", "c.toml"]
    for extra, words in ((["--out", "out", "--set", "hopper.theta_w_deg=95"], "theta_w_deg"),
                         (["--out", "c.toml"], "existing file")):
        proc = run_cli(mpi + extra, tmp_path, prefix=[MPIRUN])
        errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("fem-hopper: error:")]
        assert proc.returncode != 0 and len(errors) == 1 and words in errors[0], proc.stderr
    proc = run_cli(mpi + ["--out", "out"], tmp_path, prefix=[MPIRUN])
    assert proc.returncode == 0, proc.stderr[-2000:]
    notes = [ln for ln in proc.stderr.splitlines() if "hopper.p does not apply" in ln]
    assert len(notes) == 1, proc.stderr


def test_rank_from_the_launcher_before_mpi_is_loaded(monkeypatch):
    from fem_hopper import parallel

    monkeypatch.delitem(sys.modules, "mpi4py.MPI", raising=False)
    for name in parallel._RANK_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    assert parallel.rank() == 0 and parallel.is_root()
    monkeypatch.setenv("PMI_RANK", "1")
    assert parallel.rank() == 1 and not parallel.is_root()


ITERATIVE = ["--set", "fe.degree=2", "--set", "fe.mesh_size=0.15", "--set", "fe.target_error=0",
             "--set", "output.compare_models=false", "--set", "output.fields=false",
             "--set", "output.figures=false"]


def _probes(folder):
    return json.loads((folder / "summary.json").read_text())["probes"]


@pytest.mark.mpi
@pytest.mark.skipif(MPIRUN is None, reason="no mpirun")
def test_iterative_linear_solver_square_serial_and_mpi(tmp_path):
    """fe.linear_solver = "iterative" gives the direct solver's answer, serial and on 2 ranks."""
    scene = os.path.join(ROOT, "demos", "square_mn.toml")
    runs = {"direct": ([], "mumps"), "iterative": ([], "iterative"),
            "iterative_mpi": ([MPIRUN, "-n", "2", sys.executable, "-m", "fem_hopper"], "iterative")}
    for name, (prefix, solver) in runs.items():
        proc = run_cli(["run", scene, "--out", str(tmp_path / name), *ITERATIVE,
                        "--set", f'fe.linear_solver="{solver}"'], ROOT, prefix=prefix or None)
        assert proc.returncode == 0, proc.stderr[-2000:]
    direct = _probes(tmp_path / "direct")
    for name in ("iterative", "iterative_mpi"):
        for a, b in zip(direct, _probes(tmp_path / name)):
            assert b["P"] == pytest.approx(a["P"], abs=1e-9), name
            assert b["v"] == pytest.approx(a["v"], abs=1e-9), name


def test_iterative_linear_solver_rounded_rectangle(tmp_path):
    (tmp_path / "r.toml").write_text(
        '[hopper]\nshape = "outline"\nunits = "mm"\nheight = 500\n'
        f'file = "{os.path.join(MESHES, "rounded_square.dxf")}"\n[solver]\nmethod = "fe"\n'
        '[output]\nprobes = [[0.0, 0.0], [0.2, 0.1]]\n')
    for solver in ("mumps", "iterative"):
        proc = run_cli(["run", "r.toml", "--out", solver, *ITERATIVE,
                        "--set", f'fe.linear_solver="{solver}"'], tmp_path)
        assert proc.returncode == 0, proc.stderr[-2000:]
    for a, b in zip(_probes(tmp_path / "mumps"), _probes(tmp_path / "iterative")):
        assert b["P"] == pytest.approx(a["P"], abs=1e-9)
