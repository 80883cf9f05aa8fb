"""Theorem 1 in discrete time: along kinematic rollouts H does not fall and robots stay in A."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.rollout import clip_step, rollout
from controllers.visibility_power import VisibilityPowerController
from sim.experiments.scenario import ASSETS
from sim.geometry.environment import Environment
from tests.support.catalogue import CASES
from tests.support.robots import random_configuration

STEPS_PER_CASE = 1000  # 10 catalogue environments: 10^4 steps in all
# A gradient step dt·u changes H by dt·|∇H|² − O(dt²); the kinks of H (a frontier sweeping a
# vertex) can cost at most a second-order amount, far below the required 1e-4 bound.
MAX_DROP = 1e-4
# The default gain (1/s) with the speed capped at 0.1 rad/s times the distance to the nearest
# reflex vertex: slow enough round the vertices for the sampled law to follow the monotone flow
# (measured: largest drop 6.9e-5, in 'star').  The default cap, 1 rad/s, trades that for speed:
# drops up to 1.2e-3 per step in 400 steps here (the opt-in line search checks each step).
TURN_RATE = 0.1


@pytest.mark.parametrize("case", CASES, ids=str)
def test_H_never_falls_and_robots_stay_inside(case):
    env = case.env
    rng = np.random.default_rng(2015)
    x, r = random_configuration(env, rng, n_max=6)
    law = VisibilityPowerController(max_turn_rate=TURN_RATE)  # the default gain, no speed cap
    run = rollout(env, x, r, law, steps=STEPS_PER_CASE)  # the default step
    drops = -np.diff(run.coverage)
    assert drops.max() <= MAX_DROP, (case.name, drops.max(), int(np.argmax(drops)))
    assert run.coverage[-1] >= run.coverage[0]
    assert run.coverage[-1] > run.coverage[0] or run.coverage[0] >= 1 - 1e-12
    inside = [env.contains(p) for p in run.positions.reshape(-1, 2)]
    assert all(inside)


def test_clip_step_stops_on_the_wall():
    env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    end = clip_step(env, (1.5, 0.5), (0.0, 2.0))
    assert end.tolist() == [1.5, 1.0]
    assert env.contains(end)


def test_clip_step_on_a_wall_does_not_freeze_when_round_off_lands_outside():
    # A study-5 configuration: x + t·step, with t the wall hit, rounds to a point just below the
    # wall y = 0.  Returning x there would freeze the robot for every later step (H stuck at
    # 0.523); the move must end inside A, on or next to the wall.
    env = Environment.from_file(ASSETS / "environments" / "study5.json")
    x = np.array([1.5752302183791351, 0.0030793255772456236])
    step = np.array([0.011911396872322177, -0.009116941622607523])
    end = clip_step(env, x, step)
    assert env.contains(end)
    assert not np.array_equal(end, x)
    # it stops where the step meets y = 0 (t = 0.3378), to within the 1e-9 back-off of the step
    assert abs(end[1]) < 1e-9 and abs(end[0] - (x[0] + 0.33775861519281186 * step[0])) < 1e-9
