"""The command line: run directories end to end, Ctrl-C, and one line and one exit code per fault."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from sim.cli.app import build_parser, main
from sim.errors import RunsFailed
from sim.experiments.run import join_recordings, load_run, simulate
from sim.viz.frames import fitted_size

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "tests" / "data" / "small.toml"
SMALL_ENV = ROOT / "tests" / "data" / "small-room.json"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def sim_cli(*args, timeout=300):
    """``python -m sim ARGS`` in a subprocess, as a user runs it (from the repository root)."""
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    return subprocess.run(
        [sys.executable, "-m", "sim", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        check=False,
    )


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "run"
    proc = sim_cli("run", SMALL, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(out)
    assert "Traceback" not in proc.stderr
    return out


# -- the run directory ------------------------------------------------------------------------------


@pytest.mark.slow
def test_run_directory_contents(run_dir):
    names = sorted(p.name for p in run_dir.iterdir())
    assert names == [
        "environment.json",
        "metrics.json",
        "model.xml",
        "plots",
        "scenario.toml",
        "trajectory.npz",
        "video.mp4",
    ]
    plots = sorted(p.name for p in (run_dir / "plots").iterdir())
    assert plots == ["coverage.png", "coverage.svg", "states.png", "states.svg"]
    for name in ("coverage", "states"):
        assert (run_dir / "plots" / f"{name}.png").read_bytes()[:8] == PNG_MAGIC
        assert ET.fromstring((run_dir / "plots" / f"{name}.svg").read_bytes()).tag.endswith("svg")


@pytest.mark.slow
def test_metrics(run_dir):
    m = json.loads((run_dir / "metrics.json").read_text())
    t, h = np.array(m["time"]), np.array(m["coverage"])
    steps = round(1.0 / 0.05)  # duration / ctrl_dt of small.toml, one record per control step
    assert len(t) == len(h) == steps + 1
    assert t[0] == 0 and t[-1] == pytest.approx(1.0, abs=1e-9)
    # H(t) is non-decreasing under the gradient law (Theorem 1); 1e-4 allows for the discrete steps
    assert np.all(np.diff(h) >= -1e-4), np.diff(h).min()
    assert m["final_coverage"] == h[-1]
    assert 0 < h[0] <= h[-1] <= m["max_coverage"] + 1e-12
    areas = np.array(m["cell_areas"])
    assert areas.shape == (steps + 1, 3)
    # Lemma 5: H = Σ|V_i| for the uniform density; H is a fraction of |A| = 3 (1e-9: float sums)
    np.testing.assert_allclose(areas.sum(axis=1) / 3.0, h, rtol=0, atol=1e-9)
    assert m["wall_seconds"] > 0 and m["n"] == 3 and m["interrupted"] is False
    assert m["controller"]["kind"] == "visibility-power"
    assert isinstance(m["warnings"], list)
    assert m["timing"]["video_stats"]["frames"] == 11


@pytest.mark.slow
def test_resolved_scenario_and_model(run_dir):
    import mujoco

    from sim.experiments.scenario import parse_scenario
    from sim.world.loop import Recording

    resolved = parse_scenario(run_dir / "scenario.toml")
    original = parse_scenario(SMALL)
    assert resolved.robots == original.robots and resolved.run == original.run
    assert resolved.controller == original.controller and resolved.video == original.video
    assert resolved.environment == (run_dir / "environment.json").resolve()
    model = mujoco.MjModel.from_xml_string((run_dir / "model.xml").read_text())
    assert model.nu == 6  # two velocity actuators per robot
    rec = Recording.load(run_dir / "trajectory.npz", resolved.env)
    m = json.loads((run_dir / "metrics.json").read_text())
    np.testing.assert_array_equal(rec.times, m["time"])
    np.testing.assert_array_equal(rec.coverage, m["coverage"])
    np.testing.assert_array_equal(rec.positions[0], original.robots.positions_array)


def _decode(path):
    import imageio.v2 as imageio

    reader = imageio.get_reader(path)
    meta = reader.get_meta_data()
    frames = []
    # not list(reader): its length hint is the container's nframes, which is inf for MP4
    for f in reader:
        frames.append(f)
    reader.close()
    frames = np.stack(frames)
    return meta, frames


@pytest.mark.slow
def test_video(run_dir):
    meta, frames = _decode(run_dir / "video.mp4")
    # duration 1 s at 10 fps, speed 1: frames at t = 0, 0.1, ..., 1.0
    assert len(frames) == 11
    # 320x240 bounds the frame, which takes A's aspect (plus the HUD strip) at even sizes
    w, h = fitted_size(load_run(run_dir).scenario.env, (320, 240))
    assert frames.shape[1:] == (h, w, 3) and max(w / 320, h / 240) == 1.0
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert meta["fps"] == 10
    for f in frames:
        assert f.std() > 20  # not blank: walls, floor, robots, cells
    # the robots move: first and last frames differ in many pixels
    changed = (np.abs(frames[0].astype(int) - frames[-1].astype(int)).max(axis=2) > 40).mean()
    assert changed > 0.002, changed
    # and it changes progressively, not only at the end
    assert np.abs(frames[0].astype(int) - frames[5].astype(int)).max() > 40


@pytest.mark.slow
def test_render_subcommand_rerenders_without_simulating(run_dir, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(run_dir, copy)
    (copy / "video.mp4").unlink()
    before = {p.name: p.read_bytes() for p in copy.iterdir() if p.is_file()}
    proc = sim_cli("render", copy, "--fps", 5, "--size", "160x120")
    assert proc.returncode == 0, proc.stderr
    meta, frames = _decode(copy / "video.mp4")
    w, h = fitted_size(load_run(copy).scenario.env, (160, 120))
    assert len(frames) == 6 and frames.shape[1:] == (h, w, 3) and meta["codec"] == "h264"
    after = {p.name: p.read_bytes() for p in copy.iterdir() if p.is_file() and p.name != "video.mp4"}
    assert after == before  # nothing else was touched (no simulation)


@pytest.mark.slow
def test_compare_subcommand(run_dir, tmp_path):
    assert main(["compare", str(run_dir), str(run_dir), "--out", str(tmp_path / "fig14")]) == 0
    assert (tmp_path / "fig14.png").read_bytes()[:8] == PNG_MAGIC
    assert (tmp_path / "fig14.svg").exists()


def test_list(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("scenarios (")
    assert any(line.startswith("environments (") for line in out)


def test_crosscheck_subcommand():
    proc = sim_cli("crosscheck", SMALL_ENV, "--points", 5, "--rays", 32)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["passed"] is True and report["points_tried"] == 5


@pytest.mark.slow
def test_force_replaces_run_files(run_dir, tmp_path):
    out = tmp_path / "again"
    shutil.copytree(run_dir, out)
    (out / "video.mp4").write_bytes(b"stale")
    assert main(["run", str(SMALL), "--out", str(out), "--force", "--no-video", "--duration", "0.1"]) == 0
    assert not (out / "video.mp4").exists()  # a stale video of another run does not survive
    assert len(json.loads((out / "metrics.json").read_text())["time"]) == 3


# -- chunked simulation and Ctrl-C --------------------------------------------------------------------


def test_chunked_run_equals_one_run():
    import controllers
    from sim.experiments.scenario import parse_scenario
    from sim.world.loop import World

    s = parse_scenario(SMALL)

    def world():
        return World(
            s.env, s.robots.positions_array, s.robots.effective_radii, controllers.make("visibility-power")
        )

    whole = world().run(0.5)
    joined, interrupted = simulate(world(), 0.5, chunks=3, min_chunk_steps=1)
    assert not interrupted
    for name in ("times", "positions", "coverage", "cell_areas"):
        np.testing.assert_array_equal(getattr(joined, name), getattr(whole, name), err_msg=name)
    assert joined.neighbours == whole.neighbours


def test_interrupt_keeps_finished_chunks():
    class Part:
        def __init__(self, t0, t1):
            self.times = np.array([t0, t1])
            self.positions = np.array([[[t0, 0.0]], [[t1, 0.0]]])

    class FakeWorld:
        class config:
            ctrl_dt = 0.5

        calls = 0
        steps = 0

        def run(self, duration, progress=None, stop=None):
            FakeWorld.calls += 1
            FakeWorld.steps += round(duration / FakeWorld.config.ctrl_dt)
            if FakeWorld.calls == 3:
                raise KeyboardInterrupt
            return Part((FakeWorld.calls - 1) * 1.0, FakeWorld.calls * 1.0)

    parts = []

    def fake_join(p):
        parts.extend(p)
        return p

    import sim.experiments.run as cli

    orig = cli.join_recordings
    cli.join_recordings = fake_join
    try:
        _, interrupted = simulate(FakeWorld(), 5.0, chunks=5, min_chunk_steps=1)
    finally:
        cli.join_recordings = orig
    assert interrupted and len(parts) == 2 and parts[1].times[-1] == 2.0
    assert join_recordings([]) is None


@pytest.mark.slow
def test_ctrl_c_stops_cleanly_and_keeps_what_is_finished(tmp_path):
    out = tmp_path / "run"
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sim",
            "run",
            str(SMALL),
            "--out",
            str(out),
            "--duration",
            "1000",
            "--no-video",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    deadline = time.time() + 120
    while not (out / "model.xml").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    time.sleep(8.0)  # long enough for the first chunks (200 of 20000 control steps each) to finish
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    names = {p.name for p in out.iterdir()}
    assert not any(n.startswith(".") for n in names), names  # no temp files left behind
    assert "video.mp4" not in names and "plots" not in names
    assert {"scenario.toml", "model.xml", "trajectory.npz", "metrics.json"} <= names, (names, err)
    m = json.loads((out / "metrics.json").read_text())
    assert m["interrupted"] is True and 0 < m["simulated_seconds"] < 1000
    assert len(m["time"]) == len(m["coverage"]) and m["time"][-1] == m["simulated_seconds"]


# -- bad input: message, exit code 2, nothing written --------------------------------------------------


def _bad_scenario(tmp_path, old, new):
    text = SMALL.read_text().replace(old, new)
    assert text != SMALL.read_text()
    shutil.copy(SMALL_ENV, tmp_path / SMALL_ENV.name)
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


BAD_RUNS = [
    ("missing file", lambda tmp: ["run", str(tmp / "nope.toml")], r"nope\.toml: cannot read scenario file"),
    ("unknown name", lambda tmp: ["run", "no-such-study"], r"no-such-study: no such scenario file"),
    (
        "unknown key",
        lambda tmp: ["run", str(_bad_scenario(tmp, "[run]", "[run]\nsteps = 3"))],
        r"bad\.toml: key 'run\.steps': unknown key",
    ),
    (
        "robot in the wall",
        lambda tmp: [
            "run",
            str(_bad_scenario(tmp, "[0.3, 0.3]", "[0.001, 0.3]")),
            "--set",
            "world.contact=body",
            "--set",
            "world.body_radius=0.01",
        ],
        r"bad\.toml: robot 0: .*closer than its body radius",
    ),
    (
        "unknown controller",
        lambda tmp: ["run", str(_bad_scenario(tmp, '"visibility-power"', '"warp-drive"'))],
        r"bad\.toml: key 'controller': unknown controller kind 'warp-drive'",
    ),
    ("negative seed", lambda tmp: ["run", str(SMALL), "--seed", "-1"], r"argument --seed"),
    ("seed not a number", lambda tmp: ["run", str(SMALL), "--seed", "abc"], r"argument --seed"),
    ("odd size", lambda tmp: ["run", str(SMALL), "--size", "641x480"], r"argument --size: .*even"),
    ("size not WxH", lambda tmp: ["run", str(SMALL), "--size", "big"], r"argument --size"),
    ("zero fps", lambda tmp: ["run", str(SMALL), "--fps", "0"], r"argument --fps"),
    ("infinite duration", lambda tmp: ["run", str(SMALL), "--duration", "inf"], r"argument --duration"),
    (
        "bad --set value",
        lambda tmp: ["run", str(SMALL), "--set", "run.duration=-1"],
        r"'run\.duration': must be pos",
    ),
    ("unknown --set key", lambda tmp: ["run", str(SMALL), "--set", "run.nope=1"], r"override 'run\.nope'"),
    ("--set without =", lambda tmp: ["run", str(SMALL), "--set", "run.duration"], r"expected KEY=VALUE"),
    (
        "unknown option",
        lambda tmp: ["run", str(SMALL), "--frobnicate"],
        r"unrecognized arguments: --frobnicate",
    ),
]


@pytest.mark.parametrize("label, argv, pattern", BAD_RUNS, ids=[b[0] for b in BAD_RUNS])
def test_bad_run_input(tmp_path, capsys, label, argv, pattern):
    import re

    out = tmp_path / "out"
    code = main([*argv(tmp_path), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("viscov: error: "), err
    assert re.search(pattern, lines[0]), lines[0]
    assert not out.exists()  # validated before the run directory was created


def test_bad_input_at_the_real_entry_point_has_no_traceback(tmp_path):
    out = tmp_path / "out"
    proc = sim_cli("run", str(_bad_scenario(tmp_path, "duration = 1.0", 'duration = "long"')), "--out", out)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "bad.toml: key 'run.duration': must be a number" in proc.stderr
    assert not out.exists()
    proc = sim_cli("run", "--size", "7x7")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "usage" not in proc.stderr


def test_out_dir_not_empty(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["run", str(SMALL), "--out", str(out)]) == 2
    assert "directory is not empty; pass --force" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_out_is_a_file(tmp_path, capsys):
    out = tmp_path / "file"
    out.write_text("x")
    assert main(["run", str(SMALL), "--out", str(out)]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err
    assert out.read_text() == "x"


OTHER_BAD = [
    ("no command", lambda tmp: [], r"the following arguments are required: COMMAND"),
    ("unknown command", lambda tmp: ["fly"], r"invalid choice: 'fly'"),
    ("render missing dir", lambda tmp: ["render", str(tmp / "none")], r"none: not a directory"),
    (
        "render not a run",
        lambda tmp: ["render", str(_half_run(tmp))],
        r"half: not a run directory \(no trajectory",
    ),
    ("render odd size", lambda tmp: ["render", str(_half_run(tmp)), "--size", "3x3"], r"argument --size"),
    (
        "crosscheck missing",
        lambda tmp: ["crosscheck", str(tmp / "e.json")],
        r"e\.json: cannot read environment",
    ),
    (
        "crosscheck invalid",
        lambda tmp: ["crosscheck", str(_bowtie(tmp))],
        r"bowtie\.json: .*self-intersection",
    ),
    ("compare not runs", lambda tmp: ["compare", str(tmp), "--out", str(tmp / "c")], r"not a run directory"),
]


def _half_run(tmp):
    d = tmp / "half"
    d.mkdir(exist_ok=True)
    shutil.copy(SMALL_ENV, d / "environment.json")
    (d / "scenario.toml").write_text(SMALL.read_text().replace("small-room.json", "environment.json"))
    return d


def _bowtie(tmp):
    p = tmp / "bowtie.json"
    p.write_text('{"outer": [[0, 0], [1, 1], [1, 0], [0, 1]]}')
    return p


@pytest.mark.parametrize("label, argv, pattern", OTHER_BAD, ids=[b[0] for b in OTHER_BAD])
def test_other_bad_input(tmp_path, capsys, label, argv, pattern):
    import re

    args = argv(tmp_path)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("viscov: error: "), err
    assert re.search(pattern, lines[0]), lines[0]
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # nothing written


COMMANDS = ["run", "list", "render", "compare", "crosscheck", "bench", "sweep", "reproduce", "import"]


def _subparsers():
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return sub.choices


def test_one_parser_holds_every_subcommand():
    assert sorted(_subparsers()) == sorted(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_option_is_described(command, capsys):
    """``viscov COMMAND --help`` exits 0 and every argument of COMMAND has a help text."""
    assert main([command, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: viscov {command}")
    undescribed = [a.dest for a in _subparsers()[command]._actions if a.help in (None, "", argparse.SUPPRESS)]
    assert not undescribed, undescribed
    for action in _subparsers()[command]._actions:
        for flag in action.option_strings:
            assert flag in out


BAD_OTHERS = [
    ("bench unknown suite", ["bench", "nope"], r"bench: argument suite: invalid choice: 'nope'"),
    ("bench zero repeats", ["bench", "geometry", "--repeats", "0"], r"bench: argument --repeats"),
    ("bench unknown option", ["bench", "world", "--fast"], r"unrecognized arguments: --fast"),
    ("sweep no spec", ["sweep"], r"sweep: the following arguments are required: spec"),
    ("sweep zero workers", ["sweep", "spec.toml", "--workers", "0"], r"sweep: argument --workers"),
    ("sweep missing spec", ["sweep", "no-such-spec.toml"], r"no-such-spec\.toml: cannot read sweep spec"),
    ("reproduce bad workers", ["reproduce", "--workers", "two"], r"reproduce: argument --workers"),
    ("reproduce unknown option", ["reproduce", "--bogus"], r"unrecognized arguments: --bogus"),
]


@pytest.mark.parametrize("label, argv, pattern", BAD_OTHERS, ids=[b[0] for b in BAD_OTHERS])
def test_bench_sweep_and_reproduce_bad_input_is_one_line(tmp_path, monkeypatch, capsys, label, argv, pattern):
    import re

    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("viscov: error: "), err
    assert "usage" not in err
    assert re.search(pattern, lines[0]), lines[0]
    assert not list(tmp_path.iterdir())  # nothing written


def test_failed_runs_exit_1_and_interrupts_130_with_one_line(tmp_path, monkeypatch, capsys):
    """The error mapping: RunsFailed -> 1, KeyboardInterrupt -> 130, each one line on standard error."""
    import sim.cli.sweeps as sweeps

    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "study5"\nengine = "kinematic"\n')

    def failing(*args, **kwargs):
        raise RunsFailed("1 of 2 runs failed (the other runs are stored in out; re-run to retry): k: boom")

    monkeypatch.setattr(sweeps, "run_sweep", failing)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    assert capsys.readouterr().err == "viscov: error: 1 of 2 runs failed " + (
        "(the other runs are stored in out; re-run to retry): k: boom\n"
    )

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt("finished runs are kept in out (re-run to resume)")

    monkeypatch.setattr(sweeps, "run_sweep", interrupted)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"]) == 130
    assert (
        capsys.readouterr().err == "viscov: interrupted; finished runs are kept in out (re-run to resume)\n"
    )


def test_run_prints_each_mujoco_warning_kind(tmp_path, monkeypatch, capsys):
    """MuJoCo's own handler is quiet (no MUJOCO_LOG.TXT), so the run names each warning kind it met."""
    import sim.cli.runs as runs

    real = runs.run_scenario

    def with_a_warning(*args, **kwargs):
        summary = real(*args, **kwargs)
        summary["warnings"] = ["mjWARN_CONTACTFULL: 3 time(s), first by t = 0.1 s, last info 7"]
        return summary

    monkeypatch.setattr(runs, "run_scenario", with_a_warning)
    argv = ["run", str(SMALL), "--out", str(tmp_path / "run"), "--set", "video.enabled=false"]
    assert main([*argv, "--duration", "0.1"]) == 0
    err = capsys.readouterr().err
    assert "viscov: MuJoCo warned: mjWARN_CONTACTFULL: 3 time(s)" in err
    assert not list(tmp_path.glob("**/MUJOCO_LOG.TXT"))
