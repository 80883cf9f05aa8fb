"""The world in a building of many rooms: range-limited sensing, one neighbour search a step, the recording."""

from __future__ import annotations

import math

import numpy as np

import controllers
from controllers.base import communication_neighbours, effective_radii
from sim.geometry import coverage, office_grid, room_points
from sim.geometry.visibility import visibility
from sim.world.loop import World, WorldConfig
from sim.world.mjcf import MJCFOptions

# room-sized bodies and walls: the diam(A)-relative defaults are too big for a building of 36 rooms
OPTIONS = MJCFOptions(robot_radius=0.02, wall_height=0.3, wall_thickness=0.05)


class Spy:
    """The paper's law, keeping every view it is called on."""

    def __init__(self, env):
        self.law = controllers.make("visibility-power", {})
        self.calls = []

    def __call__(self, view):
        self.calls.append(view)
        return self.law(view)


def test_office_world_views_and_recording():
    env = office_grid(6)
    rng = np.random.default_rng(5)
    x = room_points(6, 6, 4, rng, margin=0.08)
    r = rng.uniform(0.2, 0.35, len(x))
    spy = Spy(env)
    world = World(env, x, r, spy, config=WorldConfig(mjcf=OPTIONS))
    rec = world.run(0.1)
    assert rec.positions.shape == (3, len(x), 2) and not rec.warnings
    views = spy.calls[-len(x) :]
    xs = rec.positions[1]
    re = effective_radii(env, r)
    for v in views:
        expect = communication_neighbours(xs, re, v.index, float(re.max()))
        assert v.neighbour_ids == tuple(int(j) for j in expect)
        # each robot's polygon is exact in its own sensing disc (range-limited in this building)
        assert v.visibility.exact_within >= v.radius
        assert math.isfinite(v.visibility.exact_within)
    # the recorded H is that of the full visibility polygons, to round-off
    full = [visibility(env, p) for p in rec.positions[-1]]
    h_full = coverage(env, rec.positions[-1], r, visibilities=full)
    assert abs(rec.coverage[-1] - h_full) <= 1e-12 * h_full
