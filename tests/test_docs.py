"""The design documents in ``docs/`` stay true to the code and to the repository.

* The scene-key section of ``docs/formats.md`` is generated (``fem_hopper/docs.py``) and
  must equal what the generator produces from the option schemas now.
* Every option of every ``fem-hopper`` sub-command and every top-level key that
  ``summary.json`` can hold is documented in ``docs/formats.md``.
* Every test that ``docs/*.md`` cites as a check exists.
* No file of the repository cites a Markdown file that is not in the repository.

No solver beyond the radial one (milliseconds) runs here; dolfinx is not needed.
"""

import os
import re


from fem_hopper import docs

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FORMATS = os.path.join(ROOT, "docs/formats.md")
EQUATIONS = os.path.join(ROOT, "docs/equations.md")
REGENERATE = ".venv/bin/python -m fem_hopper.docs"


def _read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


# ---------------------------------------------------------------------------------
# (a) the generated scene-key section is current
# ---------------------------------------------------------------------------------
def test_scene_key_section_is_current():
    text = _read(FORMATS)
    assert text.count(docs.BEGIN) == 1 and text.count(docs.END) == 1, \
        f"docs/formats.md must contain the markers {docs.BEGIN!r} and {docs.END!r} once each"
    assert docs.generated_section(text) == docs.scene_keys_markdown(), (
        "docs/formats.md: the scene-key section is stale (an option schema changed). "
        f"Regenerate it with `{REGENERATE}` from the project root and commit docs/formats.md.")
    assert docs.main(["--check", "--path", FORMATS]) == 0


def test_every_scene_key_is_in_the_generated_section():
    from fem_hopper.scene import schema

    section = docs.generated_section(_read(FORMATS))
    for table, options in schema().items():
        assert f"#### `[{table}]`" in section, table
        for key in options:
            assert f"| `{key}` |" in section, f"{table}.{key}"


def test_generator_round_trip(tmp_path):
    """``replace_section`` puts the body between the markers and nowhere else."""
    path = tmp_path / "formats_copy.txt"
    path.write_text(f"intro\n{docs.BEGIN}\nold text\n{docs.END}\noutro\n", encoding="utf-8")
    assert docs.main(["--check", "--path", str(path)]) == 1
    assert docs.main(["--path", str(path)]) == 0
    text = path.read_text(encoding="utf-8")
    assert text.startswith(f"intro\n{docs.BEGIN}\n") and text.endswith(f"{docs.END}\noutro\n")
    assert "old text" not in text
    assert docs.generated_section(text) == docs.scene_keys_markdown()
    assert docs.main(["--check", "--path", str(path)]) == 0


# ---------------------------------------------------------------------------------
# docs/formats.md covers the command line and summary.json
# ---------------------------------------------------------------------------------
def _subcommands():
    import argparse

    from fem_hopper.cli import build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return sub.choices


def test_every_command_line_option_is_documented():
    text = _read(FORMATS)
    commands = _subcommands()
    assert set(commands) == {"radial", "run", "compare", "outline", "converge", "chart"}
    missing = []
    for name, parser in commands.items():
        if f"`fem-hopper {name}`" not in text:
            missing.append(f"fem-hopper {name}")
        for action in parser._actions:
            for opt in action.option_strings:
                if opt.startswith("--") and opt != "--help" and f"`{opt}" not in text:
                    missing.append(f"fem-hopper {name} {opt}")
    assert not missing, f"docs/formats.md does not document: {', '.join(missing)}"


def test_every_summary_key_is_documented(tmp_path):
    """A radial run with every optional block switched on; each top-level key of its
    ``summary.json`` must appear as a key in section 4.1 of docs/formats.md."""
    import json

    from fem_hopper.run import run_scene
    from fem_hopper.scene import scene_from_dict

    scene = scene_from_dict({
        "output": {"probes": [[0.0, 0.0], [0.1, 0.1]], "wall": True, "compare_models": True,
                   "wall_points": 16},
        "units": {"bulk_density": 1500.0, "height": 2.0, "discharge": 10.0},
        "solver": {"quiet": True},
    })
    out = tmp_path / "out"
    run_scene(scene, str(out))
    summary = json.loads((out / "summary.json").read_text())
    text = _read(FORMATS)
    section = text[text.index("### 4.1"):text.index("### 4.2")]
    undocumented = [k for k in summary if f"| `{k}` |" not in section]
    assert not undocumented, f"summary.json keys missing from docs/formats.md 4.1: {undocumented}"
    for key in summary["probes"][0]:
        assert f"`{key}`" in section, f"probe key {key}"
    for key in summary["units"]:
        assert f"`{key}`" in section, f"units key {key}"
    header = (out / "wall_mn.csv").read_text().splitlines()[0].split(",")
    wall = text[text.index("### 4.3"):text.index("### 4.4")]
    assert all(f"`{c}`" in wall for c in header), header


def test_cited_tests_exist():
    """``tests/test_x.py`` and ``tests/test_x.py::name`` in docs/*.md name real tests."""
    pattern = re.compile(r"tests/(test_\w+\.py)(?:::(\w+))?")
    bad = []
    for name in sorted(os.listdir(os.path.join(ROOT, "docs"))):
        if not name.endswith(".md"):
            continue
        for match in pattern.finditer(_read(os.path.join(ROOT, "docs", name))):
            path = os.path.join(ROOT, "tests", match.group(1))
            if not os.path.isfile(path):
                bad.append(f"docs/{name}: {match.group(0)} (no such file)")
                continue
            test = match.group(2)
            if test and not re.search(rf"^\s*(def|class)\s+{test}\b", _read(path), re.M):
                bad.append(f"docs/{name}: {match.group(0)} (no such test)")
    assert not bad, "\n".join(bad)


def test_equations_has_the_convergence_theory_section():
    text = _read(EQUATIONS)
    assert re.search(r"^## \d+ Convergence theory$", text, re.M)


# ---------------------------------------------------------------------------------
# (b) nothing cites a Markdown file that is not in the repository
# ---------------------------------------------------------------------------------
_SCAN_DIRS = ("fem_hopper", "tests", "demos", "bench", "docs", "meshes", "tools", ".ci")
_SCAN_FILES = ("README.md", "Makefile", "pyproject.toml")
_TEXT_SUFFIXES = (".py", ".md", ".toml", ".txt", ".sh", ".cfg", ".ini", ".yml", ".yaml", ".rst")
_SKIP_DIRS = {"__pycache__", ".pytest_cache", ".venv", ".git"}
# A path-like token ending in .md, not part of a longer path or a URL.
_MD = re.compile(r"(?<![\w/.:-])((?:[\w.-]+/)*[\w-][\w.-]*\.md)\b")


def _scanned_files():
    for top in _SCAN_FILES:
        if os.path.isfile(os.path.join(ROOT, top)):
            yield top
    for top in _SCAN_DIRS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(ROOT, top)):
            dirnames[:] = [d for d in dirnames if d not in _SKIP_DIRS]
            for name in filenames:
                rel = os.path.relpath(os.path.join(dirpath, name), ROOT).replace(os.sep, "/")
                if name.endswith(_TEXT_SUFFIXES) or top == ".ci":
                    yield rel


def _resolves(cited, citing):
    """Whether ``cited`` (as written in the file ``citing``) names a file of the repository.

    Accepted: a path relative to the repository root (``docs/equations.md``) or to the
    citing file's folder (a link between two files of ``docs/``); and a bare file name
    found inside the citing file's own top-level folder (a benchmark naming the table
    it writes into ``bench/results/``).  A bare name such as the outside design notes'
    file names is not accepted elsewhere: it must be cited by its path in the
    repository.
    """
    here = os.path.dirname(os.path.join(ROOT, citing))
    if os.path.isfile(os.path.join(ROOT, cited)) or os.path.isfile(os.path.join(here, cited)):
        return True
    top = citing.split("/")[0]
    if "/" in cited or top == citing:  # a path, or a file at the root: nothing else to try
        return False
    for _, dirnames, filenames in os.walk(os.path.join(ROOT, top)):
        dirnames[:] = [d for d in dirnames if d not in _SKIP_DIRS]
        if cited in filenames:
            return True
    return False


def _dangling_citations():
    bad = []
    for rel in _scanned_files():
        try:
            text = _read(os.path.join(ROOT, rel))
        except (UnicodeDecodeError, OSError):
            continue
        for lineno, line in enumerate(text.splitlines(), 1):
            for match in _MD.finditer(line):
                if not _resolves(match.group(1), rel):
                    bad.append(f"{rel}:{lineno}: {match.group(1)}")
    return bad


def _md(stem):
    # Example names are assembled so that this file itself cites nothing.
    return stem + ".md"


def test_citation_resolver():
    assert _resolves(_md("docs/equations"), "fem_hopper/materials.py")
    assert not _resolves(_md("equations"), "fem_hopper/materials.py")  # needs docs/
    assert _resolves(_md("formats"), "docs/equations.md")  # next to the citing file
    assert _resolves(_md("../README"), "docs/equations.md")
    assert _resolves(_md("meshes/README"), "tests/test_fe_outline.py")
    assert _resolves(_md("mesh"), "bench/bench_mesh.py")  # bench/results/mesh.md
    assert not _resolves(_md("contract"), "fem_hopper/cli.py")
    assert not _resolves(_md("design/equations"), "README.md")
    line = (f"see https://example.org/a/{_md('b')}, `{_md('docs/x')}` and {_md('../y')} "
            f"or *{_md('')}")
    assert [m.group(1) for m in _MD.finditer(line)] == [_md("docs/x"), _md("../y")]


def test_every_cited_markdown_file_is_in_the_repository():
    bad = _dangling_citations()
    assert not bad, ("files cite Markdown files that are not in the repository "
                     "(cite docs/equations.md or docs/formats.md):\n" + "\n".join(bad))
