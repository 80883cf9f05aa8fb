"""The opt-in step check of the paper's law (``VisibilityPowerController(line_search=True)``).

Theorem 1 makes H non-decreasing for the continuous law (eq. 32); a law sampled every control
period can step over a kink of H.  The line search halves robot i's step until its own exact local
objective does not fall (neighbours held fixed).  The oracles here are the global H of
``sim.geometry.union.coverage`` over all robots, and for ΔH_i itself brute-force visibility polygons
(``tests/oracle.py``) with shapely polygon unions and closed-form disc-polygon areas.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest
import shapely

from controllers.base import local_view, local_views
from controllers.rollout import rollout
from controllers.visibility_power import VisibilityPowerController, local_step_gain
from sim.experiments.scenario import parse_scenario
from sim.geometry.environment import Environment
from sim.geometry.union import coverage, gaussian_mixture
from sim.world.loop import World, WorldConfig
from tests.support.catalogue import environment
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
STUDY5_LAW = dict(gain=10.0 / STUDY5.area, max_speed=0.3, max_turn_rate=1.0)

# H is a Green's-theorem sum of O(100) terms with coordinates O(3): its round-off is ~1e-15; 1e-12
# leaves a wide margin yet is 1e-7 of the drops the plain law makes in the same runs.
ROUND_OFF = 1e-12


def _drops(h) -> np.ndarray:
    return -np.diff(np.asarray(h))


def _law(env, **kw) -> VisibilityPowerController:
    return VisibilityPowerController(**(STUDY5_LAW | kw), env=env)


# -- (a) study 5: the kink at y = 1.05 ---------------------------------------------------------------


def test_study5_rollout_is_monotone_with_line_search_and_not_without():
    dt, steps = 0.1, 300  # 30 s as in the scenario
    plain = rollout(STUDY5, STUDY5_X, STUDY5_R, _law(STUDY5), steps=steps, dt=dt)
    checked = rollout(STUDY5, STUDY5_X, STUDY5_R, _law(STUDY5, line_search=True), steps=steps, dt=dt)
    # the failure the check exists for: measured 1.25e-2 (robot 2 overshooting the kink at y = 1.05)
    assert _drops(plain.coverage).max() > 1e-3
    # two unlimited robots: each is the other's neighbour, so ΔH_i is exact; measured: H never falls
    assert _drops(checked.coverage).max() <= ROUND_OFF
    assert checked.coverage[-1] >= 0.995  # measured 1.0 (reached at t ≈ 10.6 s)


def test_study5_world_is_monotone_with_line_search_and_not_without():
    config = WorldConfig(sim_dt=0.005, ctrl_dt=0.05)
    plain = World(STUDY5, STUDY5_X, STUDY5_R, _law(STUDY5), config=config).run(30.0)
    checked = World(STUDY5, STUDY5_X, STUDY5_R, _law(STUDY5, line_search=True), config=config).run(30.0)
    assert _drops(plain.coverage).max() > 1e-3  # measured 5.6e-3 (5 drops above 1e-4)
    # The check predicts the kinematic step x + τu; MuJoCo's velocity actuators realise it only
    # approximately, so no round-off bound holds here.  Measured: no drop at all; 1e-4 is the
    # required bound (as for Theorem 1), 50 times below the plain law's drop.
    assert _drops(checked.coverage).max() < 1e-4
    assert checked.coverage[-1] >= 0.995  # measured 1.0


def test_study5_halves_the_step_that_crosses_the_kink():
    """Just below y = 1.05 the full step overshoots the kink: the returned u is exactly half of the law's."""
    plain = _law(STUDY5)
    checked = _law(STUDY5, line_search=True)
    # robot 2 at 0.0005 below the partition's top face, moving up at 0.3 with τ = 0.1
    view = local_views(STUDY5, [(0.4704, 0.1796), (2.915, 1.0495)], STUDY5_R, period=0.1)[1]
    u = plain(view)
    assert local_step_gain(STUDY5, view, view.position + 0.1 * u) < 0  # the full step lowers H
    assert np.array_equal(checked(view), 0.5 * u)
    assert local_step_gain(STUDY5, view, view.position + 0.05 * u) >= 0
    # with no halving (and no slide) allowed the robot waits
    strict = dataclasses.replace(checked, max_halvings=0, slide=False)
    assert np.array_equal(strict(view), np.zeros(2))


def test_a_robot_on_the_kink_slides_along_it():
    """0.1 µm below y = 1.05 every step up, down to 1/256 of it, crosses the kink into falling H.

    Without the slide the robot would stop for good; with it, it moves along the kink line y = 1.05
    (the gradient jumps across it in y only) and H rises, by the oracle's polygon unions.
    """
    x = [(0.4704, 0.1796), (2.915, 1.05 - 1e-7)]
    view = local_views(STUDY5, x, STUDY5_R, period=0.1)[1]
    assert np.array_equal(_law(STUDY5, line_search=True, slide=False)(view), np.zeros(2))
    u = _law(STUDY5, line_search=True)(view)
    assert u[0] > 0.01 and abs(u[1]) < 1e-5 * u[0]  # along the kink: |u_y| / u_x measured 7e-6
    other = oracle_vp(STUDY5, x[0])[0]
    before = shapely.union(oracle_vp(STUDY5, x[1])[0], other).area
    after = shapely.union(oracle_vp(STUDY5, np.add(x[1], 0.1 * u))[0], other).area
    assert after - before > 1e-6  # measured 1.3e-5 |A|; shapely's round-off is ~1e-15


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


# -- (b) the per-robot guarantee on catalogue environments -------------------------------------------


def _hidden(now, nxt, r, i) -> bool:
    """Whether robot i's disc after the move meets the disc of a robot outside its B_c^i (eq. 12)."""
    d_old = np.hypot(*(now - now[i]).T)
    d_new = np.hypot(*(now - nxt[i]).T)
    return bool(np.any((d_new < r[i] + r) & (d_old > r[i] + r.max())))


def _lowering_moves(env, run, r) -> tuple[int, int]:
    """(moves that lowered the global H, moves checked): robot i's move alone, all others held fixed.

    Moves whose new disc meets a robot outside B_c^i are skipped: they are outside the check's
    assumption (module notes of controllers.visibility_power).
    """
    lowering = checked = 0
    for k in range(len(run.coverage) - 1):
        now, nxt = run.positions[k], run.positions[k + 1]
        for i in np.flatnonzero(np.any(now != nxt, axis=1)):
            if _hidden(now, nxt, r, i):
                continue
            alone = now.copy()
            alone[i] = nxt[i]
            checked += 1
            lowering += coverage(env, alone, r) < run.coverage[k] - ROUND_OFF
    return lowering, checked


@pytest.mark.parametrize("name", ["square", "L", "comb", "spiral", "collinear"])
def test_catalogue_rollouts_with_line_search(name):
    """An aggressive sampled law (gain 10 / |A|, τ = 0.1, no turn-rate cap) with and without the check.

    The check guarantees, per robot, that its own move alone (the others held fixed) does not lower
    the global H, provided every disc its new disc meets belongs to a robot of B_c^i.  Simultaneous
    moves can still interact (two robots claiming the same uncovered area): the joint step is not
    guaranteed.  Measured over 9 catalogue rooms x 100 steps: the plain law drops H by up to 6e-2;
    with the check the joint drop is at most 2e-4 (L, 39 drops) and nil in 6 rooms; of 3752 moves,
    39 met a robot outside B_c^i (31 in comb, where the largest disc sits tangent to robot 4's, on
    the edge of B_c^4), and those lowered H by up to 6e-6; no other move lowered H by more than 3e-16.
    """
    env = environment(name)
    x, r = random_configuration(env, np.random.default_rng(2015), n_max=6)
    kw = dict(gain=10.0 / env.area, max_speed=0.3, max_turn_rate=math.inf)
    dt, steps = 0.1, 100
    plain = rollout(env, x, r, VisibilityPowerController(**kw), steps=steps, dt=dt)
    law = VisibilityPowerController(**kw, line_search=True, env=env)
    run = rollout(env, x, r, law, steps=steps, dt=dt)
    assert _drops(plain.coverage).max() > 1e-4  # the law without the check does fall here
    # the oracle can fail: without the check, single moves do lower H (measured 31-137 per room)
    assert _lowering_moves(env, plain, r)[0] > 0
    lowering, checked = _lowering_moves(env, run, r)
    assert lowering == 0
    assert checked > 250  # measured 314-492 moves per room: the loop did check something
    assert run.coverage[-1] > run.coverage[0]


def test_line_search_with_a_density():
    """With φ a Gaussian mixture each robot's accepted move does not lower the φ-weighted H."""
    env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    phi = gaussian_mixture(env, [(1.5, 0.5), (0.5, 1.5)], [0.3, 0.3])
    x, r = np.array([(0.3, 0.3), (0.6, 0.4), (0.4, 0.7)]), np.array([0.35, 0.3, 0.4])
    law = VisibilityPowerController(
        gain=10.0 / env.area, max_speed=0.3, max_turn_rate=math.inf, line_search=True, env=env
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


# -- (d) far from kinks the check changes nothing -----------------------------------------------------


def test_convex_room_far_from_kinks_gives_the_plain_law_exactly():
    env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    # three overlapping discs well inside the room: smooth H, every robot pushed by its lens arcs
    x, r = np.array([(1.6, 1.9), (2.4, 2.0), (2.0, 2.6)]), np.array([0.6, 0.7, 0.5])
    plain = VisibilityPowerController(gain=1.0 / env.area, max_speed=0.5)
    checked = dataclasses.replace(plain, line_search=True, env=env)
    run = rollout(env, x, r, plain, steps=20, dt=0.05)
    for pos in run.positions:
        for view in local_views(env, pos, r, period=0.05):
            u = plain(view)
            assert np.hypot(*u) > 1e-3  # a real step, not a round-off gradient
            assert np.array_equal(checked(view), u)  # bit for bit: no halving, no rescaling


def test_default_is_the_plain_law_bit_for_bit():
    env = environment("comb")
    x, r = random_configuration(env, np.random.default_rng(7), n_max=6)
    with_map = VisibilityPowerController(env=env)  # line_search off: the map is not used
    for view, timed in zip(local_views(env, x, r), local_views(env, x, r, period=0.05), strict=True):
        u = VisibilityPowerController()(view)
        assert np.array_equal(with_map(timed), u)


def test_scenario_hands_the_map_to_the_law(tmp_path):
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
            [run]
            duration = 1.0
            """
        )
    )
    s = parse_scenario(tmp_path / "s.toml")
    law = s.controller.make(s.env)
    assert (law.line_search, law.max_halvings, law.env) == (True, 4, s.env)


# -- (c) bad input -------------------------------------------------------------------------------------


def test_missing_map_names_the_robot():
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    views = local_views(env, [(0.5, 0.5), (1.5, 1.5)], [0.4, 0.4], period=0.05)
    with pytest.raises(ValueError, match=r"robot 1: .*line_search=True\) has no map"):
        VisibilityPowerController(line_search=True)(views[1])


def test_missing_period_names_the_robot():
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    views = local_views(env, [(0.5, 0.5), (1.5, 1.5)], [0.4, 0.4])
    with pytest.raises(ValueError, match=r"robot 0: .*needs the control period.*period=None"):
        VisibilityPowerController(line_search=True, env=env)(views[0])


def test_view_of_another_environment_is_refused():
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    other = Environment([(0, 0), (3, 0), (3, 3), (0, 3)], name="other")
    view = local_view(env, [(0.5, 0.5)], [0.4], 0, period=0.05)
    with pytest.raises(
        ValueError, match=r"robot 0: the line search's map 'other' has area 9\.0.*\|A\| = 4\.0"
    ):
        VisibilityPowerController(line_search=True, env=other)(view)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"line_search": "yes"}, "line_search must be true or false, got 'yes'"),
        ({"slide": 1}, "slide must be true or false, got 1"),
        ({"max_halvings": -1}, "max_halvings must be between 0 and 60, got -1"),
        ({"max_halvings": 61}, "max_halvings must be between 0 and 60, got 61"),
        ({"max_halvings": 2.5}, "max_halvings must be a whole number, got 2.5"),
        ({"max_halvings": True}, "max_halvings must be a whole number, got True"),
        ({"env": "room.json"}, "env must be a sim.geometry.environment.Environment or None, got str"),
    ],
)
def test_bad_parameters(kw, message):
    with pytest.raises(ValueError, match=message):
        VisibilityPowerController(**kw)


@pytest.mark.parametrize("period", [0.0, -0.05, math.inf, math.nan, "0.05", True])
def test_bad_period(period):
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    with pytest.raises(ValueError, match="local view: period must be"):
        local_view(env, [(0.5, 0.5)], [0.4], 0, period=period)
    with pytest.raises(ValueError, match="local view: period must be"):
        local_views(env, [(0.5, 0.5)], [0.4], period=period)


def test_step_target_outside_is_refused():
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    view = local_view(env, [(0.5, 0.5)], [0.4], 0)
    with pytest.raises(ValueError, match=r"robot 0: step target"):
        local_step_gain(env, view, (2.5, 0.5))
