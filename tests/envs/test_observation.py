"""Observations: the pad bound K, the encoding against brute-force oracles, containment in the spaces."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from controllers.base import local_views
from sim.envs import Layout, encode, map_scale, unstack, vertex_bound
from sim.experiments import bundled_environments
from sim.geometry import Environment, uniform_points
from sim.geometry.visibility import visibility
from tests.support.oracle import visibility_polygon

ENVS = [Environment.from_file(p) for p in bundled_environments()]
ELL = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], name="ell")


@pytest.mark.parametrize("env", [*ENVS, ELL], ids=lambda e: e.name)
def test_map_scale_is_the_power_of_two_at_or_above_the_diameter(env):
    L = map_scale(env)
    assert math.log2(L) == round(math.log2(L))
    assert L / 2 < env.diameter <= L


@pytest.mark.parametrize("env", [*ENVS, ELL], ids=lambda e: e.name)
def test_no_visibility_polygon_exceeds_the_vertex_bound(env):
    rng = np.random.default_rng(7)
    points = [*uniform_points(env, 150, rng), *env.vertices]
    edges = env.edges
    points += [a + t * (b - a) for (a, b), t in zip(edges, rng.uniform(0, 1, len(edges)), strict=True)]
    counts = [len(visibility(env, p).vertices) for p in points]
    assert max(counts) <= vertex_bound(env)


def _views(env, x, r):
    return local_views(env, x, r, visibilities=[visibility(env, p) for p in x])


def test_encoding_matches_brute_force_neighbours_and_the_oracle_visibility_polygon():
    env = next(e for e in ENVS if e.name == "study1")
    rng = np.random.default_rng(3)
    x = uniform_points(env, 12, rng, margin=0.01)
    r = rng.uniform(0.08, 0.3, 12)
    lay = Layout.of(env, r)
    L = lay.scale
    space = lay.space()
    for i, obs in enumerate(unstack(encode(_views(env, x, r), lay))):
        assert obs in space
        # own state: float32 of (x - c) / L and r / L (rounding of float32: 6e-8 relative)
        np.testing.assert_allclose(obs["position"] * L + lay.centre, x[i], atol=1e-7 * L)
        assert math.isclose(obs["radius"][0] * L, r[i], rel_tol=1e-7)
        # neighbours: every j with |x_j - x_i| <= r_i + R_max, nearest first
        d = np.hypot(*(x - x[i]).T)
        want = [j for j in np.argsort(d, kind="stable") if j != i and d[j] <= r[i] + r.max()]
        m = int(obs["neighbour_mask"].sum())
        assert m == len(want) and obs["neighbour_mask"][:m].all() and not obs["neighbour_mask"][m:].any()
        np.testing.assert_allclose(obs["neighbours"][:m] * L + x[i], x[want], atol=1e-7 * L)
        np.testing.assert_allclose(obs["neighbour_radii"][:m] * L, r[want], rtol=1e-7)
        # the VP decoded from the padded vertices is the oracle's VP (float32 vertices: 1e-6 of |A|)
        k = int(obs["vp_mask"].sum())
        ring = obs["vp"][:k].astype(float) * L + x[i]
        oracle, _ = visibility_polygon(env, tuple(x[i]))
        assert shapely.Polygon(ring).symmetric_difference(oracle).area < 1e-6 * env.area


def test_a_neighbour_cap_keeps_the_nearest():
    x = np.array([(0.3, 0.3), (0.6, 0.3), (0.3, 0.45), (0.5, 0.5)])
    r = [0.5, 0.5, 0.5, 0.5]
    lay = Layout.of(ELL, r, max_neighbours=1)
    obs = unstack(encode(_views(ELL, x, r), lay))[0]
    assert obs["neighbours"].shape == (1, 2)
    np.testing.assert_allclose(obs["neighbours"][0] * lay.scale, x[2] - x[0], atol=1e-7)


def test_frontier_flags_mark_the_frontier_edge():
    # from (1.5, 0.5) the L's reflex corner (1, 1) casts one frontier, out to the vertex (0, 2)
    x = np.array([(1.5, 0.5)])
    lay = Layout.of(ELL, [3.0])
    obs = unstack(encode(_views(ELL, x, [3.0]), lay))[0]
    k = int(obs["vp_mask"].sum())
    v = obs["vp"][:k].astype(float) * lay.scale + x[0]
    (s,) = np.flatnonzero(obs["vp_frontier"])
    ends = {tuple(np.round(v[s], 6)), tuple(np.round(v[(s + 1) % k], 6))}
    assert ends == {(1.0, 1.0), (0.0, 2.0)}
