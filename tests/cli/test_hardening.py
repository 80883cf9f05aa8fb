"""Hostile input and internal faults: one line and a documented exit code each, and the data kept.

Exit codes (sim.cli.app.EXIT_CODES): 2 for bad input (nothing written), 3 for a
run that failed after its input was accepted (the recording up to the fault is
kept), 130 / 143 for SIGINT / SIGTERM.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import controllers
from sim.cli.app import EXIT_CODES, build_parser, main
from sim.errors import WorldError
from sim.experiments import run as run_module
from sim.experiments.run import NAME_BYTES, default_out_dir, safe_name
from sim.experiments.scenario import load_scenario, parse_scenario, with_overrides
from sim.geometry import Environment, cells, coverage, unlimited_radius
from sim.world import World, control_steps
from sim.world.loop import STEP_RATIO_TOL

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "tests" / "data" / "small.toml"
SMALL_ENV = ROOT / "tests" / "data" / "small-room.json"


def one_error_line(err: str) -> str:
    """The one error line, last on standard error (progress lines may come before it)."""
    lines = err.strip().splitlines()
    errors = [ln for ln in lines if ln.startswith("viscov: error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0] and "Traceback" not in err, err
    return errors[0]


def scenario_file(tmp_path, old=None, new=None) -> Path:
    text = SMALL.read_text()
    if old is not None:
        assert old in text
        text = text.replace(old, new)
    shutil.copy(SMALL_ENV, tmp_path / SMALL_ENV.name)
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


# -- exit codes and their documentation ---------------------------------------------------------------


def test_exit_codes_are_documented_in_help_and_readme(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    readme = (ROOT / "README.md").read_text()
    for code in EXIT_CODES:
        assert f"{code} " in text, code
        assert f"| {code} " in readme, code
    assert EXIT_CODES.keys() == {0, 1, 2, 3, 130, 143}


# -- a run that fails keeps its recording (exit 3) ----------------------------------------------------


class Runaway:
    """A controller that turns garbage (NaN) after ``t_bad`` seconds, the way a broken law would."""

    def __init__(self, t_bad):
        self.t_bad, self.law = t_bad, controllers.make("visibility-power")

    def __call__(self, view):
        self.t = getattr(self, "t", 0.0) + view.period / 3  # three robots per control step
        return np.array([np.nan, 0.0]) if self.t > self.t_bad else self.law(view)


@pytest.mark.slow
def test_internal_failure_exits_3_and_keeps_the_recording_up_to_the_fault(tmp_path, monkeypatch, capsys):
    original = run_module.build_world

    def build(scenario, *, record_every=1):
        w = original(scenario, record_every=record_every)
        w.controller = Runaway(0.3)
        return w

    monkeypatch.setattr(run_module, "build_world", build)
    out = tmp_path / "run"
    code = main(["run", str(SMALL), "--out", str(out), "--no-video"])
    line = one_error_line(capsys.readouterr().err)
    assert code == 3, line
    assert "controller" in line and "kept trajectory.npz and metrics.json" in line
    m = json.loads((out / "metrics.json").read_text())
    assert m["failed"] is True and m["interrupted"] is False
    # the fault happened in the step after t = 0.3 s: every record before it is kept, none after
    assert m["failure"]["time"] == pytest.approx(0.3, abs=1e-9)
    assert m["time"][-1] == pytest.approx(0.3, abs=1e-9) and len(m["time"]) == 7
    traj = np.load(out / "trajectory.npz")
    assert len(traj["times"]) == len(m["time"]) and np.isfinite(traj["positions"]).all()
    assert not (out / "plots").exists() and not list(out.glob(".*"))


def test_world_run_failure_carries_the_partial_recording():
    env = Environment.from_file(SMALL_ENV)
    world = World(env, [(0.3, 0.3), (0.55, 0.35), (0.35, 0.6)], [0.5, 0.6, 0.7], Runaway(0.15))
    with pytest.raises(WorldError) as info:
        world.run(1.0)
    rec = info.value.recording
    assert rec.times.tolist() == pytest.approx([0.0, 0.05, 0.1, 0.15])


def test_a_solver_error_mid_run_is_a_world_error_with_the_recording():
    env = Environment.from_file(SMALL_ENV)

    class Failing(Runaway):
        def __call__(self, view):
            u = super().__call__(view)
            if not np.isfinite(u).all():
                raise ZeroDivisionError("a degenerate cell")
            return u

    world = World(env, [(0.3, 0.3), (0.55, 0.35), (0.35, 0.6)], [0.5, 0.6, 0.7], Failing(0.1))
    with pytest.raises(WorldError, match="ZeroDivisionError: a degenerate cell") as info:
        world.run(1.0)
    assert info.value.recording.times.tolist() == pytest.approx([0.0, 0.05, 0.1])


def test_stop_flag_ends_a_run_at_the_next_step_with_a_record():
    env = Environment.from_file(SMALL_ENV)
    world = World(env, [(0.3, 0.3), (0.55, 0.35)], [0.5, 0.6], controllers.make("visibility-power"))
    calls = []
    rec = world.run(1.0, stop=lambda _world: calls.append(1) or len(calls) >= 3)
    assert len(calls) == 3 and rec.times[-1] == pytest.approx(0.15)


# -- files the run does not own are kept --------------------------------------------------------------


@pytest.mark.slow
def test_force_replaces_only_the_run_files(tmp_path, capsys):
    out = tmp_path / "run"
    (out / "plots").mkdir(parents=True)
    (out / "plots" / "my-notes.txt").write_text("mine")
    (out / "plots" / "coverage.png").write_bytes(b"stale")
    (out / "analysis.ipynb").write_text("{}")
    assert main(["run", str(SMALL), "--out", str(out), "--no-video", "--duration", "0.1", "--force"]) == 0
    assert (out / "plots" / "my-notes.txt").read_text() == "mine"
    assert (out / "analysis.ipynb").read_text() == "{}"
    assert (out / "plots" / "coverage.png").read_bytes()[:4] == b"\x89PNG"


# -- names become one safe folder -------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(
    name=st.text(min_size=0, max_size=400) | st.sampled_from(["..", ".", "/", "../../x", "CON", "nul.txt"])
)
def test_safe_name_is_one_folder_inside_the_root(tmp_path_factory, name):
    safe = safe_name(name)
    root = tmp_path_factory.getbasetemp() / "root"
    assert safe and safe not in (".", "..") and "/" not in safe and "\x00" not in safe
    assert len(safe.encode("utf-8")) <= NAME_BYTES + 4
    assert all(c.isprintable() and not c.isspace() for c in safe)
    assert (root / safe).resolve().parent == root.resolve()
    assert default_out_dir(name, root).parent == root


# -- numbers -------------------------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(k=st.integers(0, 10**6), frac=st.floats(0.0, 1.0), dt=st.sampled_from([0.05, 0.1, 0.01, 0.004, 1 / 3]))
def test_control_steps_round_up_to_a_whole_period(k, frac, dt):
    # the oracle: exact multiples (up to round-off of k·dt) give k, anything beyond gives k + 1
    assert control_steps(k * dt, dt) == k
    # beyond the documented round-off tolerance (STEP_RATIO_TOL of the step count) it rounds up
    slack = 10 * STEP_RATIO_TOL * (k + 1)
    if slack < frac < 1 - slack:
        assert control_steps((k + frac) * dt, dt) == k + 1


def test_a_radius_at_least_r_infinity_is_an_unlimited_sensor():
    env = Environment.from_file(SMALL_ENV)
    x = [(0.3, 0.3), (0.55, 0.35)]
    big = unlimited_radius(env)
    assert big == pytest.approx(2 * math.hypot(2, 2))
    h_inf = coverage(env, x, [math.inf, math.inf])
    for r in (big, 1e12, 1e300, float(np.finfo(float).max)):
        assert coverage(env, x, [r, r]) == h_inf
        assert [c.area for c in cells(env, x, [r, 0.4])] == [c.area for c in cells(env, x, [math.inf, 0.4])]


def test_huge_radius_in_a_scenario_runs_as_unlimited(tmp_path):
    s = parse_scenario(
        scenario_file(tmp_path, "radii = [0.5, 0.6, 0.7]", "radii = [1e12, 1e300, " + "9" * 400 + "]")
    )
    s = with_overrides(s, {"run.duration": 0.1})
    rec = run_module.build_world(s).run(0.1)
    assert np.isinf(rec.radii).all() and 0 < rec.coverage[-1] <= 1


def test_duration_rounding_is_recorded(tmp_path):
    s = with_overrides(load_scenario(SMALL), {"run.duration": 0.07})
    out = tmp_path / "run"
    run_module.run_scenario(s, out)
    m = json.loads((out / "metrics.json").read_text())
    assert m["duration"] == 0.07 and m["control_steps"] == 2
    assert m["simulated_seconds"] == pytest.approx(0.1) and len(m["time"]) == 3


@pytest.mark.slow
def test_summary_does_not_print_a_uniform_bound_next_to_a_weighted_h(tmp_path, capsys):
    p = scenario_file(tmp_path)
    p.write_text(
        p.read_text()
        + '\n[density]\nkind = "gaussian-mixture"\n[[density.components]]\nmean = [0.5, 0.5]\nsigma = 0.2\n'
    )
    assert main(["run", str(p), "--out", str(tmp_path / "run"), "--no-video", "--duration", "0.1"]) == 0
    done = next(ln for ln in capsys.readouterr().err.splitlines() if "done in" in ln)
    assert "C_max" not in done and "gaussian-mixture" in done


# -- bad input: exit 2, one line naming the fault and the key ---------------------------------------------

BAD = [
    ("coincident robots", ("[0.55, 0.35]", "[0.3000000001, 0.3]"), r"robots\.positions\[1\]'.*coincident"),
    (
        "400-digit coordinate",
        ("[0.55, 0.35]", f"[{'5' * 400}, 0.35]"),
        r"robots\.positions\[1\]'.*400 digits",
    ),
    ("400-digit duration", ("duration = 1.0", f"duration = {'1' * 400}"), "run.duration'.*400 digits"),
    ("endless duration", ("duration = 1.0", "duration = 1e30"), "run.duration'.*at most"),
    ("tiny sim_dt", ("duration = 1.0", "duration = 1.0\nsim_dt = 1e-12"), "run.sim_dt'.*at most"),
    ("too few rays", ("duration = 1.0", 'duration = 1.0\nsensing = "rays"\nrays = 5'), "run.rays'.*>= 8"),
    (
        "too many rays",
        ("duration = 1.0", f'duration = 1.0\nsensing = "rays"\nrays = {10**30}'),
        "run.rays'.*at most",
    ),
    ("endless video", ("size = [320, 240]", "size = [320, 240]\nspeed = 1e-300"), "video.speed'.*frames"),
    ("deep TOML", ("[run]", "x = " + "[" * 100000 + "]" * 100000 + "\n[run]"), "nested too deeply"),
]


@pytest.mark.parametrize("old_new, pattern", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_is_one_line_naming_the_key(tmp_path, capsys, old_new, pattern):
    import re

    p = scenario_file(tmp_path, *old_new)
    out = tmp_path / "out"
    assert main(["run", str(p), "--out", str(out), "--no-video"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert re.search(pattern, line), line
    assert not out.exists()


def _special(tmp_path, kind) -> Path:
    p = tmp_path / f"env-{kind}.json"
    if kind == "directory":
        p.mkdir()
    elif kind == "fifo":
        os.mkfifo(p)
    elif kind == "loop":
        p.symlink_to(p)
    elif kind == "device":
        return Path("/dev/null")
    elif kind == "deep":
        p.write_text("[" * 100000 + "]" * 100000)
    elif kind == "huge-int":
        p.write_text('{"outer": [[0, 0], [' + "7" * 400 + ", 0], [1, 1]]}")
    return p


@pytest.mark.parametrize(
    "kind, words",
    [
        ("directory", "a directory"),
        ("fifo", "FIFO"),
        ("loop", "loop of symbolic links"),
        ("device", "character device"),
        ("deep", "nested too deeply"),
        ("huge-int", "finite"),
    ],
)
def test_environment_paths_that_are_not_files(tmp_path, capsys, kind, words):
    env = _special(tmp_path, kind)
    p = scenario_file(tmp_path, '"small-room.json"', json.dumps(str(env)))
    assert main(["run", str(p), "--out", str(tmp_path / "out"), "--no-video"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert words in line and "'environment'" in line, line


@pytest.mark.parametrize("damage", ["truncated", "directory", "garbage-model"])
def test_damaged_run_directories_do_not_render(tmp_path, capsys, damage):
    out = tmp_path / "run"
    run_module.run_scenario(with_overrides(load_scenario(SMALL), {"run.duration": 0.1}), out)
    npz = out / "trajectory.npz"
    if damage == "truncated":
        npz.write_bytes(npz.read_bytes()[: npz.stat().st_size // 2])
    elif damage == "directory":
        npz.unlink()
        npz.mkdir()
    else:
        (out / "model.xml").write_text("<mujoco><worldbody>")
    code = main(["render", str(out)])
    line = one_error_line(capsys.readouterr().err)
    assert code == 2 and ("trajectory.npz" in line or "model.xml" in line), line
    assert not (out / "video.mp4").exists()


@pytest.mark.parametrize("out", ["/proc/viscov-test", "/sys/viscov-test", "/dev/null/x", ""])
def test_unwritable_out_is_refused_before_anything_is_written(capsys, out):
    code = main(["run", str(SMALL), "--out", out, "--no-video"])
    assert code == 2, one_error_line(capsys.readouterr().err)


def test_names_stay_inside_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    p = scenario_file(tmp_path, 'name = "small"', 'name = "../../escape/\\u0000x"')
    monkeypatch.setattr(run_module, "simulate", lambda *a, **k: (None, True))
    assert main(["run", str(p), "--no-video"]) == 130
    made = [d for d in tmp_path.rglob("*") if d.is_dir()]
    assert [d.parent for d in made] == [tmp_path / "runs", tmp_path] or all(
        d == tmp_path / "runs" or d.parent == tmp_path / "runs" for d in made
    ), made
