"""The chart as Jenike drew his: half-angle against wall friction angle, mass flow shaded.

Axes: wall friction angle ``phi_w = atan mu_w`` in degrees (abscissa) and the hopper
half-angle ``theta_w`` (ordinate).  Each curve separates mass flow (below and to the
left: narrower hopper or smoother wall) from funnel flow; the mass-flow side is shaded.
Colour names the section, the line style the law; one panel per delta.  An open
``>`` marks a branch end (:data:`.window.BRANCH_END`): a lower bound of the limit.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plot_chart"]

_STYLE = {"vm": "-", "mn": "--"}
_LAW = {"vm": "von Mises", "mn": "Matsuoka-Nakai"}


def plot_chart(chart, path):
    """Draw ``chart`` (from :func:`~.chart.compute_chart`) into ``path``; returns it."""
    deltas = sorted({c["delta_deg"] for c in chart["curves"]})
    shapes = list(dict.fromkeys(c["shape"] for c in chart["curves"]))
    colours = {s: f"C{i}" for i, s in enumerate(shapes)}
    fig, axes = plt.subplots(1, len(deltas), figsize=(5.5 * len(deltas), 4.5), squeeze=False)
    for ax, delta in zip(axes[0], deltas):
        for c in chart["curves"]:
            if c["delta_deg"] != delta:
                continue
            # A branch end is only a lower bound of the limit: an open marker pointing
            # toward rougher walls, not part of the curve.
            ends = [(math.degrees(math.atan(p["lower_bound"])), p["theta_w_deg"]) for p in c["points"]
                    if p.get("lower_bound") is not None]
            if ends:
                ax.plot(*zip(*ends), ">", color=colours[c["shape"]], mfc="none", ms=5)
            pts = [(p["phi_w_deg"], p["theta_w_deg"]) for p in c["points"] if p["mu_w_limit"] is not None]
            if not pts:
                continue
            x, y = zip(*pts)
            ax.plot(x, y, _STYLE.get(c["model"], "-"), color=colours[c["shape"]], marker=".",
                    label=f"{c['shape']}, {_LAW.get(c['model'], c['model'])}")
            ax.fill_betweenx(y, 0, x, color=colours[c["shape"]], alpha=0.08)
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("wall friction angle phi_w = atan(mu_w) [deg]")
        ax.set_ylabel("hopper half-angle theta_w [deg]")
        ax.set_title(f"mass-flow limits, delta = {delta:g} deg (mass flow shaded)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
