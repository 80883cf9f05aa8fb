"""Parameter sweeps: one base scenario, a grid of overrides × seeds, run locally or on a Dask cluster.

A sweep spec is a TOML file::

    name = "radii"                        # optional; default: the file's stem
    scenario = "study3"                   # a bundled scenario name, or a path relative to this file
    engine = "world"                      # "world" (MuJoCo, sim.world) or "kinematic" (controllers.rollout)
    seeds = [0, 1]                        # optional; each value sets run.seed (default: the scenario's seed)
    record_every = 1                      # optional; control steps between two records of H, cells, positions

    [set]                                 # optional; overrides applied to every run
    "run.duration" = 10.0

    [grid]                                # optional; the cartesian product of these lists
    "robots.radii_scale" = [0.5, 1.0, 1.5]
    "controller.kind" = ["visibility-power", "geodesic-power"]
    environment = ["../environments/study1.json"]   # paths relative to this file
    "robots.count" = [4, 8]               # keeps the first N robots of the base scenario

    [[variants]]                          # optional; explicit runs, each a table of overrides
    label = "two robots"                  # optional; names the variant in summary.csv, changes nothing
    "robots.radii" = [0.5, 0.5]
    "robots.positions" = [[1.0, 1.0], [2.0, 1.0]]

The runs are ``variants × grid × seeds`` (a missing part counts as one empty
override).  Keys are the dotted scenario keys of
:func:`sim.experiments.scenario.with_overrides` (``run.sensing``,
``density.kind``, ``density.components``, ``controller.params.foo``, ...),
plus ``environment`` and ``robots.count`` described above.  Every run is
resolved and checked before the first one starts, so a typo in the spec costs
nothing.  Sweep runs are headless: ``video.enabled`` is always false.

Output directory (:mod:`sim.experiments.storage`)::

    OUT/sweep.json            the spec and the list of runs (key and overrides of each)
    OUT/summary.csv           one row per finished run, rebuilt after every sweep
    OUT/runs/KEY/             scenario.toml, environment.json, trajectory.npz, metrics.json, result.json

``KEY`` is a hash of the canonical resolved scenario (:func:`run_key`), so the
same run has the same directory in every sweep that contains it.  A run is
finished when its ``result.json`` exists, so a sweep that is interrupted
(Ctrl-C, a killed worker, a killed driver) resumes on the next invocation and
recomputes only the runs that had not finished.  Where the runs execute is
:mod:`sim.experiments.executors`' business.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from sim.errors import RunsFailed, ScenarioError, SweepError
from sim.experiments import executors, storage
from sim.experiments.run import ENGINES, check_out_dir, safe_name
from sim.experiments.scenario import (
    Scenario,
    load_scenario,
    parse_scenario,
    radius_value,
    to_dict,
    to_toml,
    with_overrides,
)
from sim.io import file_problem, held_signals, jsonable, read_toml

__all__ = [
    "KEY_FORMAT",
    "RunTask",
    "SweepSpec",
    "load_spec",
    "parse_spec",
    "run_key",
    "run_sweep",
    "run_tasks",
]

KEY_FORMAT = 1
"""Bumped when the meaning of a stored run changes, so old results are not reused by mistake."""

_SPEC_KEYS = ("name", "scenario", "engine", "seeds", "record_every", "set", "grid", "variants")


# -- the spec -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunTask:
    """One run of a sweep, self-contained so it can travel to a worker on another machine.

    Attributes
    ----------
    index : int
        Position in the sweep's run list.
    key : str
        :func:`run_key` of the resolved scenario.
    overrides : Mapping
        The overrides that distinguish this run (variant, grid and seed), as given in the spec.
    scenario_toml : str
        The resolved scenario, every default written out, its environment named ``environment.json``.
    environment_json : str
        The environment, as :meth:`sim.geometry.environment.Environment.to_json` text.
    engine : str
        One of :data:`~sim.experiments.run.ENGINES`.
    record_every : int
        Control steps between two records.
    """

    index: int
    key: str
    overrides: Mapping[str, Any]
    scenario_toml: str
    environment_json: str
    engine: str = "world"
    record_every: int = 1

    def __post_init__(self):
        object.__setattr__(self, "overrides", MappingProxyType(dict(self.overrides)))

    def scenario(self, directory) -> Scenario:
        """Write the task's files into ``directory`` and parse them back into a :class:`Scenario`."""
        directory = Path(directory)
        (directory / "environment.json").write_text(self.environment_json)
        (directory / "scenario.toml").write_text(self.scenario_toml)
        return parse_scenario(directory / "scenario.toml")

    def __reduce__(self):
        # MappingProxyType does not pickle; workers (processes, Dask) need the task by value.
        return (
            RunTask,
            (
                self.index,
                self.key,
                dict(self.overrides),
                self.scenario_toml,
                self.environment_json,
                self.engine,
                self.record_every,
            ),
        )


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec (see the module docstring for the file format).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "sq.json").write_text('{"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]}')
    >>> _ = (d / "base.toml").write_text('''
    ... name = "base"
    ... environment = "sq.json"
    ... [robots]
    ... positions = [[0.2, 0.2], [0.8, 0.7], [0.5, 0.5]]
    ... radii = [0.3, 0.2, 0.25]
    ... [controller]
    ... kind = "visibility-power"
    ... [run]
    ... duration = 1.0
    ... ''')
    >>> _ = (d / "spec.toml").write_text('''
    ... scenario = "base.toml"
    ... engine = "kinematic"
    ... seeds = [0, 1]
    ... [grid]
    ... "robots.radii_scale" = [0.5, 1.0]
    ... "robots.count" = [2, 3]
    ... ''')
    >>> spec = load_spec(d / "spec.toml")
    >>> for t in spec.tasks()[:2]:
    ...     print(dict(t.overrides))
    {'robots.radii_scale': 0.5, 'robots.count': 2, 'seed': 0}
    {'robots.radii_scale': 0.5, 'robots.count': 2, 'seed': 1}
    >>> len(spec.tasks()), len({t.key for t in spec.tasks()})
    (8, 8)
    """

    name: str
    scenario: Scenario
    engine: str = "world"
    seeds: tuple[int, ...] | None = None
    record_every: int = 1
    fixed: Mapping[str, Any] = field(default_factory=dict)
    grid: tuple[tuple[str, tuple], ...] = ()
    variants: tuple[Mapping[str, Any], ...] = ()
    source: Path | None = field(default=None, compare=False)
    base_dir: Path | None = field(default=None, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "fixed", MappingProxyType(dict(self.fixed)))
        object.__setattr__(self, "variants", tuple(MappingProxyType(dict(v)) for v in self.variants))
        if self.engine not in ENGINES:
            raise SweepError(
                f"{self._where()}: key 'engine': must be one of {', '.join(map(repr, ENGINES))}, "
                f"got {self.engine!r}"
            )
        if (
            isinstance(self.record_every, bool)
            or not isinstance(self.record_every, int)
            or self.record_every < 1
        ):
            raise SweepError(
                f"{self._where()}: key 'record_every': must be an integer >= 1, got {self.record_every!r}"
            )

    def _where(self) -> str:
        return str(self.source) if self.source is not None else f"sweep {self.name!r}"

    @property
    def default_out(self) -> Path:
        """Where ``viscov sweep`` writes without ``--out``: ``sweeps/NAME``, NAME made safe by
        :func:`~sim.experiments.run.safe_name` (always a direct child of ``sweeps``)."""
        return Path("sweeps") / safe_name(self.name)

    def combinations(self) -> list[dict]:
        """The per-run overrides, in run order: variants × grid × seeds."""
        variants = list(self.variants) or [{}]
        keys = [k for k, _ in self.grid]
        grid = [
            dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in self.grid))
        ]
        seeds = [None] if self.seeds is None else list(self.seeds)
        out = []
        for v, g, s in itertools.product(variants, grid, seeds):
            combo = {**v, **g}
            if s is not None:
                combo["seed"] = s
            out.append(combo)
        return out

    def resolve(self, overrides: Mapping[str, Any]) -> Scenario:
        """The scenario of one run: the base scenario with the ``[set]`` table and ``overrides`` applied."""
        merged = {**self.fixed, **overrides}
        where = f"{self._where()}: run {dict(overrides)!r}"
        scenario = self.scenario
        plain = {}
        for key, value in merged.items():
            if key == "label":
                continue
            if key == "seed":
                plain["run.seed"] = value
            elif key == "environment":
                # applied with the other overrides, so that positions meant for the new environment
                # are checked against it and not against the base scenario's
                plain["environment"] = _environment_path(value, self.base_dir, where)
            elif key == "robots.count":
                plain.update(_count_overrides(scenario, value, merged, where))
            else:
                plain[key] = value
        plain["video.enabled"] = False
        try:
            return with_overrides(scenario, plain)
        except ScenarioError as exc:
            raise SweepError(f"{where}: {exc}") from None

    def tasks(self) -> list[RunTask]:
        """Every run, resolved and checked, in run order.

        Raises :class:`SweepError` naming the spec and the run for an override
        the scenario rejects, and for two runs that resolve to the same scenario.
        """
        tasks, seen = [], {}
        for index, combo in enumerate(self.combinations()):
            scenario = self.resolve(combo)
            key = run_key(scenario, self.engine, self.record_every)
            if key in seen:
                raise SweepError(
                    f"{self._where()}: runs {seen[key][1]!r} and {combo!r} resolve to the same scenario "
                    f"(key {key}); remove one"
                )
            seen[key] = (index, combo)
            tasks.append(
                RunTask(
                    index=index,
                    key=key,
                    overrides=combo,
                    scenario_toml=to_toml(scenario, environment="environment.json"),
                    environment_json=json.dumps(scenario.env.to_json(), indent=1),
                    engine=self.engine,
                    record_every=self.record_every,
                )
            )
        return tasks

    def to_dict(self) -> dict:
        """A JSON-able summary of the spec (written to ``sweep.json``)."""
        return {
            "name": self.name,
            "source": str(self.source) if self.source else None,
            "scenario": self.scenario.name,
            "engine": self.engine,
            "seeds": list(self.seeds) if self.seeds is not None else None,
            "record_every": self.record_every,
            "set": jsonable(dict(self.fixed)),
            "grid": {k: jsonable(list(v)) for k, v in self.grid},
            "variants": [jsonable(dict(v)) for v in self.variants],
        }


def _environment_path(value, base_dir, where: str) -> str:
    """The absolute path of an ``environment`` override (relative paths are resolved against the spec's directory)."""
    if not isinstance(value, str | os.PathLike):
        raise SweepError(f"{where}: key 'environment': must be a path string, got {value!r}")
    path = Path(value)
    if not path.is_absolute():
        if base_dir is None:
            raise SweepError(f"{where}: key 'environment': relative path {value!r} needs a spec file")
        path = Path(base_dir) / path
    problem = file_problem(path)
    if problem:
        raise SweepError(f"{where}: key 'environment': {path}: {problem}")
    return str(path.resolve())


def _count_overrides(scenario: Scenario, value, merged: Mapping, where: str) -> dict:
    """Overrides that keep the first ``value`` robots of ``scenario``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise SweepError(f"{where}: key 'robots.count': must be an integer, got {value!r}")
    if "robots.positions" in merged or "robots.radii" in merged:
        raise SweepError(f"{where}: key 'robots.count' cannot be combined with robots.positions/robots.radii")
    n = scenario.robots.n
    if not 1 <= value <= n:
        raise SweepError(
            f"{where}: key 'robots.count': must be between 1 and {n} (the base scenario's robots)"
        )
    radii = [radius_value(r) for r in scenario.robots.radii[:value]]
    return {"robots.positions": [list(p) for p in scenario.robots.positions[:value]], "robots.radii": radii}


def run_key(scenario: Scenario, engine: str = "world", record_every: int = 1) -> str:
    """The hash that names a run: SHA-256 of the canonical resolved scenario, 16 hex digits.

    The canonical form is the scenario's TOML dict with the environment replaced
    by its geometry (so moving or renaming the file does not matter, editing it
    does) and without the fields that do not change the simulation (``name``,
    ``description``, ``video``), plus the engine and the record interval.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "sq.json").write_text('{"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]}')
    >>> _ = (d / "s.toml").write_text('''
    ... name = "a"
    ... environment = "sq.json"
    ... [robots]
    ... positions = [[0.2, 0.2]]
    ... radii = [0.3]
    ... [controller]
    ... kind = "visibility-power"
    ... [run]
    ... duration = 1.0
    ... ''')
    >>> s = parse_scenario(d / "s.toml")
    >>> run_key(s) == run_key(with_overrides(s, {"name": "b", "video.fps": 10}))
    True
    >>> run_key(s) == run_key(with_overrides(s, {"run.seed": 1}))
    False
    """
    data = to_dict(scenario)
    for k in ("name", "description", "video"):
        data.pop(k, None)
    env = scenario.env.to_json()
    data["environment"] = {"outer": env["outer"], "holes": env["holes"]}
    canonical = {"format": KEY_FORMAT, "engine": engine, "record_every": record_every, "scenario": data}
    text = json.dumps(jsonable(canonical), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_spec(path) -> SweepSpec:
    """Read and check the sweep spec file ``path`` (see the module docstring)."""
    path = Path(path)
    data = read_toml(path, SweepError, "sweep spec")
    return parse_spec(data, source=path.resolve(), base_dir=path.resolve().parent)


def parse_spec(data: Mapping, *, source=None, base_dir=None, scenario: Scenario | None = None) -> SweepSpec:
    """Build a :class:`SweepSpec` from a TOML-shaped mapping.

    ``scenario`` may be given instead of the ``scenario`` key (the library
    form used by :mod:`sim.experiments.reproduction`).  Unknown keys, wrong types and an
    unknown scenario raise :class:`SweepError` naming the file and key.
    """
    where = str(source) if source is not None else "sweep spec"
    if not isinstance(data, Mapping):
        raise SweepError(f"{where}: expected a table")
    unknown = sorted(set(data) - set(_SPEC_KEYS))
    if unknown:
        raise SweepError(f"{where}: key '{unknown[0]}': unknown key (known keys: {', '.join(_SPEC_KEYS)})")
    name = data.get("name", Path(source).stem if source is not None else "sweep")
    if not isinstance(name, str) or not name.strip():
        raise SweepError(f"{where}: key 'name': must be a non-empty string")
    if scenario is None:
        ref = data.get("scenario")
        if not isinstance(ref, str):
            raise SweepError(f"{where}: key 'scenario': must be a scenario name or path, got {ref!r}")
        candidate = Path(ref)
        if base_dir is not None and not candidate.is_absolute() and (Path(base_dir) / candidate).exists():
            candidate = Path(base_dir) / candidate
        try:
            scenario = load_scenario(candidate if candidate.exists() else ref)
        except ScenarioError as exc:
            raise SweepError(f"{where}: key 'scenario': {exc}") from None
    elif "scenario" in data:
        raise SweepError(f"{where}: key 'scenario': given twice (in the table and as an argument)")
    seeds = data.get("seeds")
    if seeds is not None:
        ok = (
            isinstance(seeds, list)
            and seeds
            and all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)
        )
        if not ok or any(s < 0 for s in seeds):
            raise SweepError(
                f"{where}: key 'seeds': must be a non-empty array of integers >= 0, got {seeds!r}"
            )
        if len(set(seeds)) != len(seeds):
            raise SweepError(f"{where}: key 'seeds': has repeated values {seeds!r}")
        seeds = tuple(seeds)
    fixed = data.get("set", {})
    if not isinstance(fixed, Mapping):
        raise SweepError(f"{where}: key 'set': must be a table of overrides")
    grid_raw = data.get("grid", {})
    if not isinstance(grid_raw, Mapping):
        raise SweepError(f"{where}: key 'grid': must be a table of arrays")
    grid = []
    for k, values in grid_raw.items():
        if not isinstance(values, list) or not values:
            raise SweepError(f"{where}: key 'grid.{k}': must be a non-empty array of values, got {values!r}")
        if k == "seed" or k == "run.seed":
            raise SweepError(f"{where}: key 'grid.{k}': use the top-level 'seeds' array for seeds")
        grid.append((str(k), tuple(values)))
    variants = data.get("variants", [])
    if not isinstance(variants, list) or not all(isinstance(v, Mapping) for v in variants):
        raise SweepError(f"{where}: key 'variants': must be an array of tables ([[variants]])")
    for k, v in enumerate(variants):
        if "label" in v and not isinstance(v["label"], str):
            raise SweepError(f"{where}: key 'variants[{k}].label': must be a string, got {v['label']!r}")
        clash = set(v) & {g for g, _ in grid}
        if clash:
            raise SweepError(f"{where}: key 'variants[{k}].{sorted(clash)[0]}': is also a grid key")
    spec = SweepSpec(
        name=name,
        scenario=scenario,
        engine=data.get("engine", SweepSpec.engine),
        seeds=seeds,
        record_every=data.get("record_every", SweepSpec.record_every),
        fixed=dict(fixed),
        grid=tuple(grid),
        variants=tuple(dict(v) for v in variants),
        source=Path(source) if source is not None else None,
        base_dir=Path(base_dir) if base_dir is not None else None,
    )
    return spec


# -- running ----------------------------------------------------------------------------------------


def run_sweep(
    spec,
    out_dir,
    workers: int | None = None,
    scheduler: str | None = None,
    *,
    run_fn: Callable[[RunTask], Mapping] | None = None,
    progress: Callable[[int, int], None] | None = None,
    retries: int = 1,
) -> list[dict]:
    """Run every unfinished run of ``spec`` into ``out_dir``; return all results in run order.

    Parameters
    ----------
    spec : SweepSpec or path
        The sweep, or the path of its TOML spec.
    out_dir : path
        Created if missing.  Runs already finished there are not run again.
    workers : int, optional
        Local worker processes; default one per core.  ``1`` runs in this
        process, one run after another.
    scheduler : str, optional
        Address of an existing Dask distributed scheduler (``tcp://host:8786``),
        or a ``distributed.Client`` / ``LocalCluster`` object; then ``workers``
        is ignored.  Needs the optional extra ``viscov[dask]``.
    run_fn : callable, optional
        ``run_fn(task) -> payload``; default :func:`sim.experiments.executors.execute_task`.  Must be
        importable by the workers (a module-level function).
    progress : callable, optional
        ``progress(done, total)`` after each finished run.
    retries : int
        How often a run whose local worker process died is started again on a
        fresh worker before it is reported as failed.

    Returns
    -------
    list of dict
        The ``result.json`` of every run, in run order.

    Raises
    ------
    SweepError
        For a bad spec or output directory, before anything runs.
    RunsFailed
        After the sweep, when some runs failed (the message lists them; every
        other run is stored).
    KeyboardInterrupt
        On Ctrl-C, after the summary was rebuilt from the runs finished so far;
        its message says where they are.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "sq.json").write_text('{"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]}')
    >>> _ = (d / "base.toml").write_text('''
    ... name = "base"
    ... environment = "sq.json"
    ... [robots]
    ... positions = [[0.3, 0.3], [0.6, 0.6]]
    ... radii = [0.2, 0.3]
    ... [controller]
    ... kind = "visibility-power"
    ... [run]
    ... duration = 0.2
    ... ctrl_dt = 0.1
    ... ''')
    >>> _ = (d / "spec.toml").write_text('''
    ... scenario = "base.toml"
    ... engine = "kinematic"
    ... [grid]
    ... "robots.radii_scale" = [0.5, 1.0]
    ... ''')
    >>> results = run_sweep(d / "spec.toml", d / "out", workers=1)
    >>> [r["overrides"] for r in results]
    [{'robots.radii_scale': 0.5}, {'robots.radii_scale': 1.0}]
    >>> (d / "out" / "summary.csv").read_text().splitlines()[0].split(",")[:3]
    ['robots.radii_scale', 'key', 'engine']
    """
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    tasks = spec.tasks()
    out = Path(out_dir)
    check_out_dir(out, resume=True)
    out.mkdir(parents=True, exist_ok=True)
    storage.write_manifest(out, spec.to_dict(), tasks)
    return run_tasks(
        tasks, out, workers=workers, scheduler=scheduler, run_fn=run_fn, progress=progress, retries=retries
    )


def run_tasks(
    tasks: Sequence[RunTask],
    out_dir,
    workers: int | None = None,
    scheduler=None,
    *,
    run_fn: Callable[[RunTask], Mapping] | None = None,
    progress: Callable[[int, int], None] | None = None,
    retries: int = 1,
) -> list[dict]:
    """Run the unfinished ``tasks`` into ``out_dir/runs``; rebuild ``out_dir/summary.csv``; return the results.

    The engine of :func:`run_sweep`, for callers that gather tasks from
    several specs (:mod:`sim.experiments.reproduction`).  Tasks with the same key are run
    once.  Parameters, errors and Ctrl-C behave as in :func:`run_sweep`.
    """
    run_fn = run_fn or executors.execute_task
    out = Path(out_dir)
    check_out_dir(out, resume=True)
    unique: dict[str, RunTask] = {}
    for t in tasks:
        unique.setdefault(t.key, t)
    tasks = list(unique.values())
    out.mkdir(parents=True, exist_ok=True)
    executors.remove_stale_temp()
    storage.remove_partial(out, tasks)
    todo = [t for t in tasks if storage.finished(out, t) is None]
    total, done = len(tasks), len(tasks) - len(todo)
    failures: dict[str, str] = {}

    def finish(task: RunTask, payload=None, error: BaseException | str | None = None):
        nonlocal done
        if error is None:
            try:
                # a stop signal waits until the run's files and its finish mark (result.json) are written
                with held_signals():
                    storage.store(out, task, payload)
            except (SweepError, TypeError, ValueError) as exc:
                error = exc
        if error is not None:
            failures[task.key] = (
                f"{type(error).__name__}: {error}" if isinstance(error, BaseException) else error
            )
            return
        done += 1
        if progress is not None:
            progress(done, total)

    if progress is not None:
        progress(done, total)
    try:
        if todo:
            if scheduler is not None:
                executors.run_dask(todo, run_fn, scheduler, finish)
            elif (workers or os.cpu_count() or 1) <= 1 or len(todo) == 1:
                executors.run_serial(todo, run_fn, finish)
            else:
                executors.run_pool(todo, run_fn, workers or os.cpu_count() or 1, finish, retries)
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"finished runs are kept in {out} (re-run to resume)") from None
    finally:
        executors.remove_stale_temp()  # the folders of workers stopped mid-run
        storage.write_summary(out, tasks)
    if failures:
        lines = [f"{k} {dict(t.overrides)!r}: {failures[k]}" for t in tasks if (k := t.key) in failures]
        raise RunsFailed(
            f"{len(failures)} of {total} runs failed (the other runs are stored in {out}; "
            f"re-run to retry): " + "; ".join(lines)
        )
    return storage.read_results(out, tasks)
