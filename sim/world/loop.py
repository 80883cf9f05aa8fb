"""The MuJoCo world: slide-joint robots driven by a coverage controller, run and recorded.

One control step (:meth:`World.step`), every ``ctrl_dt`` seconds:

1. read the joint positions x_i;
2. sense: each robot's visibility polygon VP_i, analytic (``sim.geometry.visibility``)
   or rebuilt from K MuJoCo ray casts (``sensing="rays"``, ``sim.world.raycast``);
3. build robot i's local view (``controllers.base.local_views``, one grid search
   for all the communication discs): its own VP and the positions, radii and VPs
   of the robots in its communication disc, and what they announce in a second
   message round (``controllers.base.announced``, for a law that announces);
4. call the controller on each view, u_i = controller(view_i);
5. write u_i as the ctrl of robot i's two velocity actuators, and as its joint
   velocity, so that the robot moves at u_i from the start of the period (a
   velocity actuator alone would spend the first physics step at the old
   velocity, moving the robot by sim_dt·(u_prev − u_i) off the step the law
   planned: eq. (1) sampled, x ← x + ctrl_dt·u_i, is what the laws and their
   step checks assume);
6. step the physics ``n_substeps = ctrl_dt / sim_dt`` times;
   after each of them, every robot's move in that physics step is checked
   against the walls along its whole length and clipped there
   (:mod:`sim.world.walls`, the rule of the kinematic rollout): point robots
   (``contact = "point"``, the default) that a wall contact let pass ∂A by its
   penetration depth are put back on ∂A, at the nearest point
   (:func:`hold_on_boundary`), and a move that would pass through a wall or a
   pinch at any speed stops at the wall and slides along it; the motion out of
   A is stopped.  The walls are hard for x_i, as A is closed.

Nothing draws or sleeps.  The controller's velocity is exactly what the law
gives; the walls keep the robots in A through contacts.  A point robot on ∂A
is on ∂A for its analytic sensing too, so the law's boundary branch (eqs.
30-31) projects its command onto the wall; a command that still points into a
wall (or one computed from a ray-cast polygon, which does not mark x_i as on
∂A) is projected by the frictionless contact itself, which keeps the
tangential part of the velocity.  The same scenario
and seed give bit-identical trajectories (MuJoCo is deterministic on one
thread, the laws are pure functions, and the only random choice, the phase
of each robot's ray fan, comes from ``seed``).

:meth:`World.run` records, every ``record_every`` control steps, the
positions, the true coverage H(t) (eq. 2, always from the analytic
visibility), the cell areas |W_i| and neighbour sets D_i^r (eq. 11) of the
range-limited visibility power diagram; plus C_max and every MuJoCo warning
(a :class:`~sim.world.recording.Recording`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

from controllers.base import announced, local_views, view_reach, with_commands
from controllers.events import FAIL, RobotEvent, Schedule
from sim.errors import InvalidParameter, InvalidRobots, RunFailure, WorldError
from sim.geometry import Density, Environment, cells, coverage, effective_radii, max_coverage
from sim.geometry.visibility import visibilities
from sim.io import atomic_write_text
from sim.world.mjcf import DEFAULT_OPTIONS, MJCFOptions, build, check_robots, load_mujoco, resolved
from sim.world.raycast import RaySensor
from sim.world.recording import FiredEvent, Recording
from sim.world.walls import WallGuard, hold_on_boundary

__all__ = [
    "MAX_RAYS",
    "MIN_RAYS",
    "SENSING",
    "STEP_RATIO_TOL",
    "Recording",
    "StepTiming",
    "World",
    "WorldConfig",
    "WorldError",
    "control_steps",
    "substeps",
]

SENSING = ("analytic", "rays")
"""What the robots sense: the analytic visibility polygon, or one rebuilt from MuJoCo ray casts."""

MIN_RAYS = 8
"""Fewest rays per robot for ``sensing = "rays"``: fewer cannot rebuild a polygon with a reflex vertex."""

MAX_RAYS = 100_000
"""Most rays per robot and control step: beyond this the fan's memory, not the map, is the limit."""

STEP_RATIO_TOL = 1e-9
"""Relative tolerance of "ctrl_dt is an integer multiple of sim_dt" (decimal steps are not exact in binary)."""


def substeps(sim_dt: float, ctrl_dt: float) -> int:
    """Physics steps per control step; :class:`InvalidParameter` unless ctrl_dt is a multiple of sim_dt.

    Examples
    --------
    >>> substeps(0.005, 0.05)
    10
    >>> substeps(0.004, 0.01)
    Traceback (most recent call last):
    ...
    sim.errors.InvalidParameter: WorldConfig: ctrl_dt must be an integer multiple of sim_dt = 0.004, got 0.01 (ratio 2.5)
    """
    ratio = ctrl_dt / sim_dt
    if not math.isfinite(ratio):
        raise InvalidParameter(
            "WorldConfig", "ctrl_dt", f"/ sim_dt is not a finite number ({ctrl_dt!r} / {sim_dt!r})"
        )
    if round(ratio) < 1 or abs(ratio - round(ratio)) > STEP_RATIO_TOL * ratio:
        raise InvalidParameter(
            "WorldConfig",
            "ctrl_dt",
            f"must be an integer multiple of sim_dt = {sim_dt!r}, got {ctrl_dt!r} (ratio {ratio:.6g})",
        )
    return round(ratio)


def control_steps(duration: float, ctrl_dt: float) -> int:
    """Control steps that simulate ``duration`` seconds: rounded up to a whole number of control periods.

    A duration that is a multiple of ``ctrl_dt`` up to round-off
    (:data:`STEP_RATIO_TOL`) gives exactly that many steps; any other is rounded
    up, so a run never simulates less than it was asked to (``metrics.json``
    records ``control_steps`` and ``simulated_seconds``).

    Examples
    --------
    >>> control_steps(0.15, 0.05), control_steps(0.07, 0.05), control_steps(0.0, 0.05)
    (3, 2, 0)
    """
    ratio = duration / ctrl_dt
    if not math.isfinite(ratio):
        raise InvalidParameter(
            "run", "duration", f"/ ctrl_dt is not a finite number ({duration!r} / {ctrl_dt!r})"
        )
    nearest = round(ratio)
    if abs(ratio - nearest) <= STEP_RATIO_TOL * max(ratio, 1.0):
        return int(nearest)
    return math.ceil(ratio)


@dataclass(frozen=True)
class WorldConfig:
    """How a world is stepped and what the robots sense.

    Attributes
    ----------
    sim_dt : float
        Physics timestep (s), > 0.
    ctrl_dt : float
        Control period (s), an integer multiple of ``sim_dt``.
    sensing : {"analytic", "rays"}
        The visibility polygons the controllers see.
    rays : int
        K, rays per robot and control step when ``sensing="rays"``, at least :data:`MIN_RAYS`.
    density : Density or None
        φ of eq. (2); ``None`` is uniform.
    seed : int
        Seeds every random choice of the run (the phases of the ray fans).
    mjcf : MJCFOptions
        Wall and robot options; its ``timestep`` is replaced by ``sim_dt``.
    record_every : int
        Control steps between two records of :meth:`World.run`.

    Examples
    --------
    >>> WorldConfig(sim_dt=0.005, ctrl_dt=0.05).n_substeps
    10
    >>> WorldConfig(rays=5)
    Traceback (most recent call last):
    ...
    sim.errors.InvalidParameter: WorldConfig: rays must be an integer >= 8, got 5
    """

    sim_dt: float = 0.005
    ctrl_dt: float = 0.05
    sensing: str = "analytic"
    rays: int = 360
    density: Density | None = None
    seed: int = 0
    mjcf: MJCFOptions = DEFAULT_OPTIONS
    record_every: int = 1

    def __post_init__(self):
        for name in ("sim_dt", "ctrl_dt"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise InvalidParameter(
                    "WorldConfig", name, f"must be a positive number of seconds, got {v!r}"
                )
        substeps(self.sim_dt, self.ctrl_dt)
        if self.sensing not in SENSING:
            raise InvalidParameter(
                "WorldConfig", "sensing", f"must be one of {SENSING}, got {self.sensing!r}"
            )
        for name, lo in (("rays", MIN_RAYS), ("record_every", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise InvalidParameter("WorldConfig", name, f"must be an integer >= {lo}, got {v!r}")
        if self.rays > MAX_RAYS:
            raise InvalidParameter("WorldConfig", "rays", f"must be at most {MAX_RAYS}, got {self.rays!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise InvalidParameter("WorldConfig", "seed", f"must be an integer, got {self.seed!r}")
        if not isinstance(self.mjcf, MJCFOptions):
            raise InvalidParameter(
                "WorldConfig", "mjcf", f"must be an MJCFOptions, got {type(self.mjcf).__name__}"
            )
        if self.density is not None and not isinstance(self.density, Density):
            raise InvalidParameter(
                "WorldConfig", "density", f"must be a sim.geometry.Density or None, got {self.density!r}"
            )

    @property
    def n_substeps(self) -> int:
        """Physics steps per control step."""
        return substeps(self.sim_dt, self.ctrl_dt)


DEFAULT_CONFIG = WorldConfig()


@dataclass
class StepTiming:
    """Seconds spent per phase of :meth:`World.step` (sensing, control, physics), totals and per step."""

    sense: float = 0.0
    control: float = 0.0
    physics: float = 0.0
    steps: int = 0
    per_step: list = field(default_factory=list)


class World:
    """Robots on slide joints in the walls of ``env``, driven by ``controller``.

    Parameters
    ----------
    env : Environment
    positions : array_like, shape (n, 2)
        Initial positions; every robot must be inside A and clear of the walls.
    radii : array_like, shape (n,)
        Sensing radii (``math.inf`` for unlimited sensors).
    controller : callable
        ``controller(view) -> u`` (2,), a pure function of one robot's
        :class:`controllers.base.LocalView`.
    config : WorldConfig
    events : Schedule or sequence of RobotEvent
        Failures and arrivals (:mod:`controllers.events`): a joining robot is
        appended after the ``n`` given ones (its id is ``n + k`` for the k-th
        join) and sits, out of play, at its join position until it joins.  A
        robot out of play does not move, sense or broadcast, is in no local
        view, and its disc is not in H; the others' views are built from the
        robots in play only (so R_max is theirs).

    Raises
    ------
    ValueError
        Before anything runs: a robot outside A, inside a wall or overlapping
        one (the message names it), or a bad configuration.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)], name="notch")
    >>> still = lambda view: np.zeros(2)
    >>> world = World(env, [(0.5, 0.5), (1.5, 0.4)], [0.6, 0.8], still)
    >>> world.step().tolist()
    [[0.5, 0.5], [1.5, 0.4]]
    >>> World(env, [(0.5, 0.5), (1.0, 1.5)], [0.6, 0.8], still)
    Traceback (most recent call last):
    ...
    sim.errors.InvalidRobots: robot 1: position [1.0, 1.5] is outside the environment 'notch'
    """

    def __init__(
        self,
        env: Environment,
        positions,
        radii,
        controller,
        *,
        config: WorldConfig = DEFAULT_CONFIG,
        events: Schedule | tuple[RobotEvent, ...] = (),
    ):
        mujoco = load_mujoco()

        if not isinstance(config, WorldConfig):
            raise InvalidParameter(f"config must be a WorldConfig, got {type(config).__name__}")
        if not callable(controller):
            raise InvalidParameter(f"controller {controller!r} is not callable")
        options = dataclasses.replace(config.mjcf, timestep=config.sim_dt)
        schedule = (
            events if isinstance(events, Schedule) else Schedule(len(np.reshape(positions, (-1, 2))), events)
        )
        x, r = check_robots(env, *schedule.with_joins(positions, radii), options)
        if len(x) == 0:
            raise InvalidRobots("a world needs at least one robot")
        self.schedule = schedule
        self.env = env
        self.radii = r
        self.controller = controller
        self.config = config
        self.options = options
        self.n = len(x)
        self.xml = build(env, x, r, options=options)
        self._body_radius = resolved(env, options, x).robot_radius
        self._guard = WallGuard(
            env, options.contact, self._body_radius, functools.partial(hold_on_boundary, env)
        )
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as e:  # MuJoCo's compiler: a multi-line "Error: ... Element ..." message
            lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
            raise WorldError(
                f"MuJoCo cannot compile the world of {env.name!r}: {'; '.join(lines[:2])}"
            ) from None
        self.data = mujoco.MjData(self.model)
        m = self.model
        # element ids, looked up once
        jid = np.array([[m.joint(f"robot{i}_{a}").id for a in "xy"] for i in range(self.n)])
        self._qadr = m.jnt_qposadr[jid]
        self._vadr = m.jnt_dofadr[jid]
        self._act = np.array([[m.actuator(f"robot{i}_v{a}").id for a in "xy"] for i in range(self.n)])
        self._key = m.key("initial").id
        self._sensor = None
        if config.sensing == "rays":
            self._sensor = RaySensor(m, env)
        rng = np.random.default_rng(config.seed)
        self._phase = rng.uniform(0.0, 2.0 * math.pi / config.rays, size=self.n)
        self._vis_cache = None  # (positions, analytic VPs) of the last analytic sensing
        # how far beyond eq. (12) the robots hear, as the law asks
        self._reach = view_reach(controller, config.ctrl_dt, float(effective_radii(env, r).max()))
        # how close a robot's centre comes to a wall: its body radius if the body collides, else 0
        self._body = self._body_radius if options.contact == "body" else 0.0
        self.timing = StepTiming()
        self._first_warning: dict = {}
        self.reset()

    # -- state ------------------------------------------------------------------------------------

    def reset(self) -> None:
        """Back to the initial positions, at rest, t = 0."""
        import mujoco  # lazy: importing sim.world (scenario checks, sim.viz) must not load MuJoCo

        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key)
        mujoco.mj_forward(self.model, self.data)
        self.steps = 0
        self._first_warning = {}
        self._held = np.zeros((self.n, 2))  # each robot's last command u_i (its own, known to it)
        self.alive = self.schedule.initial_alive()
        self._fired: list[FiredEvent] = []

    @property
    def time(self) -> float:
        """Simulated time (s) of the physics state."""
        return float(self.data.time)

    @property
    def positions(self) -> np.ndarray:
        """x_i as an (n, 2) array, read from the slide joints."""
        return self.data.qpos[self._qadr].copy()

    @property
    def velocities(self) -> np.ndarray:
        """ẋ_i as an (n, 2) array."""
        return self.data.qvel[self._vadr].copy()

    @property
    def warnings(self) -> tuple[str, ...]:
        """MuJoCo warnings so far, one line per kind: name, count, first time, last info."""
        import mujoco  # lazy: importing sim.world (scenario checks, sim.viz) must not load MuJoCo

        out = []
        for k, w in enumerate(self.data.warning):
            if w.number > 0:
                name = mujoco.mjtWarning(k).name
                first = self._first_warning.get(name, self.time)
                out.append(f"{name}: {w.number} time(s), first by t = {first:.6g} s, last info {w.lastinfo}")
        return tuple(out)

    def _check_not_reset(self, before, u) -> None:
        """Raise if MuJoCo reset the state in the last control step (a position, velocity or acceleration
        past its limit 1e10, or not finite): it restarts from t = 0, and going on would record a
        restarted run as if it went on."""
        import mujoco  # lazy, as above

        resets = {
            mujoco.mjtWarning.mjWARN_BADQPOS: "a position",
            mujoco.mjtWarning.mjWARN_BADQVEL: "a velocity",
            mujoco.mjtWarning.mjWARN_BADQACC: "an acceleration",
        }
        for kind, what in resets.items():
            if self.data.warning[int(kind)].number > before[int(kind)]:
                raise WorldError(
                    f"MuJoCo reset the simulation of {self.env.name!r} in the control step from "
                    f"t = {self.steps * self.config.ctrl_dt:.6g} s: {what} passed its limit 1e10 "
                    f"(the commanded speed {float(np.abs(u).max()):.3g}; kv · speed / mass = "
                    f"{self.options.kv:.3g} · speed / {self.options.robot_mass:.3g}); lower the speed or kv"
                )

    def write_mjcf(self, path) -> Path:
        """Write the MJCF document (self-contained, opens in ``python -m mujoco.viewer``) atomically."""
        return atomic_write_text(path, self.xml)

    # -- one control step -----------------------------------------------------------------------------

    def sense(self, positions=None, robots=None) -> list:
        """The visibility polygons of ``robots`` (indices; ``None``: every robot), as the configured
        sensing gives them."""
        x = self.positions if positions is None else positions
        ids = range(self.n) if robots is None else robots
        if self._sensor is None:
            return self._analytic_visibility(x, ids)
        import mujoco  # lazy: importing sim.world (scenario checks, sim.viz) must not load MuJoCo

        # site positions must follow the joints before the rays start from them
        mujoco.mj_kinematics(self.model, self.data)
        k = self.config.rays
        return [self._sensor.visibility(self.data, i, k, float(self._phase[i])) for i in ids]

    def _analytic_visibility(self, x, ids=None) -> list:
        """Analytic VPs at x of robots ``ids`` (default all); a record and the next step see the same
        positions, so keep those of the last positions."""
        cached = self._vis_cache
        if cached is None or not np.array_equal(cached[0], x):
            cached = self._vis_cache = (np.array(x, copy=True), {})
        vis = cached[1]
        want = range(len(x)) if ids is None else ids
        missing = [i for i in want if i not in vis]
        if missing:
            # each robot's polygon need only be exact in its own sensing disc (range-limited in big maps)
            r = effective_radii(self.env, self.radii[missing])
            vis.update(zip(missing, visibilities(self.env, x[missing], r), strict=True))
        return [vis[i] for i in want]

    @property
    def fired(self) -> tuple[FiredEvent, ...]:
        """The robot events fired since the last :meth:`reset`, in order."""
        return tuple(self._fired)

    @property
    def in_play(self) -> np.ndarray | None:
        """Indices of the robots in play, or ``None`` when every robot is (no event has changed that)."""
        return None if self.alive.all() else np.flatnonzero(self.alive)

    def fire_due(self) -> None:
        """Fire the scheduled events due at the current control step (see :mod:`controllers.events`),
        noting H just before and just after each; a failed robot stops at once."""
        due = self.schedule.due(self.steps, self.config.ctrl_dt, len(self._fired))
        for k in due:
            e = self.schedule.events[k]
            x = self.positions
            before = self._coverage_in_play(x)
            self.alive[e.robot] = e.kind != FAIL
            if e.kind == FAIL:
                self.data.qvel[self._vadr[e.robot]] = 0.0
                self.data.ctrl[self._act[e.robot]] = 0.0
            after = self._coverage_in_play(x)
            self._fired.append(FiredEvent(e.time, e.robot, e.kind, self.time, before, after))

    def _coverage_in_play(self, x) -> float:
        live = np.flatnonzero(self.alive)
        if not len(live):
            return 0.0
        vis = self._analytic_visibility(x, live)
        return float(coverage(self.env, x[live], self.radii[live], self.config.density, vis))

    def _check_inside(self, x):
        # one vectorised test for all robots: the loop runs every control step
        ok = np.isfinite(x).all(axis=1)
        ok[ok] = shapely.intersects_xy(self.env.polygon, x[ok, 0], x[ok, 1])
        bad = np.flatnonzero(~ok)
        if len(bad):
            i = int(bad[0])
            raise WorldError(
                f"robot {i} left the environment {self.env.name!r} at t = {self.time:.6g} s: "
                f"position {x[i].tolist()} (the walls did not hold it; lower the speed or kv)"
            )

    def step(self) -> np.ndarray:
        """One control step (read, sense, views, control, write ctrl, n_substeps physics steps).

        Returns the positions after the step.
        """
        import mujoco  # lazy: importing sim.world (scenario checks, sim.viz) must not load MuJoCo

        t0 = time.perf_counter()
        self.fire_due()
        x = self.positions
        self._check_inside(x)
        live = self.in_play
        vis = self.sense(x, live)
        t1 = time.perf_counter()
        u = self._controls(x, vis, live)
        t2 = time.perf_counter()
        self.data.ctrl[self._act] = u
        self.data.qvel[self._vadr] = u  # the robot moves at u from the start of the period (step 5)
        self._held = u
        before = [w.number for w in self.data.warning]
        for _ in range(self.config.n_substeps):
            start = self.positions
            mujoco.mj_step(self.model, self.data)
            self._hold_walls(start)
        t3 = time.perf_counter()
        for k, w in enumerate(self.data.warning):
            if w.number > before[k]:
                self._first_warning.setdefault(mujoco.mjtWarning(k).name, self.time)
        self._check_not_reset(before, u)
        self.steps += 1
        tm = self.timing
        tm.sense += t1 - t0
        tm.control += t2 - t1
        tm.physics += t3 - t2
        tm.steps += 1
        tm.per_step.append((t1 - t0, t2 - t1, t3 - t2))
        return self.positions

    def _controls(self, x, vis, live) -> np.ndarray:
        """u_i of every robot: the law on the views of the robots in play (``live``; ``None``: all), 0 for
        the rest.  A view holds the robots' own ids (``index``, ``neighbour_ids``)."""
        # a shared clock (turn-taking), the law's wider reach and the body clearance (controllers.base)
        extra = (self.config.ctrl_dt, self.steps, self._reach, self._body)
        if live is None:
            u, ids = np.empty((self.n, 2)), range(self.n)
            views = local_views(self.env, x, self.radii, self.config.density, vis, *extra)
        else:
            u, ids = np.zeros((self.n, 2)), live
            some = len(live) > 0
            views = (
                local_views(self.env, x[live], self.radii[live], self.config.density, vis, *extra)
                if some
                else []
            )
            views = [
                dataclasses.replace(
                    v, index=int(i), neighbour_ids=tuple(int(live[j]) for j in v.neighbour_ids)
                )
                for i, v in zip(live, views, strict=True)
            ]
        views = announced(self.controller, with_commands(views, self._held))
        for i, view in zip(ids, views, strict=True):
            ui = np.asarray(self.controller(view), dtype=float)
            if ui.shape != (2,) or not np.isfinite(ui).all():
                raise WorldError(
                    f"robot {i}: controller {self.controller!r} returned {ui.tolist()!r} at "
                    f"t = {self.time:.6g} s, not a finite velocity (u_x, u_y)"
                )
            u[i] = ui
        return u

    def _hold_walls(self, start: np.ndarray) -> None:
        """Clip every robot's last physics step at the walls (:class:`sim.world.walls.WallGuard`).

        A robot held on a wall keeps its velocity along it and loses the part out of it, as a hard
        wall would.
        """
        for i, q, out in self._guard.clip(start, self.positions):
            self.data.qpos[self._qadr[i]] = q
            v = self.data.qvel[self._vadr[i]]
            self.data.qvel[self._vadr[i]] = v - max(0.0, float(v @ out)) * out

    @property
    def body_radius(self) -> float:
        """The radius of the robots' body spheres (given, or the default that fits the starts)."""
        return self._body_radius

    # -- a whole run ------------------------------------------------------------------------------

    def _record(self, x):
        # scored with the true, analytic visibility whatever the robots sense
        live = self.in_play
        if live is not None:
            return self._record_in_play(x, live)
        vis = self._analytic_visibility(x)
        h = coverage(self.env, x, self.radii, self.config.density, vis)
        cs = cells(self.env, x, self.radii, vis)
        return h, np.array([c.area for c in cs]), tuple(tuple(int(j) for j in c.neighbours) for c in cs)

    def _record_in_play(self, x, live):
        """H, |W_i| and D_i^r of the robots in play ``live``; a robot out of play has no cell (area 0)."""
        areas = np.zeros(self.n)
        nbs = [()] * self.n
        if not len(live):
            return 0.0, areas, tuple(nbs)
        vis = self._analytic_visibility(x, live)
        h = coverage(self.env, x[live], self.radii[live], self.config.density, vis)
        for i, c in zip(live, cells(self.env, x[live], self.radii[live], vis), strict=True):
            areas[i] = c.area
            nbs[i] = tuple(int(live[j]) for j in c.neighbours)
        return h, areas, tuple(nbs)

    def run(self, duration: float, progress=None, stop=None) -> Recording:
        """Run for ``duration`` simulated seconds from the current state; return the recording.

        ``duration`` is rounded up to a whole number of control steps
        (:func:`control_steps`).  ``progress``, if given, is called as
        ``progress(step, total)`` after every control step.  ``stop``, if given,
        is called as ``stop(world)`` after every control step too; when it returns
        true the run records the current state and returns early (a clean stop at a
        step boundary: for signals, or once the swarm is still).  A
        :class:`~sim.errors.RunFailure` during the run (a robot left A, a bad
        control, or a ``ValueError`` / ``ArithmeticError`` of a solver, raised as
        :class:`~sim.errors.WorldError`) carries the recording up to the last
        record before the fault as its ``recording`` attribute.
        """
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration >= 0):
            raise InvalidParameter(f"duration must be a non-negative number of seconds, got {duration!r}")
        total = control_steps(duration, self.config.ctrl_dt)
        start = time.perf_counter()
        times, pos, cov, areas, nbs, alive = [], [], [], [], [], []
        first_event = len(self._fired)

        def record():
            self.fire_due()
            alive.append(self.alive.copy())
            x = self.positions
            self._check_inside(x)
            h, a, nb = self._record(x)
            times.append(self.time)
            pos.append(x)
            cov.append(h)
            areas.append(a)
            nbs.append(nb)

        def recording():
            events = self.schedule.events
            return Recording(
                alive=np.array(alive[: len(times)]).reshape(-1, self.n) if events else None,
                events=tuple(self._fired[first_event:]),
                env=self.env,
                radii=self.radii.copy(),
                times=np.array(times),
                positions=np.array(pos).reshape(-1, self.n, 2),
                coverage=np.array(cov),
                cell_areas=np.array(areas).reshape(-1, self.n),
                neighbours=tuple(nbs),
                max_coverage=float(max_coverage(self.env, self.radii[self.alive])),
                warnings=self.warnings,
                controller=repr(self.controller),
                wall_seconds=time.perf_counter() - start,
                sensing=self.config.sensing,
                rays=self.config.rays if self.config.sensing == "rays" else 0,
                sim_dt=self.config.sim_dt,
                ctrl_dt=self.config.ctrl_dt,
                seed=int(self.config.seed),
            )

        record()
        try:
            for s in range(1, total + 1):
                self.step()
                stopping = stop is not None and bool(stop(self))
                if s % self.config.record_every == 0 or s == total or stopping:
                    record()
                if progress is not None:
                    progress(s, total)
                if stopping:
                    break
        except RunFailure as exc:
            exc.recording = recording()
            raise
        except (ValueError, ArithmeticError) as exc:
            # a solver that failed mid-run (a degenerate cell, an overflow): the input was accepted, so
            # this is a run failure, and the recording up to the fault is kept
            failure = WorldError(f"the run failed at t = {self.time:.6g} s: {type(exc).__name__}: {exc}")
            failure.recording = recording()
            raise failure from exc
        return recording()
