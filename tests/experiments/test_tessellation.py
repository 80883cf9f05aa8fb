"""The rasterised diagrams of the tessellation-cost comparison, against brute-force labels from the definitions."""

from __future__ import annotations

import numpy as np
import shapely

from sim.experiments.tessellation import Grid, geodesic_raster, tessellation_costs, visibility_raster
from sim.geometry import Environment

L_ROOM = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], name="L")
CORNER = np.array([1.0, 1.0])  # the one reflex vertex of the L


def sees(env, a, pts):
    lines = shapely.linestrings(np.stack([np.broadcast_to(a, pts.shape), pts], axis=1))
    return shapely.covered_by(lines, env.polygon)


def brute(env, x, r, grid, geodesic: bool):
    """Labels from the definitions: a power distance per robot, the least one wins; −1 if no robot reaches q."""
    pts = np.column_stack([grid.x, grid.y])
    power = []
    for p, ri in zip(np.asarray(x, float), r, strict=True):
        direct = np.hypot(*(pts - p).T)
        seen = sees(env, p, pts)
        if geodesic:  # in the L every shortest path bends at most once, at the corner
            via = np.hypot(*(CORNER - p)) + np.hypot(*(pts - CORNER).T)
            g = np.where(seen, direct, via)
        else:
            g = np.where(seen, direct, np.inf)
        power.append(np.where(g <= ri, g * g - ri * ri, np.inf))
    power = np.array(power)
    label = np.argmin(power, axis=0)
    return np.where(np.isfinite(power.min(axis=0)), label, -1)


def test_visibility_raster_matches_the_definition():
    x, r = [(1.5, 0.5), (0.5, 1.5), (0.3, 0.3)], [0.9, 0.8, 0.5]
    grid = Grid(L_ROOM, 0.02)
    labels = visibility_raster(L_ROOM, x, r, grid)
    # Exact predicates on both sides; ties of the power distance have measure zero on this grid.
    assert np.array_equal(labels, brute(L_ROOM, x, r, grid, geodesic=False))


def test_geodesic_raster_matches_the_definition_and_wraps_the_corner():
    x, r = [(1.5, 0.5), (0.5, 1.5), (0.3, 0.3)], [0.9, 0.8, 0.5]
    grid = Grid(L_ROOM, 0.02)
    labels = geodesic_raster(L_ROOM, x, r, grid)
    oracle = brute(L_ROOM, x, r, grid, geodesic=True)
    # Same distances by two routes (sources and reflex graph vs the one-corner formula): round-off only,
    # so at most a few grid points where two robots' power distances tie to ~1e-15 may differ.
    assert np.mean(labels != oracle) <= 1e-3
    # One robot in the lower arm with a long range: its geodesic disc reaches round the corner into
    # the part of the upper arm it cannot see, which its visibility disc leaves uncovered.
    x, r = [(1.6, 0.3)], [1.5]
    wrapped = (geodesic_raster(L_ROOM, x, r, grid) == 0) & (visibility_raster(L_ROOM, x, r, grid) < 0)
    assert wrapped.sum() > 100
    assert np.array_equal(geodesic_raster(L_ROOM, x, r, grid), brute(L_ROOM, x, r, grid, geodesic=True))


def test_costs_are_measured_for_all_four_diagrams():
    c = tessellation_costs(L_ROOM, [(1.5, 0.5), (0.5, 1.5)], [0.9, 0.8], repeats=1)
    for key in ("raster_visibility", "raster_geodesic", "exact_visibility", "traced_geodesic"):
        assert c[key] > 0
    assert c["grid_spacing"] == L_ROOM.diameter / 200 and c["grid_points"] > 1000
