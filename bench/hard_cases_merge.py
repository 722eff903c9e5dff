"""Merge the rows of a ``bench_hard_cases.py --case REGEX --label LABEL`` run into the grid.

Run from the project root::

    python3 bench/hard_cases_merge.py sections LABEL "when, commit, load, command"

Each re-run row replaces the row of the same case in ``bench/results/hard_cases_<part>.md``
and ``.json`` (a case new to the grid is appended), marked ``[LABEL]``; the note becomes
the legend of that label.
"""

import json
import os
import sys

RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "bench",
                       "results")


def merge_rerun(out, part, label, note):
    """Merge the rows of ``hard_cases_<part>_<label>`` into the whole grid's tables.

    Each re-run row replaces the grid's row of the same case (a case new to the grid is
    appended after its last row) in ``hard_cases_<part>.md``
    (cells: outcome marked ``[label]``, wall / CPU seconds, detail) and ``.json`` (the
    old row kept as ``"before"``); a legend line ``[label]: note`` goes above the table
    and the ``Outcomes:`` counts are recomputed.  The hand-written notes are kept.
    """
    stem = os.path.join(out, f"hard_cases_{part}")
    with open(f"{stem}_{label}.json") as f:
        rerun = {r["case"]: r for r in json.load(f)["rows"]}
    with open(stem + ".json") as f:
        grid = json.load(f)
    for i, row in enumerate(grid["rows"]):
        if row["case"] in rerun:
            before = {k: v for k, v in row.items() if k != "before"}
            grid["rows"][i] = dict(rerun[row["case"]], rerun=label, before=before)
    known = {row["case"] for row in grid["rows"]}
    added = [case for case in rerun if case not in known]  # cases new to the grid: appended
    grid["rows"] += [dict(rerun[case], rerun=label) for case in added]
    counts = {}
    for r in grid["rows"]:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    grid["counts"] = counts
    grid.setdefault("reruns", {})[label] = note
    with open(stem + ".json", "w") as f:
        json.dump(grid, f, indent=1)
    with open(stem + ".md") as f:
        lines = f.read().split("\n")
    def row_line(case):
        r = rerun[case]
        cpu = f" / {r['cpu_seconds']:.1f}" if r.get("cpu_seconds") is not None else ""
        return (f"| {case} | {r['outcome']} [{label}] | {r['seconds']:.2f}{cpu} | "
                f"{r['detail'].replace('|', '/')} |")

    last_row = next(i for i, ln in enumerate(lines) if ln.startswith("| case |"))
    while last_row + 1 < len(lines) and lines[last_row + 1].startswith("|"):
        last_row += 1  # the grid's table ends at its first line that is not a row
    for i, line in enumerate(lines):
        case = line[2:].split(" | ", 1)[0] if line.startswith("| ") else None
        if case in rerun:
            lines[i] = row_line(case)
        elif line.startswith("Outcomes: "):
            lines[i] = "Outcomes: " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items()))
    lines[last_row + 1:last_row + 1] = [row_line(case) for case in added]
    table = next(i for i, ln in enumerate(lines) if ln.startswith("| case |"))
    lines[table] = lines[table].replace("| seconds |", "| seconds (wall; re-run rows wall / CPU) |")
    lines.insert(table, f"[{label}]: {note}")
    lines.insert(table + 1, "")
    with open(stem + ".md", "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    merge_rerun(RESULTS, *sys.argv[1:4])
