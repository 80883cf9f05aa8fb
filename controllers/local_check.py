"""Opt-in extensions of the paper's law: a certified step check, turn-taking, and the escape of idle robots.

None of this is in the paper or on by default (the default is the paper's law sampled
every period).  Everything here reads robot i's :class:`~controllers.base.LocalView`
and nothing else (Remark 3: no map of A), but it must reach further than Assumption
2 gives (below).  Write U for the union of the neighbours' visibility discs C_j,
X_i = |C_i \\ U| for robot i's contribution
(:func:`sim.geometry.visibility_bound.exclusive_area`), and τ for the period.

What holds, exactly: ``line_search`` with ``take_turns``: H does not fall between
periods of the kinematic model x ← x + τ·u, up to round-off (:func:`round_off` per
move), if the views reach as far as ``communication_reach`` says; not for a world
that realises another step, and no convergence to Theorem 2's E.  ``escape`` without
``line_search``: idle robots escaping in one period can lower H
(``tests/controllers/test_escape.py``).  Beyond Assumption 2: hearing to
r_i + R_max + 2·S(R_max) (:func:`step_cap`), a shared clock (:func:`priority`), and
with ``escape`` a second message round (:func:`controllers.base.announced`).

The certified step (``line_search``)
------------------------------------
Moving robot i alone from x to y changes H (eq. 2) by |C(y) \\ U| − |C(x) \\ U|:
the others' union does not change.  The robot does not know C(y) = VP(y) ∩ B(y, r_i)
without the map, but it knows a subset of it: the visibility of y inside its own
VP(x) with the frontiers opaque, VP_x(y) ⊆ VP(y)
(:func:`sim.geometry.visibility_bound.bounded_visibility`, proved there).  So

    ΔH_i ≥ |VP_x(y) ∩ B(y, r_i) \\ U| − |C(x) \\ U|,

computed exactly (true arcs) from the view alone.  A step is taken only when this
certified lower bound is ≥ 0; otherwise it is halved (:func:`certified_step`).  The
target y is the end of x + τ·u stopped where the segment leaves VP(x): VP(x) is
star-shaped about x, so [x, y] ⊂ VP(x) ⊂ A and the move stays in A without the map.
U holds every neighbour j whose disc can meet B(x, r_i) ∪ B(y, r_i):
‖x_j − x_i‖ < r_i + r_j + ‖y − x‖.

Simultaneous moves (``take_turns``)
-----------------------------------
The bound holds with the neighbours held still; neighbours that move in the
same period can double-count what both gain or both lose (where the two
discs' moving boundaries cross), and the first-order terms then no longer
decide the sign.  Each step is capped at S(r) = min(τ·max_speed,
max_step·r) (:func:`step_cap`), so robot i's disc stays in B(x_i, r_i + S(r_i))
during the period.  Robot i moves only if no neighbour j of higher priority
π(j, k) (:func:`priority`, a hash of the robot's index and the shared clock k)
has ‖x_i − x_j‖ < r_i + r_j + S(r_i) + S(r_j) (:func:`must_wait`).  Then any two
robots that move in the same period are so far apart that their discs, before
and after, are disjoint; telescoping over the movers,

    H(X') − H(X) = Σ_{i moves} ( |C_i' \\ U_i| − |C_i \\ U_i| ) ≥ 0,

each term the change robot i certified against still neighbours (the other
movers' discs, old and new, do not meet C_i ∪ C_i').  This needs robot i to hear
every robot within r_i + R_max + S(r_i) + S(R_max): eq. (12) with one step of
each robot added (:meth:`VisibilityPowerController.communication_reach`) and a
shared clock.  The priorities are fresh every period, so every robot gets turns.
A world whose robots follow u only approximately (actuator lag, contact with
walls) realises a slightly different step, which nothing here bounds.

The escape of idle robots (``escape``)
--------------------------------------
A robot with X_i = 0 contributes nothing: its disc lies inside U (it has an
empty power cell, or its disc lies inside the union of its neighbours'
discs).  Then H(X) = |U|, and after any move of robot i alone, H(X') = |U ∪ C_i'|
≥ |U| = H(X): whatever it does, H cannot fall (with turn-taking, the same
telescoping gives H(X') ≥ H(X) with movers far apart).  Its gradient
(eq. 29) is zero, so the paper's law would leave it idle for as long as its
neighbours stay.  Instead it moves, using only its view, toward the uncovered
area it sees (:func:`escape_direction`), until X_i > 0; from then on the
paper's law (and the certified check) takes over.  The lemma is for one robot
moving alone: without the line search idle neighbours may escape together.

Free robots.  Taking turns, a robot that contributes nothing would still wait
for its turn, and make its neighbours wait for it.  A robot whose disc lies
inside the union of the discs of its neighbours of *higher priority* is free
in that period (:func:`covered_from_above`): the free robots E of a period lie,
all together, inside the union of the others' discs N, so H(X) = |∪_N C| and
H(X') ≥ |∪_N C'| whatever the free ones do.  A free robot moves at once, with
no turn and no check; the others take turns among themselves and certify
their steps against the discs of the robots that are not free (two robots that
together cover area no other robot covers are never both free).  For that they must know who is free: each robot announces it in a
second message round (:func:`controllers.base.announced`), a bit computed from
its own view.

Exploring (``escape`` with the line search).  A robot that the law leaves
still (no certified step along its gradient, the best safe direction or the
kink) tries the escape direction too, and takes that step only when the
certified bound of its contribution *rises* by more than round-off: such a
step raises H, so a swarm cannot wander for ever at constant H, and a robot at
a true local maximum of its certified contribution stays.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from controllers.base import LocalView
from sim.geometry.constants import FRONTIER
from sim.geometry.kernels import in_polygon, uncovered_probe
from sim.geometry.union import Packed, pack
from sim.geometry.visibility import Visibility
from sim.geometry.visibility_bound import (
    bounded_visibility,
    clearance_parameter,
    exclusive_area,
    exclusive_boundary,
    exit_parameter,
    nearest_boundary_point,
    pieces_centroid,
    ring_arrays,
)

__all__ = [
    "ESCAPE_PULL",
    "ROUND_OFF",
    "Neighbourhood",
    "ascent_direction",
    "certified_step",
    "clip_to_view",
    "contribution",
    "covered_from_above",
    "discs_within",
    "escape_direction",
    "known_discs",
    "must_wait",
    "neighbourhood",
    "priority",
    "round_off",
    "scaled_to",
    "step_cap",
    "surely_idle",
]

ROUND_OFF = 1e-13
"""Times diam(A)²/|A|: the round-off of an exclusive area (a Green's-theorem sum of O(100) terms with
coordinates O(diam A), as a fraction of |A|), with a wide margin.  A certified change above −ROUND_OFF
counts as no fall (a move that loses nothing the bound can see gives a change of exactly 0 up to
round-off), and a contribution below it as none; either can lower H by at most that much per move."""

# splitmix64's constants (uint64 arithmetic wraps modulo 2**64)
_GOLDEN, _MIX0, _SEED = (
    np.uint64(0x9E3779B97F4A7C15),
    np.uint64(0xD1B54A32D192ED03),
    np.uint64(0x632BE59BD9B4E019),
)
_MIX1, _MIX2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)

ESCAPE_PULL = 4.0
"""Times r_i: the size an escape or exploring direction is scaled to before the gain (1/s) makes it a speed."""


def step_cap(period: float, max_speed: float, max_step: float, radius):
    """S(r) = min(τ·max_speed, max_step·r): the longest step a robot of radius r takes in one period.

    ``radius`` may be an array.

    Examples
    --------
    >>> step_cap(0.1, 0.3, 0.25, 1.0), step_cap(0.1, math.inf, 0.25, 1.0)
    (0.03, 0.25)
    """
    if isinstance(radius, np.ndarray):
        return np.minimum(period * max_speed, max_step * radius)
    return min(period * max_speed, max_step * radius)


def priority(index, clock: int):
    """π(i, k): a 64-bit mix (splitmix64) of the robot's index and the shared clock, the same for everyone.

    ``index`` may be an array of indices (then an array of priorities).

    Examples
    --------
    >>> bool(priority(3, 7) == priority(3, 7)), bool(priority(3, 7) == priority(3, 8))
    (True, False)
    >>> bool(priority(np.array([3, 4]), 7)[0] == priority(3, 7))
    True
    """
    mixed = _priorities(np.asarray(index, dtype=np.uint64).reshape(-1), np.uint64(clock))
    return mixed[0] if np.ndim(index) == 0 else mixed


@numba.njit(cache=True)
def _priorities(index, clock):
    out = np.empty(index.shape[0], dtype=np.uint64)
    for k in range(index.shape[0]):
        z = clock * _GOLDEN + index[k] * _MIX0 + _SEED
        z = (z ^ (z >> np.uint64(30))) * _MIX1
        z = (z ^ (z >> np.uint64(27))) * _MIX2
        out[k] = z ^ (z >> np.uint64(31))
    return out


def must_wait(
    view: LocalView, radius: float, radii: np.ndarray, cap: Callable[[float], float], idle_stays: bool
) -> bool:
    """Does a neighbour of higher priority possibly move within reach of robot i this period?

    Conflict: ‖x_i − x_j‖ < r_i + r_j + S(r_i) + S(r_j), with ``cap`` = S; ``radii`` are
    the neighbours' (as the law treats them).  Ties of π go to the higher index.  A
    neighbour that announced itself free (:func:`covered_from_above`) never makes robot i
    wait: robot i leaves it out of its check.  With ``idle_stays`` (no escape), a neighbour
    whose disc lies inside the union of the discs robot i knows contributes nothing, so
    its gradient is zero and it will not move (:func:`surely_idle`): it does not make
    robot i wait either.
    """
    if not view.neighbour_ids:
        return False
    skip = np.asarray(view.neighbour_free, dtype=np.bool_) if view.neighbour_free else _none_free(view)
    above = _above_within(view, radius + cap(radius), np.asarray(radii + cap(radii), float), skip)
    if len(above) == 0 or not idle_stays:
        return len(above) > 0
    known = known_discs(view, radius, radii)
    return not all(surely_idle(known, k + 1, 0.5 * view.r_inf) for k in above)


def _none_free(view: LocalView) -> np.ndarray:
    return np.zeros(len(view.neighbour_ids), dtype=np.bool_)


def _above_within(view: LocalView, reach: float, reaches: np.ndarray, skip: np.ndarray) -> np.ndarray:
    """The neighbours k (not ``skip``) with ‖x_k − x_i‖ < reach + reaches[k] and π(k) above π(i), ascending."""
    return _above_kernel(
        view.position[0],
        view.position[1],
        view.neighbour_positions,
        reach,
        reaches,
        np.asarray(view.neighbour_ids, dtype=np.int64),
        view.index,
        view.clock,
        skip,
    )


@numba.njit(cache=True)
def _above_kernel(px, py, P, reach, reaches, ids, index, clock, skip):
    mine = _priorities(np.array([index], dtype=np.uint64), np.uint64(clock))[0]
    theirs = _priorities(ids.astype(np.uint64), np.uint64(clock))
    out = np.empty(ids.shape[0], dtype=np.int64)
    m = 0
    for k in range(ids.shape[0]):
        if skip[k]:
            continue
        dx = P[k, 0] - px
        dy = P[k, 1] - py
        if math.sqrt(dx * dx + dy * dy) < reach + reaches[k] and _outranks(theirs[k], ids[k], mine, index):
            out[m] = k
            m += 1
    return out[:m]


@numba.njit(cache=True)
def _outranks(theirs, j, mine, i):
    """Does robot j (priority ``theirs``) come before robot i (``mine``)?  Ties go to the higher index."""
    return theirs > mine or (theirs == mine and j > i)


@numba.njit(cache=True)
def _covering_kernel(px, py, P, radius, radii, ids, index, clock, directions, own):
    """(the neighbours of higher priority whose discs meet B(x_i, r_i), those of them within r_k of x_i,
    whether every probe x_i + 0.99·r_i·d (d in ``directions``) in VP_i (vertices ``own``) lies in one of
    their circles B(x_k, r_k))."""
    mine = _priorities(np.array([index], dtype=np.uint64), np.uint64(clock))[0]
    theirs = _priorities(ids.astype(np.uint64), np.uint64(clock))
    above = np.empty(ids.shape[0], dtype=np.int64)
    near = np.empty(ids.shape[0], dtype=np.int64)
    m = 0
    c = 0
    for k in range(ids.shape[0]):
        if not _outranks(theirs[k], ids[k], mine, index):
            continue
        dx = P[k, 0] - px
        dy = P[k, 1] - py
        d = math.sqrt(dx * dx + dy * dy)
        if d < radius + radii[k]:
            above[m] = k
            m += 1
            if d < radii[k]:
                near[c] = k
                c += 1
    for q in range(directions.shape[0]):
        qx = px + 0.99 * radius * directions[q, 0]
        qy = py + 0.99 * radius * directions[q, 1]
        if not in_polygon(qx, qy, own, 0, own.shape[0]):
            continue
        inside = False
        for a in range(m):
            k = above[a]
            if math.hypot(qx - P[k, 0], qy - P[k, 1]) < radii[k]:
                inside = True
                break
        if not inside:
            return above[:m], near[:c], False
    return above[:m], near[:c], True


def covered_from_above(view: LocalView, radius: float, radii: np.ndarray) -> bool:
    """Is robot i free this period: does its disc lie inside the union of the discs of higher priority?

    Higher priority is π(j, k) > π(i, k) (:func:`priority`; ties to the higher index), among
    the neighbours whose discs meet C_i (‖x_j − x_i‖ < r_i + r_j: robot i hears them all,
    eq. 12); ``radii`` are the neighbours' as the law treats them.  Write E for the robots
    free in a period and N for the rest.  Then ∪_E C ⊆ ∪_N C: the free robot of highest
    priority is covered by robots of higher priority, none of them free, and each free robot
    below it by robots of higher priority, each free and so covered by N, or in N.  Hence
    H(X) = |∪_N C| whatever the free robots do, and H(X') ≥ |∪_N C'|: the free robots may
    move anywhere, all at once, as long as the others take turns and certify their steps
    among themselves, leaving the free ones out (:func:`must_wait`, ``skip_free`` of
    :func:`neighbourhood`).  Robot i announces the answer to its neighbours
    (:func:`controllers.base.announced`): everyone must agree on E.

    A disc with a point that no such disc covers is not inside their union: x_i and eight
    points near its rim are tried first (a point on a boundary may count as uncovered, which
    only ever keeps a robot from being free), which settles most cases without the area.
    """
    if not view.neighbour_ids or view.clock is None:
        return False
    x, y = view.position
    ids = np.asarray(view.neighbour_ids, dtype=np.int64)
    k, near, rim_in_circles = _covering_kernel(
        x,
        y,
        view.neighbour_positions,
        radius,
        radii,
        ids,
        view.index,
        view.clock,
        _PROBE_DIRECTIONS,
        view.visibility.vertices,
    )
    if not rim_in_circles or not _centre_covered(view, near, radii):
        return False
    discs = pack([view.visibility, *(view.neighbour_visibility[j] for j in k)], [radius, *radii[k].tolist()])
    probes = view.position + 0.99 * radius * _PROBE_DIRECTIONS
    if uncovered_probe(probes, discs.cx, discs.cy, discs.cr, discs.V, discs.vstart):
        return False
    return exclusive_area(discs, 0, np.arange(1, len(k) + 1), 0.5 * view.r_inf, None)[1] == 0


def _centre_covered(view: LocalView, near: np.ndarray, radii: np.ndarray) -> bool:
    """Is x_i inside VP_k for one of the neighbours ``near`` (those within r_k of x_i), so inside C_k?
    (Even-odd on VP_k: a point on its boundary may count as outside, which only ever keeps a robot
    from being free.)"""
    x, y = view.position
    for k in near:
        v = view.neighbour_visibility[k].vertices
        if in_polygon(x, y, v, 0, len(v)):
            return True
    return False


_PROBE_DIRECTIONS = np.column_stack(
    [
        np.cos(np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)),
        np.sin(np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)),
    ]
)
"""Eight unit directions: robot i tries x_i + 0.99·r_i·d before the area (:func:`covered_from_above`)."""


def known_discs(view: LocalView, radius: float, radii: np.ndarray) -> Packed:
    """Every disc robot i knows, packed: its own at 0, neighbour k at k + 1 (radii as the law treats them)."""
    return pack([view.visibility, *view.neighbour_visibility], [radius, *(float(r) for r in radii)])


def surely_idle(known: Packed, k: int, scale: float) -> bool:
    """Does disc k of ``known`` certainly contribute nothing: is it inside the union of the other known discs?

    More discs can only cover more, so an empty exclusive region among the discs robot i
    knows is empty for k's own, wider knowledge too.  A disc whose centre no other disc
    covers contributes (the points near its centre are its alone), which settles most
    cases without the area.  ``scale`` is of the order of diam A (the side tests).
    """
    p = known
    d = np.hypot(p.cx - p.cx[k], p.cy - p.cy[k])
    covering = np.flatnonzero(d < p.cr)
    if not any(m != k and in_polygon(p.cx[k], p.cy[k], p.V, p.vstart[m], p.vstart[m + 1]) for m in covering):
        return False
    others = np.delete(np.arange(len(p.cx), dtype=np.int64), k)
    return exclusive_area(p, k, others, scale, None)[1] == 0


@dataclass(frozen=True, eq=False)
class Neighbourhood:
    """Robot i's disc and the neighbours' discs that can meet it within one step, packed for the kernels.

    ``packed`` holds them in index order (ties on shared boundary pieces go to the lower
    index, as in H), robot i at ``me``; ``scale`` is the length the side tests step from
    (of the order of diam A).
    """

    packed: Packed
    me: int
    radius: float
    scale: float
    others: np.ndarray  # the neighbours' places in ``packed``

    def with_own(self, vis: Visibility) -> Packed:
        """The packing with robot i's entry replaced by the disc VP ∩ B(vis.point, r_i)."""
        p, me = self.packed, self.me
        a, b = p.vstart[me], p.vstart[me + 1]
        vstart = p.vstart.copy()
        vstart[me + 1 :] += len(vis.vertices) - (b - a)
        cx, cy = p.cx.copy(), p.cy.copy()
        cx[me], cy[me] = vis.point
        return Packed(
            cx,
            cy,
            p.cr,
            np.concatenate([p.V[:a], vis.vertices, p.V[b:]]),
            np.concatenate([p.L[:a], vis.labels, p.L[b:]]),
            vstart,
        )


def discs_within(
    view: LocalView, reach: float, unlimited: bool, radius: float | None = None
) -> tuple[float, np.ndarray, np.ndarray]:
    """(r_i, the neighbours' radii, which neighbours' discs can meet B(x_i, r_i + reach)).

    The disc of j meets B(x_i, r_i + reach) only if d_ij < r_i + r_j + reach (with ``reach`` the
    longest step, also B(x_i + step, r_i)).  With ``unlimited`` every radius is R_∞ (eq. 34);
    ``radius`` replaces r_i.

    Examples
    --------
    >>> from controllers.base import local_view
    >>> from sim.geometry import Environment
    >>> env = Environment([(0, 0), (4, 0), (4, 1), (0, 1)])
    >>> view = local_view(env, [(0.5, 0.5), (2.5, 0.5), (1.5, 0.5)], [0.6, 0.6, 1.5], 0)
    >>> r_i, radii, meets = discs_within(view, 0.0, False)  # robot 1 hears robot 0 (2.0 <= 0.6 + 1.5)
    >>> view.neighbour_ids, meets.tolist()  # but their discs (0.6 + 0.6) are apart
    ((1, 2), [False, True])
    """
    r_i = radius if radius is not None else (view.r_inf if unlimited else view.radius)
    n = len(view.neighbour_ids)
    radii = np.full(n, view.r_inf) if unlimited else np.asarray(view.neighbour_radii, float)
    if not n:
        return r_i, radii, np.zeros(0, dtype=bool)
    P = view.neighbour_positions
    d = np.hypot(P[:, 0] - view.position[0], P[:, 1] - view.position[1])
    return r_i, radii, d < r_i + radii + reach


def neighbourhood(
    view: LocalView,
    reach: float,
    unlimited: bool,
    radius: float | None = None,
    skip_free: bool = False,
    within: float = math.inf,
) -> Neighbourhood:
    """The neighbours whose discs can meet B(x_i, r_i + reach), and robot i's own disc, packed.

    With ``unlimited`` every radius is R_∞ (eq. 34); ``radius`` replaces r_i.  With
    ``skip_free`` the neighbours that announced themselves free (:func:`covered_from_above`)
    are left out, and only those at most ``within`` from x_i are kept.
    """
    r_i, radii, meets = discs_within(view, reach, unlimited, radius)
    if skip_free and view.neighbour_free:
        meets &= ~np.asarray(view.neighbour_free, dtype=bool)
    if within < math.inf and len(meets):
        P = view.neighbour_positions
        meets &= np.hypot(P[:, 0] - view.position[0], P[:, 1] - view.position[1]) <= within
    ids = view.neighbour_ids
    # in index order (usually already: the views list B_c^i ascending), robot i in its place
    near = sorted(np.flatnonzero(meets).tolist(), key=ids.__getitem__)
    me = sum(1 for k in near if ids[k] < view.index)
    discs = [view.neighbour_visibility[k] for k in near]
    discs.insert(me, view.visibility)
    sizes = radii[near].tolist()
    sizes.insert(me, r_i)
    others = np.array([*range(me), *range(me + 1, len(discs))], dtype=np.int64)
    return Neighbourhood(pack(discs, sizes), me, r_i, 0.5 * view.r_inf, others)


def contribution(view: LocalView, hood: Neighbourhood, packed: Packed | None = None) -> tuple[float, int]:
    """(X_i = |C_i \\ U| as a fraction of A, φ-weighted, and its number of boundary pieces).

    ``packed`` replaces the neighbourhood's packing (e.g. by a candidate disc).
    """
    p = hood.packed if packed is None else packed
    area, pieces = exclusive_area(p, hood.me, hood.others, hood.scale, view.density)
    return (area / view.area if view.density is None else area), pieces


def clip_to_view(view: LocalView, step: np.ndarray) -> np.ndarray:
    """The end of the move x → x + step, stopped where the segment leaves VP(x) (so it stays in A).

    VP(x) is star-shaped about x, so the segment leaves it at most once, through a wall piece.
    A robot whose body has a radius (``view.clearance``) stops where its centre would come
    that close to ∂VP(x), hence to ∂A: a planned step that the walls would cut short is not
    taken, so the step the world realises is the step that was certified.

    Examples
    --------
    >>> from controllers.base import local_view
    >>> from sim.geometry.environment import Environment
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> clip_to_view(local_view(env, [(0.5, 0.5)], [0.3], 0), np.array([1.0, 0.0])).tolist()
    [1.0, 0.5]
    """
    x = view.position
    if not np.any(step):
        return x.copy()
    v = view.visibility.vertices
    t = exit_parameter(v, x[0], x[1], step[0], step[1])
    if view.clearance > 0:
        # a robot with a body: its centre stays that far from ∂A (kept from every edge of VP);
        # one already that close to a wall slides along it, as eqs. (30-31) slide it on ∂A
        for _ in range(2):
            tc, side = clearance_parameter(v, x[0], x[1], step[0], step[1], view.clearance)
            if tc > 0.0:
                break
            n = np.array(side)
            step = step - (step @ n) * n
        t = min(exit_parameter(v, x[0], x[1], step[0], step[1]), tc)
    return x + min(1.0, t) * step


def _candidate(view: LocalView, target: np.ndarray, arrays):
    """(target, VP_x(target)), or None if round-off put the target a hair outside VP(x).

    A target on the line of an edge of VP(x) (a step along the ray through a reflex
    vertex lies on that frontier's line) can leave the sweep a sector of zero width;
    the target is then moved toward x by a relative 1e-9 (and the step to it is what
    gets certified and taken).
    """
    x = view.position
    for shrink in (0.0, 1e-9, 1e-6):
        y = target - shrink * (target - x)
        try:
            return y, bounded_visibility(view.visibility, y, arrays)
        except (ValueError, ZeroDivisionError):
            continue
    return None


def round_off(view: LocalView) -> float:
    """:data:`ROUND_OFF` for this view: 1e-13 · diam(A)²/|A| (diam(A) = R_∞/2, both known constants)."""
    diam = 0.5 * view.r_inf
    return ROUND_OFF * diam * diam / view.area


def certified_step(
    view: LocalView,
    u: np.ndarray,
    hood: Neighbourhood,
    old: float,
    max_halvings: int,
    strict: bool = False,
    gain: bool = False,
):
    """(the velocity of the longest step x → x + τ·u/2^k whose certified ΔH_i ≥ 0, or None; last try).

    With ``strict`` the certified ΔH_i must exceed round-off (:func:`round_off`) instead.  With
    ``gain`` the second item is the certified contribution at the end of the step found (None
    if none) instead of the last try.

    ``old`` is X_i now.  ``last`` is (target, VP_x(target)) of the shortest step tried, or None.
    The returned velocity is u/2^k itself when its step x + τ·u/2^k stays in VP(x) (so the
    kinematic step x ← x + τ·u reproduces the certified target bit for bit), else (y − x)/τ
    for the target y stopped in VP(x) (:func:`clip_to_view`).
    """
    x = view.position
    arrays = ring_arrays(view.visibility)
    last = None
    v = u
    for _ in range(max_halvings + 1):
        step = view.period * v
        target = clip_to_view(view, step)
        found = _candidate(view, target, arrays) if np.any(target != x) else None
        if found is not None:
            y, vis = found
            new, _ = contribution(view, hood, hood.with_own(vis))
            if (new > old + round_off(view)) if strict else (new >= old - round_off(view)):
                return (v if np.array_equal(y, x + step) else (y - x) / view.period), (new if gain else None)
            last = (y, vis)
        v = 0.5 * v
    return None, (None if gain else last)


def escape_direction(view: LocalView, unlimited: bool) -> np.ndarray:
    """Where a robot that contributes nothing (X_i = 0) goes: straight to the centroid of the uncovered area it sees.

    The uncovered area it sees is VP_i \\ U, with U the discs of the neighbours inside its
    communication disc (eq. 12, radius r_i + R_max: what it hears under Assumption 2, and no
    farther, so that the answer is the same however far the view reaches), as a sensor of
    radius R_∞ would find it (:func:`sim.geometry.visibility_bound.exclusive_centroid`).  Its
    centroid weighs every uncovered part by its area, so a robot leaving a crowd heads for the
    open corridor rather than the nearest pocket a neighbour half covers.  When the centroid
    lies behind a wall (the region need not be convex), the robot aims at the point of the
    region's boundary nearest to it instead, which it sees (the region lies in VP_i).  The
    direction is scaled to :data:`ESCAPE_PULL`·r_i (the law's gain, in 1/s, makes it a speed); with nothing uncovered in sight
    the robot heads beside the reflex vertex of its longest frontier, to look behind it
    (:func:`_beside_a_frontier`), and with no frontier either it stays (0).  Any direction is
    safe (module notes); this one only decides where the robot goes.
    """
    x = view.position
    r_i = view.r_inf if unlimited else view.radius
    hood = neighbourhood(view, 0.0, unlimited, radius=view.r_inf, within=r_i + view.r_max)
    segs, arcs = exclusive_boundary(hood.packed, hood.me, hood.others, hood.scale)
    _area, q = pieces_centroid(hood.packed, segs, arcs, x)
    if q is not None and exit_parameter(view.visibility.vertices, x[0], x[1], *(q - x)) < 1.0:
        q = nearest_boundary_point(hood.packed, segs, arcs, q)
    if q is None or not math.hypot(*(q - x)) > 0:
        q = _beside_a_frontier(view)
    if q is None or not math.hypot(*(q - x)) > 0:
        return np.zeros(2)
    return (q - x) / math.hypot(*(q - x)) * (ESCAPE_PULL * r_i)


def _beside_a_frontier(view: LocalView) -> np.ndarray | None:
    """With nothing uncovered in sight: a point beside the reflex vertex of the longest frontier of VP_i.

    The point lies r_i/2 (at most half the way) from p_r on the visible side, off the ray
    from x_i through p_r, so that walking there swings the frontier into the shadow and
    shows what lies behind it; the segment to it stays in VP_i (up to its clipping).
    """
    v, lab = view.visibility.vertices, view.visibility.labels
    k = np.flatnonzero(lab == FRONTIER)
    if len(k) == 0:
        return None
    a, b = v[k], v[(k + 1) % len(v)]
    longest = int(np.argmax(np.hypot(*(b - a).T)))
    a, b = a[longest], b[longest]
    x = view.position
    near = a if math.hypot(*(a - x)) <= math.hypot(*(b - x)) else b
    d = b - a
    # VP's boundary runs with VP on its left: the left normal points to the visible side
    left = np.array([-d[1], d[0]]) / math.hypot(*d)
    step = min(0.5 * view.radius, 0.5 * math.hypot(*(near - x)))
    return near + step * left


def scaled_to(u: np.ndarray, speed: float) -> np.ndarray:
    """``u`` scaled down (direction kept) so that its norm is at most ``speed``."""
    n = math.hypot(*u)
    return u if n <= speed else u * (speed / n)


def ascent_direction(g: np.ndarray, g_arc: np.ndarray, fronts: np.ndarray) -> np.ndarray:
    """The unit direction d of steepest ascent g·d among those whose *certified* first-order change is ≥ 0.

    ∂H/∂x_i = g is the arc term ``g_arc`` (eq. 22) plus one term f_l per exposed frontier
    piece (eq. 28, rows of ``fronts``).  Along d, an arc's change is certified both ways,
    but a frontier that swings into the shadow (d·f_l > 0) reveals area no local data can
    vouch for, so only its loss counts: ψ(d) = d·g_arc + Σ_l min(0, d·f_l).  ψ is linear
    between the directions ⊥ f_l, so the feasible set {ψ ≥ 0} of the unit circle is a union
    of arcs whose ends are ⊥ to some piece's w = g_arc + Σ_{active l} f_l; the best d is g's
    own direction if feasible, else one of those ends.  Returns 0 if no feasible d has g·d > 0.

    Examples
    --------
    Unlimited sensors (no arcs): a frontier pulls right (f = (1, 0)), another pulls up;
    any d with d·f ≥ 0 for both loses nothing, and the best is the gradient's own direction:

    >>> ascent_direction(np.array([1.0, 1.0]), np.zeros(2), np.array([[1.0, 0.0], [0.0, 1.0]])).round(6).tolist()
    [0.707107, 0.707107]

    With a third one pulling left, only straight up loses nothing:

    >>> fronts = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    >>> ascent_direction(np.array([0.5, 1.0]), np.zeros(2), fronts).round(6).tolist()
    [0.0, 1.0]
    """
    fronts = np.asarray(fronts, float).reshape(-1, 2)

    def psi(d):
        return float(d @ g_arc + np.minimum(0.0, fronts @ d).sum())

    scale = math.hypot(*g_arc) + float(np.hypot(fronts[:, 0], fronts[:, 1]).sum())
    if not scale > 0 or not np.any(g):
        return np.zeros(2)
    tol = 1e-12 * scale
    candidates = [g / math.hypot(*g)]
    perp = np.column_stack([-fronts[:, 1], fronts[:, 0]])
    breaks = [p / math.hypot(*p) for p in perp if np.any(p)]
    breaks += [-b for b in breaks]
    for b in breaks:
        # the pieces on either side of the break: which frontiers lose there
        for side in (1e-9, -1e-9):
            d = b + side * np.array([-b[1], b[0]])
            w = g_arc + fronts[(fronts @ d) < 0.0].sum(axis=0)
            if np.any(w):
                root = np.array([-w[1], w[0]]) / math.hypot(*w)
                candidates += [root, -root]
        candidates.append(b)
    best, best_d = 0.0, np.zeros(2)
    for d in candidates:
        gain = float(g @ d)
        if gain > best and psi(d) >= -tol:
            best, best_d = gain, d
    return best_d + 0.0
