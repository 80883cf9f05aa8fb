"""Hypothesis strategies for random valid environments and points in them.

All coordinates are rounded to a dyadic grid (multiples of 2⁻¹⁶) so that edge midpoints are exact and a
point drawn "on an edge" is exactly on it.

* :func:`star_polygons` - star-shaped rings with random radii at sorted random angles.
* :func:`orthogonal_polygons` - two-sided "histograms": columns with random floor and ceiling heights,
  giving axis-aligned rings with many reflex vertices and (deliberately) repeated vertices that the
  environment must drop.
* :func:`environments` - either kind, optionally with 1-3 small disjoint holes strictly inside.
* :func:`points_in` - interior points, vertices (convex, reflex, on holes) and exact edge midpoints.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import assume
from hypothesis import strategies as st

from sim.geometry.environment import Environment, InvalidEnvironment

__all__ = ["environment_and_point", "environments", "orthogonal_polygons", "points_in", "star_polygons"]

GRID = 2.0**-16


def _snap(pts) -> np.ndarray:
    return np.round(np.asarray(pts, dtype=float) / GRID) * GRID


@st.composite
def star_polygons(draw, min_vertices=3, max_vertices=30):
    """A ring star-shaped about the origin: sorted angles with every gap < π, radii in [0.25, 1]·scale."""
    n = draw(st.integers(min_vertices, max_vertices))
    # gap weights in [0.6, 1] keep every angular gap below π even for a triangle (1 / 2.2 < 1/2)
    w = np.array(draw(st.lists(st.floats(0.6, 1.0), min_size=n, max_size=n)))
    rot = draw(st.floats(0.0, 2 * math.pi))
    ang = rot + 2 * math.pi * np.cumsum(w) / w.sum()
    rad = np.array(draw(st.lists(st.floats(0.25, 1.0), min_size=n, max_size=n)))
    scale = draw(st.sampled_from([1.0, 3.0, 40.0]))
    return _snap(scale * np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1))


@st.composite
def orthogonal_polygons(draw, max_columns=8):
    """An axis-aligned ring: columns of random width between a floor and a ceiling staircase."""
    k = draw(st.integers(1, max_columns))
    widths = draw(st.lists(st.integers(1, 4), min_size=k, max_size=k))
    floors, ceils = [], []
    for i in range(k):
        lo = draw(st.integers(0, 4))
        hi = draw(st.integers(lo + 1, 8))
        if i:  # neighbouring columns must share a vertical opening of positive length
            lo = min(lo, ceils[-1] - 1)
            hi = max(hi, floors[-1] + 1, lo + 1)
        floors.append(lo)
        ceils.append(hi)
    xs = np.concatenate([[0], np.cumsum(widths)])
    ring = []
    for i in range(k):
        ring += [(xs[i], floors[i]), (xs[i + 1], floors[i])]
    for i in range(k - 1, -1, -1):
        ring += [(xs[i + 1], ceils[i]), (xs[i], ceils[i])]
    return 0.25 * np.asarray(ring, dtype=float)


def _triangles(env):
    tris = shapely.constrained_delaunay_triangles(env.polygon)
    return [np.asarray(t.exterior.coords)[:3] for t in tris.geoms if t.area > 0]


def _interior_point(draw, env, tris):
    tri = tris[draw(st.integers(0, len(tris) - 1))]
    w = np.array(draw(st.lists(st.floats(0.05, 1.0), min_size=3, max_size=3)))
    return (w / w.sum()) @ tri


@st.composite
def environments(draw, holes=True, max_holes=3):
    """A valid :class:`Environment`: star-shaped or orthogonal outer ring, optionally with holes."""
    outer = draw(st.one_of(star_polygons(), orthogonal_polygons()))
    try:
        env = Environment(outer, name="random")
    except InvalidEnvironment:
        assume(False)  # rounding onto the grid can (rarely) make a tiny star polygon degenerate
    if not holes:
        return env
    rings = []
    for _ in range(draw(st.integers(0, max_holes))):
        c = _interior_point(draw, env, _triangles(env))
        clearance = env.boundary_distance(c)
        rho = clearance * draw(st.floats(0.2, 0.6))
        if rho < 100 * GRID:  # too little room: snapping could push the hole onto the boundary
            continue
        m = draw(st.integers(3, 6))
        phase = draw(st.floats(0.0, 2 * math.pi))
        ang = phase + 2 * math.pi * np.arange(m) / m
        rr = rho * np.array(draw(st.lists(st.floats(0.5, 1.0), min_size=m, max_size=m)))
        hole = _snap(c + np.stack([rr * np.cos(ang), rr * np.sin(ang)], axis=1))
        try:
            env = Environment(env.outer, [*rings, hole], name="random")
        except InvalidEnvironment:
            continue
        rings.append(hole)
    return env


@st.composite
def offices(draw):
    """A corridor with rooms off one or both sides, behind walls of any thickness through one door each,
    at any scale and offset: walls often thinner than the MJCF wall band (0.02 diam(A))."""
    rooms = draw(st.integers(1, 4))
    wall = draw(st.floats(0.005, 0.2))  # of a room's side
    door = draw(st.floats(0.1, 0.6))
    corridor = draw(st.floats(0.2, 1.0))
    boxes = [(0.0, 0.0, float(rooms), corridor)]
    for i in range(rooms):
        x0, x1 = i + wall / 2, i + 1 - wall / 2
        at = draw(st.floats(x0 + door / 2, x1 - door / 2))
        boxes += [
            (x0, corridor + wall, x1, corridor + 1.0),
            (at - door / 2, corridor, at + door / 2, corridor + wall),
        ]
        if draw(st.booleans()):
            boxes += [(x0, -1.0, x1, -wall), (at - door / 2, -wall, at + door / 2, 0.0)]
    ring = np.array(shapely.union_all([shapely.box(*b) for b in boxes]).simplify(0).exterior.coords[:-1])
    scale = 10.0 ** draw(st.floats(-2.0, 4.0))
    offset = np.array(draw(st.tuples(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0))))
    return Environment((ring + offset) * scale, name="office")


@st.composite
def points_in(draw, env, kinds=("interior", "vertex", "edge")):
    """A point of A, labelled: ``(kind, (x, y))`` with kind in ``kinds``.

    ``vertex`` includes convex, straight and reflex vertices of every ring; ``edge`` is an exact edge
    midpoint (exact because coordinates are dyadic).
    """
    kind = draw(st.sampled_from(kinds))
    if kind == "vertex":
        v = env.vertices
        return kind, tuple(v[draw(st.integers(0, len(v) - 1))].tolist())
    if kind == "edge":
        e = env.edges
        i = draw(st.integers(0, len(e) - 1))
        return kind, tuple((0.5 * (e[i, 0] + e[i, 1])).tolist())
    q = _interior_point(draw, env, _triangles(env))
    assume(env.contains(q))
    return kind, tuple(q.tolist())


@st.composite
def environment_and_point(draw, holes=True, kinds=("interior", "vertex", "edge")):
    """``(env, kind, point)``."""
    env = draw(environments(holes=holes))
    kind, p = draw(points_in(env, kinds))
    return env, kind, p
