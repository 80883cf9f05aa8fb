"""The scenario file's schema: one frozen dataclass per table, each default defined once.

A scenario file is TOML.  The minimal form names the environment, the
robots, the controller and the duration; everything else has a default, listed
here and written out in full by :func:`sim.experiments.scenario.to_toml`::

    name = "my-room"
    description = ""                      # optional free text
    environment = "../environments/my-room.json"   # relative to this file

    [robots]
    positions = [[0.5, 0.5], [1.0, 0.7]]  # initial x_i(0), inside A, pairwise distinct
    radii = [0.4, "inf"]                  # sensing radii r_i; "inf" = unlimited sensor
    radii_scale = 1.0                     # multiplies every finite radius (study 2 uses 0.7)

    [controller]
    kind = "visibility-power"             # a kind known to controllers.make
    gain = 1.0                            # multiplies the gradient (eq. 17); default: the law's own
    max_speed = 0.2                       # speed limit ‖u_i‖ ≤ max_speed; default: the law's own
    # [controller.params]                 # further kind-specific parameters for controllers.make

    [run]                                 # defaults and bounds: sim.world.WorldConfig's
    duration = 20.0                       # simulated seconds (with until = "converged": the cap)
    until = "duration"                    # or "converged": stop once every robot has been still
    converged_speed = 1e-3                # ... moving slower than this many of its radii per second
    converged_hold = 10.0                 # ... for this many seconds (see sim.experiments.run.Convergence)
    sim_dt = 0.005                        # physics timestep (s)
    ctrl_dt = 0.05                        # control period (s), an integer multiple of sim_dt
    seed = 0                              # seeds every random choice of the run
    sensing = "analytic"                  # "analytic" visibility or "rays" (MuJoCo ray casts)
    rays = 360                            # rays per robot when sensing = "rays" (K)

    [density]                             # φ of eq. (2)
    kind = "uniform"                      # or "gaussian-mixture" with [[density.components]]
    # [[density.components]]
    # mean = [0.5, 0.5]
    # sigma = 0.1
    # weight = 1.0

    [video]
    enabled = true
    fps = 30
    size = [1280, 720]                    # width, height in pixels (even numbers)
    speed = 1.0                           # simulated seconds per second of video

Reading a file (:mod:`~sim.experiments.scenario.reader`) rejects unknown keys
and type-checks every value; writing one
(:mod:`~sim.experiments.scenario.writer`) gives a file that reads back to an
equal :class:`Scenario`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

import controllers
from sim.geometry import Environment, gaussian_mixture
from sim.world import WorldConfig

__all__ = [
    "DENSITY_KINDS",
    "MAX_FPS",
    "RUN_UNTIL",
    "SHARED_LAW_PARAMETERS",
    "VIDEO_SIDES",
    "ControllerSpec",
    "DensitySpec",
    "GaussianSpec",
    "RobotsSpec",
    "RunSpec",
    "Scenario",
    "VideoSpec",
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


def law_defaults(kind: str) -> dict[str, float]:
    """The law ``kind``'s own defaults for :data:`SHARED_LAW_PARAMETERS`; ``ValueError`` for an unknown kind.

    Examples
    --------
    >>> law_defaults("visibility-power")
    {'gain': 1.0, 'max_speed': 0.2}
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

    positions: tuple[tuple[float, float], ...]
    radii: tuple[float, ...]
    radii_scale: float = 1.0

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

    kind: str
    gain: float
    max_speed: float
    params: Mapping[str, Any] = field(default_factory=dict)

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

    duration: float
    sim_dt: float = WorldConfig.sim_dt
    ctrl_dt: float = WorldConfig.ctrl_dt
    seed: int = WorldConfig.seed
    sensing: str = WorldConfig.sensing
    rays: int = WorldConfig.rays
    until: str = "duration"
    converged_speed: float = 1e-3
    converged_hold: float = 10.0


@dataclass(frozen=True)
class GaussianSpec:
    """One isotropic component of a Gaussian-mixture density φ."""

    mean: tuple[float, float]
    sigma: float
    weight: float = 1.0


@dataclass(frozen=True)
class DensitySpec:
    """The importance density φ of eq. (2); ``uniform`` is the paper's choice in Section 4."""

    kind: str = "uniform"
    components: tuple[GaussianSpec, ...] = ()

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

    enabled: bool = True
    fps: int = 30
    size: tuple[int, int] = (1280, 720)
    speed: float = 1.0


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

    name: str
    environment: Path
    robots: RobotsSpec
    controller: ControllerSpec
    run: RunSpec
    density: DensitySpec = DensitySpec()
    video: VideoSpec = VideoSpec()
    description: str = ""
    source: Path | None = field(default=None, compare=False)
    env: Environment | None = field(default=None, compare=False, repr=False)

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
