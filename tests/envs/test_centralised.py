"""The Gymnasium environment: check_env (with rgb_array rendering), registration, agreement with PettingZoo."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

from sim.envs import ENV_ID, CoverageEnv, CoverageParallelEnv
from sim.experiments.scenario import ASSETS
from sim.viz.frames import fitted_size
from tests.support.gl import needs_gl

SMALL = ASSETS.parent / "tests" / "data" / "small.toml"
ROOT = ASSETS.parent


@needs_gl
def test_check_env_passes_with_rgb_array_rendering_and_no_warnings():
    env = gym.make(ENV_ID, scenario=SMALL, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # the raw env (the checker asks for it) with its spec, so render modes are re-made and checked
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


@needs_gl
def test_rgb_array_frames_show_the_scene():
    env = CoverageEnv(SMALL, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    # the video's frame: A's aspect within video.size (sim.viz.frames.fitted_size)
    w, h = fitted_size(env.engine.scenario.env, env.engine.scenario.video.size)
    assert frame.shape == (h, w, 3) and frame.dtype == np.uint8
    # the robots are drawn in their palette colours: each shows up as a patch of distinct pixels
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20
    assert CoverageEnv(SMALL).render() is None


def test_registered_id_makes_the_env_from_a_fresh_interpreter():
    code = (
        "import gymnasium as gym; "
        f"env = gym.make('sim.envs:{ENV_ID}', scenario={str(SMALL)!r}); "
        "obs, info = env.reset(seed=0); print(type(env.unwrapped).__name__, env.action_space.shape)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120, check=True
    )
    assert out.stdout.split() == ["CoverageEnv", "(3,", "2)"]
    assert gym.spec(ENV_ID).kwargs == {"scenario": "study1"}


def test_centralised_and_parallel_envs_agree():
    single, par = CoverageEnv(SMALL), CoverageParallelEnv(SMALL)
    obs_s, _ = single.reset(seed=0)
    obs_p, _ = par.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(5):
        for i, agent in enumerate(par.possible_agents):
            for key, value in obs_p[agent].items():
                assert np.array_equal(obs_s[key][i], value)
        assert obs_s["active"].tolist() == [1, 1, 1]
        a = rng.uniform(-1, 1, (3, 2))
        obs_s, reward, terminated, truncated, info = single.step(a)
        obs_p, rewards, _, _, _ = par.step({agent: a[i] for i, agent in enumerate(par.possible_agents)})
        assert not terminated and not truncated
        # ΔH against the cell decomposition: exact areas both ways (1e-12 for rounding)
        assert abs(reward - sum(rewards.values())) < 1e-12
        assert np.array_equal(info["shares"], [par.engine.shares[i] for i in range(3)])
