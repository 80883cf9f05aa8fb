"""Domains whose rings touch at points: accepted, and visibility, discs, H and cells exact there.

References: :func:`tests.support.oracle.visibility_region` (VP from exact ray first-hit predicates,
Fraction arithmetic where a float sign is in doubt, as the union of its wedge triangles, so that the
several fans at a pinch are all kept), the closed-form circle-polygon area, and shapely unions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from sim.geometry import Environment, cells, coverage, visibility_disc
from sim.geometry.visibility import visibility
from tests.support import oracle
from tests.support.pinches import PINCHES, pinch_domain, pinch_points, pinch_vertices

NAMES = sorted(PINCHES)


def _pieces(geom):
    return [g for g in getattr(geom, "geoms", [geom]) if g.geom_type == "Polygon" and g.area > 0]


@pytest.mark.parametrize("name", NAMES)
def test_touching_rings_are_accepted_and_the_pinch_is_a_shared_vertex(name):
    outer, holes = PINCHES[name]
    env = pinch_domain(name)
    want = Polygon(outer, holes)
    assert shapely.is_valid(want)
    # cleaning keeps the point set: same area, and the symmetric difference is empty
    assert env.area == pytest.approx(want.area, rel=1e-15)
    assert env.polygon.symmetric_difference(want).area == 0.0
    assert env.cleaning.pinches == len(pinch_vertices(env)) > 0
    # every touching point is a vertex of every ring through it
    for p in pinch_vertices(env):
        through = [i for i, r in enumerate(env.rings) if shapely.intersects_xy(shapely.LinearRing(r), *p)]
        having = [i for i, r in enumerate(env.rings) if any(np.array_equal(p, v) for v in r)]
        assert through == having and len(having) >= 2


def _cases():
    out = []
    for name in NAMES:
        env = pinch_domain(name)
        for kind, p in pinch_points(env):
            out.append((name, kind, p))
    return out


CASES = _cases()


def _id(c):
    return f"{c[0]}-{c[1]}-{c[2][0]:.6g},{c[2][1]:.6g}"


@pytest.mark.parametrize("case", CASES, ids=_id)
def test_visibility_polygon_matches_exact_oracle(case):
    name, kind, p = case
    env = pinch_domain(name)
    vis = visibility(env, p)
    ref = oracle.visibility_region(env, p)
    mine = vis.polygon
    assert mine.is_valid
    # the area of the symmetric difference: 1e-12 |A| is 10^4 above the rounding of the O(m) vertex
    # coordinates (each an intersection of a ray and an edge, good to a few ulps of diam(A))
    assert shapely.symmetric_difference(mine, ref).area <= 1e-12 * env.area, kind
    assert vis.area == pytest.approx(ref.area, rel=1e-12, abs=1e-12 * env.area)
    # every vertex of VP lies on the oracle's boundary: no spike through a pinch, no lost fan
    tol = 1e-9 * env.diameter  # the same few-ulp rounding, measured as a distance
    boundary = ref.boundary
    far = max(boundary.distance(shapely.Point(v)) for v in vis.vertices)
    assert far <= tol, (kind, far)
    # and back: at every vertex direction, both one-sided limits of the exact ray test are on ∂VP.
    # A limit is a ray/edge intersection; from a point at distance d from a pinch, rays towards far
    # vertices meet the walls through the pinch at angles ~ d / diam(A), so both it and VP's vertex
    # carry an error ~ ulp · diam(A)² / d along the wall: the tolerance grows that way below 1e-6.
    limits = oracle.visibility_polygon(env, p)[1]
    ends = [p + t * np.array([math.cos(th), math.sin(th)]) for th, t0, t1 in limits for t in (t0, t1)]
    back = max(mine.boundary.distance(shapely.Point(q)) for q in ends)
    assert back <= _conditioned(env, p, tol), (kind, back)
    if kind == "at":
        # VP at the pinch holds one fan per wedge of A there, all meeting at p; the wedges are the
        # runs of directions in which the exact ray test leaves p at all
        th = np.linspace(-math.pi, math.pi, 7200, endpoint=False) + 1e-4
        inside = oracle.first_hits(env, p, thetas=th)[0] > 0
        n_fans = int(np.sum(inside & ~np.roll(inside, 1)))
        assert n_fans >= 2
        assert len(_pieces(mine)) == n_fans
        assert sum(np.array_equal(v, p) for v in vis.vertices) == n_fans


@pytest.mark.parametrize("case", [c for c in CASES if c[1] != "at"], ids=_id)
def test_frontiers_match_exact_oracle(case):
    name, _kind, p = case
    env = pinch_domain(name)
    # frontier lengths are differences of ray limits: the rounding and conditioning of the limits
    tol = _conditioned(env, p, 1e-9 * env.diameter)
    want = sorted(t1 - t0 for _th, t0, t1 in oracle.frontier_intervals(env, p, tol=tol))
    got = sorted(f.length for f in visibility(env, p).frontiers if f.length > tol)
    assert len(got) == len(want)
    np.testing.assert_allclose(got, want, rtol=0, atol=tol)


def _conditioned(env, p, tol):
    """``tol``, or the error bound ulp · diam(A)² / d of a ray limit at distance d > 0 from a pinch."""
    d = min(math.dist(p, q) for q in pinch_vertices(env))
    return tol if d == 0 else max(tol, 1e-15 * env.diameter**2 / d)


@pytest.mark.parametrize("case", [c for c in CASES if c[1] in ("at", "near0.25", "wall0.25")], ids=_id)
def test_disc_area_matches_closed_form(case):
    name, _kind, p = case
    env = pinch_domain(name)
    ref = oracle.visibility_region(env, p)
    for r in (0.5, 2.0, 6.0):
        want = sum(oracle.circle_polygon_area(g, p, r) for g in _pieces(ref))
        got = visibility_disc(env, p, r).area
        # two exact formulas over O(m) pieces in double precision: 1e-10 relative is 10^5 above rounding
        assert got == pytest.approx(want, rel=1e-10, abs=1e-13 * r * r)


def _teams(env, seed=0):
    """Robot teams with members at and around the pinches, plus Halton-like spread points."""
    rng = np.random.default_rng(seed)
    pts = [
        p
        for k, p in pinch_points(env, radii=(1e-6, 0.25), directions=4)
        if k in ("at", "near0.25", "wall0.25")
    ]
    teams = []
    for _ in range(3):
        idx = rng.choice(len(pts), size=min(5, len(pts)), replace=False)
        teams.append(np.array([pts[i] for i in idx]))
    return teams


@pytest.mark.parametrize("name", NAMES)
def test_H_with_unlimited_radii_is_the_union_of_visibility_polygons(name):
    env = pinch_domain(name)
    for x in _teams(env):
        want = shapely.union_all([oracle.visibility_region(env, p) for p in x]).area / env.area
        got = coverage(env, x, [math.inf] * len(x))
        # H is a sum of O(n m) exact pieces; the shapely union's rounding is of the same few ulps
        assert got == pytest.approx(want, rel=1e-10), name


@pytest.mark.parametrize("name", NAMES)
def test_H_with_finite_radii_is_inside_the_polygon_bracket(name):
    env = pinch_domain(name)
    for x in _teams(env, seed=1):
        r = np.linspace(1.0, 3.0, len(x))
        inner, outer = [], []
        for p, ri in zip(x, r, strict=True):
            vp = oracle.visibility_region(env, p)
            i_gon, o_gon = oracle.disc_polygons(p, ri, 1024)
            inner.append(vp.intersection(i_gon))
            outer.append(vp.intersection(o_gon))
        lo = shapely.union_all(inner).area / env.area
        hi = shapely.union_all(outer).area / env.area
        got = coverage(env, x, r)
        # the bracket itself is exact; the slack only absorbs shapely's rounding of the unions
        assert lo * (1 - 1e-12) <= got <= hi * (1 + 1e-12), (name, lo, got, hi)
        assert hi - lo < 1e-4  # a 1024-gon bracket is that tight, so the test can fail


@pytest.mark.parametrize("name", NAMES)
def test_cells_sum_to_H_lemma5(name):
    env = pinch_domain(name)
    for x in _teams(env, seed=2):
        for r in (np.full(len(x), 1.5), np.full(len(x), math.inf)):
            cs = cells(env, x, r)
            h = coverage(env, x, r)
            # Lemma 5: sum_i |V_i| = H |A| (uniform density); both sides exact up to rounding
            assert sum(c.area for c in cs) == pytest.approx(h * env.area, rel=1e-10)
            for i, c in enumerate(cs):
                assert c.area <= visibility_disc(env, x[i], min(r[i], 4 * env.diameter)).area * (1 + 1e-12)


def test_holes_touching_at_two_points_enclosing_a_room_are_refused():
    with pytest.raises(ValueError, match="one connected polygon"):
        Environment(
            [(0, 0), (8, 0), (8, 8), (0, 8)],
            [
                [(2, 2), (6, 2), (4, 3)],
                [(6, 2), (6, 6), (5, 4)],
                [(6, 6), (2, 6), (4, 5)],
                [(2, 6), (2, 2), (3, 4)],
            ],
        )
