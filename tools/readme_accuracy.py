"""Write the README's accuracy block from ``bench/results/converge.json``.

Run from the project root (``make bench`` does, after the benchmarks):
``.venv/bin/python tools/readme_accuracy.py [--check]``.  The block between the
markers ``<!-- converge:begin -->`` and ``<!-- converge:end -->`` of README.md is
replaced; ``--check`` exits 1 when it is stale.
"""

import argparse
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BEGIN, END = "<!-- converge:begin -->", "<!-- converge:end -->"


def _ladder(method, degree):
    return f"FE P{degree}" if method == "fe" else "spectral"


def block(data):
    """The Markdown of the block for the studies in ``data``."""
    lines = []
    for case, s in data["studies"].items():
        ref = s["reference"]
        est = ", ".join(f"{q} {v:.1e}" for q, v in ref["estimate"].items() if v is not None)
        lines.append(f"- **{case}** (`fem-hopper converge`, {s['levels']} levels, "
                     f"{s['seconds']:.0f} s on {s['machine']['cpus']} shared cores, load "
                     f"{s['machine']['load_average']:.1f}): reference {ref['description']}, "
                     f"its own estimated errors {est}"
                     + (f"; **not clearly more accurate than the finest level in "
                        f"{', '.join(ref['doubtful'])}**" if ref["doubtful"] else "") + ".")
        rates = {}
        for r in s["rates"]:
            rates.setdefault((r["method"], r["degree"]), {})[r["quantity"]] = r
        for (method, degree), qs in rates.items():
            rows = [r for r in s["rows"] if (r["method"], r["degree"]) == (method, degree)]
            finest = max(rows, key=lambda r: r["dofs"])
            parts = []
            for q in ("P", "v", "wall_max"):
                r = qs.get(q, {})
                rate = (f"h^{r['rate_h']:.1f}" if "rate_h" in r
                        else f"x{r['factor']:.0f}/level" if "factor" in r else "-")
                parts.append(f"{q} {finest['errors'][q]:.1e} ({rate})")
            lines.append(f"  - {_ladder(method, degree)}: finest {finest['dofs']} dofs, "
                         f"{finest['seconds']:.1f} s: " + ", ".join(parts))
    lines.append("  (tables and figures: `bench/results/converge_<case>/`, from `bench/bench_converge.py`)")
    return "\n".join(lines)


def replaced(text, body):
    i, j = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[:i] + "\n" + body + "\n" + text[j:]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    with open(os.path.join(ROOT, "bench", "results", "converge.json")) as f:
        data = json.load(f)
    path = os.path.join(ROOT, "README.md")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        print(f"README.md: needs the markers {BEGIN} and {END} once each", file=sys.stderr)
        return 2
    new = replaced(text, block(data))
    if args.check:
        return 0 if new == text else 1
    with open(path, "w", encoding="utf-8") as f:
        f.write(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
