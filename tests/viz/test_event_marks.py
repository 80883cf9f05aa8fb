"""Robot events in the drawings: H(t) lines, crossed failed robots, and the video's grey crosses."""

from __future__ import annotations

import dataclasses

import numpy as np

import controllers
from controllers.events import RobotEvent
from sim.geometry import Environment
from sim.viz.colours import FAILED_RGB
from sim.viz.frames import FrameRenderer
from sim.viz.plots import CoverageCurve, coverage_figure, states_figure
from sim.world import World
from tests.support.gl import needs_gl

ROOM = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], name="L")
EVENTS = (RobotEvent(0.1, 1, "fail"), RobotEvent(0.2, 3, "join", (1.6, 0.5), 0.3))


def _recording():
    law = controllers.make("visibility-power")
    return World(ROOM, [(0.3, 0.3), (0.7, 0.4), (0.35, 1.5)], [0.4, 0.4, 0.4], law, events=EVENTS).run(0.3)


def test_coverage_plot_draws_a_line_at_each_event():
    rec = _recording()
    fig = coverage_figure(
        [CoverageCurve("run", rec.times, rec.coverage, rec.max_coverage, events=rec.events)]
    )
    vertical = [ln for ln in fig.axes[0].get_lines() if len(set(ln.get_xdata())) == 1]
    assert sorted(float(ln.get_xdata()[0]) for ln in vertical) == [e.fired_at for e in rec.events]


def test_states_plot_crosses_the_failed_robot_only():
    rec = _recording()
    fig = states_figure(ROOM, rec.positions, rec.radii, alive=rec.alive)
    crosses = [ln for ln in fig.axes[2].get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1 and np.allclose(np.c_[crosses[0].get_data()], rec.positions[-1, [1]])
    assert not [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "x"]


@needs_gl
def test_the_video_greys_a_failed_robot_and_hides_one_that_has_not_joined():
    rec = _recording()
    with FrameRenderer(rec, size=(320, 320)) as fr:
        last, first = fr.render(-1), fr.render(0)
        col, row = np.rint(fr.world_to_pixel(rec.positions[-1, 1])).astype(int)
        c0, r0 = np.rint(fr.world_to_pixel(rec.positions[0, 1])).astype(int)
        jc, jr = np.rint(fr.world_to_pixel((1.6, 0.5))).astype(int)
    # the failed robot's centre is grey, where it was in its colour before it failed; the sphere's
    # highlight only brightens it, by how much depends on where the robot stopped (131 and 143
    # measured for 115), so the bound is one way and generous
    px = last[row, col].astype(int)
    assert px[0] == px[1] == px[2] and FAILED_RGB[0] - 4 <= px[0] <= FAILED_RGB[0] + 60
    assert len(set(first[r0, c0].tolist())) > 1
    # before it joins, nothing is drawn where robot 3 will appear: the floor (as far from the join)
    assert np.array_equal(first[jr, jc], first[jr, jc + 40]) and not np.array_equal(
        last[jr, jc], first[jr, jc]
    )


@needs_gl
def test_the_video_marks_each_event_on_the_live_H_plot():
    rec = _recording()
    with FrameRenderer(rec, size=(320, 320)) as fr:
        marked = fr.hud.strip.copy()
    # the oracle: the strip of the same run without events, with a dotted line drawn at each event time
    bare = dataclasses.replace(rec, events=())
    with FrameRenderer(bare, size=(320, 320)) as fr:
        unmarked = fr.hud.strip.copy()
        for e in rec.events:
            fr.hud.mark_time(e.fired_at)
        by_hand = fr.hud.strip.copy()
    assert not np.array_equal(marked, unmarked)
    assert np.array_equal(marked, by_hand)
