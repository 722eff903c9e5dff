"""Generated parts of the design documents: the scene-key reference of ``docs/formats.md``.

The tables and keys of a scene file are declared once, as :class:`~fem_hopper.options.Option`
schemas (:func:`fem_hopper.scene.schema`, which also feeds the validator and
``fem-hopper run --help``).  This module renders that schema as Markdown and writes it
into ``docs/formats.md`` between the lines :data:`BEGIN` and :data:`END`, so the
document cannot drift from the code; ``tests/test_docs.py`` fails when it has.

Regenerate after changing any option (from the project root)::

    .venv/bin/python -m fem_hopper.docs            # rewrite docs/formats.md in place
    .venv/bin/python -m fem_hopper.docs --check    # exit status 1 if it is stale

Nothing here imports a solver: the option schemas are light modules.
"""

import argparse
import math
import os
import sys

__all__ = ["BEGIN", "END", "FORMATS_PATH", "scene_keys_markdown", "generated_section",
           "replace_section", "main"]

BEGIN = "<!-- BEGIN scene-keys -->"
END = "<!-- END scene-keys -->"

#: ``docs/formats.md`` of the source tree this package was loaded from.
FORMATS_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                            "docs/formats.md")

# One sentence per table.  A table missing here is still rendered (without the sentence).
_TABLE_NOTES = {
    "hopper": "The cross-section of the hopper and the direction of its axis.",
    "material": "The plasticity law and the friction coefficients.",
    "solver": "Which method solves the scene.",
    "radial": "Options of the radial (right-cone) solver.",
    "output": "What the results folder contains besides `summary.json`.",
    "units": "Optional physical scales (without `bulk_density` every result is dimensionless).",
    "spectral": "Options of the Chebyshev-Fourier solver.",
    "fe": "Options of the finite-element solver.",
}

_TYPE_NAMES = {int: "integer", float: "number", str: "string", bool: "boolean", list: "array",
               dict: "table"}


def _toml(value):
    """A default value as TOML source text."""
    if value is None:
        return "(unset)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        if math.isfinite(value) and value == int(value) and abs(value) < 1e15:
            return f"{value:.1f}"
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _cell(text):
    """Text safe inside a Markdown table cell."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _code(text):
    return "`" + text + "`"


def _allowed(opt):
    if opt.choices is not None:
        return "one of " + ", ".join(_code(_toml(c)) for c in opt.choices)
    if opt.requirement:
        return opt.requirement
    if opt.check is not None:
        return "validated"
    return {str: "any string", bool: "`true` or `false`", list: "any array", dict: "any table",
            float: "any finite number", int: "any integer"}.get(opt.type, "any value")


def _resolved_defaults():
    """Resolved values of an empty scene and of a scene with every table present but empty.

    Some defaults depend on the scene as a whole (``output.fields`` is true when the
    scene has no ``[output]`` table; ``material.mu`` follows ``delta_deg``); comparing
    these two resolutions with the schema finds them without listing them by hand.
    """
    from .scene import scene_from_dict, schema

    bare = scene_from_dict({}).data
    every = scene_from_dict({table: {} for table in schema()}).data
    return bare, every


def scene_keys_markdown():
    """The scene-key reference as Markdown (the text between :data:`BEGIN` and :data:`END`)."""
    from .scene import schema

    bare, every = _resolved_defaults()
    out = [
        "<!-- Generated from the option schemas by `python -m fem_hopper.docs`; "
        "edit the schemas (fem_hopper/scene.py, fem_hopper/*/options.py), not this text. -->",
        "",
    ]
    for table, options in schema().items():
        out.append(f"#### `[{table}]`")
        out.append("")
        if table in _TABLE_NOTES:
            out.append(_TABLE_NOTES[table])
            out.append("")
        out.append("| key | type | default | allowed | meaning |")
        out.append("|---|---|---|---|---|")
        for key, opt in options.items():
            default = _code(_toml(opt.default)) if opt.default is not None else "(unset)"
            notes = []
            if bare[table][key] != every[table][key]:
                notes.append(f"{_code(_toml(bare[table][key]))} when the scene has no "
                             f"`[{table}]` table")
            elif opt.default is None and every[table][key] is not None:
                notes.append("when unset: derived from the other keys (the resolved scene in "
                             "`summary.json` carries the value used)")
            elif every[table][key] != opt.default:
                notes.append("resolved from the other keys (see `summary.json`)")
            if notes:
                default += "; " + "; ".join(notes)
            out.append("| " + " | ".join([
                _code(key), _TYPE_NAMES.get(opt.type, opt.type.__name__), _cell(default),
                _cell(_allowed(opt)), _cell(opt.doc)]) + " |")
        out.append("")
    return "\n".join(out).rstrip("\n") + "\n"


def generated_section(text):
    """The text strictly between the :data:`BEGIN` and :data:`END` lines of ``text``."""
    start = text.find(BEGIN)
    stop = text.find(END)
    if start < 0 or stop < 0 or stop < start:
        raise ValueError(f"markers {BEGIN!r} ... {END!r} not found in order")
    body = text[start + len(BEGIN):stop]
    return body[1:] if body.startswith("\n") else body


def replace_section(text, body):
    """``text`` with the generated section replaced by ``body``."""
    start = text.find(BEGIN)
    stop = text.find(END)
    if start < 0 or stop < 0 or stop < start:
        raise ValueError(f"markers {BEGIN!r} ... {END!r} not found in order")
    return text[:start + len(BEGIN)] + "\n" + body + text[stop:]


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m fem_hopper.docs",
        description="Regenerate the scene-key section of docs/formats.md from the option schemas.")
    parser.add_argument("--check", action="store_true",
                        help="do not write; exit with status 1 if the file is stale")
    parser.add_argument("--path", default=FORMATS_PATH, help="the file (default: %(default)s)")
    args = parser.parse_args(argv)
    with open(args.path, encoding="utf-8") as f:
        text = f.read()
    new = replace_section(text, scene_keys_markdown())
    if args.check:
        if new != text:
            print(f"{args.path}: scene-key section is stale; run 'python -m fem_hopper.docs'",
                  file=sys.stderr)
            return 1
        return 0
    if new != text:
        with open(args.path, "w", encoding="utf-8") as f:
            f.write(new)
        print(f"updated {args.path}")
    else:
        print(f"{args.path} is up to date")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
