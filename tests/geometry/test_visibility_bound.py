"""The map-free visibility bound and the exact exclusive area (``sim.geometry.visibility_bound``).

Oracles: the brute-force visibility polygons of ``tests/support/oracle.py`` (exact predicates, no
sweep), shapely overlays of inscribed and circumscribed 1024-gons that bracket every disc, and, for
the exclusive area, H with and without the disc from ``sim.geometry.union.coverage`` (the exposed
boundary of the union, a different decomposition).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from sim.geometry.environment import Environment
from sim.geometry.sampling import uniform_points
from sim.geometry.union import coverage, effective_radii, gaussian_mixture, pack
from sim.geometry.visibility import visibility
from sim.geometry.visibility_bound import (
    bounded_visibility,
    clearance_parameter,
    exclusive_area,
    exit_parameter,
)
from tests.support.catalogue import ENVIRONMENTS, environment
from tests.support.oracle import disc_polygons
from tests.support.oracle import visibility_polygon as oracle_vp
from tests.support.robots import random_configuration

# shapely overlays of polygons with O(10-1000) vertices and coordinates O(10): round-off ~1e-14 of
# |A|; 1e-12 leaves a wide margin and is far below any area the tests look at.
OVERLAY = 1e-12


def _targets(env, x, vis, rng, k):
    """k random points of VP(x): along random rays from x, at random fractions of the visible length."""
    poly = vis.polygon
    out = []
    while len(out) < k:
        d = rng.normal(size=2)
        y = x + d / np.hypot(*d) * rng.uniform(0, 0.4) * env.diameter
        if poly.covers(shapely.Point(y)):
            out.append(y)
    return out


@pytest.mark.parametrize("name", sorted(ENVIRONMENTS))
def test_bound_is_a_subset_of_the_true_visibility_polygon(name):
    """VP_x(y) ⊆ VP(y) (the module's lemma), and it is the visibility of y inside the polygon VP(x)."""
    env = environment(name)
    rng = np.random.default_rng(12)
    for x in uniform_points(env, 6, rng):
        vis = visibility(env, x)
        inside = Environment(vis.vertices, name="VP(x)")
        for y in _targets(env, x, vis, rng, 4):
            bound = bounded_visibility(vis, y).polygon
            truth = oracle_vp(env, y)[0]
            assert bound.difference(truth).area <= OVERLAY * env.area
            # the visibility of y in the polygon VP(x) by the brute-force oracle: the same set
            assert bound.symmetric_difference(oracle_vp(inside, y)[0]).area <= OVERLAY * env.area


def test_bound_misses_what_only_a_frontier_hides_and_keeps_the_labels():
    env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    here = visibility(env, (1.5, 0.5))  # sees the lower arm and a wedge of the upper one
    bound = bounded_visibility(here, (0.5, 0.5))
    # from (0.5, 0.5) the whole L is visible (area 3); inside VP(x) only VP(x) itself (area 2.5)
    assert bound.area == pytest.approx(2.5, abs=1e-15)
    assert visibility(env, (0.5, 0.5)).area == 3.0
    # the old frontier keeps its label; every other piece is a wall of ∂A
    assert sorted(set(bound.labels.tolist())) == sorted(set(here.labels.tolist()))


def test_bound_refuses_a_point_outside_vp():
    env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    here = visibility(env, (1.5, 0.5))
    with pytest.raises(ValueError, match=r"outside the visibility polygon of \[1\.5, 0\.5\]"):
        bounded_visibility(here, (0.6, 1.8))  # in A, behind the reflex corner (1, 1)


@pytest.mark.parametrize("name", sorted(ENVIRONMENTS))
def test_exclusive_area_is_what_the_disc_adds_to_h(name):
    env = environment(name)
    rng = np.random.default_rng(3)
    for _ in range(8):
        x, r = random_configuration(env, rng)
        r = effective_radii(env, r)
        vis = [visibility(env, p) for p in x]
        p = pack(vis, r)
        h = coverage(env, x, r, visibilities=vis) * env.area
        for d in range(len(x)):
            others = [j for j in range(len(x)) if j != d]
            area, pieces = exclusive_area(p, d, others, env.diameter)
            rest = coverage(env, x[others], r[others], visibilities=[vis[j] for j in others]) if others else 0
            # two Green's-theorem sums of O(100) terms with coordinates O(10): ~1e-14 of |A|
            assert area == pytest.approx(h - rest * env.area, abs=1e-12 * env.area)
            assert (pieces == 0) == (area <= 1e-12 * env.area)


def test_exclusive_area_lies_between_polygonal_brackets():
    """|D_in \\ ∪ U_out| ≤ |D \\ ∪ U| ≤ |D_out \\ ∪ U_in|, discs replaced by inscribed/circumscribed 1024-gons."""
    env = environment("rooms")
    rng = np.random.default_rng(8)
    for _ in range(6):
        x, r = random_configuration(env, rng, infinite=False)
        vis = [visibility(env, p) for p in x]
        p = pack(vis, r)
        vps = [oracle_vp(env, q)[0] for q in x]
        inner = [vp.intersection(disc_polygons(q, ri)[0]) for vp, q, ri in zip(vps, x, r, strict=True)]
        outer = [vp.intersection(disc_polygons(q, ri)[1]) for vp, q, ri in zip(vps, x, r, strict=True)]
        for d in range(len(x)):
            others = [j for j in range(len(x)) if j != d]
            area, _ = exclusive_area(p, d, others, env.diameter)
            lo = inner[d].difference(shapely.unary_union([outer[j] for j in others])).area
            hi = outer[d].difference(shapely.unary_union([inner[j] for j in others])).area
            assert lo - OVERLAY * env.area <= area <= hi + OVERLAY * env.area
            assert hi - lo < 1e-3 * env.area  # the bracket is tight enough to mean something


def test_exclusive_area_with_a_density():
    env = environment("L")
    phi = gaussian_mixture(env, [(0.25, 1.25), (0.75, 0.25)], [0.2, 0.3])
    x, r = np.array([(0.3, 1.2), (0.4, 0.9), (0.7, 0.3)]), np.array([0.35, 0.3, 0.4])
    vis = [visibility(env, q) for q in x]
    p = pack(vis, r)
    h = coverage(env, x, r, phi, vis)
    for d in range(3):
        others = [j for j in range(3) if j != d]
        area, _ = exclusive_area(p, d, others, env.diameter, phi)
        rest = coverage(env, x[others], r[others], phi, [vis[j] for j in others])
        # Gauss-Legendre quadrature of φ along exact pieces: ~1e-13 relative; 1e-10 is a margin
        assert area == pytest.approx(h - rest, abs=1e-10)


def test_a_disc_inside_another_contributes_nothing():
    env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    p = pack([visibility(env, (2.0, 2.0)), visibility(env, (2.3, 2.0))], [1.0, 0.5])
    assert exclusive_area(p, 1, [0], env.diameter) == (0.0, 0)
    area, pieces = exclusive_area(p, 0, [1], env.diameter)
    assert area == pytest.approx(math.pi * (1.0 - 0.25), abs=1e-14) and pieces == 2


def test_exit_and_clearance_parameters():
    square = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    assert exit_parameter(square, 0.5, 0.5, 2.0, 0.0) == 0.25
    # a point on a wall: its own edge (met at t = 0) does not stop it; the law never steps outward there
    assert exit_parameter(square, 1.0, 0.5, 1.0, 0.0) == math.inf
    t, side = clearance_parameter(square, 0.5, 0.5, 1.0, 1.0, 0.1)
    assert t == pytest.approx(0.4, abs=1e-15) and side == (0.0, 0.0)
    # within 0.1 of x = 1: moving at it is stopped at once, along it or away from it is not
    assert clearance_parameter(square, 0.95, 0.5, 1.0, 0.0, 0.1) == (0.0, (-1.0, 0.0))
    assert clearance_parameter(square, 0.95, 0.5, 0.0, 0.1, 0.1)[0] == pytest.approx(0.4 / 0.1, abs=1e-12)
    assert clearance_parameter(square, 0.95, 0.5, -1.0, 0.0, 0.1)[0] == pytest.approx(0.85, abs=1e-15)


@pytest.mark.parametrize("name", ["L", "rooms", "holes", "star"])
def test_clearance_keeps_the_distance_to_the_boundary(name):
    """Stopping c from every edge of VP(x) keeps c from ∂A (checked with the map's distance)."""
    env = environment(name)
    c = 0.01 * env.diameter
    rng = np.random.default_rng(5)
    for x in uniform_points(env, 40, rng, margin=c):
        vis = visibility(env, x)
        d = rng.normal(size=2) * env.diameter
        t, _ = clearance_parameter(vis.vertices, x[0], x[1], d[0], d[1], c)
        t = min(1.0, t, exit_parameter(vis.vertices, x[0], x[1], d[0], d[1]))
        # the end point is c from ∂A up to the round-off of the capsule intersection (1e-12 of c)
        assert env.boundary_distance(x + t * d) >= c * (1 - 1e-9)
