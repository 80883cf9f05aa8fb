"""When a run stops early: a stop signal, or the swarm at rest (``run.until = "converged"``, Theorem 2)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim.experiments.scenario import Scenario
from sim.geometry import effective_radii
from sim.io import stop_requested

__all__ = ["Convergence", "stop_rule"]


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


def stop_rule(until=None):
    """:meth:`World.run`'s ``stop``: a stop signal (:func:`sim.io.stop_requested`), or ``until`` (e.g.
    :meth:`Convergence.hook`) saying the run is done."""

    def stop(world) -> bool:
        done = until is not None and bool(until(world))
        return stop_requested() or done

    return stop
