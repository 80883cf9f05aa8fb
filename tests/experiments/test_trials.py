"""The re-drawn reconstructions: seeded, valid, the same area, and drawn by the rule the report states."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from sim.experiments.scenario import ASSETS
from sim.experiments.studies import CORRIDORS
from sim.experiments.trials import FAMILIES, STUDY3_RADII, draw_points, perturbed, region
from sim.geometry import Environment
from sim.world.mjcf import check_robots


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_trials_are_seeded_valid_and_keep_the_area(name):
    family = FAMILIES[name]
    base = Environment.from_file(ASSETS / "environments" / f"{family.environment}.json")
    a, b = family.draw(0), family.draw(0)
    assert np.array_equal(a.env.outer, b.env.outer) and np.array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, family.draw(1).positions)
    for t in range(10):
        d = family.draw(t)
        # The rescale restores the area up to the round-off of two shoelace sums of size |A|.
        assert d.env.area == pytest.approx(base.area, rel=1e-12)
        moved = np.concatenate([p - q for p, q in zip(d.env.rings, base.rings, strict=True)])
        # Each vertex moves by at most sqrt(2)·δ (jitter) plus the rescale about the centroid,
        # |s - 1|·diam with |s - 1| ≤ ~2δ·perimeter/|A|: a few δ in all for these domains.
        assert np.abs(moved).max() <= 4 * family.delta
        assert np.abs(moved).max() > 0
        finite = np.where(np.isinf(d.radii), 1.0, d.radii)
        check_robots(d.env, d.positions, finite)  # every start is one the world accepts


def test_hall_trials_start_outside_the_corridors_in_two_clusters_with_the_papers_disc_sum():
    for t in range(10):
        d = FAMILIES["hall"].draw(t)
        assert len(d.positions) == 30
        right = region(d.env, CORRIDORS)
        assert not any(right.covers(shapely.Point(p)) for p in d.positions)
        assert np.sum(d.positions[:, 0] < 0.5) == 15 and np.sum(d.positions[:, 0] > 0.9) == 15
        assert math.pi * np.sum(d.radii**2) == pytest.approx(1.199, rel=1e-12)


def test_study3_trials_keep_the_papers_radii_and_put_the_idle_node_by_a_drawn_host():
    hosts = set()
    for t in range(10):
        d = FAMILIES["study3"].draw(t)
        assert tuple(d.radii) == STUDY3_RADII
        host = d.extra["host"]
        hosts.add(host)
        assert np.hypot(*(d.positions[9] - d.positions[host])) == pytest.approx(0.03, abs=1e-12)
        assert len(d.extra["table1_added"]) == 8
    assert len(hosts) > 2  # the host is drawn, not chosen


def test_draw_points_respects_margin_and_spacing():
    env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    rng = np.random.default_rng(5)
    p = draw_points(env, rng, 20, margin=0.1, spacing=0.15)
    assert all(env.contains(q) and env.boundary_distance(q) >= 0.1 for q in p)
    d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
    assert d[np.triu_indices(20, 1)].min() >= 0.15


def test_perturbed_rejects_nothing_valid_and_keeps_holes_inside():
    env = Environment.from_file(ASSETS / "environments" / "study3.json")
    p = perturbed(env, np.random.default_rng(0), 0.05, "x")
    assert len(p.holes) == 1 and p.area == pytest.approx(8.0, rel=1e-12)
