"""Reading a scenario: TOML file (or table) to a checked :class:`~sim.experiments.scenario.Scenario`.

Every table rejects keys it does not know, and every value is type-checked; a
:class:`~sim.errors.ScenarioError` names the file and the dotted key, in one
line.  Paths are resolved against the scenario file, so a scenario can be run
from any directory.  The run settings are checked by
:class:`~sim.world.WorldConfig` itself and the fault restated at the file's key.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from controllers.events import EVENT_KINDS, JOIN, Schedule
from sim.errors import InvalidEnvironment, InvalidParameter, ScenarioError
from sim.experiments.scenario.schema import (
    AUTO,
    DENSITY_KINDS,
    MAX_CONTROL_STEPS,
    MAX_FPS,
    MAX_FRAMES,
    MAX_SUBSTEPS,
    MIN_SEPARATION,
    RUN_UNTIL,
    ControllerSpec,
    DensitySpec,
    EventSpec,
    GaussianSpec,
    RobotsSpec,
    RunSpec,
    Scenario,
    VideoSpec,
    WorldSpec,
    law_defaults,
    parse_size,
)
from sim.experiments.scenario.writer import to_dict
from sim.geometry import Environment
from sim.io import file_problem, is_infinity, read_toml
from sim.world import CONTACTS, WorldConfig, control_steps, substeps

__all__ = [
    "ASSETS",
    "DEFAULT_SCENARIO",
    "bundled_environments",
    "bundled_scenarios",
    "catalogue",
    "load_scenario",
    "parse_scenario",
    "with_overrides",
]


def _assets() -> Path:
    package = Path(__file__).resolve().parents[2]  # the sim package
    installed = package / "assets"  # a wheel or sdist install: the package data of sim.assets
    return installed if installed.is_dir() else package.parent / "assets"  # a checkout


ASSETS = _assets()
"""The bundled ``assets`` directory (scenarios, environments and sweep specs): ``sim/assets`` in an
installed package, ``assets/`` at the top of a checkout (also what an editable install uses)."""

DEFAULT_SCENARIO = "study1"
"""The scenario ``python -m sim run`` uses without an argument: the paper's simulation study 1."""


# -- bundled assets ---------------------------------------------------------------


def bundled_scenarios() -> list[Path]:
    """The bundled scenario files, sorted by name.

    Examples
    --------
    >>> all(p.suffix == ".toml" for p in bundled_scenarios())
    True
    """
    return sorted((ASSETS / "scenarios").glob("*.toml"))


def bundled_environments() -> list[Path]:
    """The bundled environment files, sorted by name.

    Examples
    --------
    >>> all(p.parent.name == "environments" for p in bundled_environments())
    True
    """
    d = ASSETS / "environments"
    return sorted(p for p in d.iterdir() if p.suffix in (".json", ".geojson", ".wkt")) if d.is_dir() else []


def catalogue() -> list[str]:
    """The lines of ``viscov list``: every bundled scenario and environment, with what it holds.

    Examples
    --------
    >>> catalogue()[0].startswith("scenarios (")
    True
    """
    scen = bundled_scenarios()
    envs = bundled_environments()
    w = max([len(p.stem) for p in scen + envs] + [8])
    lines = [f"scenarios ({len(scen)}):"]
    for path in scen:
        try:
            s = parse_scenario(path, check_controller=False)
            desc = f" - {s.description}" if s.description else ""
            lines.append(
                f"  {path.stem:<{w}} {s.robots.n:>3} robots  {s.controller.kind:<22} "
                f"env {s.env.name:<14} {s.run.duration:g} s{desc}"
            )
        except ScenarioError as exc:
            lines.append(f"  {path.stem:<{w}} (invalid: {exc})")
    lines.append(f"environments ({len(envs)}):")
    for path in envs:
        try:
            e = Environment.from_file(path)
            area = f"{e.area:.4g}" + (f" {e.units}²" if e.units else "")
            cleaned = f"  ({e.cleaning.summary()})" if e.cleaning else ""
            lines.append(
                f"  {path.stem:<{w}} area {area:<8} {len(e.vertices):>3} vertices  "
                f"{len(e.holes)} holes  {len(e.reflex_vertices)} reflex{cleaned}"
            )
        except InvalidEnvironment as exc:
            lines.append(f"  {path.stem:<{w}} (invalid: {exc})")
    return lines


def load_scenario(path_or_name, *, check_controller: bool = True) -> Scenario:
    """Load a scenario from a file path or a bundled name.

    A bare name without a directory part or ``.toml`` suffix (``"study1"``) is
    looked up as ``assets/scenarios/NAME.toml``; anything else is a path.

    Examples
    --------
    >>> load_scenario("no-such-study")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    sim.errors.ScenarioError: no-such-study: no such scenario file, and no bundled scenario of that name ...
    """
    text = str(path_or_name)
    path = Path(text)
    if not path.exists() and path.suffix != ".toml" and "/" not in text and "\\" not in text:
        bundled = ASSETS / "scenarios" / f"{text}.toml"
        if bundled.exists():
            path = bundled
        else:
            names = ", ".join(p.stem for p in bundled_scenarios()) or "none"
            raise ScenarioError(
                f"{text}: no such scenario file, and no bundled scenario of that name (bundled: {names})"
            )
    return parse_scenario(path, check_controller=check_controller)


def parse_scenario(path, *, check_controller: bool = True) -> Scenario:
    """Parse and check the scenario file ``path``.

    ``check_controller`` builds the controller once through
    ``controllers.make`` so an unknown parameter is reported now, with the
    file and key, instead of after the run directory exists.  The kind itself
    is always checked (its law gives the defaults of ``gain`` and ``max_speed``).

    Examples
    --------
    >>> small = ASSETS.parent / "tests" / "data" / "small.toml"
    >>> parse_scenario(small).robots.n
    3
    """
    path = Path(path)
    data = read_toml(path, ScenarioError, "scenario file")
    return _from_table(
        data, source=path.resolve(), base=path.resolve().parent, check_controller=check_controller
    )


def with_overrides(
    scenario: Scenario, overrides: Mapping[str, Any], *, check_controller: bool = True
) -> Scenario:
    """A copy of ``scenario`` with dotted keys replaced, checked exactly like a file.

    Keys are TOML paths, e.g. ``"run.duration"``, ``"robots.radii_scale"``,
    ``"controller.kind"``, ``"controller.params.foo"``, ``"video.enabled"``,
    ``"name"``.  Values are what the TOML file would hold (``"inf"`` for an
    unlimited radius).  An unknown key or a bad value raises
    :class:`~sim.errors.ScenarioError` naming the key.  This is the mechanism
    sweeps use to vary one scenario.

    Examples
    --------
    >>> small = parse_scenario(ASSETS.parent / "tests" / "data" / "small.toml")
    >>> with_overrides(small, {"run.seed": 3}).run.seed
    3
    >>> with_overrides(small, {"run.sed": 3})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    sim.errors.ScenarioError: .../small.toml: override 'run.sed': unknown key
    """
    where = scenario.origin
    data = to_dict(scenario)
    for key, value in overrides.items():
        parts = str(key).split(".")
        node = data
        for depth, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None and parts[: depth + 1] == ["controller", "params"]:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ScenarioError(
                    f"{where}: override {key!r}: {'.'.join(parts[: depth + 1])!r} is not a table"
                )
            node = child
        leaf = parts[-1]
        known = leaf in node or parts[:-1] == ["controller", "params"] or _optional_key(parts)
        if not known:
            raise ScenarioError(f"{where}: override {key!r}: unknown key")
        node[leaf] = value
    return _from_table(
        data, source=scenario.source, base=None, check_controller=check_controller, label=where
    )


def _optional_key(parts: list[str]) -> bool:
    """Keys that are valid in a file but absent from the written table when empty."""
    return parts in (["controller", "params"], ["density", "components"], ["events"])


# -- parsing ------------------------------------------------------------------------


class _Table:
    """Typed access to one TOML table; remembers which keys were read to reject the rest."""

    def __init__(self, data, key: str, label: str):
        self.key = key
        self.label = label
        if not isinstance(data, dict):
            raise self.error(key, f"must be a table, got {_kind(data)}")
        self.data = data
        self.used: set[str] = set()

    def dotted(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def error(self, key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.label}: key '{key}': {msg}")

    def raw(self, name: str, default=...):
        self.used.add(name)
        if name not in self.data:
            if default is ...:
                raise ScenarioError(f"{self.label}: missing key '{self.dotted(name)}'")
            return default
        return self.data[name]

    def string(self, name: str, default=..., choices=None) -> str:
        v = self.raw(name, default)
        if not isinstance(v, str):
            raise self.error(self.dotted(name), f"must be a string, got {_kind(v)}")
        if choices is not None and v not in choices:
            raise self.error(self.dotted(name), f"must be one of {', '.join(map(repr, choices))}, got {v!r}")
        return v

    def number(self, name: str, default=..., positive=False) -> float:
        v = self.raw(name, default)
        return _number(v, self.dotted(name), self, positive=positive)

    def limit(self, name: str, default) -> float:
        """A positive number or ``inf`` (also spelled ``"inf"``): a cap, ``inf`` for none."""
        v = self.raw(name, default)
        if is_infinity(v):
            return math.inf
        return _number(v, self.dotted(name), self, positive=True)

    def auto(self, name: str, default, positive=True) -> float | None:
        """A positive number, or ``"auto"`` (``None``): the default the world works out for the map."""
        v = self.raw(name, AUTO if default is None else default)
        if v == AUTO:
            return None
        return _number(v, self.dotted(name), self, positive=positive)

    def integer(self, name: str, default=..., minimum=None) -> int:
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(self.dotted(name), f"must be an integer, got {_kind(v)}")
        if minimum is not None and v < minimum:
            raise self.error(self.dotted(name), f"must be at least {minimum}, got {v}")
        return v

    def boolean(self, name: str, default=...) -> bool:
        v = self.raw(name, default)
        if not isinstance(v, bool):
            raise self.error(self.dotted(name), f"must be true or false, got {_kind(v)}")
        return v

    def table(self, name: str, default=...) -> _Table:
        v = self.raw(name, default)
        return _Table(v, self.dotted(name), self.label)

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise self.error(self.dotted(unknown[0]), "unknown key" + _suggest(unknown[0], self.used))


def _suggest(name: str, known) -> str:
    close = difflib.get_close_matches(name, sorted(known), n=1)
    return f" (did you mean '{close[0]}'?)" if close else f" (known keys: {', '.join(sorted(known))})"


def _kind(v) -> str:
    if isinstance(v, int) and not isinstance(v, bool) and abs(v) >= 10**30:
        return f"an integer of {len(str(abs(v)))} digits"
    if isinstance(v, bool):
        return f"boolean {str(v).lower()}"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return "an array"
    if isinstance(v, str):
        return f"string {v!r}"
    return f"{type(v).__name__} {v!r}"


def _number(v, key, table: _Table, *, positive=False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise table.error(key, f"must be a number, got {_kind(v)}")
    try:
        x = float(v)
    except OverflowError:
        raise table.error(
            key, f"must be a finite number, got an integer of {len(str(abs(v)))} digits"
        ) from None
    if not math.isfinite(x):
        raise table.error(key, f"must be finite, got {x}")
    if positive and not x > 0:
        raise table.error(key, f"must be positive, got {x}")
    return x


def _from_table(data: dict, *, source, base, check_controller: bool, label: str | None = None) -> Scenario:
    label = label or (str(source) if source is not None else "scenario")
    top = _Table(data, "", label)
    name = top.string("name")
    if not name.strip():
        raise top.error("name", "must not be empty")
    description = top.string("description", "")
    env_path, env = _environment(top, base)

    robots = _parse_robots(top.table("robots"), env)
    controller = _parse_controller(top.table("controller"))
    run = _parse_run(top.table("run"))
    density = _parse_density(top.table("density", {}))
    video = _parse_video(top.table("video", {}))
    world = _parse_world(top.table("world", {}), run.sim_dt)
    events = _parse_events(top, env, robots, run.duration)
    top.done()
    frames = run.duration * video.fps / video.speed
    if not frames <= MAX_FRAMES:
        raise top.error(
            "video.speed",
            f"gives {frames:.3g} video frames for run.duration = {run.duration:g} s at {video.fps} fps; "
            f"at most {MAX_FRAMES:.0e} (raise video.speed or lower video.fps)",
        )

    scenario = Scenario(
        name=name,
        environment=env_path,
        robots=robots,
        controller=controller,
        run=run,
        density=density,
        video=video,
        world=world,
        description=description,
        events=events,
        source=source,
        env=env,
    )
    if density.kind != "uniform":
        try:
            density.make(env)
        except ValueError as exc:
            raise top.error("density", str(exc)) from None
    if check_controller:
        try:
            controller.make(env)
        except (ValueError, TypeError) as exc:
            raise ScenarioError(f"{label}: key 'controller': {exc}") from None
    return scenario


def _parse_world(t: _Table, sim_dt: float) -> WorldSpec:
    d = WorldSpec()
    world = WorldSpec(
        body_radius=t.auto("body_radius", d.body_radius),
        contact=t.string("contact", d.contact, choices=CONTACTS),
        friction=t.number("friction", d.friction),
        wall_height=t.auto("wall_height", d.wall_height),
        wall_thickness=t.auto("wall_thickness", d.wall_thickness),
        contact_timeconst=t.auto("contact_timeconst", d.contact_timeconst),
        contact_dampratio=t.number("contact_dampratio", d.contact_dampratio, positive=True),
        contact_width=t.auto("contact_width", d.contact_width),
    )
    if world.friction < 0:
        raise t.error("world.friction", f"must be at least 0, got {world.friction}")
    t.done()
    try:
        world.options(sim_dt)
    except InvalidParameter as exc:
        raise t.error("world", str(exc)) from None
    return world


def _environment(top: _Table, base) -> tuple[Path, Environment]:
    """The ``environment`` key: its absolute path and the environment loaded from it."""
    env_text = top.string("environment")
    env_path = Path(env_text)
    if not env_path.is_absolute():
        if base is None:
            raise top.error(
                "environment", f"relative path {env_text!r} needs a scenario file to resolve against"
            )
        env_path = base / env_path
    problem = file_problem(env_path)
    if problem:
        raise top.error("environment", f"{env_path}: {problem}")
    env_path = env_path.resolve()
    try:
        return env_path, Environment.from_file(env_path)
    except InvalidEnvironment as exc:
        raise top.error("environment", str(exc)) from None


def _parse_robots(t: _Table, env: Environment) -> RobotsSpec:
    pos_raw = t.raw("positions")
    if not isinstance(pos_raw, list) or not pos_raw:
        raise t.error("robots.positions", f"must be a non-empty array of [x, y] pairs, got {_kind(pos_raw)}")
    positions = []
    for i, p in enumerate(pos_raw):
        key = f"robots.positions[{i}]"
        if not isinstance(p, list) or len(p) != 2:
            raise t.error(key, f"must be an [x, y] pair, got {_kind(p)}")
        xy = tuple(_number(c, key, t) for c in p)
        if not env.contains(xy):
            raise t.error(key, f"robot {i} at {list(xy)} is outside the environment {env.name!r}")
        positions.append(xy)
    _check_apart(positions, env, t)

    radii_raw = t.raw("radii")
    if not isinstance(radii_raw, list):
        raise t.error("robots.radii", f'must be an array of numbers or "inf", got {_kind(radii_raw)}')
    if len(radii_raw) != len(positions):
        raise t.error(
            "robots.radii", f"has {len(radii_raw)} entries but robots.positions has {len(positions)}"
        )
    radii = [_radius(r, f"robots.radii[{i}]", t) for i, r in enumerate(radii_raw)]
    scale = t.number("radii_scale", RobotsSpec.radii_scale, positive=True)
    t.done()
    return RobotsSpec(positions=tuple(positions), radii=tuple(radii), radii_scale=scale)


def _check_apart(positions, env: Environment, t: _Table) -> None:
    """Refuse robots closer than :data:`MIN_SEPARATION` · diam(A): coincident robots never separate."""
    x = np.asarray(positions, dtype=float)
    limit = MIN_SEPARATION * env.diameter
    for i in range(1, len(x)):
        d = np.hypot(*(x[:i] - x[i]).T)
        j = int(np.argmin(d))
        if d[j] <= limit:
            where = "at the same point as" if d[j] == 0 else f"{d[j]:.3g} from"
            raise t.error(
                f"robots.positions[{i}]",
                f"robot {i} at {list(positions[i])} is {where} robot {j}, within "
                f"{MIN_SEPARATION:g}·diam(A) = {limit:.3g}: coincident robots never separate; start them apart",
            )


def _radius(r, key: str, t: _Table) -> float:
    if is_infinity(r):
        return math.inf
    if isinstance(r, bool) or not isinstance(r, int | float):
        raise t.error(key, f'must be a positive number or "inf", got {_kind(r)}')
    try:
        r = float(r)
    except OverflowError:
        return math.inf  # an integer beyond the float range is a radius beyond R_∞: unlimited
    if not (math.isfinite(r) and r > 0):
        raise t.error(key, f'must be a positive number or "inf", got {r}')
    return r


def _parse_events(top: _Table, env: Environment, robots: RobotsSpec, duration: float) -> tuple:
    """``[[events]]``: each entry's keys type-checked here, the schedule's rules by
    :class:`controllers.events.Schedule`, restated at the entry's key."""
    raw = top.raw("events", [])
    if not isinstance(raw, list):
        raise top.error("events", f"must be an array of tables [[events]], got {_kind(raw)}")
    events = []
    for k, entry in enumerate(raw):
        t = _Table(entry, f"events[{k}]", top.label)
        time = t.number("time")
        if not 0 <= time <= duration:
            raise t.error(
                t.dotted("time"), f"must be between 0 and run.duration = {duration:g} s, got {time:g}"
            )
        robot = t.integer("robot", minimum=0)
        kind = t.string("kind", choices=EVENT_KINDS)
        position = radius = None
        if kind == JOIN:
            p = t.raw("position")
            if not isinstance(p, list) or len(p) != 2:
                raise t.error(t.dotted("position"), f"must be an [x, y] pair, got {_kind(p)}")
            position = tuple(_number(c, t.dotted("position"), t) for c in p)
            if not env.contains(position):
                raise t.error(
                    t.dotted("position"),
                    f"robot {robot} at {list(position)} is outside the environment {env.name!r}",
                )
            radius = _radius(t.raw("radius"), t.dotted("radius"), t)
        t.done()
        events.append(EventSpec(time=time, robot=robot, kind=kind, position=position, radius=radius))
    events = tuple(events)
    try:
        Schedule(robots.n, tuple(e.event(robots.radii_scale) for e in events))
    except InvalidParameter as exc:
        raise top.error(exc.key, exc.reason) from None
    return events


def _parse_controller(t: _Table) -> ControllerSpec:
    kind = t.string("kind")
    try:
        defaults = law_defaults(kind)
    except ValueError as exc:
        raise ScenarioError(f"{t.label}: key 'controller': {exc}") from None
    gain = t.number("gain", defaults["gain"], positive=True)
    max_speed = t.limit("max_speed", defaults["max_speed"])
    params_t = t.table("params", {})
    params = {}
    for k in params_t.data:
        v = params_t.raw(k)
        if isinstance(v, dict):
            raise t.error(f"controller.params.{k}", "must be a value, not a table")
        params[k] = v
    t.done()
    return ControllerSpec(kind=kind, gain=gain, max_speed=max_speed, params=params)


def _parse_run(t: _Table) -> RunSpec:
    duration = t.number("duration", positive=True)
    sim_dt = t.number("sim_dt", RunSpec.sim_dt, positive=True)
    ctrl_dt = t.number("ctrl_dt", RunSpec.ctrl_dt, positive=True)
    seed = t.integer("seed", RunSpec.seed, minimum=0)
    sensing = t.string("sensing", RunSpec.sensing)
    rays = t.integer("rays", RunSpec.rays)
    until = t.string("until", RunSpec.until, choices=RUN_UNTIL)
    converged_speed = t.number("converged_speed", RunSpec.converged_speed, positive=True)
    converged_hold = t.number("converged_hold", RunSpec.converged_hold, positive=True)
    t.done()
    try:
        WorldConfig(sim_dt=sim_dt, ctrl_dt=ctrl_dt, sensing=sensing, rays=rays, seed=seed)
    except InvalidParameter as exc:
        raise t.error(t.dotted(exc.key), exc.reason) from None
    if duration < ctrl_dt:
        raise t.error(
            "run.duration", f"must be at least one control period run.ctrl_dt = {ctrl_dt}, got {duration}"
        )
    try:
        steps = control_steps(duration, ctrl_dt)
    except InvalidParameter as exc:
        raise t.error("run.duration", exc.reason) from None
    if steps > MAX_CONTROL_STEPS:
        raise t.error(
            "run.duration",
            f"must be at most {MAX_CONTROL_STEPS:.0e} control periods (run.ctrl_dt = {ctrl_dt}), got {duration}",
        )
    if substeps(sim_dt, ctrl_dt) > MAX_SUBSTEPS:
        raise t.error(
            "run.sim_dt",
            f"must give at most {MAX_SUBSTEPS:.0e} physics steps per control period run.ctrl_dt = {ctrl_dt}, "
            f"got {sim_dt}",
        )
    if converged_hold < ctrl_dt:
        raise t.error(
            "run.converged_hold",
            f"must be at least one control period run.ctrl_dt = {ctrl_dt}, got {converged_hold}",
        )
    return RunSpec(
        duration=duration,
        sim_dt=sim_dt,
        ctrl_dt=ctrl_dt,
        seed=seed,
        sensing=sensing,
        rays=rays,
        until=until,
        converged_speed=converged_speed,
        converged_hold=converged_hold,
    )


def _parse_density(t: _Table) -> DensitySpec:
    kind = t.string("kind", DensitySpec.kind, choices=DENSITY_KINDS)
    comps_raw = t.raw("components", [])
    if not isinstance(comps_raw, list):
        raise t.error("density.components", f"must be an array of tables, got {_kind(comps_raw)}")
    comps = []
    for i, c in enumerate(comps_raw):
        ct = _Table(c, f"density.components[{i}]", t.label)
        mean_raw = ct.raw("mean")
        if not isinstance(mean_raw, list) or len(mean_raw) != 2:
            raise ct.error(ct.dotted("mean"), f"must be an [x, y] pair, got {_kind(mean_raw)}")
        mean = tuple(_number(v, ct.dotted("mean"), ct) for v in mean_raw)
        sigma = ct.number("sigma", positive=True)
        weight = ct.number("weight", GaussianSpec.weight, positive=True)
        ct.done()
        comps.append(GaussianSpec(mean=mean, sigma=sigma, weight=weight))
    if kind == "uniform" and comps:
        raise t.error("density.components", 'only allowed with kind = "gaussian-mixture"')
    if kind == "gaussian-mixture" and not comps:
        raise t.error("density.components", 'kind = "gaussian-mixture" needs at least one component')
    t.done()
    return DensitySpec(kind=kind, components=tuple(comps))


def _parse_video(t: _Table) -> VideoSpec:
    enabled = t.boolean("enabled", VideoSpec.enabled)
    fps = t.integer("fps", VideoSpec.fps, minimum=1)
    if fps > MAX_FPS:
        raise t.error("video.fps", f"must be at most {MAX_FPS}, got {fps}")
    size_raw = t.raw("size", list(VideoSpec.size))
    size = parse_size(size_raw, lambda msg: t.error("video.size", msg))
    speed = t.number("speed", VideoSpec.speed, positive=True)
    t.done()
    return VideoSpec(enabled=enabled, fps=fps, size=size, speed=speed)
