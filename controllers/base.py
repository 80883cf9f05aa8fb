"""The controller interface: a pure function from one robot's local view to a velocity.

A controller never steps physics and never reads global state.  It sees only
what robot i can know under Assumption 2 of the paper: its own position,
radius and camera data (its visibility polygon VP_i, whose straight edges are
either walls of ∂A it sees or frontiers), and what the robots inside its
communication disc B_c^i (radius r_i + R_max, eq. 12) send it: their
positions, radii and visibility polygons.  R_max, the largest sensing radius in
the swarm, is a constant every robot is configured with.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sim.errors import InvalidParameter, InvalidRobots
from sim.geometry.environment import Environment
from sim.geometry.geodesic import wedge_fans
from sim.geometry.neighbours import communication_lists
from sim.geometry.union import Density, as_density, effective_radii, validate_robots
from sim.geometry.visibility import Visibility, visibility
from sim.io import is_infinity

__all__ = [
    "REVERSALS",
    "Controller",
    "LocalView",
    "announced",
    "as_limit",
    "check_gains",
    "check_map_law",
    "check_reversal",
    "check_view",
    "communication_neighbours",
    "covered_area_gradient",
    "effective_radii",
    "limit_speed",
    "local_view",
    "local_views",
    "project_at_boundary",
    "require_map",
    "slide_on_reversal",
    "validate_robots",
    "view_reach",
    "with_commands",
]


@dataclass(frozen=True, eq=False)
class LocalView:
    """Everything robot ``index`` knows when it computes its control input.

    Attributes
    ----------
    index : int
        The robot's label (used only in messages and for tie-breaks).
    position : ndarray, shape (2,)
    radius : float
        Sensing radius r_i; ``math.inf`` for an unlimited sensor.
    visibility : Visibility
        Its own visibility polygon VP_i with frontiers (what its camera sees).
    neighbour_ids : tuple of int
        Robots j ≠ i with ‖x_j − x_i‖ ≤ r_i + R_max (the set B_c^i of eq. 12), or
        ≤ r_i + R_max + ``reach`` when the view reaches farther.
    neighbour_positions : ndarray, shape (k, 2)
    neighbour_radii : ndarray, shape (k,)
    neighbour_visibility : tuple of Visibility
        The visibility polygons the neighbours broadcast.
    r_max : float
        R_max, the largest finite sensing radius of the swarm.
    r_inf : float
        The common radius R_∞ ≥ diam(conv A) that stands for an unlimited sensor
        in power distances (study 5 of the paper).
    area : float
        |A| (a scalar every robot can be configured with, not a map): it turns
        ∂H/∂x_i into the gradient of the covered area for a normalised density
        (:func:`covered_area_gradient`).  The paper's law with the uniform
        density does not use it.
    density : Density or None
        φ; ``None`` is the uniform density.
    period : float or None
        The control period (s) over which u_i is held, x_i ← x_i + period·u_i
        in the kinematic model; ``None`` when the caller did not say (a law that
        needs it, such as the line search of
        :class:`controllers.visibility_power.VisibilityPowerController`, then
        refuses the view).
    clock : int or None
        The number of control periods elapsed, a clock the robots share (the
        turn-taking of the line search draws its priorities from it); ``None``
        when the caller did not say.
    reach : float
        How far beyond eq. (12) the view reaches: ``neighbour_ids`` are the robots
        j with ‖x_j − x_i‖ ≤ r_i + R_max + reach.  Eq. (12) alone is ``reach = 0``;
        a law that lets robots move in the same period needs the robots that can
        meet C_i within one step of each (see :func:`view_reach`).
    clearance : float
        The radius of the robot's body: how close its centre can come to ∂A (0 for a
        point robot, as in the paper).  A law that plans exact steps keeps its centre
        this far from the walls, where contact would move it off the plan.
    neighbour_free : tuple of bool
        What each neighbour announced in this period's second message round
        (:func:`announced`): ``True`` for a neighbour whose law declared itself free to
        move (the escape of :mod:`controllers.local_check`).  Empty when the law
        announces nothing.
    free : bool
        What the robot itself announced in that round (``False`` without one).
    last_command : ndarray, shape (2,), or None
        The velocity the robot held over the last control period: its own command, which it
        knows without sensing anything (:func:`with_commands`); ``None`` when the caller does
        not say.

    Whether x_i lies on ∂A, and the tangent there (eqs. 30-31), is read from
    the robot's own visibility polygon: a robot on ∂A is a vertex of VP_i,
    between two wall pieces.
    """

    index: int
    position: np.ndarray
    radius: float
    visibility: Visibility
    neighbour_ids: tuple
    neighbour_positions: np.ndarray
    neighbour_radii: np.ndarray
    neighbour_visibility: tuple
    r_max: float
    r_inf: float
    area: float
    density: Density | None = None
    period: float | None = None
    clock: int | None = None
    reach: float = 0.0
    clearance: float = 0.0
    neighbour_free: tuple = ()
    free: bool = False
    last_command: np.ndarray | None = None


class Controller(Protocol):
    """A control law: ``u_i = controller(view)``."""

    def __call__(self, view: LocalView) -> np.ndarray: ...


def unlimited_radius(env: Environment) -> float:
    """R_∞: the common stand-in radius for unlimited sensors, larger than diam(conv A)."""
    return float(effective_radii(env, [math.inf])[0])


def communication_neighbours(positions, radii, i: int, r_max: float) -> np.ndarray:
    """Indices j ≠ i inside robot i's communication disc B_c^i (eq. 12), radius r_i + R_max."""
    x = np.asarray(positions, dtype=float)
    d = np.hypot(*(x - x[i]).T)
    mask = d <= radii[i] + r_max
    mask[i] = False
    return np.flatnonzero(mask)


def local_view(
    env: Environment,
    positions,
    radii,
    i: int,
    density: Density | None = None,
    visibilities: Sequence[Visibility] | None = None,
    period: float | None = None,
    clock: int | None = None,
    reach: float = 0.0,
    clearance: float = 0.0,
) -> LocalView:
    """Robot i's local view, built from the global state by the world (never by a controller).

    ``period`` is the control period over which the world holds u_i (``None``: not given),
    ``clock`` the number of periods elapsed, ``reach`` how far beyond r_i + R_max
    (eq. 12) the robot hears its neighbours (:func:`view_reach`), and ``clearance`` the
    radius of its body.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> view = local_view(env, [(1, 1), (1.5, 1), (3.5, 3.5)], [0.2, 0.3, 0.3], 0, period=0.05)
    >>> view.neighbour_ids, view.period  # robot 2 is beyond r_0 + R_max = 0.5
    ((1,), 0.05)
    """
    x = np.asarray(positions, dtype=float)
    r = effective_radii(env, radii)
    d = np.hypot(*(x - x[i]).T)
    extra = (
        _check_period(period),
        _check_clock(clock),
        _check_reach(reach),
        _check_reach(clearance, "clearance"),
    )
    mask = d <= r[i] + float(r.max()) + extra[2]
    mask[i] = False
    return _view(env, x, r, i, np.flatnonzero(mask), density, visibilities, *extra)


def _check_period(period) -> float | None:
    if period is None:
        return None
    if isinstance(period, bool) or not isinstance(period, numbers.Real):
        raise InvalidParameter("local view", "period", f"must be a number of seconds or None, got {period!r}")
    if not (period > 0 and math.isfinite(period)):
        raise InvalidParameter(
            "local view", "period", f"must be a positive finite number of seconds, got {period!r}"
        )
    return float(period)


def _check_clock(clock) -> int | None:
    if clock is None:
        return None
    if isinstance(clock, bool) or not isinstance(clock, numbers.Integral) or clock < 0:
        raise InvalidParameter("local view", "clock", f"must be a whole number >= 0 or None, got {clock!r}")
    return int(clock)


def _check_reach(reach, key: str = "reach") -> float:
    if isinstance(reach, bool) or not isinstance(reach, numbers.Real) or not (0 <= reach < math.inf):
        raise InvalidParameter("local view", key, f"must be a finite length >= 0, got {reach!r}")
    return float(reach)


def _view(
    env, x, r, i, nb, density, visibilities, period=None, clock=None, reach=0.0, clearance=0.0, radii=None
) -> LocalView:
    """Robot i's view with the neighbours ``nb`` (ascending indices of B_c^i); ``radii`` = (R_max, R_∞)."""
    r_max, r_inf = (float(r.max()), unlimited_radius(env)) if radii is None else radii

    def vis_of(j):
        return visibilities[j] if visibilities is not None else visibility(env, x[j])

    ids = nb.tolist()
    return LocalView(
        index=i,
        position=x[i].copy(),
        radius=float(r[i]),
        visibility=vis_of(i),
        neighbour_ids=tuple(ids),
        neighbour_positions=x[nb],
        neighbour_radii=r[nb],
        neighbour_visibility=tuple(vis_of(j) for j in ids),
        r_max=r_max,
        r_inf=r_inf,
        area=env.area,
        density=density,
        period=period,
        clock=clock,
        reach=reach,
        clearance=clearance,
    )


def local_views(
    env, positions, radii, density=None, visibilities=None, period=None, clock=None, reach=0.0, clearance=0.0
) -> list[LocalView]:
    """All n local views, sharing one visibility computation per robot (the rest as in :func:`local_view`).

    The communication discs B_c^i (widened by ``reach``) come from one grid search over the
    robots (:func:`sim.geometry.neighbours.communication_lists`), not from all pairs.
    """
    extra = (
        _check_period(period),
        _check_clock(clock),
        _check_reach(reach),
        _check_reach(clearance, "clearance"),
    )
    x, r = validate_robots(env, positions, radii)
    r = effective_radii(env, r)
    density = as_density(env, density)
    vis = visibilities if visibilities is not None else [visibility(env, p) for p in x]
    radii = (float(r.max()), unlimited_radius(env))
    ptr, idx = communication_lists(x, r, radii[0] + extra[2])
    return [
        _view(env, x, r, i, idx[ptr[i] : ptr[i + 1]], density, vis, *extra, radii=radii)
        for i in range(len(x))
    ]


def announced(controller, views: Sequence[LocalView]) -> list[LocalView]:
    """The views after a second message round: each robot broadcasts ``controller.announce(view)``.

    A law that needs to know what its neighbours will do this period (beyond what they
    sense) states it by a method ``announce(view) -> bool``, a pure function of the
    robot's own view; every robot then receives its neighbours' answers in
    ``neighbour_free`` (and its own in ``free``).  Views are matched by ``index``, so they may carry the robots'
    own ids.  A law without ``announce`` gets the views unchanged.

    Examples
    --------
    >>> class Odd:
    ...     def announce(self, view):
    ...         return view.index % 2 == 1
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> views = announced(Odd(), local_views(env, [(1, 1), (1.5, 1), (2, 1)], [0.5, 0.5, 0.5]))
    >>> views[0].neighbour_ids, views[0].neighbour_free
    ((1, 2), (True, False))
    """
    announce = getattr(controller, "announce", None)
    if announce is None:
        return list(views)
    said = {v.index: bool(announce(v)) for v in views}
    return [_heard(v, tuple(said[j] for j in v.neighbour_ids), said[v.index]) for v in views]


def _heard(view: LocalView, neighbour_free: tuple, free: bool) -> LocalView:
    """``view`` with the second round's messages: a copy with the two fields set (they need no
    checks), made directly, since :func:`dataclasses.replace` costs six times as much here."""
    out = object.__new__(LocalView)
    out.__dict__.update(view.__dict__, neighbour_free=neighbour_free, free=free)
    return out


def with_commands(views: Sequence[LocalView], commands) -> list[LocalView]:
    """The views with each robot's last command, ``commands[view.index]`` (rows by robot id).

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> views = with_commands(local_views(env, [(1, 1), (3, 3)], [0.5, 0.5]), np.array([[1.0, 0.0], [0.0, 0.0]]))
    >>> views[0].last_command.tolist(), views[1].last_command.tolist()
    ([1.0, 0.0], [0.0, 0.0])
    """
    held = np.asarray(commands, dtype=float)
    out = []
    for v in views:
        copy = object.__new__(LocalView)
        copy.__dict__.update(v.__dict__, last_command=held[v.index].copy())
        out.append(copy)
    return out


REVERSALS = ("slide", "hold")
"""A gradient law's ``reversal``: slide along a kink of H (:func:`slide_on_reversal`), or hold the
sampled command across it (plain sample-and-hold)."""


def check_reversal(owner: str, value) -> None:
    """A law's ``reversal`` is one of :data:`REVERSALS`; :class:`~sim.errors.InvalidParameter` otherwise."""
    if value not in REVERSALS:
        raise InvalidParameter(owner, "reversal", f"must be one of {REVERSALS}, got {value!r}")


def slide_on_reversal(u: np.ndarray, last: np.ndarray | None) -> np.ndarray:
    """The sampled command at a kink of H: ``u`` unless it turns by more than 90° from ``last``.

    A command that reverses between two periods has stepped over a kink of H, where
    ∂H/∂x_i jumps (a frontier of VP_i sweeping a wall as x_i crosses the extension of a wall
    edge through a reflex vertex).  The continuous flow does not cross such a kink back and
    forth: it slides along it (its Filippov solution), or stops where the two one-sided
    gradients oppose.  So the robot takes the part of ``u`` normal to the jump
    n ∝ û − l̂: u − (u·n) n, which still has u·(u − (u·n) n) ≥ 0 (dH/dt ≥ 0, eq. 32, is kept)
    and is 0 when ``u`` is the exact reverse of ``last``.  Without a reversal ``u`` is kept.

    Examples
    --------
    >>> slide_on_reversal(np.array([1.0, -2.0]), np.array([1.0, 2.0])).tolist()  # slides along y = const
    [1.0, 0.0]
    >>> slide_on_reversal(np.array([-2.0, 0.0]), np.array([1.0, 0.0])).tolist()  # a kink maximum: stop
    [0.0, 0.0]
    >>> slide_on_reversal(np.array([1.0, 0.5]), np.array([1.0, 0.0])).tolist()  # no reversal
    [1.0, 0.5]
    """
    if last is None or not float(u @ last) < 0.0:
        return u
    jump = u / math.hypot(*u) - last / math.hypot(*last)
    n = jump / math.hypot(*jump)
    return u - (u @ n) * n


def view_reach(controller, period: float, r_max: float) -> float:
    """How far beyond eq. (12) ``controller`` needs each robot to hear (0 for a law that does not say).

    A law that lets neighbours move in the same control period states it by a method
    ``communication_reach(period, r_max)`` (``r_max``: R_max, the largest effective
    radius); the world and the rollout build the views with it.

    Examples
    --------
    >>> view_reach(lambda view: np.zeros(2), 0.05, 1.0)
    0.0
    """
    need = getattr(controller, "communication_reach", None)
    return 0.0 if need is None else _check_reach(need(period, r_max))


def covered_area_gradient(view: LocalView, dH) -> np.ndarray:
    """The vector every law's gain multiplies: |A| · ∂H/∂x_i, the gradient of the covered area.

    H (eq. 2) is a fraction of A, so ∂H/∂x_i has units 1/length and its size
    scales as 1/|A|.  For the uniform density (φ = 1/|A|), |A| · H is the
    covered area |∪_i C_i|, so |A| · ∂H/∂x_i = ∂|∪_i C_i|/∂x_i has units of
    length: u_i = gain · ∂|∪_i C_i|/∂x_i is a velocity for a gain in 1/s, and
    scaling A, the positions and the radii by s scales u_i by s and leaves
    H(t) unchanged.  For a normalised density φ (∫_A φ = 1) the same scaling
    gives |A| · ∫_{∪ C_i} φ, the φ-weighted covered area, which is the covered
    area when φ is uniform; so the gain keeps its units (1/s) and its meaning
    for every φ.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> view = local_view(env, [(1.0, 1.0)], [0.5], 0)
    >>> covered_area_gradient(view, [0.25, -0.5]).tolist()  # |A| = 4
    [1.0, -2.0]
    """
    return view.area * np.asarray(dH, dtype=float)


def limit_speed(u: np.ndarray, gain: float, max_speed: float) -> np.ndarray:
    """``gain * u``, scaled down (keeping its direction) so its norm is at most ``max_speed``.

    Examples
    --------
    >>> limit_speed(np.array([3.0, 4.0]), gain=1.0, max_speed=1.0).tolist()
    [0.6, 0.8]
    """
    v = gain * np.asarray(u, dtype=float)
    n = math.hypot(*v)
    return v if n <= max_speed or n == 0 else v * (max_speed / n)


def project_at_boundary(view: LocalView, u: np.ndarray) -> np.ndarray:
    """Eqs. (30-31): on ∂A, a direction pointing out of A is projected onto ∂A.

    At x_i on ∂A the feasible directions form the wedge between the two walls
    leaving x_i (a half-plane on an edge).  A direction inside it is kept;
    otherwise it is replaced by its projection ``(u·t) t`` on the wall
    direction t that keeps the larger part of it, which is eq. (31) with
    θ_i the angle between u and that wall, or by 0 if it points away from both.

    At a pinch (a point where two rings of ∂A touch) A has several wedges, and
    VP_i has one fan in each (:func:`sim.geometry.geodesic.wedge_fans`): the
    feasible directions are those into any of them.  u is kept if it points into
    one; otherwise it goes to the nearest feasible direction, the projection on
    the wedge that keeps the most of it (for a projection p on a cone,
    ‖u − p‖² = ‖u‖² − ‖p‖²; a tie goes to the first fan of VP_i).  The robot
    then leaves the pinch into that wedge.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> view = local_view(env, [(1.0, 0.0)], [0.5], 0)
    >>> project_at_boundary(view, np.array([1.0, -1.0])).tolist()
    [1.0, 0.0]
    >>> project_at_boundary(view, np.array([1.0, 1.0])).tolist()
    [1.0, 1.0]

    A triangle touching the floor at (2, 0) splits A there into two wedges of 45°:

    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)], [[(2, 0), (3, 1), (1, 1)]])
    >>> view = local_view(env, [(2.0, 0.0)], [0.5], 0)
    >>> project_at_boundary(view, np.array([0.0, 1.0])).round(12).tolist()  # into the triangle
    [0.5, 0.5]
    >>> project_at_boundary(view, np.array([-1.0, 0.2])).tolist()  # into the left wedge: kept
    [-1.0, 0.2]
    """
    dirs = view.visibility.boundary
    if dirs is None or not np.any(u):
        return u
    fans = wedge_fans(view.visibility)
    best = None
    for t_out, t_in in [f.boundary for f in fans] if fans else [dirs]:
        # the wedge from t_out counter-clockwise to t_in is the inside of A
        a_in = math.atan2(t_in[0] * t_out[1] - t_in[1] * t_out[0], t_in @ t_out)
        width = (-a_in) % (2 * math.pi)
        a_u = (-math.atan2(u[0] * t_out[1] - u[1] * t_out[0], u @ t_out)) % (2 * math.pi)
        if a_u <= width:
            return u
        p = max((max(0.0, float(u @ t)) * t for t in (t_out, t_in)), key=lambda p: float(p @ p))
        if best is None or float(p @ p) > float(best @ best):
            best = p
    return best


# -- the parameter and input checks the laws share ----------------------------------------------------


def as_limit(owner: str, key: str, value):
    """A cap as a law takes it: a number, or ``"inf"`` (:func:`sim.io.is_infinity`) for none.

    Anything else is returned unchanged, for the law's own check to refuse by name.

    Examples
    --------
    >>> as_limit("MyLaw", "max_turn_rate", "inf"), as_limit("MyLaw", "max_turn_rate", 2)
    (inf, 2)
    >>> as_limit("MyLaw", "max_turn_rate", "fast")
    Traceback (most recent call last):
    ...
    sim.errors.InvalidParameter: MyLaw: max_turn_rate must be a positive number or "inf", got 'fast'
    """
    if is_infinity(value):
        return math.inf
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidParameter(owner, key, f'must be a positive number or "inf", got {value!r}')
    return value


def check_gains(owner: str, gain, max_speed) -> None:
    """Every law's gain (positive, finite, in 1/s) and speed limit (positive; ``inf``, the default, for none).

    The gain multiplies :func:`covered_area_gradient`, so it is a rate (1/s)
    and needs no length: the same gain works for a map in millimetres or in
    kilometres.  ``max_speed`` is a physical cap (length units per second);
    no law caps the speed unless it is given.

    A value that is not a number is a ``TypeError``; one out of range an
    :class:`~sim.errors.InvalidParameter` naming ``owner`` and the key.

    Examples
    --------
    >>> check_gains("MyLaw", 1.0, math.inf)
    >>> check_gains("MyLaw", 0.0, 1.0)
    Traceback (most recent call last):
    ...
    sim.errors.InvalidParameter: MyLaw: gain must be a positive finite number, got 0.0
    """
    for key, val in (("gain", gain), ("max_speed", max_speed)):
        if isinstance(val, bool) or not isinstance(val, numbers.Real):
            raise TypeError(f"{owner}.{key} must be a number, got {val!r}")
    if not (math.isfinite(gain) and gain > 0):
        raise InvalidParameter(owner, "gain", f"must be a positive finite number, got {gain!r}")
    if not (max_speed > 0):
        raise InvalidParameter(owner, "max_speed", f"must be positive, got {max_speed!r}")


def check_map_law(ctrl) -> None:
    """Parameter checks shared by the laws that carry a map of A (``gain``, ``max_speed``, ``env``)."""
    check_gains(type(ctrl).__name__, ctrl.gain, ctrl.max_speed)
    if ctrl.env is not None and not isinstance(ctrl.env, Environment):
        raise TypeError(f"{type(ctrl).__name__}.env must be an Environment, got {type(ctrl.env).__name__}")


def check_view(owner: str, view) -> np.ndarray:
    """The position of ``view``, after checking it is a :class:`LocalView` with a finite position."""
    if not isinstance(view, LocalView):
        raise TypeError(f"{owner} must be called on a controllers.base.LocalView, got {type(view).__name__}")
    p = np.asarray(view.position, dtype=float)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise InvalidRobots(f"robot {view.index}: position {p.tolist()} is not a finite (x, y) pair")
    return p


def require_map(ctrl, view) -> Environment:
    """The map ``ctrl.env`` of a law that needs one, after checking the view against it."""
    name = type(ctrl).__name__
    if not isinstance(view, LocalView):
        raise TypeError(f"{name} must be called on a controllers.base.LocalView, got {type(view).__name__}")
    if ctrl.env is None:
        raise InvalidParameter(f"{name} needs the map of A: construct it with env=<Environment>")
    p = check_view(name, view)
    if not (view.radius > 0):
        raise InvalidRobots(f"robot {view.index}: sensing radius must be positive, got {view.radius}")
    if not ctrl.env.contains(p):
        raise InvalidRobots(
            f"robot {view.index}: position {p.tolist()} is outside the environment {ctrl.env.name!r}"
        )
    return ctrl.env
