"""Fault injection: SIGINT, SIGTERM and SIGKILL at random moments of ``run`` and ``sweep``, and a full disk.

Every test runs ``python -m sim`` in a subprocess of its own session (so its
workers can be found by process group), waits for files rather than fixed
times (robust under load), and then checks the invariants:

* the exit code is the documented one (130 SIGINT, 143 SIGTERM, 3 an I/O fault), with no traceback;
* no partial file: every visible file is complete (a SIGKILL may leave hidden ``.*.tmp*`` files, which
  the next sweep removes), and a stopped run keeps trajectory.npz and metrics.json together;
* no process of the session survives (workers included) and no ``viscov-run-*`` folder is left;
* a sweep resumes to exactly the runs of an uninterrupted one, without recomputing finished runs.

The random moments are drawn from a seeded generator, so a failure reproduces.
"""

from __future__ import annotations

import csv
import json
import os
import random
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sim.experiments.scenario import parse_scenario
from sim.experiments.sweep import load_spec

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "tests" / "data" / "small.toml"
SMALL_ENV = ROOT / "tests" / "data" / "small-room.json"
WAIT = 240.0  # seconds to wait for a file to appear: generous, the machine may be loaded

pytestmark = pytest.mark.slow


def start(args, tmp_path, *, fsize=None) -> subprocess.Popen:
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"), TMPDIR=str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir(exist_ok=True)

    def limit():
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return subprocess.Popen(
        [sys.executable, "-m", "sim", *map(str, args)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=limit,
    )


def wait_for(predicate, proc, timeout=WAIT) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        if proc.poll() is not None:
            return predicate()
        time.sleep(0.05)
    return False


def live_members(pgid: int) -> list[int]:
    """Processes of the session ``pgid`` that still run (zombies do not count)."""
    alive = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(int(d.name))
    return alive


def assert_no_survivors(pgid: int) -> None:
    deadline = time.monotonic() + 30
    while live_members(pgid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not live_members(pgid), "processes of the stopped command survive"


def assert_complete_run_files(out: Path, *, hidden_ok: bool = False) -> dict:
    """Every visible file of a run directory is complete; returns metrics.json (or {})."""
    names = {p.name for p in out.iterdir()} if out.is_dir() else set()
    if not hidden_ok:
        assert not [n for n in names if n.startswith(".")], names
    if "scenario.toml" in names:
        parse_scenario(out / "scenario.toml", check_controller=False)
    m = {}
    if "metrics.json" in names:
        m = json.loads((out / "metrics.json").read_text())
        assert "trajectory.npz" in names, names  # the two are written together
        traj = np.load(out / "trajectory.npz")
        assert len(traj["times"]) == len(m["time"]) == len(m["coverage"])
    return m


# -- run --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("sig, seed", [(signal.SIGINT, 1), (signal.SIGTERM, 2), (signal.SIGTERM, 3)])
def test_stop_signal_at_a_random_moment_of_a_run_keeps_the_recording(tmp_path, sig, seed):
    out = tmp_path / "run"
    proc = start(["run", SMALL, "--out", out, "--duration", "1000", "--no-video"], tmp_path)
    assert wait_for(lambda: (out / "model.xml").exists(), proc), proc.communicate()[1]
    time.sleep(random.Random(seed).uniform(0.0, 4.0))
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=WAIT)
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in err and "interrupted" in err, err
    m = assert_complete_run_files(out)
    assert m["interrupted"] is True and m["failed"] is False and 0 <= m["simulated_seconds"] < 1000
    assert_no_survivors(proc.pid)


@pytest.mark.parametrize("seed", [4, 5])
def test_stop_signal_while_starting_exits_quietly(tmp_path, seed):
    out = tmp_path / "run"
    proc = start(["run", SMALL, "--out", out, "--duration", "1000", "--no-video"], tmp_path)
    time.sleep(random.Random(seed).uniform(0.0, 2.0))
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=WAIT)
    assert proc.returncode == 143, err
    assert "Traceback" not in err, err
    assert_complete_run_files(out)


@pytest.mark.parametrize("seed", [6, 7])
def test_sigkill_at_a_random_moment_leaves_only_complete_files(tmp_path, seed):
    out = tmp_path / "run"
    proc = start(["run", SMALL, "--out", out, "--duration", "3"], tmp_path)
    assert wait_for(lambda: (out / "scenario.toml").exists(), proc)
    time.sleep(random.Random(seed).uniform(0.0, 6.0))
    proc.kill()
    proc.communicate(timeout=WAIT)
    assert_complete_run_files(out, hidden_ok=True)  # no handler runs on SIGKILL: hidden temp files may stay
    assert_no_survivors(proc.pid)


def test_file_size_limit_exits_3_and_keeps_the_complete_files(tmp_path):
    out = tmp_path / "run"
    # 30 kB: scenario.toml, environment.json and model.xml fit, trajectory.npz (or metrics.json) does not
    proc = start(["run", SMALL, "--out", out, "--no-video"], tmp_path, fsize=30_000)
    _, err = proc.communicate(timeout=WAIT)
    assert proc.returncode == 3, err
    errors = [ln for ln in err.splitlines() if ln.startswith("viscov: error: ")]
    assert len(errors) == 1 and "File too large" in errors[0] and "Traceback" not in err, err
    assert {"scenario.toml", "environment.json", "model.xml"} <= {p.name for p in out.iterdir()}
    assert_complete_run_files(out)


# -- sweep --------------------------------------------------------------------------------------------

SPEC = """
scenario = "small.toml"
seeds = [0, 1, 2, 3, 4, 5]
[set]
"run.duration" = 1.5
"""


def sweep_case(tmp_path) -> Path:
    (tmp_path / "small.toml").write_text(SMALL.read_text())
    (tmp_path / SMALL_ENV.name).write_text(SMALL_ENV.read_text())
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    return spec


def finished_keys(out: Path) -> set[str]:
    return {p.parent.name for p in out.glob("runs/*/result.json")}


def summary_rows(out: Path) -> list[dict]:
    with open(out / "summary.csv") as fh:
        return list(csv.DictReader(fh))


def assert_resumes(spec: Path, out: Path, tmp_path, before: set[str]) -> None:
    """The next invocation runs only what is missing and ends with every run, as a clean sweep would."""
    stamps = {k: (out / "runs" / k / "result.json").stat().st_mtime_ns for k in before}
    proc = start(["sweep", spec, "--out", out, "--workers", "2", "--quiet"], tmp_path)
    _, err = proc.communicate(timeout=WAIT * 2)
    assert proc.returncode == 0, err
    keys = {t.key for t in load_spec(spec).tasks()}
    assert finished_keys(out) == keys and len(summary_rows(out)) == len(keys)
    assert {k: (out / "runs" / k / "result.json").stat().st_mtime_ns for k in before} == stamps
    assert not list(out.rglob(".*.tmp*"))
    assert not list((tmp_path / "tmp").glob("viscov-run-*"))


@pytest.mark.parametrize(
    "sig, workers, seed", [(signal.SIGTERM, 2, 8), (signal.SIGINT, 2, 9), (signal.SIGTERM, 1, 10)]
)
def test_stop_signal_during_a_sweep_stops_workers_writes_the_summary_and_resumes(
    tmp_path, sig, workers, seed
):
    spec, out = sweep_case(tmp_path), tmp_path / "out"
    proc = start(["sweep", spec, "--out", out, "--workers", workers], tmp_path)
    assert wait_for(lambda: finished_keys(out), proc), proc.communicate()[1]
    time.sleep(random.Random(seed).uniform(0.0, 2.0))
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=WAIT)
    if proc.returncode == 0:  # the sweep finished before the signal landed: nothing to check but that
        return
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert_no_survivors(proc.pid)
    done = finished_keys(out)
    assert len(summary_rows(out)) == len(done)  # summary.csv written at the stop
    for d in out.glob("runs/*"):  # an unfinished run has no metrics without its finish mark
        assert (d / "result.json").exists() or not (d / "metrics.json").exists(), d
    assert not list(out.rglob(".*.tmp*")) and not list((tmp_path / "tmp").glob("viscov-run-*"))
    assert_resumes(spec, out, tmp_path, done)


@pytest.mark.parametrize("workers, seed", [(1, 11), (2, 12)])
def test_sigkill_during_a_sweep_leaves_no_workers_and_resumes(tmp_path, workers, seed):
    spec, out = sweep_case(tmp_path), tmp_path / "out"
    proc = start(["sweep", spec, "--out", out, "--workers", workers, "--quiet"], tmp_path)
    assert wait_for(lambda: finished_keys(out), proc), proc.communicate()[1]
    time.sleep(random.Random(seed).uniform(0.0, 2.0))
    proc.kill()
    _, err = proc.communicate(timeout=WAIT)
    assert_no_survivors(proc.pid)  # the workers die with their driver (PR_SET_PDEATHSIG)
    assert "Traceback" not in err, err
    assert_resumes(spec, out, tmp_path, finished_keys(out))


def test_file_size_limit_during_a_sweep_then_resume(tmp_path):
    spec, out = sweep_case(tmp_path), tmp_path / "out"
    # 8 kB: a run's metrics.json (7 kB) fits, its trajectory.npz (9 kB) does not; the runs fail (exit 1),
    # or the sweep's own files do (exit 3); either way one line, and the resume completes the sweep
    proc = start(["sweep", spec, "--out", out, "--workers", "1", "--quiet"], tmp_path, fsize=8_000)
    _, err = proc.communicate(timeout=WAIT)
    assert proc.returncode in (1, 3), err
    errors = [ln for ln in err.splitlines() if ln.startswith("viscov: error: ")]
    assert len(errors) == 1 and "Traceback" not in err, err
    assert not list(out.rglob(".*.tmp*"))
    assert_resumes(spec, out, tmp_path, finished_keys(out))


def _failing_after_a_stop(signalled: bool):
    """A command whose work fails the way an extension does when a stop signal is handled inside
    its start-up (MuJoCo's: "ImportError: initialization failed")."""
    import argparse

    from sim.io import graceful_stop

    def handler(args):
        if signalled:
            with graceful_stop():  # the first signal in a graceful stop is recorded, not raised
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.01)
        raise ImportError("initialization failed")

    parser = argparse.ArgumentParser()
    parser.set_defaults(handler=handler)
    return parser


def test_an_error_after_a_stop_signal_is_reported_as_the_stop(monkeypatch, capsys):
    """Under load a SIGTERM during `import mujoco` came out as a traceback and exit 1: after a stop
    signal, the error it caused is the interruption (exit 143), and without one it is raised."""
    from sim.cli import app

    monkeypatch.setattr(app, "build_parser", lambda: _failing_after_a_stop(True))
    assert app.main([]) == 143
    assert "interrupted" in capsys.readouterr().err
    monkeypatch.setattr(app, "build_parser", lambda: _failing_after_a_stop(False))
    with pytest.raises(ImportError):
        app.main([])


def test_a_stop_signal_during_the_mujoco_import_stops_after_it():
    """A SIGTERM while MuJoCo's extension starts: held, it is raised once the import is done (before,
    it could fail the import, or vanish).  A fresh interpreter, so that the import is real."""
    code = (
        "import os, signal, sys, threading\n"
        "from sim.io import stop_handlers\n"
        "from sim.world.mjcf import load_mujoco\n"
        "with stop_handlers():\n"
        "    threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGTERM)).start()\n"
        "    try:\n"
        "        load_mujoco()\n"
        "    except KeyboardInterrupt:\n"
        "        print('stopped after import' if 'mujoco._specs' in sys.modules else 'stopped during')\n"
    )
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=WAIT
    )
    assert done.returncode == 0, done.stderr
    # the import takes ~0.3 s; were it over before the timer, nothing is printed and the test says so
    assert done.stdout.strip() == "stopped after import", (done.stdout, done.stderr)
