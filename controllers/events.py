"""Robot failures and arrivals: a schedule of events, and which robots are in play at each control step.

A swarm starts with robots ``0 … n−1``.  A ``"join"`` event adds a robot: the
k-th join of the schedule (in its order, which is time order) is robot
``n + k``, so every robot has one id for the whole run.  A ``"fail"`` event
takes a robot out of play for good.  The law is distributed, so an event
changes nothing but who is in play: a robot out of play (failed, or not yet
joined) does not move, sense or broadcast, is in no other robot's local view,
and its disc is not part of H.  The paper's robots are points that never
collide, so a failed robot is no obstacle either; it stays where it stopped.

An event at time τ fires at the first control step at or after τ: step
``s = ⌈τ / ctrl_dt⌉`` (τ within :data:`STEP_TOL` of a step's time counts as
that step), before that step senses, and before the record taken at that
time, so an event at the run's duration still shows in its last record.

Examples
--------
>>> s = Schedule(2, (RobotEvent(0.0, 2, "join", (0.5, 0.5), 0.3), RobotEvent(0.12, 0, "fail")))
>>> s.n_total, s.initial_alive().tolist(), [s.step_of(e, 0.05) for e in s.events]
(3, [True, True, False], [0, 3])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.errors import InvalidParameter

__all__ = ["EVENT_KINDS", "FAIL", "JOIN", "STEP_TOL", "RobotEvent", "Schedule"]

FAIL = "fail"
"""The kind of event that takes a robot out of play."""

JOIN = "join"
"""The kind of event that adds a robot."""

EVENT_KINDS = (FAIL, JOIN)
"""The kinds of robot event."""

STEP_TOL = 1e-9
"""Relative slack of "τ / ctrl_dt is a whole number of steps" (decimal times are not exact in binary)."""


@dataclass(frozen=True)
class RobotEvent:
    """One failure or arrival: at ``time`` (s), robot ``robot`` fails, or joins at ``position`` with
    sensing radius ``radius`` (a join only; ``math.inf`` for an unlimited sensor)."""

    time: float
    robot: int
    kind: str
    position: tuple[float, float] | None = None
    radius: float | None = None


def _fault(k: int, key: str, msg: str) -> InvalidParameter:
    return InvalidParameter("robot events", f"events[{k}].{key}", msg)


@dataclass(frozen=True)
class Schedule:
    """The events of a run of ``n`` initial robots, checked: each names a robot that exists and is in
    play (a fail) or the next new id (a join); times are ≥ 0 and in order; no robot fails twice.

    Examples
    --------
    >>> Schedule(3, (RobotEvent(1.0, 1, "fail"), RobotEvent(2.0, 1, "fail")))
    Traceback (most recent call last):
    ...
    sim.errors.InvalidParameter: robot events: events[1].robot robot 1 already failed (events[0])
    """

    n: int
    events: tuple[RobotEvent, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "events", tuple(self.events))
        total = self.n
        failed: dict[int, int] = {}
        last = 0.0
        for k, e in enumerate(self.events):
            if e.kind not in EVENT_KINDS:
                raise _fault(k, "kind", f"must be one of {', '.join(map(repr, EVENT_KINDS))}, got {e.kind!r}")
            if not (math.isfinite(e.time) and e.time >= 0):
                raise _fault(k, "time", f"must be a number of seconds >= 0, got {e.time!r}")
            if e.time < last:
                raise _fault(k, "time", f"events must be listed in time order, got {e.time:g} after {last:g}")
            last = e.time
            if e.kind == JOIN:
                if e.robot != total:
                    raise _fault(
                        k,
                        "robot",
                        f"a join adds robot {total} (the next id after robots 0-{total - 1}), got {e.robot}",
                    )
                if e.position is None or e.radius is None:
                    raise _fault(k, "position" if e.position is None else "radius", "is required for a join")
                total += 1
            else:
                if e.position is not None or e.radius is not None:
                    raise _fault(k, "position" if e.position is not None else "radius", "is only for a join")
                if not 0 <= e.robot < total:
                    raise _fault(k, "robot", f"robot {e.robot} does not exist ({total} robots)")
                if e.robot in failed:
                    raise _fault(k, "robot", f"robot {e.robot} already failed (events[{failed[e.robot]}])")
                failed[e.robot] = k

    @property
    def joins(self) -> tuple[RobotEvent, ...]:
        """The join events, in id order."""
        return tuple(e for e in self.events if e.kind == JOIN)

    @property
    def n_total(self) -> int:
        """Every robot of the run: the initial ones and the joined ones."""
        return self.n + len(self.joins)

    def with_joins(self, positions, radii) -> tuple[np.ndarray, np.ndarray]:
        """The initial positions and radii with the joining robots' appended, in id order (unchanged
        without joins).

        Examples
        --------
        >>> s = Schedule(1, (RobotEvent(1.0, 1, "join", (0.2, 0.3), 0.5),))
        >>> [a.tolist() for a in s.with_joins([(0.5, 0.5)], [0.4])]
        [[[0.5, 0.5], [0.2, 0.3]], [0.4, 0.5]]
        """
        joins = self.joins
        if not joins:
            return positions, radii
        x = np.concatenate([np.asarray(positions, float).reshape(-1, 2), [e.position for e in joins]])
        r = np.concatenate([np.asarray(radii, float).reshape(-1), [e.radius for e in joins]])
        return x, r

    def initial_alive(self) -> np.ndarray:
        """Which robots are in play at t = 0 before any event: the initial ones."""
        alive = np.zeros(self.n_total, dtype=bool)
        alive[: self.n] = True
        return alive

    @staticmethod
    def step_of(event: RobotEvent, ctrl_dt: float) -> int:
        """The control step at which ``event`` fires: the first at or after its time."""
        ratio = event.time / ctrl_dt
        near = round(ratio)
        return near if abs(ratio - near) <= STEP_TOL * max(ratio, 1.0) else math.ceil(ratio)

    def due(self, step: int, ctrl_dt: float, fired: int) -> list[int]:
        """Indices (from ``fired`` on) of the events that fire at or before control ``step``."""
        out = []
        for k in range(fired, len(self.events)):
            if self.step_of(self.events[k], ctrl_dt) > step:
                break
            out.append(k)
        return out
