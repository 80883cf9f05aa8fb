"""Layer 5, environments: the coverage scenarios as PettingZoo and Gymnasium environments.

* :class:`CoverageParallelEnv`, a PettingZoo ``ParallelEnv``: agent ``robot_i``
  observes robot i's local view and sets its velocity; its reward is the
  change of its share of the covered area H (the rewards of a step sum to ΔH).
* :class:`CoverageEnv`, a Gymnasium ``Env``: one agent sets all velocities;
  its reward is ΔH.  Registered as ``viscov/Coverage-v0`` when this package is
  imported, so ``gymnasium.make("sim.envs:viscov/Coverage-v0")`` works from a
  fresh interpreter (Gymnasium imports the module named before the colon).

Both step the scenario's MuJoCo world (:mod:`sim.envs.engine`) and truncate
at its duration; observations are in :mod:`sim.envs.observation`.  They need
the ``envs`` extra: ``pip install "viscov[envs]"``.

Examples
--------
>>> import gymnasium as gym
>>> from sim.experiments.scenario import ASSETS
>>> env = gym.make("viscov/Coverage-v0", scenario=ASSETS.parent / "tests" / "data" / "small.toml")
>>> obs, info = env.reset(seed=0)
>>> env.action_space.shape, round(info["coverage"], 4)
((3, 2), 0.4314)
"""

import gymnasium

from sim.envs.centralised import CoverageEnv
from sim.envs.engine import START_MODES, CoverageEngine, HeldVelocity, cell_measure
from sim.envs.observation import SPEED_FRACTION, Layout, encode, map_scale, unstack, vertex_bound
from sim.envs.parallel import RENDER_MODES, CoverageParallelEnv, agent_name

__all__ = [
    "ENV_ID",
    "RENDER_MODES",
    "SPEED_FRACTION",
    "START_MODES",
    "CoverageEngine",
    "CoverageEnv",
    "CoverageParallelEnv",
    "HeldVelocity",
    "Layout",
    "agent_name",
    "cell_measure",
    "encode",
    "map_scale",
    "unstack",
    "vertex_bound",
]

ENV_ID = "viscov/Coverage-v0"
"""The Gymnasium id of :class:`CoverageEnv` (default scenario: study 1)."""

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID, entry_point="sim.envs.centralised:CoverageEnv", kwargs={"scenario": "study1"}
    )
