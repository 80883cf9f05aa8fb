"""The PettingZoo environment: API test, seeding, rewards that sum to ΔH, truncation, actions, walls."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from pettingzoo.test import parallel_api_test
from pettingzoo.test.seed_test import parallel_seed_test

from sim.envs import CoverageParallelEnv
from sim.experiments import load_scenario, with_overrides
from sim.experiments.scenario import ASSETS, DensitySpec, GaussianSpec
from sim.geometry import coverage
from sim.world import resolved

SMALL = ASSETS.parent / "tests" / "data" / "small.toml"


def _rollout(env, seed, steps=None):
    """(observations, rewards, infos) of every step of an episode with seeded random actions."""
    out = [env.reset(seed=seed)]
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(100 + i)
    k = 0
    while env.agents and (steps is None or k < steps):
        obs, rew, term, trunc, info = env.step({a: env.action_space(a).sample() for a in env.agents})
        out.append((obs, rew, term, trunc, info))
        k += 1
    return out


def test_parallel_api_test_passes_without_warnings():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(CoverageParallelEnv(SMALL), num_cycles=1000)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("start", ["scenario", "random"])
def test_pettingzoo_seed_test_passes(start):
    parallel_seed_test(lambda: CoverageParallelEnv(SMALL, start=start))


@pytest.mark.parametrize("start", ["scenario", "random"])
def test_two_rollouts_from_one_seed_are_equal(start):
    a = _rollout(CoverageParallelEnv(SMALL, start=start), seed=5)
    b = _rollout(CoverageParallelEnv(SMALL, start=start), seed=5)
    assert len(a) == len(b) == 21
    assert data_equivalence(a, b, exact=True)


def test_random_starts_follow_the_seed():
    env = CoverageParallelEnv(SMALL, start="random")
    env.reset(seed=1)
    x1 = env.recording().positions[0]
    env.reset(seed=2)
    x2 = env.recording().positions[0]
    env.reset(seed=1)
    assert np.array_equal(env.recording().positions[0], x1) and not np.array_equal(x1, x2)
    assert all(env.engine.env.contains(p) for p in x2)


def _check_rewards_sum_to_delta_h(scenario, steps, tol):
    env = CoverageParallelEnv(scenario)
    run = _rollout(env, seed=0, steps=steps)
    rec = env.recording()
    world = env.engine.world
    for k, (obs, rew, _, _, info) in enumerate(run[1:], start=1):
        assert set(rew) == set(env.possible_agents)
        # ΔH from the union of the visibility discs (sim.geometry.coverage), not from the cells
        h0 = coverage(world.env, rec.positions[k - 1], world.radii, world.config.density)
        h1 = coverage(world.env, rec.positions[k], world.radii, world.config.density)
        assert abs(sum(rew.values()) - (h1 - h0)) <= tol
        assert all(obs[a] in env.observation_space(a) for a in obs)
        assert info["robot_0"]["coverage"] == pytest.approx(h1, abs=tol)


def test_rewards_sum_to_delta_h_uniform_density():
    # both sides are exact areas (measured gap 1e-15); 1e-12 covers rounding of n shares against one union
    _check_rewards_sum_to_delta_h(SMALL, 20, 1e-12)


def test_rewards_sum_to_delta_h_gaussian_density():
    s = load_scenario(SMALL)
    s = dataclasses.replace(
        s,
        density=DensitySpec(
            "gaussian-mixture", (GaussianSpec((1.4, 0.6), 0.3), GaussianSpec((0.5, 1.5), 0.4))
        ),
    )
    # both sides integrate φ by 24-node Gauss-Legendre along different splits of the same boundary
    # (measured gap 2e-16); on a φ this smooth the quadrature error of a piece is far below 1e-12
    _check_rewards_sum_to_delta_h(s, 10, 1e-12)


def test_truncation_at_the_scenario_duration():
    s = with_overrides(load_scenario(SMALL), {"run.duration": 0.3})
    env = CoverageParallelEnv(s)
    env.reset(seed=0)
    truncs = []
    while env.agents:
        _, _, term, trunc, _ = env.step({a: np.zeros(2) for a in env.agents})
        assert not any(term.values())
        truncs.append(all(trunc.values()))
    assert truncs == [False] * 5 + [True]  # 0.3 s / 0.05 s = 6 control steps
    assert math.isclose(env.recording().times[-1], 0.3)
    with pytest.raises(ValueError, match="after the episode ended"):
        env.step({})


def test_actions_are_clipped_and_checked():
    a, b = CoverageParallelEnv(SMALL), CoverageParallelEnv(SMALL)
    a.reset(seed=0)
    b.reset(seed=0)
    a.step({"robot_0": [5.0, -7.0], "robot_1": [0.2, 0.1], "robot_2": [0.0, 0.0]})
    b.step({"robot_0": [1.0, -1.0], "robot_1": [0.2, 0.1], "robot_2": [0.0, 0.0]})
    assert np.array_equal(a.recording().positions, b.recording().positions)
    live = {"robot_0": [0.0, 0.0], "robot_1": [0.0, 0.0], "robot_2": [0.0, 0.0]}
    with pytest.raises(ValueError, match=r"robot_1: action .* is not finite"):
        a.step({**live, "robot_1": [math.nan, 0.0]})
    with pytest.raises(ValueError, match="no action for 'robot_2'"):
        a.step({"robot_0": [0.0, 0.0], "robot_1": [0.0, 0.0]})
    with pytest.raises(ValueError, match="'robot_9', which is not a live agent"):
        a.step({**live, "robot_9": [0.0, 0.0]})
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        a.step({**live, "robot_0": [0.0, 0.0, 0.0]})


def test_an_action_of_one_is_the_speed_unit():
    env = CoverageParallelEnv(SMALL)
    env.reset(seed=0)
    assert env.speed == 0.25 * 4.0  # diam(small room) = 2√2, so L = 4
    u = np.random.default_rng(0).uniform(-env.speed, env.speed, (100, 2))
    assert np.array_equal(env.to_action(u) * env.speed, u)  # a power of two: exact both ways
    with pytest.raises(ValueError, match="beyond the action bound"):
        env.to_action([1.5 * env.speed, 0.0])
    x0 = env.recording().positions[0, 1]
    env.step({"robot_0": [0.0, 0.0], "robot_1": [1.0, 0.0], "robot_2": [0.0, 0.0]})
    dx = env.recording().positions[1, 1] - x0
    # the world sets the joint velocity to u at the start of the period and the actuator holds it,
    # so over one 50 ms step the robot covers V·T (to the round-off of 10 physics steps)
    assert dx[0] == pytest.approx(env.speed * 0.05, rel=1e-12) and abs(dx[1]) < 1e-9


def test_walls_hold_robots_driven_at_the_bound():
    s = with_overrides(load_scenario("study1"), {"run.duration": 2.0})
    env = CoverageParallelEnv(s)
    env.reset(seed=0)
    corners = np.array([(1, 1), (-1, 1), (-1, -1), (1, -1)], dtype=float)
    k = 0
    while env.agents:
        env.step({a: corners[(i + k // 10) % 4] for i, a in enumerate(env.agents)})
        k += 1
    x = env.recording().positions
    area = env.engine.env
    assert all(area.contains(p) for p in x.reshape(-1, 2))
    # the test means something only if robots pushed into walls: most came within two body radii
    body = resolved(area, env.engine.world.options).robot_radius
    closest = np.array([[area.boundary_distance(p) for p in xs] for xs in x]).min(axis=0)
    assert (closest < 2 * body).sum() >= 10
    # every robot travelled (legs of 0.5 s at V = 0.5 m/s per axis), so many of them met walls
    assert np.ptp(x[:, :, 0], axis=0).min() > 0.05 and np.ptp(x[:, :, 1], axis=0).min() > 0.05


def test_ray_sensed_observations_stay_in_their_spaces():
    s = with_overrides(load_scenario(SMALL), {"run.sensing": "rays", "run.rays": 32, "run.duration": 0.5})
    env = CoverageParallelEnv(s)
    assert env.observation_space("robot_0")["vp"].shape == (64, 2)  # 2 vertices per ray at most
    for obs, *_ in _rollout(env, seed=0)[1:]:
        assert all(obs[a] in env.observation_space(a) for a in obs)
        assert all(0 < obs[a]["vp_mask"].sum() < 64 for a in obs)
