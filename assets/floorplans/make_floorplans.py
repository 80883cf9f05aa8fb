"""Draw the bundled example floor plans: one office, three ways (ROS occupancy map, DXF, SVG).

How they were made: ``python assets/floorplans/make_floorplans.py`` (from the repository root)
writes, next to this script,

* ``office.yaml`` + ``office.png``: a ROS map_server map, 0.05 m per pixel, of a 30 m x 20 m office:
  a corridor, six rooms with 1 m doors, 0.2 m walls, two pillars, and two desks that touch at one
  corner (holes touching at a point); outside the building the map is unknown (grey), as a SLAM
  map would be.  Import: ``python -m sim import assets/floorplans/office.yaml -o office.json``.
* ``office.dxf``: the same rooms in millimetres ($INSUNITS = 4): the outline as a closed LWPOLYLINE,
  interior walls as closed polylines on layer WALLS, one wall drawn as four LINE entities, desks
  and a round column (bulged polyline) on layer FURNITURE, and dimension lines on layer NOTES that
  an import should skip.  Import: ``... office.dxf --layer WALLS --layer FURNITURE --scale 0.001
  --units m``.
* ``office.svg``: the same plan drawn in centimetres, y down, inside a group ``scale(0.5)`` and a
  viewBox of half the size (so one user unit of the root is 2 cm), with a curved reception desk
  (cubic Béziers) and a round column (arcs).  Import: ``... office.svg --scale 0.02 --units m``.

Then ``python assets/floorplans/make_floorplans.py --environment`` imports the map into
``assets/environments/office.json``, the environment of ``assets/scenarios/office.toml``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RES = 0.05  # metres per pixel
W, H = 30.0, 20.0  # the building, metres
T = 0.2  # wall thickness

# Interior walls as rectangles (x0, y0, x1, y1) in metres; doors are the gaps between them.
# The corridor runs along 8.5 <= y <= 11.5; rooms above and below, three each, 10 m wide.
WALLS = [
    # corridor walls, with 1 m doors at x = 4-5, 14-15, 24-25 (south) and x = 6-7, 16-17, 26-27 (north)
    (0.0, 8.5 - T, 4.0, 8.5),
    (5.0, 8.5 - T, 14.0, 8.5),
    (15.0, 8.5 - T, 24.0, 8.5),
    (25.0, 8.5 - T, 30.0, 8.5),
    (0.0, 11.5, 6.0, 11.5 + T),
    (7.0, 11.5, 16.0, 11.5 + T),
    (17.0, 11.5, 26.0, 11.5 + T),
    (27.0, 11.5, 30.0, 11.5 + T),
    # room dividers, from the outer walls to the corridor walls
    (10.0 - T / 2, 0.0, 10.0 + T / 2, 8.5 - T),
    (20.0 - T / 2, 0.0, 20.0 + T / 2, 8.5 - T),
    (10.0 - T / 2, 11.5 + T, 10.0 + T / 2, 20.0),
    (20.0 - T / 2, 11.5 + T, 20.0 + T / 2, 20.0),
]
PILLARS = [(12.0, 9.6, 12.4, 10.0), (22.0, 10.0, 22.4, 10.4)]  # in the corridor
DESKS = [(3.0, 3.0, 5.0, 4.0), (5.0, 4.0, 7.0, 5.0)]  # touch at the corner (5, 4)
COLUMN = (15.0, 16.0, 0.3)  # a round column in the north middle room: centre and radius
UNKNOWN = (27.5, 1.0, 28.5, 2.0)  # an unexplored patch inside a room (counts as wall)


def occupancy_map() -> None:
    import imageio.v3 as iio

    margin = 1.0  # unknown border around the building, metres
    cols, rows = round((W + 2 * margin) / RES), round((H + 2 * margin) / RES)
    img = np.full((rows, cols), 205, dtype=np.uint8)  # unknown

    def fill(x0, y0, x1, y1, value):
        c0, c1 = round((x0 + margin) / RES), round((x1 + margin) / RES)
        r1, r0 = rows - round((y0 + margin) / RES), rows - round((y1 + margin) / RES)
        img[r0:r1, c0:c1] = value

    fill(-T, -T, W + T, H + T, 0)  # outer walls
    fill(0.0, 0.0, W, H, 254)  # free inside
    for box in WALLS + PILLARS + DESKS:
        fill(*box, 0)
    cx, cy, r = COLUMN
    yy, xx = np.mgrid[0:rows, 0:cols]
    px, py = (xx + 0.5) * RES - margin, (rows - yy - 0.5) * RES - margin
    img[(px - cx) ** 2 + (py - cy) ** 2 <= r * r] = 0
    fill(*UNKNOWN, 205)
    iio.imwrite(HERE / "office.png", img)
    (HERE / "office.yaml").write_text(
        "# A ROS map_server map drawn by make_floorplans.py (a 30 m x 20 m office).\n"
        "image: office.png\n"
        f"resolution: {RES}\n"
        f"origin: [{-margin}, {-margin}, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n"
        "mode: trinary\n"
    )


def dxf_drawing() -> None:
    import ezdxf

    mm = 1000.0
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = 4
    for name in ("WALLS", "FURNITURE", "NOTES"):
        doc.layers.add(name)
    msp = doc.modelspace()

    def rect(box, layer):
        x0, y0, x1, y1 = (v * mm for v in box)
        msp.add_lwpolyline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], close=True, dxfattribs={"layer": layer})

    msp.add_lwpolyline(
        [(0, 0), (W * mm, 0), (W * mm, H * mm), (0, H * mm)], close=True, dxfattribs={"layer": "WALLS"}
    )
    # walls touching the outline are cut into it: the outline minus the wall rectangles is the free region,
    # so rectangles that reach the outline make notches, as drawn walls do
    for k, box in enumerate(WALLS + PILLARS):
        if k == 1:  # one wall drawn as four LINE entities, in a scrambled order
            x0, y0, x1, y1 = (v * mm for v in box)
            for a, b in [
                ((x1, y1), (x0, y1)),
                ((x0, y0), (x1, y0)),
                ((x0, y1), (x0, y0)),
                ((x1, y0), (x1, y1)),
            ]:
                msp.add_line(a, b, dxfattribs={"layer": "WALLS"})
            continue
        rect(box, "WALLS")
    for box in DESKS:
        rect(box, "FURNITURE")
    cx, cy, r = (v * mm for v in COLUMN)
    # a circle as a closed polyline of two half-circle bulges (bulge 1 = a half circle)
    msp.add_lwpolyline(
        [(cx - r, cy, 0, 0, 1), (cx + r, cy, 0, 0, 1)],
        format="xyseb",
        close=True,
        dxfattribs={"layer": "FURNITURE"},
    )
    msp.add_line((0, -1500), (W * mm, -1500), dxfattribs={"layer": "NOTES"})  # a dimension line
    doc.saveas(HERE / "office.dxf")


def svg_drawing() -> None:
    cm = 100.0  # user units (cm) per metre
    cw, ch = W * cm, H * cm

    def y(v):  # SVG y points down: flip so the drawing matches the map
        return ch - v * cm

    shapes = [f'<rect x="0" y="0" width="{cw:g}" height="{ch:g}" fill="#eee"/>']
    for x0, y0, x1, y1 in WALLS + PILLARS + DESKS:
        shapes.append(
            f'<polygon points="{x0 * cm:g},{y(y0):g} {x1 * cm:g},{y(y0):g} {x1 * cm:g},{y(y1):g} {x0 * cm:g},{y(y1):g}"/>'
        )
    cx, cy, r = COLUMN
    shapes.append(
        f'<path d="M {(cx - r) * cm:g} {y(cy):g} A {r * cm:g} {r * cm:g} 0 0 1 {(cx + r) * cm:g} {y(cy):g} '
        f'A {r * cm:g} {r * cm:g} 0 0 1 {(cx - r) * cm:g} {y(cy):g} Z"/>'
    )
    # a curved reception desk in the south-east room: a cubic front and a straight back
    shapes.append(
        f'<path d="M 2400 {y(2.0):g} C 2450 {y(3.5):g}, 2650 {y(3.5):g}, 2700 {y(2.0):g} l -40 0 C 2620 {y(3.0):g}, 2480 {y(3.0):g}, 2440 {y(2.0):g} z"/>'
    )
    body = "\n    ".join(shapes)
    # the whole drawing sits in a group that halves it, inside a viewBox of half the size
    (HERE / "office.svg").write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        "<!-- A 30 m x 20 m office drawn by make_floorplans.py; 1 user unit = 1 cm before the group's scale(0.5). -->\n"
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {cw / 2:g} {ch / 2:g}" width="{cw / 2:g}" height="{ch / 2:g}">\n'
        f'  <g transform="scale(0.5)">\n    {body}\n  </g>\n</svg>\n'
    )


def environment() -> None:
    sys.path.insert(0, str(HERE.parent.parent))
    from sim.experiments.floorplans import PlanOptions, import_plan
    from sim.io import write_json

    plan = import_plan(HERE / "office.yaml", PlanOptions(seed=(2.0, 2.0), name="office"))
    write_json(HERE.parent / "environments" / "office.json", plan.to_json())


if __name__ == "__main__":
    if "--environment" in sys.argv:
        environment()
    else:
        occupancy_map()
        dxf_drawing()
        svg_drawing()
