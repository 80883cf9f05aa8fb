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

import contextlib
import dataclasses
import itertools
import math
import os
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers.rollout import rollout
from sim.errors import InvalidInput, RunFailure, ScenarioError, UsageError
from sim.experiments.scenario import Scenario, parse_scenario, to_toml
from sim.experiments.stopping import Convergence, stop_rule
from sim.geometry import cells, max_coverage, unlimited_radius
from sim.io import Progress, atomic_write_text, graceful_stop, held_signals, stop_requested, write_json
from sim.world import FiredEvent, Recording, World, WorldConfig, control_steps

__all__ = [
    "ENGINES",
    "NAME_BYTES",
    "PLOT_FILES",
    "RUN_FILES",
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
    "safe_name",
    "sensing_radii",
    "simulate",
]

RUN_FILES = ("scenario.toml", "environment.json", "model.xml", "trajectory.npz", "metrics.json", "video.mp4")
"""The files a run writes; ``--force`` replaces these (and :data:`PLOT_FILES` in ``plots/``) and nothing else."""

PLOT_FILES = ("coverage.png", "coverage.svg", "states.png", "states.svg")
"""The figures a run writes into ``plots/`` (:func:`sim.viz.plots.write_run_plots`); other files there are kept."""

NAME_BYTES = 96
"""Longest folder name (UTF-8 bytes) :func:`safe_name` makes from a scenario or sweep name."""

ENGINES = ("world", "kinematic")
"""How :func:`headless_recording` simulates: the MuJoCo world, or the kinematic eq.-(1) rollout."""


def sensing_radii(scenario: Scenario) -> np.ndarray:
    """The robots' radii as simulated: scaled by ``radii_scale``, and ``inf`` from R_∞ = 2·diam(A) on.

    Examples
    --------
    >>> from sim.experiments.scenario import load_scenario, with_overrides
    >>> s = with_overrides(load_scenario("study5"), {"robots.radii": [0.5, 1e12]})
    >>> sensing_radii(s).tolist()
    [0.5, inf]
    """
    r = scenario.robots.effective_radii
    return np.where(r >= unlimited_radius(scenario.env), math.inf, r)


def build_world(scenario: Scenario, *, record_every: int = 1, law=None) -> World:
    """The MuJoCo world of ``scenario``: its environment, robots, controller, density and run settings.

    ``record_every`` is the number of control steps between two records of
    :meth:`World.run`; ``law`` is a controller to run instead of the
    scenario's (tests feed it broken laws).  Every fault is a
    :class:`ScenarioError` naming the scenario file.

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
            sensing_radii(scenario),
            scenario.controller.make(env) if law is None else law,
            config=config,
            events=scenario.schedule,
        )
    except ValueError as exc:
        raise ScenarioError(f"{scenario.source or scenario.name}: {exc}") from None


def headless_recording(
    scenario: Scenario, engine: str = "world", record_every: int = 1, law=None
) -> Recording:
    """Simulate ``scenario`` without any output; the recording of a sweep run.

    ``engine`` is one of :data:`ENGINES`: ``"world"`` runs the MuJoCo world
    of :func:`build_world`; ``"kinematic"`` the eq.-(1) rollout of
    :func:`controllers.rollout.rollout` at ``ctrl_dt``, with the cells of the
    recorded samples, packed as a :class:`~sim.world.Recording`.  ``law`` is
    a controller to run instead of the scenario's (tests feed it broken laws).

    Examples
    --------
    >>> from sim.experiments.scenario import load_scenario, with_overrides
    >>> s = with_overrides(load_scenario("study5"), {"run.duration": 0.2})
    >>> rec = headless_recording(s, "kinematic")
    >>> len(rec.times), rec.sim_dt == rec.ctrl_dt == 0.1
    (3, True)
    """
    if engine == "world":
        world = build_world(scenario, record_every=record_every, law=law)
        until = (
            Convergence.of(scenario).hook(world, record_every) if scenario.run.until == "converged" else None
        )
        return world.run(scenario.run.duration, stop=stop_rule(until))
    if engine != "kinematic":
        raise ScenarioError(f"{scenario.origin}: engine must be one of {ENGINES}, got {engine!r}")
    env, run = scenario.env, scenario.run
    x0 = scenario.robots.positions_array
    r = sensing_radii(scenario)
    density = scenario.density.make(env)
    steps = control_steps(run.duration, run.ctrl_dt)
    t0 = time.perf_counter()
    schedule = scenario.schedule
    law = scenario.controller.make(env) if law is None else law
    ro = rollout(
        env,
        x0,
        r,
        law,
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
        controller=repr(law),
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

    ``stop`` is an early end of the run besides a signal (e.g. :meth:`Convergence.hook`,
    called as ``stop(world)`` after every control step); the run ends with the chunk it stopped.

    A stop signal (SIGINT or SIGTERM, :func:`sim.io.graceful_stop`) ends the
    run cleanly at the next control step: the recording up to that step is
    returned and ``interrupted`` is ``True``; a second signal stops at once
    with the chunks that finished (``None`` if not even the first did).  A
    :class:`~sim.errors.RunFailure` (a robot left A) is raised with the
    recording up to the fault as its ``recording`` attribute and the simulated
    time of the fault as ``time``.  Each chunk is a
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
    total = control_steps(duration, ctrl_dt)
    per = min(max(min_chunk_steps, math.ceil(total / max(chunks, 1))), max(max_chunk_steps, min_chunk_steps))
    parts, done, interrupted = [], 0, False
    with graceful_stop():
        try:
            while done < total and not interrupted:
                k = min(per, total - done)

                def chunk_progress(step, _total, base=done):
                    if progress is not None:
                        progress(base + step, total)

                before = world.steps
                parts.append(world.run(k * ctrl_dt, progress=chunk_progress, stop=stop_rule(stop)))
                done += k
                interrupted = stop_requested()
                if world.steps - before < k and not interrupted:
                    break  # the stop ended this chunk early: the swarm is still
        except RunFailure as exc:
            # the recording up to the fault travels with the failure, for run_scenario to keep
            partial = getattr(exc, "recording", None)
            if partial is not None and len(partial.times):
                parts.append(partial)
            exc.recording = join_recordings(parts)
            exc.time = world.time
            raise
        except KeyboardInterrupt:
            interrupted = True
        except SystemError:
            # a second stop signal that landed inside compiled (numba) code surfaces as a SystemError
            if not stop_requested():
                raise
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


def metrics_of(
    recording: Recording, scenario: Scenario, *, interrupted: bool = False, timing=None, failure=None
) -> dict:
    """The ``metrics.json`` content for a recording of ``scenario``.

    Arrays become lists when written (:func:`sim.io.write_json`); ``inf`` radii
    become ``"inf"``.  Keys: ``time``, ``coverage`` (H(t), fraction of A),
    ``max_coverage`` (C_max), ``final_coverage``, ``cell_areas`` (T x n),
    ``neighbours``, ``wall_seconds`` (the simulation), ``n``, ``radii``,
    ``controller`` (kind and parameters), ``warnings`` (MuJoCo), the run
    settings, ``world`` (the MuJoCo world as simulated: the body radius used, the
    contact model, the wall sizes), ``units`` (the environment's length unit,
    ``null`` if it names none), ``duration`` (asked), ``control_steps`` (the
    duration rounded up to whole control periods, :func:`sim.world.control_steps`),
    ``simulated_seconds`` (what the recording holds), ``interrupted``,
    ``failed`` and ``failure`` (``{"error": message, "time": seconds}`` of a run
    that stopped at a fault, else ``null``), ``until`` and ``converged_at`` (when
    the swarm became still, :class:`Convergence`, or ``None``), ``timing`` (seconds
    per phase) and ``events`` (every robot failure and arrival that fired: its time,
    robot, kind, the time it fired at, and H just before and just after it).
    ``max_coverage`` is the uniform-density bound C_max of Section 4, also for a
    non-uniform density (``density`` names it).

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
        "control_steps": control_steps(scenario.run.duration, scenario.run.ctrl_dt),
        "simulated_seconds": float(recording.times[-1]) if len(recording.times) else 0.0,
        "interrupted": bool(interrupted),
        "failed": failure is not None,
        "failure": failure,
        "until": scenario.run.until,
        # when the swarm became still (Convergence), read from the records; None if it did not
        "converged_at": Convergence.of(scenario).scan(recording.times, recording.positions),
        "density": scenario.density.kind,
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


def _save_recording(recording, out: Path, scenario, *, interrupted: bool, timing: dict, failure=None) -> None:
    # the two files belong together: a stop signal between them would keep a trajectory without metrics
    with held_signals():
        recording.save(out / "trajectory.npz")
        write_json(
            out / "metrics.json",
            metrics_of(recording, scenario, interrupted=interrupted, timing=timing, failure=failure),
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
    if not str(out).strip():
        raise UsageError("--out: an empty path")
    try:
        probe = out.resolve().parent
    except (OSError, RuntimeError) as exc:
        raise UsageError(f"--out {out}: cannot resolve it ({exc})") from None
    while not probe.exists() and not probe.is_symlink():
        probe = probe.parent
    try:
        # a real write, not os.access: root passes every access check, and /proc, /sys or a read-only
        # mount refuse the write itself
        os.rmdir(tempfile.mkdtemp(prefix=".viscov-probe-", dir=probe))
    except OSError as exc:
        raise UsageError(f"--out {out}: cannot create it ({probe}: {exc.strerror or exc})") from None


_RESERVED = {"con", "prn", "aux", "nul", *(f"com{k}" for k in range(10)), *(f"lpt{k}" for k in range(10))}


def safe_name(name: str) -> str:
    """``name`` as one safe folder name: letters, digits, ``.``, ``-`` and ``_`` only, never a path.

    Every other character (``/``, ``\\``, NUL, newlines, spaces, control and
    format characters) becomes ``_``; leading dots, dashes and underscores are dropped (no
    ``..``, no hidden folder, no option look-alike), the result is cut to
    :data:`NAME_BYTES` UTF-8 bytes, and an empty or reserved name (``CON``,
    ``NUL``, ``COM1``, ...) is prefixed with ``run-``.  The folder is therefore
    always a direct child of the output root.

    Examples
    --------
    >>> safe_name("study1"), safe_name("../x"), safe_name("/etc/passwd"), safe_name("a\\nb"), safe_name("NUL")
    ('study1', 'x', 'etc_passwd', 'a_b', 'run-NUL')
    >>> len(safe_name("é" * 500).encode()) <= NAME_BYTES, safe_name(".."), safe_name("-rf")
    (True, 'run-', 'rf')
    """
    kept = "".join(c if (c.isalnum() and c.isprintable()) or c in "._-" else "_" for c in str(name))
    kept = kept.lstrip("._-")
    while len(kept.encode("utf-8")) > NAME_BYTES:
        kept = kept[:-1]
    if not kept.strip("_") or kept.split(".")[0].lower() in _RESERVED:
        kept = f"run-{kept}"
    return kept


def default_out_dir(name: str, root: Path = Path("runs")) -> Path:
    """``root/NAME-YYYYmmdd-HHMMSS``, with ``-2``, ``-3``, ... appended if that exists: a new run directory.

    ``NAME`` is :func:`safe_name` of ``name``, so the directory is always a
    direct child of ``root``.

    Examples
    --------
    >>> default_out_dir("study1").parent.name, default_out_dir("study1").name.startswith("study1-")
    ('runs', True)
    >>> default_out_dir("../../etc").parent.name
    'runs'
    """
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = root / f"{safe_name(name)}-{stamp}"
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
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise UsageError(
            f"{run_dir / 'trajectory.npz'}: cannot load the recording ({type(exc).__name__}: {exc})"
        ) from None
    try:
        model_xml = (run_dir / "model.xml").read_text(encoding="utf-8")
        ET.fromstring(model_xml)
    except (OSError, UnicodeDecodeError, ET.ParseError) as exc:
        raise UsageError(f"{run_dir / 'model.xml'}: cannot read the model ({exc})") from None
    return SavedRun(scenario, recording, model_xml)


def _clear_run_files(out: Path) -> None:
    """Remove the files a run writes (:data:`RUN_FILES`, :data:`PLOT_FILES`); keep everything else."""
    for name in RUN_FILES:
        if (out / name).is_file() or (out / name).is_symlink():
            (out / name).unlink()
    plots = out / "plots"
    if plots.is_dir() and not plots.is_symlink():
        for name in PLOT_FILES:
            if (plots / name).is_file():
                (plots / name).unlink()
        with contextlib.suppress(OSError):
            plots.rmdir()  # only if nothing of the user's is left in it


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
    ``final_coverage``, ``max_coverage``, ``warnings`` (MuJoCo's, one line per kind; a finished run) and ``timing``.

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
    try:
        return _run_into(scenario, world, out, force=force, quiet=quiet, outputs=outputs, say=say)
    except OSError as exc:
        raise RunFailure(f"{out}: {_io_fault(exc)}; kept the files that were complete") from None


def _io_fault(exc: OSError) -> str:
    """One line for an I/O fault while writing: the file and the reason."""
    where = f"cannot write {exc.filename}" if exc.filename else "cannot write"
    return f"{where} ({exc.strerror or type(exc).__name__})"


def _run_into(scenario, world, out: Path, *, force, quiet, outputs, say) -> dict:
    """:func:`run_scenario` after the checks: write ``out``; an ``OSError`` is the caller's to report."""
    out.mkdir(parents=True, exist_ok=True)
    if force:
        _clear_run_files(out)
    atomic_write_text(out / "scenario.toml", to_toml(scenario, environment="environment.json"))
    write_json(out / "environment.json", scenario.env.to_json())
    atomic_write_text(out / "model.xml", world.xml)
    say(f"viscov: run {scenario.name!r} ({scenario.robots.n} robots, {scenario.run.duration:g} s) -> {out}")

    timing = {}
    summary = {"out": out, "interrupted": False, "timing": timing, "warnings": []}
    t0 = time.perf_counter()
    stop = Convergence.of(scenario).hook(world, 1) if scenario.run.until == "converged" else None
    try:
        with Progress("simulate", enabled=not quiet) as bar:
            recording, interrupted = simulate(world, scenario.run.duration, progress=bar, stop=stop)
    except RunFailure as exc:
        timing["simulate"] = time.perf_counter() - t0
        partial = getattr(exc, "recording", None)
        fault_time = float(getattr(exc, "time", world.time))
        if partial is None:
            raise RunFailure(f"{exc} (nothing recorded; kept scenario.toml and model.xml in {out})") from None
        failure = {"error": str(exc), "time": fault_time}
        _save_recording(partial, out, scenario, interrupted=False, timing=timing, failure=failure)
        raise RunFailure(
            f"{exc}; kept trajectory.npz and metrics.json up to t = {partial.times[-1]:.6g} s in {out}"
        ) from None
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
        summary["warnings"] = [str(w) for w in (recording.warnings or ())]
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
