"""The simulation behind both environments: a scenario's MuJoCo world, stepped with the agents' velocities.

:class:`CoverageEngine` owns a :class:`sim.world.World` built by
:func:`sim.experiments.build_world`, whose controller is replaced by
:class:`HeldVelocity`: each control step the world builds the robots' local
views and asks its controller for u_i, and the held velocity answers with the
action the agent chose.  So an environment step is exactly one
:meth:`sim.world.World.step` (read, sense, hold u_i for ``ctrl_dt``, the
physics substeps; the walls act through contacts), and a policy that returns
the paper's law moves the robots as ``python -m sim run`` does.

After every reset and step the engine measures, from the true (analytic)
visibility whatever the robots sense:

* H(X), eq. (2), by :func:`sim.geometry.coverage`;
* each robot's share Φ_i = ∫_{V_i} φ of it, V_i its range-limited visibility
  power cell (eq. 10, :func:`sim.geometry.cells`); by Lemma 5 the cells
  partition the covered area, so Σ_i Φ_i = H(X).

The reward of robot i for a step is ΔΦ_i = Φ_i(t + Δt) − Φ_i(t), its share's
change: the rewards sum to ΔH (to rounding, ~1e-15 per robot).

Which robots are in play is the boolean array :attr:`CoverageEngine.active`,
the world's (:mod:`controllers.events`): a scenario's ``[[events]]`` fail
robots and add new ones (ids n, n + 1, … after the scenario's n).  An event
fires at the first control step at or after its time, before that step's
observation; a robot out of play has no share, no view and an observation of
zeros, its agent leaves the environments' ``agents`` (a failure terminates
it), and its action is held at zero.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from controllers.base import announced, effective_radii, local_views, view_reach, with_commands
from sim.envs.observation import SPEED_FRACTION, Layout, encode
from sim.errors import InvalidInput, InvalidParameter, WorldError
from sim.experiments import Scenario, build_world, load_scenario
from sim.geometry import cells, coverage, max_coverage, uniform_points
from sim.geometry.densities import arcs_integral, segments_integral
from sim.geometry.visibility import visibility
from sim.viz.frames import FrameRenderer, fitted_size
from sim.world import Recording, StepTiming, resolved

__all__ = ["START_MODES", "CoverageEngine", "HeldVelocity", "cell_measure"]

START_MODES = ("scenario", "random")
"""Where a reset puts the robots: the scenario's positions, or uniformly random ones drawn from the seed."""


class HeldVelocity:
    """The world's controller inside an environment: u_i is the velocity the agent chose, held for one step.

    Examples
    --------
    >>> held = HeldVelocity(2)
    >>> held.u[1] = (0.5, -0.25)
    >>> from types import SimpleNamespace
    >>> held(SimpleNamespace(index=1)).tolist()
    [0.5, -0.25]
    """

    def __init__(self, n: int):
        self.u = np.zeros((n, 2))

    def __call__(self, view) -> np.ndarray:
        return self.u[view.index].copy()

    def __repr__(self) -> str:
        return "HeldVelocity()"


def cell_measure(cell, env, density) -> float:
    """Φ(V) = ∫_V φ over one power cell: |V| / |A| for the uniform density, else Green's theorem.

    The cell's boundary (segments oriented with the cell on the left, and arcs
    of its robot's circle) is integrated as :func:`sim.geometry.coverage`
    integrates the exposed boundary of the union.

    Examples
    --------
    >>> import math
    >>> from sim.geometry import Environment, cells
    >>> sq = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> (c,) = cells(sq, [(2.0, 2.0)], [1.0])
    >>> round(cell_measure(c, sq, None) * 16, 12) == round(math.pi, 12)
    True
    """
    if density is None:
        return cell.area / env.area
    reg = cell.region
    total = segments_integral(density, reg.segments[:, 0], reg.segments[:, 1]) if len(reg.segments) else 0.0
    if len(reg.arcs):
        total += arcs_integral(density, reg.center, reg.radius, reg.arcs)
    return float(total)


class CoverageEngine:
    """A scenario's world, reset and stepped with velocities; its observations, shares and recording.

    Parameters
    ----------
    scenario : Scenario, str or path
        A loaded scenario, a bundled scenario's name or a scenario file.
    start : {"scenario", "random"}
        Where :meth:`reset` puts the robots: the scenario's positions, or
        positions drawn uniformly in A from the reset's generator, at least two
        body radii from the walls.
    max_neighbours : int or None
        M, the neighbour pad size (``None``: n − 1, every robot).

    Examples
    --------
    >>> from sim.experiments.scenario import ASSETS
    >>> eng = CoverageEngine(ASSETS.parent / "tests" / "data" / "small.toml")
    >>> eng.reset(np.random.default_rng(0))
    >>> eng.total_steps, eng.speed, round(float(sum(eng.shares)) - eng.coverage, 12)
    (20, 1.0, 0.0)
    """

    def __init__(self, scenario, *, start: str = "scenario", max_neighbours: int | None = None):
        if not isinstance(scenario, Scenario):
            scenario = load_scenario(scenario)
        if start not in START_MODES:
            raise InvalidParameter("coverage env", "start", f"must be one of {START_MODES}, got {start!r}")
        self.scenario = scenario
        self.env = scenario.env
        self.n = scenario.schedule.n_total
        self.start = start
        self.held = HeldVelocity(self.n)
        self.law = scenario.controller.make(scenario.env)
        """The scenario's own law (the views are built for it; the world runs the agents' velocities)."""
        self.world = self._build(scenario)
        run = scenario.run
        self.layout = Layout.of(
            self.env, self.world.radii, sensing=run.sensing, rays=run.rays, max_neighbours=max_neighbours
        )
        self.speed = SPEED_FRACTION * self.layout.scale
        """V: the velocity (per component, m/s) of an action component of 1."""
        self.total_steps = round(run.duration / run.ctrl_dt)
        """Control steps in an episode: the scenario's duration, rounded as :meth:`World.run` rounds it."""
        self.active = np.ones(self.n, dtype=bool)
        self.steps = -1  # no episode until the first reset

    def _build(self, scenario):
        world = build_world(scenario)
        world.controller = self.held
        return world

    # -- episode -------------------------------------------------------------------------------------

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode at t = 0, at rest; ``rng`` draws the positions of ``start="random"``."""
        if self.start == "random":
            margin = 2.0 * resolved(self.env, self.world.options).robot_radius
            x0 = uniform_points(self.env, self.scenario.robots.n, rng, margin=margin)
            robots = dataclasses.replace(self.scenario.robots, positions=tuple(map(tuple, x0.tolist())))
            self.world = self._build(dataclasses.replace(self.scenario, robots=robots))
        else:
            self.world.reset()
        self.world.timing = StepTiming()
        self.held.u[:] = 0.0
        self.steps = 0
        self._history = {
            "times": [],
            "positions": [],
            "coverage": [],
            "cell_areas": [],
            "neighbours": [],
            "alive": [],
        }
        self._started = time.perf_counter()
        self._measure()

    def step(self, velocities) -> np.ndarray:
        """One control step with ``velocities`` (n, 2) m/s held; returns every robot's reward ΔΦ_i."""
        if self.steps < 0:
            raise InvalidInput("step() before reset(): call reset() first")
        if self.steps >= self.total_steps:
            raise InvalidInput(
                f"step() after the episode ended at t = {self.world.time:.6g} s (the scenario's duration); "
                "call reset()"
            )
        self.held.u[:] = np.where(self.active[:, None], velocities, 0.0)
        before = self.shares
        self.world.step()
        self.steps += 1
        self._measure()
        return self.shares - before

    @property
    def truncated(self) -> bool:
        """Whether the episode has reached the scenario's duration."""
        return self.steps >= self.total_steps

    def _measure(self) -> None:
        """Positions, sensed VPs, H and the shares Φ_i at the current state; one record of the episode."""
        world = self.world
        world.fire_due()
        self.active = world.alive.copy()
        x = world.positions
        for i, p in enumerate(x):
            if not self.env.contains(p):
                raise WorldError(
                    f"robot {i} left the environment {self.env.name!r} at t = {world.time:.6g} s: "
                    f"position {p.tolist()} (the walls did not hold it)"
                )
        self.positions = x
        live = np.flatnonzero(self.active)
        self._sensed = world.sense(x, live)
        truth = (
            self._sensed if world.config.sensing == "analytic" else [visibility(self.env, x[i]) for i in live]
        )
        density = world.config.density
        xs, rs = x[live], world.radii[live]
        cs = cells(self.env, xs, rs, truth) if len(live) else []
        self.coverage = float(coverage(self.env, xs, rs, density, truth)) if len(live) else 0.0
        self.shares = np.zeros(self.n)
        areas, nbs = np.zeros(self.n), [()] * self.n
        for i, c in zip(live, cs, strict=True):
            self.shares[i] = cell_measure(c, self.env, density)
            areas[i] = c.area
            nbs[i] = tuple(int(live[j]) for j in c.neighbours)
        self._views = None
        h = self._history
        h["times"].append(world.time)
        h["positions"].append(x)
        h["coverage"].append(self.coverage)
        h["cell_areas"].append(areas)
        h["neighbours"].append(tuple(nbs))
        h["alive"].append(self.active.copy())

    # -- what the robots know ------------------------------------------------------------------------

    def views(self) -> list:
        """Every robot's :class:`controllers.base.LocalView`, built as :meth:`World.step` builds it
        (from the robots in play, with their own ids); ``None`` for a robot out of play."""
        if self._views is None:
            w = self.world
            # the scenario's law, as World.step serves it: the shared clock, the reach it asks for
            # and, when the robots' bodies collide, their radius as the clearance from the walls
            period = w.config.ctrl_dt
            reach = view_reach(self.law, period, float(effective_radii(self.env, w.radii).max()))
            clearance = w.body_radius if w.options.contact == "body" else 0.0
            live = np.flatnonzero(self.active)
            self._views = [None] * self.n
            if len(live):
                views = local_views(
                    self.env,
                    self.positions[live],
                    w.radii[live],
                    w.config.density,
                    self._sensed,
                    period,
                    w.steps,
                    reach,
                    clearance,
                )
                if len(live) < self.n:
                    views = [
                        dataclasses.replace(
                            v, index=int(i), neighbour_ids=tuple(int(live[j]) for j in v.neighbour_ids)
                        )
                        for i, v in zip(live, views, strict=True)
                    ]
                # each robot's last command and the law's second message round, as World.step serves them
                views = with_commands(views, self.held.u)
                for i, v in zip(live, announced(self.law, views), strict=True):
                    self._views[i] = v
        return self._views

    def observations(self) -> dict:
        """Every robot's observation, stacked (:func:`sim.envs.observation.encode`); new arrays on every call.

        A robot out of play observes zeros."""
        views = self.views()
        live = np.flatnonzero(self.active)
        if len(live) == self.n:
            return encode(views, self.layout)
        out = encode([views[i] for i in live], self.layout)
        full = {}
        for name, a in out.items():
            full[name] = np.zeros((self.n, *a.shape[1:]), a.dtype)
            full[name][live] = a
        return full

    def to_action(self, velocity) -> np.ndarray:
        """The action of a velocity u (m/s): a = u / V, exact; :class:`InvalidInput` beyond the bound V."""
        a = np.asarray(velocity, dtype=float) / self.speed
        if not np.all(np.abs(a) <= 1.0):
            raise InvalidInput(
                f"velocity {np.asarray(velocity).tolist()} is beyond the action bound of {self.speed:g} m/s "
                "per component (or not finite)"
            )
        return a

    # -- what was recorded ---------------------------------------------------------------------------

    def recording(self) -> Recording:
        """The episode so far, in the form :meth:`World.run` records (one sample per control step)."""
        if self.steps < 0:
            raise InvalidInput("recording() before reset(): call reset() first")
        h, w = self._history, self.world
        return Recording(
            env=self.env,
            radii=w.radii.copy(),
            times=np.array(h["times"]),
            positions=np.array(h["positions"]).reshape(-1, self.n, 2),
            coverage=np.array(h["coverage"]),
            cell_areas=np.array(h["cell_areas"]).reshape(-1, self.n),
            neighbours=tuple(h["neighbours"]),
            max_coverage=float(max_coverage(self.env, w.radii[self.active])),
            alive=np.array(h["alive"]).reshape(-1, self.n) if w.schedule.events else None,
            events=w.fired,
            warnings=w.warnings,
            controller=repr(w.controller),
            wall_seconds=time.perf_counter() - self._started,
            sensing=w.config.sensing,
            rays=w.config.rays if w.config.sensing == "rays" else 0,
            sim_dt=w.config.sim_dt,
            ctrl_dt=w.config.ctrl_dt,
            seed=int(w.config.seed),
        )

    def render(self) -> np.ndarray:
        """The current state as an (H, W, 3) uint8 frame within the scenario's video size (offscreen EGL).

        Drawn by :class:`sim.viz.frames.FrameRenderer` from the episode's
        recording: cells, sensing circles and trajectories so far, and the strip with the
        time and H(t); the frame has the video's size, :func:`sim.viz.frames.fitted_size`.
        """
        size = fitted_size(self.scenario.env, self.scenario.video.size)
        with FrameRenderer(self.recording(), size=size, model_xml=self.world.xml) as fr:
            return fr.render(-1)
