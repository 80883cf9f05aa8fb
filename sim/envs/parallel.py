"""The PettingZoo environment: every robot an agent, acting on its own local view.

See :class:`CoverageParallelEnv`; the observation is documented in
:mod:`sim.envs.observation`, the simulation and the reward in :mod:`sim.envs.engine`.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from sim.envs.engine import CoverageEngine
from sim.envs.observation import unstack
from sim.errors import InvalidInput, InvalidParameter

__all__ = ["RENDER_MODES", "CoverageParallelEnv", "agent_name", "check_render_mode", "clipped_action"]

RENDER_MODES = ("rgb_array",)
"""What ``render()`` can return: an (H, W, 3) uint8 frame drawn offscreen (EGL)."""


def agent_name(i: int) -> str:
    """The agent of robot i: ``robot_i``."""
    return f"robot_{i}"


def check_render_mode(render_mode) -> str | None:
    """``render_mode`` if it is ``None`` or one of :data:`RENDER_MODES`; else :class:`InvalidParameter`."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise InvalidParameter(
            "coverage env", "render_mode", f"must be None or one of {RENDER_MODES}, got {render_mode!r}"
        )
    return render_mode


def clipped_action(action, shape: tuple, where: str) -> np.ndarray:
    """``action`` as a float array of ``shape``, clipped to [−1, 1]; :class:`InvalidInput` if not finite.

    Examples
    --------
    >>> clipped_action([0.5, 3.0], (2,), "robot_0").tolist()
    [0.5, 1.0]
    >>> clipped_action([0.5, float("nan")], (2,), "robot_0")
    Traceback (most recent call last):
    ...
    sim.errors.InvalidInput: robot_0: action [0.5, nan] is not finite
    """
    a = np.asarray(action, dtype=float)
    if a.shape != shape:
        raise InvalidInput(f"{where}: an action must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise InvalidInput(f"{where}: action {a.tolist()} is not finite")
    return np.clip(a, -1.0, 1.0)


class CoverageParallelEnv(ParallelEnv):
    """A PettingZoo ``ParallelEnv`` of a coverage scenario on the MuJoCo world.

    Agents ``robot_0`` … ``robot_{n-1}``, one per robot of the scenario.

    * **Observation** of an agent: its local view as fixed-size arrays (a
      ``Dict``; :mod:`sim.envs.observation`): own position and radius, its
      visibility polygon's vertices with frontier flags and a mask (padded to
      the bound K of the environment), and the robots of its communication
      disc B_c^i (eq. 12) with their radii and a mask (padded to n − 1, or
      ``max_neighbours``).  Lengths are in units of the map scale L, the
      power of two at or above diam(A).
    * **Action**: its velocity, ``Box(-1, 1, (2,), float64)``; a component of
      1 is V = L / 4 per second (:attr:`speed`).  Out-of-box actions are
      clipped; :meth:`to_action` converts a velocity exactly.
    * **Reward**: ΔΦ_i, the change over the step of the robot's share
      Φ_i = ∫_{V_i} φ of the covered area H, V_i its range-limited visibility
      power cell; by Lemma 5 the rewards of a step sum to ΔH.
    * **Termination** of an agent whose robot fails (a scenario's ``[[events]]``,
      :mod:`controllers.events`), in the step after which it fails; it then
      leaves ``agents``.  A robot that joins (ids after the scenario's n) is
      among ``possible_agents`` from the start and enters ``agents`` when it
      joins.  **Truncation** of every agent at the scenario's duration
      (``round(duration / ctrl_dt)`` steps), after which ``agents`` is empty.
    * **Info** of an agent: ``coverage`` (H after the step, a fraction of A)
      and ``share`` (Φ_i).

    Parameters
    ----------
    scenario : Scenario, str or path
        A loaded scenario, a bundled name (default ``"study1"``) or a scenario file.
    render_mode : {None, "rgb_array"}
    start : {"scenario", "random"}
        Where a reset puts the robots (random positions are drawn from the reset's seed).
    max_neighbours : int or None
        Cap on the neighbours observed (the nearest are kept); ``None`` observes all of B_c^i.

    Examples
    --------
    >>> from sim.experiments.scenario import ASSETS
    >>> env = CoverageParallelEnv(ASSETS.parent / "tests" / "data" / "small.toml")
    >>> obs, infos = env.reset(seed=0)
    >>> env.agents, obs["robot_0"]["vp"].shape, env.action_space("robot_0")
    (['robot_0', 'robot_1', 'robot_2'], (13, 2), Box(-1.0, 1.0, (2,), float64))
    >>> obs, rewards, terminations, truncations, infos = env.step({a: np.zeros(2) for a in env.agents})
    >>> round(sum(rewards.values()), 12), truncations["robot_0"]  # at rest: H does not change
    (0.0, False)
    """

    metadata: ClassVar[dict] = {
        "name": "viscov_coverage_v0",
        "render_modes": list(RENDER_MODES),
        "is_parallelizable": True,
    }

    def __init__(self, scenario="study1", render_mode=None, *, start="scenario", max_neighbours=None):
        self.render_mode = check_render_mode(render_mode)
        self.engine = CoverageEngine(scenario, start=start, max_neighbours=max_neighbours)
        n = self.engine.n
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.engine.scenario.run.ctrl_dt}
        self.possible_agents = [agent_name(i) for i in range(n)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents = []
        self._observation_spaces = {a: self.engine.layout.space() for a in self.possible_agents}
        self._action_spaces = {a: spaces.Box(-1.0, 1.0, (2,), np.float64) for a in self.possible_agents}
        self._np_random = None

    # -- spaces --------------------------------------------------------------------------------------

    def observation_space(self, agent):
        """The agent's observation space (the same object on every call)."""
        return self._observation_spaces[agent]

    def action_space(self, agent):
        """The agent's action space (the same object on every call)."""
        return self._action_spaces[agent]

    @property
    def speed(self) -> float:
        """V, the velocity in m/s of an action component of 1 (a quarter of the map scale per second)."""
        return self.engine.speed

    def to_action(self, velocity) -> np.ndarray:
        """The action for a velocity (m/s): exactly u / V; :class:`InvalidInput` beyond the bound."""
        return self.engine.to_action(velocity)

    # -- the episode ---------------------------------------------------------------------------------

    def reset(self, seed=None, options=None):
        """Start an episode; returns ``(observations, infos)``.

        ``seed`` seeds the generator of ``start="random"``; ``options`` is
        accepted for the API and not used (the scenario configures everything).
        """
        if seed is not None or self._np_random is None:
            self._np_random, _ = seeding.np_random(seed)
        self.engine.reset(self._np_random)
        self.agents = self._live()
        return self._observe(), self._infos()

    def step(self, actions):
        """Apply every live agent's action for one control step.

        Returns ``(observations, rewards, terminations, truncations, infos)``
        keyed by the agents live before the step and those that joined at its
        end; then ``agents`` drops the terminated and truncated ones (all of
        them at the scenario's duration).
        """
        eng = self.engine
        if not isinstance(actions, dict):
            raise InvalidInput(f"actions must be a dict agent -> action, got {type(actions).__name__}")
        for agent in actions:
            if agent not in self.agents:
                raise InvalidInput(f"action for {agent!r}, which is not a live agent (live: {self.agents})")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise InvalidInput(f"no action for {missing[0]!r}: every live agent must act")
        a = np.zeros((eng.n, 2))
        for agent, act in actions.items():
            a[self._index[agent]] = clipped_action(act, (2,), agent)
        delta = eng.step(a * eng.speed)
        # the agents that acted, and any that joined at the step's end (PettingZoo reports both)
        acting = [agent_name(i) for i in sorted({self._index[x] for x in self.agents} | set(self._indices()))]
        observations = self._observe(acting)
        rewards = {agent: float(delta[self._index[agent]]) for agent in acting}
        terminations = {agent: not eng.active[self._index[agent]] for agent in acting}
        truncations = dict.fromkeys(acting, eng.truncated)
        infos = self._infos(acting)
        self.agents = [] if eng.truncated else self._live()
        return observations, rewards, terminations, truncations, infos

    def _indices(self) -> list[int]:
        return np.flatnonzero(self.engine.active).tolist()

    def _live(self) -> list[str]:
        return [agent_name(i) for i in self._indices()]

    def _observe(self, agents=None) -> dict:
        obs = unstack(self.engine.observations())
        return {a: obs[self._index[a]] for a in (self.agents if agents is None else agents)}

    def _infos(self, agents=None) -> dict:
        eng = self.engine
        return {
            a: {"coverage": eng.coverage, "share": float(eng.shares[self._index[a]])}
            for a in (self.agents if agents is None else agents)
        }

    # -- model-based policies, recording, rendering --------------------------------------------------

    def local_views(self) -> dict:
        """The live agents' :class:`controllers.base.LocalView` (what Algorithm 1 gives each robot).

        The observation is a fixed-size summary of this; a coverage law needs
        the neighbours' visibility polygons too, which this carries.
        """
        views = self.engine.views()
        return {a: views[self._index[a]] for a in self.agents}

    def recording(self):
        """The episode so far as a :class:`sim.world.Recording` (as :meth:`World.run` records)."""
        return self.engine.recording()

    def render(self):
        """The current frame as an (H, W, 3) uint8 array (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode is None:
            return None
        return self.engine.render()

    def close(self) -> None:
        """Nothing to release: every frame opens and closes its own GL context."""
