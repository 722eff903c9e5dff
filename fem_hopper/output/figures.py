"""Figures of the paper's layout, off-screen (matplotlib Agg): 200 dpi PNG plus a PDF.

* :func:`flow_figure`: paper Fig. 3/5 — rows mean stress P, vertical velocity Vz scaled
  to a minimum of -1, secondary speed with streamlines psi = const; one column per
  solution (e.g. von Mises beside Matsuoka-Nakai), one colour scale per row so the
  columns compare directly.
* :func:`wall_figure`: paper Fig. 4 — wall normal stress along the circumference,
  against the azimuth and against arclength (in kPa and m when units are given).

Contours are drawn on the sampled triangulation refined twice by cubic interpolation
(smooth level lines without resampling the solution); panels carry letters (a), (b)...
"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402,F401
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402

from .fields import clean_triangulation  # noqa: E402

__all__ = ["flow_figure", "wall_figure", "save", "DPI"]

DPI = 200
_LABELS = {"vm": "von Mises", "mn": "Matsuoka–Nakai"}
_STYLE = {"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "xtick.labelsize": 9,
          "ytick.labelsize": 9, "legend.fontsize": 9, "mathtext.fontset": "dejavusans"}
STREAMLINE_NOTE = (r"bottom row, black lines: streamlines $\psi$ = const of the secondary motion "
                   r"$\mathbf{w} = (\partial_Y\psi, -\partial_X\psi)$, $\psi = 0$ on the wall;"
                   "\n"
                   r"solid: $\psi > 0$, circulating counter-clockwise; dashed: $\psi < 0$, clockwise")


def _title(name):
    return _LABELS.get(name, name)


def save(fig, path):
    """Write ``path`` (PNG at :data:`DPI`) and the same figure as a PDF beside it.

    Returns:
        the two file names.
    """
    pdf = os.path.splitext(path)[0] + ".pdf"
    fig.savefig(path, dpi=DPI)
    fig.savefig(pdf)
    plt.close(fig)
    return [path, pdf]


def _letter(ax, k):
    ax.text(-0.02, 1.02, f"({chr(ord('a') + k)})", transform=ax.transAxes, ha="right",
            va="bottom", fontweight="bold")


def _refined(f):
    """A cleaned triangulation of the samples and a function refining fields on it."""
    keep, tri, _ = clean_triangulation(f["X"], f["Y"], f["triangles"])
    X, Y = np.ravel(f["X"])[keep], np.ravel(f["Y"])[keep]
    triangulation = mtri.Triangulation(X, Y, tri)
    refiner = mtri.UniformTriRefiner(triangulation)

    def refine(values):
        z = np.ravel(values)[keep]
        interp = mtri.CubicTriInterpolator(triangulation, z, kind="geom")
        return refiner.refine_field(z, triinterpolator=interp, subdiv=2)

    return refine


def flow_figure(samples, path, titles=None, units=None):
    """Paper Fig. 3/5 for one or more solutions.

    Args:
        samples: list of dicts from :func:`fem_hopper.post.sample_polar` (or the FE
            mesh samples of the same layout).
        path: PNG file to write (a PDF is written beside it).
        titles: column titles (e.g. ``["vm", "mn"]``).
        units: optional :class:`fem_hopper.post.Units`; P is then shown in kPa.

    Returns:
        the files written.
    """
    ncol = len(samples)
    rows = []
    for f in samples:
        P = np.ravel(f["P"])
        vz = np.ravel(f["V_z"])
        scale = abs(vz.min())
        rows.append([units.stress_kpa(P) if units is not None else P, vz / scale,
                     np.ravel(f["secondary_speed"]) / scale])
    p_label = (rf"mean stress $P$ [kPa] at $h$ = {units.height:g} m" if units is not None
               else r"mean stress $P/(\rho g h)$")
    labels = [p_label, r"vertical velocity $V_z/\max|V_z|$",
              r"secondary speed $|\mathbf{v}-(\mathbf{v}\cdot\mathbf{e}_r)\mathbf{e}_r|/\max|V_z|$"]
    cmaps = ["viridis", "plasma", "magma"]
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(3, ncol, figsize=(3.4 * ncol + 1.6, 10.2), squeeze=False,
                                 layout="constrained")
        refiners = [_refined(f) for f in samples]
        for i in range(3):
            lo = min(float(r[i].min()) for r in rows)
            hi = max(float(r[i].max()) for r in rows)
            levels = np.linspace(lo, hi, 25) if hi > lo else np.linspace(lo - 1, hi + 1, 3)
            for j, f in enumerate(samples):
                ax = axes[i, j]
                tri, z = refiners[j](rows[j][i])
                c = ax.tricontourf(tri, np.clip(z, lo, hi), levels=levels, cmap=cmaps[i])
                if i == 2 and "psi" in f:
                    tri_psi, psi = refiners[j](f["psi"])
                    if np.ptp(psi) > 0:
                        ax.tricontour(tri_psi, psi, levels=12, colors="k", linewidths=0.6)
                ax.set_aspect("equal")
                ax.set_xlabel(r"$X$ (plane $x_3 = 1$)")
                ax.set_ylabel(r"$Y$")
                _letter(ax, i * ncol + j)
                if i == 0 and titles:
                    ax.set_title(_title(titles[j]))
            bar = fig.colorbar(c, ax=list(axes[i]), shrink=0.9)
            bar.locator = matplotlib.ticker.MaxNLocator(6)
            bar.formatter = matplotlib.ticker.FormatStrFormatter("%.3g")
            bar.update_ticks()
            bar.set_label(labels[i])
        if any("psi" in f for f in samples):
            fig.supxlabel(STREAMLINE_NOTE, fontsize=8)
        return save(fig, path)


def _wrapped(x, y, jump):
    """Break the line where ``x`` jumps by more than ``jump`` (azimuth wrapping at ±180°)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    breaks = np.where(np.abs(np.diff(x)) > jump)[0] + 1
    return np.insert(x, breaks, np.nan), np.insert(y, breaks, np.nan)


def wall_figure(walls, path, titles=None, units=None):
    """Paper Fig. 4: wall normal stress against azimuth and arclength.

    Args:
        walls: list of dicts from :func:`fem_hopper.post.sample_wall`.
        path: PNG file to write (a PDF is written beside it).
        units: optional :class:`fem_hopper.post.Units`: stress in kPa and arclength in m
            at ``units.height``.

    Returns:
        the files written.
    """
    with plt.rc_context(_STYLE):
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
        for k, w in enumerate(walls):
            label = _title(titles[k]) if titles else None
            s = w["normal_stress"]
            length = w["arclength"]
            if units is not None:
                s = units.stress_kpa(s)
                length = np.asarray(length) * units.height
            a1.plot(*_wrapped(np.degrees(w["phi"]), s, 180.0), label=label)
            a2.plot(length, s, label=label)
        if units is not None:
            ylabel = rf"wall normal stress $s_N$ [kPa] at $h$ = {units.height:g} m"
            a2.set_xlabel(rf"arclength along the wall at $h$ = {units.height:g} m [m]")
        else:
            ylabel = r"wall normal stress $s_N/(\rho g h)$"
            a2.set_xlabel(r"arclength along the wall (plane $x_3 = 1$)")
        a1.set_xlabel(r"azimuth $\varphi$ [deg]")
        a1.set_xlim(-180, 180)
        a1.set_xticks(np.arange(-180, 181, 90))
        for k, a in enumerate((a1, a2)):
            a.set_ylabel(ylabel)
            a.grid(alpha=0.3)
            _letter(a, k)
        if titles:
            # above the panels: the corner peaks of s_N stay visible
            a2.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=len(walls), frameon=False)
        return save(fig, path)
