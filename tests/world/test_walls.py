"""The world keeps eqs. (30)-(31), opens at the start state, fits its bodies to the starts, and
carries no length: robots on walls, model.xml, the default body radius, scaling the map."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

import controllers
from controllers.base import covered_area_gradient, local_views
from controllers.visibility_power import local_gradient
from sim.experiments.run import run_scenario
from sim.experiments.scenario import ASSETS, load_scenario, with_overrides
from sim.geometry import Environment
from sim.geometry.visibility import visibility
from sim.world import MJCFOptions, World, WorldConfig, default_body_radius, hold_on_boundary
from tests.support.catalogue import environment

STUDY5 = json.loads((ASSETS / "environments" / "study5.json").read_text())["outer"]


@dataclass(frozen=True)
class Push:
    """u_i = a fixed velocity (a test double that pushes a robot into a wall)."""

    u: tuple

    def __call__(self, view):
        return np.array(self.u, dtype=float)


def _slide(deg: float, options: MJCFOptions, speed: float = 0.2, scale: float = 1.0):
    """A robot pushed into the wall y = 0 at ``deg`` from its normal for 3 s: (tangential speed, record)."""
    env = Environment(np.array([(0, 0), (4, 0), (4, 2), (0, 2)]) * scale)
    th = math.radians(deg)
    u = speed * scale * np.array([math.sin(th), -math.cos(th)])
    world = World(
        env, [(1.0 * scale, 0.05 * scale)], [0.5 * scale], Push(tuple(u)), config=WorldConfig(mjcf=options)
    )
    rec = world.run(3.0)
    x = rec.positions[:, 0]
    # the robot meets the wall before 0.3 s (0.05 away at ≥ 0.19 · 0.2 units/s toward it); from 1 s
    # on it slides at a steady speed, the velocity actuator's lag (5 ms) long gone
    k = int(np.searchsorted(rec.times, 1.0))
    return (x[-1, 0] - x[k, 0]) / (rec.times[-1] - rec.times[k]), rec, env, world


@pytest.mark.parametrize("deg", [20, 45, 70])
@pytest.mark.parametrize("contact", ["point", "body"])
def test_a_robot_pushed_into_a_wall_slides_at_the_projected_speed(deg, contact):
    """Eq. (31): the tangential speed is |u| cos θ_i, θ_i the angle to the wall (here |u| sin of the
    angle to the normal), to within 1 %; a frictionless wall keeps exactly the tangential part."""
    speed, rec, env, world = _slide(deg, MJCFOptions(contact=contact))
    projected = 0.2 * math.sin(math.radians(deg))
    assert speed == pytest.approx(projected, rel=0.01)
    y = rec.positions[rec.times >= 1.0, 0, 1]
    if contact == "point":
        # x_i itself is on ∂A, so its own sensing puts it there and the law's eq.-(30) branch runs
        assert np.all(y == 0.0)
        assert all(visibility(env, p).boundary is not None for p in rec.positions[rec.times >= 1.0, 0])
    else:
        rho = world.body_radius
        assert np.all(np.abs(y - rho) < 0.05 * rho)  # the body rests on the wall (soft contact)
    assert rec.warnings == ()


def test_friction_is_what_broke_the_projection():
    """The same push with friction 1 (MuJoCo's default, the old model) slides at a fraction of it."""
    speed, *_ = _slide(20, MJCFOptions(contact="body", friction=1.0))
    assert speed < 0.5 * 0.2 * math.sin(math.radians(20))  # measured 17 %


def test_the_papers_law_projects_on_the_wall_in_the_world():
    """Study 5's robot 1 meets a wall at 2 s: there its gradient points out of A, and the law's own
    eq.-(30) branch turns it along the wall, so it slides on ∂A instead of pushing into it."""
    env = Environment(STUDY5)
    law = controllers.make("visibility-power", {"escape": False})  # the paper's law
    r = [math.inf, math.inf]
    world = World(env, [(0.3, 0.3), (1.2, 0.5)], r, law)
    eps = 1e-6 * env.diameter
    projected = 0
    for _ in range(60):
        world.step()
        x = world.positions
        view = local_views(env, x, r, period=world.config.ctrl_dt)[1]
        if view.visibility.boundary is None:
            continue
        g = covered_area_gradient(view, local_gradient(view, unlimited=False))
        u = law(view)
        step = u / max(np.hypot(*u), 1e-300)
        assert env.contains(x[1] + eps * step)  # the command never points out of A
        if not env.contains(x[1] + eps * g / np.hypot(*g)) and np.hypot(*u) > 0:
            projected += 1  # the gradient did point out: the projection ran and kept a slide
    assert projected >= 5, projected  # measured: 22 of the 60 steps


def test_model_xml_opens_at_the_start_state(tmp_path):
    s = with_overrides(load_scenario("study4"), {"run.duration": 0.1, "video.enabled": False})
    run_scenario(s, tmp_path / "run", quiet=True)
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "run" / "model.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)  # qpos0, not the keyframe
    mujoco.mj_kinematics(model, data)
    starts = s.robots.positions_array
    np.testing.assert_array_equal(data.qpos.reshape(-1, 2), starts)
    for i, p in enumerate(starts):
        np.testing.assert_allclose(data.xpos[model.body(f"robot{i}").id][:2], p, rtol=0, atol=1e-15)
    mujoco.mj_resetDataKeyframe(model, data, model.key("initial").id)  # the keyframe says the same
    np.testing.assert_array_equal(data.qpos.reshape(-1, 2), starts)


@pytest.mark.parametrize("contact", ["point", "body"])
def test_the_default_body_radius_fits_a_start_next_to_a_wall(tmp_path, contact):
    """A start 0.0139 from a wall in a 12-unit map was refused (body radius 0.006 diam = 0.076)."""
    env_file = tmp_path / "hall.json"
    env_file.write_text(json.dumps({"outer": [[0, 0], [12, 0], [12, 4], [0, 4]]}))
    (tmp_path / "s.toml").write_text(
        'name = "hall"\nenvironment = "hall.json"\n[robots]\npositions = [[6.0, 2.0], [0.0139, 2.0]]\n'
        f'radii = [1.0, 1.0]\n[controller]\nkind = "visibility-power"\n[run]\nduration = 0.1\n'
        f'[video]\nenabled = false\n[world]\ncontact = "{contact}"\n'
    )
    s = load_scenario(tmp_path / "s.toml")
    run_scenario(s, tmp_path / "run", quiet=True)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    rho = metrics["world"]["body_radius"]
    assert rho == 0.5 * 0.0139 == default_body_radius(s.env, s.robots.positions_array)
    assert metrics["world"]["contact"] == contact
    # far from every wall, the radius is the map's fraction
    assert default_body_radius(s.env, [(6.0, 2.0)]) == pytest.approx(0.006 * s.env.diameter, rel=1e-15)


def test_a_start_on_a_slanted_wall_does_not_shrink_the_default_body():
    """A start on a slanted wall lies a few ulps off it (1.2e-16 here), and lowered the body
    radius to BODY_CLEARANCE times that, 4e-18: a start on ∂A must not lower it at all."""
    env = Environment([(0.1, 0.3), (3.7, 1.1), (2.3, 4.9), (-1.3, 3.1)])
    a, b = np.array([0.1, 0.3]), np.array([3.7, 1.1])
    on_wall = [a + t * (b - a) for t in np.linspace(0.05, 0.95, 40)]
    assert max(env.boundary_distance(p) for p in on_wall) > 0.0  # rounded off the wall, not on it
    assert default_body_radius(env, on_wall) == default_body_radius(env)


def test_a_point_robot_may_start_on_the_boundary():
    env = Environment([(0, 0), (4, 0), (4, 2), (0, 2)])
    world = World(env, [(1.0, 0.0), (2.0, 1.0)], [0.5, 0.5], controllers.make("visibility-power"))
    rec = world.run(0.5)
    assert all(env.contains(p) for p in rec.positions.reshape(-1, 2))
    with pytest.raises(ValueError, match="closer than its body radius"):
        World(
            env, [(1.0, 0.0)], [0.5], Push((0.0, 0.0)), config=WorldConfig(mjcf=MJCFOptions(contact="body"))
        )


@pytest.mark.parametrize("name", ["study5x40", "zigzag", "star"])
def test_hold_on_boundary_gives_a_point_of_A_on_the_boundary(name):
    """Feet of perpendiculars from points just outside every edge: in A, on ∂A for the visibility
    sweep (which failed on 12 of 4100 raw feet on zigzag's oblique edges), within its tolerance."""
    env = Environment(np.array(STUDY5) * 40.0) if name == "study5x40" else environment(name)
    rng = np.random.default_rng(3)
    for a, b in env.edges:
        d = b - a
        outward = np.array([d[1], -d[0]]) / math.hypot(*d)  # A lies left of every edge
        for t in rng.uniform(0.01, 0.99, 40):
            q = hold_on_boundary(env, a + t * d + 1e-5 * env.diameter * outward)
            assert env.contains(q)
            assert env.boundary_distance(q) <= 1e-14 * (np.abs(env.vertices).max() + env.diameter)
            assert visibility(env, q).boundary is not None  # the sweep sees it on ∂A


# -- no length in the world ----------------------------------------------------------------------------

SCALES = [0.01, 40.0, 1000.0]


def _study5_run(scale: float, duration: float):
    """The paper's law (defaults, escape off) on study 5's map scaled by ``scale``: robot 1 meets a wall at 2 s
    and is held on it, so the run exercises the contacts, the probe and the hold."""
    env = Environment(np.array(STUDY5) * scale)
    x = np.array([(0.3, 0.3), (1.2, 0.5)]) * scale
    world = World(env, x, [math.inf, math.inf], controllers.make("visibility-power", {"escape": False}))
    return world.run(duration)


@pytest.mark.slow
def test_scaling_the_world_leaves_H_unchanged():
    """H(t) is the same at every scale to 1e-9 (measured ≤ 1.1e-15 over these 4.5 s); scaled by a
    power of two, where every float scales exactly, the run is bit-identical.

    Over longer runs round-off is amplified where the law meets a kink of H (a robot creeping onto a
    reflex vertex): measured 2e-10 to 1.5e-8 after 10 s here, while the powers of two stay exact.
    """
    ref = _study5_run(1.0, 4.5)
    on = [p[1] == 0.0 for p in ref.positions[:, 1]]
    assert sum(on) >= 5, "robot 1 did not reach the wall"
    for s in SCALES:
        rec = _study5_run(s, 4.5)
        assert np.abs(rec.coverage - ref.coverage).max() <= 1e-9, s
        np.testing.assert_allclose(rec.positions / s, ref.positions, rtol=0, atol=1e-9)
    for s in (2.0, 1.0 / 128):
        rec = _study5_run(s, 4.5)
        np.testing.assert_array_equal(rec.coverage, ref.coverage)
        np.testing.assert_array_equal(rec.positions / s, ref.positions)


@pytest.mark.parametrize("deg", [20, 70])
def test_sliding_is_the_same_at_every_scale(deg):
    speeds = [_slide(deg, MJCFOptions(), scale=s)[0] / s for s in (1.0, *SCALES)]
    assert max(speeds) - min(speeds) <= 1e-9 * speeds[0]
