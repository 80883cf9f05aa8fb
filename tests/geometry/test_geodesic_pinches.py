"""Geodesics where rings touch (pinches): distances, discs, H_g, its gradient and the cells, regularised.

A path runs in the interior of A, touching ∂A but never passing through a pinch from one wedge of A
into another.  The reference is :class:`tests.support.geodesic_oracle.Shrunk`: shortest paths in A
shrunk by ε (shapely, all vertices in the graph), which bound the regularised distance g from above
and exceed it by O(ε).  Points on ∂A or at a pinch are moved a distance δ into a wedge of A found by the
exact ray test (:func:`tests.support.geodesic_oracle.wedges_at`); g moves by at most that much.

Tolerances
----------
* ``EPS`` = 1e-9 · diam(A): the erosion.  Its corners sit at most ``MITRE`` · ε from those of A, and a
  shortest path here has fewer than 10 bends, each costing at most 2 · MITRE · ε: ``KEPS`` = 200 ε.
  (Measured: g_ε − g ≤ 13 ε on these domains, and it scales with ε.)
* ``DELTA`` = 1e-6 · diam(A): how far a point of ∂A is moved into A for the oracle.
Both are far below the error of a path through a pinch, which is of the order of the domain.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from sim.geometry import geodesic as G
from sim.geometry.sampling import uniform_points
from sim.geometry.union import coverage
from sim.geometry.visibility import visibility
from tests.support.catalogue import environment
from tests.support.geodesic_oracle import Shrunk, inside_wedge, wedges_at
from tests.support.oracle import central_differences
from tests.support.pinches import PINCHES, pinch_domain, pinch_points, pinch_vertices

NAMES = sorted(PINCHES)
ORDINARY = ["L", "comb", "rooms", "one_hole", "holes"]
EPS = 1e-9
KEPS = 200.0
DELTA = 1e-6

_SHRUNK: dict = {}


def _env(name):
    return pinch_domain(name) if name in PINCHES else environment(name)


def _shrunk(name) -> Shrunk:
    if name not in _SHRUNK:
        env = _env(name)
        _SHRUNK[name] = Shrunk(env, EPS * env.diameter)
    return _SHRUNK[name]


def _reps(env, dom: Shrunk, q) -> list[tuple[np.ndarray, float]]:
    """Points of A_ε standing in for q, each with a bound on how far g moves: (point, slack).

    At a pinch, one per wedge (g from the pinch is the least over its wedges); near a pinch,
    the point δ into the wedge q lies in (reached through the pinch's closure in that wedge);
    on a wall, the point δ along the inward normal.
    """
    q = np.asarray(q, dtype=float)
    delta = DELTA * env.diameter
    if dom.covers(q)[0]:
        return [(q, 0.0)]
    for P in pinch_vertices(env):
        r = math.hypot(*(q - P))
        if r == 0.0:
            return [(inside_wedge(env, P, w, delta), delta) for w in wedges_at(env, P)]
        if r <= 1e3 * delta:
            th = math.atan2(q[1] - P[1], q[0] - P[0])
            for w in wedges_at(env, P):
                if (th - w[0]) % (2 * math.pi) <= w[1] + 1e-12:
                    return [(inside_wedge(env, P, w, delta), r + delta)]
            raise AssertionError(f"{q.tolist()} is in no wedge of {P.tolist()}")
    e = np.asarray(env.edges, dtype=float)
    ab = e[:, 1] - e[:, 0]
    t = np.clip(((q - e[:, 0]) * ab).sum(1) / (ab * ab).sum(1), 0.0, 1.0)
    k = int(np.argmin(np.hypot(*(e[:, 0] + t[:, None] * ab - q).T)))
    n = np.array([-ab[k, 1], ab[k, 0]]) / math.hypot(*ab[k])  # A is on the left of every edge
    return [(q + delta * n, delta + math.hypot(*(e[k, 0] + t[k] * ab[k] - q)))]


def _bounds(env, dom, s, targets):
    """(lower, upper) bounds on the regularised g(s, q) for each target, from the oracle."""
    lo = np.full(len(targets), np.inf)
    hi = np.full(len(targets), np.inf)
    t_reps = [_reps(env, dom, q) for q in targets]
    keps = KEPS * dom.eps
    for rs, ss in _reps(env, dom, s):
        pts = np.array([p for reps in t_reps for p, _ in reps])
        slack = np.array([st for reps in t_reps for _, st in reps])
        owner = np.repeat(np.arange(len(targets)), [len(reps) for reps in t_reps])
        g = dom.distances(rs, pts)
        np.minimum.at(lo, owner, g - ss - slack - keps)
        np.minimum.at(hi, owner, g + ss + slack)
    return lo, hi


def _points(name, n, seed):
    env = _env(name)
    rng = np.random.default_rng(seed)
    return uniform_points(env, n, rng)


# -- geodesic distance -----------------------------------------------------------------------------------


def test_hand_computed_paths_go_round_the_pinch():
    # Two rooms: from below the wall to above it, round the door on the right, not through (0, 4).
    two_rooms = pinch_domain("two_rooms")
    d = math.hypot(5, 1) + 0.5 + math.hypot(5, 0.5)  # (1,3) -> (6,4) -> (6,4.5) -> (1,5)
    assert G.geodesic_distance(two_rooms, (1, 3), (1, 5)) == pytest.approx(d, rel=1e-15)
    # Two pillars touching corner to corner: round one pillar, not through (4, 4).
    pillars = pinch_domain("two_holes_at_a_point")
    assert G.geodesic_distance(pillars, (3, 5), (5, 3)) == pytest.approx(4 + 2 * math.sqrt(2), rel=1e-15)
    # A hole in a corner: round its two far vertices, not through the corner (0, 0).
    corner = pinch_domain("hole_at_outer_vertex")
    d = 2 * math.hypot(1, 0.9) + math.sqrt(2)
    assert G.geodesic_distance(corner, (1, 0.1), (0.1, 1)) == pytest.approx(d, rel=1e-15)
    # Along the floor through a hole's tip on it: blocked; round the hole instead.
    edge = pinch_domain("hole_at_outer_edge")
    d = 2 * math.hypot(1, 2) + 2  # (2,0) -> (3,2) -> (5,2) -> (6,0)
    assert G.geodesic_distance(edge, (2, 0), (6, 0)) == pytest.approx(d, rel=1e-15)
    # From the pinch itself, each wedge is open: straight to either side.
    assert G.geodesic_distance(edge, (4, 0), [(2, 0), (6, 0)]).tolist() == [2.0, 2.0]


def test_a_reflex_wedge_at_a_pinch_is_a_bend_point():
    """Spikes tip to tip at (4, 4): in the 270° wedge below the tips a path bends at (4, 4)."""
    env = pinch_domain("spikes_tip_to_tip")
    graph = G.reflex_graph(env)
    assert [4.0, 4.0] in graph.points.tolist()
    # (6, 5) and (2, 5) lie beside the spikes, in the wide wedge: round the tip.
    assert G.geodesic_distance(env, (6, 5), (2, 5)) == pytest.approx(2 * math.sqrt(5), rel=1e-15)
    # (4, 6) lies between the spikes, in the other wedge: over the right spike's top, not through the tip.
    d = 2 + math.sqrt(0.5) + 1.5 * math.sqrt(2)  # (6,5) -> (6,7) -> (5.5,7.5) -> (4,6)
    assert G.geodesic_distance(env, (6, 5), (4, 6)) == pytest.approx(d, rel=1e-15)


@pytest.mark.parametrize("name", NAMES + ORDINARY)
def test_distance_matches_the_shrunk_domain_oracle(name):
    env = _env(name)
    dom = _shrunk(name)
    targets = _points(name, 30, 1)
    sources = list(_points(name, 4, 2))
    if name in PINCHES:
        special = [p for _kind, p in pinch_points(env)]
        targets = np.concatenate([targets, special])
        sources += special[:: max(1, len(special) // 12)]
    for s in sources:
        g = G.geodesic_distance(env, s, targets)
        lo, hi = _bounds(env, dom, s, targets)
        assert (g >= lo).all() and (g <= hi).all(), (name, s.tolist(), targets[(g < lo) | (g > hi)].tolist())


def test_segments_through_a_pinch_are_seen_as_the_visibility_polygon_sees_them():
    """sees(x, q) agrees with q ∈ VP(x) (the regularised sweep) on rays through every pinch.

    Beyond a pinch, along the ray from x, a point is seen only if it is in x's wedge (a wedge of π or
    more, grazed); short of the pinch, and the pinch itself, always.
    """
    checked = 0
    for name in NAMES:
        env = pinch_domain(name)
        for P in pinch_vertices(env):
            wedges = wedges_at(env, P)
            for w in wedges:
                x = inside_wedge(env, P, w, 0.3)
                for f in (0.5, 1.0, 1.0 + 2.0**-20, 1.25):
                    q = x + f * (P - x)
                    if not env.contains(q):
                        continue
                    th = math.atan2(q[1] - P[1], q[0] - P[0])
                    same = f <= 1.0 or (th - w[0]) % (2 * math.pi) <= w[1]
                    assert G.sees(env, x, [q])[0] == same, (name, x.tolist(), q.tolist())
                    if f != 1.0:  # the pinch itself is a vertex of VP(x), on its boundary
                        vp = visibility(env, x).polygon
                        assert bool(vp.buffer(1e-12).contains(shapely.Point(q))) == same
                    checked += 1
    assert checked > 40


# -- geodesic discs and H_g ------------------------------------------------------------------------------


def _robot_points(env):
    """Robots at each pinch, 0.05 into each wedge there, on a wall next to it, and two in the open."""
    out = []
    for P in pinch_vertices(env):
        out.append(P.copy())
        out += [inside_wedge(env, P, w, 0.05) for w in wedges_at(env, P)]
    out += [p for kind, p in pinch_points(env) if kind == "wall0.25"][:2]
    return out


@pytest.mark.parametrize("name", NAMES)
def test_disc_membership_matches_the_oracle(name):
    env = pinch_domain(name)
    dom = _shrunk(name)
    q = _points(name, 150, 3)
    for x in _robot_points(env):
        r = 0.3 * env.diameter
        inside = G.geodesic_disc(env, x, r).contains(q)
        lo, hi = _bounds(env, dom, x, q)
        assert inside[hi < r].all() and not inside[lo > r].any(), (name, x.tolist())


def _oracle_union(env, dom, robots, radii, widen: float):
    """∪ over robots and their stand-ins of GD_ε(rep, r ± (slack + widen)): (lower, upper) areas.

    ``upper`` adds the area the inscribed polygons miss and |A \\ A_ε|, so that
    lower ≤ |∪ GD| ≤ upper for the regularised geodesic discs (module notes).
    """
    low, high, miss = [], [], 0.0
    for x, r in zip(robots, radii, strict=True):
        for rep, slack in _reps(env, dom, x):
            if r - slack > 0:
                low.append(dom.disc(rep, r - slack)[0])
            poly, m = dom.disc(rep, r + slack + widen)
            high.append(poly)
            miss += m
    upper = shapely.union_all(high).area + miss + (env.area - dom.polygon.area)
    return shapely.union_all(low).area, upper


@pytest.mark.parametrize("name", NAMES)
def test_coverage_is_bracketed_by_the_oracle_discs(name):
    env = pinch_domain(name)
    dom = _shrunk(name)
    robots = _robot_points(env)
    rng = np.random.default_rng(4)
    radii = rng.uniform(0.15, 0.35, len(robots)) * env.diameter
    for group in (robots[:1], robots[1:3], robots):
        r = radii[: len(group)]
        ours = G.geodesic_coverage(env, group, r) * env.area
        lower, upper = _oracle_union(env, dom, group, r, KEPS * dom.eps)
        # lower and upper are shapely areas: 1e-9 of |A| covers their round-off
        assert lower - 1e-9 * env.area <= ours <= upper + 1e-9 * env.area, (name, len(group))
        if len(group) == 1:
            assert G.geodesic_disc(env, group[0], r[0]).area == pytest.approx(ours, rel=1e-12)


def test_a_robot_at_a_pinch_covers_every_wedge():
    """At a pinch GD holds every wedge's disc; one step into a wedge, the others are reached round about."""
    env = pinch_domain("two_rooms")
    P = np.array([0.0, 4.0])
    r = 2.0
    at = G.geodesic_disc(env, P, r)
    below, above = (inside_wedge(env, P, w, 1e-3) for w in wedges_at(env, P))
    assert at.contains([(0.5, 3.0), (0.5, 5.0)]).tolist() == [True, True]
    assert G.geodesic_disc(env, below, r).contains([(0.5, 3.0), (0.5, 5.0)]).tolist() == [True, False]
    assert G.geodesic_disc(env, above, r).contains([(0.5, 3.0), (0.5, 5.0)]).tolist() == [False, True]
    h_at = G.geodesic_coverage(env, [P], [r])
    h_parts = G.geodesic_coverage(env, [below], [r]) + G.geodesic_coverage(env, [above], [r])
    # the two 1e-3-steps lose a sliver of width ~1e-3 along the far arcs and walls
    assert h_at == pytest.approx(h_parts, abs=2 * 2 * r * 1e-3 * 4 / env.area)


# -- the gradient (G) ------------------------------------------------------------------------------------


def _agrees(g, env, x, r) -> bool:
    """(G) equals a central difference of the exact H_g at one of three steps, within 1e-4 relative.

    As in ``tests/geometry/test_geodesic.py``: a large step meets the kinks of H_g, a small one the
    round-off of the exact union; a wrong gradient matches neither.
    """
    scale = max(np.abs(g).max(), 1e-9)
    for h in (1e-4, 1e-5, 1e-6):
        fd = central_differences(lambda y: G.geodesic_coverage(env, y, r), x, h * env.diameter)
        if np.abs(fd - g).max() <= 1e-4 * scale:
            return True
    return False


@pytest.mark.parametrize("name", NAMES)
def test_gradient_matches_finite_differences_next_to_pinches(name):
    """Robots in the wedges at each pinch (H_g is smooth there: they are off the pinch by 0.05-0.5)."""
    env = pinch_domain(name)
    rng = np.random.default_rng(9)
    x = []
    for P in pinch_vertices(env):
        for w in wedges_at(env, P):
            x.append(inside_wedge(env, P, w, rng.uniform(0.05, 0.5)))
    x = np.array(x)
    r = rng.uniform(0.1, 0.35, len(x)) * env.diameter
    g = G.geodesic_gradient(env, x, r)
    assert np.abs(g).max() > 0
    assert _agrees(g, env, x, r), (name, x.tolist(), r.tolist())


@pytest.mark.parametrize("name", NAMES)
def test_robots_at_pinches_and_on_their_walls_are_handled(name):
    env = pinch_domain(name)
    pts = np.array([p for kind, p in pinch_points(env) if kind in ("at", "near1e-09", "wall9.31323e-10")])
    r = np.full(len(pts), 0.3 * env.diameter)
    g = G.geodesic_gradient(env, pts, r)
    assert g.shape == (len(pts), 2) and np.isfinite(g).all()
    hg = G.geodesic_coverage(env, pts, r)
    # a visibility disc lies in the geodesic disc of its radius; both are exact
    assert coverage(env, pts, r) - 1e-12 <= hg <= 1.0 + 1e-12


# -- cells ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_cells_partition_the_discs_and_hold_the_power_closest_points(name):
    """Cells tile ∪ GD_i; deep inside cell i, i is power-closest by the oracle's distances."""
    env = pinch_domain(name)
    dom = _shrunk(name)
    x = np.array(_robot_points(env)[1:5])
    r = np.full(len(x), 0.25 * env.diameter)
    h = env.diameter / 200.0  # the default resolution
    eps = 1e-4 * env.diameter
    cells = G.geodesic_cells(env, x, r, max_error=eps)
    union = shapely.union_all([d.to_polygon(eps) for d in G.geodesic_discs(env, x, r)]).intersection(
        env.polygon
    )
    tol = 1e-9 * env.area  # shapely round-off of differences and unions
    assert abs(sum(c.area for c in cells) - union.area) <= tol
    q = _points(name, 200, 5)
    bounds = [_bounds(env, dom, xi, q) for xi in x]
    for i, c in enumerate(cells):
        deep = c.polygon.buffer(-3 * h)  # the bisectors are accurate to O(h)
        inside = shapely.intersects_xy(deep, q[:, 0], q[:, 1])
        assert (bounds[i][0][inside] <= r[i]).all()
        for j in range(len(x)):
            # i's power distance, at most its upper bound, never exceeds j's, at least its lower bound
            pi = np.square(bounds[i][0][inside]) - r[i] ** 2
            pj = np.square(bounds[j][1][inside]) - r[j] ** 2
            assert (pi <= pj + 1e-9).all(), (name, i, j)
