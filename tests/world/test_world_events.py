"""Robot failures and arrivals (controllers/events.py) in the MuJoCo world and the kinematic rollout.

H is checked against an oracle that shares nothing with sim.geometry.union: the shapely area of the
union of VP_i ∩ B_i over the robots that are still in play, each disc a 1024-gon.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import controllers
from controllers.events import RobotEvent, Schedule
from controllers.rollout import rollout
from sim.errors import InvalidParameter
from sim.geometry import Environment
from sim.geometry.visibility import visibility
from sim.world import Recording, World

L_ROOM = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], name="L")
STARTS = [(0.3, 0.3), (0.55, 0.35), (0.35, 0.6), (1.5, 0.5)]
RADII = [0.5, 0.6, 0.7, 0.4]
DISC_SIDES = 1024
ORACLE_TOL = 1e-4
"""A 1024-gon inscribed in a disc misses 2π³/(3·1024²) ≈ 2e-5 of its area; four discs of radius < 0.7 in an
area of 3 stay below 1e-4 of |A|."""


def oracle_h(env, x, r) -> float:
    """Covered fraction of A by the union of VP_i ∩ B_i, by shapely (the uniform density)."""
    pieces = []
    for p, ri in zip(x, r, strict=True):
        vp = visibility(env, p).polygon
        disc = shapely.Point(p).buffer(ri, quad_segs=DISC_SIDES // 4) if math.isfinite(ri) else vp
        pieces.append(vp.intersection(disc))
    return shapely.union_all(pieces).area / env.area if pieces else 0.0


class Spy:
    """The paper's law, noting every view it is asked about: (time step, index, neighbour ids)."""

    def __init__(self):
        self.law = controllers.make("visibility-power")
        self.seen = []
        self.step = 0

    def __call__(self, view):
        self.seen.append((view.index, view.neighbour_ids))
        return self.law(view)


def test_a_failed_robot_stops_and_its_disc_leaves_h():
    spy = Spy()
    world = World(L_ROOM, STARTS, RADII, spy, events=(RobotEvent(0.25, 1, "fail"),))
    rec = world.run(1.0)
    k = int(np.searchsorted(rec.times, 0.25 - 1e-9))  # the first record at or after the failure
    assert rec.alive[:k, 1].all() and not rec.alive[k:, 1].any()
    assert np.all(rec.positions[k:, 1] == rec.positions[k, 1])  # stopped, exactly
    assert not np.all(rec.positions[k:, 0] == rec.positions[k, 0])  # the others still move
    (e,) = rec.events
    assert e.robot == 1 and e.coverage_after < e.coverage_before
    for j in (k - 1, k, len(rec.times) - 1):
        live = np.flatnonzero(rec.alive[j])
        assert rec.coverage[j] == pytest.approx(
            oracle_h(L_ROOM, rec.positions[j][live], np.array(RADII)[live]), abs=ORACLE_TOL
        )
    # the fall is the failed robot's disc: H just after = the oracle without robot 1, at the same positions
    assert e.coverage_after == pytest.approx(rec.coverage[k], abs=0)
    # robot 1 is in no view after its failure, and has none
    n_before = 4 * round(0.25 / world.config.ctrl_dt)
    after = spy.seen[n_before:]
    assert after and all(i != 1 and 1 not in nb for i, nb in after)
    assert all(rec.cell_areas[j, 1] == 0 and rec.neighbours[j][1] == () for j in range(k, len(rec.times)))
    assert all(1 not in nb for j in range(k, len(rec.times)) for nb in rec.neighbours[j])


def test_a_joined_robot_appears_at_its_position_and_then_moves():
    join = RobotEvent(0.4, 4, "join", (1.2, 0.3), 0.3)
    rec = World(L_ROOM, STARTS, RADII, controllers.make("visibility-power"), events=(join,)).run(1.0)
    k = int(np.searchsorted(rec.times, 0.4 - 1e-9))
    assert rec.positions.shape[1] == 5 and rec.radii[4] == 0.3
    assert not rec.alive[:k, 4].any() and rec.alive[k:, 4].all()
    assert np.all(rec.positions[: k + 1, 4] == (1.2, 0.3))
    assert np.hypot(*(rec.positions[-1, 4] - (1.2, 0.3))) > 0.01  # it runs the law
    assert rec.events[0].coverage_after > rec.events[0].coverage_before
    live = np.flatnonzero(rec.alive[-1])
    assert rec.coverage[-1] == pytest.approx(
        oracle_h(L_ROOM, rec.positions[-1][live], rec.radii[live]), abs=ORACLE_TOL
    )


def test_events_at_the_start_and_at_the_end_show_in_the_first_and_last_records():
    ev = (RobotEvent(0.0, 0, "fail"), RobotEvent(0.0, 4, "join", (1.2, 0.3), 0.3), RobotEvent(0.5, 2, "fail"))
    rec = World(L_ROOM, STARTS, RADII, controllers.make("visibility-power"), events=ev).run(0.5)
    assert rec.alive[0].tolist() == [False, True, True, True, True]
    assert rec.alive[-2, 2] and not rec.alive[-1, 2]
    assert [e.fired_at for e in rec.events] == pytest.approx([0.0, 0.0, 0.5])
    live = [1, 2, 3, 4]
    x0, r = np.array([*STARTS, (1.2, 0.3)]), np.array([*RADII, 0.3])
    assert rec.coverage[0] == pytest.approx(oracle_h(L_ROOM, x0[live], r[live]), abs=ORACLE_TOL)
    assert rec.coverage[-1] < rec.coverage[-2]
    assert np.any(rec.positions[-1, 4] != (1.2, 0.3))  # the robot that joined at t = 0 moves from the start


def test_failing_every_robot_leaves_nothing_covered_and_nothing_moving():
    ev = tuple(RobotEvent(0.1, i, "fail") for i in range(4))
    rec = World(L_ROOM, STARTS, RADII, controllers.make("visibility-power"), events=ev).run(0.5)
    k = int(np.searchsorted(rec.times, 0.1 - 1e-9))
    assert np.all(rec.coverage[k:] == 0.0) and not rec.alive[k:].any()
    assert np.all(rec.positions[k:] == rec.positions[k])
    assert rec.max_coverage == 0.0
    assert rec.events[-1].coverage_after == 0.0 and rec.events[0].coverage_before > 0


@pytest.mark.parametrize(
    ("events", "message"),
    [
        ((RobotEvent(1.0, 1, "fail"), RobotEvent(2.0, 1, "fail")), "events[1].robot robot 1 already failed"),
        ((RobotEvent(1.0, 7, "fail"),), "events[0].robot robot 7 does not exist (4 robots)"),
        ((RobotEvent(1.0, 5, "join", (0.5, 0.5), 0.3),), "a join adds robot 4"),
        (
            (RobotEvent(2.0, 0, "fail"), RobotEvent(1.0, 1, "fail")),
            "events[1].time events must be listed in time",
        ),
        ((RobotEvent(-1.0, 0, "fail"),), "events[0].time must be"),
        ((RobotEvent(1.0, 0, "leave"),), "events[0].kind must be one of"),
        ((RobotEvent(1.0, 4, "join"),), "events[0].position is required"),
    ],
)
def test_a_bad_schedule_is_refused_naming_the_event(events, message):
    with pytest.raises(InvalidParameter) as info:
        Schedule(4, events)
    assert message in str(info.value)


def test_a_joined_robot_can_fail_but_not_before_it_exists():
    ok = Schedule(4, (RobotEvent(1.0, 4, "join", (0.5, 0.5), 0.3), RobotEvent(2.0, 4, "fail")))
    assert ok.n_total == 5
    with pytest.raises(InvalidParameter, match="robot 4 does not exist"):
        Schedule(4, (RobotEvent(1.0, 4, "fail"), RobotEvent(2.0, 4, "join", (0.5, 0.5), 0.3)))


def test_an_event_fires_at_the_first_control_step_at_or_after_its_time():
    dt = 0.05
    steps = [Schedule.step_of(RobotEvent(t, 0, "fail"), dt) for t in (0.0, 0.05, 0.3, 0.31, 0.349, 10.0)]
    assert steps == [0, 1, 6, 7, 7, 200]


def test_a_chunked_run_records_what_one_run_records():
    ev = (RobotEvent(0.2, 0, "fail"), RobotEvent(0.35, 4, "join", (0.45, 0.45), 0.5))
    law = controllers.make("visibility-power")
    one = World(L_ROOM, STARTS, RADII, law, events=ev).run(0.6)
    world = World(L_ROOM, STARTS, RADII, law, events=ev)
    parts = [world.run(0.3), world.run(0.3)]
    assert np.array_equal(np.concatenate([parts[0].positions, parts[1].positions[1:]]), one.positions)
    assert np.array_equal(np.concatenate([parts[0].alive, parts[1].alive[1:]]), one.alive)
    assert parts[0].events + parts[1].events == one.events


def test_the_recording_file_keeps_who_was_in_play(tmp_path):
    ev = (RobotEvent(0.1, 2, "fail"),)
    rec = World(L_ROOM, STARTS, RADII, controllers.make("visibility-power"), events=ev).run(0.2)
    back = Recording.load(rec.save(tmp_path / "a.npz"), L_ROOM)
    assert np.array_equal(back.alive, rec.alive) and back.events == rec.events
    plain = World(L_ROOM, STARTS, RADII, controllers.make("visibility-power")).run(0.1)
    with np.load(plain.save(tmp_path / "b.npz")) as z:
        assert "alive" not in z.files  # a run without events writes the file it always wrote
    assert Recording.load(tmp_path / "b.npz", L_ROOM).alive is None
    assert Recording.load(tmp_path / "b.npz", L_ROOM).alive_mask.all()


def test_the_kinematic_rollout_fires_the_same_events():
    ev = (RobotEvent(0.1, 1, "fail"), RobotEvent(0.2, 4, "join", (0.45, 0.45), 0.5))
    ro = rollout(L_ROOM, STARTS, RADII, controllers.make("visibility-power"), steps=10, dt=0.05, events=ev)
    assert ro.alive[:2, 1].all() and not ro.alive[2:, 1].any()
    assert np.all(ro.positions[2:, 1] == ro.positions[2, 1])
    assert np.all(ro.positions[:5, 4] == (0.45, 0.45)) and np.any(ro.positions[-1, 4] != (0.45, 0.45))
    r = np.array([*RADII, 0.5])
    for k in (1, 2, 10):
        live = np.flatnonzero(ro.alive[k])
        assert ro.coverage[k] == pytest.approx(
            oracle_h(L_ROOM, ro.positions[k][live], r[live]), abs=ORACLE_TOL
        )
    assert ro.coverage[2] < ro.coverage[1] - 0.01
