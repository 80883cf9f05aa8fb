"""The domain A (``sim.geometry.environment``): normalisation, derived geometry, file formats, bad input."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from shapely.geometry import Point, mapping

from sim.geometry.constants import ON_BOUNDARY
from sim.geometry.environment import Environment, InvalidEnvironment
from tests.support import oracle
from tests.support.catalogue import BAD_FILES, BAD_INPUTS, CASES, point_cases
from tests.support.strategies import environments

# -- normalisation ----------------------------------------------------------------------------------------


def _signed_area(ring):
    x, y = np.asarray(ring, float).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _same_cycle(a, b):
    """Rings equal up to a cyclic shift (same orientation)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return len(a) == len(b) and any(np.array_equal(np.roll(a, k, axis=0), b) for k in range(len(a)))


def test_clockwise_outer_and_counter_clockwise_hole_are_reoriented():
    cw = [(0, 0), (0, 3), (3, 3), (3, 0)]
    ccw_hole = [(1, 1), (2, 1), (2, 2), (1, 2)]
    env = Environment(cw, [ccw_hole])
    assert _signed_area(env.outer) > 0
    assert _signed_area(env.holes[0]) < 0
    assert _same_cycle(env.outer, cw[::-1])
    assert _same_cycle(env.holes[0], ccw_hole[::-1])
    assert env.area == 8.0


def test_closing_and_repeated_vertices_are_dropped():
    env = Environment([(0, 0), (1, 0), (1, 0), (1, 0), (1, 1), (0, 1), (0, 1), (0, 0)])
    assert env.outer.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    hole = Environment([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (1, 2), (1, 2), (2, 2), (1, 1)]])
    assert len(hole.holes[0]) == 3


def _jogged_office(jog: float) -> Environment:
    """A corridor, a door and a room whose left walls miss lining up by ``jog`` (0.1 - jog against 0.1)."""
    x = 0.1 - jog
    ring = [(0.2, 1.0), (0.2, 1.2), (0.9, 1.2), (0.9, 2.0), (0.1, 2.0), (0.1, 1.2), (x, 1.2), (x, 1.0)]
    return Environment([*ring, (0, 1), (0, 0), (1, 0), (1, 1)], name="jog")


@pytest.mark.parametrize("jog", [0.1 - (0.15 - 0.05), 1e-16, 1e-15, 2e-14])
def test_vertices_closer_than_the_sweep_resolves_are_merged(jog):
    """A jog of an ulp (0.15 - 0.05 = 0.09999999999999999 beside 0.1) is a valid ring, but
    translated to a query point its two vertices round to one, and the sweep divided by zero
    at 783 of 1402 points; vertices within ON_BOUNDARY·scale (scale 4 here: 4e-14) are one."""
    env = _jogged_office(jog)
    merged = jog <= ON_BOUNDARY * 4.0
    assert len(env.outer) == 12 - merged
    assert env.cleaning.repeated == merged
    # the point set moves by at most the jog: |A| within jog · (the jog's edge, 0.2 long)
    assert abs(env.area - 1.66) <= 0.2 * jog + 1e-15


def test_collinear_vertices_are_dropped_and_reported():
    env = Environment([(0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (1, 2), (0, 2), (0, 1)])
    assert env.outer.tolist() == [[0, 0], [2, 0], [2, 2], [0, 2]]
    assert env.area == 4.0
    assert len(env.reflex_vertices) == 0
    assert (env.cleaning.straight, env.cleaning.repeated) == (4, 0)
    assert "dropped 4 collinear vertices" in env.cleaning.summary()
    # a fold-back (a spike) is not a straight vertex: it is refused, not cleaned
    with pytest.raises(InvalidEnvironment, match="fold back"):
        Environment([(0, 0), (2, 0), (2, 2), (2, 1), (0, 2)])


def test_environment_is_frozen_and_arrays_read_only():
    env = Environment([(0, 0), (1, 0), (0, 1)])
    with pytest.raises(AttributeError):
        env.name = "other"
    with pytest.raises(ValueError):
        env.outer[0, 0] = 5.0


@pytest.mark.parametrize("case", CASES, ids=str)
def test_catalogue_edges_have_the_domain_on_their_left(case):
    env = case.env
    e = env.edges
    d = e[:, 1] - e[:, 0]
    mid = 0.5 * (e[:, 0] + e[:, 1])
    # a step of 1e-6 of the shortest edge to the left stays inside every catalogue shape
    h = 1e-6 * np.linalg.norm(d, axis=1).min()
    left = mid + h * np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
    right = mid - h * np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
    assert all(env.contains(q) for q in left)
    assert not any(env.contains(q) for q in right)
    assert len(e) == len(env.vertices) == sum(len(r) for r in env.rings)


# -- derived geometry ---------------------------------------------------------------------------------------

# hand-computed: see the shape descriptions in catalogue.py
AREAS = {
    "square": 4.0,
    "L": 1.0,
    "comb": 5.0 + 5 * 0.5 * 2.0,
    "rooms": 3 * 1.75**2 + 1.75**2 + 3 * 0.25**2,
    "one_hole": 12.0 - 0.75,
    "holes": 24.0 - 1.0 - 0.5 - 0.5 - 0.5,
    "collinear": 24.0 - 2 * 0.5 - 4 * 0.5,
    "zigzag": 20 * 3.0 - 40 * 0.25,
}

REFLEX = {
    "square": [],
    "L": [(0.5, 0.5)],
    "comb": [(x, 1.0) for x in (0.5, 1.125, 1.625, 2.25, 2.75, 3.375, 3.875, 4.5)],
    "one_hole": [(1, 1), (2, 1), (2, 1.75), (1, 1.75)],
    "collinear": [(2, 2), (4, 2), (5.5, 2), (4.5, 2), (3, 2), (1.5, 2)],
    "zigzag": [(0.5 * k, 0.5) for k in range(1, 40, 2)] + [(0.5 * k, 2.5) for k in range(1, 40, 2)],
    "rooms": [
        (1.75, 0.75),
        (1.75, 1.0),
        (2.0, 0.75),
        (2.0, 1.0),
        (3.75, 0.25),
        (3.75, 0.5),
        (4.0, 0.25),
        (4.0, 0.5),
        (2.75, 1.75),
        (3.0, 1.75),
        (2.75, 2.0),
        (3.0, 2.0),
    ],
}


@pytest.mark.parametrize("case", CASES, ids=str)
def test_area_matches_hand_value_and_shapely(case):
    env = case.env
    assert env.area == pytest.approx(env.polygon.area, rel=1e-14)
    if case.name in AREAS:
        assert env.area == AREAS[case.name]


@pytest.mark.parametrize("name", sorted(REFLEX))
def test_reflex_vertices_hand_checked(name):
    env = next(c.env for c in CASES if c.name == name)
    got = sorted(map(tuple, env.reflex_vertices.tolist()))
    assert got == sorted((float(x), float(y)) for x, y in REFLEX[name])


@pytest.mark.parametrize("case", CASES, ids=str)
def test_reflex_vertices_are_those_with_more_than_half_a_small_disc_inside(case):
    # independent definition: interior angle > 180° ⇔ A covers more than half of a small disc at v
    env = case.env
    e = env.edges
    eps = 1e-3 * np.linalg.norm(e[:, 1] - e[:, 0], axis=1).min()
    reflex = {tuple(v) for v in env.reflex_vertices.tolist()}
    for v in env.vertices:
        frac = oracle.circle_polygon_area(env.polygon, v, eps) / (math.pi * eps**2)
        if abs(frac - 0.5) < 1e-9:  # a straight vertex: neither
            assert tuple(v.tolist()) not in reflex
        else:
            assert (frac > 0.5) == (tuple(v.tolist()) in reflex), v


def test_diameter_and_bounds():
    env = next(c.env for c in CASES if c.name == "holes")
    assert env.diameter == math.hypot(6, 4)
    assert env.bounds == (0.0, 0.0, 6.0, 4.0)


def test_contains_is_closed_and_excludes_holes():
    env = next(c.env for c in CASES if c.name == "one_hole")
    assert env.contains((3, 1.5))
    assert env.contains((0, 0)) and env.contains((4, 1.5))  # outer corner, outer edge
    assert env.contains((1, 1)) and env.contains((1.5, 1.75))  # hole corner, hole edge
    assert not env.contains((1.5, 1.25))  # inside the hole
    assert not env.contains((4.000001, 1.5)) and not env.contains((-1e-9, 0.5))


def test_boundary_distance_hand_values():
    env = next(c.env for c in CASES if c.name == "one_hole")
    assert env.boundary_distance((3, 1.5)) == 1.0
    assert env.boundary_distance((1.5, 0.5)) == 0.5  # nearest: the hole's lower edge and the floor
    assert env.boundary_distance((1.5, 1.0)) == 0.0
    assert env.boundary_distance((0.5, 0.5)) == pytest.approx(0.5)
    assert env.boundary_distance((2.5, 2.25)) == pytest.approx(math.hypot(0.5, 0.5), rel=1e-15)


def test_boundary_distance_is_zero_on_an_axis_parallel_wall():
    """A point on a wall is at distance 0, not a rounding of the foot of its perpendicular.

    On the edge (0, 8) → (0, 0) of the pillar hall, the foot of (0, 0.85) came out
    0.8500000000000005 (3.3e-16 away), so the point counted as strictly inside A.
    """
    env = next(c.env for c in CASES if c.name == "pillars")
    for q in [(0.0, 0.85), (0.0, 7.15), (8.0, 0.3), (3.3, 0.0), (4.0, 3.85), (3.85, 6.1)]:
        assert env.boundary_distance(q) == 0.0, q


@settings(max_examples=25, deadline=None)
@given(env=environments())
def test_boundary_distance_agrees_with_shapely(env):
    rng = np.random.default_rng(len(env.vertices))
    x0, y0, x1, y1 = env.bounds
    for q in rng.uniform((x0, y0), (x1, y1), size=(20, 2)):
        # GEOS computes the same point-segment distance differently: agreement to rounding
        assert env.boundary_distance(q) == pytest.approx(env.polygon.boundary.distance(Point(q)), abs=1e-12)
        assert env.contains(q) == env.polygon.covers(Point(q))


def test_check_inside_names_the_point():
    env = Environment([(0, 0), (1, 0), (0, 1)], name="tri")
    assert env.check_inside((0.25, 0.25)) == (0.25, 0.25)
    with pytest.raises(ValueError, match=r"robot 3 \(2\.5, 0\.5\) is outside the environment 'tri'"):
        env.check_inside((2.5, 0.5), "robot 3")


# -- the catalogue's special points are what they claim to be -----------------------------------------------


def _exact_on_segment(p, a, b):
    p, a, b = ([Fraction(float(c)) for c in v] for v in (p, a, b))
    cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    dot = (p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1])
    return cross == 0 and 0 < dot < (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2


def _rays_passing_a_vertex(env, p):
    """Vertices v such that the ray from p exactly through v goes on past v inside A."""
    d = env.vertices - np.asarray(p, float)
    keep = np.any(d != 0, axis=1)
    # dyadic coordinates: v − p is exact, so the ray really passes through v
    dist, _ = oracle.first_hits(env, p, directions=d[keep])
    return int(np.count_nonzero(dist > np.linalg.norm(d[keep], axis=1) * (1 + 1e-12)))


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=lambda v: str(v))
def test_special_points_are_exact(case, name):
    env, p = case.env, case.points[name]
    verts = [tuple(v) for v in env.vertices.tolist()]
    on_edge = [i for i, (a, b) in enumerate(env.edges.tolist()) if _exact_on_segment(p, a, b)]
    is_vertex = tuple(map(float, p)) in verts
    assert env.contains(p)
    kind = name.split("_")[0]
    if kind == "interior":
        assert env.boundary_distance(p) > 0 and not is_vertex
    elif kind == "edge":
        assert len(on_edge) == 1 and not is_vertex
    elif kind == "vertex":
        assert is_vertex and tuple(p) not in {tuple(v) for v in env.reflex_vertices.tolist()}
    elif kind == "reflex":
        assert tuple(p) in {tuple(v) for v in env.reflex_vertices.tolist()}
    elif kind == "hole":
        hole_verts = {tuple(v) for h in env.holes for v in h.tolist()}
        n_outer = len(env.outer)
        assert tuple(p) in hole_verts or (len(on_edge) == 1 and on_edge[0] >= n_outer)
    elif kind == "graze":
        assert _rays_passing_a_vertex(env, p) >= 1
    else:  # pragma: no cover - a mislabelled catalogue point
        raise AssertionError(f"unknown point kind {name!r}")


# -- file formats -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["one_hole", "holes", "star"])
def test_from_file_json_wkt_geojson_round_trip(tmp_path, name):
    env = next(c.env for c in CASES if c.name == name)
    js = tmp_path / f"{name}.json"
    js.write_text(json.dumps(env.to_json()))
    wkt = tmp_path / f"{name}.wkt"
    # repr() round-trips floats exactly; GEOS's WKT writer keeps only 16 decimals
    rings = [
        "(" + ", ".join(f"{x!r} {y!r}" for x, y in [*r.tolist(), r[0].tolist()]) + ")" for r in env.rings
    ]
    wkt.write_text("POLYGON (" + ", ".join(rings) + ")")
    geo = tmp_path / f"{name}.geojson"
    geo.write_text(json.dumps(mapping(env.polygon)))
    feat = tmp_path / f"{name}_feature.geojson"
    feat.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": mapping(env.polygon)}))
    for path in (js, wkt, geo, feat):
        got = Environment.from_file(path)
        assert _same_cycle(got.outer, env.outer), path
        assert len(got.holes) == len(env.holes)
        for h, g in zip(env.holes, got.holes, strict=True):
            assert _same_cycle(g, h)
        assert got.area == env.area
    assert Environment.from_file(js).name == name
    assert Environment.from_file(wkt).name == name  # the file stem


def test_from_file_json_accepts_description_and_source(tmp_path):
    path = tmp_path / "a.json"
    path.write_text(
        json.dumps({"name": "n", "description": "d", "source": "s", "outer": [[0, 0], [1, 0], [0, 1]]})
    )
    assert Environment.from_file(path).area == 0.5


# -- bad input ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", BAD_INPUTS, ids=str)
def test_bad_input_raises_naming_fault_and_place(bad):
    with pytest.raises(InvalidEnvironment) as info:
        Environment(bad.outer, bad.holes, name="bad_env")
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert msg.startswith("bad_env: ")  # the environment is named
    for frag in bad.fragments:
        assert frag in msg, (frag, msg)


@pytest.mark.parametrize("bad", BAD_FILES, ids=str)
def test_bad_file_raises_naming_fault_and_file(tmp_path, bad):
    path = tmp_path / bad.filename
    if isinstance(bad.content, bytes):
        path.write_bytes(bad.content)
    elif bad.content is not None:
        path.write_text(bad.content)
    before = sorted(tmp_path.iterdir())
    with pytest.raises(InvalidEnvironment) as info:
        Environment.from_file(path)
    msg = str(info.value)
    assert str(path) in msg
    for frag in bad.fragments:
        assert frag in msg, (frag, msg)
    assert sorted(tmp_path.iterdir()) == before  # nothing written next to the input


def test_directory_is_unreadable(tmp_path):
    d = tmp_path / "env.json"
    d.mkdir()
    with pytest.raises(InvalidEnvironment, match="cannot read environment file"):
        Environment.from_file(d)


# Faults that an earlier environment.py missed or reported unclearly.
@pytest.mark.parametrize("holes", ["5", "null"])
def test_json_holes_not_a_list(tmp_path, holes):
    path = tmp_path / "h.json"
    path.write_text('{"outer": [[0, 0], [1, 0], [0, 1]], "holes": ' + holes + "}")
    with pytest.raises(InvalidEnvironment, match="holes"):
        Environment.from_file(path)


def test_geojson_feature_without_geometry(tmp_path):
    path = tmp_path / "f.geojson"
    path.write_text('{"type": "Feature", "properties": {}, "geometry": null}')
    with pytest.raises(InvalidEnvironment) as info:
        Environment.from_file(path)
    assert "geometry" in str(info.value)


_L_RING = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2], [0, 0]]


@pytest.mark.parametrize(
    ("tag", "text"),
    [
        # geojson.io and QGIS export a FeatureCollection even for one outline
        (
            "collection",
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {"type": "Polygon", "coordinates": [_L_RING]},
                    }
                ],
            },
        ),
        ("multi-of-one", {"type": "MultiPolygon", "coordinates": [[_L_RING]]}),
        (
            "feature-multi",
            {"type": "Feature", "geometry": {"type": "MultiPolygon", "coordinates": [[_L_RING]]}},
        ),
        # a position may carry an elevation (RFC 7946, 3.1.1)
        ("elevation", {"type": "Polygon", "coordinates": [[[x, y, 12.5] for x, y in _L_RING]]}),
    ],
)
def test_geojson_of_one_polygon_is_read_however_it_is_wrapped(tmp_path, tag, text):
    path = tmp_path / f"{tag}.geojson"
    path.write_text(json.dumps(text))
    env = Environment.from_file(path)
    assert env.area == 3.0 and len(env.outer) == 6


def test_wkt_polygon_z_is_read_as_its_plan(tmp_path):
    path = tmp_path / "z.wkt"
    path.write_text("POLYGON Z ((0 0 3, 2 0 3, 2 1 3, 1 1 3, 1 2 3, 0 2 3, 0 0 3))")
    assert Environment.from_file(path).area == 3.0


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ({"type": "FeatureCollection", "features": []}, "holds 0 features"),
        (
            {"type": "MultiPolygon", "coordinates": [[_L_RING], [[[5, 5], [6, 5], [6, 6], [5, 5]]]]},
            "holds 2 polygons",
        ),
    ],
)
def test_geojson_of_more_or_fewer_than_one_polygon_is_refused(tmp_path, text, fragment):
    path = tmp_path / "many.geojson"
    path.write_text(json.dumps(text))
    with pytest.raises(InvalidEnvironment, match=fragment) as info:
        Environment.from_file(path)
    assert str(path) in str(info.value) and "one connected polygon" in str(info.value)


def test_wkt_multipolygon_is_named(tmp_path):
    path = tmp_path / "m.wkt"
    path.write_text("MULTIPOLYGON (((0 0, 1 0, 1 1, 0 0)))")
    with pytest.raises(InvalidEnvironment) as info:
        Environment.from_file(path)
    assert "MULTIPOLYGON" in str(info.value).upper().replace(str(path).upper(), "")


def test_overflowing_area_is_rejected():
    with pytest.raises(InvalidEnvironment):
        Environment([(0, 0), (1e308, 0), (0, 1e308)])


_L_SHAPE = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
_L_ROBOTS = ([(0.3, 0.3), (0.5, 0.4), (0.4, 1.5)], [0.6, 0.5, 0.4])


def _moved(points, offset):
    return [(x + offset, y + offset) for x, y in points]


@pytest.mark.parametrize("offset", [1e3, 1e5, 3e6])
def test_a_translated_domain_covers_the_same(offset):
    """H is translation invariant, so a map far from (0, 0) (UTM coordinates, say) must give the same H.

    Tolerance: the coordinates themselves are rounded to ulp(offset) ≈ 2.2e-16·offset, an area
    error of that over a length 2 domain; 1e-9 is ten times the 6.8e-11 measured at 3e6.
    """
    from sim.geometry.union import coverage

    here = coverage(Environment(_L_SHAPE), *_L_ROBOTS)
    far = coverage(Environment(_moved(_L_SHAPE, offset)), _moved(_L_ROBOTS[0], offset), _L_ROBOTS[1])
    assert abs(far - here) < 1e-9


@pytest.mark.parametrize("offset, size", [(3e9, 1.0), (1e6, 1e-3), (1e-20, 1e-28)])
def test_a_domain_too_small_for_its_distance_is_refused(offset, size):
    """Past 1e7 extents from (0, 0) the predicates break (H off by 0.44 at 1.5e9): refused, with the fix."""
    ring = [(offset + size * x, offset + size * y) for x, y in _L_SHAPE]
    with pytest.raises(
        InvalidEnvironment, match=r"outer ring: .* across but .* translate it nearer \(0, 0\)"
    ):
        Environment(ring)
