"""SVG drawings of a cross-section, read with ``svgelements``.

Reads every rendered shape: ``path`` (all commands), ``rect`` (rounded too),
``circle``, ``ellipse``, ``polygon``, ``polyline``, ``line`` and ``use`` clones, through
any nesting of groups and their ``transform``, as Inkscape, Illustrator or a CAD
program writes them.  Hidden elements, ``defs``, clip paths, masks and text are not
geometry.

Conventions:
    * coordinates are the root ``<svg>``'s user coordinates (its ``viewBox``), with
      the y axis turned up, so that the outline looks as it is drawn: the apex foot
      ``[x, y]`` of a placement is the SVG point ``(x, -y)``;
    * when the root's ``width``/``height`` carry an absolute unit (mm, cm, in, pt,
      pc, Q), they fix the length of a user unit against the ``viewBox`` (a
      ``width="300mm"`` drawing with a ``viewBox`` 1133.86 px wide has 0.2646 mm per
      user unit), and the geometry is converted to ``hopper.units``; without them
      (unitless, px or %) user units are ``hopper.units``;
    * Beziers are exact B-splines; circular arcs are arcs, and arcs of one ellipse
      that follow each other are joined (a ``circle`` is the canonical full circle);
      other elliptical arcs are fitted quintic splines;
    * a path must start with a moveto (``M``), as SVG requires.
"""

import math
import re
import xml.etree.ElementTree as ET

import numpy as np

from ..errors import InputError
from .pieces import Arc, Line, Spline, fitted_spline, full_circle
from .placement import UNITS

__all__ = ["read_svg"]

_ABSOLUTE_M = {"mm": 1e-3, "cm": 1e-2, "in": 0.0254, "pt": 0.0254 / 72, "pc": 0.0254 / 6,
               "q": 0.25e-3}
_CSS_PX_M = 0.0254 / 96
_LENGTH = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z%]*)\s*$")


def _xy(p):
    return np.array([float(p.x), float(p.y)])


def _bezier(points):
    k = len(points) - 1
    return Spline.from_bspline([0.0] * (k + 1) + [1.0] * (k + 1), np.array(points), k)


def _ellipse_piece(center, u, v, t0, sweep):
    """The arc ``center + u cos t + v sin t``, ``t`` from ``t0`` over ``sweep``."""
    closed = abs(abs(sweep) - 2 * math.pi) <= 1e-9
    ru, rv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if abs(ru - rv) <= 1e-9 * ru and abs(float(u @ v)) <= 1e-9 * ru * rv:
        if closed:
            return full_circle(center, ru)
        a0 = math.atan2(*(u * math.cos(t0) + v * math.sin(t0))[::-1])
        turn = 1.0 if u[0] * v[1] - u[1] * v[0] > 0 else -1.0
        return Arc(center, ru, a0, a0 + turn * sweep)
    return fitted_spline(lambda t: center + np.outer(np.cos(t), u) + np.outer(np.sin(t), v),
                         t0, t0 + sweep, closed)


def _arc_run(arcs):
    """Consecutive svgelements arcs of one ellipse as one piece.

    ``prx`` and ``pry`` are the images of the ends of two conjugate semi-axes, so the
    arc is exactly ``center + u cos t + v sin t``; svgelements counts its ``sweep``
    with ``v`` turned to the left of ``u``, and turns it round with each mirroring
    transform, hence the sign.
    """
    first = arcs[0]
    c = _xy(first.center)
    u, v = _xy(first.prx) - c, _xy(first.pry) - c
    t0 = math.atan2(*np.linalg.solve(np.column_stack([u, v]), _xy(first.start) - c)[::-1])
    sweep = math.copysign(1.0, u[0] * v[1] - u[1] * v[0]) * sum(float(a.sweep) for a in arcs)
    return _ellipse_piece(c, u, v, t0, sweep)


def _same_ellipse(a, b):
    tol = 1e-9 * max(abs(complex(a.prx) - complex(a.center)), 1e-300)
    return all(abs(complex(p) - complex(q)) <= tol for p, q in
               ((a.center, b.center), (a.prx, b.prx), (a.pry, b.pry)))


def _path_pieces(svg_path, label):
    """Pieces of one svgelements Path (already in drawing coordinates)."""
    import svgelements as se

    if len(svg_path) and not isinstance(svg_path[0], se.Move):
        raise InputError(f"{label} does not start with a moveto (M), as SVG path data must")
    pieces, run = [], []
    for seg in list(svg_path) + [None]:
        if run and not (isinstance(seg, se.Arc) and _same_ellipse(run[0], seg)):
            pieces.append(_arc_run(run))
            run = []
        if seg is None or isinstance(seg, se.Move):
            continue
        if isinstance(seg, se.Arc):
            run.append(seg)
            continue
        if isinstance(seg, se.Linear):  # Line and Close
            pts = [_xy(seg.start), _xy(seg.end)]
        elif isinstance(seg, se.QuadraticBezier):
            pts = [_xy(seg.start), _xy(seg.control), _xy(seg.end)]
        elif isinstance(seg, se.CubicBezier):
            pts = [_xy(seg.start), _xy(seg.control1), _xy(seg.control2), _xy(seg.end)]
        else:  # pragma: no cover - svgelements has no other segment
            raise InputError(f"{label}: unsupported path segment {type(seg).__name__}")
        if max(np.linalg.norm(p - pts[0]) for p in pts) == 0:
            continue  # a zero-length segment
        pieces.append(Line(*pts) if len(pts) == 2 else _bezier(pts))
    return pieces


def _units_per_user_unit(doc, units, path):
    """Drawing units per root user unit (1 without absolute width/height)."""
    vb = doc.viewbox
    found = []
    for key, extent in (("width", vb.width if vb else None), ("height", vb.height if vb else None)):
        m = _LENGTH.match(str(doc.values.get(key) or ""))
        if m and m.group(2).lower() in _ABSOLUTE_M:
            size_m = float(m.group(1)) * _ABSOLUTE_M[m.group(2).lower()]
            found.append((key, size_m / extent if extent else _CSS_PX_M))
    if not found:
        return 1.0
    if len(found) == 2 and abs(found[0][1] - found[1][1]) > 1e-6 * found[0][1]:
        raise InputError(f"hopper.file = {path}: width and height give different lengths to a "
                         "viewBox unit (the drawing would be distorted); fix the SVG's size")
    return found[0][1] / UNITS[str(units).strip().lower()]


def _malformed(path):
    """Why svgelements could not parse ``path``: the XML, or the first bad path data."""
    import svgelements as se

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        return f"not well-formed XML: {exc}"
    for el in root.iter():
        if el.tag.rsplit("}", 1)[-1] == "path":
            try:
                se.Path(el.get("d", ""))
            except Exception:  # noqa: BLE001 - svgelements raises bare ValueErrors and worse
                return f"malformed path data in <path id={el.get('id')!r}>: {el.get('d', '')[:40]!r}"
    return "malformed data"


def read_svg(path, units):
    """Pieces (in ``units``, any order) of the shapes drawn in an SVG file.

    Raises:
        InputError: not a readable SVG (names the bad path data), a path not starting
            with ``M``, inconsistent width/height, or nothing drawn.
    """
    import svgelements as se

    try:
        doc = se.SVG.parse(path, reify=True, on_error="raise")
    except OSError as exc:
        raise InputError(f"hopper.file = {path}: cannot open it ({exc})") from exc
    except Exception as exc:  # noqa: BLE001 - svgelements raises ValueError, AttributeError, ...
        raise InputError(f"hopper.file = {path}: not a readable SVG file ({_malformed(path)})") from exc
    # undo the root viewport (svgelements maps the viewBox to pixels), scale to the
    # drawing units and turn the y axis up
    s = _units_per_user_unit(doc, units, path)
    to_drawing = se.Matrix(doc.viewbox_transform or "")
    to_drawing.inverse()
    to_drawing.post_scale(s, -s)
    pieces = []
    for el in (e for e in doc.elements() if isinstance(e, se.Shape)):
        shape = se.Path(el) * to_drawing
        shape.reify()
        d = el.values.get("d") if isinstance(el, se.Path) else None
        label = (f"hopper.file = {path}: <{el.values.get('tag', 'shape')}"
                 + (f" id={el.id!r}" if el.id else "") + ">"
                 + (f" d={d[:24] + ('...' if len(d) > 24 else '')!r}" if d else ""))
        pieces.extend(_path_pieces(shape, label))
    if not pieces:
        raise InputError(f"hopper.file = {path}: no path, polygon, rect, circle "
                         "or ellipse drawn")
    return pieces
