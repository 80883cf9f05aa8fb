"""The range-limited visibility power diagram: Lemmas 1, 3, 4 and 5, against independent computations."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from sim.geometry.environment import Environment
from sim.geometry.partition import cell, cell_by_overlay, cells
from sim.geometry.sampling import uniform_points
from sim.geometry.union import coverage, effective_radii
from sim.geometry.visibility import visibility_disc
from tests.support.catalogue import CASES
from tests.support.robots import random_configuration

# Two exact computations in double precision: Green's theorem over different piece sets.
# Their sums of O(100) terms of size |A| agree to a few hundred ulps, far inside 1e-9.
LEMMA5_TOL = 1e-9


@pytest.mark.parametrize("case", CASES, ids=str)
def test_cells_sum_to_H_lemma5(case):
    """Σ|V_i| / |A| = H (Lemma 5), H from the exposed union boundary, V_i from the cell kernel."""
    env = case.env
    rng = np.random.default_rng(5)
    for _ in range(8):
        x, r = random_configuration(env, rng)
        total = sum(c.area for c in cells(env, x, r)) / env.area
        assert abs(total - coverage(env, x, r)) <= LEMMA5_TOL


@pytest.mark.parametrize("case", CASES[:9], ids=str)
def test_cell_kernel_matches_polygon_overlay(case):
    """The compiled cells equal a GEOS overlay of VP_i \\ ∪(VP_j ∩ H_ij) clipped exactly to B_i."""
    env = case.env
    rng = np.random.default_rng(11)
    for _ in range(4):
        x, r = random_configuration(env, rng)
        fast = cells(env, x, r)
        for i in range(len(x)):
            ref = cell_by_overlay(env, i, x, r)
            # GEOS rounds each overlay vertex once: 1e-9 relative to |A| is far above that
            assert abs(fast[i].area - ref.area) <= 1e-9 * env.area
            assert abs(fast[i].region.arc_length() - ref.region.arc_length()) <= 1e-9 * env.diameter


@pytest.mark.parametrize("case", CASES, ids=str)
def test_cells_tile_the_covered_union_lemma1(case):
    """Cells have disjoint interiors and their union is the union of visibility discs (Lemma 1)."""
    env = case.env
    rng = np.random.default_rng(1)
    x, r = random_configuration(env, rng, n_max=8)
    # drawing polygons with chords within 1e-7 of the arcs: overlaps and gaps below 1e-5·|A| are chords
    tol = 1e-5 * env.area
    polys = [c.to_polygon(1e-7) for c in cells(env, x, r)]
    for i in range(len(polys)):
        for j in range(i):
            assert polys[i].intersection(polys[j]).area <= tol
    re = effective_radii(env, r)
    union = shapely.union_all(
        [visibility_disc(env, p, ri).to_polygon(1e-7) for p, ri in zip(x, re, strict=True)]
    )
    assert abs(shapely.union_all(polys).area - union.area) <= tol


def test_coincident_robots_lemma3():
    env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    x = [(2.0, 2.0), (2.0, 2.0), (2.0, 2.0)]
    c = cells(env, x, [0.5, 1.0, 1.0])
    # the smaller radius gets nothing; equal radii: the lower index keeps the shared cell
    assert c[0].area == 0.0
    assert c[1].area == pytest.approx(math.pi, rel=1e-15)
    assert c[2].area == 0.0
    assert sum(ci.area for ci in c) / env.area == pytest.approx(coverage(env, x, [0.5, 1.0, 1.0]), abs=1e-15)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_distributed_cells_equal_global_lemma4(case):
    """Each cell from only the robots in B_c^i (Algorithm 1) equals the cell with every robot known."""
    env = case.env
    rng = np.random.default_rng(4)
    x = uniform_points(env, 12, rng)
    r = rng.uniform(0.05, 0.3, 12) * env.diameter
    everyone = cells(env, x, r)
    for i in range(len(x)):
        local = cell(env, i, x, r)
        known = set(local.known)
        assert all(np.hypot(*(x[j] - x[i])) <= r[i] + r.max() for j in known)
        assert local.area == everyone[i].area
        assert np.array_equal(local.arcs, everyone[i].arcs)
        assert local.neighbours == everyone[i].neighbours


@pytest.mark.parametrize("case", CASES, ids=str)
def test_shared_edges_are_shared(case):
    """An edge of V_i labelled "shared with j" lies on ∂V_j: j lists i as a neighbour (eq. 11)."""
    env = case.env
    rng = np.random.default_rng(8)
    x, r = random_configuration(env, rng, n_max=8, infinite=False)
    cs = cells(env, x, r)
    for c in cs:
        for j in c.neighbours:
            assert c.index in cs[j].neighbours
            # and the shared pieces of both cells overlap along a positive length
            mine = [e for e in c.edges if e.kind == "shared" and e.neighbour == j]
            theirs = shapely.MultiLineString([[e.a, e.b] for e in cs[j].edges if e.neighbour == c.index])
            length = sum(
                shapely.LineString([e.a, e.b]).intersection(theirs.buffer(1e-9)).length for e in mine
            )
            assert length > 0


def test_edge_labels():
    """A cell's straight edges: walls on ∂A, frontiers carrying their reflex vertex, shared edges."""
    env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    (c,) = cells(env, [(1.5, 0.5)], [5.0])
    kinds = sorted(e.kind for e in c.edges)
    assert kinds == ["frontier", "wall", "wall", "wall", "wall"]
    (f,) = [e for e in c.edges if e.kind == "frontier"]
    assert f.reflex.tolist() == [1.0, 1.0]


def test_two_unlimited_robots_split_along_their_bisector():
    """Study 5: unlimited sensors share R_∞, so a region seen by both is split by the bisector."""
    env = Environment([(0, 0), (4, 0), (4, 2), (0, 2)])
    c = cells(env, [(1.0, 1.0), (3.0, 1.0)], [math.inf, math.inf])
    assert c[0].area == pytest.approx(4.0, rel=1e-14)
    assert c[1].area == pytest.approx(4.0, rel=1e-14)
    assert c[0].neighbours == (1,) and c[1].neighbours == (0,)


def test_lemma5_when_an_arc_runs_past_two_pi():
    """Regression: a disc arc [3.08, 7.91] (past 2π) lost the bisector crossing at 7.37 = 1.08 + 2π."""
    env = Environment(
        [
            (0, 0),
            (1.17242076, 0),
            (1.17242076, 0.58621038),
            (0.58621038, 0.58621038),
            (0.58621038, 1.17242076),
            (0, 1.17242076),
        ],
        holes=[
            [
                (0.23448415, 0.41034727),
                (0.41034727, 0.41034727),
                (0.41034727, 0.23448415),
                (0.23448415, 0.23448415),
            ]
        ],
    )
    x = np.array([[0.4172912906456786, 0.2274361434874267], [0.562126138292095, 0.33852356417335366]])
    r = np.array([0.1145, 0.0918])
    c = cells(env, x, r)
    assert abs(sum(ci.area for ci in c) / env.area - coverage(env, x, r)) <= LEMMA5_TOL
    assert abs(c[0].area - cell_by_overlay(env, 0, x, r).area) <= 1e-9 * env.area
    # and many small-radius robots in the same room, as in study 1
    rng = np.random.default_rng(12)
    for _ in range(40):
        x = uniform_points(env, 12, rng)
        r = rng.uniform(0.05, 0.15, 12)
        assert abs(sum(ci.area for ci in cells(env, x, r)) / env.area - coverage(env, x, r)) <= LEMMA5_TOL


@pytest.mark.parametrize("radii", [[math.inf] * 3, [3.0, 4.0, 5.0]], ids=["unlimited", "limited"])
def test_cells_of_crossing_pillar_shadows_match_the_overlay(radii):
    """Cells with more boundary pieces than candidate edges (crossing shadows of 49 pillars)."""
    env = next(c.env for c in CASES if c.name == "pillars")
    pos = [(0.5, 0.5), (4.5, 4.5), (7.5, 0.5)]
    fast = cells(env, pos, radii)
    for i in range(3):
        # GEOS rounds each overlay vertex once: 1e-9 relative to |A| is far above that
        assert abs(fast[i].area - cell_by_overlay(env, i, pos, radii).area) <= 1e-9 * env.area
    assert abs(sum(c.area for c in fast) / env.area - coverage(env, pos, radii)) <= LEMMA5_TOL
