"""Robot failures and arrivals in the environments: a failed robot's agent terminates, a joiner enters."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from sim.envs import ENV_ID, CoverageEnv, CoverageParallelEnv
from sim.experiments.scenario import ASSETS
from tests.support.gl import needs_gl

EVENTS = ASSETS.parent / "tests" / "data" / "events.toml"
"""Robot 1 fails at 0.3 s, robot 3 joins at 0.5 s, robot 0 fails at the end (1.0 s); ctrl_dt 0.05 s."""


def test_parallel_api_test_passes_with_events():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(CoverageParallelEnv(EVENTS), num_cycles=1000)
    assert [str(w.message) for w in caught] == []


@needs_gl
def test_check_env_passes_with_events():
    env = gym.make(ENV_ID, scenario=EVENTS, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_a_failed_robot_terminates_and_a_joined_one_enters():
    env = CoverageParallelEnv(EVENTS)
    env.reset(seed=0)
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2", "robot_3"]
    assert env.agents == ["robot_0", "robot_1", "robot_2"]
    seen = []
    while env.agents:
        _, rewards, term, _, infos = env.step({a: np.zeros(2) for a in env.agents})
        seen.append((dict(term), list(env.agents), rewards, infos))
    # step 6 ends at t = 0.3 s, when robot 1 fails: it terminates there and leaves
    term6, agents6, rewards6, infos6 = seen[5]
    assert term6["robot_1"] and not term6["robot_0"] and "robot_1" not in agents6
    assert rewards6["robot_1"] < 0  # its share of H is gone
    h_before = seen[4][3]["robot_0"]["coverage"]
    # the rewards of a step still sum to ΔH (1e-12: three shares, each rounded to ~1e-16)
    assert abs(sum(rewards6.values()) - (infos6["robot_0"]["coverage"] - h_before)) < 1e-12
    # step 10 ends at t = 0.5 s, when robot 3 joins
    assert "robot_3" not in seen[8][1] and "robot_3" in seen[9][1]
    # the last step ends at t = 1.0 s: robot 0 fails there, and every agent is truncated
    last_term = seen[-1][0]
    assert last_term["robot_0"] and not last_term["robot_2"]
    rec = env.recording()
    assert rec.alive.shape == (21, 4) and [e.robot for e in rec.events] == [1, 3, 0]


def test_the_centralised_env_zeroes_an_out_of_play_robot_and_terminates_when_all_fail():
    env = CoverageEnv(EVENTS)
    obs, _ = env.reset(seed=0)
    assert obs["active"].tolist() == [1, 1, 1, 0] and not obs["vp_mask"][3].any()
    for _ in range(6):
        obs, *_ = env.step(np.zeros((4, 2)))
    assert obs["active"].tolist() == [1, 0, 1, 0] and not obs["vp_mask"][1].any() and obs["vp_mask"][0].any()
