"""``[[events]]`` in scenario files: parsing, one-line errors naming the entry and key, round trip, runs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim.errors import ScenarioError
from sim.experiments import build_world, headless_recording, run_scenario
from sim.experiments.scenario import ASSETS, load_scenario, parse_scenario, to_toml

DATA = ASSETS.parent / "tests" / "data"
EVENTS = DATA / "events.toml"


def with_events(tmp_path, events: str, robots=3):
    text = (DATA / "small.toml").read_text()
    path = tmp_path / "s.toml"
    (tmp_path / "small-room.json").write_text((DATA / "small-room.json").read_text())
    path.write_text(text + "\n" + events)
    return path


def test_the_bundled_test_scenario_reads_its_events():
    s = parse_scenario(EVENTS)
    assert [(e.time, e.robot, e.kind) for e in s.events] == [
        (0.3, 1, "fail"),
        (0.5, 3, "join"),
        (1.0, 0, "fail"),
    ]
    assert s.events[1].position == (0.4, 0.4) and s.schedule.n_total == 4


def test_events_survive_the_written_file(tmp_path):
    s = parse_scenario(EVENTS)
    (tmp_path / "small-room.json").write_text((DATA / "small-room.json").read_text())
    (tmp_path / "back.toml").write_text(to_toml(s, environment="small-room.json"))
    assert parse_scenario(tmp_path / "back.toml").events == s.events


def test_a_scenario_without_events_writes_no_events_table():
    assert "events" not in to_toml(load_scenario("study1"))


@pytest.mark.parametrize(
    ("events", "message"),
    [
        (
            '[[events]]\ntime = 1.0\nrobot = 7\nkind = "fail"\n',
            "key 'events[0].robot': robot 7 does not exist (3 robots)",
        ),
        ('[[events]]\ntime = 0.5\nrobot = 0\nkind = "fail"\nfoo = 1\n', "key 'events[0].foo': unknown key"),
        (
            '[[events]]\ntime = 2.0\nrobot = 0\nkind = "fail"\n',
            "key 'events[0].time': must be between 0 and run.duration = 1 s",
        ),
        (
            '[[events]]\ntime = 0.5\nrobot = 0\nkind = "crash"\n',
            "key 'events[0].kind': must be one of 'fail', 'join'",
        ),
        (
            '[[events]]\ntime = 0.2\nrobot = 0\nkind = "fail"\n[[events]]\ntime = 0.4\nrobot = 0\nkind = "fail"\n',
            "key 'events[1].robot': robot 0 already failed (events[0])",
        ),
        (
            '[[events]]\ntime = 0.5\nrobot = 4\nkind = "join"\nposition = [0.5, 0.5]\nradius = 0.3\n',
            "a join adds robot 3",
        ),
        (
            '[[events]]\ntime = 0.5\nrobot = 3\nkind = "join"\nposition = [1.5, 1.5]\nradius = 0.3\n',
            "events[0].position': robot 3 at [1.5, 1.5] is outside",
        ),
        (
            '[[events]]\ntime = 0.5\nrobot = 3\nkind = "join"\nposition = [0.5, 0.5]\nradius = -1\n',
            "events[0].radius': must be a positive number",
        ),
        (
            '[[events]]\ntime = 0.5\nrobot = 3\nkind = "join"\nradius = 0.3\n',
            "missing key 'events[0].position'",
        ),
        (
            '[[events]]\ntime = 0.5\nrobot = 1\nkind = "fail"\nposition = [0.5, 0.5]\n',
            "key 'events[0].position': unknown key",
        ),
    ],
)
def test_a_bad_event_is_one_line_naming_the_entry_and_key(tmp_path, events, message):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(with_events(tmp_path, events))
    text = str(info.value)
    assert message in text and "\n" not in text and str(tmp_path / "s.toml") in text


def test_a_join_inside_a_wall_is_refused_when_the_world_is_built(tmp_path):
    join = '[[events]]\ntime = 0.5\nrobot = 3\nkind = "join"\nposition = [0.5, 0.02]\nradius = 0.3\n'
    s = parse_scenario(with_events(tmp_path, '[world]\ncontact = "body"\nbody_radius = 0.05\n' + join))
    with pytest.raises(ScenarioError, match="robot 3"):
        build_world(s)


@pytest.mark.slow
def test_a_run_lists_its_events_in_metrics_and_its_files_say_who_was_in_play(tmp_path):
    run_scenario(parse_scenario(EVENTS), tmp_path / "run", quiet=True)
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert [(e["robot"], e["kind"]) for e in m["events"]] == [(1, "fail"), (3, "join"), (0, "fail")]
    fail = m["events"][0]
    assert fail["coverage_after"] < fail["coverage_before"]
    with np.load(tmp_path / "run" / "trajectory.npz") as z:
        assert z["alive"].shape == (len(m["time"]), 4)
    assert m["n"] == 4


def test_the_kinematic_engine_records_the_events_too():
    rec = headless_recording(parse_scenario(EVENTS), "kinematic")
    assert rec.alive.shape == (21, 4) and [e.robot for e in rec.events] == [1, 3, 0]
    assert rec.cell_areas[-1, 0] == 0.0 and rec.cell_areas[-1, 3] > 0
