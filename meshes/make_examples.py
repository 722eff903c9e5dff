"""Regenerate the example hopper outlines in this folder (small CAD files, millimetres).

Run from the project root:  .venv/bin/python meshes/make_examples.py
Needs ezdxf (DXF) and gmsh (STEP).  Every drawing is a horizontal section
``HEIGHT = 500 mm`` above the apex, apex foot at the drawing origin, unless said
otherwise; ``meshes/README.md`` lists what each file is for.
"""

import math
import os

import ezdxf
import gmsh

HERE = os.path.dirname(os.path.abspath(__file__))
HEIGHT = 500.0  # mm above the apex

SQUARE = [(-200, -200), (200, -200), (200, 200), (-200, 200)]            # half-angles 21.8..29.5 deg
SLOT = [(-300, -75), (300, -75), (300, 75), (-300, 75)]                  # 6 : 1.5 slot
CHAMFER = [(-200 + 60, -200), (200 - 60, -200), (200, -200 + 60), (200, 200 - 60),
           (200 - 60, 200), (-200 + 60, 200), (-200, 200 - 60), (-200, -200 + 60)]
# L-shape with the axis in one arm: not star-shaped about it
L_SHAPE = [(-400, -100), (100, -100), (100, 100), (-200, 100), (-200, 400), (-400, 400)]
CONE_RADIUS = HEIGHT * math.tan(math.radians(30.0))                     # theta_w = 30 deg


def path(name):
    return os.path.join(HERE, name)


def dxf_doc():
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = 4  # millimetres
    return doc


def write_polygon_dxf(name, pts, bulges=None):
    doc = dxf_doc()
    pts = [(x, y, b) for (x, y), b in zip(pts, bulges or [0.0] * len(pts))]
    doc.modelspace().add_lwpolyline(pts, format="xyb", close=True)
    doc.saveas(path(name))


def write_lines_dxf(name, pts):
    """Separate LINE entities, shuffled and some reversed: the reader must chain them."""
    doc = dxf_doc()
    msp = doc.modelspace()
    n = len(pts)
    for i in (2, 0, 3, 1)[:n] if n == 4 else range(n):
        a, b = pts[i], pts[(i + 1) % n]
        msp.add_line(b, a) if i % 2 else msp.add_line(a, b)
    doc.saveas(path(name))


def write_csv(name, pts, header="x_mm,y_mm"):
    with open(path(name), "w") as fh:
        fh.write(f"# hopper cross-section {HEIGHT:g} mm above the apex; units mm\n{header}\n")
        for x, y in pts:
            fh.write(f"{x:.10g},{y:.10g}\n")


def write_svg(name, d, size=600):
    h = size / 2
    with open(path(name), "w") as fh:
        fh.write(f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}mm" height="{size}mm" '
                 f'viewBox="{-h} {-h} {size} {size}">\n  <path d="{d}" fill="none" stroke="black"/>\n'
                 "</svg>\n")


# ---- files as common drawing tools export them ---------------------------------------------
PX_PER_MM = 96 / 25.4  # Inkscape's user unit is the CSS pixel in older documents

INKSCAPE_HEAD = (
    '<?xml version="1.0" encoding="UTF-8" standalone="no"?>\n'
    '<svg xmlns="http://www.w3.org/2000/svg"\n'
    '   xmlns:sodipodi="http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd"\n'
    '   xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape"\n'
    '   width="{w}mm" height="{w}mm" viewBox="0 0 {vb!r} {vb!r}" version="1.1"\n'
    '   inkscape:version="{version}" sodipodi:docname="{name}">\n'
    '  <sodipodi:namedview id="namedview1" inkscape:document-units="mm" showgrid="false"/>\n'
    '  <defs id="defs1"/>\n')


def write_inkscape_svg(name, body, user_units_per_mm=1.0, version="1.3.2 (091e20e, 2023-11-25)"):
    """An SVG as Inkscape saves it: a page 600 mm square, origin at its top-left corner.

    The drawing sits in a layer translated to the page centre, so the apex foot
    (the page centre) is at (300, -300) mm in the reader's y-up frame.
    """
    w = 2 * 300
    with open(path(name), "w") as fh:
        fh.write(INKSCAPE_HEAD.format(w=w, vb=w * user_units_per_mm, version=version, name=name))
        fh.write(body)
        fh.write("</svg>\n")


def layer(content, transform):
    return (f'  <g inkscape:label="Layer 1" inkscape:groupmode="layer" id="layer1" '
            f'transform="{transform}">\n{content}  </g>\n')


def svg_polygon_d(pts):
    # SVG's y axis points down: write -y so the file shows the same picture
    return "M " + " L ".join(f"{x:g},{-y:g}" for x, y in pts) + " Z"


def occ_wire(pts, z):
    occ = gmsh.model.occ
    tags = [occ.addPoint(x, y, z) for x, y in pts]
    lines = [occ.addLine(tags[i], tags[(i + 1) % len(tags)]) for i in range(len(tags))]
    return occ.addWire(lines)


def planar_face(occ, pts, z):
    tags = [occ.addPoint(x, y, z) for x, y in pts]
    lines = [occ.addLine(tags[i], tags[(i + 1) % len(tags)]) for i in range(len(tags))]
    return occ.addPlaneSurface([occ.addCurveLoop(lines)])


def write_step(name, build):
    gmsh.initialize([], False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add(name)
    build(gmsh.model.occ)
    gmsh.model.occ.synchronize()
    gmsh.write(path(name))
    gmsh.finalize()


def scaled(pts, s, shift=(0.0, 0.0)):
    return [(shift[0] + s * x, shift[1] + s * y) for x, y in pts]


def write_wall_step(name, pts, z_low):
    """The ruled wall of the pyramid over ``pts`` (at HEIGHT) from ``z_low`` up, apex at 0."""
    write_step(name, lambda occ: occ.addThruSections(
        [occ_wire(scaled(pts, z_low / HEIGHT), z_low), occ_wire(pts, HEIGHT)],
        makeSolid=False, makeRuled=True))


def main():
    # square pyramid: same section in four formats, plus the pyramid's wall itself
    write_polygon_dxf("square.dxf", SQUARE)
    write_csv("square.csv", SQUARE)
    write_svg("square.svg", svg_polygon_d(SQUARE))
    write_step("square.step", lambda occ: planar_face(occ, SQUARE, HEIGHT))
    # the wall between z = 100 and z = 500 mm, apex at the origin
    write_wall_step("square_pyramid_wall.step", SQUARE, 100.0)

    # rectangular slot hopper (separate LINE entities) and its wall
    write_lines_dxf("slot.dxf", SLOT)
    write_csv("slot.csv", SLOT)
    write_wall_step("slot_wall.step", SLOT, 150.0)

    # chamfered square, and a square with rounded corners (polyline bulges / SVG arcs)
    write_polygon_dxf("chamfered_square.dxf", CHAMFER)
    write_svg("chamfered_square.svg", svg_polygon_d(CHAMFER))
    b = math.tan(math.radians(90.0) / 4)  # a quarter circle per corner
    write_polygon_dxf("rounded_square.dxf", CHAMFER, [0, b, 0, b, 0, b, 0, b])
    r = 60.0
    write_svg("rounded_square.svg",
              f"M -140,200 L 140,200 A {r},{r} 0 0 0 200,140 L 200,-140 A {r},{r} 0 0 0 140,-200 "
              f"L -140,-200 A {r},{r} 0 0 0 -200,-140 L -200,140 A {r},{r} 0 0 0 -140,200 Z")

    # L-shaped (not star-shaped about its re-entrant corner region)
    write_polygon_dxf("l_shape.dxf", L_SHAPE)
    write_csv("l_shape.csv", L_SHAPE)
    write_svg("l_shape.svg", svg_polygon_d(L_SHAPE))

    # circle: the cone theta_w = 30 deg (compare with the radial solution)
    doc = dxf_doc()
    doc.modelspace().add_circle((0, 0), CONE_RADIUS)
    doc.saveas(path("circle.dxf"))

    # two sections of an off-centre pyramid: apex foot (30, -20) mm, apex at z = 0
    apex = (30.0, -20.0)
    write_polygon_dxf("offset_pyramid_rim.dxf", scaled(SQUARE, 1.0, apex))      # z = 500
    write_polygon_dxf("offset_pyramid_outlet.dxf", scaled(SQUARE, 0.3, apex))   # z = 150

    # transition hopper: square top (z = 500), round outlet (z = 100): NOT self-similar
    def transition(occ):
        top = occ_wire(SQUARE, HEIGHT)
        # the round outlet as four quarter arcs facing the square's four sides: ruled faces
        c = occ.addPoint(0, 0, 100.0)
        ends = [occ.addPoint(60 * math.cos(a), 60 * math.sin(a), 100.0)
                for a in (math.radians(-135 + 90 * k) for k in range(4))]
        arcs = [occ.addCircleArc(ends[k], c, ends[(k + 1) % 4]) for k in range(4)]
        occ.remove([(0, c)])
        occ.addThruSections([occ.addWire(arcs), top], makeSolid=False, makeRuled=True)

    write_step("transition_wall.step", transition)
    write_polygon_dxf("transition_rim.dxf", SQUARE)
    doc = dxf_doc()
    doc.modelspace().add_circle((0, 0), 60.0)
    doc.saveas(path("transition_outlet.dxf"))

    write_tool_examples()


def write_tool_examples():
    """The shapes above (and a few more) as Inkscape, LibreCAD and FreeCAD write them."""
    # Inkscape 0.92: px user units (viewBox 2267.7 wide for 600 mm), a translated layer and
    # a path with its own matrix (turn by 90 degrees, mm -> px); relative commands
    k = PX_PER_MM
    c = 300 * k
    write_inkscape_svg("inkscape_square.svg", layer(
        f'    <path style="fill:none;stroke:#000000;stroke-width:0.26458" id="path1" '
        f'transform="matrix(0,{k!r},{-k!r},0,0,0)" d="m -200,-200 h 400 v 400 h -400 z"/>\n',
        f"translate({c!r},{c!r})"), user_units_per_mm=k, version="0.92.4 (5da689c313, 2019-01-14)")
    # Inkscape 1.x: mm user units, a rounded <rect> in a translated layer
    write_inkscape_svg("inkscape_rounded_square.svg", layer(
        '    <rect style="fill:none;stroke:#000000" id="rect1" x="-200" y="-200" width="400" '
        'height="400" rx="60" ry="60"/>\n', "translate(300,300)"))
    # a circle converted to a path (four arcs, the implicit repetition of 'a'), scaled by
    # its group from a unit circle
    r = CONE_RADIUS
    write_inkscape_svg("inkscape_circle.svg", layer(
        '    <g id="g1" transform="scale(2)">\n'
        f'      <path id="path2" sodipodi:type="arc" d="m {r / 2!r},0 a {r / 2!r},{r / 2!r} 0 0 1 '
        f'{-r / 2!r},{r / 2!r} {r / 2!r},{r / 2!r} 0 0 1 {-r / 2!r},{-r / 2!r} {r / 2!r},{r / 2!r} '
        f'0 0 1 {r / 2!r},{-r / 2!r} {r / 2!r},{r / 2!r} 0 0 1 {r / 2!r},{r / 2!r} z"/>\n'
        '    </g>\n', "translate(300,300)"))

    # LibreCAD, DXF R12: a slot with round ends, one 2D POLYLINE with bulges (semicircles,
    # bulge 1) inside a block that is INSERTed at the origin; R12 has no $INSUNITS
    doc = ezdxf.new("R12")
    block = doc.blocks.new("SLOT")
    block.add_polyline2d([(-225, -75, 0), (225, -75, 1), (225, 75, 0), (-225, 75, 1)],
                         format="xyb", close=True)
    doc.modelspace().add_blockref("SLOT", (0, 0))
    doc.saveas(path("librecad_slot.dxf"))
    # LibreCAD: a closed (periodic) cubic SPLINE: the first three poles repeated at the
    # end, uniform knots
    doc = dxf_doc()
    doc.modelspace().add_spline().set_closed(
        [(250, 0, 0), (150, 220, 0), (-120, 240, 0), (-260, 0, 0), (-120, -240, 0), (150, -220, 0)],
        degree=3)
    doc.saveas(path("librecad_spline.dxf"))

    # FreeCAD: an elliptical hopper, one closed ELLIPSE (semi-axes 250 and 150 mm, the
    # major axis at 30 degrees)
    doc = dxf_doc()
    a = 250.0
    doc.modelspace().add_ellipse((0, 0), (a * math.cos(math.radians(30)),
                                          a * math.sin(math.radians(30)), 0), ratio=0.6)
    doc.saveas(path("freecad_ellipse.dxf"))
    # FreeCAD: a D-shape, the right half of an ellipse (an ELLIPSE arc) closed by a
    # clamped cubic SPLINE that leaves and meets it tangentially: no corners
    doc = dxf_doc()
    msp = doc.modelspace()
    msp.add_ellipse((0, 0), (0, 250, 0), ratio=0.8, start_param=math.pi, end_param=2 * math.pi)
    msp.add_open_spline([(0, 250, 0), (-200, 250, 0), (-200, -250, 0), (0, -250, 0)], degree=3)
    doc.saveas(path("freecad_d_shape.dxf"))


if __name__ == "__main__":
    main()
