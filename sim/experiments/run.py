"""One run of a scenario: build its world, simulate it, measure it and write its run directory.

A run directory holds, each file written atomically::

    scenario.toml      the resolved scenario (defaults filled in)
    environment.json   the environment, so the directory is self-contained
    model.xml          the MJCF model that was simulated
    trajectory.npz     the recording (Recording.save)
    metrics.json       time, coverage H(t), max_coverage, final_coverage, cell_areas, wall_seconds, ...

and whatever the caller's *outputs* add (the command line adds ``plots/`` and
``video.mp4`` through :mod:`sim.viz`).  Everything is checked before the
directory is created, so bad input writes nothing.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import shutil
import signal
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controllers.rollout import rollout
from sim.errors import InvalidInput, ScenarioError, UsageError
from sim.experiments.scenario import Scenario, parse_scenario, to_toml
from sim.geometry import cells, effective_radii, max_coverage
from sim.io import Progress, atomic_write_text, write_json
from sim.world import FiredEvent, Recording, World, WorldConfig

__all__ = [
    "ENGINES",
    "RUN_FILES",
    "Convergence",
    "Finished",
    "Output",
    "SavedRun",
    "build_world",
    "check_out_dir",
    "default_out_dir",
    "headless_recording",
    "join_recordings",
    "load_run",
    "metrics_of",
    "run_scenario",
    "simulate",
]

RUN_FILES = ("scenario.toml", "environment.json", "model.xml", "trajectory.npz", "metrics.json", "video.mp4")
"""The files a run writes; ``--force`` replaces these (and ``plots/``) and nothing else."""

ENGINES = ("world", "kinematic")
"""How :func:`headless_recording` simulates: the MuJoCo world, or the kinematic eq.-(1) rollout."""


@dataclass
class Convergence:
    """The stop of ``run.until = "converged"`` (Theorem 2: the swarm converges to ‖u_i‖ = 0).

    Converged: over the last ``hold`` seconds (``run.converged_hold``), every robot moved
    slower than ``speed`` (``run.converged_speed``) of its own length per second, its length
    being min(r_i, diam A) (an unlimited sensor's is diam A).  Speeds are the realised
    ones between two records, ‖x_i(t') − x_i(t)‖ / (t' − t) (in the world, ‖u_i‖ itself
    away from walls), so the same rule reads a world run while it runs and any recording
    afterwards.  Both settings are scale-free: the speed is in radii per second, and
    during ``hold`` no robot moves more than ``speed·hold`` of its radius (1 % by
    default).  ``reached_at`` is the time from which the swarm stayed that still; a run
    with ``until = "converged"`` stops ``hold`` later (``duration`` stays the cap).

    Examples
    --------
    >>> watch = Convergence(np.array([1.0, 2.0]), speed=1e-3, hold=0.2)
    >>> still = np.zeros((2, 2))
    >>> [watch.update(t, still) for t in (0.0, 0.1, 0.2, 0.3)], watch.reached_at
    ([False, False, True, True], 0.0)
    """

    lengths: np.ndarray
    speed: float
    hold: float
    reached_at: float | None = None
    last: tuple | None = field(default=None, repr=False)
    since: float | None = field(default=None, repr=False)

    @classmethod
    def of(cls, scenario: Scenario) -> Convergence:
        """The watch for ``scenario``'s robots (those that join included) and run settings."""
        joining = [e.radius for e in scenario.schedule.joins]
        r = scenario.robots.effective_radii
        if joining:
            r = np.concatenate([r, effective_radii(scenario.env, joining)])
        r = np.minimum(r, scenario.env.diameter)
        return cls(r, scenario.run.converged_speed, scenario.run.converged_hold)

    def update(self, t: float, positions) -> bool:
        """Feed the state at time ``t``; true once the swarm has been still for ``hold`` seconds."""
        x = np.asarray(positions, dtype=float)
        if self.last is not None:
            t0, x0 = self.last
            v = np.hypot(*(x - x0).T) / (t - t0)
            if np.all(v <= self.speed * self.lengths):
                self.since = t0 if self.since is None else self.since
            else:
                self.since = None
        self.last = (t, x.copy())
        # a relative 1e-9: times are sums of control periods, exact only up to round-off
        if self.since is not None and t - self.since >= self.hold * (1.0 - 1e-9):
            self.reached_at = self.since
            return True
        return False

    def scan(self, times, positions) -> float | None:
        """:attr:`reached_at` for a whole recording (the first time it holds), or ``None``."""
        for t, x in zip(times, positions, strict=True):
            if self.update(float(t), x):
                return self.reached_at
        return None

    def hook(self, world, every: int):
        """``World.run``'s ``stop``: :meth:`update` at the records (every ``every`` steps), as a recording reads."""
        self.update(world.time, world.positions)

        def stop(w) -> bool:
            return w.steps % every == 0 and self.update(w.time, w.positions)

        return stop


def build_world(scenario: Scenario, *, record_every: int = 1) -> World:
    """The MuJoCo world of ``scenario``: its environment, robots, controller, density and run settings.

    ``record_every`` is the number of control steps between two records of
    :meth:`World.run`.  Every fault is a :class:`ScenarioError` naming the
    scenario file.

    Examples
    --------
    >>> from sim.experiments.scenario import load_scenario
    >>> world = build_world(load_scenario("study5"))
    >>> world.config.ctrl_dt, len(world.positions)
    (0.1, 2)
    """
    env, run = scenario.env, scenario.run
    try:
        config = WorldConfig(
            sim_dt=run.sim_dt,
            ctrl_dt=run.ctrl_dt,
            sensing=run.sensing,
            rays=run.rays,
            density=scenario.density.make(env),
            seed=run.seed,
            mjcf=scenario.world.options(run.sim_dt),
            record_every=record_every,
        )
        return World(
            env,
            scenario.robots.positions_array,
            scenario.robots.effective_radii,
            scenario.controller.make(env),
            config=config,
            events=scenario.schedule,
        )
    except ValueError as exc:
        raise ScenarioError(f"{scenario.source or scenario.name}: {exc}") from None


def headless_recording(scenario: Scenario, engine: str = "world", record_every: int = 1) -> Recording:
    """Simulate ``scenario`` without any output; the recording of a sweep run.

    ``engine`` is one of :data:`ENGINES`: ``"world"`` runs the MuJoCo world
    of :func:`build_world`; ``"kinematic"`` the eq.-(1) rollout of
    :func:`controllers.rollout.rollout` at ``ctrl_dt``, with the cells of the
    recorded samples, packed as a :class:`~sim.world.Recording`.

    Examples
    --------
    >>> from sim.experiments.scenario import load_scenario, with_overrides
    >>> s = with_overrides(load_scenario("study5"), {"run.duration": 0.2})
    >>> rec = headless_recording(s, "kinematic")
    >>> len(rec.times), rec.sim_dt == rec.ctrl_dt == 0.1
    (3, True)
    """
    if engine == "world":
        world = build_world(scenario, record_every=record_every)
        stop = (
            Convergence.of(scenario).hook(world, record_every) if scenario.run.until == "converged" else None
        )
        return world.run(scenario.run.duration, stop=stop)
    if engine != "kinematic":
        raise ScenarioError(f"{scenario.origin}: engine must be one of {ENGINES}, got {engine!r}")
    env, run = scenario.env, scenario.run
    x0 = scenario.robots.positions_array
    r = scenario.robots.effective_radii
    density = scenario.density.make(env)
    steps = round(run.duration / run.ctrl_dt)
    t0 = time.perf_counter()
    schedule = scenario.schedule
    ro = rollout(
        env,
        x0,
        r,
        scenario.controller.make(env),
        steps=steps,
        dt=run.ctrl_dt,
        density=density,
        events=schedule,
    )
    _, r = schedule.with_joins(x0, r)
    keep = sorted(set(range(0, steps + 1, record_every)) | {steps})
    if run.until == "converged":
        # the world stops at the record where the swarm has been still for hold seconds
        watch = Convergence.of(scenario)
        end = next((k for k in keep if watch.update(k * run.ctrl_dt, ro.positions[k])), steps)
        keep = [k for k in keep if k <= end]
    areas, nbs = [], []
    for k in keep:
        live = np.arange(len(r)) if ro.alive is None else np.flatnonzero(ro.alive[k])
        a, nb = np.zeros(len(r)), [()] * len(r)
        if len(live):
            for i, c in zip(live, cells(env, ro.positions[k][live], r[live]), strict=True):
                a[i] = c.area
                nb[i] = tuple(int(live[j]) for j in c.neighbours)
        areas.append(a)
        nbs.append(tuple(nb))
    fired = [schedule.events[k] for k, *_ in ro.fired]
    return Recording(
        alive=None if ro.alive is None else ro.alive[keep],
        events=tuple(
            FiredEvent(e.time, e.robot, e.kind, step * run.ctrl_dt, before, after)
            for e, (_, step, before, after) in zip(fired, ro.fired, strict=True)
        ),
        max_coverage=float(max_coverage(env, r if ro.alive is None else r[ro.alive[-1]])),
        env=env,
        radii=np.asarray(r, dtype=float),
        times=np.asarray(keep, dtype=float) * run.ctrl_dt,
        positions=ro.positions[keep],
        coverage=ro.coverage[keep],
        cell_areas=np.asarray(areas, dtype=float).reshape(len(keep), len(r)),
        neighbours=tuple(nbs),
        controller=repr(scenario.controller.make(env)),
        wall_seconds=time.perf_counter() - t0,
        sensing="analytic",
        rays=0,
        sim_dt=run.ctrl_dt,
        ctrl_dt=run.ctrl_dt,
        seed=run.seed,
    )


def simulate(
    world: World,
    duration: float,
    *,
    progress=None,
    chunks: int = 8,
    min_chunk_steps: int = 20,
    max_chunk_steps: int = 200,
    stop=None,
):
    """Run ``world`` for ``duration`` seconds in chunks; return ``(recording, interrupted)``.

    ``stop`` is :meth:`World.run`'s early stop (e.g. :meth:`Convergence.hook`); the run
    ends with the chunk it stopped.

    Ctrl-C (``KeyboardInterrupt``) ends the run cleanly: the chunks that
    finished are returned (``interrupted`` is ``True``; the recording is
    ``None`` if not even the first chunk finished).  Each chunk is a
    :meth:`World.run` from the state the previous one left, and their
    recordings are joined (the first sample of a chunk repeats the last of the
    one before and is dropped), so an uninterrupted run records exactly what a
    single ``World.run`` would.  A chunk is ``1/chunks`` of the run, but at
    least ``min_chunk_steps`` and at most ``max_chunk_steps`` control steps, so
    Ctrl-C loses at most that much; the price is one extra record per chunk.

    Examples
    --------
    >>> import controllers
    >>> from sim.geometry import Environment
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> world = World(env, [(0.5, 0.5), (1.5, 1.2)], [0.6, 0.8], controllers.make("visibility-power"))
    >>> rec, interrupted = simulate(world, 0.2, chunks=2, min_chunk_steps=2)
    >>> len(rec.times), interrupted
    (5, False)
    """
    ctrl_dt = world.config.ctrl_dt
    total = round(duration / ctrl_dt)
    per = min(max(min_chunk_steps, math.ceil(total / max(chunks, 1))), max(max_chunk_steps, min_chunk_steps))
    parts, done, interrupted = [], 0, False
    try:
        while done < total:
            k = min(per, total - done)

            def chunk_progress(step, _total, base=done):
                if progress is not None:
                    progress(base + step, total)

            if stop is None:
                parts.append(world.run(k * ctrl_dt, progress=chunk_progress))
            else:
                before = world.steps
                parts.append(world.run(k * ctrl_dt, progress=chunk_progress, stop=stop))
                if world.steps - before < k:
                    break  # the stop ended this chunk early
            done += k
    except KeyboardInterrupt:
        interrupted = True
    return join_recordings(parts), interrupted


def join_recordings(parts: Sequence[Recording]) -> Recording | None:
    """One recording from consecutive chunks (see :func:`simulate`); ``None`` for no chunks.

    Examples
    --------
    >>> join_recordings([]) is None
    True
    """
    if not parts:
        return None
    first = parts[0]
    if len(parts) == 1:
        return first
    for a, b in itertools.pairwise(parts):
        if b.times[0] != a.times[-1] or not np.array_equal(b.positions[0], a.positions[-1]):
            raise InvalidInput(
                "recordings to join must continue each other (last sample = next first sample)"
            )
    rest = parts[1:]
    return dataclasses.replace(
        first,
        times=np.concatenate([first.times] + [p.times[1:] for p in rest]),
        positions=np.concatenate([first.positions] + [p.positions[1:] for p in rest]),
        coverage=np.concatenate([first.coverage] + [p.coverage[1:] for p in rest]),
        cell_areas=np.concatenate([first.cell_areas] + [p.cell_areas[1:] for p in rest]),
        neighbours=tuple(first.neighbours) + tuple(nb for p in rest for nb in p.neighbours[1:]),
        alive=None if first.alive is None else np.concatenate([first.alive] + [p.alive[1:] for p in rest]),
        events=tuple(e for p in parts for e in p.events),
        max_coverage=parts[-1].max_coverage,
        warnings=parts[-1].warnings,
        wall_seconds=float(sum(p.wall_seconds for p in parts)),
    )


def metrics_of(recording: Recording, scenario: Scenario, *, interrupted: bool = False, timing=None) -> dict:
    """The ``metrics.json`` content for a recording of ``scenario``.

    Arrays become lists when written (:func:`sim.io.write_json`); ``inf`` radii
    become ``"inf"``.  Keys: ``time``, ``coverage`` (H(t), fraction of A),
    ``max_coverage`` (C_max), ``final_coverage``, ``cell_areas`` (T x n),
    ``neighbours``, ``wall_seconds`` (the simulation), ``n``, ``radii``,
    ``controller`` (kind and parameters), ``warnings`` (MuJoCo), the run
    settings, ``world`` (the MuJoCo world as simulated: the body radius used, the
    contact model, the wall sizes), ``units`` (the environment's length unit,
    ``null`` if it names none), ``interrupted``, ``until`` and ``converged_at`` (when
    the swarm became still, :class:`Convergence`, or ``None``), ``timing`` (seconds per phase) and
    ``events`` (every robot failure and arrival that fired: its time, robot, kind, the time it fired
    at, and H just before and just after it).

    Examples
    --------
    >>> from sim.experiments.scenario import ASSETS, load_scenario
    >>> s = load_scenario(ASSETS.parent / "tests" / "data" / "small.toml")
    >>> m = metrics_of(build_world(s).run(0.1), s)
    >>> m["n"], len(m["coverage"]), bool(m["final_coverage"] == m["coverage"][-1])
    (3, 3, True)
    """
    cov = np.asarray(recording.coverage, dtype=float)
    return {
        "scenario": scenario.name,
        "environment": scenario.env.name,
        "n": len(recording.radii),
        "radii": np.asarray(recording.radii, dtype=float),
        "controller": {"kind": scenario.controller.kind, **scenario.controller.all_params()},
        "controller_repr": recording.controller,
        "seed": scenario.run.seed,
        "sim_dt": scenario.run.sim_dt,
        "ctrl_dt": scenario.run.ctrl_dt,
        "sensing": scenario.run.sensing,
        "rays": scenario.run.rays if scenario.run.sensing == "rays" else 0,
        "world": scenario.world.resolved(scenario.env, _all_positions(scenario), scenario.run.sim_dt),
        "units": getattr(scenario.env, "units", None),
        "duration": scenario.run.duration,
        "simulated_seconds": float(recording.times[-1]) if len(recording.times) else 0.0,
        "interrupted": bool(interrupted),
        "until": scenario.run.until,
        # when the swarm became still (Convergence), read from the records; None if it did not
        "converged_at": Convergence.of(scenario).scan(recording.times, recording.positions),
        "time": np.asarray(recording.times, dtype=float),
        "coverage": cov,
        "max_coverage": float(recording.max_coverage),
        "final_coverage": float(cov[-1]) if len(cov) else None,
        "cell_areas": np.asarray(recording.cell_areas, dtype=float),
        "neighbours": [[list(nb) for nb in step] for step in recording.neighbours],
        "wall_seconds": float(recording.wall_seconds),
        "warnings": [str(w) for w in (recording.warnings or ())],
        "timing": timing or {},
        "events": [e.to_json() for e in recording.events],
    }


def _all_positions(scenario: Scenario) -> np.ndarray:
    """The starts and the join positions: every position the world's bodies start at."""
    joins = [e.position for e in scenario.schedule.joins]
    return np.concatenate([scenario.robots.positions_array, np.reshape(joins, (-1, 2))])


@dataclass(frozen=True)
class Finished:
    """A finished simulation, as handed to each of :func:`run_scenario`'s outputs."""

    scenario: Scenario
    recording: Recording
    out: Path
    model_xml: str
    quiet: bool


Output = Callable[[Finished], dict | None]
"""Writes more files into a finished run directory; may return statistics for ``metrics.json``."""


class _DeferInterrupt:
    """Hold Ctrl-C while the trajectory and its metrics are written, then raise it.

    The two files belong together; an interrupt between them would keep a
    finished simulation's trajectory without its metrics.
    """

    def __enter__(self):
        self.caught = False
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGINT, self._hold)
        return self

    def _hold(self, signum, frame):
        self.caught = True

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
        if self.caught and exc[0] is None:
            raise KeyboardInterrupt
        return False


def _save_recording(recording, out: Path, scenario, *, interrupted: bool, timing: dict) -> None:
    with _DeferInterrupt():
        recording.save(out / "trajectory.npz")
        write_json(
            out / "metrics.json", metrics_of(recording, scenario, interrupted=interrupted, timing=timing)
        )


def check_out_dir(out: Path, *, force: bool = False, resume: bool = False) -> None:
    """:class:`UsageError` unless ``out`` can be the output directory of a run, a sweep or a reproduction.

    ``out`` must be a directory or not exist yet, and be creatable.  A run
    needs it empty, unless ``force``; a sweep or reproduction (``resume``)
    reuses what it finds there.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "keep.txt").write_text("mine")
    >>> check_out_dir(d / "new"), check_out_dir(d, resume=True)
    (None, None)
    >>> check_out_dir(d / "keep.txt", resume=True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    sim.errors.UsageError: --out .../keep.txt: exists and is not a directory
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    if not resume and out.is_dir() and any(out.iterdir()) and not force:
        raise UsageError(f"--out {out}: directory is not empty; pass --force to replace its run files")
    probe = out.resolve().parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK):
        raise UsageError(f"--out {out}: cannot create it ({probe} is not writable)")


def default_out_dir(name: str, root: Path = Path("runs")) -> Path:
    """``root/NAME-YYYYmmdd-HHMMSS``, with ``-2``, ``-3``, ... appended if that exists: a new run directory.

    Examples
    --------
    >>> default_out_dir("study1").parent.name, default_out_dir("study1").name.startswith("study1-")
    ('runs', True)
    """
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = root / f"{name}-{stamp}"
    out, k = base, 1
    while out.exists():
        k += 1
        out = base.with_name(f"{base.name}-{k}")
    return out


@dataclass(frozen=True)
class SavedRun:
    """A run directory read back: its resolved scenario, its recording and the MJCF model it simulated."""

    scenario: Scenario
    recording: Recording
    model_xml: str


def load_run(run_dir) -> SavedRun:
    """Read the run directory ``run_dir`` (what :func:`run_scenario` wrote); :class:`UsageError` if it is not one.

    The controller is not rebuilt: a saved run is drawn, not simulated again.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise UsageError(f"{run_dir}: not a directory")
    for name in ("scenario.toml", "trajectory.npz", "model.xml"):
        if not (run_dir / name).is_file():
            raise UsageError(f"{run_dir}: not a run directory (no {name})")
    scenario = parse_scenario(run_dir / "scenario.toml", check_controller=False)
    try:
        recording = Recording.load(run_dir / "trajectory.npz", scenario.env)
    except (OSError, ValueError, KeyError) as exc:
        raise UsageError(f"{run_dir / 'trajectory.npz'}: cannot load the recording ({exc})") from None
    return SavedRun(scenario, recording, (run_dir / "model.xml").read_text())


def _clear_run_files(out: Path) -> None:
    for name in RUN_FILES:
        (out / name).unlink(missing_ok=True)
    if (out / "plots").is_dir():
        shutil.rmtree(out / "plots")


def _silent(message: str) -> None:
    """The default ``say`` of :func:`run_scenario`: a library run prints nothing."""


def run_scenario(
    scenario: Scenario,
    out,
    *,
    force: bool = False,
    quiet: bool = False,
    outputs: Sequence[tuple[str, Output]] = (),
    say: Callable[[str], None] = _silent,
) -> dict:
    """Simulate ``scenario`` into the run directory ``out``; the library form of ``viscov run``.

    Everything is checked before ``out`` is created (:class:`ScenarioError` or
    :class:`UsageError` on bad input, nothing written).  After the recording
    and its metrics are saved, each ``(name, output)`` of ``outputs`` runs in
    turn; its time goes into ``metrics.json``'s ``timing[name]`` and what it
    returns into ``timing[name + "_stats"]``.  ``say`` receives one-line
    progress messages.  Returns a summary dict with ``out``, ``interrupted``,
    ``final_coverage``, ``max_coverage`` and ``timing``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from sim.experiments.scenario import ASSETS, load_scenario, with_overrides
    >>> s = load_scenario(ASSETS.parent / "tests" / "data" / "small.toml")
    >>> s = with_overrides(s, {"run.duration": 0.1, "video.enabled": False})
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "run"
    >>> summary = run_scenario(s, out, quiet=True)
    >>> sorted(p.name for p in out.iterdir())
    ['environment.json', 'metrics.json', 'model.xml', 'scenario.toml', 'trajectory.npz']
    """
    out = Path(out)
    check_out_dir(out, force=force)
    world = build_world(scenario)

    out.mkdir(parents=True, exist_ok=True)
    if force:
        _clear_run_files(out)
    atomic_write_text(out / "scenario.toml", to_toml(scenario, environment="environment.json"))
    write_json(out / "environment.json", scenario.env.to_json())
    atomic_write_text(out / "model.xml", world.xml)
    say(f"viscov: run {scenario.name!r} ({scenario.robots.n} robots, {scenario.run.duration:g} s) -> {out}")

    timing = {}
    summary = {"out": out, "interrupted": False, "timing": timing}
    t0 = time.perf_counter()
    stop = Convergence.of(scenario).hook(world, 1) if scenario.run.until == "converged" else None
    with Progress("simulate", enabled=not quiet) as bar:
        recording, interrupted = simulate(world, scenario.run.duration, progress=bar, stop=stop)
    timing["simulate"] = time.perf_counter() - t0
    if interrupted:
        summary["interrupted"] = True
        if recording is None:
            say("viscov: interrupted before the first chunk finished; kept scenario.toml and model.xml")
            return summary
        _save_recording(recording, out, scenario, interrupted=True, timing=timing)
        summary["final_coverage"] = float(recording.coverage[-1])
        summary["max_coverage"] = float(recording.max_coverage)
        say(
            f"viscov: interrupted at t = {recording.times[-1]:.3f} s; "
            f"kept trajectory.npz and metrics.json in {out}"
        )
        return summary

    try:
        _save_recording(recording, out, scenario, interrupted=False, timing=timing)
        summary["final_coverage"] = float(recording.coverage[-1])
        summary["max_coverage"] = float(recording.max_coverage)
        finished = Finished(scenario, recording, out, world.xml, quiet)
        for name, output in outputs:
            t1 = time.perf_counter()
            stats = output(finished)
            timing[name] = time.perf_counter() - t1
            if stats is not None:
                timing[f"{name}_stats"] = stats
        if outputs:
            write_json(out / "metrics.json", metrics_of(recording, scenario, timing=timing))
    except KeyboardInterrupt:
        summary["interrupted"] = True
        say(f"viscov: interrupted; kept the finished files in {out}")
    return summary
