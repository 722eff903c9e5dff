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

import io
import math
import re
import xml.etree.ElementTree as ET

import numpy as np

from ..errors import InputError
from .pieces import Arc, Line, Spline, fitted_spline, full_circle
from .placement import UNITS

__all__ = ["read_svg"]

_ABSOLUTE_M = {"mm": UNITS["mm"], "cm": UNITS["cm"], "in": UNITS["in"], "pt": UNITS["in"] / 72,
               "pc": UNITS["in"] / 6, "q": UNITS["mm"] / 4}
_CSS_PX_M = UNITS["in"] / 96
_LENGTH = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z%]*)\s*$")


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


def _arc_run(arcs, xy):
    """Consecutive svgelements arcs of one ellipse as one piece (``xy`` maps points).

    ``prx`` and ``pry`` are the images of the ends of two conjugate semi-axes, so the
    arc is exactly ``center + u cos t + v sin t``; svgelements counts its ``sweep``
    with ``v`` turned to the left of ``u``, and turns it round with each mirroring
    transform it applies, hence the sign (taken before ``xy``, which keeps ``t``).
    """
    first = arcs[0]
    c, px, py = (np.array([float(p.x), float(p.y)]) for p in (first.center, first.prx, first.pry))
    turn = math.copysign(1.0, (px - c)[0] * (py - c)[1] - (px - c)[1] * (py - c)[0])
    c = xy(first.center)
    u, v = xy(first.prx) - c, xy(first.pry) - c
    t0 = math.atan2(*np.linalg.solve(np.column_stack([u, v]), xy(first.start) - c)[::-1])
    return _ellipse_piece(c, u, v, t0, turn * sum(float(a.sweep) for a in arcs))


def _same_ellipse(a, b):
    tol = 1e-9 * max(abs(complex(a.prx) - complex(a.center)), 1e-300)
    return all(abs(complex(p) - complex(q)) <= tol for p, q in
               ((a.center, b.center), (a.prx, b.prx), (a.pry, b.pry)))


def _path_pieces(svg_path, xy, label):
    """Pieces of one svgelements Path; ``xy`` maps its points to drawing coordinates."""
    import svgelements as se

    if len(svg_path) and not isinstance(svg_path[0], se.Move):
        raise InputError(f"{label} does not start with a moveto (M), as SVG path data must")
    ends = np.array([xy(s.end) for s in svg_path if s.end is not None] or [(0.0, 0.0)])
    tiny = 1e-12 * max(float(np.abs(ends).max()), 1e-300)  # rounding of the transforms
    pieces, run = [], []
    for seg in list(svg_path) + [None]:
        if run and not (isinstance(seg, se.Arc) and _same_ellipse(run[0], seg)):
            pieces.append(_arc_run(run, xy))
            run = []
        if seg is None or isinstance(seg, se.Move):
            continue
        if isinstance(seg, se.Arc):
            run.append(seg)
            continue
        if isinstance(seg, se.Linear):  # Line and Close
            pts = [xy(seg.start), xy(seg.end)]
        elif isinstance(seg, se.QuadraticBezier):
            pts = [xy(seg.start), xy(seg.control), xy(seg.end)]
        elif isinstance(seg, se.CubicBezier):
            pts = [xy(seg.start), xy(seg.control1), xy(seg.control2), xy(seg.end)]
        else:  # pragma: no cover - svgelements has no other segment
            raise InputError(f"{label}: unsupported path segment {type(seg).__name__}")
        if max(np.linalg.norm(p - pts[0]) for p in pts) <= tiny:
            continue  # a zero-length segment (a Close at its start point)
        pieces.append(Line(*pts) if len(pts) == 2 else _bezier(pts))
    return pieces


def _units_per_user_unit(root, units, path):
    """Drawing units per user unit of the root ``<svg>`` (1 without absolute width/height)."""
    try:
        box = [float(x) for x in re.split(r"[\s,]+", root.get("viewBox", "").strip()) if x]
    except ValueError:
        box = []
    if len(box) != 4 or box[2] <= 0 or box[3] <= 0:
        box = None
    drawing_unit_m = UNITS[str(units).strip().lower()]
    found = []
    for key, extent in (("width", box and box[2]), ("height", box and box[3])):
        m = _LENGTH.match(root.get(key) or "")
        unit = m.group(2).lower() if m else ""
        if unit in _ABSOLUTE_M:
            # (value / extent) * (unit / drawing unit): exactly value / extent in the same unit
            found.append(float(m.group(1)) / extent * (_ABSOLUTE_M[unit] / drawing_unit_m) if extent
                         else _CSS_PX_M / drawing_unit_m)
    if not found:
        return 1.0
    if len(found) == 2 and abs(found[0] - found[1]) > 1e-6 * found[0]:
        raise InputError(f"hopper.file = {path}: width and height give different lengths to a "
                         "viewBox unit (the drawing would be distorted); fix the SVG's size")
    return found[0]


def _malformed(root):
    """The first path whose data svgelements cannot read, for the message."""
    import svgelements as se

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
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"hopper.file = {path}: not a readable SVG file (not well-formed XML: "
                         f"{exc})") from exc
    if root.tag.rsplit("}", 1)[-1] != "svg":
        raise InputError(f"hopper.file = {path}: not an SVG file (its root is <{root.tag}>)")
    s = _units_per_user_unit(root, units, path)
    # svgelements would map the viewBox to pixels; without the root's size the user
    # coordinates come through untouched (exactly as written when nothing transforms them)
    for key in ("width", "height", "viewBox", "preserveAspectRatio"):
        root.attrib.pop(key, None)
    try:
        doc = se.SVG.parse(io.BytesIO(ET.tostring(root)), reify=True, on_error="raise")
    except Exception as exc:  # noqa: BLE001 - svgelements raises ValueError, AttributeError, ...
        raise InputError(f"hopper.file = {path}: not a readable SVG file ({_malformed(root)})") from exc

    def xy(p):  # user units -> drawing units, y turned up
        return np.array([s * float(p.x), -s * float(p.y)])

    pieces = []
    for el in (e for e in doc.elements() if isinstance(e, se.Shape)):
        shape = se.Path(el)
        shape.reify()  # what svgelements could not bake into the element (a skewed ellipse)
        d = el.values.get("d") if isinstance(el, se.Path) else None
        label = (f"hopper.file = {path}: <{el.values.get('tag', 'shape')}"
                 + (f" id={el.id!r}" if el.id else "") + ">"
                 + (f" d={d[:24] + ('...' if len(d) > 24 else '')!r}" if d else ""))
        pieces.extend(_path_pieces(shape, xy, label))
    if not pieces:
        raise InputError(f"hopper.file = {path}: no path, polygon, rect, circle "
                         "or ellipse drawn")
    return pieces
