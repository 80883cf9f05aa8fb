"""The opt-in step check of the paper's law, on local data only (``line_search=True``, ``controllers.local_check``).

Theorem 1 makes H non-decreasing for the continuous law (eq. 32); a law sampled every control
period can step over a kink of H.  The check certifies robot i's step from its view alone (a lower
bound of its contribution after the step, from VP_i), and the robots take turns so that their
certified gains add up.  The oracles are the map: the global H of ``sim.geometry.union.coverage``
with the true visibility at the new positions, and for ΔH_i brute-force visibility polygons
(``tests/support/oracle.py``) with shapely unions and closed-form disc-polygon areas.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest
import shapely

import controllers
from controllers.base import local_view, local_views, view_reach
from controllers.local_check import priority, round_off, step_cap
from controllers.rollout import rollout
from controllers.visibility_power import VisibilityPowerController
from sim.experiments.scenario import parse_scenario
from sim.geometry.environment import Environment
from sim.geometry.union import coverage, effective_radii, gaussian_mixture
from tests.support.catalogue import environment
from tests.support.map_step import local_step_gain
from tests.support.oracle import circle_polygon_area
from tests.support.oracle import visibility_polygon as oracle_vp
from tests.support.robots import random_configuration

# Study 5 of the paper as reconstructed in assets/ (copied here so that edits of the bundled
# scenario do not change what this file tests): two unlimited-range robots in the lower corridor;
# the wall from (0, 1.05) to (2.3, 1.05) is the partition whose top face robot 2 crosses at y = 1.05.
STUDY5 = Environment(
    [
        (0.0, 0.0),
        (3.0, 0.0),
        (3.0, 2.0),
        (2.92, 2.0),
        (2.92, 2.6),
        (2.8, 2.6),
        (2.8, 2.0),
        (0.0, 2.0),
        (0.0, 1.05),
        (2.3, 1.05),
        (2.3, 0.95),
        (0.6, 0.95),
        (0.6, 0.55),
        (0.0, 0.55),
    ],
    name="study5",
)
STUDY5_X = [(0.3, 0.3), (1.2, 0.5)]
STUDY5_R = [math.inf, math.inf]
# the bundled study-5 law: 10 / |A| per second on the covered area's gradient
STUDY5_LAW = dict(gain=10.0 / STUDY5.area, max_speed=0.3, max_turn_rate=1.0, escape=False)

# H is a Green's-theorem sum of O(100) terms with coordinates O(3): its round-off is ~1e-15; 1e-12
# leaves a wide margin yet is 1e-7 of the drops the plain law makes in the same runs.
ROUND_OFF = 1e-12


def _drops(h) -> np.ndarray:
    return -np.diff(np.asarray(h))


def _law(**kw) -> VisibilityPowerController:
    return VisibilityPowerController(**(STUDY5_LAW | kw))


def _views(env, x, r, law, dt=0.1, clock=0):
    reach = view_reach(law, dt, float(effective_radii(env, r).max()))
    return local_views(env, x, r, period=dt, clock=clock, reach=reach)


# -- (a) study 5: the kink at y = 1.05 ---------------------------------------------------------------


def test_study5_rollout_is_monotone_with_line_search_and_not_without():
    dt, steps = 0.1, 300  # 30 s as in the scenario
    plain = rollout(STUDY5, STUDY5_X, STUDY5_R, _law(), steps=steps, dt=dt)
    checked = rollout(STUDY5, STUDY5_X, STUDY5_R, _law(line_search=True), steps=steps, dt=dt)
    # the failure the check exists for: measured 1.25e-2 (robot 2 overshooting the kink at y = 1.05)
    assert _drops(plain.coverage).max() > 1e-3
    # measured: H never falls (the largest change down is 0)
    assert _drops(checked.coverage).max() <= ROUND_OFF
    # Without the map a robot cannot count what a move would show behind a frontier, and here
    # every way up also hides floor the other robot cannot see: the certified law stops at
    # 92.4 % (the plain law reaches 100 %, through falls of H).
    assert checked.coverage[-1] >= 0.92


def test_study5_world_is_monotone_with_line_search_and_not_without():
    from sim.world.loop import World, WorldConfig  # here: the other tests need no MuJoCo

    config = WorldConfig(sim_dt=0.005, ctrl_dt=0.05)
    plain = World(STUDY5, STUDY5_X, STUDY5_R, _law(), config=config).run(30.0)
    checked = World(STUDY5, STUDY5_X, STUDY5_R, _law(line_search=True), config=config).run(30.0)
    assert _drops(plain.coverage).max() > 1e-3  # measured 1.2e-2
    # The world moves each robot at u from the start of the period and the check keeps robot
    # bodies off the walls, so the certified step is the step taken: measured, H never falls.
    assert _drops(checked.coverage).max() <= ROUND_OFF
    assert checked.coverage[-1] >= 0.92  # measured 0.924, as in the rollout


def test_study5_below_the_kink_the_full_step_is_refused():
    """Just below y = 1.05 the full step overshoots the kink: the law takes a certified step instead."""
    plain = _law()
    checked = _law(line_search=True, take_turns=False)
    # robot 2 at 0.0005 below the partition's top face, moving up at 0.3 with τ = 0.1
    view = _views(STUDY5, [(0.4704, 0.1796), (2.915, 1.0495)], STUDY5_R, checked)[1]
    u = plain(view)
    assert local_step_gain(STUDY5, view, view.position + 0.1 * u) < 0  # the full step lowers H (map)
    v = checked(view)
    assert not np.array_equal(v, u) and np.any(v)
    assert local_step_gain(STUDY5, view, view.position + 0.1 * v) >= 0  # measured +3.8e-4


def test_the_certified_step_needs_no_map():
    """The law has no map to read: its only input is the view (Remark 3, Assumption 2)."""
    fields = {f.name for f in dataclasses.fields(VisibilityPowerController)}
    assert "env" not in fields
    with pytest.raises(ValueError, match="unknown parameter 'env'"):
        controllers.make("visibility-power", {"line_search": True, "env": STUDY5})


# -- ΔH_i against independent geometry ----------------------------------------------------------------


@pytest.mark.parametrize("y", [1.03, 1.0495, 1.06])
def test_local_step_gain_matches_polygon_unions_for_unlimited_sensors(y):
    """Unlimited sensors: C_i = VP_i, so ΔH_i = (|VP_i(new) ∪ VP_1| − |VP_i(old) ∪ VP_1|) / |A|."""
    x = [(0.4704, 0.1796), (2.915, y)]
    view = local_views(STUDY5, x, STUDY5_R)[1]
    target = np.array([2.915 + 0.001, y + 0.012])
    other = oracle_vp(STUDY5, x[0])[0]
    before = shapely.union(oracle_vp(STUDY5, x[1])[0], other).area
    after = shapely.union(oracle_vp(STUDY5, target)[0], other).area
    # polygon areas of O(1) with shapely's overlay: ~1e-15 round-off; 1e-12 is a safe margin
    assert local_step_gain(STUDY5, view, target) == pytest.approx((after - before) / STUDY5.area, abs=1e-12)


def test_local_step_gain_matches_closed_form_disc_areas_for_one_robot():
    """One robot with a finite radius near the L's reflex corner: ΔH = Δ|VP ∩ B| / |A| (true arcs)."""
    env = environment("L")
    x, target, r = np.array([0.75, 0.375]), np.array([0.69, 0.43]), 0.3
    view = local_view(env, [x], [r], 0)
    expected = (
        circle_polygon_area(oracle_vp(env, target)[0], target, r)
        - circle_polygon_area(oracle_vp(env, x)[0], x, r)
    ) / env.area
    assert expected != 0  # the reflex corner (0.5, 0.5) is in range: the move changes what it sees
    # closed-form areas on both sides; 1e-12 covers the round-off of two O(1) sums
    assert local_step_gain(env, view, target) == pytest.approx(expected, abs=1e-12)


# -- (b) the guarantee on catalogue environments --------------------------------------------------------


def _lowering_moves(env, run, r) -> tuple[int, int]:
    """(moves that lowered the global H, moves checked): robot i's move alone, all others held fixed."""
    lowering = checked = 0
    for k in range(len(run.coverage) - 1):
        now, nxt = run.positions[k], run.positions[k + 1]
        for i in np.flatnonzero(np.any(now != nxt, axis=1)):
            alone = now.copy()
            alone[i] = nxt[i]
            checked += 1
            lowering += coverage(env, alone, r) < run.coverage[k] - ROUND_OFF
    return lowering, checked


def _conflicting_movers(run, r, cap) -> int:
    """Pairs of robots that moved in the same period although their discs could meet (turn-taking's rule)."""
    bad = 0
    for k in range(len(run.coverage) - 1):
        now, nxt = run.positions[k], run.positions[k + 1]
        step = np.hypot(*(nxt - now).T)
        movers = np.flatnonzero(step > 0)
        for a in movers:
            for b in movers[movers > a]:
                # both steps at most the cap; the rule keeps them r_a + r_b + S_a + S_b apart
                bad += np.hypot(*(now[a] - now[b])) < r[a] + r[b] + cap(r[a]) + cap(r[b])
    return bad


@pytest.mark.parametrize("name", ["square", "L", "comb", "spiral", "collinear"])
def test_catalogue_rollouts_with_line_search(name):
    """An aggressive sampled law (gain 10 / |A|, τ = 0.1, no turn-rate cap) with and without the check.

    Measured over the 5 rooms x 100 steps: the plain law drops H by up to 6e-2; with the check H
    never falls, no single move lowers H (by the map), and no two robots whose discs could meet
    move in the same period.
    """
    env = environment(name)
    x, r = random_configuration(env, np.random.default_rng(2015), n_max=6)
    r = effective_radii(env, r)
    kw = dict(gain=10.0 / env.area, max_speed=0.3, max_turn_rate=math.inf, escape=False)
    dt, steps = 0.1, 100
    plain = rollout(env, x, r, VisibilityPowerController(**kw), steps=steps, dt=dt)
    law = VisibilityPowerController(**kw, line_search=True)
    run = rollout(env, x, r, law, steps=steps, dt=dt)
    assert _drops(plain.coverage).max() > 1e-4  # the law without the check does fall here
    # the oracle can fail: without the check, single moves do lower H
    assert _lowering_moves(env, plain, r)[0] > 0
    lowering, checked = _lowering_moves(env, run, r)
    assert lowering == 0
    assert checked > 40  # the loop did check something (robots take turns: fewer moves)
    assert _conflicting_movers(run, r, lambda ri: step_cap(dt, 0.3, law.max_step, ri)) == 0
    assert _drops(run.coverage).max() <= len(x) * ROUND_OFF
    assert run.coverage[-1] > run.coverage[0]


def test_without_turns_simultaneous_certified_moves_can_lower_h():
    """Each robot's move alone is certified, yet two neighbours moving at once double-count."""
    env = environment("L")
    x, r = random_configuration(env, np.random.default_rng(2015), n_max=6)
    r = effective_radii(env, r)
    law = VisibilityPowerController(
        gain=10.0 / env.area,
        max_speed=0.3,
        max_turn_rate=math.inf,
        escape=False,
        line_search=True,
        take_turns=False,
    )
    run = rollout(env, x, r, law, steps=100, dt=0.1)
    assert _lowering_moves(env, run, r)[0] == 0  # every single move is sound
    assert _drops(run.coverage).max() > 1e-6  # measured 8.9e-4: the joint step is not


def test_line_search_with_a_density():
    """With φ a Gaussian mixture each robot's accepted move does not lower the φ-weighted H."""
    env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    phi = gaussian_mixture(env, [(1.5, 0.5), (0.5, 1.5)], [0.3, 0.3])
    x, r = np.array([(0.3, 0.3), (0.6, 0.4), (0.4, 0.7)]), np.array([0.35, 0.3, 0.4])
    law = VisibilityPowerController(
        gain=10.0 / env.area, max_speed=0.3, max_turn_rate=math.inf, line_search=True, escape=False
    )
    run = rollout(env, x, r, law, steps=25, dt=0.1, density=phi)
    assert run.coverage[-1] > run.coverage[0]
    for k in range(25):
        now, nxt = run.positions[k], run.positions[k + 1]
        for i in np.flatnonzero(np.any(now != nxt, axis=1)):
            alone = now.copy()
            alone[i] = nxt[i]
            # quadrature of φ along exact pieces: ~1e-13 relative (sim.geometry.union); 1e-10 is a margin
            assert coverage(env, alone, r, phi) >= run.coverage[k] - 1e-10, (k, i)


# -- (c) turn-taking -------------------------------------------------------------------------------------


def test_of_two_robots_that_could_meet_exactly_one_moves():
    env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    law = VisibilityPowerController(gain=1.0 / env.area, max_speed=0.5, line_search=True, escape=False)
    x, r = [(1.7, 2.0), (2.3, 2.0)], [0.5, 0.5]
    for clock in range(20):
        views = _views(env, x, r, law, dt=0.05, clock=clock)
        moving = [bool(np.any(law(v))) for v in views]
        assert sum(moving) == 1
        # the one with the higher priority π(i, clock)
        assert moving.index(True) == int(np.argmax([priority(i, clock) for i in (0, 1)]))


def test_robots_far_apart_move_together():
    env = Environment([(0, 0), (8, 0), (8, 4), (0, 4)])
    law = VisibilityPowerController(gain=1.0 / env.area, max_speed=0.5, line_search=True, escape=False)
    x, r = [(0.5, 2.0), (7.5, 2.0)], [0.8, 0.8]  # 7 apart: far beyond 0.8 + 0.8 + 2 steps
    views = _views(env, x, r, law, dt=0.05)
    plain = VisibilityPowerController(gain=1.0 / env.area, max_speed=0.5, escape=False)
    for v in views:
        u = plain(v)
        assert np.hypot(*u) > 1e-3  # each is pushed off its wall
        assert np.array_equal(law(v), u)  # far from any kink: the plain law, bit for bit


def test_an_idle_neighbour_does_not_make_anyone_wait():
    """A disc inside another's contributes nothing, so (escape off) it will not move: no need to wait for it."""
    env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    law = VisibilityPowerController(gain=1.0 / env.area, max_speed=0.5, line_search=True, escape=False)
    x, r = [(0.6, 2.0), (0.7, 2.0)], [1.0, 0.3]  # robot 1 nested in robot 0's disc, cut by x = 0
    for clock in range(20):
        views = _views(env, x, r, law, dt=0.05, clock=clock)
        assert np.any(law(views[0]))  # robot 0 moves whatever the priorities say
        assert not np.any(law(views[1]))  # robot 1 has nothing to move for


# -- (d) far from kinks the check changes nothing -----------------------------------------------------


def test_convex_room_far_from_kinks_gives_the_plain_law_exactly():
    env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    # three overlapping discs well inside the room: smooth H, every robot pushed by its lens arcs
    x, r = np.array([(1.6, 1.9), (2.4, 2.0), (2.0, 2.6)]), np.array([0.6, 0.7, 0.5])
    plain = VisibilityPowerController(gain=1.0 / env.area, max_speed=0.5, escape=False)
    checked = dataclasses.replace(plain, line_search=True, take_turns=False)
    run = rollout(env, x, r, plain, steps=20, dt=0.05)
    for pos in run.positions:
        for view in _views(env, pos, r, checked, dt=0.05):
            u = plain(view)
            assert np.hypot(*u) > 1e-3  # a real step, not a round-off gradient
            assert np.array_equal(checked(view), u)  # bit for bit: no halving, no rescaling


def test_default_is_the_plain_law_bit_for_bit():
    env = environment("comb")
    x, r = random_configuration(env, np.random.default_rng(7), n_max=6)
    for view, timed in zip(local_views(env, x, r), local_views(env, x, r, period=0.05), strict=True):
        u = VisibilityPowerController(escape=False)(view)
        assert np.array_equal(VisibilityPowerController(escape=False)(timed), u)


def test_scenario_passes_the_parameters_and_no_map(tmp_path):
    (tmp_path / "room.json").write_text('{"name": "room", "outer": [[0, 0], [1, 0], [1, 1], [0, 1]]}')
    (tmp_path / "s.toml").write_text(
        textwrap.dedent(
            """
            name = "s"
            environment = "room.json"
            [robots]
            positions = [[0.3, 0.3], [0.7, 0.6]]
            radii = [0.3, 0.3]
            [controller]
            kind = "visibility-power"
            [controller.params]
            line_search = true
            max_halvings = 4
            take_turns = false
            max_step = 0.1
            [run]
            duration = 1.0
            """
        )
    )
    s = parse_scenario(tmp_path / "s.toml")
    law = s.controller.make(s.env)
    assert (law.line_search, law.max_halvings, law.take_turns, law.max_step) == (True, 4, False, 0.1)


# -- (e) the neighbour set and bad input --------------------------------------------------------------


def test_communication_reach_is_one_step_of_each():
    law = VisibilityPowerController(max_speed=0.3, line_search=True)
    assert law.communication_reach(0.1, 0.5) == pytest.approx(2 * 0.03)  # two steps τ·max_speed
    assert dataclasses.replace(law, take_turns=False).communication_reach(0.1, 0.5) == pytest.approx(0.03)
    # no speed limit: the step is at most max_step·r (here 0.25 · R_max)
    free = dataclasses.replace(law, max_speed=math.inf)
    assert free.communication_reach(0.1, 0.5) == pytest.approx(2 * 0.25 * 0.5)
    assert VisibilityPowerController().communication_reach(0.1, 0.5) == 0.0


def test_the_view_holds_every_robot_one_step_of_each_can_bring_into_reach():
    env = Environment([(0, 0), (8, 0), (8, 4), (0, 4)])
    law = VisibilityPowerController(max_speed=0.3, line_search=True)
    x, r = [(2.0, 2.0), (3.03, 2.0)], [0.5, 0.5]  # 1.03 apart: beyond r_0 + R_max, within two steps
    assert local_views(env, x, r)[0].neighbour_ids == ()
    assert _views(env, x, r, law)[0].neighbour_ids == (1,)


def test_missing_period_clock_or_reach_names_the_robot():
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    law = VisibilityPowerController(line_search=True, max_speed=0.2)  # two steps of 0.05 · 0.2
    x, r = [(0.5, 0.5), (1.5, 1.5)], [0.4, 0.4]
    with pytest.raises(ValueError, match=r"robot 0: .*needs the control period.*period=None"):
        law(local_views(env, x, r)[0])
    with pytest.raises(ValueError, match=r"robot 1: .*needs the shared clock.*clock=None"):
        law(local_views(env, x, r, period=0.05)[1])
    with pytest.raises(
        ValueError, match=r"robot 0: .*needs to hear 0\.02\d* beyond r_i \+ R_max.*reaches 0\.0"
    ):
        law(local_views(env, x, r, period=0.05, clock=0)[0])


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"line_search": "yes"}, "line_search must be true or false, got 'yes'"),
        ({"slide": 1}, "slide must be true or false, got 1"),
        ({"escape": None}, "escape must be true or false, got None"),
        ({"take_turns": "no"}, "take_turns must be true or false, got 'no'"),
        ({"max_halvings": -1}, "max_halvings must be between 0 and 60, got -1"),
        ({"max_halvings": 61}, "max_halvings must be between 0 and 60, got 61"),
        ({"max_halvings": 2.5}, "max_halvings must be a whole number, got 2.5"),
        ({"max_halvings": True}, "max_halvings must be a whole number, got True"),
        ({"max_step": 0.0}, r"max_step must be in \(0, 1\] \(of r_i\), got 0.0"),
        ({"max_step": "0.1"}, "max_step must be a number, got '0.1'"),
    ],
)
def test_bad_parameters(kw, message):
    with pytest.raises(ValueError, match=message):
        VisibilityPowerController(**kw)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("period", 0.0, "period must be"),
        ("period", math.nan, "period must be"),
        ("period", "0.05", "period must be"),
        ("clock", -1, "clock must be a whole number >= 0"),
        ("clock", 1.5, "clock must be a whole number >= 0"),
        ("reach", -0.1, "reach must be a finite length >= 0"),
        ("reach", math.inf, "reach must be a finite length >= 0"),
        ("clearance", -1.0, "clearance must be a finite length >= 0"),
    ],
)
def test_bad_view_settings(key, value, message):
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    with pytest.raises(ValueError, match=f"local view: {message}"):
        local_view(env, [(0.5, 0.5)], [0.4], 0, **{key: value})
    with pytest.raises(ValueError, match=f"local view: {message}"):
        local_views(env, [(0.5, 0.5)], [0.4], **{key: value})


def test_step_target_outside_is_refused():
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    view = local_view(env, [(0.5, 0.5)], [0.4], 0)
    with pytest.raises(ValueError, match=r"robot 0: step target"):
        local_step_gain(env, view, (2.5, 0.5))


def test_round_off_scale():
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    view = local_view(env, [(0.5, 0.5)], [0.4], 0)
    # 1e-13 · diam² / |A| with diam = 2√2, |A| = 4: 2e-13 of |A|
    assert round_off(view) == pytest.approx(1e-13 * 8 / 4)
