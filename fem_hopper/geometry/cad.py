"""Hopper cross-sections from CAD files, placed on the plane ``x3 = 1``.

Readers turn a drawing into pieces (lines, arcs, splines) in metres, chain them into
one closed loop, and place it: the planar formulation wants the cross-section at unit
height above the apex, with the apex's foot at the origin.  Placement is either

* ``height`` (the drawing plane's height above the apex) and ``apex`` (the apex's
  foot in drawing coordinates), or
* two parallel sections of the same hopper (top rim and outlet, with their
  elevations), from which the apex is computed - and the pair is rejected when the
  outlet is not the rim scaled about one apex (a transition hopper), or
* a STEP/IGES/BREP model of the hopper wall itself, sliced here by two horizontal
  planes and treated as two sections.

Formats: DXF (``ezdxf``: LINE, ARC, CIRCLE, LWPOLYLINE/POLYLINE with bulges, SPLINE,
ELLIPSE, blocks), SVG paths (M/L/H/V/C/S/Q/T/A/Z, polygon, rect, circle), CSV/text
point lists (polygon, or a periodic spline), STEP/IGES/BREP through gmsh's
OpenCASCADE import.  Drawing units are mandatory.
"""

import math
import os
import re
import xml.etree.ElementTree as ET

import numpy as np

from ..errors import InputError
from .outline import Arc, Line, PlanarOutline, Spline

__all__ = [
    "UNITS",
    "read_outline",
    "read_drawing",
    "place_outline",
    "outline_from_sections",
    "outline_from_table",
    "chain_pieces",
]

UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "inch": 0.0254, "in": 0.0254, "ft": 0.3048}
_DXF_INSUNITS = {1: "inch", 2: "ft", 4: "mm", 5: "cm", 6: "m"}
_FORMATS = {
    ".dxf": "dxf", ".svg": "svg",
    ".csv": "points", ".txt": "points", ".dat": "points", ".xy": "points",
    ".step": "occ", ".stp": "occ", ".iges": "occ", ".igs": "occ", ".brep": "occ", ".brp": "occ",
}


def _unit_scale(units, path):
    if units is None or units == "":
        raise InputError(f"hopper.units missing for {os.path.basename(str(path))}: declare the "
                         f"drawing units, one of {', '.join(sorted(UNITS))}")
    key = str(units).strip().lower()
    if key not in UNITS:
        raise InputError(f"hopper.units = {units!r}: expected one of {', '.join(sorted(UNITS))}")
    return UNITS[key]


def _format_of(path):
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in _FORMATS:
        raise InputError(f"hopper.file = {path}: unknown outline format {ext!r} (expected "
                         f"{', '.join(sorted(_FORMATS))})")
    if not os.path.isfile(path):
        raise InputError(f"hopper.file = {path}: no such file")
    return _FORMATS[ext]


# ---- chaining ----------------------------------------------------------------------
def _size_of(pieces):
    pts = np.vstack([p.point(np.linspace(0, 1, 5)) for p in pieces])
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def chain_pieces(pieces, name="outline", rel_tol=1e-7):
    """Order and orient unordered pieces into one closed loop.

    Args:
        pieces: lines, arcs, splines in any order and direction.
        rel_tol: end points closer than ``rel_tol * size`` are the same point; lines
            are snapped so that the loop closes exactly.

    Raises:
        InputError: no pieces, an open loop (names the free end), several loops
            (names how many), or three pieces meeting at one point.
    """
    pieces = [p for p in pieces]
    if not pieces:
        raise InputError(f"{name}: no curves found")
    size = _size_of(pieces)
    tol = rel_tol * max(size, 1e-300)
    for p in pieces:
        if p.length <= tol:
            raise InputError(f"{name}: degenerate (zero-length) {p.kind} at {_fmt(p.start)}")
    closed = [p for p in pieces if np.linalg.norm(p.end - p.start) <= tol]
    open_ = [p for p in pieces if np.linalg.norm(p.end - p.start) > tol]
    if open_:
        ends = np.array([q for p in open_ for q in (p.start, p.end)])
        degree = (np.linalg.norm(ends[:, None, :] - ends[None, :, :], axis=2) <= tol).sum(axis=1)
        if degree.max() > 2:
            i = int(np.argmax(degree))
            raise InputError(f"{name}: {degree[i]} curves meet at {_fmt(ends[i])}; the outline "
                             "must be one simple closed curve")
        if degree.min() < 2:
            free = ends[degree < 2]
            raise InputError(f"{name}: outline is open: {len(free)} free end(s), e.g. at "
                             f"{_fmt(free[0])}" + (f" and {_fmt(free[1])}" if len(free) > 1 else ""))
    loops = [[p] for p in closed]
    unused = list(range(len(open_)))
    while unused:
        loop = [open_[unused.pop(0)]]
        while True:
            here = loop[-1].end
            hits = [i for i in unused
                    if min(np.linalg.norm(open_[i].start - here), np.linalg.norm(open_[i].end - here))
                    <= tol]
            if len(hits) > 1:
                raise InputError(f"{name}: {len(hits) + 1} curves meet at {_fmt(here)}; the outline "
                                 "must be one simple closed curve")
            if not hits:
                break
            i = hits[0]
            unused.remove(i)
            p = open_[i]
            loop.append(p if np.linalg.norm(p.start - here) <= tol else p.reversed())
        if np.linalg.norm(loop[-1].end - loop[0].start) > tol:
            gap = float(np.linalg.norm(loop[-1].end - loop[0].start))
            raise InputError(f"{name}: outline is open: free ends at {_fmt(loop[0].start)} and "
                             f"{_fmt(loop[-1].end)} (gap {gap:.4g})")
        loops.append(loop)
    if len(loops) > 1:
        raise InputError(f"{name}: found {len(loops)} closed loops; the cross-section must be one "
                         "loop (remove construction lines, inner contours or duplicates)")
    return _snap(loops[0])


def _snap(loop):
    """Make consecutive end points identical where a line allows it."""
    out = list(loop)
    m = len(out)
    for i in range(m):
        nxt = out[(i + 1) % m]
        if out[i].kind == "line" and np.any(out[i].end != nxt.start):
            out[i] = Line(out[i].start, nxt.start)
        elif nxt.kind == "line" and np.any(out[i].end != nxt.start):
            out[(i + 1) % m] = Line(out[i].end, nxt.end)
    return out


def _fmt(p):
    return "(" + ", ".join(f"{float(x):.6g}" for x in np.asarray(p).ravel()) + ")"


# ---- DXF -----------------------------------------------------------------------------
def _bulge_piece(p0, p1, bulge):
    """Segment ``p0 -> p1`` of a polyline: straight, or the arc of ``bulge = tan(sweep/4)``."""
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    if abs(bulge) < 1e-12:
        return Line(p0, p1)
    sweep = 4.0 * math.atan(bulge)
    chord = p1 - p0
    L = float(np.linalg.norm(chord))
    left = np.array([-chord[1], chord[0]]) / L
    center = 0.5 * (p0 + p1) + left * (0.5 * L / math.tan(0.5 * sweep))
    radius = float(np.linalg.norm(p0 - center))
    a0 = math.atan2(p0[1] - center[1], p0[0] - center[0])
    return Arc(center, radius, a0, a0 + sweep)


def _dxf_flat(entity, what):
    """Check the entity lies in a horizontal plane; return +1/-1 for its OCS z."""
    try:
        ez = entity.dxf.extrusion
    except AttributeError:
        return 1.0
    if ez is None:
        return 1.0
    if abs(ez[0]) > 1e-9 or abs(ez[1]) > 1e-9:
        raise InputError(f"DXF {what}: entity {entity.dxftype()} is not in the XY plane "
                         "(3D drawings: export the cross-section in plan view)")
    return 1.0 if ez[2] > 0 else -1.0


def _dxf_pieces(entity, path):
    kind = entity.dxftype()
    if kind == "LINE":
        s, e = entity.dxf.start, entity.dxf.end
        return [Line((s[0], s[1]), (e[0], e[1]))]
    if kind in ("ARC", "CIRCLE"):
        sign = _dxf_flat(entity, path)
        c = entity.ocs().to_wcs(entity.dxf.center)
        r = float(entity.dxf.radius)
        if kind == "CIRCLE":
            return [Arc((c[0], c[1]), r, 0.0, 2 * math.pi)]
        a0, a1 = math.radians(entity.dxf.start_angle), math.radians(entity.dxf.end_angle)
        while a1 <= a0:
            a1 += 2 * math.pi
        if sign < 0:  # mirrored OCS: angles measured from -x, sense reversed
            a0, a1 = math.pi - a0, math.pi - a1
        return [Arc((c[0], c[1]), r, a0, a1)]
    if kind in ("LWPOLYLINE", "POLYLINE"):
        sign = _dxf_flat(entity, path)
        if kind == "LWPOLYLINE":
            raw = [(x, y, b) for x, y, b in entity.get_points("xyb")]
            ocs = entity.ocs()
            pts = [ocs.to_wcs((x, y, entity.dxf.elevation)) for x, y, _ in raw]
            bulges = [sign * b for _, _, b in raw]
            closed = entity.closed
        else:
            if entity.is_3d_polyline or entity.is_poly_face_mesh or entity.is_polygon_mesh:
                raise InputError(f"DXF {path}: 3D POLYLINE is not a planar outline")
            ocs = entity.ocs()
            pts = [ocs.to_wcs(v.dxf.location) for v in entity.vertices]
            bulges = [sign * float(v.dxf.get("bulge", 0.0)) for v in entity.vertices]
            closed = entity.is_closed
        xy = [(p[0], p[1]) for p in pts]
        n = len(xy)
        segs = range(n if closed else n - 1)
        out = []
        for i in segs:
            a, b = xy[i], xy[(i + 1) % n]
            if math.dist(a, b) > 0:
                out.append(_bulge_piece(a, b, bulges[i]))
        return out
    if kind == "SPLINE":
        tool = entity.construction_tool()
        ctrl = np.array([(p[0], p[1]) for p in tool.control_points])
        weights = np.asarray(tool.weights(), dtype=float) if tool.is_rational else None
        if weights is None or np.allclose(weights, weights[0]):
            return [Spline.from_bspline(np.asarray(tool.knots(), dtype=float), ctrl, tool.degree)]
        return [_sampled_spline([(p[0], p[1]) for p in tool.points(np.linspace(0, tool.max_t, 257))])]
    if kind == "ELLIPSE":
        _dxf_flat(entity, path)
        pts = [(p[0], p[1]) for p in entity.vertices(np.linspace(entity.dxf.start_param,
                                                                 entity.dxf.end_param, 257))]
        return [_sampled_spline(pts)]
    return []


def _sampled_spline(pts):
    """A curve known only by samples (rational splines, ellipses): quintic interpolant."""
    pts = np.asarray(pts, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 0])
    pts = pts[keep]
    if len(pts) > 3 and np.linalg.norm(pts[-1] - pts[0]) <= 1e-12 * np.ptp(pts):
        return Spline(pts, periodic=True, degree=5)
    return Spline(pts, periodic=False, degree=5 if len(pts) > 6 else 3)


def _read_dxf(path, units, layer=None):
    try:
        import ezdxf
    except ImportError as exc:  # pragma: no cover - ezdxf is a declared dependency
        raise InputError("reading DXF needs the Python package 'ezdxf' (pip install ezdxf)") from exc
    try:
        doc = ezdxf.readfile(path)
    except (OSError, ezdxf.DXFError) as exc:
        raise InputError(f"hopper.file = {path}: not a readable DXF file ({exc})") from exc
    declared = _DXF_INSUNITS.get(int(doc.header.get("$INSUNITS", 0)))
    if declared is not None and units is not None and UNITS.get(str(units).lower()) != UNITS[declared]:
        raise InputError(f"hopper.units = {units!r} but {os.path.basename(path)} declares "
                         f"{declared!r} ($INSUNITS): fix one of them")

    def entities(space):
        for e in space:
            if e.dxftype() == "INSERT":
                yield from (v for v in e.virtual_entities())
            else:
                yield e

    pieces = []
    for e in entities(doc.modelspace()):
        if layer is not None and e.dxf.get("layer", "0") != layer:
            continue
        pieces.extend(_dxf_pieces(e, path))
    if not pieces:
        where = f" on layer {layer!r}" if layer is not None else ""
        raise InputError(f"hopper.file = {path}: no lines, arcs, polylines or splines{where}")
    return pieces


# ---- SVG -----------------------------------------------------------------------------
_NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


class _PathScanner:
    """Tokens of an SVG path ``d`` attribute (arc flags may be glued: ``a1 1 0 01 ...``)."""

    def __init__(self, d):
        self.d, self.i = d, 0

    def _skip(self):
        while self.i < len(self.d) and self.d[self.i] in " \t\r\n,":
            self.i += 1

    def command(self):
        self._skip()
        if self.i < len(self.d) and self.d[self.i].isalpha():
            self.i += 1
            return self.d[self.i - 1]
        return None

    def more(self):
        self._skip()
        return self.i < len(self.d) and not self.d[self.i].isalpha()

    def number(self):
        self._skip()
        m = _NUM.match(self.d, self.i)
        if not m:
            raise InputError(f"SVG path: cannot read a number at {self.d[self.i:self.i + 20]!r}")
        self.i = m.end()
        return float(m.group())

    def flag(self):
        self._skip()
        c = self.d[self.i : self.i + 1]
        if c not in ("0", "1"):
            raise InputError(f"SVG path: bad arc flag at {self.d[self.i:self.i + 20]!r}")
        self.i += 1
        return c == "1"

    def done(self):
        self._skip()
        return self.i >= len(self.d)


def _bezier(points):
    pts = np.asarray(points, dtype=float)
    k = len(pts) - 1
    return Spline.from_bspline([0.0] * (k + 1) + [1.0] * (k + 1), pts, k)


def _svg_arc(p0, rx, ry, rot_deg, large, sweep, p1):
    """SVG elliptical arc (endpoint form, SVG 1.1 F.6.5) -> Arc, or a sampled spline."""
    if rx == 0 or ry == 0 or np.allclose(p0, p1):
        return Line(p0, p1)
    phi = math.radians(rot_deg)
    c, s = math.cos(phi), math.sin(phi)
    dx, dy = (p0 - p1) / 2
    x1, y1 = c * dx + s * dy, -s * dx + c * dy
    rx, ry = abs(rx), abs(ry)
    lam = x1**2 / rx**2 + y1**2 / ry**2
    if lam > 1:
        rx, ry = rx * math.sqrt(lam), ry * math.sqrt(lam)
    num = rx**2 * ry**2 - rx**2 * y1**2 - ry**2 * x1**2
    coef = math.sqrt(max(num, 0.0) / (rx**2 * y1**2 + ry**2 * x1**2))
    if large == sweep:
        coef = -coef
    cx1, cy1 = coef * rx * y1 / ry, -coef * ry * x1 / rx
    center = np.array([c * cx1 - s * cy1, s * cx1 + c * cy1]) + (p0 + p1) / 2

    def ang(u, v):
        return math.atan2(u[0] * v[1] - u[1] * v[0], u[0] * v[0] + u[1] * v[1])

    u = np.array([(x1 - cx1) / rx, (y1 - cy1) / ry])
    v = np.array([(-x1 - cx1) / rx, (-y1 - cy1) / ry])
    t0, dt = ang([1, 0], u), ang(u, v)
    if not sweep and dt > 0:
        dt -= 2 * math.pi
    elif sweep and dt < 0:
        dt += 2 * math.pi
    if abs(rx - ry) <= 1e-12 * max(rx, ry):
        return Arc(center, rx, t0 + phi, t0 + phi + dt)
    t = t0 + dt * np.linspace(0, 1, 129)
    pts = center + np.column_stack([rx * np.cos(t) * c - ry * np.sin(t) * s,
                                    rx * np.cos(t) * s + ry * np.sin(t) * c])
    pts[0], pts[-1] = p0, p1
    return _sampled_spline(pts)


def _svg_path_pieces(d):
    sc = _PathScanner(d)
    pieces = []
    cur = start = np.zeros(2)
    last_ctrl, last_cmd = None, None
    cmd = sc.command()
    if cmd is None and not sc.done():
        raise InputError("SVG path: data must start with a command (M)")
    while cmd is not None:
        rel = cmd.islower()
        C = cmd.upper()
        base = lambda: cur if rel else np.zeros(2)  # noqa: E731

        def pt():
            x = sc.number()
            return base() + np.array([x, sc.number()])

        first = True
        while first or sc.more():
            if C == "Z":
                if np.linalg.norm(cur - start) > 0:
                    pieces.append(Line(cur, start))
                cur = start
                last_ctrl = None
                break
            if C == "M":
                cur = start = pt()
                C = "L"  # further pairs are implicit lines
                first = False
                continue
            if C in "LHV":
                if C == "L":
                    nxt = pt()
                elif C == "H":
                    nxt = np.array([sc.number() + (cur[0] if rel else 0.0), cur[1]])
                else:
                    nxt = np.array([cur[0], sc.number() + (cur[1] if rel else 0.0)])
                if np.linalg.norm(nxt - cur) > 0:
                    pieces.append(Line(cur, nxt))
                cur, last_ctrl = nxt, None
            elif C in "CS":
                if C == "C":
                    c1 = pt()
                else:
                    c1 = 2 * cur - last_ctrl if last_cmd in "CS" and last_ctrl is not None else cur
                c2, end = pt(), pt()
                pieces.append(_bezier([cur, c1, c2, end]))
                cur, last_ctrl = end, c2
            elif C in "QT":
                if C == "Q":
                    c1 = pt()
                else:
                    c1 = 2 * cur - last_ctrl if last_cmd in "QT" and last_ctrl is not None else cur
                end = pt()
                pieces.append(_bezier([cur, c1, end]))
                cur, last_ctrl = end, c1
            elif C == "A":
                rx, ry, rot = sc.number(), sc.number(), sc.number()
                large, sweep = sc.flag(), sc.flag()
                end = pt()
                pieces.append(_svg_arc(cur, rx, ry, rot, large, sweep, end))
                cur, last_ctrl = end, None
            else:
                raise InputError(f"SVG path: unsupported command {cmd!r}")
            last_cmd = C
            first = False
        last_cmd = C
        cmd = sc.command()
        if cmd is None and not sc.done():
            raise InputError(f"SVG path: cannot read {sc.d[sc.i:sc.i + 20]!r}")
    return pieces


def _read_svg(path):
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise InputError(f"hopper.file = {path}: not a readable SVG file ({exc})") from exc
    pieces = []

    def visit(el):
        tag = el.tag.rsplit("}", 1)[-1]
        if tag in ("defs", "clipPath", "mask", "symbol", "marker", "pattern"):
            return
        if el.get("transform"):
            raise InputError(f"hopper.file = {path}: <{tag}> has a transform; apply/flatten "
                             "transforms in the editor before export")
        f = lambda k: float(el.get(k, "0"))  # noqa: E731
        if tag == "path":
            pieces.extend(_svg_path_pieces(el.get("d", "")))
        elif tag in ("polygon", "polyline"):
            nums = [float(x) for x in _NUM.findall(el.get("points", ""))]
            pts = np.array(nums).reshape(-1, 2)
            n = len(pts)
            for i in range(n if tag == "polygon" else n - 1):
                if np.linalg.norm(pts[(i + 1) % n] - pts[i]) > 0:
                    pieces.append(Line(pts[i], pts[(i + 1) % n]))
        elif tag == "rect":
            if float(el.get("rx", "0") or 0) or float(el.get("ry", "0") or 0):
                raise InputError(f"hopper.file = {path}: rounded <rect> is not supported; "
                                 "convert it to a path")
            x, y, w, h = f("x"), f("y"), f("width"), f("height")
            c = np.array([(x, y), (x + w, y), (x + w, y + h), (x, y + h)])
            pieces.extend(Line(c[i], c[(i + 1) % 4]) for i in range(4))
        elif tag == "circle":
            pieces.append(Arc((f("cx"), f("cy")), f("r"), 0.0, 2 * math.pi))
        for child in el:
            visit(child)

    visit(root)
    if not pieces:
        raise InputError(f"hopper.file = {path}: no path, polygon, rect or circle found")
    # SVG's y axis points down: mirror so that the outline looks as it is drawn
    return [_mirror_y(p) for p in pieces]


def _mirror_y(piece):
    if piece.kind == "line":
        return Line(piece.p0 * [1, -1], piece.p1 * [1, -1])
    if piece.kind == "arc":
        return Arc(piece.center * [1, -1], piece.radius, -piece.angle0, -piece.angle1)
    if piece.tck is not None:
        t, c, k = piece.tck
        return Spline.from_bspline(t, c * [1, -1], k)
    return Spline(piece.points * [1, -1], piece.periodic, piece.degree)


# ---- point lists -----------------------------------------------------------------------
def _read_points(path, spline=False):
    groups, cur = [], []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, raw in enumerate(fh, 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                if cur:
                    groups.append(cur)
                    cur = []
                continue
            fields = [x for x in re.split(r"[,;\s]+", line) if x]
            try:
                vals = [float(x) for x in fields]
            except ValueError:
                if not groups and not cur:
                    continue  # a header line
                raise InputError(f"hopper.file = {path}: line {lineno} is not a point: {line!r}")
            if len(vals) not in (2, 3):
                raise InputError(f"hopper.file = {path}: line {lineno} has {len(vals)} values; "
                                 "expected X, Y (or X, Y, Z)")
            cur.append(vals[:2])
    if cur:
        groups.append(cur)
    if not groups:
        raise InputError(f"hopper.file = {path}: no points")
    if len(groups) > 1:
        raise InputError(f"hopper.file = {path}: found {len(groups)} loops (blocks separated by "
                         "blank lines); the cross-section must be one loop")
    pts = np.array(groups[0], dtype=float)
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise InputError(f"hopper.file = {path}: an outline needs at least 3 points")
    if spline:
        return [Spline(pts, periodic=True, degree=3)]
    return [Line(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]


# ---- STEP / IGES / BREP ------------------------------------------------------------------
def _occ_piece(gmsh, tag):
    """One OCC curve as a piece, from its type and samples of its parametrisation."""
    kind = gmsh.model.getType(1, tag)
    lo, hi = gmsh.model.getParametrizationBounds(1, tag)
    n = 257
    t = np.linspace(lo[0], hi[0], n)
    xyz = np.array(gmsh.model.getValue(1, tag, list(map(float, t)))).reshape(-1, 3)
    xy = xyz[:, :2]
    if kind == "Line":
        return Line(xy[0], xy[-1])
    if kind == "Circle":
        a, b, c = xy[0], xy[n // 2], xy[-1]
        if np.linalg.norm(a - c) < 1e-12 * np.ptp(xy):  # full circle: use a quarter point
            c = xy[n // 4]
        center = _circumcenter(a, b, c)
        r = float(np.linalg.norm(a - center))
        ang = np.unwrap(np.arctan2(xy[:, 1] - center[1], xy[:, 0] - center[0]))
        return Arc(center, r, ang[0], ang[-1])
    return _recognised(xy)


def _recognised(xy, rel_tol=1e-9):
    """Samples of a curve of unknown kind: a line or circle arc if they are one, else a spline.

    OCC returns plane sections of planar or conical faces as B-splines; recognising
    them keeps flat walls straight and round walls circular in the mesh.
    """
    size = float(np.linalg.norm(np.ptp(xy, axis=0)))
    chord = xy[-1] - xy[0]
    L = float(np.linalg.norm(chord))
    if L > 0:
        off = np.abs((xy[:, 0] - xy[0, 0]) * chord[1] - (xy[:, 1] - xy[0, 1]) * chord[0]) / L
        if off.max() <= rel_tol * size:
            return Line(xy[0], xy[-1])
    n = len(xy)
    a, b, c = xy[0], xy[n // 3], xy[(2 * n) // 3]
    with np.errstate(all="ignore"):
        center = _circumcenter(a, b, c)
    if np.all(np.isfinite(center)):
        r = np.linalg.norm(xy - center, axis=1)
        if np.ptp(r) <= rel_tol * size:
            ang = np.unwrap(np.arctan2(xy[:, 1] - center[1], xy[:, 0] - center[0]))
            return Arc(center, float(r.mean()), ang[0], ang[-1])
    return _sampled_spline(xy)


def _circumcenter(a, b, c):
    d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    ux = ((a @ a) * (b[1] - c[1]) + (b @ b) * (c[1] - a[1]) + (c @ c) * (a[1] - b[1])) / d
    uy = ((a @ a) * (c[0] - b[0]) + (b @ b) * (a[0] - c[0]) + (c @ c) * (b[0] - a[0])) / d
    return np.array([ux, uy])


def _occ_import(gmsh, path):
    try:
        ents = gmsh.model.occ.importShapes(path)
        gmsh.model.occ.synchronize()
    except Exception as exc:  # noqa: BLE001 - gmsh raises a bare Exception
        raise InputError(f"hopper.file = {path}: OpenCASCADE could not read it ({exc})") from exc
    if not ents:
        raise InputError(f"hopper.file = {path}: the file holds no shapes")
    return ents


def _read_occ(path):
    """``("planar", pieces, z)`` or ``("surface", [(z, pieces), (z, pieces)])`` in drawing units."""
    from .mesh import gmsh_session

    with gmsh_session() as gmsh:
        _occ_import(gmsh, path)
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(-1, -1)
        size = math.hypot(x1 - x0, y1 - y0)
        if z1 - z0 <= 1e-9 * max(size, 1e-300):
            faces = gmsh.model.getEntities(2)
            if faces:
                bnd = gmsh.model.getBoundary(faces, combined=True, oriented=False)
                curves = sorted({abs(t) for d, t in bnd if d == 1})
            else:
                curves = [t for _, t in gmsh.model.getEntities(1)]
            return "planar", [_occ_piece(gmsh, c) for c in curves], 0.5 * (z0 + z1)
        if gmsh.model.getEntities(3):
            raise InputError(f"hopper.file = {path}: holds a solid; give the hopper's wall surface "
                             "(or a planar outline)")
        walls = gmsh.model.getEntities(2)
        if not walls:
            raise InputError(f"hopper.file = {path}: not planar and has no surfaces to slice")
        heights = [z0 + 0.25 * (z1 - z0), z0 + 0.75 * (z1 - z0)]
        sections = []
        for z in heights:
            sections.append((z, _slice(gmsh, walls, z, (x0, y0, x1, y1))))
        return "surface", sections, None


def _slice(gmsh, walls, z, box):
    """Curves where the plane ``x3 = z`` cuts the wall surfaces (OCC fragment)."""
    occ = gmsh.model.occ
    x0, y0, x1, y1 = box
    pad = 0.5 * max(x1 - x0, y1 - y0) + 1.0
    plane = occ.addRectangle(x0 - pad, y0 - pad, z, x1 - x0 + 2 * pad, y1 - y0 + 2 * pad)
    out, out_map = occ.fragment(list(walls), [(2, plane)], removeObject=False, removeTool=True)
    occ.synchronize()
    wall_parts = {t for m in out_map[: len(walls)] for d, t in m if d == 2}
    plane_parts = {t for d, t in out_map[len(walls)] if d == 2}
    curves = []
    for _, c in gmsh.model.getEntities(1):
        up, _ = gmsh.model.getAdjacencies(1, c)
        up = set(int(u) for u in up)
        if up & wall_parts and up & plane_parts:
            bb = gmsh.model.getBoundingBox(1, c)
            if abs(bb[2] - z) < 1e-7 * pad and abs(bb[5] - z) < 1e-7 * pad:
                curves.append(c)
    pieces = [_occ_piece(gmsh, c) for c in curves]
    # leave the model as imported for the next slice
    occ.remove([(2, t) for t in plane_parts], recursive=True)
    occ.synchronize()
    return pieces


# ---- placement -----------------------------------------------------------------------------
def read_drawing(path, units, layer=None, spline=False, name=None):
    """The closed outline drawn in ``path``, in metres, in the drawing's own frame.

    Returns:
        ``(PlanarOutline, z)``: ``z`` is the elevation of a planar STEP/IGES/BREP
        outline (metres) or ``None``; the outline's axis is the drawing origin.

    Raises:
        InputError: units missing, unknown format, unreadable file, open outline,
            several loops, or a STEP hopper surface (use :func:`read_outline`).
    """
    scale = _unit_scale(units, path)
    fmt = _format_of(path)
    name = name or os.path.basename(str(path))
    z = None
    if fmt == "dxf":
        pieces = _read_dxf(path, units, layer)
    elif fmt == "svg":
        pieces = _read_svg(path)
    elif fmt == "points":
        pieces = _read_points(path, spline)
    else:
        kind, pieces, z = _read_occ(path)
        if kind != "planar":
            raise InputError(f"hopper.file = {path}: a 3D hopper surface, not a planar outline")
    outline = _loop_outline(pieces, scale, name, {"file": str(path), "format": fmt, "units": units})
    return outline, (None if z is None else z * scale)


def _loop_outline(pieces, scale, name, source):
    """Chained, scaled to metres, counter-clockwise, starting at its lowest-leftmost vertex.

    The canonical start makes one geometry read from any format give the same gmsh
    input, hence the same mesh.
    """
    loop = chain_pieces(pieces, name)
    out = PlanarOutline([p.mapped(scale, np.zeros(2)) for p in loop], (0.0, 0.0), name, source)
    starts = np.array([p.start for p in out.pieces])
    key = np.round(starts / max(out.size, 1e-300), 9)
    first = int(np.lexsort((key[:, 0], key[:, 1]))[0])
    out.pieces = out.pieces[first:] + out.pieces[:first]
    return out


def place_outline(drawing, height, apex=(0.0, 0.0)):
    """Cross-section on ``x3 = 1`` from a drawing ``height`` above the apex (metres).

    Args:
        drawing: outline in metres, drawing frame.
        height: height of the drawing plane above the apex (> 0, metres).
        apex: the apex's foot in the drawing frame (metres).
    """
    height = float(height)
    if not (math.isfinite(height) and height > 0):
        raise InputError(f"hopper.height = {height}: the outline plane must lie above the apex "
                         "(positive height)")
    apex = np.asarray(apex, dtype=float).reshape(2)
    out = drawing.mapped(1.0 / height, -apex / height, axis=(0.0, 0.0))
    out.source.update(height_m=height, apex_m=apex.tolist())
    return out


def _centroid(outline):
    poly = outline.polygon(tol=1e-6 * outline.size)
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    A = 0.5 * cr.sum()
    return np.array([((x + xn) * cr).sum(), ((y + yn) * cr).sum()]) / (6 * A)


def _distance_to_polyline(points, poly):
    a, b = poly, np.roll(poly, -1, axis=0)
    d = b - a
    L2 = np.maximum((d * d).sum(axis=1), 1e-300)
    best = np.full(len(points), np.inf)
    for s in range(0, len(points), 256):
        p = points[s : s + 256, None, :]
        t = np.clip(((p - a) * d).sum(axis=2) / L2, 0.0, 1.0)
        dist = np.linalg.norm(a + t[..., None] * d - p, axis=2)
        best[s : s + 256] = dist.min(axis=1)
    return best


def outline_from_sections(rim, z_rim, outlet, z_outlet, rel_tol=1e-3, name=None):
    """Apex and cross-section on ``x3 = 1`` from two parallel sections of one hopper.

    A self-similar hopper (a cone from one apex over a closed curve) has every
    horizontal section a scaled copy of the others about the apex's vertical: the
    outlet is ``a + s (rim - a)``.  ``s`` comes from the area ratio, the apex foot
    ``a`` from the centroids, then the scaled rim is compared with the outlet.

    Args:
        rim, outlet: outlines in metres in one drawing frame.
        z_rim, z_outlet: their elevations (metres), ``z_outlet < z_rim``.
        rel_tol: largest accepted deviation (Hausdorff distance / outlet size).

    Returns:
        :class:`PlanarOutline` on ``x3 = 1`` with ``source`` holding the apex
        (``apex_m`` foot, ``apex_z_m``), ``height_m`` of the rim and the deviation.

    Raises:
        InputError: equal elevations, widening downward, or not self-similar.
    """
    name = name or rim.name
    dz = float(z_rim) - float(z_outlet)
    if not (math.isfinite(dz) and dz > 0):
        raise InputError(f"{name}: the rim must lie above the outlet (z_rim = {z_rim}, "
                         f"z_outlet = {z_outlet})")
    s = math.sqrt(outlet.area() / rim.area())
    if s >= 1.0 - 1e-6:
        raise InputError(f"{name}: the outlet is not smaller than the rim (area ratio "
                         f"{s * s:.4g}); a converging hopper narrows downward toward its apex")
    c_r, c_o = _centroid(rim), _centroid(outlet)
    apex = (c_o - s * c_r) / (1.0 - s)
    height = dz / (1.0 - s)  # rim's height above the apex
    predicted = rim.mapped(s, (1.0 - s) * apex)
    tol_size = outlet.size
    p_pred = predicted.boundary_points(1200)
    p_out = outlet.boundary_points(1200)
    d1 = _distance_to_polyline(p_pred, outlet.polygon(tol=1e-6 * tol_size))
    d2 = _distance_to_polyline(p_out, predicted.polygon(tol=1e-6 * tol_size))
    dev = max(d1.max(), d2.max())
    if dev > rel_tol * tol_size:
        where = p_pred[np.argmax(d1)] if d1.max() >= d2.max() else p_out[np.argmax(d2)]
        raise InputError(
            f"{name}: not self-similar: the outlet differs from the rim scaled about a common "
            f"apex by {dev:.4g} m ({100 * dev / tol_size:.3g}% of its size, tolerance "
            f"{100 * rel_tol:.3g}%) near {_fmt(where)} m; the walls are not a cone from one apex "
            "(e.g. a transition hopper, square top and round outlet), so there is no "
            "similarity solution")
    out = place_outline(rim, height, apex)
    out.source.update(apex_z_m=float(z_rim) - height, section_ratio=s,
                      self_similarity_deviation=float(dev / tol_size))
    return out


def read_outline(path, units=None, height=None, apex=(0.0, 0.0), outlet=None, z_rim=None,
                 z_outlet=None, layer=None, spline=False, rel_tol=1e-3, validate=True):
    """Cross-section on ``x3 = 1`` from a CAD file, validated.

    Exactly one placement: ``height`` (+ ``apex``) for a drawing; ``outlet`` (second
    drawing) with ``z_rim`` and ``z_outlet``; or nothing for a STEP/IGES/BREP hopper
    surface (sliced at a quarter and three quarters of its height).  All lengths
    (``height``, ``apex``, ``z_*``) are in the drawing ``units``.

    Raises:
        InputError: as :func:`read_drawing`, :func:`outline_from_sections` and
            :meth:`PlanarOutline.validate`, or a missing/ambiguous placement.
    """
    scale = _unit_scale(units, path)
    name = os.path.basename(str(path))
    fmt = _format_of(path)
    if fmt == "occ" and outlet is None:
        kind, data, z = _read_occ(path)
        if kind == "surface":
            if height is not None:
                raise InputError(f"hopper.height: {name} is a hopper surface; its apex is computed, "
                                 "do not give a height")
            (z_lo, lo), (z_hi, hi) = data
            src = {"file": str(path), "format": fmt, "units": units}
            top = _loop_outline(hi, scale, name, dict(src))
            low = _loop_outline(lo, scale, name, dict(src))
            out = outline_from_sections(top, z_hi * scale, low, z_lo * scale, rel_tol, name)
            out.source.update(placement="surface slices", slices_m=[z_lo * scale, z_hi * scale])
            return out.validate() if validate else out
    if outlet is not None:
        if z_rim is None or z_outlet is None:
            raise InputError("hopper.z_rim and hopper.z_outlet are needed with an outlet section")
        rim, _ = read_drawing(path, units, layer, spline)
        low, _ = read_drawing(outlet, units, layer, spline)
        out = outline_from_sections(rim, float(z_rim) * scale, low, float(z_outlet) * scale,
                                    rel_tol, name)
        out.source.update(placement="two sections", outlet_file=str(outlet))
    else:
        if height is None:
            raise InputError(f"hopper.height missing for {name}: give the outline plane's height "
                             "above the apex (or an outlet section)")
        drawing, _ = read_drawing(path, units, layer, spline)
        out = place_outline(drawing, float(height) * scale, np.asarray(apex, dtype=float) * scale)
        out.source.update(placement="height")
    return out.validate() if validate else out


def outline_from_table(hopper, base_dir="."):
    """``read_outline`` from a scene's ``[hopper]`` table (``shape = "outline"``).

    Keys: ``file`` (relative to ``base_dir``), ``units``, then ``height`` and
    optional ``apex = [x, y]``, or ``outlet_file``, ``z_rim``, ``z_outlet``;
    optional ``layer`` (DXF), ``spline`` (point lists), ``similarity_tol``.
    """
    if "file" not in hopper:
        raise InputError("hopper.file missing: shape = 'outline' needs a drawing")

    def resolve(p):
        return p if os.path.isabs(p) else os.path.join(base_dir, p)

    return read_outline(
        resolve(hopper["file"]), hopper.get("units"), height=hopper.get("height"),
        apex=hopper.get("apex", (0.0, 0.0)),
        outlet=resolve(hopper["outlet_file"]) if hopper.get("outlet_file") else None,
        z_rim=hopper.get("z_rim"), z_outlet=hopper.get("z_outlet"), layer=hopper.get("layer"),
        spline=bool(hopper.get("spline", False)), rel_tol=float(hopper.get("similarity_tol", 1e-3)))
