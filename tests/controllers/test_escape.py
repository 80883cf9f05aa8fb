"""The escape of robots that contribute nothing (``VisibilityPowerController(escape=True)``).

Escape is an opt-in extension (off by default: the paper's law leaves such a robot idle).  The
claim (``controllers.local_check``): a robot whose disc lies inside the union of its neighbours'
discs contributes nothing, so no move of it *alone* can lower H.  What does not hold: that H
keeps rising when several such robots escape in the same period without the line search
(``test_escape_without_line_search_lets_h_fall_when_two_idle_robots_escape_at_once``), and
what the line search's free-robot rule does about it
(``test_with_the_line_search_only_the_lowest_ranked_of_the_pair_is_free_and_h_does_not_fall``).
The oracle is the exact H of ``sim.geometry.union.coverage`` with the true visibility at the new
position (the map), and for "contributes nothing" shapely overlays of 1024-gons that bracket
every disc.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers.base import announced, local_views, view_reach
from controllers.local_check import contribution, neighbourhood, priority
from controllers.rollout import clip_step, rollout
from controllers.visibility_power import VisibilityPowerController
from sim.experiments.scenario import load_scenario
from sim.geometry.environment import Environment
from sim.geometry.sampling import uniform_points
from sim.geometry.union import coverage, effective_radii
from tests.support.catalogue import environment
from tests.support.oracle import disc_polygons
from tests.support.oracle import visibility_polygon as oracle_vp
from tests.support.robots import packed_cluster

# exact H: a Green's-theorem sum of O(100) terms with coordinates O(10): ~1e-15 of |A|; 1e-12 is
# a wide margin, and the idle test itself allows 1e-13 · diam²/|A| (controllers.local_check.ROUND_OFF)
ROUND_OFF = 1e-12

ROOM = Environment([(0, 0), (4, 0), (4, 2), (0, 2)], name="room")


def _idle(env, x, r):
    views = local_views(env, x, r)
    return [v.index for v in views if contribution(v, neighbourhood(v, 0.0, False))[1] == 0]


def test_a_nested_robot_idles_without_escape_and_moves_with_it():
    x, r = [(1.0, 1.0), (1.1, 1.0)], [0.9, 0.3]  # robot 1's disc inside robot 0's
    views = local_views(ROOM, x, r, period=0.1)
    assert np.array_equal(VisibilityPowerController(escape=False)(views[1]), np.zeros(2))
    u = VisibilityPowerController(escape=True, gain=1.0, max_speed=0.5)(views[1])
    # it heads for the centroid of the uncovered area it sees, (2.47, 1.0), right of robot 0's disc
    assert u[0] > 0 and abs(u[1]) < 1e-9 * u[0]
    assert math.hypot(*u) == pytest.approx(0.5)  # at the speed limit


def test_contributes_nothing_matches_polygon_brackets():
    """X_i = 0 exactly when the inscribed polygon of C_i lies in the union of the others' circumscribed ones."""
    env = environment("rooms")
    rng = np.random.default_rng(4)
    seen = {True: 0, False: 0}
    for _ in range(12):
        x = packed_cluster(env, 5, rng, 0.03 * env.diameter)
        r = rng.uniform(0.05, 0.2, 5) * env.diameter
        vps = [oracle_vp(env, p)[0] for p in x]
        inner = [vp.intersection(disc_polygons(p, ri)[0]) for vp, p, ri in zip(vps, x, r, strict=True)]
        outer = [vp.intersection(disc_polygons(p, ri)[1]) for vp, p, ri in zip(vps, x, r, strict=True)]
        idle = set(_idle(env, x, r))
        for i in range(5):
            rest_out = shapely.unary_union([outer[j] for j in range(5) if j != i])
            rest_in = shapely.unary_union([inner[j] for j in range(5) if j != i])
            if i in idle:
                assert inner[i].difference(rest_out).area <= ROUND_OFF * env.area
            else:
                assert outer[i].difference(rest_in).area > 0
            seen[i in idle] += 1
    assert seen[True] >= 5 and seen[False] >= 5  # both cases were exercised


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), name=st.sampled_from(["square", "L", "rooms", "one_hole", "comb"]))
def test_no_move_of_an_idle_robot_lowers_h(seed, name):
    """The lemma itself: X_i = 0, so H(x_i' , the rest) ≥ H for any x_i' in A (exact H, the map)."""
    env = environment(name)
    rng = np.random.default_rng(seed)
    x = packed_cluster(env, 5, rng, 0.02 * env.diameter)
    r = effective_radii(env, rng.uniform(0.08, 0.25, 5) * env.diameter)
    h = coverage(env, x, r)
    for i in _idle(env, x, r):
        for target in uniform_points(env, 3, rng):
            y = x.copy()
            y[i] = target
            assert coverage(env, y, r) >= h - ROUND_OFF


@pytest.mark.parametrize("name", ["square", "L", "rooms", "comb", "spiral"])
def test_escape_steps_never_lower_h(name):
    """Each escape step the law commands, taken alone: exact H before and after (the map)."""
    env = environment(name)
    rng = np.random.default_rng(11)
    law = VisibilityPowerController(gain=10.0 / env.area, max_speed=0.3, escape=True)
    steps = 0
    for _ in range(6):
        x = packed_cluster(env, 6, rng, 0.02 * env.diameter)
        r = effective_radii(env, rng.uniform(0.08, 0.25, 6) * env.diameter)
        h = coverage(env, x, r)
        for i in _idle(env, x, r):
            view = local_views(env, x, r, period=0.1)[i]
            u = law(view)
            if not np.any(u):
                continue
            y = x.copy()
            y[i] = clip_step(env, x[i], 0.1 * u)
            assert coverage(env, y, r) >= h - ROUND_OFF
            steps += 1
    assert steps >= 5  # idle robots did move


@pytest.mark.parametrize("name", ["L", "rooms", "comb"])
def test_packed_rollouts_with_escape_and_line_search_never_lower_h(name):
    """From a packed start, robots taking turns, with and without escape: H never falls, and escapees move.

    Not asserted, because it does not hold: that escape ends higher within 150 steps.  Measured
    here (15 s at a speed cap of 0.05·diam(A)/s), with escape the swarm ends lower (L: 0.625
    against 0.799; rooms: 0.333 against 0.392; comb: 0.406 against 0.507): escaped robots
    become contributors that take turns, where without escape an idle robot provably stays and
    blocks no one.  Over 150 s without a speed cap escape ends far higher from clustered
    starts (the README's "escape" numbers).
    """
    env = environment(name)
    rng = np.random.default_rng(2)
    x = packed_cluster(env, 8, rng, 0.015 * env.diameter)
    r = effective_radii(env, rng.uniform(0.1, 0.2, 8) * env.diameter)
    kw = dict(gain=10.0 / env.area, max_speed=0.05 * env.diameter, max_turn_rate=1.0, line_search=True)
    off = rollout(env, x, r, VisibilityPowerController(**kw, escape=False), steps=150, dt=0.1)
    on = rollout(env, x, r, VisibilityPowerController(**kw, escape=True), steps=150, dt=0.1)
    idle = _idle(env, x, r)
    assert len(idle) >= 3  # the start is packed
    for run in (off, on):
        assert -np.diff(run.coverage).min() <= 8 * ROUND_OFF  # the largest fall; measured: <= 1.7e-16
    first = [
        next((k for k in range(150) if np.any(run.positions[k + 1, idle] != x[idle])), 150)
        for run in (off, on)
    ]
    # the idle robots leave at once with escape (they wait only for their turn), later without it
    assert first[1] < first[0], first


def test_the_paper_studies_keep_the_paper_law():
    """Escape is an opt-in extension: off by default and in every study (study 3's idle node stays idle)."""
    for name in ("study1", "study2", "study3", "study4", "study5"):
        law = load_scenario(name).controller.make()
        assert law.escape is False, name
    assert VisibilityPowerController().escape is False


def test_escape_in_the_world_reaches_the_views_reach():
    """With the line search the world builds views wide enough and the escapee takes its turn."""
    from sim.world.loop import World, WorldConfig  # here: the other tests need no MuJoCo

    x, r = [(1.0, 1.0), (1.1, 1.0)], [0.9, 0.3]
    law = VisibilityPowerController(gain=1.0, max_speed=0.5, line_search=True, escape=True)
    assert view_reach(law, 0.05, 0.9) == pytest.approx(2 * 0.05 * 0.5)  # two steps of 0.025
    world = World(ROOM, x, r, law, config=WorldConfig(sim_dt=0.005, ctrl_dt=0.05))
    rec = world.run(2.0)
    assert np.hypot(*(rec.positions[-1, 1] - rec.positions[0, 1])) > 0.1  # the nested robot left
    assert -np.diff(rec.coverage).min() <= ROUND_OFF  # the largest fall; measured: none


# -- two idle robots that escape at once: the counterexample ------------------------------------------

# An L whose lower arm is one unit high.  Robots 0 and 1 stand 0.1 apart in the arm, robot 2 at the
# foot of the upright one, all of radius 1.  Each of 0 and 1 has exclusive area 0 (its disc lies in
# the union of the other two), but together they cover 1.543 of the arm that robot 2 does not.
PAIR = Environment([(0, 0), (3, 0), (3, 4), (2, 4), (2, 1), (0, 1)], name="L-pair")
PAIR_X = np.array([(0.82, 0.45), (0.82, 0.55), (2.5, 0.5)])
PAIR_R = np.array([1.0, 1.0, 1.0])
PAIR_DT = 0.05  # the default ctrl_dt


def test_the_pair_contributes_nothing_alone_but_covers_together():
    """The set-up's premise: X_0 = X_1 = 0, yet without both H loses 1.543 (of a map of area 6)."""
    h = coverage(PAIR, PAIR_X, PAIR_R)
    assert _idle(PAIR, PAIR_X, PAIR_R) == [0, 1]
    for i in (0, 1):  # either one alone can go: the other two cover its disc
        rest = [j for j in range(3) if j != i]
        assert coverage(PAIR, PAIR_X[rest], PAIR_R[rest]) == pytest.approx(h, abs=ROUND_OFF)
    shared = (h - coverage(PAIR, PAIR_X[2:], PAIR_R[2:])) * PAIR.area
    assert shared == pytest.approx(1.5434, abs=1e-4)  # measured 1.54339


@pytest.mark.parametrize(("gain", "fall"), [(1.0, 7.450e-4), (1.5, 1.677e-2)])
def test_escape_without_line_search_lets_h_fall_when_two_idle_robots_escape_at_once(gain, fall):
    """Escape's plain path (``escape=True``, no line search) does not keep H monotone.

    The lemma of ``controllers.local_check`` is for one idle robot moving alone: each of robots 0
    and 1 may leave without H falling, but both leave in the same period, and the area only the
    two of them covered goes with them.  Robot 2, capped by the turn rate near the reflex vertex
    (2, 1), gains 0.035 of area in the period, far less.  One control period of the kinematic
    model x ← x + τ·u (the rollout; no step here meets a wall): H falls by 7.45e-4 of |A| at gain
    1 and by 1.7 % of |A| at gain 1.5 (measured).  Not asserted: on this start the fall comes from
    the finite step (measured: no fall in 1 s at ctrl_dt 0.025, 0.0125 or 0.00625, at either gain).
    """
    law = VisibilityPowerController(gain=gain, escape=True)
    run = rollout(PAIR, PAIR_X, PAIR_R, law, steps=1, dt=PAIR_DT)
    h0, h1 = run.coverage
    after = run.positions[1]
    u = np.array([law(v) for v in local_views(PAIR, PAIR_X, PAIR_R, period=PAIR_DT)])
    assert np.allclose(after, PAIR_X + PAIR_DT * u)  # the kinematic step: none meets a wall
    assert np.all(np.hypot(*(after[:2] - PAIR_X[:2]).T) > 0.1)  # both idle robots escaped
    for i in (0, 1):  # each escape alone keeps H (the lemma)
        alone = PAIR_X.copy()
        alone[i] = after[i]
        assert coverage(PAIR, alone, PAIR_R) >= h0 - ROUND_OFF
    # Both together lower it.  H is exact (Green's theorem with true arcs) to ~1e-15 of |A|, and
    # ROUND_OFF (1e-12) is this file's wide margin for it; the fall asserted here is 1e6 times that
    # margin, so it is a fall of H, not round-off, and the measured size is pinned to 0.1 %.
    assert h1 < h0 - 1e6 * ROUND_OFF
    assert h0 - h1 == pytest.approx(fall, rel=1e-3)


@pytest.mark.parametrize("gain", [1.0, 1.5])
def test_with_the_line_search_only_the_lowest_ranked_of_the_pair_is_free_and_h_does_not_fall(gain):
    """``escape=True, line_search=True`` on the same start: the free-robot rule never frees both.

    A robot is free (covered from above, ``controllers.local_check.covered_from_above``) when its
    disc lies in the union of the discs of its neighbours of higher priority.  Each disc of the pair
    needs both other discs to cover it (neither robot 2's nor its partner's alone will do), so
    robot 0 or 1 is free exactly when it ranks below both others, and the two are never both free;
    the higher-ranked of the pair is not free: it takes turns and certifies its step against the
    discs of the robots that are not free.  Over 24 clocks (all six rankings occur), H never falls
    in the period, and in the rollout's first period (clock 0: robot 1 free) it rises by 5.89e-3.
    """
    law = VisibilityPowerController(gain=gain, escape=True, line_search=True)
    reach = view_reach(law, PAIR_DT, 1.0)
    h0 = coverage(PAIR, PAIR_X, PAIR_R)
    rankings = set()
    for clock in range(24):
        views = announced(law, local_views(PAIR, PAIR_X, PAIR_R, period=PAIR_DT, clock=clock, reach=reach))
        # ties of π go to the higher index (controllers.local_check.must_wait)
        ranking = tuple(sorted(range(3), key=lambda j: (int(priority(j, clock)), j), reverse=True))
        rankings.add(ranking)
        free = [v.index for v in views if v.free]
        assert free == ([ranking[-1]] if ranking[-1] in (0, 1) else []), (clock, ranking)
        u = np.array([law(v) for v in views])
        # the certified step stops where it would leave VP_i, so x + τ·u is in A: the kinematic step
        assert coverage(PAIR, PAIR_X + PAIR_DT * u, PAIR_R) >= h0 - ROUND_OFF, clock
    assert len(rankings) == 6
    run = rollout(PAIR, PAIR_X, PAIR_R, law, steps=1, dt=PAIR_DT)
    assert run.coverage[1] - run.coverage[0] == pytest.approx(5.893e-3, rel=1e-3)
