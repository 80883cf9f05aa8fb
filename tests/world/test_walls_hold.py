"""Walls that hold at any speed (sim/world/walls.py): up to 100 · diam(A) per second, on thin obstacles,
pinches, holes and at tiny and huge scales, every position stays in A and a robot driven into a wall
slides along it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from sim.errors import WorldError
from sim.geometry import Environment
from sim.world import MJCFOptions, World, WorldConfig
from sim.world.mjcf import BODY_FRACTION
from sim.world.walls import BODY_HOLD, near_walls
from tests.support.catalogue import environment
from tests.support.pinches import pinch_domain

QUAD_SEGS = 4
"""The erosion that guards body robots rounds reflex corners with 4 chords per quarter circle; a chord
lies inside the arc by at most 1 − cos(π/16) of its radius (2 %)."""


@dataclass(frozen=True)
class Push:
    """u_i = a fixed velocity for every robot."""

    u: tuple

    def __call__(self, view):
        return np.array(self.u, dtype=float)


@dataclass(frozen=True)
class RandomHeading:
    """A random heading per robot and control step (seeded): at speed, robots hit walls from every side."""

    speed: float
    seed: int = 0

    def __call__(self, view):
        bits = np.frombuffer(np.asarray(view.position, dtype=float).tobytes(), dtype=np.uint32)
        rng = np.random.default_rng([self.seed, view.index, *bits.tolist()])
        a = rng.uniform(0, 2 * math.pi)
        return self.speed * np.array([math.cos(a), math.sin(a)])


def thin_obstacle(scale: float = 1.0) -> Environment:
    """A 2 × 2 room with a 0.04-thick bar across most of it (the issue's wall that a fast robot crossed)."""
    bar = [(0.3, 0.98), (1.7, 0.98), (1.7, 1.02), (0.3, 1.02)]
    return Environment(
        np.array([(0, 0), (2, 0), (2, 2), (0, 2)]) * scale, [np.array(bar) * scale], name=f"bar x{scale:g}"
    )


def _domain(name: str) -> Environment:
    if name.startswith("bar"):
        return thin_obstacle(float(name[3:]))
    if name in ("one_hole", "holes", "comb", "zigzag", "star"):
        return environment(name)
    if name.endswith("@1e6"):  # the map far from the origin
        base = environment(name[:-4])
        return Environment(base.outer + 1e6, [h + 1e6 for h in base.holes], name=name)
    return pinch_domain(name)


def _starts(env: Environment, n: int, rng, clearance: float) -> np.ndarray:
    xmin, ymin, xmax, ymax = env.bounds
    out = []
    while len(out) < n:
        p = rng.uniform((xmin, ymin), (xmax, ymax))
        if env.contains(p) and env.boundary_distance(p) >= clearance:
            out.append(p)
    return np.array(out)


DOMAINS = [
    "bar1",
    "bar1e-6",
    "bar1e3",
    "one_hole",
    "holes",
    "comb",
    "zigzag@1e6",
    "star",
    "hole_at_outer_edge",
    "two_holes_at_a_point",
    "chain_of_holes",
    "two_rooms",
    "spikes_tip_to_tip",
    "l_office_pillar",
]


@pytest.mark.parametrize("contact", ["point", "body"])
@pytest.mark.parametrize("name", DOMAINS)
def test_robots_at_100_diameters_per_second_stay_in_A(name, contact):
    """Random headings at 100 · diam(A)/s, 20 control steps: a robot crosses A in a fraction of one
    physics step.  After every control step each robot is in A (shapely's closed polygon: no tolerance,
    the clip ends on ∂A or inside), and a body's centre keeps BODY_HOLD · ρ from ∂A, less the chords of
    the erosion's rounded corners (QUAD_SEGS)."""
    env = _domain(name)
    opts = MJCFOptions(contact=contact)
    x = _starts(env, 5, np.random.default_rng(5), 2.5 * BODY_FRACTION * env.diameter)
    law = RandomHeading(speed=100.0 * env.diameter, seed=7)
    world = World(env, x, np.full(5, 0.3 * env.diameter), law, config=WorldConfig(mjcf=opts))
    rho = world.body_radius
    keep = BODY_HOLD * rho * math.cos(math.pi / (4 * QUAD_SEGS)) * (1 - 1e-9)
    for _ in range(20):
        p = world.step()
        for i, q in enumerate(p):
            assert env.contains(q), (i, q.tolist(), world.time)
            if contact == "body":
                assert env.boundary_distance(q) >= keep, (i, q.tolist(), env.boundary_distance(q) / rho)


@pytest.mark.parametrize("deg", [20, 45, 70])
def test_a_fast_robot_slides_along_a_thin_bar_instead_of_crossing_it(deg):
    """14 units/s at ``deg`` from the bar's normal (the issue's speed: 0.07 per 5 ms physics step, more than
    the 0.04 bar is thick): the robot stays below the bar and slides along it at the projected speed
    |u| sin(deg) of eq. (31), to 1 % (the velocity actuator settles within 0.1 s; measured from 0.3 s)."""
    env = Environment([(0, 0), (20, 0), (20, 2), (0, 2)], [[(1, 0.98), (19, 0.98), (19, 1.02), (1, 1.02)]])
    th = math.radians(deg)
    u = 14.0 * np.array([math.sin(th), math.cos(th)])
    world = World(env, [(2.0, 0.9)], [1.0], Push(tuple(u)))
    rec = world.run(1.0)
    y = rec.positions[:, 0, 1]
    assert np.all(y <= 0.98)
    k = int(np.searchsorted(rec.times, 0.3))
    assert np.all(y[k:] == 0.98)  # held on the bar's face, where its own sensing sees it on ∂A
    speed = (rec.positions[-1, 0, 0] - rec.positions[k, 0, 0]) / (rec.times[-1] - rec.times[k])
    assert speed == pytest.approx(14.0 * math.sin(th), rel=0.01)


@pytest.mark.parametrize("contact", ["point", "body"])
@pytest.mark.parametrize("speed", [10.0, 1000.0])
def test_a_robot_driven_at_a_pinch_stays_in_its_wedge(speed, contact):
    """Along the floor into the pinch where a triangle stands on it at (4, 0): at any speed the robot
    stops short of the pinch, in the left wedge (x < 4), never passing into the right one; a body keeps
    half its radius from ∂A, so it never reaches the pinch at all."""
    env = pinch_domain("hole_at_outer_edge")
    cfg = WorldConfig(mjcf=MJCFOptions(contact=contact))
    world = World(env, [(1.0, 0.5)], [1.0], Push((speed, -0.2 * speed)), config=cfg)
    for _ in range(10):
        p = world.step()[0]
        assert env.contains(p) and p[0] < 4.0, p.tolist()
        if contact == "body":
            assert math.dist(p, (4.0, 0.0)) >= BODY_HOLD * world.body_radius * (1 - 1e-9)


def test_a_robot_driven_out_of_A_stays_in_A():
    """150 units/s straight at a wall 0.06 thick (1.5 diam(A) per 5 ms step): held on ∂A, not lost."""
    env = environment("square")
    world = World(env, [(1.0, 1.0), (1.5, 1.0)], [0.5, 0.5], Push((150.0, 0.0)))
    rec = world.run(0.25)
    assert all(env.contains(p) for p in rec.positions.reshape(-1, 2))
    np.testing.assert_array_equal(rec.positions[-1, :, 0], [2.0, 2.0])


def test_near_walls_finds_crossings_and_close_passes():
    """The pre-filter, against hand-made moves by an edge from (0, 0) to (1, 0)."""
    E = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    starts = np.array([[0.5, 1.0], [0.5, 1.0], [2.0, 1.0], [0.5, 1e-13], [0.5, 0.5]])
    ends = np.array([[0.5, -1.0], [0.5, 0.1], [2.0, -1.0], [0.6, 1e-13], [0.5, 0.5]])
    assert near_walls(starts, ends, E, 1e-12).tolist() == [True, False, False, True, False]


def test_a_model_mujoco_refuses_is_one_line_naming_the_element():
    """A robot too light for MuJoCo's floor on masses (1e-15): one line, MuJoCo's reason and its element."""
    env = environment("square")
    cfg = WorldConfig(mjcf=MJCFOptions(robot_mass=1e-300))
    with pytest.raises(
        WorldError, match=r"^MuJoCo cannot compile the world of 'square': Error: .*robot0"
    ) as e:
        World(env, [(1.0, 1.0)], [0.5], Push((0.0, 0.0)), config=cfg)
    assert "\n" not in str(e.value)


def test_a_speed_beyond_mujocos_accelerations_is_an_error_not_a_restart(tmp_path, monkeypatch):
    """100 · diam(A)/s on a map 2.8e6 across asks kv · u / m = 5.6e10 of MuJoCo, past its limit on
    accelerations (1e10), where MuJoCo silently resets the state to t = 0: the world stops instead."""
    monkeypatch.chdir(tmp_path)  # MuJoCo would log to MUJOCO_LOG.TXT in the working directory
    env = thin_obstacle(1e6)
    world = World(env, [(0.5e6, 0.5e6)], [1e6], Push((100.0 * env.diameter, 0.0)))
    with pytest.raises(WorldError, match=r"MuJoCo reset the simulation of .* lower the speed or kv"):
        world.step()


def test_a_velocity_beyond_mujocos_limit_is_an_error_not_a_restart_and_leaves_no_log(tmp_path, monkeypatch):
    """A speed of 1e11 (a gain of 1e308 asks for more): MuJoCo resets the state to t = 0 when a velocity
    passes 1e10, and the run went on from the start as if nothing happened, writing MUJOCO_LOG.TXT
    into the user's working directory.  The world stops instead, and MuJoCo's log stays quiet."""
    monkeypatch.chdir(tmp_path)
    env = environment("square")
    world = World(env, [(1.0, 1.0)], [0.5], Push((1e11, 0.0)))
    with pytest.raises(WorldError, match=r"MuJoCo reset the simulation of 'square' .* a velocity passed"):
        world.step()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
