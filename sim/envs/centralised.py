"""The Gymnasium environment: one centralised agent that sets every robot's velocity at once.

See :class:`CoverageEnv`; registered as ``viscov/Coverage-v0`` by :mod:`sim.envs`.
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from controllers.events import FAIL
from sim.envs.engine import CoverageEngine
from sim.envs.parallel import RENDER_MODES, check_render_mode, clipped_action

__all__ = ["CoverageEnv"]


class CoverageEnv(gym.Env):
    """A Gymnasium ``Env`` of a coverage scenario: all n robots' velocities as one action.

    * **Observation**: the robots' observations of
      :class:`~sim.envs.CoverageParallelEnv` stacked along a leading axis of n
      (``position`` (n, 2), ``vp`` (n, K, 2), …; :mod:`sim.envs.observation`),
      plus ``active`` (n,), 1 for a robot in play.
    * **Action**: ``Box(-1, 1, (n, 2), float64)``, row i robot i's velocity in
      units of V = L / 4 per second (:attr:`speed`, L the map scale); clipped to the box.
    * **Reward**: ΔH, the change of the covered area H (eq. 2, a fraction of A)
      over the step; ``info["shares"]`` holds its split by cells (the rewards
      of the parallel environment).
    * **Termination** when every robot has failed (a scenario's ``[[events]]``); a
      failed robot's row of the action is ignored and its observation is zeros
      (``active`` 0); **truncation** at the scenario's duration.
    * **Info**: ``coverage`` (H) and ``shares`` (Φ_i, n).

    Parameters are those of :class:`~sim.envs.CoverageParallelEnv`.

    Examples
    --------
    >>> from sim.experiments.scenario import ASSETS
    >>> env = CoverageEnv(ASSETS.parent / "tests" / "data" / "small.toml")
    >>> obs, info = env.reset(seed=0)
    >>> env.action_space, obs["vp"].shape, obs["active"].tolist()
    (Box(-1.0, 1.0, (3, 2), float64), (3, 13, 2), [1, 1, 1])
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> bool(abs(reward - (info["coverage"] - env.recording().coverage[0])) < 1e-15)
    True
    """

    metadata: ClassVar[dict] = {"render_modes": list(RENDER_MODES), "render_fps": 20}

    def __init__(self, scenario="study1", render_mode=None, *, start="scenario", max_neighbours=None):
        self.render_mode = check_render_mode(render_mode)
        self.engine = CoverageEngine(scenario, start=start, max_neighbours=max_neighbours)
        n = self.engine.n
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.engine.scenario.run.ctrl_dt}
        space = self.engine.layout.stacked_space(n)
        self.observation_space = spaces.Dict({**space.spaces, "active": spaces.MultiBinary(n)})
        self.action_space = spaces.Box(-1.0, 1.0, (n, 2), np.float64)

    @property
    def speed(self) -> float:
        """V, the velocity in m/s of an action component of 1."""
        return self.engine.speed

    def to_action(self, velocities) -> np.ndarray:
        """The action for (n, 2) velocities in m/s: exactly u / V; :class:`InvalidInput` beyond the bound."""
        return self.engine.to_action(velocities)

    def reset(self, *, seed=None, options=None):
        """Start an episode; ``options`` is accepted for the API and not used."""
        super().reset(seed=seed)
        self.engine.reset(self.np_random)
        return self._observe(), self._info()

    def step(self, action):
        eng = self.engine
        a = clipped_action(action, (eng.n, 2), "CoverageEnv.step")
        h0 = eng.coverage
        eng.step(a * eng.speed)
        terminated = sum(e.kind == FAIL for e in eng.world.fired) == eng.n
        return self._observe(), eng.coverage - h0, terminated, eng.truncated, self._info()

    def _observe(self) -> dict:
        obs = self.engine.observations()
        obs["active"] = self.engine.active.astype(np.int8)
        return obs

    def _info(self) -> dict:
        return {"coverage": self.engine.coverage, "shares": self.engine.shares.copy()}

    def recording(self):
        """The episode so far as a :class:`sim.world.Recording`."""
        return self.engine.recording()

    def local_views(self) -> list:
        """Every robot's :class:`controllers.base.LocalView` (for model-based policies such as the paper's law)."""
        return self.engine.views()

    def render(self):
        """The current frame as an (H, W, 3) uint8 array (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode is None:
            return None
        return self.engine.render()
