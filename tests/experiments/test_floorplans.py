"""Floor-plan import (sim.experiments.floorplans, ``python -m sim import``) against independent references.

References: occupancy maps are drawn here pixel by pixel, so the free area of a component is its pixel
count times resolution² (components found by a flood fill written here); DXF and SVG plans are drawn
with known rooms, so areas are closed-form (minus the chord error of flattened curves, bounded by the
tolerance times the curve's length).
"""

from __future__ import annotations

import json
import math
import time
from collections import deque

import ezdxf
import imageio.v3 as iio
import numpy as np
import pytest
import shapely

from sim.cli import main
from sim.errors import InvalidEnvironment
from sim.experiments.floorplans import PlanOptions, import_plan
from sim.experiments.floorplans.svg import parse_path, parse_transform
from sim.experiments.scenario import ASSETS
from sim.geometry import Environment

PLANS = ASSETS / "floorplans"


# -- ROS occupancy maps ---------------------------------------------------------------------------------


def _write_map(tmp_path, img, *, name="m", suffix=".png", **meta):
    iio.imwrite(tmp_path / f"{name}{suffix}", img)
    keys = {"image": f"{name}{suffix}", "resolution": 0.05, "origin": [0.0, 0.0, 0.0], **meta}
    text = "\n".join(f"{k}: {json.dumps(v)}" for k, v in keys.items())
    (tmp_path / f"{name}.yaml").write_text(text + "\n")
    return tmp_path / f"{name}.yaml"


def _components(free):
    """4-connected components of the free pixels (squares sharing an edge), by flood fill."""
    label = np.full(free.shape, -1)
    sizes = []
    for start in zip(*np.nonzero(free), strict=True):
        if label[start] >= 0:
            continue
        label[start] = len(sizes)
        todo, n = deque([start]), 0
        while todo:
            r, c = todo.popleft()
            n += 1
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                q = (r + dr, c + dc)
                if 0 <= q[0] < free.shape[0] and 0 <= q[1] < free.shape[1] and free[q] and label[q] < 0:
                    label[q] = label[start]
                    todo.append(q)
        sizes.append(n)
    return label, sizes


def _two_rooms():
    """80 x 120 px: two rooms joined by a door, a closed third room, a pillar, speckle, and unknown cells."""
    img = np.full((80, 120), 0, dtype=np.uint8)
    img[5:75, 5:60] = 254  # room A
    img[5:75, 62:100] = 254  # room B
    img[30:40, 60:62] = 254  # the door between A and B
    img[5:75, 102:115] = 254  # room C, closed off by the wall at columns 100-101
    img[20:30, 20:30] = 0  # a pillar in A
    img[50, 40] = 0  # one speckle pixel in A
    img[60:64, 70:74] = 205  # unknown inside B: a wall, since nothing is known there
    img[10:14, 80:84] = 0  # two obstacles in B touching at one corner
    img[14:18, 84:88] = 0
    return img


def test_occupancy_area_is_the_pixel_count_of_the_chosen_component(tmp_path):
    img = _two_rooms()
    path = _write_map(tmp_path, img)
    free = (255.0 - img) / 255.0 < 0.196
    label, sizes = _components(free)
    big = int(np.argmax(sizes))
    # tolerance 0.25 px: below the 1 px steps of the pixel boundary, so every corner stays
    plan = import_plan(path, PlanOptions(tolerance=0.25))
    assert plan.env.area == pytest.approx(sizes[big] * 0.05**2, rel=1e-12)
    assert len(plan.env.holes) == 5  # pillar, speckle, unknown patch, and the two touching obstacles,
    assert plan.env.cleaning.pinches == 1  # which touch at one corner: two holes touching at a point
    assert plan.env.units == "m"
    # the seed picks room C: its pixel count, and its place in world coordinates
    r, c = 40, 108
    x, y = (c + 0.5) * 0.05, (80 - r - 0.5) * 0.05
    plan_c = import_plan(path, PlanOptions(seed=(x, y), tolerance=0.25))
    assert plan_c.env.area == pytest.approx(sizes[label[r, c]] * 0.05**2, rel=1e-12)
    assert plan_c.env.bounds == pytest.approx((102 * 0.05, 5 * 0.05, 115 * 0.05, 75 * 0.05), abs=1e-12)


def test_occupancy_simplification_stays_within_the_tolerance(tmp_path):
    # a diagonal wall makes a staircase; Douglas-Peucker at t px keeps the boundary within t px
    img = np.full((60, 60), 0, dtype=np.uint8)
    for r in range(5, 55):
        img[r, 5 : 5 + r] = 254
    path = _write_map(tmp_path, img)
    exact = import_plan(path, PlanOptions(tolerance=0.25)).env.polygon
    for tol in (1.0, 2.5):
        plan = import_plan(path, PlanOptions(tolerance=tol))
        d = shapely.hausdorff_distance(plan.env.polygon.boundary, exact.boundary, densify=0.05)
        assert d <= tol * 0.05 * (1 + 1e-9)
        assert len(plan.env.outer) < len(exact.exterior.coords) - 1
        assert plan.source["tolerance_px"] == tol


def test_occupancy_origin_yaw_negate_and_pgm(tmp_path):
    img = np.zeros((20, 40), dtype=np.uint8)
    img[2:18, 2:38] = 254
    base = import_plan(_write_map(tmp_path, img, name="a"), PlanOptions(tolerance=0.25)).env
    # negate: 0 is free and 255 occupied; PGM as map_server writes it
    neg = import_plan(
        _write_map(tmp_path, 255 - img, name="b", suffix=".pgm", negate=1), PlanOptions(tolerance=0.25)
    )
    assert neg.env.area == base.area
    # origin [x, y, yaw]: the lower-left pixel's pose; a quarter turn maps (u, v) to (-v, u)
    rot = import_plan(
        _write_map(tmp_path, img, name="c", origin=[1.0, 2.0, math.pi / 2]), PlanOptions(tolerance=0.25)
    ).env
    assert rot.area == pytest.approx(base.area, rel=1e-12)
    x0, y0, x1, y1 = base.bounds
    assert rot.bounds == pytest.approx((1.0 - y1, 2.0 + x0, 1.0 - y0, 2.0 + x1), abs=1e-12)
    # thresholds: with free_thresh above the unknown grey (p = 0.196), unknown counts as free
    img2 = img.copy()
    img2[5:10, 5:10] = 205
    loose = import_plan(
        _write_map(tmp_path, img2, name="d", free_thresh=0.25), PlanOptions(tolerance=0.25)
    ).env
    strict = import_plan(_write_map(tmp_path, img2, name="e"), PlanOptions(tolerance=0.25)).env
    assert loose.area == pytest.approx(base.area)
    assert strict.area == pytest.approx(base.area - 25 * 0.05**2)


def test_occupancy_min_hole_drops_speckle(tmp_path):
    path = _write_map(tmp_path, _two_rooms())
    plan = import_plan(path, PlanOptions(tolerance=0.25, min_hole=2.0))
    assert len(plan.env.holes) == 4  # the single speckle pixel went


@pytest.mark.parametrize(
    ("setup", "fragments"),
    [
        (
            lambda d: (d / "m.yaml").write_text("image: gone.png\nresolution: 0.1\norigin: [0, 0, 0]\n"),
            ["gone.png", "not found"],
        ),
        (lambda d: (d / "m.yaml").write_text("image: m.png\nresolution: 0.1\n"), ["missing key 'origin'"]),
        (
            lambda d: (d / "m.yaml").write_text("image: m.png\nresolution: -1\norigin: [0, 0, 0]\n"),
            ["resolution", "positive"],
        ),
        (
            lambda d: (d / "m.yaml").write_text("image: m.png\nresolution: 1\norigin: [0, 0]\n"),
            ["origin", "[x, y, yaw]"],
        ),
        (
            lambda d: (d / "m.yaml").write_text("image: m.png\nresolutoin: 1\norigin: [0, 0, 0]\n"),
            ["unknown key", "resolutoin"],
        ),
        (
            lambda d: (d / "m.yaml").write_text(
                "image: m.png\nresolution: 1\norigin: [0, 0, 0]\nmode: raw\n"
            ),
            ["mode 'raw'"],
        ),
        (
            lambda d: (d / "m.yaml").write_text(
                "image: m.png\nresolution: 1\norigin: [0, 0, 0]\nfree_thresh: 0.7\noccupied_thresh: 0.6\n"
            ),
            ["free_thresh < occupied_thresh"],
        ),
        (lambda d: (d / "m.yaml").write_text("image: [\n"), ["not valid YAML"]),
    ],
)
def test_occupancy_faults_are_one_line_naming_the_file(tmp_path, setup, fragments):
    iio.imwrite(tmp_path / "m.png", np.full((8, 8), 254, dtype=np.uint8))
    setup(tmp_path)
    with pytest.raises(InvalidEnvironment) as info:
        import_plan(tmp_path / "m.yaml")
    msg = str(info.value)
    assert "\n" not in msg and str(tmp_path / "m.yaml") in msg
    for f in fragments:
        assert f in msg, msg


def test_occupancy_seed_outside_every_free_component(tmp_path):
    path = _write_map(tmp_path, _two_rooms())
    with pytest.raises(InvalidEnvironment, match=r"no free component contains the seed \[0\.1, 0\.1\]"):
        import_plan(path, PlanOptions(seed=(0.1, 0.1)))


# -- DXF ---------------------------------------------------------------------------------------------------


def _dxf(tmp_path, *, lines_open=False, insunits=6):
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = insunits
    for name in ("WALLS", "FURN", "NOTES"):
        doc.layers.add(name)
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (20, 0), (20, 10), (0, 10)], close=True, dxfattribs={"layer": "WALLS"})
    # a wall from the south outline, as four LINEs in a scrambled order (and reversed directions)
    segs = [((9, 6), (9, 0)), ((10, 0), (10, 6)), ((9, 0), (10, 0)), ((10, 6), (9, 6))]
    if lines_open:
        segs = segs[:3]
    for a, b in segs:
        msp.add_line(a, b, dxfattribs={"layer": "WALLS"})
    # a round column: two half-circle bulges; and two desks touching at the corner (4, 3)
    msp.add_lwpolyline(
        [(14, 5, 0, 0, 1), (16, 5, 0, 0, 1)], format="xyseb", close=True, dxfattribs={"layer": "FURN"}
    )
    msp.add_lwpolyline([(2, 2), (4, 2), (4, 3), (2, 3)], close=True, dxfattribs={"layer": "FURN"})
    msp.add_lwpolyline([(4, 3), (6, 3), (6, 4), (4, 4)], close=True, dxfattribs={"layer": "FURN"})
    msp.add_line((0, -2), (20, -2), dxfattribs={"layer": "NOTES"})
    path = tmp_path / "plan.dxf"
    doc.saveas(path)
    return path


def test_dxf_rings_lines_bulges_and_layers(tmp_path):
    path = _dxf(tmp_path)
    tol = 1e-4
    plan = import_plan(path, PlanOptions(layers=("WALLS", "FURN"), tolerance=tol))
    env = plan.env
    # 200 - the wall notch (1 x 6) - two desks (2 each) - the column (pi).  ezdxf turns the bulges into
    # cubic Béziers (radial error at most 2.7e-4 r for quarter circles) before the chords (error tol):
    # the column's area is off by at most that much times its perimeter
    want = 200 - 6 - 4 - math.pi
    assert env.area == pytest.approx(want, abs=(2.8e-4 + tol) * 2 * math.pi)
    assert env.units == "m"
    assert len(env.holes) == 3  # the column and the two desks, which touch at one point
    assert env.cleaning.pinches == 1
    assert plan.source["layers"] == ["WALLS", "FURN"]


def test_dxf_layer_filter_and_unknown_layer(tmp_path):
    path = _dxf(tmp_path)
    walls_only = import_plan(path, PlanOptions(layers=("WALLS",))).env
    assert walls_only.area == pytest.approx(200 - 6, rel=1e-12) and not walls_only.holes
    with pytest.raises(InvalidEnvironment, match=r"unknown layer\(s\) \['DOORS'\]"):
        import_plan(path, PlanOptions(layers=("DOORS",)))
    # NOTES holds a dimension line outside the outline: with every layer it encloses nothing, and is counted
    every = import_plan(path, PlanOptions(tolerance=1e-4))
    assert every.env.area == pytest.approx(200 - 6 - 4 - math.pi, abs=(2.8e-4 + 1e-4) * 2 * math.pi)
    assert every.source["dangling_lines"] == 1


def test_dxf_open_chain_scale_and_units(tmp_path):
    # the wall drawn as LINEs left open at its top encloses nothing: the room flows into it, and
    # its two sides are counted as dangling (its foot lies on the outline)
    leaky = import_plan(_dxf(tmp_path, lines_open=True), PlanOptions(layers=("WALLS",)))
    assert leaky.env.area == pytest.approx(200, rel=1e-12)
    assert leaky.source["dangling_lines"] == 2
    mm = _dxf(tmp_path, insunits=4)
    assert import_plan(mm, PlanOptions(layers=("WALLS",))).env.units == "mm"
    # rescaled: $INSUNITS no longer names the world unit, so none is claimed unless given
    scaled = import_plan(mm, PlanOptions(layers=("WALLS",), scale=0.001))
    assert scaled.env.units is None
    assert scaled.env.area == pytest.approx(194e-6, rel=1e-12)
    assert import_plan(mm, PlanOptions(layers=("WALLS",), scale=0.001, units="m")).env.units == "m"


def _double_line_office(tmp_path, gap=0.0):
    """A 20 m x 10 m office in millimetres drawn as an architect would: the outer wall as two closed
    outlines 200 mm apart, every inner wall a closed 150 mm rectangle, the corridor walls overlapping
    the room walls at their T-junctions, 900 mm doors; one wall's end stops ``gap`` short of its
    neighbour.  Returns (path, the free region by shapely: the inner outline minus the walls)."""
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    walls = []

    def rect(x0, y0, x1, y1, wall=True):
        msp.add_lwpolyline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], close=True)
        if wall:
            walls.append(shapely.box(x0, y0, x1, y1))

    rect(0, 0, 20000, 10000, wall=False)
    rect(200, 200, 19800, 9800, wall=False)
    for x in (5000, 10000, 15000):
        rect(x, 200, x + 150, 4000)
        rect(x, 6000, x + 150, 9800 - gap)
    xs = [200, 2000, 2900, 7000, 7900, 12000, 12900, 17000, 17900, 19800]
    for y0, y1 in ((3850, 4000), (6000, 6150)):
        for a, b in zip(xs[0::2], xs[1::2], strict=True):
            rect(a, y0, b, y1)
    path = tmp_path / "double.dxf"
    doc.saveas(path)
    free = shapely.box(200, 200, 19800, 9800).difference(shapely.union_all(walls))
    return path, free


def test_dxf_double_line_walls_overlapping_at_t_junctions(tmp_path):
    """The even-odd rule took the 200 mm band between the two outlines for the free region, and freed
    every overlap of two walls; the region the lines enclose around the seed is the office's floor."""
    path, free = _double_line_office(tmp_path)
    for seed in [(1000.0, 5000.0), (12000.0, 8000.0), None]:  # the corridor, a room, the largest
        plan = import_plan(path, PlanOptions(seed=seed))
        assert plan.env.area == pytest.approx(free.area, rel=1e-12)
        assert plan.env.polygon.symmetric_difference(free).area <= 1e-9 * free.area
        assert plan.env.units == "mm"


@pytest.mark.parametrize(("short", "area", "dangling"), [(0.004, 30.0, 0), (0.02, 60.0, 1)])
def test_dxf_a_line_stopping_short_within_the_tolerance_is_joined(tmp_path, short, area, dangling):
    """A LINE across a 10 x 6 room that stops ``short`` of the far wall: within the 0.01 tolerance it
    is joined to the wall and splits the room in two; beyond it, it encloses nothing."""
    doc = ezdxf.new("R2010")
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (10, 0), (10, 6), (0, 6)], close=True)
    msp.add_line((5, 0), (5, 6 - short))
    path = tmp_path / "split.dxf"
    doc.saveas(path)
    plan = import_plan(path, PlanOptions(seed=(2.0, 3.0), tolerance=0.01))
    assert plan.env.area == pytest.approx(area, rel=1e-12)
    assert plan.source["dangling_lines"] == dangling


# -- SVG ---------------------------------------------------------------------------------------------------


def test_svg_path_commands_relative_and_absolute():
    # the same square four ways, then a cubic and an arc flattened within the tolerance
    for d in ("M0 0 L2 0 L2 2 L0 2 Z", "M0,0 h2 v2 h-2 z", "m0 0 2 0 0 2 -2 0z", "M0 0 H2 V2 H0 Z"):
        ((pts, closed),) = parse_path(d, 0.01)
        assert closed and shapely.Polygon(pts).area == 4.0
    tol = 1e-3
    (half,) = parse_path("M -1 0 A 1 1 0 0 1 1 0 Z", tol)  # a half disc (y down: the upper half)
    area = shapely.Polygon(half[0]).area
    assert math.pi / 2 - tol * math.pi * (1 + 1e-9) <= area <= math.pi / 2
    assert np.all(np.hypot(*half[0].T) <= 1 + 1e-12)
    (curve,) = parse_path("M0 0 C 0 1, 1 1, 1 0 Z", tol)
    # the area between the cubic and its chord: x = 3t² - 2t³, y = 3t(1 - t), so
    # ∫ y dx = 18 ∫ t²(1 - t)² dt = 3/5; the chords lose at most tol times the length (< 2.5)
    assert 0.6 - tol * 2.5 <= shapely.Polygon(curve[0]).area <= 0.6
    with pytest.raises(InvalidEnvironment, match="needs 2 numbers"):
        parse_path("M 0", tol)


def test_svg_transforms():
    m = parse_transform("translate(10 20) rotate(90) scale(2, 3)")
    assert (m @ [1.0, 1.0, 1.0])[:2] == pytest.approx([10 - 3, 20 + 2])
    assert (parse_transform("matrix(1 0 0 1 5 6)") @ [0, 0, 1])[:2].tolist() == [5, 6]
    assert parse_transform("rotate(180, 1, 1)") @ [0, 0, 1] == pytest.approx([2, 2, 1])


def test_svg_viewbox_flip_and_group_transform(tmp_path):
    p = tmp_path / "p.svg"
    p.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="-5 -5 30 20"><g transform="scale(0.5)">'
        '<rect x="0" y="0" width="40" height="20"/><polygon points="4,4 8,4 8,8"/></g></svg>'
    )
    env = import_plan(p, PlanOptions(scale=2.0, units="m")).env
    # user (x, y) -> 2 * (x + 5, -5 + 20 - y): the rect [0, 20] x [0, 10] goes to [10, 50] x [10, 30]
    assert env.bounds == pytest.approx((10.0, 10.0, 50.0, 30.0))
    # the triangle: (4, 4)-(8, 8) halved to (2, 2)-(4, 4), area 2 user units², then 2 * (x + 5, 15 - y)
    assert env.area == pytest.approx(800 - 8)
    assert env.holes[0].min(axis=0).tolist() == pytest.approx([14.0, 22.0])


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("<svg", "not valid XML"),
        ('<html xmlns="http://www.w3.org/1999/xhtml"/>', "not <svg>"),
        ('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1"/>', "viewBox"),
        ('<svg xmlns="http://www.w3.org/2000/svg"><text>hi</text></svg>', "no path, polygon"),
    ],
)
def test_svg_faults(tmp_path, text, fragment):
    p = tmp_path / "bad.svg"
    p.write_text(text)
    with pytest.raises(InvalidEnvironment, match=fragment) as info:
        import_plan(p)
    assert str(p) in str(info.value)


def test_unknown_format_and_missing_file(tmp_path):
    with pytest.raises(InvalidEnvironment, match=r"unknown floor-plan format '\.png'"):
        import_plan(tmp_path / "x.png")
    with pytest.raises(InvalidEnvironment, match="no such file"):
        import_plan(tmp_path / "x.svg")


# -- the bundled examples and the command line ---------------------------------------------------------


BUNDLED = [
    ("office.yaml", [], 576.96),
    ("office.dxf", ["--layer", "WALLS", "--layer", "FURNITURE", "--scale", "0.001", "--units", "m"], 577.96),
    ("office.svg", ["--scale", "0.02", "--units", "m"], 576.73),
]


@pytest.mark.parametrize(("plan", "args", "area"), BUNDLED, ids=[b[0] for b in BUNDLED])
def test_cli_imports_the_bundled_examples(tmp_path, capsys, plan, args, area):
    out = tmp_path / "env.json"
    assert main(["import", str(PLANS / plan), "-o", str(out), *args]) == 0
    env = Environment.from_file(out)
    # 600 m² less 21.76 m² of walls, pillars and desks, the column (0.28 m²), the map's unknown patch
    # (1 m²) and the SVG's curved desk: the plans draw the same office
    assert env.area == pytest.approx(area, abs=0.01)
    assert env.units == "m" and env.cleaning.pinches == 1
    data = json.loads(out.read_text())
    assert data["source"]["file"] == plan and data["description"]
    err = capsys.readouterr().err
    assert "imported" in err and "rings touch at 1 point" in err
    assert " m², " in err  # the area in the map's unit


def test_cli_import_of_a_plan_without_a_unit_says_so(tmp_path, capsys):
    plan = tmp_path / "room.svg"
    plan.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 4 3"><rect width="4" height="3"/></svg>'
    )
    assert main(["import", str(plan), "-o", str(tmp_path / "room.json")]) == 0
    assert "area 12 (no unit), " in capsys.readouterr().err  # not "12²"


def test_the_bundled_office_environment_is_the_imported_map(tmp_path):
    out = tmp_path / "office.json"
    assert (
        main(["import", str(PLANS / "office.yaml"), "-o", str(out), "--seed", "2,2", "--name", "office"]) == 0
    )
    assert json.loads(out.read_text()) == json.loads((ASSETS / "environments" / "office.json").read_text())


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["office.dxf", "--layer", "DOORS"], "unknown layer"),
        (["office.yaml", "--seed=-5,-5"], "no free component contains the seed"),
        (["office.yaml", "--seed", "x"], "expected X,Y"),
        (["office.svg", "--tolerance", "0"], "positive"),
        (["nothing.yaml"], "no such file"),
    ],
)
def test_cli_faults_exit_2_and_write_nothing(tmp_path, capsys, args, fragment):
    out = tmp_path / "env.json"
    assert main(["import", str(PLANS / args[0]), *args[1:], "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1
    assert not out.exists() and not list(tmp_path.iterdir())


def test_cli_refuses_to_overwrite_without_force(tmp_path):
    out = tmp_path / "env.json"
    out.write_text("keep")
    assert main(["import", str(PLANS / "office.yaml"), "-o", str(out)]) == 2
    assert out.read_text() == "keep"
    assert main(["import", str(PLANS / "office.yaml"), "-o", str(out), "--force"]) == 0
    assert Environment.from_file(out).units == "m"


def test_import_is_fast_enough_for_a_real_map(tmp_path):
    # a 2000 x 2000 px map (100 m at 5 cm) with a grid of rooms: tracing is row runs and one union
    img = np.full((2000, 2000), 254, dtype=np.uint8)
    for k in range(0, 2000, 100):
        img[k : k + 4, :] = 0  # 20 cm walls
        img[:, k : k + 4] = 0
    for k in range(0, 2000, 100):
        for j in range(0, 2000, 100):
            img[j + 40 : j + 60, k : k + 4] = 254  # 1 m doors in every wall of every room
            img[k : k + 4, j + 40 : j + 60] = 254
    path = _write_map(tmp_path, img)
    t0 = time.perf_counter()
    plan = import_plan(path)
    seconds = time.perf_counter() - t0
    # the walls run along pixel edges, so the 1 px simplification removes nothing but collinear points
    assert plan.env.area == pytest.approx(int((img > 127).sum()) * 0.05**2, rel=1e-12)
    assert seconds < 30.0, seconds


@pytest.mark.slow
def test_the_office_scenario_runs(tmp_path):
    assert main(["run", "office", "--no-video", "--out", str(tmp_path / "run")]) == 0
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["final_coverage"] > metrics["coverage"][0] + 0.1
