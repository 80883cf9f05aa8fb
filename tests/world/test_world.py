"""The MuJoCo world (sim/world/loop.py): physics, control loop, recording, and bad input."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

import controllers
from controllers.base import communication_neighbours, effective_radii
from sim.geometry.union import coverage
from sim.world.loop import Recording, World, WorldConfig, WorldError
from sim.world.mjcf import MJCFOptions, resolved
from sim.world.walls import HOLD_SLACK
from tests.support.catalogue import CASES, environment


@dataclass(frozen=True)
class Constant:
    """u_i = a fixed velocity for every robot."""

    u: tuple = (0.0, 0.0)

    def __call__(self, view):
        return np.array(self.u, dtype=float)


@dataclass(frozen=True)
class RandomHeading:
    """A random but fixed heading and speed per robot (seeded): it drives robots into walls and keeps
    pushing while they slide along them."""

    speed: float
    seed: int = 0

    def __call__(self, view):
        rng = np.random.default_rng([self.seed, view.index])
        a = rng.uniform(0, 2 * math.pi)
        return self.speed * rng.uniform(0.5, 1.0) * np.array([math.cos(a), math.sin(a)])


@dataclass
class Spy:
    """Records every view it is given (a test double; the world only calls it)."""

    calls: list = dataclasses.field(default_factory=list)

    def __call__(self, view):
        self.calls.append(view)
        return np.zeros(2)


def _near_walls(env, n, rng, lo, hi):
    """n random points of A whose distance to ∂A lies in [lo, hi]."""
    xmin, ymin, xmax, ymax = env.bounds
    out = []
    while len(out) < n:
        p = rng.uniform((xmin, ymin), (xmax, ymax))
        if env.contains(p) and lo <= env.boundary_distance(p) <= hi:
            out.append(p)
    return np.array(out)


@pytest.mark.parametrize("contact", ["point", "body"])
@pytest.mark.parametrize("case", CASES, ids=str)
def test_one_second_of_random_commands_keeps_robots_in_A_without_warnings(case, contact):
    env = case.env
    rho = resolved(env).robot_radius
    x = _near_walls(env, 6, np.random.default_rng(11), 2 * rho, 0.05 * env.diameter)
    # 0.2 diam(A)/s is faster than any bundled law runs (max_speed ≤ 0.2 length units per second)
    law = RandomHeading(speed=0.2 * env.diameter, seed=12)
    cfg = WorldConfig(sim_dt=0.005, ctrl_dt=0.05, mjcf=MJCFOptions(contact=contact))
    world = World(env, x, np.full(6, 0.3 * env.diameter), law, config=cfg)
    touched = on_boundary = False
    # held on ∂A: at the foot of the perpendicular, nudged inward by at most ten HOLD_SLACK steps
    held = 10 * HOLD_SLACK * (float(np.abs(env.vertices).max()) + env.diameter)
    for _ in range(20):  # 20 control steps of 0.05 s: one simulated second
        p = world.step()
        touched |= world.data.ncon > 0
        for i, q in enumerate(p):
            assert env.contains(q), f"robot {i} at {q} is outside A"
            d = env.boundary_distance(q)
            on_boundary |= d <= held
            if contact == "body":
                # contacts are soft: a robot hitting a wall at speed v sinks in by about v · timeconst
                # (0.2 diam/s · 0.01 s = 0.002 diam, a third of its body radius 0.006 diam); half the
                # body radius bounds it with room to spare, and the body never reaches the far side
                assert d >= 0.5 * rho, (i, q)
    assert world.warnings == ()
    # a point robot pushed into a wall is held on ∂A (after every physics step, so its probe's contact
    # is undone before a control step ends), where its own sensing sees it
    assert on_boundary == (contact == "point")
    touched |= on_boundary
    assert touched, "no robot reached a wall: the test did not exercise the walls"
    assert world.time == pytest.approx(1.0, abs=1e-12)


def test_velocity_tracking_after_a_command_change():
    env = environment("square")
    opt = MJCFOptions(kv=200.0, robot_mass=1.0)
    cfg = WorldConfig(sim_dt=0.005, ctrl_dt=0.05, mjcf=opt)
    world = World(env, [(1.0, 1.0)], [0.5], Constant((0.3, -0.2)), config=cfg)
    m, d = world.model, world.data
    # implicitfast integrates the actuator damping implicitly: each substep shrinks the velocity error
    # by q = m / (m + kv dt) = 1/2, so v_k − u = (v_0 − u) q^k exactly (up to rounding)
    q = opt.robot_mass / (opt.robot_mass + opt.kv * cfg.sim_dt)
    for u_old, u_new in (((0.0, 0.0), (0.3, -0.2)), ((0.3, -0.2), (-0.1, 0.25))):
        v0 = world.velocities[0]
        np.testing.assert_allclose(v0, u_old, atol=1e-12 + 1e-3 * np.abs(u_old).max())
        d.ctrl[:] = u_new
        for k in range(1, 11):
            mujoco.mj_step(m, d)
            expect = np.array(u_new) + (v0 - np.array(u_new)) * q**k
            np.testing.assert_allclose(world.velocities[0], expect, rtol=0, atol=1e-12)
            if k >= 7:
                # stated tolerance: within 1% of the step in command after 7 substeps (35 ms < ctrl_dt)
                assert (
                    np.abs(world.velocities[0] - u_new).max() <= 0.01 * np.abs(np.subtract(u_new, v0)).max()
                )
    # and through World.step: after one control period the error is q^10 < 1e-3 of the command
    world = World(env, [(1.0, 1.0)], [0.5], Constant((0.3, -0.2)), config=cfg)
    world.step()
    np.testing.assert_allclose(world.velocities[0], (0.3, -0.2), rtol=0, atol=0.3 * q**10 * 1.0001)


def _paper_swarm():
    env = environment("L")
    x = np.array([(0.2, 0.2), (0.3, 0.25), (0.25, 0.35), (0.8, 0.3), (0.3, 1.2), (0.4, 0.9)])
    r = np.array([0.25, 0.3, 0.2, 0.35, 0.3, 0.25])
    return env, x, r, controllers.make("visibility-power", {"gain": 1.0, "max_speed": 0.2})


@pytest.mark.parametrize("sensing", ["analytic", "rays"])
def test_same_scenario_and_seed_give_identical_trajectories(sensing):
    env, x, r, law = _paper_swarm()
    cfg = WorldConfig(sensing=sensing, rays=128, seed=5, record_every=5)
    a = World(env, x, r, law, config=cfg).run(1.0)
    b = World(env, x, r, law, config=cfg).run(1.0)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.coverage, b.coverage)
    assert a.neighbours == b.neighbours
    assert np.abs(a.positions[-1] - a.positions[0]).max() > 0.01  # the law did move the robots


def test_recording_is_consistent_and_round_trips(tmp_path):
    env, x, r, law = _paper_swarm()
    calls = []
    world = World(env, x, r, law, config=WorldConfig(record_every=2))
    rec = world.run(0.5, progress=lambda s, total: calls.append((s, total)))
    assert calls == [(s, 10) for s in range(1, 11)]
    assert rec.positions.shape == (6, 6, 2) and rec.times.shape == (6,)
    np.testing.assert_allclose(rec.times, np.arange(6) * 0.1, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(rec.positions[-1], world.positions)
    for k in range(len(rec.times)):
        assert rec.coverage[k] == coverage(env, rec.positions[k], r)
        # Lemma 5: for uniform φ, H is the total area of the cells (the diagram partitions the covered
        # set); both sides are exact areas, so only rounding separates them
        assert rec.cell_areas[k].sum() == pytest.approx(rec.coverage[k] * env.area, rel=1e-9)
        assert len(rec.neighbours[k]) == 6
        for i, nb in enumerate(rec.neighbours[k]):
            assert i not in nb and all(i in rec.neighbours[k][j] for j in nb)  # D_i^r is symmetric
    assert rec.max_coverage == pytest.approx(min(math.pi * np.sum(r * r) / env.area, 1.0))
    assert rec.coverage[-1] > rec.coverage[0]  # the law increases H
    assert rec.warnings == () and "VisibilityPowerController" in rec.controller
    path = rec.save(tmp_path / "run.npz")
    back = Recording.load(path, env)
    for f in ("radii", "times", "positions", "coverage", "cell_areas"):
        np.testing.assert_array_equal(getattr(back, f), getattr(rec, f))
    assert back.neighbours == rec.neighbours and back.max_coverage == rec.max_coverage
    assert (back.sensing, back.sim_dt, back.ctrl_dt, back.seed) == ("analytic", 0.005, 0.05, 0)
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]  # no temporary file left behind
    xml = world.write_mjcf(tmp_path / "world.xml")
    assert mujoco.MjModel.from_xml_path(str(xml)).nu == 12
    (tmp_path / "world.xml").unlink()
    with pytest.raises(ValueError, match="recorded in environment 'L', which differs from 'square'"):
        Recording.load(path, environment("square"))
    with pytest.raises(FileNotFoundError):
        rec.save(tmp_path / "missing" / "run.npz")
    assert not (tmp_path / "missing").exists()


def test_controller_sees_only_its_communication_disc():
    env = environment("rooms")
    x = np.array([(0.5, 0.5), (1.0, 0.5), (3.0, 1.0), (5.0, 1.0), (2.5, 3.0)])
    r = np.array([0.4, 0.3, 0.6, 0.5, 0.7])
    spy = Spy()
    World(env, x, r, spy).step()
    assert [v.index for v in spy.calls] == list(range(5))
    re = effective_radii(env, r)
    for v in spy.calls:
        expect = communication_neighbours(x, re, v.index, float(re.max()))
        assert v.neighbour_ids == tuple(int(j) for j in expect)
        np.testing.assert_array_equal(v.neighbour_positions, x[list(expect)])
        np.testing.assert_array_equal(v.position, x[v.index])


def test_rays_mode_with_large_K_approaches_analytic_coverage():
    env, x, r, law = _paper_swarm()
    ref = World(env, x, r, law, config=WorldConfig(record_every=4)).run(1.0)
    gaps = {}
    for k in (32, 1024):
        rec = World(env, x, r, law, config=WorldConfig(sensing="rays", rays=k, record_every=4)).run(1.0)
        gaps[k] = np.abs(rec.coverage - ref.coverage).max()
    # with K = 1024 each VP is rebuilt with walls and corners exact and frontiers within one ray
    # spacing (Δθ = 6e-3 rad): the law's input, and so H after 1 s at 0.2 units/s, moves by O(Δθ)
    # of A (measured 3e-4 here; 4e-4 at K = 2048 over a 20 s, 30-robot study-1-like run)
    assert gaps[1024] < 1e-3, gaps
    assert gaps[1024] <= gaps[32] + 1e-12, gaps


def test_controller_returning_garbage_is_reported():
    env = environment("square")
    world = World(env, [(1.0, 1.0)], [0.5], lambda view: np.array([math.nan, 0.0]))
    with pytest.raises(WorldError, match=r"robot 0: controller .* returned \[nan, 0.0\]"):
        world.step()


@pytest.mark.parametrize(
    ("positions", "config", "fragment"),
    [
        ([(1.0, 1.0), (2.5, 1.0)], {}, r"robot 1: position \[2.5, 1.0\] is outside the environment"),
        ([(1.0, 1.0), (1.0, -0.01)], {}, r"robot 1: position \[1.0, -0.01\] is inside a wall"),
        (
            [(0.005, 1.0)],
            {"mjcf": MJCFOptions(contact="body", robot_radius=0.01)},
            r"robot 0: .* closer than its body radius",
        ),
        ([(1.0, 1.0)], {"sim_dt": 0.0}, "sim_dt must be a positive number of seconds, got 0.0"),
        ([(1.0, 1.0)], {"sim_dt": -0.005}, "sim_dt must be a positive number"),
        ([(1.0, 1.0)], {"ctrl_dt": 0.0}, "ctrl_dt must be a positive number"),
        (
            [(1.0, 1.0)],
            {"sim_dt": 0.004, "ctrl_dt": 0.05},
            "ctrl_dt must be an integer multiple of sim_dt = 0.004, got 0.05",
        ),
        ([(1.0, 1.0)], {"sim_dt": 0.01, "ctrl_dt": 0.005}, "must be an integer multiple"),
        ([(1.0, 1.0)], {"sensing": "lidar"}, "sensing must be one of"),
        ([(1.0, 1.0)], {"rays": 4}, "rays must be an integer >= 8"),
    ],
)
def test_bad_input_is_rejected_before_anything_runs(positions, config, fragment):
    env = environment("square")
    spy = Spy()
    with pytest.raises(ValueError, match=fragment):
        World(env, positions, [0.5] * len(positions), spy, config=WorldConfig(**config))
    assert spy.calls == []
