"""What was understood from an outline: a figure on the plane ``x3 = 1`` and a summary.

Backs ``fem-hopper outline FILE``: the outline with the axis point, the circles of the
smallest and largest wall half-angle, the corners found (interior angles) and the
mesh the FE method would use.  Matplotlib's Agg canvas is used directly, so the global
backend is left alone.
"""

import math

import numpy as np

from .outline import is_star_shaped
from .section import is_section

__all__ = ["describe_outline"]


def describe_outline(source, png_path=None, mesh_size=None, corner_size=None, units=None,
                     **read_kwargs):
    """Summarise (and draw) an outline, from a file or any cross-section (its planar outline).

    Args:
        source: a path (read with :func:`fem_hopper.geometry.cad.read_outline`, with
            ``units`` and ``read_kwargs``: ``height``, ``apex``, ``outlet`` ...) or an
            outline already on ``x3 = 1``.
        png_path: where to write the figure (``None``: no figure).
        mesh_size: mesh size on ``x3 = 1`` (default: 1/15 of the outline's size);
            ``corner_size`` defaults to a fifth of it when there are corners.

    Returns:
        dict (JSON-ready): the outline's :meth:`~PlanarOutline.summary`, ``star_shaped``,
        ``source`` and ``mesh`` (cells, vertices, h_min, h_max, mesh_seconds).
    """
    from .mesh import triangulate

    if is_section(source):
        outline = source.planar_outline().validate()
    else:
        from .cad import read_outline

        outline = read_outline(source, units, **read_kwargs)
    size = outline.size
    mesh_size = float(mesh_size or size / 15.0)
    corners = outline.corners()
    if corner_size is None and corners:
        corner_size = mesh_size / 5.0
    xy, tri, info = triangulate(outline, mesh_size=mesh_size, corner_size=corner_size)
    summary = outline.summary()
    summary.update(
        star_shaped=is_star_shaped(outline),
        source={k: v for k, v in outline.source.items() if _jsonable(v)},
        mesh={k: info[k] for k in ("cells", "vertices", "h_min", "h_max", "mesh_seconds")},
    )
    summary["mesh"].update(mesh_size=mesh_size, corner_size=corner_size)
    if png_path is not None:
        _draw(outline, xy, tri, summary, png_path)
        summary["png"] = str(png_path)
    return summary


def _jsonable(v):
    return isinstance(v, (str, int, float, bool, list, tuple, type(None)))


def _draw(outline, xy, tri, summary, png_path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 6.4), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.triplot(xy[:, 0], xy[:, 1], tri, color="0.72", lw=0.4)
    pts = outline.boundary_points(2000)
    ax.plot(*np.vstack([pts, pts[:1]]).T, color="k", lw=1.8, label="wall")
    lo, hi = summary["wall_half_angle_deg"]
    a = np.asarray(outline.axis)  # circles of the extreme half-angles: |X - axis| = tan
    phi = np.linspace(0, 2 * np.pi, 361)
    for deg, style in ((lo, ":"), (hi, "--")):
        r = math.tan(math.radians(deg))
        ax.plot(a[0] + r * np.cos(phi), a[1] + r * np.sin(phi), style, color="tab:green", lw=0.9)
    ax.plot([], [], "--", color="tab:green", lw=0.9,
            label=f"wall half-angle {lo:.2f}..{hi:.2f} deg")
    ax.plot(*a, "+", color="tab:red", ms=14, mew=2, label="axis (apex below)")
    for c in summary["corners"]:
        (x, y), ang = c["point"], c["interior_angle_deg"]
        ax.plot(x, y, "o", color="tab:blue", ms=5)
        ax.annotate(f"{ang:.0f}\N{DEGREE SIGN}", (x, y), textcoords="offset points", xytext=(5, 5),
                    fontsize=8, color="tab:blue")
    if summary["corners"]:
        ax.plot([], [], "o", color="tab:blue", ms=5, label=f"{len(summary['corners'])} corners")
    mesh = summary["mesh"]
    ax.set_title(f"{outline.name} on the plane x3 = 1\n"
                 f"area {summary['area']:.4g}, {mesh['cells']} triangles, "
                 f"{'star-shaped' if summary['star_shaped'] else 'not star-shaped'}", fontsize=10)
    ax.set_xlabel("X = x1 / x3")
    ax.set_ylabel("Y = x2 / x3")
    lo_xy, hi_xy = pts.min(axis=0), pts.max(axis=0)
    pad = 0.08 * float(np.max(hi_xy - lo_xy))
    ax.set_xlim(lo_xy[0] - pad, hi_xy[0] + pad)
    ax.set_ylim(lo_xy[1] - pad, hi_xy[1] + pad)
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(png_path)
