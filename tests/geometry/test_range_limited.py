"""The range-limited visibility polygon against the full sweep: inside its exact range it is the same polygon.

The oracle is the full sweep (``visibility``), which the range-limited one must reproduce bit for
bit on every boundary piece that meets the disc it is exact in, and on the nearest reflex corner.
The visibility disc C = VP ∩ B(x, r) then has the same segments bit for bit (as a cyclic
sequence: the two polygons may start at different corners) and arcs to ``ARC_TOL``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from sim.geometry import office_grid, room_points
from sim.geometry.constants import CLOSURE, FRONTIER
from sim.geometry.kernels import reflex_reach
from sim.geometry.sampling import uniform_points
from sim.geometry.visibility import star_disc, visibilities, visibility
from tests.support.catalogue import CASES
from tests.support.pinches import PINCHES, pinch_domain, pinch_points

ARC_TOL = 1e-12
"""Radians.  The clip of a visibility polygon to a disc sums each arc's sweep from the turns of the
polygon outside the disc (kernels.clip), and the two polygons differ out there: each turn is within
an ulp (~4e-16 rad) of exact, so a few hundred of them stay far below this."""


def _pieces(vis):
    """(start, end, label) rows of the polygon's boundary pieces, in order."""
    v = vis.vertices
    return np.c_[v, np.roll(v, -1, axis=0), vis.labels]


def _distance(p, a, b):
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
    return np.hypot(*(a + t[:, None] * d - p).T)


def _inside(vis, radius):
    """The pieces that meet the closed disc B(point, radius), in polygon order."""
    rows = _pieces(vis)
    near = _distance(vis.point, rows[:, 0:2], rows[:, 2:4]) <= radius
    return rows[near]


def _cyclic_equal(a, b) -> bool:
    if a.shape != b.shape:
        return False
    return len(a) == 0 or any(np.array_equal(np.roll(a, s, axis=0), b) for s in range(len(a)))


def assert_same_inside(full, limited, r):
    """The checks of the module notes, for one point."""
    rho = limited.exact_within
    assert rho >= r
    if math.isinf(rho):
        assert np.array_equal(full.vertices, limited.vertices) and np.array_equal(full.labels, limited.labels)
        return
    # pieces a hair inside the exact range: round-off in this distance must not pick different ones
    inner = rho * (1 - 1e-9)
    assert _cyclic_equal(_inside(full, inner), _inside(limited, inner))
    assert not np.any(_inside(limited, inner)[:, 4] == CLOSURE)
    n_f, n_l = len(full.vertices), len(limited.vertices)
    px, py = full.point
    assert reflex_reach(full.vertices, 0, n_f, px, py) == reflex_reach(limited.vertices, 0, n_l, px, py)
    a, b = star_disc(full, r), star_disc(limited, r)
    assert _cyclic_equal(
        np.c_[a.segments.reshape(-1, 4), a.labels], np.c_[b.segments.reshape(-1, 4), b.labels]
    )
    assert a.arcs.shape == b.arcs.shape
    assert np.abs(np.sort(a.arcs, axis=0) - np.sort(b.arcs, axis=0)).max(initial=0.0) <= ARC_TOL
    assert abs(a.area - b.area) <= ARC_TOL * r * r * (1 + len(a.arcs))


@pytest.mark.parametrize("seed", [15, 16, 17])
@pytest.mark.parametrize("case", CASES, ids=str)
def test_catalogue_points_and_random_points(case, seed):
    """Special points (on edges, at vertices, grazing rows of collinear vertices) and random ones."""
    env = case.env
    rng = np.random.default_rng(seed)
    pts = np.array(list(case.points.values()) + uniform_points(env, 40, rng).tolist())
    r = rng.uniform(0.02, 0.25, len(pts)) * env.diameter
    full = [visibility(env, p) for p in pts]
    # full_share=1: the range-limited sweep answers unless it would sweep every edge
    limited = visibilities(env, pts, r, limited=True, full_share=1.0)
    for f, lim, ri in zip(full, limited, r, strict=True):
        assert_same_inside(f, lim, ri)
    # many answers come from the range-limited sweep, not from its fallback (in a convex room
    # none can: with no reflex corner, the whole polygon must be checked)
    limited_share = np.mean([math.isfinite(v.exact_within) for v in limited])
    assert limited_share > 0.3 or len(env.reflex_vertices) == 0, limited_share


@pytest.fixture(scope="module")
def office():
    """An office grid of 12 x 12 rooms (1632 vertices) and points in it, with graze and wall points."""
    env = office_grid(12)
    rng = np.random.default_rng(3)
    x = room_points(12, 12, 3, rng, margin=0.0)
    h, a = 1 / 32, 3 / 8
    special = [
        (5.5, 6 + a),  # along y = 6 + a: a row of door jambs through many rooms
        (3.5, 2.5),  # along a door's centre lines, both ways
        (7 + h, 7.3),  # on a wall face (the point is on an edge)
        (7 + h, 7 + a),  # at a door jamb (a reflex vertex)
        (0.0, 4.5),  # on the outer wall, facing a door
        (7 - h, 3 + h),  # at a convex corner of a plus-shaped hole
    ]
    pts = np.concatenate([np.array(special), x])
    r = rng.uniform(0.2, 0.35, len(pts))
    return env, pts, r


def test_office_grid(office):
    env, pts, r = office
    full = [visibility(env, p) for p in pts]
    limited = visibilities(env, pts, r, limited=True)
    for f, lim, ri in zip(full, limited, r, strict=True):
        assert_same_inside(f, lim, ri)
    # the range-limited polygons sweep a few rooms' walls, not the building's
    assert np.mean([len(v.vertices) for v in limited]) < 0.3 * np.mean([len(v.vertices) for v in full])


def test_wider_exact_ranges(office):
    """A range beyond the sensing radius (the cells need the neighbours' polygons exact in B_i)."""
    env, pts, r = office
    rho = 3 * r[:80]
    full = [visibility(env, p) for p in pts[:80]]
    for f, lim, ri in zip(full, visibilities(env, pts[:80], rho, limited=True), rho, strict=True):
        assert_same_inside(f, lim, ri)


def test_unlimited_and_default_are_the_full_sweep(office):
    env, pts, r = office
    rr = r[:20].copy()
    rr[::2] = math.inf
    for p, ri, lim in zip(pts[:20], rr, visibilities(env, pts[:20], rr, limited=True), strict=True):
        if math.isinf(ri):
            f = visibility(env, p)
            assert lim.exact_within == math.inf
            assert np.array_equal(f.vertices, lim.vertices) and np.array_equal(f.labels, lim.labels)
    # small environments take the full sweep unless forced
    square = CASES[0].env
    (v,) = visibilities(square, [(0.5, 0.5)], [0.1])
    assert v.exact_within == math.inf and np.array_equal(v.vertices, visibility(square, (0.5, 0.5)).vertices)


def test_a_range_taking_in_most_walls_runs_the_full_sweep():
    env = office_grid(3)
    (v,) = visibilities(env, [(1.5, 1.5)], [2.5], limited=True)
    assert v.exact_within == math.inf
    assert np.array_equal(v.vertices, visibility(env, (1.5, 1.5)).vertices)


def test_closure_pieces_are_neither_walls_nor_frontiers(office):
    env, pts, r = office
    for v in visibilities(env, pts[:50], r[:50], limited=True):
        closure = v.labels == CLOSURE
        assert not np.any(closure & (v.labels == FRONTIER))
        if closure.any():
            # they lie beyond the exact range
            rows = _pieces(v)[closure]
            assert _distance(v.point, rows[:, 0:2], rows[:, 2:4]).min() > v.exact_within


def test_bad_points_are_named_as_by_the_full_sweep(office):
    env = office[0]
    with pytest.raises(ValueError, match=r"point \(7.0, 7.0\) is outside the environment 'office12x12'"):
        visibilities(env, [(0.5, 0.5), (7.0, 7.0)], [0.3, 0.3], limited=True)
    with pytest.raises(ValueError, match="2 points but 1 exact_within"):
        visibilities(env, [(0.5, 0.5), (1.5, 1.5)], [0.3], limited=True)


def _forest(seed: int, count: int = 150):
    """A 10 x 10 hall with ``count`` random square pillars, apart from each other and from the walls."""
    from sim.geometry import Environment

    rng = np.random.default_rng(seed)
    pillars = []
    while len(pillars) < count:
        c, h = rng.uniform(0.5, 9.5, 2), rng.uniform(0.03, 0.12)
        box = shapely.box(c[0] - h, c[1] - h, c[0] + h, c[1] + h).buffer(0.02, join_style="mitre")
        if all(not box.intersects(p) for p, _ in pillars):
            pillars.append(
                (
                    box,
                    [(c[0] - h, c[1] - h), (c[0] + h, c[1] - h), (c[0] + h, c[1] + h), (c[0] - h, c[1] + h)],
                )
            )
    return Environment([(0, 0), (10, 0), (10, 10), (0, 10)], [q for _, q in pillars], name="forest")


@pytest.mark.parametrize("seed", [1, 2])
def test_forest_of_pillars(seed):
    """Frontiers everywhere: rays past a near pillar end on far ones, often beyond the walls swept."""
    env = _forest(seed)
    rng = np.random.default_rng(seed)
    pts = uniform_points(env, 150, rng)
    r = rng.uniform(0.2, 1.5, len(pts))
    full = [visibility(env, p) for p in pts]
    limited = visibilities(env, pts, r, limited=True)
    for f, lim, ri in zip(full, limited, r, strict=True):
        assert_same_inside(f, lim, ri)
    assert np.mean([math.isfinite(v.exact_within) for v in limited]) > 0.5


@pytest.mark.parametrize("name", sorted(PINCHES))
def test_pinch_domains(name):
    """Rings that touch at a point: at the pinch the range-limited sweep keeps every wedge's fan."""
    env = pinch_domain(name)
    rng = np.random.default_rng(5)
    pts = np.array([p for _kind, p in pinch_points(env)] + uniform_points(env, 30, rng).tolist())
    r = rng.uniform(0.05, 0.3, len(pts)) * env.diameter
    full = [visibility(env, p) for p in pts]
    limited = visibilities(env, pts, r, limited=True, full_share=1.0)
    for f, lim, ri in zip(full, limited, r, strict=True):
        assert_same_inside(f, lim, ri)
    # measured 36-78 % across these domains: the fallback to the full sweep is not what answers
    assert np.mean([math.isfinite(v.exact_within) for v in limited]) > 0.3
