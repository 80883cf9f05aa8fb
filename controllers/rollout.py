"""A kinematic rollout, x ← x + dt·u with x kept in A, for tests and quick studies.

The MuJoCo world (``sim.world.loop``) is the real simulator; this helper integrates
the single-integrator model of eq. (1) directly, so the control layer can be
tested without physics.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numba
import numpy as np

from controllers.base import (
    announced,
    effective_radii,
    local_views,
    validate_robots,
    view_reach,
    with_commands,
)
from controllers.events import FAIL, RobotEvent, Schedule
from sim.errors import InvalidParameter
from sim.geometry.environment import Environment
from sim.geometry.geodesic import pinches
from sim.geometry.union import Density, coverage
from sim.geometry.visibility import visibility

__all__ = ["Rollout", "clip_step", "rollout"]


@numba.njit(cache=True)
def _first_wall_hit(px, py, dx, dy, E):
    """Smallest t > 0 with p + t·d on an edge of E, or inf."""
    best = np.inf
    for k in range(E.shape[0]):
        ax = E[k, 0, 0] - px
        ay = E[k, 0, 1] - py
        ex = E[k, 1, 0] - E[k, 0, 0]
        ey = E[k, 1, 1] - E[k, 0, 1]
        den = dx * ey - dy * ex
        if den == 0.0:
            continue
        t = (ax * ey - ay * ex) / den
        s = (ax * dy - ay * dx) / den
        if 0.0 <= s <= 1.0 and t > 1e-15 and t < best:
            best = t
    return best


def clip_step(env: Environment, x, step) -> np.ndarray:
    """The end of the move x → x + step, stopped where it would first cross ∂A, or short of a pinch.

    At a pinch (a point where two rings of ∂A touch) A has several wedges, and no
    robot passes from one into another there.  A move that would pass through a
    pinch into another wedge, or end within ``tol`` of a pinch
    (:class:`sim.geometry.geodesic.Pinches`: LENGTH_TOL · (diam(A) + the largest
    |coordinate|)), stops where it comes that close (where it is, if it is already
    closer and heading in): a robot never arrives at a pinch, so its view stays
    that of its wedge, and it never leaves the pinch into another one.  A robot that starts at a
    pinch leaves it into the wedge its step points into (eqs. 30-31 choose one,
    :func:`controllers.base.project_at_boundary`).  A move past a pinch within
    one wedge (along two walls in line) goes on.  A move from a point of ∂A out of A (through
    the wall it starts on, however thin the obstacle behind it) stays where it is.

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> clip_step(env, (0.5, 0.5), (1.0, 0.0)).tolist()
    [1.0, 0.5]

    Along the floor through the tip of a triangle standing on it at (2, 0):

    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)], [[(2, 0), (3, 1), (1, 1)]])
    >>> end = clip_step(env, (1.0, 0.0), (2.0, 0.0))
    >>> bool(0 < 2.0 - end[0] <= 1e-8), float(end[1])
    (True, 0.0)
    """
    x = np.asarray(x, float)
    step = np.asarray(step, float)
    target = x + step
    if not np.any(step):
        return x.copy()
    edges = np.ascontiguousarray(env.edges)
    pin = pinches(env)
    start, rest = x, step
    t = _first_wall_hit(x[0], x[1], step[0], step[1], edges)
    if _leaves_at_start(env, pin.tol, x + 0.5 * min(t, 1.0) * step):
        return x.copy()
    while True:
        if t >= 1.0:
            break
        # a robot already on ∂A that moves along it hits its own wall at t ≈ 0: allowed
        target = start + t * rest
        j = _passed_pinch(env, pin, x, target, rest)
        if j < 0:
            break
        # the walls met at a pinch passed inside one wedge end there: go on from the pinch
        start, rest = pin.points[j], (1.0 - t) * rest
        target = start + rest
        t = _first_wall_hit(start[0], start[1], rest[0], rest[1], edges)
    if not env.contains(target):
        # Round-off put the end a hair outside A.  Staying put would freeze a robot that
        # presses on a wall for good, so back off along the step first.
        for shrink in (1 - 1e-12, 1 - 1e-9, 1 - 1e-6):
            p = start + (min(t, 1.0) * shrink) * rest
            if env.contains(p):
                return _short_of_pinches(env, x, p)
        return x.copy()
    return _short_of_pinches(env, x, target)


def _leaves_at_start(env: Environment, tol: float, mid: np.ndarray) -> bool:
    """Whether a move that meets no wall before ``mid`` (half way to its first hit) left A at once.

    A move from a point of ∂A that heads out of A meets its own wall at t = 0, which the hit test
    skips (a move along a wall would stop there); then the whole stretch up to the next hit is
    outside A, and ``mid`` with it, by more than round-off.
    """
    return not env.contains(mid) and env.boundary_distance(mid) > tol


def _passed_pinch(env: Environment, pin, x: np.ndarray, hit: np.ndarray, d: np.ndarray) -> int:
    """The pinch at ``hit`` that a move from x in direction d passes inside one wedge, or -1."""
    if not len(pin.points):
        return -1
    off = np.hypot(*(pin.points - hit).T)
    j = int(np.argmin(off))
    P, W = pin.points[j], pin.wedges[j]
    if off[j] > pin.tol or not np.any(x != P) or pin.at(env, x) == j:
        return -1
    return j if W.index(x - P)[0] == W.index(d)[0] else -1


def _short_of_pinches(env: Environment, x: np.ndarray, end: np.ndarray) -> np.ndarray:
    """``end``, or the point of [x, end] where it first comes within ``tol`` of a pinch that it
    would pass into another wedge or end too close to (:func:`clip_step`)."""
    pin = pinches(env)
    s = end - x
    if not len(pin.points) or not np.any(s):
        return end
    keep2 = pin.tol**2
    ss = float(s @ s)
    at = pin.at(env, x)
    t_stop = 1.0
    for j, (P, W) in enumerate(zip(pin.points, pin.wedges, strict=True)):
        d = x - P
        b = float(d @ s)
        if j == at or b >= 0.0:
            continue  # at the pinch, or moving away from it
        e = end - P
        ee = float(e @ e)
        foot = -b / ss  # where the line through the step passes closest to P
        h2 = (s[0] * d[1] - s[1] * d[0]) ** 2 / ss
        if (h2 if foot <= 1.0 else ee) > keep2:
            continue  # never comes that close
        if ee >= keep2 and W.index(d)[0] == W.index(e)[0]:
            continue  # past the pinch, in the same wedge
        # the first point of the step at distance min(keep, |x − P|) from P
        rho2 = min(keep2, float(d @ d))
        t_in = foot - math.sqrt(max(rho2 - h2, 0.0) / ss)
        t_stop = min(t_stop, max(t_in, 0.0))
    if t_stop >= 1.0:
        return end
    # The cut lies on [x, end], in A; where that runs along a wall, round-off may put it a hair
    # out.  Each point a little farther back is rounded afresh: at most 16 · tol from the pinch.
    back = pin.tol / math.sqrt(ss)
    for m in (0.0, 1e-6, 1e-3, 1.0, 3.0, 7.0, 15.0):
        p = x + max(t_stop - m * back, 0.0) * s
        if env.contains(p):
            return p
    return x.copy()


@dataclass(frozen=True, eq=False)
class Rollout:
    """Positions (T, n, 2) and H (T,) of a kinematic rollout.

    With events, ``alive`` (T, n) says which robots were in play at each step, and ``fired`` holds
    ``(event index, step, H just before, H just after)`` for each event; ``None`` and ``()`` without.
    """

    positions: np.ndarray
    coverage: np.ndarray
    dt: float
    alive: np.ndarray | None = None
    fired: tuple = ()


def rollout(
    env: Environment,
    positions,
    radii,
    controller,
    *,
    steps: int,
    dt: float = 0.025,
    density: Density | None = None,
    events: Schedule | tuple[RobotEvent, ...] = (),
) -> Rollout:
    """Integrate eq. (1), x_i ← x_i + dt·u_i, each u_i from robot i's local view.

    A step is stopped where it would cross ∂A.  Near reflex vertices the law
    itself limits its speed (``max_turn_rate`` of the paper's controller).
    ``events`` are robot failures and arrivals, fired as the world fires them
    (:mod:`controllers.events`): the robots out of play stay put and are left
    out of the views and of H.

    Examples
    --------
    >>> from controllers.visibility_power import VisibilityPowerController
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> run = rollout(env, [(0.9, 1.0), (1.1, 1.0)], [0.5, 0.5], VisibilityPowerController(), steps=20)
    >>> bool(run.coverage[-1] > run.coverage[0])
    True
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise InvalidParameter("rollout", "dt", f"must be positive, got {dt!r}")
    schedule = (
        events if isinstance(events, Schedule) else Schedule(len(np.reshape(positions, (-1, 2))), events)
    )
    if schedule.events:
        x, r = validate_robots(env, *schedule.with_joins(positions, radii))
        return _rollout_events(env, x, r, controller, steps, dt, density, schedule)
    x, r = validate_robots(env, positions, radii)
    # one visibility polygon per robot per step, shared by H and the local views
    vis = [visibility(env, p) for p in x]
    xs = [x.copy()]
    hs = [coverage(env, x, r, density, vis)]
    reach = view_reach(controller, dt, float(effective_radii(env, r).max()))
    u = np.zeros((len(x), 2))  # each robot's last command, as the world holds it
    for k in range(steps):
        views = local_views(env, x, r, density, visibilities=vis, period=dt, clock=k, reach=reach)
        views = announced(controller, with_commands(views, u))
        u = np.array([controller(v) for v in views]).reshape(-1, 2)
        step = dt * u
        x = np.array([clip_step(env, xi, si) for xi, si in zip(x, step, strict=True)])
        vis = [visibility(env, p) for p in x]
        xs.append(x.copy())
        hs.append(coverage(env, x, r, density, vis))
    return Rollout(np.array(xs), np.array(hs), dt)


def _rollout_events(env, x, r, controller, steps, dt, density, schedule: Schedule) -> Rollout:
    """:func:`rollout` with failures and arrivals: the law and H see the robots in play only."""
    alive = schedule.initial_alive()
    fired: list = []

    def h_of(x, vis):
        live = np.flatnonzero(alive)
        if not len(live):
            return 0.0
        return coverage(env, x[live], r[live], density, [vis[i] for i in live])

    def fire(step, x, vis):
        for k in schedule.due(step, dt, len(fired)):
            e = schedule.events[k]
            before = h_of(x, vis)
            alive[e.robot] = e.kind != FAIL
            fired.append((k, step, before, h_of(x, vis)))

    vis = [visibility(env, p) for p in x]
    fire(0, x, vis)
    xs, hs, lives = [x.copy()], [h_of(x, vis)], [alive.copy()]
    held = np.zeros((len(x), 2))  # each robot's last command (0 out of play), as the world holds it
    for s in range(steps):
        fire(s, x, vis)
        live = np.flatnonzero(alive)
        if len(live):
            reach = view_reach(controller, dt, float(effective_radii(env, r[live]).max()))
            views = local_views(
                env, x[live], r[live], density, [vis[i] for i in live], period=dt, clock=s, reach=reach
            )
            # the views name robots by their own ids, as the world's do
            views = [
                dataclasses.replace(
                    v, index=int(i), neighbour_ids=tuple(int(live[j]) for j in v.neighbour_ids)
                )
                for i, v in zip(live, views, strict=True)
            ]
            views = announced(controller, with_commands(views, held))
            x, held = x.copy(), np.zeros_like(held)
            for i, v in zip(live, views, strict=True):
                held[i] = np.asarray(controller(v), dtype=float).reshape(2)
                x[i] = clip_step(env, x[i], dt * held[i])
            vis = [visibility(env, p) for p in x]
        fire(s + 1, x, vis)
        xs.append(x.copy())
        hs.append(h_of(x, vis))
        lives.append(alive.copy())
    return Rollout(np.array(xs), np.array(hs), dt, np.array(lives), tuple(fired))
