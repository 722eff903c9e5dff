"""The files of a study: ``convergence`` + ``.json``, ``.csv``, ``.md`` (the table) and
``.png`` (:mod:`.plot`), written atomically into one folder."""

import csv
import io
import json
import os
import tempfile

from .plan import by_ladder, ladder_name, resolution_text

__all__ = ["write_study", "markdown", "doubtful_text", "CSV_COLUMNS"]

CSV_COLUMNS = ("method", "degree", "level", "resolution", "dofs", "mesh_seconds",
               "compile_seconds", "solve_seconds", "seconds", "newton_iterations")


def _atomic(path, text):
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), prefix=".tmp-")
    mask = os.umask(0)
    os.umask(mask)
    os.fchmod(fd, 0o666 & ~mask)  # mkstemp's 0600 is for secrets, not for result files
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def _res(r):
    return resolution_text(r["method"], r["resolution"])


def _g(x, fmt=".2e"):
    return "" if x is None else format(x, fmt)


def csv_text(study):
    quantities = study["quantities"]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(list(CSV_COLUMNS) + [f"error_{q}" for q in quantities]
               + [f"estimate_{q}" for q in quantities])
    for r in study["rows"]:
        w.writerow([r["method"], r["degree"] or "", r["level"], _res(r), r["dofs"]]
                   + [_g(r[k], ".4g") for k in CSV_COLUMNS[5:9]] + [r["newton_iterations"]]
                   + [_g(r["errors"][q], ".6e") for q in quantities]
                   + [_g(r["estimate"][q], ".6e") for q in quantities])
    return out.getvalue()


def _cpu(record):
    cpu = record.get("cpu_seconds")
    return "" if cpu is None else f", {cpu:.1f} s CPU"


def _rate_text(rate):
    if "rate_h" in rate:
        return f"h^{rate['rate_h']:.2f}"
    if "factor" in rate:
        return f"x{rate['factor']:.3g} per level"
    return "-"


def markdown(study):
    """The study's table, its reference and its fitted rates as Markdown."""
    q = study["quantities"]
    ref = study["reference"]
    est = ", ".join(f"{k} {_g(v)}" for k, v in ref["estimate"].items() if v is not None and k in q)
    lines = ["# Convergence study", "",
             f"Scene: `{study['scene']['hopper']['shape']}`, model `{study['scene']['material']['model']}`; "
             f"{study['seconds']:.1f} s in all{_cpu(study)}.", "",
             f"Reference: {ref['description']} ({ref['seconds']:.1f} s{_cpu(ref)}); "
             f"its own estimated error: {est or 'none'}."]
    for k, d in ref["doubtful"].items():
        lines.append(f"**Warning:** {doubtful_text(ref, k, d)}.")
    lines += ["", "| method | resolution | dofs | seconds | Newton | "
              + " | ".join(f"error {k} (estimate)" for k in q) + " |",
              "|---|---|---|---|---|" + "---|" * len(q)]
    for r in study["rows"]:
        name = ladder_name(r["method"], r["degree"])
        cells = " | ".join(f"{_g(r['errors'][k])} ({_g(r['estimate'][k]) or '-'})" for k in q)
        lines.append(f"| {name} | {_res(r)} | {r['dofs']} | {r['seconds']:.2f} | "
                     f"{r['newton_iterations']} | {cells} |")
    lines += ["", "Fitted rates (finest levels; FE: error ~ h^rate, spectral: error factor per level):", "",
              "| method | " + " | ".join(q) + " |", "|---|" + "---|" * len(q)]
    for (m, k), ladder_rates in by_ladder(study["rates"]).items():
        rates = {rate["quantity"]: rate for rate in ladder_rates}
        lines.append(f"| {ladder_name(m, k)} | " + " | ".join(_rate_text(rates[x]) if x in rates else "-" for x in q) + " |")
    for s in study["skipped"]:
        lines.append(f"\nNot solved: {s['level']}: {s['reason']}.")
    return "\n".join(lines) + "\n"


def doubtful_text(ref, quantity, d):
    """The sentence saying the reference is not clearly more accurate in ``quantity``."""
    head = f"the reference is not clearly more accurate than the finest level in {quantity}"
    if d["reference_estimate"] is None:
        return (f"{head}: it has no estimate of its own error there (smallest error of the "
                f"study {d['smallest_error']:.2e})")
    return (f"{head} (its estimate {d['reference_estimate']:.2e} against a smallest error of "
            f"{d['smallest_error']:.2e}): those errors are bounded by the reference's")


def _jsonable(x):
    import numpy as np

    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def write_study(study, out_dir, figure=True):
    """Write the study's files into ``out_dir``; returns their paths."""
    os.makedirs(out_dir, exist_ok=True)
    paths = {k: os.path.join(out_dir, f"convergence.{k}") for k in ("json", "csv", "md", "png")}
    _atomic(paths["json"], json.dumps(_jsonable(study), indent=1) + "\n")
    _atomic(paths["csv"], csv_text(study))
    _atomic(paths["md"], markdown(study))
    if figure:
        from .plot import plot_study
        plot_study(study, paths["png"])
    else:
        del paths["png"]
    return paths
