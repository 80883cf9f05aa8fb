"""Deliberately broken control laws, and placements better than a law reaches: inputs a claim must fail on.

A claim that cannot fail is a defect.  :mod:`tests.support.falsify` runs every
study's quick-mode tasks under the laws below and hands the runs to the
claims' evaluators; ``tests/experiments/test_falsify.py`` asserts that every
counted claim fails under at least one of them.

Laws (frozen dataclasses, ``u = law(view)`` on a :class:`controllers.base.LocalView`):

* :class:`Still` — u = 0: the "gain 0" law (the real laws refuse gain 0);
* :class:`Flipped` — −law(view): the gradient's sign flipped, the scenario's own law wrapped;
* :class:`RandomStep` — each robot steps in a random direction, deterministic from
  (seed, robot index, clock: the direction is held for a second of simulated time, so
  the random flow is the same at every control period), at the speed the wrapped law
  commands (or, where it commands 0, at :attr:`RandomStep.fraction` of the robot's
  length scale per second).

The wrappers keep what the world (:mod:`sim.world.loop`) and the rollout
(:mod:`controllers.rollout`) read from a law besides calling it,
``communication_reach`` and ``announce`` (:func:`controllers.base.view_reach`,
:func:`controllers.base.announced`), by delegating them to the wrapped law: a law
without them still has none.

Held runs: the robots *held* (:class:`Still`) at a placement better than the law
reaches, or one built to break a claim's premise, so that upper-bound and
"blocked" claims can fail.  :data:`HELD` names, per (study, role), the placement
and the runs it applies to; a role it does not name is held at its own start
(the :class:`Still` run).  The placements are built from the geometry:

* :func:`hex_packing` — a hexagonal packing of discs of the largest radius inside A,
  every disc inside A (so uncut by walls) and disjoint from the others: H = C_max
  when Σ|B_i| < |A|, and no disc lies in a corridor narrower than its diameter;
* :func:`greedy_placement` — each robot in turn (largest radius first) at the grid point
  that adds the most visible area to the discs placed so far, then rounds of best
  responses (each robot moved to the grid point where it adds the most to the others)
  until none moves: a good placement, found without running any law;
* :func:`stacked` — given robots moved inside the disc of a larger robot, so that they
  contribute nothing (their failure cannot lower H).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely

from sim.experiments.failures import failing
from sim.experiments.studies import CORRIDORS
from sim.experiments.trials import region
from sim.geometry import Environment, coverage, visibility_polygon

__all__ = [
    "DELEGATED",
    "HELD",
    "Flipped",
    "Held",
    "RandomStep",
    "Still",
    "greedy_placement",
    "held_for",
    "hex_packing",
    "stacked",
]

DELEGATED = ("communication_reach", "announce")
"""What the world and the rollout read from a law besides calling it; the wrappers pass these through."""


# -- the laws ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Still:
    """u = 0 for every robot: the "gain 0" law.

    Examples
    --------
    >>> Still()(None).tolist()
    [0.0, 0.0]
    """

    def __call__(self, view) -> np.ndarray:
        return np.zeros(2)


class _Delegating:
    """Passes :data:`DELEGATED` through to ``self.law`` (absent there, absent here)."""

    def __getattr__(self, name):
        if name in DELEGATED:
            return getattr(object.__getattribute__(self, "law"), name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")


@dataclass(frozen=True)
class Flipped(_Delegating):
    """−law(view): the law's gradient with its sign flipped (descent on H instead of ascent)."""

    law: Callable

    def __call__(self, view) -> np.ndarray:
        return -np.asarray(self.law(view), dtype=float).reshape(2)


@dataclass(frozen=True)
class RandomStep(_Delegating):
    """Each robot steps in a random direction at the speed ``law`` commands.

    The direction is a fixed function of (``seed``, the robot's index, a tick): the
    tick is the number of whole ``hold`` seconds elapsed (the view's clock, the shared
    count of control periods, times its period), so the robots follow the same
    random flow whatever the control period (a finer period does not average the
    walk away); with ``hold = None``, or a view without a period, the tick is the
    clock itself, and a view without a clock uses a per-robot count of calls.
    Where the law commands u = 0 (an idle robot, a converged one) the speed is
    ``fraction`` of the robot's length scale per second, min(r_i, sqrt|A|)
    (sqrt|A| for an unlimited sensor).
    """

    law: Callable
    seed: int = 0
    fraction: float = 0.1
    hold: float | None = 1.0
    _calls: dict = field(default_factory=dict, compare=False, repr=False)

    def direction(self, index: int, tick: int) -> np.ndarray:
        """The unit vector robot ``index`` steps along at ``tick``."""
        rng = np.random.default_rng([int(self.seed), int(index), int(tick)])
        a = rng.uniform(-math.pi, math.pi)
        return np.array([math.cos(a), math.sin(a)])

    def tick(self, view) -> int:
        """The tick of ``view`` (see the class notes)."""
        if view.clock is None:
            tick = self._calls.get(view.index, 0)
            self._calls[view.index] = tick + 1
            return tick
        if self.hold is None or view.period is None:
            return int(view.clock)
        # the start time of the period, in whole holds (round-off of clock · period kept off a boundary)
        return math.floor(view.clock * view.period / self.hold + 1e-9)

    def speed(self, view, u) -> float:
        """The speed of the step: the law's, or ``fraction`` of the length scale where the law's is 0."""
        s = math.hypot(*u)
        return s if s > 0 else self.fraction * min(float(view.radius), math.sqrt(float(view.area)))

    def __call__(self, view) -> np.ndarray:
        u = np.asarray(self.law(view), dtype=float).reshape(2)
        return self.speed(view, u) * self.direction(view.index, self.tick(view))


# -- placements -------------------------------------------------------------------------------------


def _disc(env: Environment, p, r: float, vp=None):
    """The visibility disc of radius ``r`` at ``p`` as a shapely polygon (32 segments a quarter)."""
    vp = visibility_polygon(env, p) if vp is None else vp
    return vp.intersection(shapely.Point(p).buffer(r, quad_segs=32))


def hex_packing(env: Environment, radii, *, exclude=None, margin: float = 1e-3) -> np.ndarray:
    """A hexagonal packing: n disjoint discs of the largest radius, each inside A, none in ``exclude``.

    The lattice pitch is 2 max r_i (1 + ``margin``); of the lattice phases and both
    orientations tried, the first that holds n discs inside A (as closed discs,
    so uncut by walls) whose centres are not in ``exclude`` (a shapely geometry)
    is used, its points taken row by row.  Raises ``ValueError`` if none fits.

    Examples
    --------
    >>> sq = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> x = hex_packing(sq, [0.1] * 12)
    >>> x.shape, round(coverage(sq, x, [0.1] * 12) / (12 * math.pi * 0.01), 9)
    ((12, 2), 1.0)
    """
    r = np.asarray(radii, dtype=float)
    n, rmax = len(r), float(r.max())
    pitch = 2.0 * rmax * (1.0 + margin)
    x0, y0, x1, y1 = env.bounds
    inner = env.polygon.buffer(-rmax * (1.0 + margin / 2), quad_segs=32)
    edge = rmax * (1.0 + margin)  # the first row and column, just inside ``inner``
    best = []
    for swap in (False, True):
        for fx, fy in ((0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5), (0.25, 0.25)):
            a, b = (y0, x0) if swap else (x0, y0)
            a1, b1 = (y1, x1) if swap else (x1, y1)
            row = pitch * math.sqrt(3) / 2
            pts = []
            for k, v in enumerate(np.arange(b + edge + fy * row, b1, row)):
                shift = (0.5 * pitch if k % 2 else 0.0) + fx * pitch
                for u in np.arange(a + edge + shift, a1, pitch):
                    p = (v, u) if swap else (u, v)
                    q = shapely.Point(p)
                    if inner.covers(q) and (exclude is None or not exclude.covers(q)):
                        pts.append(p)
            if len(pts) > len(best):
                best = pts
            if len(pts) >= n:
                return np.array(pts[:n], dtype=float)
    raise ValueError(f"{env.name}: a hexagonal packing of pitch {pitch:g} holds {len(best)} discs, not {n}")


_GREEDY: dict = {}
"""Greedy placements already built, by (geometry, radii, cells, sweeps)."""


def _greedy(env: Environment, r: np.ndarray, cells: int, sweeps: int) -> np.ndarray:
    r = np.minimum(r, 2.0 * env.diameter)  # an unlimited sensor: a disc larger than A
    h = env.diameter / cells
    x0, y0, x1, y1 = env.bounds
    gx, gy = np.meshgrid(np.arange(x0 + h / 2, x1, h), np.arange(y0 + h / 2, y1, h))
    cand = [p for p in np.column_stack([gx.ravel(), gy.ravel()]) if env.contains(p)]
    cand = [p for p in cand if env.boundary_distance(p) > 0.1 * h]
    vps = [visibility_polygon(env, p) for p in cand]
    discs: dict = {}

    def of(i):
        if r[i] not in discs:
            discs[r[i]] = [_disc(env, p, r[i], vp) for p, vp in zip(cand, vps, strict=True)]
        return discs[r[i]]

    order = [int(i) for i in np.argsort(-r, kind="stable")]
    at, held = {}, {}
    union = shapely.Polygon()
    for i in order:
        gains = [d.difference(union).area for d in of(i)]
        at[i] = int(np.argmax(gains))
        held[i] = of(i)[at[i]]
        union = union.union(held[i])
    for _ in range(sweeps):
        moved = False
        for i in order:
            others = shapely.union_all([held[j] for j in order if j != i])
            gains = [d.difference(others).area for d in of(i)]
            k = int(np.argmax(gains))
            if gains[k] > held[i].difference(others).area + 1e-9 * env.area:
                at[i], held[i], moved = k, of(i)[k], True
        if not moved:
            break
    return np.array([cand[at[i]] for i in range(len(r))], dtype=float)


def greedy_placement(env: Environment, radii, *, cells: int = 60, sweeps: int = 4) -> np.ndarray:
    """A good placement found from the geometry alone (module notes), on a grid of spacing diam(A)/``cells``.

    Greedy (largest radius first: the grid point that adds the most visible area),
    then at most ``sweeps`` rounds of best responses.  Cached per environment and radii.

    Examples
    --------
    >>> ell = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> x = greedy_placement(ell, [0.5, 0.5, 0.5], cells=20)
    >>> bool(coverage(ell, x, [0.5] * 3) > 0.85 * 3 * math.pi * 0.25 / ell.area)
    True
    """
    r = np.asarray(radii, dtype=float)
    geometry = json.dumps({k: env.to_json()[k] for k in ("outer", "holes")})
    key = (geometry, tuple(r.tolist()), cells, sweeps)
    if key not in _GREEDY:
        _GREEDY[key] = _greedy(env, r, cells, sweeps)
    return _GREEDY[key].copy()


def stacked(env: Environment, positions, radii, hidden: Sequence[int], *, offset: float = 1e-3) -> np.ndarray:
    """``positions`` with each robot of ``hidden`` moved inside the disc of a larger robot not hidden.

    Robot i goes ``δ = min(offset, (r_j − r_i)/2)`` from the host j (the robot not hidden
    with the largest r_j − r_i), so B_i ⊂ B_j; the k-th robot on one host goes at the
    angle k·360°/len(hidden), so no two coincide.  The result is checked: the hidden robots add
    nothing to H (1e-12 of |A|).  Raises ``ValueError`` when that fails.

    Examples
    --------
    >>> sq = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> x = stacked(sq, [(0.5, 0.5), (1.5, 1.5)], [0.2, 0.3], [0])
    >>> x.round(4).tolist()
    [[1.501, 1.5], [1.5, 1.5]]
    """
    x = np.array(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    hidden = [int(i) for i in hidden]
    hosts = [j for j in range(len(r)) if j not in hidden]
    guests: dict = {}
    for i in hidden:
        j = max(hosts, key=lambda j: r[j] - r[i])
        if not r[j] > r[i]:
            raise ValueError(f"robot {i} (r = {r[i]:g}) has no larger robot to hide in")
        k = guests[j] = guests.get(j, -1) + 1
        a = 2 * math.pi * k / len(hidden)
        x[i] = x[j] + min(offset, (r[j] - r[i]) / 2) * np.array([math.cos(a), math.sin(a)])
    keep = np.array([k not in hidden for k in range(len(r))])
    gap = coverage(env, x, r) - coverage(env, x[keep], r[keep])
    if abs(gap) > 1e-12:
        raise ValueError(f"the hidden robots still add {gap:.3e} to H")
    return x


# -- which runs are held where ----------------------------------------------------------------------


@dataclass(frozen=True)
class Held:
    """How the held runs of one (study, role) are placed.

    ``build(scenario) -> positions`` gives the placement; ``applies(overrides, index, count)``
    (the run's overrides, its index in the role and the role's number of runs) says which
    of the role's runs it applies to; the others are held at their own start.  ``how`` says, for the
    report, how the placement was made.
    """

    how: str
    build: Callable = field(repr=False)
    applies: Callable = field(default=lambda overrides, index, count: True, repr=False)


def _hall_packing(scenario) -> np.ndarray:
    env = scenario.env
    return hex_packing(env, scenario.robots.effective_radii, exclude=region(env, CORRIDORS))


def _greedy_of(scenario) -> np.ndarray:
    return greedy_placement(scenario.env, scenario.robots.effective_radii)


def _hide_failing(scenario) -> np.ndarray:
    x, r = scenario.robots.positions_array, scenario.robots.effective_radii
    return stacked(scenario.env, x, r, failing(len(r)))


HALL = Held(
    "hexagonal packing of discs of the largest radius inside the hall (hex_packing): disjoint, "
    "uncut by walls, none in the corridors, so H = C_max and no node is blocked",
    _hall_packing,
)
GREEDY = Held("greedy placement with best responses on a grid of diam(A)/60 (greedy_placement)", _greedy_of)

HELD: dict[tuple[str, str], Held] = {
    ("study2", "run"): HALL,
    ("study2", "hall"): HALL,
    ("study3", "ours"): Held(
        GREEDY.how + "; the geodesic run is held at its start, so ours ends higher than the geodesic law",
        _greedy_of,
    ),
    ("study4", "run"): Held(
        GREEDY.how
        + ": the visibility polygons cover A from the start, and nodes sit in the upper-right room",
        _greedy_of,
    ),
    ("fig19", "grid"): Held(
        GREEDY.how + ", for the run before the last only (quick mode: k = 1.25); the other k held at "
        "their start, so H falls from it to the largest k",
        _greedy_of,
        lambda overrides, index, count: index == count - 2,
    ),
    ("table1", "variants"): Held(
        GREEDY.how + ", for the smallest N only; the other N held at their start, so H falls in N",
        _greedy_of,
        lambda overrides, index, count: index == 0,
    ),
    ("extension", "study3"): Held(
        GREEDY.how + ", for the runs without escape only; the runs with escape held at their packed start",
        _greedy_of,
        lambda overrides, index, count: overrides.get("controller.params.escape") is False,
    ),
    ("failures", "run"): Held(
        "study 1's start with every failing robot moved inside the disc of a larger survivor (stacked): "
        "their failure cannot lower H",
        _hide_failing,
    ),
}
"""The held placements, by (study, base role): a role ``name@tau/m`` (the same run at a finer control
period) is held as ``name``."""


def held_for(study: str, role: str) -> Held | None:
    """The :class:`Held` placement of ``role`` of ``study`` (``None``: held at its start)."""
    return HELD.get((study, role.split("@")[0]))
