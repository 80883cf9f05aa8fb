"""A kinematic rollout, x ← x + dt·u with x kept in A, for tests and quick studies.

The MuJoCo world (``sim.world.loop``) is the real simulator; this helper integrates
the single-integrator model of eq. (1) directly, so the control layer can be
tested without physics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from controllers.base import effective_radii, local_views, validate_robots, view_reach
from sim.errors import InvalidParameter
from sim.geometry.environment import Environment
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
    """The end of the move x → x + step, stopped where it would first cross ∂A.

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> clip_step(env, (0.5, 0.5), (1.0, 0.0)).tolist()
    [1.0, 0.5]
    """
    x = np.asarray(x, float)
    step = np.asarray(step, float)
    target = x + step
    if not np.any(step):
        return x.copy()
    t = _first_wall_hit(x[0], x[1], step[0], step[1], np.ascontiguousarray(env.edges))
    if t < 1.0:
        # a robot already on ∂A that moves along it hits its own wall at t ≈ 0: allowed
        target = x + t * step
    if not env.contains(target):
        # Round-off put the end a hair outside A.  Staying put would freeze a robot that
        # presses on a wall for good, so back off along the step first.
        for shrink in (1 - 1e-12, 1 - 1e-9, 1 - 1e-6):
            p = x + (min(t, 1.0) * shrink) * step
            if env.contains(p):
                return p
        return x.copy()
    return target


@dataclass(frozen=True, eq=False)
class Rollout:
    """Positions (T, n, 2) and H (T,) of a kinematic rollout."""

    positions: np.ndarray
    coverage: np.ndarray
    dt: float


def rollout(
    env: Environment,
    positions,
    radii,
    controller,
    *,
    steps: int,
    dt: float = 0.025,
    density: Density | None = None,
) -> Rollout:
    """Integrate eq. (1), x_i ← x_i + dt·u_i, each u_i from robot i's local view.

    A step is stopped where it would cross ∂A.  Near reflex vertices the law
    itself limits its speed (``max_turn_rate`` of the paper's controller).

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
    x, r = validate_robots(env, positions, radii)
    # one visibility polygon per robot per step, shared by H and the local views
    vis = [visibility(env, p) for p in x]
    xs = [x.copy()]
    hs = [coverage(env, x, r, density, vis)]
    reach = view_reach(controller, dt, float(effective_radii(env, r).max()))
    for k in range(steps):
        views = local_views(env, x, r, density, visibilities=vis, period=dt, clock=k, reach=reach)
        u = np.array([controller(v) for v in views]).reshape(-1, 2)
        step = dt * u
        x = np.array([clip_step(env, xi, si) for xi, si in zip(x, step, strict=True)])
        vis = [visibility(env, p) for p in x]
        xs.append(x.copy())
        hs.append(coverage(env, x, r, density, vis))
    return Rollout(np.array(xs), np.array(hs), dt)
