"""Walls that hold at any speed: every physics step of the world is checked along its whole length.

MuJoCo's contacts stop a robot that meets a wall at the speeds the laws run at, but a robot that
moves farther in one physics step than a wall is thick passes through it (a contact is found only
where the geoms overlap at the end of a step).  So after every physics step the world checks each
robot's move, the segment from where it was to where it is, against the walls that its contact
respects (:class:`WallGuard`), and clips it as the kinematic rollout does
(:func:`controllers.rollout.clip_step`, the one definition of "stop at the first wall, never through
a pinch"); the part of the move beyond the wall is projected onto the wall it met, so a robot
driven into a wall slides along it (the projection of eq. 31), and its velocity out of the wall is
removed, as a hard wall would.

What the walls stop (``contact``, :mod:`sim.world.robots`):

* ``"point"``: the centre x_i, on A itself.  A move that ends just outside ∂A, past the wall it
  pressed on, is the contact's own penetration; the world's hold puts it back on ∂A as before
  (:func:`hold_on_boundary`), and a move that leaves A any other way (through a
  thin obstacle, beyond the walls, through a pinch into another wedge) is clipped.
* ``"body"``: the body sphere of radius ρ.  Its contacts are soft: a body pressed on a wall sinks in
  by about its speed times the contact's time constant.  The centre is kept in A eroded by
  :data:`BODY_HOLD` · ρ, so the contacts act as before at the laws' speeds and no body ever
  sinks farther than that into a wall, however fast it is driven.

Only moves that come within round-off of ∂A (of the eroded A for bodies) are looked at closely;
the test for all robots at once is one compiled pass over the edges (:func:`near_walls`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from controllers.rollout import clip_step
from sim.errors import InvalidEnvironment, WorldError
from sim.geometry import Environment
from sim.geometry.visibility import resolves

__all__ = ["BODY_HOLD", "HOLD_SLACK", "NEAR_TOL", "WallGuard", "hold_on_boundary", "near_walls"]

BODY_HOLD = 0.5
"""Fraction of the body radius ρ that the centre of a body robot keeps from ∂A (``contact = "body"``):
the contacts' soft penetration at the laws' speeds stays clear of it (at 0.2 diam(A)/s, measured: about
ρ/3 on a straight wall, 0.46 ρ in the tip of a 14° spike)."""

NEAR_TOL = 1e-12
"""Times (diam(A) + the largest |coordinate|): a move that comes this close to an edge is clipped
by :func:`controllers.rollout.clip_step`; any other move stays in A (it cannot cross ∂A)."""


HOLD_SLACK = 1e-15
"""Times (max |vertex coordinate| + diam(A)): the inward nudges :func:`hold_on_boundary` tries when the
foot of the perpendicular rounds outside A; ten of them stay below the visibility sweep's on-∂A
tolerance (1e-14 of the same scale), so the robot still senses itself on ∂A."""


def hold_on_boundary(env: Environment, point) -> np.ndarray:
    """The point of ∂A nearest to ``point`` (a point just outside A), as a point of A.

    The foot of the perpendicular on the nearest edge; if round-off puts it a
    hair outside A, or where the visibility sweep cannot resolve it (a foot
    within round-off of an oblique edge, about 3 in 1000 on the catalogue's
    zigzag), it is nudged inward along that edge's normal by at most ten
    :data:`HOLD_SLACK` steps, so it stays on ∂A as the visibility sweep sees it.

    Examples
    --------
    >>> env = Environment([(0, 0), (3, 0), (3, 1), (0, 1)])
    >>> hold_on_boundary(env, (1.25, -0.001)).tolist()
    [1.25, 0.0]
    >>> hold_on_boundary(env, (3.002, 1.001)).tolist()  # past a corner: the corner
    [3.0, 1.0]
    """
    p = np.asarray(point, dtype=float)
    e = env.edges
    a, ab = e[:, 0], e[:, 1] - e[:, 0]
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    feet = a + t[:, None] * ab
    k = int(np.argmin(np.hypot(*(feet - p).T)))
    q = feet[k]
    inward = np.array([-ab[k, 1], ab[k, 0]]) / math.hypot(*ab[k])  # A lies left of every edge
    step = HOLD_SLACK * (float(np.abs(env.vertices).max()) + env.diameter)
    for m in range(11):
        c = q + m * step * inward if m else q
        if env.contains(c) and _sweepable(env, c):
            return c
    raise WorldError(f"no point of {env.name!r} within {10 * step:.3g} of the foot {q.tolist()} on ∂A")


def _sweepable(env: Environment, point) -> bool:
    """Whether the visibility sweep resolves ``point`` (a point of A on, or next to, ∂A) by itself."""
    try:
        return resolves(env, point)
    except ZeroDivisionError:  # the sweep divides by zero one ulp from a pinch
        return False


@numba.njit(cache=True)
def _point_segment_d2(px, py, ax, ay, bx, by):
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    t = 0.0
    if ee > 0.0:
        t = ((px - ax) * ex + (py - ay) * ey) / ee
        t = min(max(t, 0.0), 1.0)
    dx = ax + t * ex - px
    dy = ay + t * ey - py
    return dx * dx + dy * dy


@numba.njit(cache=True)
def _segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
    """Whether the closed segments ab and cd properly cross (their end points on strictly opposite sides)."""
    d1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    d3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    d4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


@numba.njit(cache=True)
def near_walls(starts, ends, edges, tol):
    """For each move starts[i] → ends[i], whether it crosses an edge or comes within ``tol`` of one.

    A move that does neither lies in A if it starts in A.

    Examples
    --------
    >>> E = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    >>> near_walls(np.array([[0.5, 0.5], [0.5, 0.5]]), np.array([[0.5, 0.2], [0.5, -0.2]]), E, 1e-9)
    array([False,  True])
    """
    n = starts.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    tol2 = tol * tol
    for i in range(n):
        ax, ay, bx, by = starts[i, 0], starts[i, 1], ends[i, 0], ends[i, 1]
        lox, hix = min(ax, bx) - tol, max(ax, bx) + tol
        loy, hiy = min(ay, by) - tol, max(ay, by) + tol
        for k in range(edges.shape[0]):
            cx, cy, dx, dy = edges[k, 0, 0], edges[k, 0, 1], edges[k, 1, 0], edges[k, 1, 1]
            if max(cx, dx) < lox or min(cx, dx) > hix or max(cy, dy) < loy or min(cy, dy) > hiy:
                continue
            if (
                _segments_cross(ax, ay, bx, by, cx, cy, dx, dy)
                or _point_segment_d2(ax, ay, cx, cy, dx, dy) <= tol2
                or _point_segment_d2(bx, by, cx, cy, dx, dy) <= tol2
                or _point_segment_d2(cx, cy, ax, ay, bx, by) <= tol2
                or _point_segment_d2(dx, dy, ax, ay, bx, by) <= tol2
            ):
                out[i] = True
                break
    return out


def _eroded(env: Environment, distance: float) -> list[Environment]:
    """The connected parts of {p ∈ A : dist(p, ∂A) ≥ distance}, each as an :class:`Environment`."""
    shape = env.polygon.buffer(-distance, quad_segs=4)
    parts = [g for g in getattr(shape, "geoms", [shape]) if not g.is_empty and g.area > 0]
    out = []
    for k, g in enumerate(parts):
        try:
            out.append(
                Environment(
                    np.asarray(g.exterior.coords),
                    [np.asarray(h.coords) for h in g.interiors],
                    name=f"{env.name} eroded by {distance:.3g} (part {k})",
                )
            )
        except InvalidEnvironment:
            continue  # a sliver the round-off of the buffer left: no start lies in it
    return out


class WallGuard:
    """The walls a world's robots may not pass, and the clip of one physics step against them.

    Parameters
    ----------
    env : Environment
    contact : {"point", "body"}
    body_radius : float
        ρ, used when ``contact = "body"``.
    hold : callable
        ``hold(point) -> point of ∂A`` for a point robot a contact let pass ∂A
        (:func:`hold_on_boundary`); may raise :class:`~sim.errors.WorldError`.
    """

    def __init__(self, env: Environment, contact: str, body_radius: float, hold):
        self.env = env
        self.point = contact == "point"
        self.hold = hold
        self.parts = [env] if self.point else _eroded(env, BODY_HOLD * body_radius)
        self._edges = [np.ascontiguousarray(p.edges, dtype=float) for p in self.parts]
        self._all_edges = np.ascontiguousarray(np.concatenate([e.reshape(-1, 2, 2) for e in self._edges]))
        scale = env.diameter + float(np.abs(env.vertices).max())
        self.tol = NEAR_TOL * scale

    def _part(self, p) -> int:
        for k, part in enumerate(self.parts):
            if part.contains(p):
                return k
        return -1

    def clip(self, starts: np.ndarray, ends: np.ndarray) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """The robots whose move starts → ends must be changed: (index, new position, outward normal).

        The normal is that of the wall the robot is held on (the velocity along it, out of the
        wall, is to be removed); a robot whose move stays inside is not listed.
        """
        out = []
        near = near_walls(starts, ends, self._all_edges, self.tol)
        for i in np.flatnonzero(near):
            fix = self._clip_one(starts[i], ends[i])
            if fix is not None:
                out.append((int(i), *fix))
        return out

    def _clip_one(self, a: np.ndarray, b: np.ndarray):
        if self.point:
            k = 0
        else:
            k = self._part(a)
            if k < 0:
                return None  # the centre already sank past the guard (a start on its edge): contacts act
        part, edges = self.parts[k], self._edges[k]
        end = clip_step(part, a, b - a)
        inside = part.contains(b)
        if inside and math.dist(end, b) <= self.tol:
            return None  # the whole move lies in A
        if self.point and not inside:
            held = self._held(part, end, b)
            if held is not None:
                return held
        return _slide(part, edges, end, b)

    def _held(self, part: Environment, end: np.ndarray, b: np.ndarray):
        """A point robot's contact penetration: the hold on ∂A, if the robot slid there along A."""
        try:
            q = self.hold(b)
        except WorldError:
            return None
        if math.dist(clip_step(part, end, q - end), q) > self.tol:
            return None  # the nearest point of ∂A lies beyond a wall (the move tunnelled)
        out = b - q
        n = math.hypot(*out)
        return q, out / n if n > 0 else out


def _slide(part: Environment, edges: np.ndarray, end: np.ndarray, b: np.ndarray):
    """From ``end``, where the move to b left A, along the wall there to the foot of b (eq. 31)."""
    a, ab = edges[:, 0], edges[:, 1] - edges[:, 0]
    t = np.clip(np.einsum("ij,ij->i", end - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    k = int(np.argmin(np.hypot(*(a + t[:, None] * ab - end).T)))
    tk = min(max(float((b - a[k]) @ ab[k] / (ab[k] @ ab[k])), 0.0), 1.0)
    foot = a[k] + tk * ab[k]
    q = clip_step(part, end, foot - end)
    if not part.contains(q):
        q = end
    normal = np.array([ab[k, 1], -ab[k, 0]]) / math.hypot(*ab[k])  # A lies left of every edge
    return q, normal
