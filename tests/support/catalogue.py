"""The one catalogue of test geometries: named environments with special query points, and bad inputs.

Every coordinate is a dyadic rational (a multiple of a power of two) so that edge midpoints are exactly
representable and "a point exactly on an edge" or "a ray exactly through several vertices" means what it
says in floating point.  ``test_environment.py`` checks these claims exactly with fractions.

Use::

    from tests.support.catalogue import ENVIRONMENTS, CASES, environment

    @pytest.mark.parametrize("case", CASES, ids=str)
    def test_something(case):
        env = case.env          # built lazily, cached
        for kind, point in case.points.items(): ...

Point names start with their kind: ``interior``, ``edge`` (exactly on an edge, not at a vertex),
``vertex`` (a convex or straight vertex), ``reflex`` (a reflex vertex), ``hole`` (on a hole's boundary),
``graze`` (some ray from it passes exactly through a vertex and goes on inside A: it grazes a reflex
vertex, runs along an edge, or passes a row of collinear vertices).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import box

from sim.geometry.environment import Environment

__all__ = [
    "BAD_FILES",
    "BAD_INPUTS",
    "CASES",
    "ENVIRONMENTS",
    "BadFile",
    "BadInput",
    "Case",
    "environment",
    "point_cases",
    "points",
]


# -- builders -----------------------------------------------------------------------------------------


def _union_of_boxes(boxes):
    """Outer ring of a union of axis-aligned boxes, without collinear vertices (coordinates stay exact)."""
    u = shapely.union_all([box(*b) for b in boxes]).simplify(0)
    assert u.geom_type == "Polygon" and not u.interiors, u.geom_type
    return [tuple(c) for c in u.exterior.coords[:-1]]


def _square():
    return Environment([(0, 0), (2, 0), (2, 2), (0, 2)], name="square")


def _l_shape():
    # unit area: [0,1]x[0,0.5] plus [0,0.5]x[0.5,1.5]
    return Environment([(0, 0), (1, 0), (1, 0.5), (0.5, 0.5), (0.5, 1.5), (0, 1.5)], name="L")


def _comb():
    teeth = [(0.0, 0.5), (1.125, 1.625), (2.25, 2.75), (3.375, 3.875), (4.5, 5.0)]
    ring = [(0.0, 0.0), (5.0, 0.0)]
    for x0, x1 in reversed(teeth):
        ring += [(x1, 1.0), (x1, 3.0), (x0, 3.0), (x0, 1.0)]
    ring = [v for v in ring if v not in ((5.0, 1.0), (0.0, 1.0))]  # outer walls run straight
    return Environment(ring, name="comb")


def _spiral():
    # corridor of width 0.5 along a square spiral centre line; walls 0.5 thick
    path = [
        (0.25, 0.25),
        (4.75, 0.25),
        (4.75, 4.75),
        (0.25, 4.75),
        (0.25, 1.25),
        (3.75, 1.25),
        (3.75, 3.75),
        (1.25, 3.75),
        (1.25, 2.25),
        (2.75, 2.25),
        (2.75, 2.75),
    ]
    boxes = []
    for (x0, y0), (x1, y1) in itertools.pairwise(path):
        boxes.append((min(x0, x1) - 0.25, min(y0, y1) - 0.25, max(x0, x1) + 0.25, max(y0, y1) + 0.25))
    return Environment(_union_of_boxes(boxes), name="spiral")


def _rooms():
    # three rooms in a row and one above the middle, joined by 0.25-wide doors in 0.25-thick walls
    boxes = [
        (0.0, 0.0, 1.75, 1.75),
        (2.0, 0.0, 3.75, 1.75),
        (4.0, 0.0, 5.75, 1.75),
        (2.0, 2.0, 3.75, 3.75),
        (1.75, 0.75, 2.0, 1.0),  # door 0-1
        (3.75, 0.25, 4.0, 0.5),  # door 1-2
        (2.75, 1.75, 3.0, 2.0),  # door 1-3
    ]
    return Environment(_union_of_boxes(boxes), name="rooms")


def _millimetre_corridor():
    # a 40 m corridor 1.2 m wide in millimetres, three 3 m rooms above it through 900 mm doors in
    # 150 mm walls: long and thin (aspect 33), coordinates of order 1e4
    boxes = [(0.0, 0.0, 40000.0, 1200.0)]
    for x0 in (2000.0, 18500.0, 36000.0):
        boxes.append((x0, 1350.0, x0 + 3000.0, 4350.0))
        boxes.append((x0 + 1050.0, 1200.0, x0 + 1950.0, 1350.0))
    return Environment(_union_of_boxes(boxes), name="mm_corridor")


def _one_hole():
    return Environment(
        [(0, 0), (4, 0), (4, 3), (0, 3)], holes=[[(1, 1), (2, 1), (2, 1.75), (1, 1.75)]], name="one_hole"
    )


def _holes():
    return Environment(
        [(0, 0), (6, 0), (6, 4), (0, 4)],
        holes=[
            [(1, 1), (2, 1), (2, 2), (1, 2)],
            [(3, 1), (4, 1), (3.5, 2)],
            [(4.5, 2.5), (5, 3), (4.5, 3.5), (4, 3)],
            [(1, 3), (3, 3), (3, 3.25), (1, 3.25)],
        ],
        name="holes",
    )


def _collinear():
    # Extra straight vertices on the bottom, right and left walls (cleaning drops them); floor spikes with tips at y = 2 and
    # ceiling spikes with tips at y = 2, so the ray y = 2 grazes six reflex vertices from both sides.
    bottom = [(0, 0), (1, 0), (1.75, 0), (2, 2), (2.25, 0), (3, 0), (3.75, 0), (4, 2), (4.25, 0), (5, 0)]
    right = [(6, 0), (6, 1), (6, 2), (6, 3), (6, 4)]
    top = [
        (5.75, 4),
        (5.5, 2),
        (5.25, 4),
        (4.75, 4),
        (4.5, 2),
        (4.25, 4),
        (3.25, 4),
        (3, 2),
        (2.75, 4),
        (1.75, 4),
        (1.5, 2),
        (1.25, 4),
    ]
    left = [(0, 4), (0, 3), (0, 1)]
    return Environment(bottom + right + top + left, name="collinear")


def _zigzag(teeth=20):
    # bottom peaks at y = 0.5 and top valleys at y = 2.5 are reflex and lie on two lines
    bottom = [(0.5 * k, 0.0 if k % 2 == 0 else 0.5) for k in range(2 * teeth + 1)]
    top = [(0.5 * k, 3.0 if k % 2 == 0 else 2.5) for k in range(2 * teeth, -1, -1)]
    return Environment(bottom + top, name="zigzag")


def _pillars():
    # A hall with a 7 x 7 grid of square pillars: many holes, and rows of pillar edges on common lines,
    # so that the shadows of two robots cross in O(nm) places (more union pieces than edges)
    holes = [
        [(cx - 0.15, cy - 0.15), (cx + 0.15, cy - 0.15), (cx + 0.15, cy + 0.15), (cx - 0.15, cy + 0.15)]
        for cx in range(1, 8)
        for cy in range(1, 8)
    ]
    return Environment([(0, 0), (8, 0), (8, 8), (0, 8)], holes=holes, name="pillars")


def _star(n=320, seed=20150501):
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(0.5, 1.0, n)
    ang = 2 * math.pi * np.cumsum(gaps) / gaps.sum()
    rad = 2.0 * rng.uniform(0.35, 1.0, n)
    pts = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
    pts = np.round(pts * 2**20) / 2**20  # dyadic, so edge midpoints are exact
    return Environment(pts, name="star")


# -- the catalogue ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """A named catalogue environment; ``env`` and ``points`` (``kind[_n] -> (x, y)``) are built lazily."""

    name: str

    @property
    def env(self) -> Environment:
        return environment(self.name)

    @property
    def points(self) -> dict:
        return points(self.name)

    def __str__(self) -> str:
        return self.name


def _star_points():
    env = _star()
    reflex = env.reflex_vertices
    convex = [v for v in env.outer if not any(np.array_equal(v, r) for r in reflex)]
    e = env.edges
    mid = 0.5 * (e[17, 0] + e[17, 1])
    return {
        "interior_centre": (0.0, 0.0),
        "interior_off": (0.3125, -0.1875),
        "reflex": tuple(reflex[3].tolist()),
        "reflex_2": tuple(reflex[len(reflex) // 2].tolist()),
        "vertex": tuple(convex[5].tolist()),
        "edge": tuple(mid.tolist()),
    }


ENVIRONMENTS = {
    "square": _square,
    "L": _l_shape,
    "comb": _comb,
    "spiral": _spiral,
    "rooms": _rooms,
    "mm_corridor": _millimetre_corridor,
    "one_hole": _one_hole,
    "holes": _holes,
    "collinear": _collinear,
    "zigzag": _zigzag,
    "star": _star,
    "pillars": _pillars,
}


@functools.cache
def environment(name: str) -> Environment:
    """The catalogue environment ``name`` (built once).

    Examples
    --------
    >>> environment("L").area, len(environment("holes").holes)
    (1.0, 4)
    """
    return ENVIRONMENTS[name]()


_POINTS = {
    "square": {
        "interior": (0.5, 1.25),
        "interior_centre": (1.0, 1.0),
        "edge": (2.0, 0.75),
        "vertex": (0.0, 0.0),
    },
    "L": {
        "interior": (0.25, 0.25),
        "interior_arm": (0.25, 1.25),
        "graze": (0.75, 0.25),  # the ray (−1, 1) grazes the reflex vertex (0.5, 0.5)
        "edge": (1.0, 0.25),
        "edge_by_reflex": (0.75, 0.5),
        "reflex": (0.5, 0.5),
        "vertex": (0.5, 1.5),
    },
    "comb": {
        "interior": (2.5, 0.5),
        "interior_tooth": (0.25, 2.5),
        "graze": (0.25, 1.0),  # y = 1 runs along the tooth bottoms: reflex corners, collinear edges
        "edge": (2.5, 0.0),
        "edge_tooth": (1.625, 2.0),
        "reflex": (2.25, 1.0),
        "vertex": (5.0, 3.0),
    },
    "spiral": {
        "interior_start": (0.25, 0.25),
        "interior_leg": (2.5, 0.25),
        "interior_deep": (2.0, 2.25),
        "interior_corner": (4.75, 4.75),
        "edge": (2.5, 0.5),
        "reflex": (4.5, 0.5),
        "graze_edge": (0.125, 0.5),  # along y = 0.5: the whole first wall, then the reflex corner (4.5, 0.5)
    },
    "rooms": {
        "interior": (0.875, 0.875),
        "interior_middle": (2.875, 0.875),
        "interior_top": (2.5, 3.0),
        "interior_door": (1.875, 0.875),
        "reflex": (1.75, 1.0),
        "edge": (1.875, 0.75),
        "graze": (0.0, 0.75),  # along y = 0.75: the door's lower edge and its two reflex corners
    },
    "mm_corridor": {
        "interior": (700.0, 600.0),
        "interior_room": (20000.0, 2850.0),
        "interior_door": (3500.0, 1275.0),
        "reflex": (3050.0, 1200.0),
        "edge": (25000.0, 0.0),
        "graze": (0.0, 1200.0),  # along y = 1200 the ray runs past the jambs of all three doors
        "vertex": (40000.0, 1200.0),
    },
    "one_hole": {
        "interior": (3.0, 1.5),
        "interior_2": (0.5, 0.5),
        "hole_edge": (1.5, 1.0),
        "hole_corner": (1.0, 1.0),  # a hole corner is a reflex vertex of A
        "edge": (4.0, 2.0),
        "graze": (0.0, 2.0),  # the ray (1, −1) grazes the hole corner (1, 1) and reaches (2, 0)
        "graze_2": (0.0, 1.0),  # the ray along y = 1 runs along the hole's lower edge
    },
    "holes": {
        "interior": (0.5, 0.5),
        "interior_between": (2.5, 1.5),
        "interior_right": (5.5, 1.0),
        "hole_edge": (2.0, 1.5),
        "hole_vertex": (3.5, 2.0),
        "hole_diag": (4.75, 2.75),  # on the diamond's edge (4.5, 2.5)-(5, 3)
        "edge": (3.0, 0.0),
        "graze": (0.0, 2.0),  # along y = 2: the square hole's top edge, then the triangle apex (3.5, 2)
    },
    "collinear": {
        "graze_edge": (0.0, 2.0),  # the ray along +x grazes all six spike tips and stops at (6, 2)
        "graze": (0.5, 2.0),
        "interior": (0.5, 1.0),
        "interior_mid": (3.0, 1.0),
        "reflex": (3.0, 2.0),
        "edge_straight": (6.0, 1.0),
        "edge": (6.0, 0.5),
        "edge_bottom": (0.5, 0.0),
    },
    "pillars": {
        "interior": (0.5, 0.5),
        "interior_middle": (4.5, 4.5),
        "hole_edge": (4.0, 3.85),
        "hole_corner": (3.15, 2.85),
        "edge": (8.0, 2.5),
        "graze": (0.0, 0.85),  # along y = 0.85 the ray runs along the bottom edges of a row of seven pillars
        "graze_diagonal": (0.05, 0.05),  # the ray along (1, 1) meets the first pillar head-on at its corner
    },
    "zigzag": {
        "interior": (5.0, 1.5),
        "graze_bottom": (0.0, 0.5),  # along y = 0.5 the ray grazes all 20 floor peaks
        "graze_top": (0.0, 2.5),  # along y = 2.5 it grazes all 20 ceiling valleys
        "reflex": (2.5, 0.5),
        "edge": (0.25, 0.25),
        "vertex": (10.0, 3.0),
    },
}


@functools.cache
def points(name: str) -> dict:
    """The special query points of catalogue environment ``name``.

    Examples
    --------
    >>> points("L")["reflex"]
    (0.5, 0.5)
    """
    return dict(_star_points()) if name == "star" else dict(_POINTS[name])


CASES = [Case(name) for name in ENVIRONMENTS]


def point_cases(kinds=None):
    """``(case, point_name)`` pairs for every special point, optionally only names starting with ``kinds``.

    Examples
    --------
    >>> [(str(c), k) for c, k in point_cases(["hole"])][:2]
    [('one_hole', 'hole_edge'), ('one_hole', 'hole_corner')]
    """
    out = []
    for c in CASES:
        for k in points(c.name):
            if kinds is None or k.startswith(tuple(kinds)):
                out.append((c, k))
    return out


# -- bad inputs ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BadInput:
    """Constructor arguments that must raise ``InvalidEnvironment`` with all ``fragments`` in the message."""

    name: str
    outer: object
    holes: tuple = ()
    fragments: tuple = ()

    def __str__(self) -> str:
        return self.name


_SQ = [(0, 0), (4, 0), (4, 4), (0, 4)]

BAD_INPUTS = [
    BadInput(
        "bowtie",
        [(0, 0), (2, 2), (2, 0), (0, 2)],
        fragments=("outer ring", "self-intersection", "edge 0", "edge 2"),
    ),
    BadInput(
        "self_touching_vertex",
        [(0, 0), (2, 0), (1, 1), (2, 2), (0, 2), (1, 1)],
        fragments=("outer ring", "self-intersection", "[1.0, 1.0]"),
    ),
    BadInput(
        "overlapping_collinear_edges",
        [(0, 0), (3, 0), (3, 1), (2, 1), (2, 0), (1, 0), (1, 1), (0, 1)],
        fragments=("outer ring", "self-intersection", "edge 0"),
    ),
    BadInput(
        "fold_back", [(0, 0), (2, 0), (1, 0), (1, 1)], fragments=("outer ring", "fold back", "[2.0, 0.0]")
    ),
    BadInput(
        "two_vertices", [(0, 0), (1, 1), (0, 0)], fragments=("outer ring", "at least 3 distinct", "has 2")
    ),
    BadInput(
        "repeated_only",
        [(0, 0), (0, 0), (1, 1), (1, 1)],
        fragments=("outer ring", "at least 3 distinct", "has 2"),
    ),
    BadInput("collinear", [(0, 0), (1, 0), (3, 0)], fragments=("outer ring", "zero area")),
    BadInput("empty", [], fragments=("outer ring",)),
    BadInput("not_pairs", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], fragments=("outer ring", "[x, y] pairs")),
    BadInput("not_numbers", [("a", 0), (1, 0), (0, 1)], fragments=("outer ring", "not numbers")),
    BadInput(
        "nan_vertex",
        [(0, 0), (1, 0), (float("nan"), 1), (0, 1)],
        fragments=("outer ring", "vertex 2", "non-finite"),
    ),
    BadInput(
        "inf_vertex", [(0, 0), (math.inf, 0), (0, 1)], fragments=("outer ring", "vertex 1", "non-finite")
    ),
    BadInput(
        "hole_nan",
        _SQ,
        ([(1, 1), (2, 1), (2, -math.inf)],),
        fragments=("hole 0", "vertex 2", "non-finite"),
    ),
    BadInput(
        "hole_outside",
        _SQ,
        ([(5, 5), (6, 5), (6, 6)],),
        fragments=("hole 0 vertex 2", "not inside the outer ring", "Hole lies outside shell", "[6.0, 6.0]"),
    ),
    BadInput(
        "hole_crossing_outer",
        _SQ,
        ([(3, 1), (5, 1), (5, 2), (3, 2)],),
        fragments=("hole 0 edge 2", "outer ring edge 1", "Self-intersection", "[4.0, 2.0]"),
    ),
    BadInput(
        "holes_overlapping",
        _SQ,
        ([(1, 1), (2, 1), (2, 2), (1, 2)], [(1.5, 1.5), (3, 1.5), (3, 3)]),
        fragments=("hole 1", "hole 0", "overlap", "Self-intersection"),
    ),
    BadInput(
        "holes_sharing_a_segment",
        _SQ,
        ([(1, 1), (2, 1), (2, 2), (1, 2)], [(2, 1), (3, 1), (3, 2), (2, 2)]),
        fragments=("hole 1", "hole 0", "share a segment", "Self-intersection"),
    ),
    BadInput(
        "hole_touching_outer_twice",
        _SQ,
        ([(2, 0), (3, 2), (2, 4), (1, 2)],),
        fragments=("one connected polygon", "Interior is disconnected", "hole 0 vertex"),
    ),
    BadInput(
        "holes_enclosing_a_room",
        _SQ,
        (
            [(1, 1), (3, 1), (2, 1.5)],
            [(3, 1), (3, 3), (2.5, 2)],
            [(3, 3), (1, 3), (2, 2.5)],
            [(1, 3), (1, 1), (1.5, 2)],
        ),
        fragments=("one connected polygon", "Interior is disconnected"),
    ),
    BadInput(
        "hole_in_hole",
        _SQ,
        ([(1, 1), (3, 1), (3, 3), (1, 3)], [(1.5, 1.5), (2, 1.5), (2, 2)]),
        fragments=("hole 1", "inside another hole", "Holes are nested"),
    ),
    BadInput(
        "hole_self_intersecting",
        _SQ,
        ([(1, 1), (2, 2), (2, 1), (1, 2)],),
        fragments=("hole 0", "self-intersection", "edge 0", "edge 2"),
    ),
    BadInput("hole_two_vertices", _SQ, ([(1, 1), (2, 2)],), fragments=("hole 0", "at least 3 distinct")),
]


@dataclass(frozen=True)
class BadFile:
    """File ``filename`` with ``content`` (str or bytes; ``None``: the path does not exist)."""

    name: str
    filename: str
    content: object
    fragments: tuple = ()

    def __str__(self) -> str:
        return self.name


BAD_FILES = [
    BadFile("missing", "nothing_here.json", None, ("nothing_here.json", "cannot read")),
    BadFile("binary", "binary.json", b"\xff\xfe\x00\x81garbage", ("binary.json", "cannot read")),
    BadFile("bad_json", "broken.json", '{"outer": [[0, 0], [1, 0]', ("broken.json", "not valid JSON")),
    BadFile("json_list", "list.json", "[[0, 0], [1, 0], [0, 1]]", ("list.json", "JSON object")),
    BadFile(
        "unknown_key",
        "typo.json",
        '{"outr": [[0, 0], [1, 0], [0, 1]]}',
        ("typo.json", "unknown key", "outr"),
    ),
    BadFile("missing_outer", "noouter.json", '{"name": "x"}', ("noouter.json", "missing key 'outer'")),
    BadFile(
        "bad_ring_in_file",
        "bowtie.json",
        '{"outer": [[0, 0], [2, 2], [2, 0], [0, 2]]}',
        ("bowtie.json", "outer ring", "self-intersection", "edge 0", "edge 2"),
    ),
    BadFile(
        "nan_in_file",
        "nan.json",
        '{"outer": [[0, 0], [1, 0], [NaN, 1]]}',
        ("nan.json", "outer ring", "vertex 2", "non-finite"),
    ),
    BadFile(
        "geojson_point",
        "point.geojson",
        '{"type": "Point", "coordinates": [0, 0]}',
        ("point.geojson", "'Point'", "not a Polygon"),
    ),
    BadFile(
        "geojson_no_coordinates",
        "nocoords.geojson",
        '{"type": "Polygon"}',
        ("nocoords.geojson", "coordinates"),
    ),
    BadFile(
        "geojson_hole_outside",
        "hole.geojson",
        '{"type": "Feature", "geometry": {"type": "Polygon", "coordinates": '
        "[[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]], [[5, 5], [6, 5], [6, 6], [5, 5]]]}}",
        ("hole.geojson", "hole 0", "not inside the outer ring"),
    ),
    BadFile("bad_wkt", "broken.wkt", "POLYGON ((0 0, 1 0, 1", ("broken.wkt", "not valid WKT")),
    BadFile(
        "wkt_self_intersecting",
        "bowtie.wkt",
        "POLYGON ((0 0, 2 2, 2 0, 0 2, 0 0))",
        ("bowtie.wkt", "outer ring", "self-intersection"),
    ),
]
