"""``convergence.png``: error against dofs and against seconds, one column per quantity.

Top row: error against dofs on log-log axes for every FE degree, with the fitted slope
in the legend (``h^rate``); the spectral ladder shares the axes (its curve bends down:
geometric decay) and gets its own log-linear row (error against level) so that its
factor per level reads as a straight line.  Middle row: error against the seconds of
each run (solve and its error estimate).
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import NullLocator  # noqa: E402

from .plan import by_ladder, ladder_name  # noqa: E402

__all__ = ["plot_study"]


def _label(method, degree, rate):
    name = ladder_name(method, degree)
    if rate and "rate_h" in rate:
        return f"{name} (h^{rate['rate_h']:.2f})"
    if rate and "factor" in rate:
        return f"{name} (x{rate['factor']:.2g}/level)"
    return name


def plot_study(study, path):
    """Draw the study into ``path`` (PNG)."""
    quantities = study["quantities"]
    rates = {(r["method"], r["degree"], r["quantity"]): r for r in study["rates"]}
    has_spectral = any(r["method"] == "spectral" for r in study["rows"])
    nrows = 3 if has_spectral else 2
    fig, axes = plt.subplots(nrows, len(quantities), figsize=(3.6 * len(quantities), 3.0 * nrows),
                             squeeze=False)
    markers = {1: "o", 2: "s", 3: "^", None: "D"}
    for j, q in enumerate(quantities):
        for (method, degree), rows in by_ladder(study["rows"]).items():
            rows = sorted(rows, key=lambda r: r["dofs"])
            err = [max(r["errors"][q], 1e-16) for r in rows]
            label = _label(method, degree, rates.get((method, degree, q)))
            style = dict(marker=markers[degree], label=label)
            axes[0, j].loglog([r["dofs"] for r in rows], err, **style)
            axes[1, j].loglog([r["seconds"] for r in rows], err, **style)
            if method == "spectral":
                axes[2, j].semilogy([r["level"] for r in rows], err, **style)
        est = study["reference"]["estimate"].get(q)
        for i in range(nrows):
            if est:
                axes[i, j].axhline(est, color="0.6", ls="--", lw=0.8, label="reference estimate")
            # major grid only: the minor ticks of error axes over ten decades were ~2800
            # tick and grid lines, half the figure's time
            for axis in (axes[i, j].xaxis, axes[i, j].yaxis):
                axis.set_minor_locator(NullLocator())
            axes[i, j].grid(True, which="major", alpha=0.3)
        axes[0, j].set_title(f"{q}: relative error")
        axes[0, j].set_xlabel("dofs")
        axes[1, j].set_xlabel("seconds per run")
        axes[0, j].legend(fontsize=7)
        if has_spectral:
            axes[2, j].set_xlabel("spectral level")
            axes[2, j].legend(fontsize=7)
    fig.suptitle(f"Convergence against {study['reference']['description']}", fontsize=10)
    # fixed margins: tight_layout measured every label of the 12 panels (8 s of the study)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.08, top=0.9, wspace=0.3, hspace=0.4)
    fig.savefig(path, dpi=110)
    plt.close(fig)
