"""The paper's distributed coverage law: gradient ascent on H (Theorem 1, eqs. 17, 29-34).

∂H/∂x_i (eq. 29) has two terms:

* the arc term (eq. 22), ∫ φ n_o over ∂V_i ∩ ∂B_i, in closed form for the
  uniform density (r ∫ (cos θ, sin θ) dθ) and by Gauss–Legendre quadrature otherwise;
* the frontier term (eq. 28), −n_o / ‖p_r − x_i‖ · ∫_{δmin}^{δmax} φ(p_r + δ n_p) δ dδ
  over the frontier pieces P_i (eq. 16), in closed form ((δmax² − δmin²)/2) for
  the uniform density and by Gauss–Legendre quadrature otherwise.

Both are read off the exposed boundary of robot i's visibility disc
(:func:`sim.geometry.union.exposed_boundary`): the arcs of ∂C_i and the frontier
pieces of ∂C_i that no other disc covers.  These are exactly ∂V_i ∩ ∂B_i and
P_i: a point of circle i is in the closure of V_i iff no power-closer robot
sees it, and on circle i "power-closer" means "inside B_j"; a frontier piece of
V_i is shared with ∂V_j iff the space beyond it is seen by some j within range.
(``tests/controllers/test_gradient.py`` checks this equality against the cells.)

What of A the law uses (Remark 3): robot i's own visibility polygon, whose
pieces are labelled wall or frontier by its own sensing, and the visibility
polygons broadcast by the robots inside B_c^i.  On ∂A the projection of eqs.
(30-31) needs the tangent of ∂A at x_i, read from the two wall pieces of VP_i
that meet at x_i.  The gain multiplies the gradient of the covered area
(:func:`controllers.base.covered_area_gradient`), so with the uniform density
the law needs neither |A| nor any length: it is computed from the local view
alone, and a map drawn in any length unit gives the same H(t).

The sampled law (the default)
-----------------------------
Theorem 1 (dH/dt ≥ 0, eq. 32) holds for the continuous flow.  The project
samples the law: u_i is computed every control period τ (``ctrl_dt``) and held
over it.  With the extensions off (the default: ``line_search=False``,
``escape=False``) this is the paper's law, on the paper's information: the
robots within r_i + R_max (Assumption 2, eq. 12) and one message round per
period.  A held u_i can step over a kink of H (a frontier of VP_i sweeping a
wall as x_i crosses the extension of a wall edge through a reflex vertex), so H
can fall between records by a discretisation error that shrinks with τ (the
reproduction's convergence rows measure it at τ, τ/2, τ/4; docs/concepts.md,
"The sampled law").  The gain, ``max_speed`` and ``max_turn_rate`` are the
project's sampling choices, not the paper's.

Extensions (opt-in)
-------------------
Neither is in the paper, and both are off by default.

``line_search=True``, the certified step.  Robot i checks its own step before
taking it, from its local view alone (no map, Remark 3): it bounds from below
what it would cover at the end of the step by the visibility of that point
inside its own VP_i (frontiers opaque, a subset of the true VP), and takes the
step only when this certified lower bound of its contribution does not fall
below its contribution now; otherwise it halves the step.  With ``take_turns``
(its default) a robot also waits while a neighbour of higher priority might
move within reach of its disc, so that the robots that move in one period are
far enough apart for their certified gains to add up.  What it guarantees: H
does not fall between control periods of the kinematic model x ← x + τ·u
(eq. 1 sampled, as in :func:`controllers.rollout.rollout`), up to round-off
(:func:`controllers.local_check.round_off` per move), provided the views reach
as far as :meth:`VisibilityPowerController.communication_reach` says and
``take_turns`` is on; the proofs, and what they leave out, are in
:mod:`controllers.local_check`.  What it does not guarantee: the same for a
world whose robots realise another step (actuator lag, contact with walls:
the MuJoCo world), or with ``take_turns=False`` (each step is then certified
against still neighbours only); nor Theorem 2's convergence to E (a robot whose
every tried step is refused stays, whatever its u_i).  What it costs, beyond
Assumption 2: each robot must hear every robot within r_i + R_max + 2·S(R_max)
(S the step cap, :func:`controllers.local_check.step_cap`; one S with
``take_turns=False``), not r_i + R_max, and the robots must share a control
clock k, from which the turn priorities π(i, k) are drawn.  A robot that has
converged onto a kink (every step along u_i, however short, crosses it into a
falling bound) would stop there for good; with ``slide=True`` it then moves
along the kink instead, as the continuous flow does (the part of ∂H/∂x_i
normal to the jump of the gradient across the kink), under the same check.

``escape=True``, the escape of idle robots.  A robot that contributes nothing
(an empty cell, or a disc inside the union of its neighbours' discs: then its
gradient is zero and the paper's law leaves it idle) moves toward the uncovered
area it sees until it contributes.  One such robot moving alone cannot lower H
(the lemma in :mod:`controllers.local_check`), but without the line search
nothing stops two of them from moving in the same period, and then H can fall:
two robots that each contribute nothing but together cover area no other robot
does both leave it (H falls by 7.45e-4 of |A| in one period at gain 1, by
1.7 % of |A| at gain 1.5, ctrl_dt 0.05:
``tests/controllers/test_escape.py::test_escape_without_line_search_lets_h_fall_when_two_idle_robots_escape_at_once``).
So escape without the line search does not keep H monotone.  (On that start
the fall is gone at ctrl_dt 0.025: it comes from the finite escape step, but no
bound on it is proved.)  It needs nothing beyond Assumption 2.  With the line
search too, a robot covered from above
(:func:`controllers.local_check.covered_from_above`: its disc inside the union
of the discs of its neighbours of higher priority) is free for the period and
moves at once, unchecked, and a robot the law leaves still explores under the
certificate; the free robots lie, all together, inside the union of the
others' discs, so the line search's guarantee still holds (in the test's
counterexample only the lower-ranked robot of the pair is ever free).  This
costs, on top of the line search's wider hearing and shared clock, a second
message round each period (:func:`controllers.base.announced`), in which each
robot tells its neighbours whether it is free: also beyond Assumption 2.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from controllers.base import (
    LocalView,
    as_limit,
    check_gains,
    check_reversal,
    covered_area_gradient,
    limit_speed,
    local_views,
    project_at_boundary,
    slide_on_reversal,
)
from controllers.local_check import (
    ESCAPE_PULL,
    ascent_direction,
    certified_step,
    clip_to_view,
    contribution,
    covered_from_above,
    discs_within,
    escape_direction,
    must_wait,
    neighbourhood,
    round_off,
    scaled_to,
    step_cap,
)
from sim.errors import InvalidParameter
from sim.geometry.arcs import GAUSS16, arc_panels
from sim.geometry.constants import FRONTIER, KINK_TURN, LENGTH_TOL
from sim.geometry.environment import Environment
from sim.geometry.kernels import uniform_gradient
from sim.geometry.union import Density, Exposed, exposed_boundary, pack

__all__ = [
    "DEFAULT_TURN_RATE",
    "EXPLORE_HALVINGS",
    "EXPLORE_TURNS",
    "VisibilityPowerController",
    "arc_term",
    "frontier_term",
    "gradient",
    "local_gradient",
    "project_at_boundary",
]

_GL_X, _GL_W = GAUSS16

EXPLORE_TURNS = tuple(k * math.pi / 4.0 for k in (0, 1, -1, 2, -2))
"""The directions an explorer tries, in turns from its escape direction (the nearest first): the
half-plane toward the uncovered area.  Measured on 16 clustered starts in four 8-unit² maps and
four office depots (kinematic rollouts, 150 s): 11 of 16 above 85 % of C_max and 59.4 % in the
office with these five, 10 of 16 and 61.0 % with all eight at two halvings."""

EXPLORE_HALVINGS = 1
"""An explorer tries each direction at the longest step and at half of it."""

DEFAULT_TURN_RATE = 1.0
"""rad/s: the default ``max_turn_rate`` (measured choice, see the README's "Units and defaults")."""


def _packed(view: LocalView, unlimited: bool = False):
    """Robot i and the neighbours overlapping B_i, packed in index order; returns (packed, me, nbs).

    Index order matters: ties on shared boundary pieces go to the lower index, as in H.
    """
    _near, me, vis, rads = _members(view, 0.0, unlimited)
    nbs = np.array([k for k in range(len(vis)) if k != me], dtype=np.int64)
    return pack(vis, rads), me, nbs


def _exposed(view: LocalView, unlimited: bool = False) -> Exposed:
    """The exposed pieces of robot i's disc, from its own and its neighbours' visibility."""
    packed, me, nbs = _packed(view, unlimited)
    return exposed_boundary(packed, me, nbs, 0.5 * view.r_inf)


def _uniform_gradient_and_reach(view: LocalView, unlimited: bool = False):
    """(∂|∪ C_j|/∂x_i, distance to the nearest reflex vertex of VP_i) in one compiled pass, uniform φ.

    The gradient of the covered area itself (the kernel's normalising area is 1), so |A| is not needed.
    """
    p, me, nbs = _packed(view, unlimited)
    gx, gy, reach = uniform_gradient(
        me, nbs, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, LENGTH_TOL * 0.5 * view.r_inf, 1.0
    )
    return np.array([gx, gy]), reach


def arc_term(ex: Exposed, density: Density | None, area: float) -> np.ndarray:
    """∫_{∂V_i ∩ ∂B_i} φ n_o dq (eq. 22): exact for uniform φ, Gauss–Legendre otherwise."""
    if len(ex.arcs) == 0:
        return np.zeros(2)
    r = ex.radius
    t0, t1 = ex.arcs[:, 0], ex.arcs[:, 1]
    if density is None:
        return r / area * np.array([np.sum(np.sin(t1) - np.sin(t0)), np.sum(np.cos(t0) - np.cos(t1))])
    total = np.zeros(2)
    for a, b in zip(t0, t1, strict=True):
        th, w = arc_panels(a, b, _GL_X, _GL_W)
        th, w = th.ravel(), w.ravel()
        phi = density(ex.center[0] + r * np.cos(th), ex.center[1] + r * np.sin(th))
        total += r * np.array([np.sum(w * phi * np.cos(th)), np.sum(w * phi * np.sin(th))])
    return total


def _negligible(g: np.ndarray, view: LocalView) -> bool:
    """Is the covered area's gradient round-off?  Below 1e-9 of 2r_i (the pull of half a disc standing out).

    The exposed pieces of a disc inside the union of its neighbours' are empty up to slivers
    of round-off, which leave such a residue; whether the robot contributes anything is then
    decided by its exclusive area (:func:`controllers.local_check.contribution`).
    """
    return math.hypot(*g) <= 1e-9 * 2.0 * min(view.radius, view.r_inf)


def _reflex_of(ex: Exposed, keep: np.ndarray, view: LocalView) -> np.ndarray:
    """p_r of each exposed frontier piece: the end of its VP frontier nearer to x_i (eq. 16)."""
    v = view.visibility.vertices
    k = ex.origin[keep]
    a, b = v[k], v[(k + 1) % len(v)]
    x = view.position
    nearer_a = np.einsum("ij,ij->i", a - x, a - x) <= np.einsum("ij,ij->i", b - x, b - x)
    return np.where(nearer_a[:, None], a, b)


def frontier_term(ex: Exposed, view: LocalView, density: Density | None, area: float) -> np.ndarray:
    """Σ_l −n_o/‖p_r − x_i‖ ∫ φ(p_r + δ n_p) δ dδ over the pieces P_i (eq. 28)."""
    is_frontier = ex.labels == FRONTIER
    pieces = ex.segments[is_frontier]
    if len(pieces) == 0:
        return np.zeros(2)
    x = view.position
    pr = _reflex_of(ex, is_frontier, view)
    d = pieces[:, 1] - pieces[:, 0]
    L = np.hypot(d[:, 0], d[:, 1])
    keep = L > 0
    pieces, pr, d, L = pieces[keep], pr[keep], d[keep], L[keep]
    # pieces run with C_i on their left, so the outward normal is the right normal
    n_o = np.column_stack([d[:, 1], -d[:, 0]]) / L[:, None]
    dist = np.hypot(*(pr - x).T)
    da = np.hypot(*(pieces[:, 0] - pr).T)
    db = np.hypot(*(pieces[:, 1] - pr).T)
    lo, hi = np.minimum(da, db), np.maximum(da, db)
    if density is None:
        integral = 0.5 * (hi * hi - lo * lo) / area
    else:
        n_p = (pr - x) / dist[:, None]
        delta = 0.5 * (hi - lo)[:, None] * _GL_X + 0.5 * (hi + lo)[:, None]
        w = 0.5 * (hi - lo)[:, None] * _GL_W
        q = pr[:, None, :] + delta[..., None] * n_p[:, None, :]
        integral = (w * density(q[..., 0], q[..., 1]) * delta).sum(1)
    return -(n_o * (integral / dist)[:, None]).sum(axis=0)


def _reflex_distance(view: LocalView) -> float:
    """Distance from x_i to the nearest reflex vertex of its own VP (inf if none).

    VP's reflex vertices are the reflex vertices of ∂A the robot sees: the
    starts p_r of its frontiers, and corners seen from the front, which become
    a p_r as soon as the robot crosses the extension of one of their edges.
    """
    v = view.visibility.vertices
    e_in = v - np.roll(v, 1, axis=0)
    e_out = np.roll(v, -1, axis=0) - v
    turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    size = np.hypot(*e_in.T) * np.hypot(*e_out.T)
    d = np.hypot(*(v - view.position).T)
    # a right turn by less than KINK_TURN rad is a round-off kink of a straight wall, not a corner
    mask = (turn < -KINK_TURN * size) & (d > 0)
    return float(d[mask].min()) if mask.any() else math.inf


def local_gradient(view: LocalView, unlimited: bool = False) -> np.ndarray:
    """∂H/∂x_i (eq. 29) from robot i's local view alone.

    With ``unlimited=True`` every radius is treated as infinite, which is the law
    of eq. (34) (Lu et al. 2011 sensors): then no arc lies inside A.
    """
    ex = _exposed(view, unlimited)
    return arc_term(ex, view.density, view.area) + frontier_term(ex, view, view.density, view.area)


def _members(view: LocalView, reach: float, unlimited: bool):
    """Robot i and the neighbours whose discs can meet C_i within ``reach`` of x_i, in index order.

    Returns (the neighbours' indices into the view's lists, robot i's place ``me``, the
    visibilities and the radii of all of them); with ``unlimited`` every radius is R_∞.
    """
    r_i, radii, meets = discs_within(view, reach, unlimited)
    meets = meets.tolist()
    near, vis, rads = [], [], []
    me = -1
    # neighbour_ids ascend (they come from np.flatnonzero): robot i goes before the first higher one
    for k, j in enumerate(view.neighbour_ids):
        if me < 0 and j > view.index:
            me = len(vis)
            vis.append(view.visibility)
            rads.append(r_i)
        if meets[k]:
            near.append(k)
            vis.append(view.neighbour_visibility[k])
            rads.append(float(radii[k]))
    if me < 0:
        me = len(vis)
        vis.append(view.visibility)
        rads.append(r_i)
    return near, me, vis, rads


@dataclass(frozen=True)
class VisibilityPowerController:
    """The paper's law u_i (eq. 17): gradient ascent on H, projected on ∂A (eqs. 30-31).

    Parameters
    ----------
    gain : float
        1/s.  u_i = gain · ∂|∪_j C_j|/∂x_i before the limits: the gradient of the
        covered area (for uniform φ; the φ-weighted area |A| ∫_{∪ C_j} φ for a
        normalised φ, see :func:`controllers.base.covered_area_gradient`), a
        length, so u_i is a velocity in the map's own unit and the gain needs
        no length.
    max_speed : float
        The speed limit (length units per second), a physical cap; a faster
        command is scaled down, keeping its direction.  ``inf`` (the default):
        no cap.
    max_turn_rate : float
        rad/s.  The frontier term (eq. 28) grows like 1/‖p_r − x_i‖ and moves
        the robot around the reflex vertex p_r, turning its frontiers at
        |u|/‖p_r − x_i‖ rad/s.  The speed is capped at
        ``max_turn_rate · ‖p_r − x_i‖`` for the nearest reflex vertex the robot
        sees, so that a sampled controller turns a frontier by at most
        ``max_turn_rate · period`` rad per control period and follows the
        monotone flow of Theorem 1 instead of hopping round the vertex.  A
        ratio of two lengths per second, so the cap is the same at every scale;
        scaling u by a positive factor keeps dH/dt ≥ 0 (eq. 32).  A sampling
        choice of this project, not the paper's: the factor is not bounded
        below near a corner, so a robot can stall there with u_i ≠ 0, and
        Theorem 2's convergence to E is no longer guaranteed (docs/concepts.md,
        "The sampled law").  ``inf`` (or ``"inf"``): no cap, the paper's law.
    unlimited : bool
        Treat every sensor as unlimited: eq. (34), the Lu et al. (2011) case.
    line_search : bool
        An extension, not the paper's (opt-in; off by default, and then u_i is
        exactly the plain law's): check the sampled step before taking it, on
        local data only (see the module notes).  If the certified lower bound
        of robot i's contribution at the end of the step x_i → x_i + period·u_i
        falls below its contribution now, halve u_i, up to ``max_halvings``
        times, then return 0.  Guarantee, with ``take_turns``: H does not fall
        between control periods of the kinematic model x ← x + τ·u, up to
        round-off (:mod:`controllers.local_check`); not for a world that
        realises another step, and no convergence to Theorem 2's E.  Cost,
        beyond Assumption 2: the view's ``period``, hearing to
        r_i + R_max + :meth:`communication_reach` (2·S(R_max) with
        ``take_turns``), and, with ``take_turns``, the shared control clock
        (the view's ``clock``).
    max_halvings : int
        The most halvings of the line search (the shortest step tried is
        period·|u_i| / 2**max_halvings).
    slide : bool
        When even the shortest step along u_i lowers the bound, robot i sits on
        a kink of H; then try, with the same halvings, the part of ∂H/∂x_i
        tangent to the kink (normal to the jump of the gradient across it),
        which is how the continuous flow slides along a kink, before giving up.
    escape : bool
        An extension, not the paper's (opt-in; off by default, as in the paper,
        whose study 3 keeps its idle node idle).  A robot that contributes
        nothing (its disc inside the union of its neighbours' discs) moves
        toward the centroid of the uncovered area it sees until it contributes
        (:func:`controllers.local_check.escape_direction`).  Alone, such a move
        cannot lower H; without the line search, robots that escape in the
        same period can, so H can fall (by 7.45e-4 of |A| in one period at
        gain 1, 1.7 % of |A| at gain 1.5: ``tests/controllers/test_escape.py``,
        ``test_escape_without_line_search_lets_h_fall_when_two_idle_robots_escape_at_once``).
        With the line search, a robot covered by the discs of its neighbours
        of higher priority is free for the period (no turn, no check;
        :func:`controllers.local_check.covered_from_above`), and a robot the
        law leaves still explores (:data:`EXPLORE_TURNS`) when its certified
        bound rises; the line search's guarantee then still holds, at the cost
        of a second message round each period
        (:func:`controllers.base.announced`), beyond Assumption 2.  Escape
        cannot lift a swarm out of a local maximum where every robot
        contributes, and robots it sets moving take turns: in short runs with
        a speed cap it can end lower (``tests/controllers/test_escape.py``).
    take_turns : bool
        With the line search (ignored without it): a robot waits while a
        neighbour of higher priority π(j, k) (a hash of the index and the
        shared control clock k, :func:`controllers.local_check.priority`) might
        move within reach of its disc, ‖x_i − x_j‖ < r_i + r_j + S(r_i) + S(r_j),
        so that the robots that move in one period (free robots aside, see
        ``escape``) have disjoint discs before and after, and H cannot fall through their combined moves
        (:mod:`controllers.local_check`).  This is what the line search's
        guarantee rests on; it needs the shared clock and hearing to
        r_i + R_max + 2·S(R_max), both beyond Assumption 2.  Off, each step is
        certified against still neighbours only, and H can fall through the
        moves of neighbours in the same period.
    max_step : float
        With the line search, a step is at most min(period·max_speed,
        max_step·r_i): with no speed limit, this fraction of the robot's radius
        is what bounds a step, and so how far the robots must hear.
    reversal : str
        What a sampled command does when it turns by more than 90° from the one
        the robot held last period (the view's ``last_command``): it stepped over
        a kink of H.  ``"slide"`` (the default, a sampling choice like the
        turn-rate cap): keep the part normal to the jump, as the continuous
        (Filippov) flow slides along the kink or stops at it
        (:func:`controllers.base.slide_on_reversal`); ``"hold"``: the plain
        sample-and-hold of eq. (29), which steps back and forth across the kink.

    Examples
    --------
    >>> from controllers.base import local_views
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> views = local_views(env, [(0.3, 1.0), (1.7, 1.0)], [0.5, 0.5])
    >>> law = VisibilityPowerController()
    >>> u0 = law(views[0])
    >>> bool(u0[0] > 0), bool(abs(u0[1]) < 1e-12)  # pushed away from the wall x = 0
    (True, True)

    The line search needs the control period, the shared clock and the wider hearing:

    >>> checked = VisibilityPowerController(max_speed=1.0, line_search=True)
    >>> reach = checked.communication_reach(0.05, 0.5)
    >>> views = local_views(env, [(0.3, 1.0), (1.7, 1.0)], [0.5, 0.5], period=0.05, clock=0, reach=reach)
    >>> bool(np.array_equal(checked(views[0]), law(views[0])))  # far apart, far from any kink
    True
    """

    gain: float = 1.0
    max_speed: float = math.inf
    max_turn_rate: float = DEFAULT_TURN_RATE
    unlimited: bool = False
    line_search: bool = False
    max_halvings: int = 8
    slide: bool = True
    escape: bool = False
    take_turns: bool = True
    max_step: float = 0.25
    reversal: str = "slide"

    def __post_init__(self):
        name = type(self).__name__
        check_gains(name, self.gain, self.max_speed)
        # "inf" as the scenario files spell an absent cap (as for radii and max_speed)
        object.__setattr__(self, "max_turn_rate", as_limit(name, "max_turn_rate", self.max_turn_rate))
        if not self.max_turn_rate > 0:
            raise InvalidParameter(name, "max_turn_rate", f"must be positive, got {self.max_turn_rate!r}")
        for key in ("line_search", "slide", "escape", "take_turns"):
            if not isinstance(getattr(self, key), bool):
                raise InvalidParameter(name, key, f"must be true or false, got {getattr(self, key)!r}")
        check_reversal(name, self.reversal)
        if isinstance(self.max_halvings, bool) or not isinstance(self.max_halvings, int):
            raise InvalidParameter(name, "max_halvings", f"must be a whole number, got {self.max_halvings!r}")
        if not 0 <= self.max_halvings <= 60:
            # 2**-60 of a step is below the round-off of any position
            raise InvalidParameter(
                name, "max_halvings", f"must be between 0 and 60, got {self.max_halvings!r}"
            )
        if isinstance(self.max_step, bool) or not isinstance(self.max_step, int | float):
            raise InvalidParameter(name, "max_step", f"must be a number, got {self.max_step!r}")
        if not 0 < self.max_step <= 1:
            raise InvalidParameter(name, "max_step", f"must be in (0, 1] (of r_i), got {self.max_step!r}")

    def __call__(self, view: LocalView) -> np.ndarray:
        if self.line_search:
            return self._checked(view)
        g, reach = self._gradient(view)
        u = self._command(view, g, reach)
        if self.escape and _negligible(g, view):
            return self._escape(view, neighbourhood(view, 0.0, self.unlimited), self.max_speed)
        return slide_on_reversal(u, view.last_command) if self.reversal == "slide" else u

    def communication_reach(self, period: float, r_max: float) -> float:
        """How far beyond r_i + R_max (eq. 12) each robot must hear: what one step of each can add.

        A robot's check needs the neighbours whose discs can meet its disc after its own
        step (S(R_max) more); taking turns needs those that can meet it after a step of
        both (2·S(R_max)), with S the step cap (:func:`controllers.local_check.step_cap`).
        """
        if not self.line_search:
            return 0.0
        cap = step_cap(period, self.max_speed, self.max_step, r_max)
        return 2.0 * cap if self.take_turns else cap

    def _gradient(self, view: LocalView):
        """(the covered area's gradient, the gain's operand; distance to the nearest reflex vertex robot i sees)."""
        if view.density is None:
            return _uniform_gradient_and_reach(view, self.unlimited)
        return covered_area_gradient(view, local_gradient(view, self.unlimited)), _reflex_distance(view)

    def _command(self, view: LocalView, g: np.ndarray, reach: float) -> np.ndarray:
        """The direction g projected on ∂A (eqs. 30-31), scaled by the gain, then speed-limited."""
        u = project_at_boundary(view, g)
        return limit_speed(u, self.gain, min(self.max_speed, self.max_turn_rate * reach))

    def _require(self, view: LocalView) -> None:
        """The view carries what the line search needs: the period, the clock and a wide enough reach."""
        who = f"robot {view.index}: VisibilityPowerController"
        if view.period is None:
            raise InvalidParameter(
                f"{who}(line_search=True) needs the control period, but the local view has "
                "period=None (build it with local_view(..., period=dt))"
            )
        if self.take_turns and view.clock is None:
            raise InvalidParameter(
                f"{who}(take_turns=True) needs the shared clock, but the local view has clock=None "
                "(build it with local_view(..., clock=k))"
            )
        need = self.communication_reach(view.period, view.r_max)
        # a relative 1e-12: the same number computed twice, with R_max taken from the same radii
        if view.reach < need * (1.0 - 1e-12):
            raise InvalidParameter(
                f"{who} needs to hear {need!r} beyond r_i + R_max, but the local view reaches "
                f"{view.reach!r} (build it with local_view(..., reach=law.communication_reach(dt, r_max)))"
            )

    def _safe_ascent(self, view: LocalView, g, reach, hood, old: float, speed: float):
        """The certified step along the best direction that loses nothing it can vouch for, or None.

        A frontier that swings into the shadow reveals area the bound cannot count, so a step
        along g can have a falling bound while H rises; :func:`controllers.local_check.ascent_direction`
        picks the steepest direction whose certified first-order change is ≥ 0.
        """
        ex = _exposed(view, self.unlimited)
        # the pieces of ∂H/∂x_i in the gradient's units (the covered area's, as g)
        g_arc = covered_area_gradient(view, arc_term(ex, view.density, view.area))
        is_frontier = np.flatnonzero(ex.labels == FRONTIER)
        fronts = np.array(
            [
                frontier_term(
                    dataclasses.replace(
                        ex, segments=ex.segments[[k]], labels=ex.labels[[k]], origin=ex.origin[[k]]
                    ),
                    view,
                    view.density,
                    view.area,
                )
                for k in is_frontier
            ]
        ).reshape(-1, 2)
        fronts = covered_area_gradient(view, fronts)
        d = ascent_direction(g, g_arc, fronts)
        if not np.any(d):
            return None
        u = scaled_to(self._command(view, (g @ d) * d, reach), speed)
        if not np.any(u):
            return None
        found, _ = certified_step(view, u, hood, old, self.max_halvings)
        return found

    def _hood_gradient(self, view: LocalView, hood):
        """(the covered area's gradient, distance to the nearest reflex vertex) from the check's packing.

        For uniform φ one compiled pass over the check's packing (normalising area 1, as
        :meth:`_gradient`).
        """
        if view.density is not None:
            return self._gradient(view)
        p = hood.packed
        eps = LENGTH_TOL * hood.scale
        gx, gy, reach = uniform_gradient(hood.me, hood.others, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, eps, 1.0)
        return np.array([gx, gy]), reach

    def _escape(self, view: LocalView, hood, speed: float, contributed=None) -> np.ndarray:
        """u = 0: stay, unless escape is on and robot i contributes nothing (then any move keeps H).

        ``contributed`` is robot i's (X_i, pieces) against ``hood`` if already known.
        """
        old, pieces = contribution(view, hood) if contributed is None else contributed
        # a disc inside U (X_i = 0 up to round-off) contributes nothing
        if not self.escape or (pieces and old > round_off(view)):
            return np.zeros(2)
        return self._escape_move(view, speed)

    def _escape_move(self, view: LocalView, speed: float) -> np.ndarray:
        """The escape direction (:func:`controllers.local_check.escape_direction`) scaled by the gain,
        limited to ``speed``, the step stopped where it would leave VP_i (the straight way to a point
        robot i sees; no turn-rate limit: no frontier is followed)."""
        v = scaled_to(limit_speed(escape_direction(view, self.unlimited), self.gain, self.max_speed), speed)
        if view.period is None:
            return v  # no period, no step to stop in VP_i: the caller moves the robot
        return (clip_to_view(view, view.period * v) - view.position) / view.period

    def announce(self, view: LocalView) -> bool:
        """Robot i's message in the second round (:func:`controllers.base.announced`): is it free this period?

        Free means covered from above (:func:`controllers.local_check.covered_from_above`);
        only with ``escape``, ``line_search`` and ``take_turns``, the laws whose robots take turns.
        """
        if not (self.escape and self.line_search and self.take_turns) or view.clock is None:
            return False
        r_i = view.r_inf if self.unlimited else view.radius
        radii = np.full(len(view.neighbour_ids), view.r_inf) if self.unlimited else view.neighbour_radii
        return covered_from_above(view, r_i, np.asarray(radii, float))

    def _free(self, view: LocalView) -> bool:
        """Does robot i move freely this period?  Only if it said so in the second round, so that its
        neighbours heard it (``view.free``, set by :func:`controllers.base.announced`)."""
        return view.free and self.escape and self.take_turns

    def _checked(self, view: LocalView) -> np.ndarray:
        """Turn-taking, escape and the certified step (:mod:`controllers.local_check`)."""
        self._require(view)
        r_i = view.r_inf if self.unlimited else view.radius
        period = view.period
        cap = functools.partial(step_cap, period, self.max_speed, self.max_step)
        radii = np.full(len(view.neighbour_ids), view.r_inf) if self.unlimited else view.neighbour_radii
        radii = np.asarray(radii, float)
        longest = cap(r_i)
        speed = longest / period
        if self._free(view):
            return self._escape_move(view, speed)  # a free robot needs no check
        if self.take_turns and must_wait(view, r_i, radii, cap, not self.escape):
            return np.zeros(2)
        hood = neighbourhood(view, longest, self.unlimited, skip_free=True)
        g, reach = self._hood_gradient(view, hood)
        u = scaled_to(self._command(view, g, reach), speed)
        contributed = contribution(view, hood)
        if not np.any(u) or _negligible(g, view):
            # a round-off gradient (a disc inside U) is no reason to move: a waiting neighbour
            # counted on this robot standing still (controllers.local_check.surely_idle)
            found = self._escape(view, hood, speed, contributed)
        else:
            found = self._certified_ascent(view, hood, g, u, reach, speed, contributed[0])
        if found is None or not np.any(found):
            found = self._explore(view, hood, speed, contributed[0]) if self.escape else None
        return np.zeros(2) if found is None else found

    def _certified_ascent(self, view: LocalView, hood, g, u, reach, speed, old: float):
        """The certified step along u = the law's command, else along the best safe direction, else along
        the kink it sits on (``slide``); None if none of them can be certified.  ``old`` is X_i now."""
        found, last = certified_step(view, u, hood, old, self.max_halvings)
        if found is None:
            found = self._safe_ascent(view, g, reach, hood, old, speed)
        if found is not None or not self.slide or last is None:
            return found
        # Every step along u, down to the shortest, crossed a kink of H beyond which the bound falls.
        # H is continuous, so across the kink only the normal part of its gradient jumps: the
        # jump g' - g, with g' the gradient at the shortest rejected step, is normal to the kink,
        # and the part of g tangent to the kink is the direction in which the continuous flow
        # slides along it (H rising at rate g·d > 0).
        target, vis = last
        g_far, _ = self._gradient(dataclasses.replace(view, position=target, visibility=vis))
        jump = g_far - g
        size = math.hypot(*jump)
        if not size > 1e-12 * max(math.hypot(*g), math.hypot(*g_far)):
            return None
        n = jump / size
        u = scaled_to(self._command(view, g - (g @ n) * n, reach), speed)
        if not np.any(u):
            return None
        found, _ = certified_step(view, u, hood, old, self.max_halvings)
        return found

    def _explore(self, view: LocalView, hood, speed: float, old: float):
        """With escape: a robot the law leaves still takes the step, among a few, that its bound says gains most.

        For each candidate it takes the longest step that beats the best bound so far.  The
        candidates are the escape direction (:func:`controllers.local_check.escape_direction`)
        and four more at 45° and 90° from it on either side (:data:`EXPLORE_TURNS`), each at the
        longest step and at half of it (:data:`EXPLORE_HALVINGS`).  A step is taken only when the certified bound of robot i's
        contribution *rises* by more than round-off (:func:`controllers.local_check.certified_step`
        with ``strict``), so that such moves raise H and end (H is bounded), and a robot at a
        local maximum of its bound stays.  The directions are turned from the escape direction,
        so the map's own axes do not matter.
        """
        e = escape_direction(view, self.unlimited)
        base = math.atan2(e[1], e[0]) if np.any(e) else 0.0
        best, found = old, None
        for turn in EXPLORE_TURNS:
            d = np.array([math.cos(base + turn), math.sin(base + turn)])
            v = scaled_to(limit_speed(d * (ESCAPE_PULL * hood.radius), self.gain, self.max_speed), speed)
            step, gain = certified_step(view, v, hood, best, EXPLORE_HALVINGS, strict=True, gain=True)
            if step is not None:
                best, found = gain, step
        return found


def gradient(env: Environment, positions, radii, density: Density | None = None) -> np.ndarray:
    """∂H/∂x_i for every robot (eq. 29), each from its own local view.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> g = gradient(env, [(1.5, 2.0), (2.5, 2.0)], [1.0, 1.0])
    >>> (g[0] / np.linalg.norm(g[0])).round(12).tolist()  # the two robots push apart
    [-1.0, 0.0]
    """
    views = local_views(env, positions, radii, density)
    return np.array([local_gradient(v) for v in views]).reshape(-1, 2)
