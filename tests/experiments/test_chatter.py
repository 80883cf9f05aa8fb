"""Chatter (sim.experiments.chatter) on trajectories built by hand, each with its answer worked out here."""

from types import SimpleNamespace

import numpy as np
import pytest

from sim.errors import InvalidInput
from sim.experiments import load_scenario
from sim.experiments.chatter import (
    CHATTER_RISE,
    CHATTER_TURNS,
    CHATTER_WINDOW,
    Chatter,
    chatter_at_end,
    chatter_of,
    chattering_robots,
    chattering_robots_of,
    find_chatter,
)
from sim.experiments.run import build_world

DT = 0.1  # a record every control step of 0.1 s: a 1 s window holds records s..s+10, 9 inside
AREA = 4.0  # |A| of a 2 × 2 map; its length scale √|A| = 2


def _times(count, dt=DT):
    return np.arange(count) * dt


def _walk(signs, step=0.01, start=(1.0, 1.0)):
    """A robot moving ``step`` along ±x at each record, by the sign of each displacement; (T, 2)."""
    x = start[0] + step * np.concatenate([[0.0], np.cumsum(signs)])
    return np.stack([x, np.full(len(x), start[1])], axis=-1)


def _one(path):
    return path[:, None, :]


def _flat(count, robots=1, value=0.5):
    return np.full((count, robots), value)


def test_zigzag_at_every_record_with_a_flat_cell_chatters():
    signs = np.where(np.arange(60) % 2 == 0, 1.0, -1.0)
    x = _one(_walk(signs))
    # a turn at every record 1..59; the first window 0..10 has the 9 records 1..9 inside it
    assert find_chatter(_times(61), x, _flat(61), AREA) == [Chatter(0, 0.0, 1.0, 9, 0.0)]
    assert chattering_robots(_times(61), x, _flat(61), AREA) == [0]


def test_zigzag_whose_cell_gains_area_does_not_chatter():
    t = _times(61)
    signs = np.where(np.arange(60) % 2 == 0, 1.0, -1.0)
    x = _one(_walk(signs))
    rising = (0.5 + 1e-6 * AREA * t)[:, None]  # 1e-6 |A| a second: 1000 times CHATTER_RISE
    assert chattering_robots(t, x, rising, AREA) == []
    # half the threshold a second is still no gain; twice it is a gain (factors 2: clear of round-off)
    assert chattering_robots(t, x, (0.5 + 0.5 * CHATTER_RISE * AREA * t)[:, None], AREA) == [0]
    assert chattering_robots(t, x, (0.5 + 2.0 * CHATTER_RISE * AREA * t)[:, None], AREA) == []
    falling = (0.5 - 1e-3 * t)[:, None]  # a cell that shrinks gains nothing either
    assert chattering_robots(t, x, falling, AREA) == [0]


def test_straight_line_and_finely_sampled_arc_do_not_chatter():
    t = _times(301)
    line = np.stack([0.1 + 0.003 * np.arange(301), 0.2 + 0.001 * np.arange(301)], axis=-1)
    angle = 0.02 * np.arange(301)  # a turn of 0.02 rad per record, far below 90°
    arc = np.stack([1.0 + 0.5 * np.cos(angle), 1.0 + 0.5 * np.sin(angle)], axis=-1)
    x = np.stack([line, arc], axis=1)
    assert chattering_robots(t, x, _flat(301, 2), AREA) == []
    # the same circle sampled every 100° (> 90°) reverses at every record
    coarse = np.deg2rad(100.0) * np.arange(301)
    polygon = np.stack([1.0 + 0.5 * np.cos(coarse), 1.0 + 0.5 * np.sin(coarse)], axis=-1)
    assert find_chatter(t, _one(polygon), _flat(301), AREA)[0].reversals == 9
    # a square walked a side per record turns by exactly 90°, which is not more than 90°
    square = _one(_walk(np.zeros(60)) + 0.01 * np.array([[0, 0], [1, 0], [1, 1], [0, 1]] * 16)[:61])
    assert chattering_robots(t[:61], square, _flat(61), AREA) == []
    # and every 80° (< 90°) never
    fine = np.deg2rad(80.0) * np.arange(301)
    polygon = np.stack([1.0 + 0.5 * np.cos(fine), 1.0 + 0.5 * np.sin(fine)], axis=-1)
    assert chattering_robots(t, _one(polygon), _flat(301), AREA) == []


def test_more_than_three_reversals_is_the_boundary():
    assert CHATTER_WINDOW == 1.0 and CHATTER_TURNS == 3
    # back and forth 3 records each way: turns at records 3, 6, 9, ...; any 9 consecutive
    # records (the inside of a window) hold exactly 3 of them
    t = _times(61)
    every_third = np.where((np.arange(60) // 3) % 2 == 0, 1.0, -1.0)
    assert chattering_robots(t, _one(_walk(every_third)), _flat(61), AREA) == []
    # at rest but for one burst: 4 alternating moves turn 3 times, 5 turn 4 times
    for moves, expected in ((4, []), (5, [0])):
        signs = np.zeros(60)
        signs[20 : 20 + moves] = np.where(np.arange(moves) % 2 == 0, 1.0, -1.0)
        assert chattering_robots(t, _one(_walk(signs)), _flat(61), AREA) == expected, moves
    # records every 0.05 s, a window holds 19 records inside; turning every 5 records puts 4 turns in some
    t = _times(121, 0.05)
    every_fifth = np.where((np.arange(120) // 5) % 2 == 0, 1.0, -1.0)
    found = find_chatter(t, _one(_walk(every_fifth)), _flat(121), AREA)
    assert [c.reversals for c in found] == [4]
    # the first window with 4 turns (records 5, 10, 15, 20) strictly inside starts at record 1
    assert found[0].start == pytest.approx(0.05, abs=1e-12)  # 1e-12: times are k × 0.05 to round-off


def test_a_robot_at_rest_or_at_round_off_does_not_chatter():
    t = _times(61)
    rest = np.full((61, 2), 0.7)
    # ±1e-17 about the origin: representable, and far below CHATTER_STILL · √|A| = 2e-12
    tiny = np.zeros((61, 2))
    tiny[1::2, 0] = 1e-17
    # one ulp either way about 1.3: the round-off of a stored position
    ulp = np.full((61, 2), 1.3)
    ulp[1::2, 0] = np.nextafter(1.3, 2.0)
    x = np.stack([rest, tiny, ulp], axis=1)
    assert chattering_robots(t, x, _flat(61, 3), AREA) == []


@pytest.mark.parametrize("factor", [1e-3, 1.0, 1e3])
def test_the_answer_is_scale_free(factor):
    t = _times(61)
    zigzag = _walk(np.where(np.arange(60) % 2 == 0, 1.0, -1.0))
    faint = _walk(np.where(np.arange(60) % 2 == 0, 1.0, -1.0), step=1e-9)  # 5e2 × the floor 2e-12
    still = _walk(np.where(np.arange(60) % 2 == 0, 1.0, -1.0), step=1e-14)  # 1/200 of the floor
    x = np.stack([zigzag, faint, still, zigzag], axis=1) * factor
    areas = np.stack([_flat(61)[:, 0], _flat(61)[:, 0], _flat(61)[:, 0], 0.5 + 1e-6 * AREA * t], axis=1)
    found = find_chatter(t, x, areas * factor**2, AREA * factor**2)
    assert [(c.robot, c.start, c.reversals) for c in found] == [(0, 0.0, 9), (1, 0.0, 9)]


def test_a_failed_robot_is_not_judged_after_it_fails():
    t = _times(61)
    alive = np.ones((61, 4), dtype=bool)
    alive[30:] = False  # every robot fails at record 30 (t = 3 s) and its cell area drops to 0
    zigzag = np.where(np.arange(60) % 2 == 0, 1.0, -1.0)
    calm = _walk(np.ones(60))
    calm[30:] = calm[30]  # it sits where it stopped
    after = _walk(zigzag)  # recorded positions that zig-zag once it is out of play
    after[:31] = after[0] + 0.01 * np.arange(31)[:, None] * [1.0, 0.0]  # straight until then
    before = _walk(zigzag)
    before[30:] = before[30]
    late = np.ones(60)
    late[25:28:2] = -1.0  # turns at records 25..28, right before it fails
    late = _walk(late)
    late[30:] = late[30]
    x = np.stack([calm, after, before, late], axis=1)
    areas = np.where(alive, 0.5 + 1e-3 * t[:, None], 0.0)  # in play, each cell gains 1e-3 a second
    areas[:, 2] = np.where(alive[:, 2], 0.5, 0.0)  # but the third robot's gains nothing
    # windows reaching record 30 are not judged: the fourth robot's 4 turns are inside the judged
    # window 1.9..2.9 s, where its cell gains, and inside 2.0..3.0 s, where it drops to 0 at 3 s
    found = find_chatter(t, x, areas, AREA, alive=alive)
    assert [(c.robot, c.start, c.reversals) for c in found] == [(2, 0.0, 9)]
    # judged as if always in play, the drop to 0 is no gain: the zig-zag out of play and the
    # four turns in the window 2.0..3.0 s chatter
    assert chattering_robots(t, x, areas, AREA) == [1, 2, 3]


def test_a_move_before_a_robot_was_out_of_play_does_not_turn_into_one_after():
    t = _times(41)
    signs = np.zeros(40)
    signs[4] = 1.0  # one move (records 4..5), then out of play for records 6..9, at rest until 20
    signs[20:24] = [-1.0, 1.0, -1.0, 1.0]  # a burst turning 3 times (records 21, 22, 23)
    x = _one(_walk(signs))
    alive = np.ones((41, 1), dtype=bool)
    alive[6:10] = False
    assert chattering_robots(t, x, _flat(41), AREA, alive=alive) == []
    # in play throughout, move 4 and move 20 make a 4th turn, at record 20
    assert chattering_robots(t, x, _flat(41), AREA) == [0]


def test_the_reported_window_is_where_the_zigzag_is():
    # straight along +x except displacements 20, 22, ..., 28 reversed: turns at records 20..29
    signs = np.ones(60)
    signs[20:29:2] = -1.0
    t, x = _times(61), _one(_walk(signs))
    # window s counts the turns at records s+1..s+9: 4 of 20..29 first for s = 14 (15..23),
    # last for s = 25 (26..34)
    found = find_chatter(t, x, _flat(61), AREA)
    # 1e-12 s: times are k × 0.1 s, exact to round-off (~1e-16 s)
    assert [(c.reversals, c.start, c.end) for c in found] == [
        (4, pytest.approx(1.4, abs=1e-12), pytest.approx(2.4, abs=1e-12))
    ]
    # the record up to t = 2.3 s (last window 1.3..2.3 s, 3 turns) and the record from 2.6 s
    # (first window 2.6..3.6 s, 3 turns) see no chatter
    assert chattering_robots(t[:24], x[:24], _flat(24), AREA) == []
    assert chattering_robots(t[26:], x[26:], _flat(35), AREA) == []
    assert chattering_robots(t[:25], x[:25], _flat(25), AREA) == [0]


def test_short_records_and_bad_input():
    x = _one(_walk(np.where(np.arange(9) % 2 == 0, 1.0, -1.0)))
    assert find_chatter(_times(10), x, _flat(10), AREA) == []  # 0.9 s: no 1 s window
    assert find_chatter(np.empty(0), np.empty((0, 3, 2)), np.empty((0, 3)), AREA) == []
    with pytest.raises(InvalidInput):
        find_chatter(_times(10), x, _flat(9), AREA)
    with pytest.raises(InvalidInput):
        find_chatter(_times(10)[::-1], x, _flat(10), AREA)
    with pytest.raises(InvalidInput):
        find_chatter(_times(10), x, _flat(10), 0.0)


def test_a_real_run_reads_and_a_calm_second_does_not_chatter():
    rec = build_world(load_scenario("study5")).run(1.0)
    assert len(rec.times) == 11  # records 0, 0.1, ..., 1.0 s: one full window
    assert chatter_of(rec) == [] and chattering_robots_of(rec) == []


def test_since_judges_only_the_later_windows_and_at_the_end_means_the_last_second():
    # zig-zag over records 0..20 (2 s), then 40 records (4 s) of steady motion along +x
    signs = np.concatenate([np.where(np.arange(20) % 2 == 0, 1.0, -1.0), np.ones(40)])
    t, x = _times(61), _one(_walk(signs))
    assert chattering_robots(t, x, _flat(61), AREA) == [0]
    # windows from 2.5 s on hold at most the last reversal (record 20 turns at 2.0 s): none
    assert find_chatter(t, x, _flat(61), AREA, since=2.5) == []
    # from 1.0 s on, the window 1.0-2.0 s still holds 9 reversals (records 11..19)
    assert find_chatter(t, x, _flat(61), AREA, since=1.0) == [Chatter(0, 1.0, 2.0, 9, 0.0)]
    calm = SimpleNamespace(
        times=t,
        positions=x,
        cell_areas=_flat(61),
        alive=None,
        radii=np.array([0.5]),
        env=SimpleNamespace(area=AREA, diameter=2.0),
    )
    assert chatter_of(calm) and chatter_at_end(calm) == []
    ends = SimpleNamespace(**{**vars(calm), "positions": _one(_walk(signs[::-1]))})
    assert [c.robot for c in chatter_at_end(ends)] == [0]
