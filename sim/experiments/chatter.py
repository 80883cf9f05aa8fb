"""Chatter: a robot that keeps reversing in some 1 s window while its own cell gains no area.

A robot *chatters* when, in some window of :data:`CHATTER_WINDOW` seconds, its consecutive
displacements turn by more than 90° more than :data:`CHATTER_TURNS` times while its cell area
rises by less than :data:`CHATTER_RISE` · |A| over the window.  Precisely, for T records:

- *Moves.*  Displacement k is x(t_{k+1}) − x(t_k).  One of length at most
  :data:`CHATTER_STILL` · scale (the map's length scale), or with the robot out of play at
  either end, is no move and is skipped, so a robot at rest never chatters.
- *Reversals.*  A reversal is a turn of more than 90° (a negative dot product; exactly 90° is
  not one) from a move to the next move, with the robot in play at every record between the
  two.  It turns at record k, where the later move k starts: for two adjacent moves, their
  middle record.
- *Windows.*  A window starts at every record s with t_s + 1 s no later than the last record;
  it holds the records s..e, e the last one with t_e ≤ t_s + 1 s.  It counts the reversals
  turning at records strictly inside it, s < k < e (so both moves of an adjacent turn lie in
  it), and its rise is the cell area at e minus that at s.  A robot is judged only on windows
  where it is in play at all of s..e.  A record spanning less than 1 s has no window.

Everything is scale-free (lengths relative to the scale, areas to |A|).  It is all read from
the records, so chatter at the control period is only visible when a record is taken every
control step (``record_every = 1``); records every k steps see the motion sampled every k steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.errors import InvalidInput
from sim.experiments.scenario import RunSpec
from sim.world import Recording

__all__ = [
    "CHATTER_RISE",
    "CHATTER_STILL",
    "CHATTER_TURNS",
    "CHATTER_WINDOW",
    "STILL_SPEED",
    "Chatter",
    "chatter_at_end",
    "chatter_of",
    "chattering_robots",
    "chattering_robots_of",
    "find_chatter",
    "robot_lengths",
]

CHATTER_WINDOW = 1.0
"""The window, in seconds: 10 to 20 control periods of the bundled scenarios (0.1 s or 0.05 s),
so a robot reversing at every step shows 9 to 19 reversals, far above :data:`CHATTER_TURNS`,
while one second is too short for a robot with a purpose to come back several times."""

CHATTER_TURNS = 3
"""A robot chatters with *more than* this many reversals in a window: up to three allows the
few honest turns of a robot that overshoots and settles, or steps around a vertex."""

CHATTER_RISE = 1e-9
"""The rise of the robot's cell area, as a fraction of |A|, below which the window gained
nothing: far below any real gain in a second, far above the round-off of a cell area."""

CHATTER_STILL = 1e-12
"""A displacement at most this fraction of the map's length scale is no move (round-off of
positions, ~1e-16 of the scale, is four orders of magnitude below it)."""

STILL_SPEED = RunSpec.converged_speed
"""With the robots' lengths given (a recording's min(r_i, diam A)), a move slower than this many
lengths per second is no move either: the speed below which the convergence stop
(:class:`sim.experiments.stopping.Convergence`, ``run.converged_speed``) calls a robot still, so
a robot settling at a maximum of H, its steps shrinking, does not chatter by its round-off."""

_TIME_TOL = 1e-9
"""Relative slack on the window's end: record times are sums of control periods, exact only up
to round-off, so the record at t + 1 s may be stored a few ulps later."""


@dataclass(frozen=True)
class Chatter:
    """A chattering robot and the first window in which it chatters.

    Attributes
    ----------
    robot : int
        The robot's index.
    start, end : float
        The window's first and last record times (``end`` ≤ ``start`` + :data:`CHATTER_WINDOW`).
    reversals : int
        The reversals in the window (more than :data:`CHATTER_TURNS`).
    rise : float
        The robot's cell area at ``end`` minus that at ``start``, in the map's area unit.
    """

    robot: int
    start: float
    end: float
    reversals: int
    rise: float


def _reversals(positions: np.ndarray, alive: np.ndarray, floor) -> np.ndarray:
    """(T, n) bool: whether a reversal turns at each record (the module's docstring); ``floor`` is
    the length of a move at or below which it is no move, a number or a (T − 1, n) array."""
    d = np.diff(positions, axis=0)
    live = alive[:-1] & alive[1:]
    moving = live & (np.hypot(d[..., 0], d[..., 1]) > floor)
    k = np.arange(len(d))[:, None]
    last_move = np.maximum.accumulate(np.where(moving, k, -1), axis=0)
    prev = np.vstack([np.full((1, d.shape[1]), -1), last_move[:-1]])
    last_dead = np.maximum.accumulate(np.where(live, -1, k), axis=0)
    chained = moving & (prev >= 0) & (last_dead < prev)
    before = np.take_along_axis(d, np.maximum(prev, 0)[..., None], axis=0)
    turns = np.zeros(alive.shape, dtype=bool)
    turns[:-1] = chained & (np.einsum("tij,tij->ti", before, d) < 0.0)
    return turns


def _checked(times, positions, cell_areas, area, alive):
    """The inputs as float arrays and a (T, n) ``alive``; :class:`InvalidInput` names a bad one."""
    t = np.asarray(times, dtype=float)
    x = np.asarray(positions, dtype=float)
    a = np.asarray(cell_areas, dtype=float)
    if t.ndim != 1 or x.ndim != 3 or x.shape[0] != len(t) or x.shape[2] != 2:
        raise InvalidInput(f"chatter: positions {x.shape} must be (T, n, 2) with T = {t.shape}")
    alive = np.ones(a.shape, dtype=bool) if alive is None else np.asarray(alive, dtype=bool)
    if a.shape != x.shape[:2] or alive.shape != a.shape:
        raise InvalidInput(f"chatter: cell areas {a.shape} and alive {alive.shape} must be {x.shape[:2]}")
    if np.any(np.diff(t) <= 0) or not (np.isfinite(area) and area > 0):
        raise InvalidInput(f"chatter: times must increase and |A| = {area} be positive")
    return t, x, a, alive


def _windows(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first and last records s, e of each full window (the module's docstring)."""
    tol = _TIME_TOL * CHATTER_WINDOW
    s = np.flatnonzero(t + CHATTER_WINDOW <= t[-1] + tol) if len(t) else np.empty(0, dtype=int)
    return s, np.searchsorted(t, t[s] + CHATTER_WINDOW + tol, side="right") - 1


def find_chatter(
    times, positions, cell_areas, area: float, *, alive=None, scale=None, since=None, lengths=None
) -> list[Chatter]:
    """The chattering robots of a record, each with its first chattering window, by robot.

    Parameters
    ----------
    times : array, shape (T,)
        Record times, increasing, in seconds.
    positions : array, shape (T, n, 2)
    cell_areas : array, shape (T, n)
        The area of each robot's cell, in the map's area unit.
    area : float
        |A|, in the same unit.
    alive : bool array, shape (T, n), optional
        Which robots are in play; a robot is judged only on windows where it is in play at
        every record.  Default: every robot at every record.
    scale : float, optional
        The map's length scale (diam A); default √|A|.
    since : float, optional
        Judge only the windows that start at or after this time (s); default: every window.
    lengths : array, shape (n,), optional
        Each robot's length (min(r_i, diam A)): a move slower than :data:`STILL_SPEED` of it
        per second is no move (a robot the convergence rule calls still does not chatter).
        Default: only moves within :data:`CHATTER_STILL` of the scale are no moves.

    Notes
    -----
    The moves, reversals and windows are those of the module's docstring; the cost is O(T·n).
    Chatter at the control period is only visible with a record every control step.

    Examples
    --------
    >>> t = np.arange(21) * 0.1
    >>> zigzag = np.stack([0.5 + 0.01 * (np.arange(21) % 2), np.full(21, 0.5)], axis=-1)
    >>> x = np.stack([zigzag, np.full((21, 2), 0.2)], axis=1)  # robot 1 at rest
    >>> areas = np.full((21, 2), 0.1)  # neither cell gains area
    >>> find_chatter(t, x, areas, 1.0)
    [Chatter(robot=0, start=0.0, end=1.0, reversals=9, rise=0.0)]
    >>> chattering_robots(t, x, areas, 1.0)
    [0]
    """
    t, x, a, alive = _checked(times, positions, cell_areas, area, alive)
    floor = CHATTER_STILL * (np.sqrt(area) if scale is None else float(scale))
    if lengths is not None:
        slow = STILL_SPEED * np.diff(t)[:, None] * np.asarray(lengths, dtype=float)[None, :]
        floor = np.maximum(floor, slow)
    s, e = _windows(t)
    if since is not None:
        keep = t[s] >= since - 1e-9  # the same slack as the windows' ends: round-off of the record times
        s, e = s[keep], e[keep]
    if len(s) == 0 or a.shape[1] == 0:
        return []
    zero = np.zeros((1, a.shape[1]), dtype=int)
    turned = np.vstack([zero, np.cumsum(_reversals(x, alive, floor), axis=0)])
    dead = np.vstack([zero, np.cumsum(~alive, axis=0)])
    count = turned[e] - turned[np.minimum(s + 1, e)]
    rise = a[e] - a[s]
    hit = (dead[e + 1] == dead[s]) & (count > CHATTER_TURNS) & (rise < CHATTER_RISE * area)
    first = np.argmax(hit, axis=0)
    return [
        Chatter(int(i), float(t[s[w]]), float(t[e[w]]), int(count[w, i]), float(rise[w, i]))
        for i, w in enumerate(first)
        if hit[w, i]
    ]


def chattering_robots(times, positions, cell_areas, area: float, *, alive=None, scale=None) -> list[int]:
    """The sorted indices of the robots that chatter (:func:`find_chatter`)."""
    return [c.robot for c in find_chatter(times, positions, cell_areas, area, alive=alive, scale=scale)]


def chatter_of(recording: Recording, since: float | None = None) -> list[Chatter]:
    """:func:`find_chatter` of a recording, on its map's diameter and its robots' lengths, with its
    robots in play (the windows from ``since`` on)."""
    rec = recording
    return find_chatter(
        rec.times,
        rec.positions,
        rec.cell_areas,
        rec.env.area,
        alive=rec.alive,
        scale=rec.env.diameter,
        since=since,
        lengths=robot_lengths(rec),
    )


def robot_lengths(recording: Recording) -> np.ndarray:
    """min(r_i, diam A) of each robot of a recording: the length its still speed is measured in."""
    return np.minimum(np.asarray(recording.radii, dtype=float), recording.env.diameter)


def chatter_at_end(recording: Recording) -> list[Chatter]:
    """The robots still chattering in the run's last window (the last :data:`CHATTER_WINDOW` seconds)."""
    if not len(recording.times):
        return []
    return chatter_of(recording, since=float(recording.times[-1]) - CHATTER_WINDOW)


def chattering_robots_of(recording: Recording) -> list[int]:
    """The sorted indices of the robots that chatter in a recording (:func:`chatter_of`)."""
    return [c.robot for c in chatter_of(recording)]
