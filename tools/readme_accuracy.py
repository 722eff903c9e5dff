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

from fem_hopper.study.plan import by_ladder, ladder_name

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BEGIN, END = "<!-- converge:begin -->", "<!-- converge:end -->"


def block(data):
    """The Markdown of the block for the studies in ``data``."""
    lines = []
    for case, s in data["studies"].items():
        ref = s["reference"]
        est = ", ".join(f"{q} {v:.1e}" for q, v in ref["estimate"].items() if v is not None)
        lines.append(f"- **{case}** (`fem-hopper converge`, {s['levels']} levels, "
                     f"{s['seconds']:.0f} s"
                     + (f" ({s['cpu_seconds']:.0f} s CPU)" if s.get("cpu_seconds") else "")
                     + f" on {s['machine']['cpus']} shared cores, load "
                     f"{s['machine']['load_average']:.1f}): reference {ref['description']}, "
                     f"its own estimated errors {est}"
                     + (f"; **not clearly more accurate than the finest level in "
                        f"{', '.join(ref['doubtful'])}**" if ref["doubtful"] else "") + ".")
        ladders = by_ladder(s["rows"])
        for (method, degree), ladder_rates in by_ladder(s["rates"]).items():
            qs = {r["quantity"]: r for r in ladder_rates}
            rows = ladders[(method, degree)]
            finest = max(rows, key=lambda r: r["dofs"])
            parts = []
            for q in ("P", "v", "wall_max"):
                r = qs.get(q, {})
                rate = (f"h^{r['rate_h']:.1f}" if "rate_h" in r
                        else f"x{r['factor']:.2g}/level" if "factor" in r else "-")
                parts.append(f"{q} {finest['errors'][q]:.1e} ({rate})")
            lines.append(f"  - {ladder_name(method, degree)}: finest {finest['dofs']} dofs, "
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
