"""Visibility polygons VP (eq. 3) and frontiers (eq. 16) against the independent oracle in ``oracle.py``."""

from __future__ import annotations

import ast
import math
import pathlib

import numpy as np
import pytest
from hypothesis import find, given, settings
from shapely.geometry import Point

from sim.experiments.scenario import ASSETS
from sim.geometry.environment import Environment
from sim.geometry.visibility import visibility, visibility_polygon
from tests.support import oracle
from tests.support.catalogue import CASES, environment, point_cases
from tests.support.strategies import environment_and_point

# Tolerance for lengths: 1e-9 of the domain's diameter.  Both sides find a boundary point by one
# ray/segment intersection in double precision; for rays kept ≥1e-7 rad away from vertex directions
# that costs a few ulps times 1/sin(incidence angle), far below 1e-9·diam unless a ray hits an edge
# almost edge-on (incidence < ~1e-6 rad), which the catalogue's dyadic shapes never produce.
REL = 1e-9

# Rays closer than this to a vertex direction are excluded from radial comparisons: there the radial
# function of VP jumps (frontiers) and its value is not defined by either side.
AVOID = 1e-9


def _test_angles(env, p, vis, n=360, near=1e-7, seed=0):
    """n generic angles plus angles 1e-7 rad either side of every vertex direction, none within AVOID."""
    rng = np.random.default_rng(seed)
    crit = oracle.vertex_angles(env, p, vis.vertices)
    generic = rng.uniform(-math.pi, math.pi, n)
    close = np.concatenate([crit - near, crit + near]) if near else np.empty(0)
    th = np.concatenate([generic, close])
    gap = np.abs((th[:, None] - crit[None, :] + math.pi) % (2 * math.pi) - math.pi).min(axis=1)
    return th[gap > AVOID]


def _check_radial(env, p, vis, **kw):
    th = _test_angles(env, p, vis, **kw)
    want = oracle.first_hits(env, p, thetas=th)[0]
    got = oracle.radial(vis.polygon, p, th)
    err = np.abs(got - want)
    k = int(np.argmax(err))
    assert err[k] <= REL * env.diameter, (
        f"{env.name} p={p}: theta={th[k]!r} radial(VP)={got[k]!r} oracle first_hit={want[k]!r}"
    )
    return len(th)


# -- the oracle itself, on hand-computed rays (exact direction vectors) ------------------------------------

HAND_RAYS = [
    # (environment, point, direction, expected distance, why)
    ("collinear", (0, 2), (1, 0), 6.0, "grazes six spike tips from both sides, stops at the straight vertex"),
    ("collinear", (0.5, 2), (1, 0), 5.5, "same row from an interior point"),
    ("collinear", (0, 2), (1, 2**-10), 1.5 * 8192 / 8193 * math.sqrt(1 + 2**-20), "left flank of spike 1.5"),
    ("collinear", (0, 2), (1, -(2**-10)), 2 * 8192 / 8193 * math.sqrt(1 + 2**-20), "left flank of spike 2"),
    ("zigzag", (0, 0.5), (1, 0), 20.0, "grazes all twenty floor peaks"),
    ("zigzag", (0, 2.5), (1, 0), 20.0, "grazes all twenty ceiling valleys"),
    ("L", (0.75, 0.25), (-1, 1), 0.75 * math.sqrt(2), "grazes the reflex vertex, reaches the left wall"),
    ("L", (0.5, 0.5), (1, 1), 0.0, "from the reflex vertex straight out of A"),
    ("L", (0.5, 0.5), (-1, -1), 0.5 * math.sqrt(2), "from the reflex vertex to the corner (0, 0)"),
    ("L", (0.5, 0.5), (1, 0), 0.5, "along an edge to a convex corner"),
    ("L", (0.5, 0.5), (0, 1), 1.0, "along the other edge"),
    ("one_hole", (0, 2), (1, -1), 2 * math.sqrt(2), "grazes the hole corner (1, 1), reaches (2, 0)"),
    ("one_hole", (1.5, 1), (0, 1), 0.0, "from the hole's edge into the hole"),
    ("one_hole", (1.5, 1), (0, -1), 1.0, "from the hole's edge to the floor"),
    ("one_hole", (0, 1), (1, 0), 4.0, "along the hole's lower edge and on to the far wall"),
    ("square", (2, 0.75), (1, 0), 0.0, "from an edge outward"),
    ("square", (2, 0.75), (0, 1), 1.25, "along the edge"),
    ("square", (2, 0.75), (-1, 0), 2.0, "across"),
    ("square", (0, 0), (1, 1), 2 * math.sqrt(2), "corner to corner"),
    ("square", (0, 0), (-1, 1), 0.0, "out of a convex corner"),
    ("comb", (0.25, 1), (1, 0), 4.75, "along the tooth bottoms: edges on y = 1 and openings"),
]


@pytest.mark.parametrize(("name", "p", "d", "want", "why"), HAND_RAYS, ids=[r[4] for r in HAND_RAYS])
def test_oracle_hand_rays(name, p, d, want, why):
    got, _ = oracle.first_hits(environment(name), p, directions=[d])
    assert got[0] == pytest.approx(want, rel=1e-15, abs=1e-15)


def test_oracle_is_independent_of_the_implementation():
    tree = ast.parse(pathlib.Path(oracle.__file__).read_text())
    mods = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    mods += [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert not [m for m in mods if m.split(".")[0] == "sim"], mods


def test_oracle_visibility_polygon_hand_checked():
    L = environment("L")
    poly, _ = oracle.visibility_polygon(L, (0.75, 0.25))
    # from (0.75, 0.25) the arm is seen up to the ray through the reflex vertex (0.5, 0.5): that ray
    # meets x = 0 at y = 1, so VP = lower bar (0.5) + triangle (0, 0.5)-(0.5, 0.5)-(0, 1) (0.125)
    assert poly.area == pytest.approx(0.625, rel=1e-14)
    assert oracle.frontier_intervals(L, (0.75, 0.25))[0][1:] == pytest.approx(
        (0.25 * math.sqrt(2), 0.75 * math.sqrt(2)), rel=1e-14
    )


# -- VP against the oracle ----------------------------------------------------------------------------------


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=str)
def test_visibility_polygon_radial_matches_oracle(case, name):
    env, p = case.env, case.points[name]
    vis = visibility(env, p)
    assert _check_radial(env, p, vis) > 300


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=str)
def test_visibility_polygon_area_matches_oracle(case, name):
    env, p = case.env, case.points[name]
    vis = visibility(env, p)
    ref, _ = oracle.visibility_polygon(env, p)
    # both areas are shoelace sums of O(m) vertices each exact to ~1e-16 relative
    assert vis.area == pytest.approx(ref.area, rel=REL)
    assert vis.polygon.area == pytest.approx(ref.area, rel=REL)
    assert vis.polygon.symmetric_difference(ref).area <= REL * env.area


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=str)
def test_visibility_polygon_is_in_A_and_contains_p(case, name):
    env, p = case.env, case.points[name]
    vis = visibility(env, p)
    tol = REL * env.diameter
    vp = visibility_polygon(env, p)
    assert vp.is_valid and not vp.interiors
    assert vp.equals_exact(vis.polygon, 0.0)
    x, y = vis.vertices[:, 0], vis.vertices[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0  # counter-clockwise
    assert env.polygon.buffer(tol).covers(vp)
    assert vp.distance(Point(p)) <= tol
    np.testing.assert_array_equal(vis.point, np.asarray(p, float))


def _merged(intervals, tol):
    """Merge (t0, t1) intervals that touch (within tol)."""
    out = []
    for t0, t1 in sorted(intervals):
        if out and t0 <= out[-1][1] + tol:
            out[-1][1] = max(out[-1][1], t1)
        else:
            out.append([t0, t1])
    return out


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=str)
def test_frontiers(case, name):
    """Every Frontier(reflex, a, b) satisfies eq. (16), and together they are the oracle's frontiers.

    Checked for each frontier, with tol = 1e-9·diam:
      * ``reflex`` is a reflex vertex of A;
      * reflex, a, b lie on one ray from x (distance from the line x–b ≤ tol, same side of x);
      * ‖x − reflex‖ ≤ ‖x − a‖ < ‖x − b‖ (eq. 16; equality when p_a = p_r);
      * a and b are on ∂VP, the midpoint of [a, b] is on ∂VP and not on ∂A, and b is on ∂A;
      * beyond b: along the frontier's direction the oracle's one-sided limits of the visible length
        (just clockwise / just counter-clockwise of the vertex direction) are ‖a − x‖ and ‖b − x‖, i.e.
        the union of frontiers per direction equals the oracle's frontier intervals (with collinear
        walls of ∂A removed).
    """
    env, p = case.env, case.points[name]
    x = np.asarray(p, float)
    vis = visibility(env, p)
    tol = REL * env.diameter
    reflex = env.reflex_vertices
    boundary = vis.polygon.exterior
    got = {}
    for f in vis.frontiers:
        r, a, b = (np.asarray(v, float) for v in (f.reflex, f.a, f.b))
        assert np.abs(reflex - r).max(axis=1).min() <= tol, f"{f.reflex} is not a reflex vertex of A"
        u = (b - x) / np.linalg.norm(b - x)
        for q in (r, a):
            assert abs(u[0] * (q - x)[1] - u[1] * (q - x)[0]) <= tol
            assert np.dot(q - x, u) >= -tol
        dr, da, db = (float(np.linalg.norm(q - x)) for q in (r, a, b))
        assert dr <= da + tol and da < db, (dr, da, db)
        mid = 0.5 * (a + b)
        for q in (a, b, mid):
            assert boundary.distance(Point(q)) <= tol
        assert env.boundary_distance(mid) > tol, f"frontier {a}->{b} runs along ∂A"
        assert env.boundary_distance(b) <= tol, f"frontier end {b} is not on ∂A"
        theta = math.atan2(u[1], u[0])
        key = next((k for k in got if abs((k - theta + math.pi) % (2 * math.pi) - math.pi) <= AVOID), theta)
        got.setdefault(key, []).append((da, db))
    ref = {}
    for theta, t0, t1 in oracle.frontier_intervals(env, p, tol=tol):
        key = next((k for k in ref if abs((k - theta + math.pi) % (2 * math.pi) - math.pi) <= AVOID), theta)
        ref.setdefault(key, []).append((t0, t1))
    got_m = sorted((k, iv) for k, v in got.items() for iv in _merged(v, tol))
    ref_m = sorted((k, iv) for k, v in ref.items() for iv in _merged(v, tol))
    assert len(got_m) == len(ref_m), f"frontiers {got_m} vs oracle {ref_m}"
    for (k1, (a1, b1)), (k2, (a2, b2)) in zip(got_m, ref_m, strict=True):
        assert abs((k1 - k2 + math.pi) % (2 * math.pi) - math.pi) <= AVOID
        assert a1 == pytest.approx(a2, abs=tol) and b1 == pytest.approx(b2, abs=tol)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_point_outside_raises_naming_it(case):
    env = case.env
    x0, y0, x1, y1 = env.bounds
    outside = [(x1 + 0.375, 0.5 * (y0 + y1)), (x0 - 1.25, y0 - 2.5)]
    outside += [tuple(np.asarray(h, float).mean(axis=0).tolist()) for h in env.holes]  # inside a hole
    for q in outside:
        assert not env.contains(q)
        with pytest.raises(ValueError) as info:
            visibility(env, q)
        assert repr(float(q[0])) in str(info.value) and repr(float(q[1])) in str(info.value)
        with pytest.raises(ValueError):
            visibility_polygon(env, q)


def test_non_finite_point_raises():
    env = environment("square")
    with pytest.raises(ValueError, match="nan"):
        visibility(env, (math.nan, 1.0))


# -- random environments ----------------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(case=environment_and_point())
def test_random_environments_match_oracle(case):
    env, _kind, p = case
    vis = visibility(env, p)
    _check_radial(env, p, vis, n=96, near=0.0, seed=len(env.vertices))
    ref, _ = oracle.visibility_polygon(env, p)
    assert vis.area == pytest.approx(ref.area, rel=REL, abs=REL * env.area)
    assert env.polygon.buffer(REL * env.diameter).covers(vis.polygon)


def test_holes_strategy_generates_holes():
    # the strategy must actually exercise holes; otherwise the test above proves less than it claims
    env = find(environment_and_point(), lambda c: len(c[0].holes) >= 2 and c[1] == "vertex")
    assert isinstance(env[0], Environment)


@pytest.mark.parametrize("side", [(-1, -1), (0, -1), (1, -1)])
def test_a_point_a_few_ulps_from_a_door_jamb_sees_its_neighbours_polygon(side):
    """A robot a few ulps below the corner of a door jamb (tests/data/held-out-office.json, the
    corner (28.4, 14.5)) passed the on-boundary test, but the sweep found no sector and a run
    failed there.  Visibility jumps at a reflex vertex, and a point 1e-14 from it is on no
    definite side at the sweep's tolerance: its polygon is now that of a point a hair beside it,
    which is the oracle's polygon seen from 1e-9 beside the corner in one of eight directions
    (up to the sliver between the points, far below 1e-9 of |A|), and inside A."""
    env = Environment.from_file(pathlib.Path(__file__).parents[1] / "data" / "held-out-office.json")
    c = np.array([28.4, 14.5])
    p = c + np.array(side) * 4 * np.spacing(c)
    area = visibility_polygon(env, p).area
    beside = [c + 1e-9 * np.array([math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)]) for k in range(8)]
    limits = [oracle.visibility_polygon(env, q)[0].area for q in beside if env.contains(q)]
    assert min(abs(area - a) for a in limits) <= 1e-9 * env.area
    assert env.polygon.buffer(1e-9).contains(visibility_polygon(env, p))


def test_visibility_beside_a_jog_of_an_ulp_matches_the_oracle():
    """Two walls that miss lining up by an ulp (0.15 - 0.05 against 0.1): the sweep divided by zero at
    most points before such vertices were merged; now every point gets the oracle's polygon."""
    x = 0.15 - 0.05
    ring = [(0.2, 1.0), (0.2, 1.2), (0.9, 1.2), (0.9, 2.0), (0.1, 2.0), (0.1, 1.2), (x, 1.2), (x, 1.0)]
    env = Environment([*ring, (0, 1), (0, 0), (1, 0), (1, 1)], name="jog")
    rng = np.random.default_rng(3)
    pts = [p for p in rng.uniform(0.0, 2.0, (400, 2)) if env.contains(p)]
    pts += [p for p in np.array([0.1, 1.2]) + rng.normal(0.0, 1e-3, (40, 2)) if env.contains(p)]
    assert len(pts) > 150
    for p in pts:
        vp = visibility_polygon(env, p)
        # both exact; shapely rounds each overlay vertex once
        assert vp.area == pytest.approx(oracle.visibility_polygon(env, p)[0].area, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("name", ["study1", "study3", "study4", "study5", "office"])
def test_an_ulp_from_a_vertex_along_a_wall_the_sweep_answers(name):
    """A robot can stop an ulp from a corner, along a wall (a flipped law drove one of study 3's to
    (0, 2.4999999999999996), beside the vertex (0, 2.5)): translated to it, the two vertices round
    to one and the sweep divided by zero.  Every such point of the bundled maps now has a VP, inside
    A and of positive area (its area may jump from the vertex's: at a reflex vertex it does)."""
    env = Environment.from_file(ASSETS / "environments" / f"{name}.json")
    for ring in (env.outer, *env.holes):
        for k, v in enumerate(ring):
            for w in (ring[k - 1], ring[(k + 1) % len(ring)]):
                p = np.nextafter(v, w)
                if not env.contains(p):
                    continue
                vp = visibility_polygon(env, p)
                # 1e-9 |A|: far above the exact areas' round-off, far below any visible region
                assert 0 < vp.area <= env.area * (1 + 1e-9), (name, k, p.tolist())
