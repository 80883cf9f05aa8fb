"""The paper's coverage law as a PettingZoo policy: it reproduces ``python -m sim run`` bit for bit.

Each agent of :class:`sim.envs.CoverageParallelEnv` is handed the law's
velocity for its robot, computed from its local view (its visibility polygon,
and the positions, radii and visibility polygons of the robots in its
communication disc: what Algorithm 1 of the paper gives it).  The action is
that velocity divided by the environment's speed unit, a power of two, so
the world receives exactly the law's velocity and the trajectory is the one
``python -m sim run`` simulates.

Run from the repository root (``-m`` imports the checkout's ``sim``)::

    python -m examples.pettingzoo_law study1 --duration 2
    python -m examples.pettingzoo_law tests/data/small.toml --out law.npz

It prints the largest position difference from :meth:`sim.world.World.run`
on the same scenario (0.0: bit-identical) and exits with status 1 otherwise.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from sim.envs import CoverageParallelEnv
from sim.experiments import Scenario, build_world, load_scenario, with_overrides


def drive(scenario, duration: float | None = None):
    """Run ``scenario`` (for ``duration`` seconds if given) with the law acting through PettingZoo.

    Returns the episode's :class:`sim.world.Recording` and its rewards (T − 1, n).
    """
    scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if duration is not None:
        scenario = with_overrides(scenario, {"run.duration": duration})
    env = CoverageParallelEnv(scenario)
    law = scenario.controller.make(scenario.env)
    env.reset(seed=scenario.run.seed)
    rewards = []
    while env.agents:
        views = env.local_views()
        actions = {agent: env.to_action(law(view)) for agent, view in views.items()}
        _, reward, _, _, _ = env.step(actions)
        rewards.append([reward[a] for a in env.possible_agents])
    return env.recording(), np.array(rewards)


def reference(scenario, duration: float | None = None):
    """The same scenario run by :meth:`sim.world.World.run` (what ``python -m sim run`` records)."""
    scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if duration is not None:
        scenario = with_overrides(scenario, {"run.duration": duration})
    return build_world(scenario).run(scenario.run.duration)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="study1", help="bundled name or scenario file")
    parser.add_argument("--duration", type=float, default=None, help="override run.duration (s)")
    parser.add_argument("--out", default=None, help="save the episode's recording (.npz) here")
    args = parser.parse_args(argv)
    rec, rewards = drive(args.scenario, args.duration)
    if args.out:
        rec.save(args.out)
    ref = reference(args.scenario, args.duration)
    gap = float(np.abs(rec.positions - ref.positions).max())
    print(
        f"{len(rec.times) - 1} steps, H {rec.coverage[0]:.4f} -> {rec.coverage[-1]:.4f}, "
        f"sum of rewards {rewards.sum():.6f}; largest position difference from World.run: {gap:g}"
    )
    return 0 if gap == 0.0 and rec.positions.shape == ref.positions.shape else 1


if __name__ == "__main__":
    sys.exit(main())
