"""Free robots and the explorer's direction (``VisibilityPowerController(escape=True, line_search=True)``).

The claims (``controllers.local_check``):

* the robots that announce themselves free in a period (covered from above,
  :func:`controllers.local_check.covered_from_above`) are, all together, inside the union of the
  discs of the robots that are not, so whatever they do H cannot fall through them;
* the escape direction heads for the centroid of the uncovered area the robot sees, which
  :func:`sim.geometry.visibility_bound.exclusive_centroid` computes with true arcs.

The oracles are shapely overlays of 1024-gons that bracket every disc (inscribed ⊂ disc ⊂
circumscribed) and visibility polygons computed by shapely alone (``tests.support.oracle``), and
the exact H of ``sim.geometry.union.coverage`` with the map.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from controllers.base import announced, local_views, view_reach
from controllers.local_check import escape_direction
from controllers.rollout import rollout
from controllers.visibility_power import VisibilityPowerController
from sim.geometry.union import effective_radii, pack
from sim.geometry.visibility import visibility
from sim.geometry.visibility_bound import exclusive_centroid
from tests.support.catalogue import environment
from tests.support.oracle import disc_polygons
from tests.support.oracle import visibility_polygon as oracle_vp
from tests.support.robots import packed_cluster

# a 1024-gon misses 1 - sin(2π/1024)/(2π/1024) ≈ 6.3e-6 of its disc's area, the circumscribed one
# as much again: the two brackets of a region of discs differ by about 1.3e-5 of the discs' areas
BRACKET = 2e-5


def _brackets(env, x, r):
    vps = [oracle_vp(env, p)[0] for p in x]
    inner = [vp.intersection(disc_polygons(p, ri)[0]) for vp, p, ri in zip(vps, x, r, strict=True)]
    outer = [vp.intersection(disc_polygons(p, ri)[1]) for vp, p, ri in zip(vps, x, r, strict=True)]
    return inner, outer


@pytest.mark.parametrize("name", ["square", "L", "rooms", "one_hole", "comb"])
def test_exclusive_centroid_matches_the_polygon_overlay(name):
    """Area and centroid of C_d minus the others' discs, against the bracketing 1024-gon overlays."""
    env = environment(name)
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(6):
        x = packed_cluster(env, 4, rng, 0.06 * env.diameter)
        r = rng.uniform(0.08, 0.25, 4) * env.diameter
        packed = pack([visibility(env, p) for p in x], r)
        inner, outer = _brackets(env, x, r)
        for d in range(4):
            rest = [j for j in range(4) if j != d]
            area, c = exclusive_centroid(packed, d, rest, env.diameter)
            small = inner[d].difference(shapely.unary_union([outer[j] for j in rest]))
            big = outer[d].difference(shapely.unary_union([inner[j] for j in rest]))
            assert small.area - 1e-12 <= area <= big.area + 1e-12
            if small.area < 1e-3 * float(np.pi * r[d] ** 2):
                continue  # a sliver: its centroid is not worth a tolerance
            # the centroid moves by at most (the brackets' difference) · diam / area, both ways
            tol = 2.0 * (big.area - small.area) * env.diameter / small.area + 1e-12
            assert np.hypot(*(c - np.array(small.centroid.coords[0]))) <= tol
            checked += 1
    assert checked >= 8


@pytest.mark.parametrize("name", ["square", "L", "rooms", "comb"])
def test_the_free_robots_are_inside_the_union_of_the_others(name):
    """∪_E C ⊆ ∪_N C for the robots E that announce themselves free, over many clocks (the lemma of
    covered_from_above), and free robots do occur."""
    env = environment(name)
    rng = np.random.default_rng(3)
    law = VisibilityPowerController(line_search=True, escape=True)
    seen = 0
    for _ in range(4):
        x = packed_cluster(env, 7, rng, 0.02 * env.diameter)
        r = effective_radii(env, rng.uniform(0.08, 0.25, 7) * env.diameter)
        inner, outer = _brackets(env, x, r)
        reach = view_reach(law, 0.05, float(r.max()))
        for clock in range(12):
            views = announced(law, local_views(env, x, r, period=0.05, clock=clock, reach=reach))
            free = [v.index for v in views if law.announce(v)]
            # what every robot heard is what the free robot said
            for v in views:
                assert all(f == (j in free) for j, f in zip(v.neighbour_ids, v.neighbour_free, strict=True))
            if not free:
                continue
            rest = shapely.unary_union([outer[j] for j in range(7) if j not in free])
            lost = shapely.unary_union([inner[j] for j in free]).difference(rest).area
            assert lost <= BRACKET * sum(float(np.pi * r[j] ** 2) for j in free)
            seen += len(free)
    assert seen >= 10


@pytest.mark.parametrize("name", ["L", "rooms", "comb", "one_hole"])
def test_clustered_rollouts_with_free_robots_and_explorers_never_lower_h(name):
    """Exact H (the map) along a clustered start: free robots, turn-takers and explorers together."""
    env = environment(name)
    rng = np.random.default_rng(5)
    x = packed_cluster(env, 9, rng, 0.015 * env.diameter)
    r = effective_radii(env, rng.uniform(0.1, 0.2, 9) * env.diameter)
    law = VisibilityPowerController(line_search=True, escape=True)
    run = rollout(env, x, r, law, steps=200, dt=0.05)
    # ROUND_OFF of controllers.local_check per move, for at most 9 movers a period, with margin
    assert -np.diff(run.coverage).min() <= 9e-12
    assert run.coverage[-1] > run.coverage[0] + 0.05  # the cluster did spread


def test_escape_heads_for_the_centroid_of_what_is_uncovered():
    """A nested robot in a corridor, with the uncovered corridor on one side only, heads that way."""
    from sim.geometry.environment import Environment

    hall = Environment([(0, 0), (10, 0), (10, 1), (0, 1)])
    x, r = [(1.0, 0.5), (1.2, 0.5)], [2.0, 0.5]
    view = local_views(hall, x, r)[1]  # inside robot 0's disc, which covers x < 3
    d = escape_direction(view, False)
    # the uncovered part it sees is the rectangle 3 < x < 10 (its centroid (6.5, 0.5)), at 4 r_i
    assert d[0] > 0 and abs(d[1]) <= 1e-9 * d[0]
    assert np.hypot(*d) == pytest.approx(4 * 0.5)
