"""PNG figures of the paper's layout, off-screen (matplotlib Agg).

* :func:`flow_figure`: paper Fig. 3/5 — rows mean stress P, vertical velocity Vz scaled
  to a minimum of -1, secondary speed with streamlines psi = const; one column per
  solution (e.g. von Mises beside Matsuoka-Nakai).
* :func:`wall_figure`: paper Fig. 4 — wall normal stress along the circumference,
  against the azimuth and against arclength.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["flow_figure", "wall_figure"]

_LABELS = {"vm": "von Mises", "mn": "Matsuoka-Nakai"}


def _title(name):
    return _LABELS.get(name, name)


def flow_figure(samples, path, titles=None, units=None):
    """Paper Fig. 3/5 for one or more solutions.

    Args:
        samples: list of dicts from :func:`fem_hopper.post.sample_polar`.
        path: PNG file to write.
        titles: column titles (e.g. ``["vm", "mn"]``).
        units: optional :class:`fem_hopper.post.Units`; P is then shown in kPa.
    """
    ncol = len(samples)
    fig, axes = plt.subplots(3, ncol, figsize=(4.2 * ncol, 11), squeeze=False)
    for j, f in enumerate(samples):
        X, Y = f["X"].ravel(), f["Y"].ravel()
        tri = mtri.Triangulation(X, Y, f["triangles"])
        P = f["P"].ravel()
        p_label = "mean stress P (rho g = 1, unit height)"
        if units is not None:
            P = units.stress_kpa(P)
            p_label = f"mean stress P [kPa] at h = {units.height:g} m"
        vz = f["V_z"].ravel()
        vz = vz / abs(vz.min())
        speed = f["secondary_speed"].ravel() / abs(f["V_z"].min())
        rows = [(P, p_label, "viridis"), (vz, "vertical velocity Vz (min scaled to -1)", "plasma"),
                (speed, "secondary speed |v - (v.e_r)e_r| / max|Vz|", "magma")]
        for i, (values, label, cmap) in enumerate(rows):
            ax = axes[i, j]
            c = ax.tricontourf(tri, values, levels=24, cmap=cmap)
            fig.colorbar(c, ax=ax, shrink=0.8, format="%.3g").set_label(label, fontsize=7)
            if i == 2 and "psi" in f:
                psi = np.ravel(f["psi"])
                if np.ptp(psi) > 0:
                    ax.tricontour(tri, psi, levels=12, colors="k", linewidths=0.6)
            ax.set_aspect("equal")
            ax.set_xlabel("X (plane x3 = 1)")
            ax.set_ylabel("Y")
        if titles:
            axes[0, j].set_title(_title(titles[j]))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def wall_figure(walls, path, titles=None, units=None):
    """Paper Fig. 4: wall normal stress against azimuth and arclength.

    Args:
        walls: list of dicts from :func:`fem_hopper.post.sample_wall`.
    """
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for k, w in enumerate(walls):
        label = _title(titles[k]) if titles else None
        s = w["normal_stress"]
        ylabel = "wall normal stress s_N (rho g = 1, unit height)"
        if units is not None:
            s = units.stress_kpa(s)
            ylabel = f"wall normal stress [kPa] at h = {units.height:g} m"
        a1.plot(np.degrees(w["phi"]), s, label=label)
        a2.plot(w["arclength"], s, label=label)
    a1.set_xlabel("azimuth phi [deg]")
    a2.set_xlabel("arclength along the wall (plane x3 = 1)" if units is None
                  else f"arclength along the wall [m] / {units.height:g}")
    for a in (a1, a2):
        a.set_ylabel(ylabel)
        a.grid(alpha=0.3)
        if titles:
            a.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
