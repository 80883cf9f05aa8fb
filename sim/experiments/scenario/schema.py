"""The scenario file's schema: one frozen dataclass per table, each default defined once.

Units: lengths are in the environment's own unit, whatever it is (metres,
millimetres, or the unit-free coordinates of the paper's studies), and times
are in seconds.  No default carries a length or a speed: the defaults are
rates (1/s, rad/s), times (s) and fractions of diam(A), so a floor plan in
millimetres and the same plan in kilometres give the same H(t).

A scenario file is TOML.  The minimal form names the environment, the
robots, the controller and the duration; everything else has a default, listed
here and written out in full by :func:`sim.experiments.scenario.to_toml`::

    name = "my-room"
    description = ""                      # optional free text
    environment = "../environments/my-room.json"   # relative to this file

    [robots]
    positions = [[0.5, 0.5], [1.0, 0.7]]  # initial x_i(0), inside A (∂A included), pairwise distinct
    radii = [0.4, "inf"]                  # sensing radii r_i; "inf" = unlimited sensor
    radii_scale = 1.0                     # multiplies every finite radius (study 2 uses 0.7)

    [controller]
    kind = "visibility-power"             # a kind known to controllers.make
    gain = 1.0                            # 1/s, on the gradient of the covered area (eq. 17)
    max_speed = inf                       # length units per second; inf = no cap
    # [controller.params]                 # further kind-specific parameters for controllers.make

    [run]                                 # defaults and bounds: sim.world.WorldConfig's
    duration = 20.0                       # simulated seconds (required; with until = "converged": the cap)
    until = "duration"                    # or "converged": stop once every robot has been still
    converged_speed = 1e-3                # ... moving slower than this many of its radii per second
    converged_hold = 10.0                 # ... for this many seconds (see sim.experiments.stopping.Convergence)
    sim_dt = 0.005                        # physics timestep (s)
    ctrl_dt = 0.05                        # control period (s), an integer multiple of sim_dt
    seed = 0                              # seeds every random choice of the run
    sensing = "analytic"                  # "analytic" visibility or "rays" (MuJoCo ray casts)
    rays = 360                            # rays per robot when sensing = "rays" (K)

    [world]                               # the MuJoCo world; defaults: sim.world.MJCFOptions'
    body_radius = "auto"                  # 0.006 diam(A), lowered to fit the starts
    contact = "point"                     # the walls stop x_i itself ("point") or its body ("body")
    friction = 0.0                        # robot-wall friction; 0 = eqs. (30)-(31)

    [density]                             # φ of eq. (2)
    kind = "uniform"                      # or "gaussian-mixture" with [[density.components]]

    [video]
    enabled = true
    fps = 30
    size = [1280, 720]                    # width, height in pixels (even numbers)
    speed = 1.0                           # simulated seconds per second of video

    [[events]]                            # optional; robot failures and arrivals, in time order
    time = 10.0                           # s, fires at the first control step at or after it
    robot = 1                             # a robot of [robots] (0-based)
    kind = "fail"                         # or "join": robot = n + k for the k-th join,
                                          # with position = [x, y] and radius = 0.4

Every key, with its default, unit and meaning, is in ``docs/scenario.md``,
generated from these dataclasses (:mod:`sim.experiments.reference`); each
field's ``metadata`` holds its description.  Reading a file
(:mod:`~sim.experiments.scenario.reader`) rejects unknown keys and
type-checks every value; writing one (:mod:`~sim.experiments.scenario.writer`)
gives a file that reads back to an equal :class:`Scenario`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

import controllers
from controllers.events import RobotEvent, Schedule
from sim.geometry import Environment, gaussian_mixture
from sim.world import DEFAULT_OPTIONS, MJCFOptions, WorldConfig, resolved

__all__ = [
    "AUTO",
    "DENSITY_KINDS",
    "MAX_CONTROL_STEPS",
    "MAX_FPS",
    "MAX_FRAMES",
    "MAX_SUBSTEPS",
    "MIN_SEPARATION",
    "RUN_UNTIL",
    "SHARED_LAW_PARAMETERS",
    "VIDEO_SIDES",
    "ControllerSpec",
    "DensitySpec",
    "EventSpec",
    "GaussianSpec",
    "RobotsSpec",
    "RunSpec",
    "Scenario",
    "VideoSpec",
    "WorldSpec",
    "key",
    "law_defaults",
    "parse_size",
]

DENSITY_KINDS = ("uniform", "gaussian-mixture")
"""The densities φ a scenario can name."""

RUN_UNTIL = ("duration", "converged")
"""When a run ends: after ``run.duration``, or once the swarm has converged (Theorem 2), at most then."""

SHARED_LAW_PARAMETERS = ("gain", "max_speed")
"""The parameters every control law takes; a scenario writes them in ``[controller]`` itself."""

MAX_FPS = 240
"""The highest video frame rate a scenario may ask for."""

VIDEO_SIDES = (16, 4096)
"""Smallest and largest video width or height, in pixels."""

MAX_CONTROL_STEPS = 10**8
"""The most control steps a run may take (``run.duration`` / ``run.ctrl_dt``): more would never finish."""

MAX_SUBSTEPS = 10**5
"""The most physics steps per control period (``run.ctrl_dt`` / ``run.sim_dt``)."""

MAX_FRAMES = 10**6
"""The most video frames a run may ask for (``run.duration`` · ``video.fps`` / ``video.speed``)."""

MIN_SEPARATION = 1e-6
"""Times diam(A): robots that start closer than this are refused as coincident (their power
diagram has no edge between them, so the gradient that would separate them is 0)."""

AUTO = "auto"
"""The file's spelling of a world setting left to its default (which depends on the map and the starts)."""


def key(doc: str, unit: str = "", shown: str = "", **kwargs):
    """A dataclass field of the file format: ``doc``, ``unit`` (and ``shown``, a default the
    dataclass does not hold) describe it in ``docs/`` (its metadata)."""
    return field(metadata={"doc": doc, "unit": unit, "shown": shown}, **kwargs)


def law_defaults(kind: str) -> dict[str, float]:
    """The law ``kind``'s own defaults for :data:`SHARED_LAW_PARAMETERS`; ``ValueError`` for an unknown kind.

    Examples
    --------
    >>> law_defaults("visibility-power")
    {'gain': 1.0, 'max_speed': inf}
    """
    cls = controllers.controller_class(kind)
    return {f.name: f.default for f in dataclasses.fields(cls) if f.name in SHARED_LAW_PARAMETERS}


@dataclass(frozen=True)
class RobotsSpec:
    """The swarm: initial positions x_i(0) and sensing radii r_i (``inf`` = unlimited).

    Examples
    --------
    >>> RobotsSpec(((0.1, 0.1), (0.2, 0.3)), radii=(0.5, float("inf")), radii_scale=0.5).effective_radii
    array([0.25,  inf])
    """

    positions: tuple[tuple[float, float], ...] = key(
        "Initial positions x_i(0): an array of [x, y] pairs, each in A (its boundary included), "
        "pairwise distinct.",
        "length",
    )
    radii: tuple[float, ...] = key(
        'Sensing radii r_i, one per position: positive numbers, or "inf" for an unlimited sensor.',
        "length",
    )
    radii_scale: float = key(
        "Multiplies every finite radius (study 2 of the paper uses 0.7).", "", default=1.0
    )

    @property
    def n(self) -> int:
        """Number of robots."""
        return len(self.positions)

    @property
    def positions_array(self) -> np.ndarray:
        """Positions as an (n, 2) float array."""
        return np.array(self.positions, dtype=float).reshape(-1, 2)

    @property
    def effective_radii(self) -> np.ndarray:
        """The radii the run uses: finite radii times ``radii_scale``; ``inf`` stays ``inf``."""
        r = np.array(self.radii, dtype=float)
        return np.where(np.isinf(r), r, r * self.radii_scale)


@dataclass(frozen=True)
class ControllerSpec:
    """Which control law, and its parameters.

    ``gain`` and ``max_speed`` are passed to every kind (a file that leaves
    them out gets :func:`law_defaults`); ``params`` holds the kind-specific
    rest.  :meth:`make` builds the controller through
    ``controllers.make(kind, params)``.
    """

    kind: str = key("The control law, a kind known to `controllers.make` (see below).")
    gain: float = key(
        "Gain on the gradient of the covered area (eq. 17): u_i = gain · ∂|∪ C_j|/∂x_i, a velocity in "
        "the map's unit; for a non-uniform density, the φ-weighted area |A| ∫ φ.",
        "1/s",
        shown="the law's (1.0)",
    )
    max_speed: float = key(
        'Speed limit ‖u_i‖ ≤ max_speed, the direction kept; inf (or "inf") for none.',
        "length/s",
        shown="the law's (inf)",
    )
    params: Mapping[str, Any] = key(
        "Table of the law's further parameters (`[controller.params]`), listed per kind below.",
        default_factory=dict,
    )

    def __post_init__(self):
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    def all_params(self) -> dict:
        """The parameter dict handed to ``controllers.make``."""
        return {"gain": self.gain, "max_speed": self.max_speed, **self.params}

    def make(self, env: Environment | None = None):
        """Build the controller: ``controllers.make(kind, all_params())``.

        Laws that have an ``env`` parameter (the map of A) receive ``env``: the
        baselines need it; the visibility-based law uses it only for its opt-in
        line search (``line_search = true``).

        Examples
        --------
        >>> law = ControllerSpec("visibility-power", gain=2.0, max_speed=0.2).make()
        >>> type(law).__name__, law.gain, law.max_speed
        ('VisibilityPowerController', 2.0, 0.2)
        """
        params = self.all_params()
        if env is not None and "env" not in params:
            cls = controllers.controller_class(self.kind)
            if any(f.name == "env" and f.init for f in dataclasses.fields(cls)):
                params["env"] = env
        return controllers.make(self.kind, params)


@dataclass(frozen=True)
class RunSpec:
    """Simulated time, steps, seed and how robots sense; the defaults are :class:`~sim.world.WorldConfig`'s."""

    duration: float = key(
        "Simulated time, at least one control period; a duration that is not a whole number of control "
        "periods is rounded up to the next one (metrics.json records control_steps and simulated_seconds).",
        "s",
    )
    sim_dt: float = key(
        "Physics timestep of the MuJoCo world. A time, so the same for every map scale.",
        "s",
        default=WorldConfig.sim_dt,
    )
    ctrl_dt: float = key(
        "Control period: u_i is computed from fresh sensing every ctrl_dt and held in between; an "
        "integer multiple of sim_dt. With the default gain (1/s) a period moves a robot by "
        "gain·ctrl_dt = 0.05 times the covered area's gradient (a length), at every scale.",
        "s",
        default=WorldConfig.ctrl_dt,
    )
    seed: int = key(
        "Seeds every random choice of the run (the phases of the ray fans).", default=WorldConfig.seed
    )
    sensing: str = key(
        'What the robots sense: "analytic" visibility polygons, or polygons rebuilt from MuJoCo ray '
        'casts ("rays").',
        default=WorldConfig.sensing,
    )
    rays: int = key('Rays per robot and control step when sensing = "rays" (K).', default=WorldConfig.rays)
    until: str = key(
        'When the run ends: "duration" (after run.duration), or "converged": once every robot has moved '
        "slower than converged_speed of its radius per second for converged_hold seconds (Theorem 2: "
        "u_i -> 0), run.duration being the cap. The metrics record when that was reached (converged_at).",
        default="duration",
    )
    converged_speed: float = key(
        "The convergence speed threshold, in robot radii per second (min(r_i, diam A) for an unlimited "
        "sensor): scale-free, the same at every map scale.",
        "radii/s",
        default=1e-3,
    )
    converged_hold: float = key(
        "How long every robot must stay below converged_speed, at least one control period.",
        "s",
        default=10.0,
    )


@dataclass(frozen=True)
class GaussianSpec:
    """One isotropic component of a Gaussian-mixture density φ."""

    mean: tuple[float, float] = key("Centre of the component, an [x, y] pair.", "length")
    sigma: float = key("Standard deviation of the component, positive.", "length")
    weight: float = key("Relative weight of the component, positive.", default=1.0)


@dataclass(frozen=True)
class DensitySpec:
    """The importance density φ of eq. (2); ``uniform`` is the paper's choice in Section 4."""

    kind: str = key('"uniform" (the paper\'s choice) or "gaussian-mixture".', default="uniform")
    components: tuple[GaussianSpec, ...] = key(
        'The mixture\'s components, an array of tables `[[density.components]]` (kind = "gaussian-mixture").',
        default=(),
    )

    def make(self, env: Environment):
        """The :mod:`sim.geometry` density object on ``env``, or ``None`` for the uniform density.

        Examples
        --------
        >>> sq = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
        >>> DensitySpec().make(sq) is None
        True
        >>> phi = DensitySpec("gaussian-mixture", (GaussianSpec((0.5, 0.5), 0.1),)).make(sq)
        >>> bool(phi(0.5, 0.5) > phi(0.1, 0.1))
        True
        """
        if self.kind == "uniform":
            return None
        return gaussian_mixture(
            env,
            means=[c.mean for c in self.components],
            sigmas=[c.sigma for c in self.components],
            weights=[c.weight for c in self.components],
        )


@dataclass(frozen=True)
class VideoSpec:
    """Video settings; ``speed`` is simulated seconds per second of video."""

    enabled: bool = key("Render video.mp4 after the run.", default=True)
    fps: int = key("Frames per second of the video.", "1/s", default=30)
    size: tuple[int, int] = key(
        "[width, height] in pixels, even numbers: the bound of the frame.  The frame takes the aspect of "
        "A's bounding box (walls and margin included) plus the strip under it (time, H(t), a scale bar), "
        "and is the largest even size within the bound: a wide A fills the width, a tall one the height.",
        "pixels",
        default=(1280, 720),
    )
    speed: float = key("Simulated seconds per second of video.", default=1.0)


@dataclass(frozen=True)
class EventSpec:
    """A robot failure or arrival (an entry of ``[[events]]``); see :mod:`controllers.events`.

    Robots ``0 … n−1`` are those of ``[robots]``; the k-th join (events are
    listed in time order) adds robot ``n + k``, and its ``robot`` key must say
    so.  An event fires at the first control step at or after its time.

    Examples
    --------
    >>> EventSpec(5.0, 2, "join", (0.5, 0.5), 0.4).event(radii_scale=0.5)
    RobotEvent(time=5.0, robot=2, kind='join', position=(0.5, 0.5), radius=0.2)
    """

    time: float = key("When the event happens: 0 <= time <= run.duration; events in time order.", "s")
    robot: int = key(
        "The robot: an index into robots.positions for a fail (or a joined robot's id); for a join, "
        "the new robot's id, n + k for the k-th join (n robots in [robots]).",
    )
    kind: str = key(
        '"fail" (the robot stops, senses and broadcasts no more, its disc leaves H) or "join" (a new '
        "robot appears and runs the same law).",
    )
    position: tuple[float, float] | None = key(
        "A join's position, an [x, y] pair in A, clear of the walls.",
        "length",
        shown="— (join: required)",
        default=None,
    )
    radius: float | None = key(
        'A join\'s sensing radius: a positive number or "inf"; multiplied by robots.radii_scale.',
        "length",
        shown="— (join: required)",
        default=None,
    )

    def event(self, radii_scale: float = 1.0) -> RobotEvent:
        """The :class:`controllers.events.RobotEvent` of this entry, its radius scaled as the robots'."""
        r = self.radius
        if r is not None and not math.isinf(r):
            r = r * radii_scale
        return RobotEvent(self.time, self.robot, self.kind, self.position, r)


def _auto(value):
    return AUTO if value is None else value


@dataclass(frozen=True)
class WorldSpec:
    """The MuJoCo world: robot bodies, walls and robot-wall contacts (``None`` is ``"auto"`` in the file).

    The defaults are :class:`sim.world.MJCFOptions`'; every length left to
    its default is relative to the map (and the starts), every time is in
    seconds.

    Examples
    --------
    >>> sq = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> w = WorldSpec().resolved(sq, [(0.5, 0.5), (0.01, 0.5)], sim_dt=0.005)
    >>> w["body_radius"], w["contact"], w["friction"], w["contact_timeconst"]
    (0.005, 'point', 0.0, 0.01)
    """

    body_radius: float | None = key(
        'Radius of a robot\'s body sphere; "auto": 0.006 · diam(A), lowered to half the smallest '
        "distance from a start to ∂A, so no start is refused. The radius used is in metrics.json.",
        "length",
        default=DEFAULT_OPTIONS.robot_radius,
    )
    contact: str = key(
        'What the walls stop: "point", the robot\'s centre x_i (it reaches ∂A, where the law projects '
        'its command on the wall, eqs. 30-31; the body is only drawn), or "body", its body sphere '
        "(x_i stays body_radius off ∂A).",
        default=DEFAULT_OPTIONS.contact,
    )
    friction: float = key(
        "Sliding friction coefficient of robot-wall contacts, >= 0. 0: frictionless, a robot pushed "
        "into a wall slides along it at the projected speed (eq. 31).",
        default=DEFAULT_OPTIONS.friction,
    )
    wall_height: float | None = key(
        'Height of the walls; "auto": 0.05 · diam(A).', "length", default=DEFAULT_OPTIONS.wall_height
    )
    wall_thickness: float | None = key(
        'Thickness of the wall pieces behind ∂A; "auto": 0.02 · diam(A).',
        "length",
        default=DEFAULT_OPTIONS.wall_thickness,
    )
    contact_timeconst: float | None = key(
        'Time constant of robot-wall contacts (MuJoCo solref); "auto": 2 · sim_dt, MuJoCo\'s stability floor.',
        "s",
        default=DEFAULT_OPTIONS.contact_timeconst,
    )
    contact_dampratio: float = key(
        "Damping ratio of robot-wall contacts (MuJoCo solref); 1 is critical.",
        default=DEFAULT_OPTIONS.contact_dampratio,
    )
    contact_width: float | None = key(
        'Penetration over which a contact stiffens (MuJoCo solimp width); "auto": 0.001 · diam(A).',
        "length",
        default=DEFAULT_OPTIONS.contact_width,
    )

    def options(self, sim_dt: float) -> MJCFOptions:
        """The :class:`sim.world.MJCFOptions` of this table, with physics timestep ``sim_dt``."""
        return dataclasses.replace(
            DEFAULT_OPTIONS,
            robot_radius=self.body_radius,
            contact=self.contact,
            friction=self.friction,
            wall_height=self.wall_height,
            wall_thickness=self.wall_thickness,
            contact_timeconst=self.contact_timeconst,
            contact_dampratio=self.contact_dampratio,
            contact_width=self.contact_width,
            timestep=sim_dt,
        )

    def resolved(self, env: Environment, positions, sim_dt: float) -> dict:
        """Every setting as the world uses it, the defaults worked out for ``env`` and ``positions``."""
        r = resolved(env, self.options(sim_dt), positions)
        return {
            "body_radius": r.robot_radius,
            "contact": self.contact,
            "friction": self.friction,
            "wall_height": r.height,
            "wall_thickness": r.thickness,
            "contact_timeconst": r.timeconst,
            "contact_dampratio": self.contact_dampratio,
            "contact_width": r.width,
        }

    def table(self) -> dict:
        """The ``[world]`` table of the file, ``"auto"`` for a default left to the map."""
        return {f.name: _auto(getattr(self, f.name)) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class Scenario:
    """A fully resolved scenario: every default filled in, paths absolute, A loaded and checked.

    Built by :func:`~sim.experiments.scenario.parse_scenario` (or
    ``load_scenario``, ``with_overrides``), which check everything.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from sim.experiments.scenario import parse_scenario, with_overrides
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "sq.json").write_text('{"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]}')
    >>> _ = (d / "s.toml").write_text('''
    ... name = "tiny"
    ... environment = "sq.json"
    ... [robots]
    ... positions = [[0.2, 0.2], [0.8, 0.7]]
    ... radii = [0.3, "inf"]
    ... [controller]
    ... kind = "visibility-power"
    ... [run]
    ... duration = 2.0
    ... ''')
    >>> s = parse_scenario(d / "s.toml", check_controller=False)
    >>> s.run.ctrl_dt, s.video.size, s.robots.effective_radii.tolist()
    (0.05, (1280, 720), [0.3, inf])
    >>> with_overrides(s, {"robots.radii_scale": 0.5, "run.duration": 1.0}).robots.effective_radii.tolist()
    [0.15, inf]
    """

    name: str = key("The scenario's name: the run directory's prefix.")
    environment: Path = key(
        "The environment file (JSON, GeoJSON or WKT, see environment.md), relative to the scenario file."
    )
    robots: RobotsSpec = key("The swarm.")
    controller: ControllerSpec = key("The control law.")
    run: RunSpec = key("Simulated time, steps, seed and sensing.")
    density: DensitySpec = key("The importance density φ of eq. (2).", default=DensitySpec())
    video: VideoSpec = key("The video of the run.", default=VideoSpec())
    world: WorldSpec = key("The MuJoCo world: robot bodies, walls and contacts.", default=WorldSpec())
    description: str = key("Free text, shown by `python -m sim list`.", default="")
    events: tuple[EventSpec, ...] = key("Robot failures and arrivals, `[[events]]`.", default=())
    source: Path | None = field(default=None, compare=False)
    env: Environment | None = field(default=None, compare=False, repr=False)

    @property
    def schedule(self) -> Schedule:
        """The events as the world runs them (:class:`controllers.events.Schedule`)."""
        scale = self.robots.radii_scale
        return Schedule(self.robots.n, tuple(e.event(scale) for e in self.events))

    @property
    def origin(self) -> str:
        """Where the scenario came from, for messages: its file, or its name."""
        return str(self.source) if self.source is not None else f"scenario {self.name!r}"


def parse_size(value, error=None) -> tuple[int, int]:
    """A video size from ``[w, h]`` or ``"WxH"``; both even, within :data:`VIDEO_SIDES` pixels.

    ``error(msg)`` builds the exception to raise (default ``ValueError``).

    Examples
    --------
    >>> parse_size("640x360"), parse_size([1280, 720])
    ((640, 360), (1280, 720))
    >>> parse_size("641x360")
    Traceback (most recent call last):
    ...
    ValueError: width and height must be even for H.264 yuv420p video, got 641x360
    """
    error = error or ValueError
    if isinstance(value, str):
        parts = value.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise error(f"expected WIDTHxHEIGHT such as 1280x720, got {value!r}")
        value = [int(p) for p in parts]
    if (
        not isinstance(value, list | tuple)
        or len(value) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)
    ):
        raise error(f"expected [width, height] integers, got {value!r}")
    w, h = value
    lo, hi = VIDEO_SIDES
    if not (lo <= w <= hi and lo <= h <= hi):
        raise error(f"width and height must be between {lo} and {hi} pixels, got {w}x{h}")
    if w % 2 or h % 2:
        raise error(f"width and height must be even for H.264 yuv420p video, got {w}x{h}")
    return (w, h)
