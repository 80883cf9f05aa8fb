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

Sampled steps and the line search
---------------------------------
Theorem 1 holds for the continuous flow.  A world that holds u_i for a control
period τ can step over a kink of H (a frontier of VP_i sweeping a wall as x_i
crosses the extension of a wall edge through a reflex vertex) and lose coverage.
With ``line_search=True`` robot i checks its own step before taking it: with its
neighbours held where they are, it compares its local objective (the coverage of
{i} ∪ the neighbours whose discs can meet C_i before or after the step, exact
arcs) at the end of the step x_i → x_i + τ·u_i (stopped on ∂A as
:func:`controllers.rollout.clip_step` stops it) with its value now, and halves
the step until the objective does not fall.  This needs the map, for
VP(x_i + τ·u_i), and τ, from :attr:`controllers.base.LocalView.period`.
A robot that has converged onto a kink (every step along u_i, however short,
crosses it into falling H) would stop there for good; with ``slide=True`` it
then moves along the kink instead, as the continuous flow does (the part of
∂H/∂x_i normal to the jump of the gradient across the kink), under the same
check.

Assumptions of the check: (i) the neighbours stay put during the period; they
move simultaneously, so H can still fall a little; (ii) every disc that C_i can
meet after the step belongs to a robot of B_c^i.  A robot j outside B_c^i is
farther than r_i + R_max, so its disc can meet the new C_i only if the step
τ·|u_i| exceeds R_max − r_j: (ii) always holds for unlimited sensors, but not for
a robot j of the largest radius whose disc is (nearly) tangent to C_i, which is
exactly on the edge of B_c^i; the check then misses a lens of width at most
τ·|u_i|.  (iii) The old position is scored with the VP_i the robot senses and
the candidate with the map's, so with ray-cast sensing the comparison carries
the sensing error.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from controllers.base import (
    LocalView,
    check_gains,
    covered_area_gradient,
    limit_speed,
    local_views,
    project_at_boundary,
)
from controllers.rollout import clip_step
from sim.errors import InvalidParameter
from sim.geometry.arcs import GAUSS16, arc_panels
from sim.geometry.constants import FRONTIER, KINK_TURN, LENGTH_TOL
from sim.geometry.environment import Environment
from sim.geometry.kernels import uniform_gradient, uniform_union_area
from sim.geometry.union import Density, Exposed, coverage, exposed_boundary, overlap_lists, pack
from sim.geometry.visibility import visibility

__all__ = [
    "DEFAULT_TURN_RATE",
    "VisibilityPowerController",
    "arc_term",
    "frontier_term",
    "gradient",
    "local_gradient",
    "local_step_gain",
    "project_at_boundary",
]

_GL_X, _GL_W = GAUSS16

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
    r_i = view.r_inf if unlimited else view.radius
    n = len(view.neighbour_ids)
    radii = np.full(n, view.r_inf) if unlimited else np.asarray(view.neighbour_radii, float)
    meets = []
    if n:
        P = view.neighbour_positions
        d = np.hypot(P[:, 0] - view.position[0], P[:, 1] - view.position[1])
        # the disc of j meets B(x_i, r_i) or B(x_i + step, r_i) only if d_ij < r_i + r_j + |step|
        limit = r_i + radii
        if reach:
            limit = limit + reach
        meets = (d < limit).tolist()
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


def _step_members(view: LocalView, reach: float, unlimited: bool):
    """Robot i and the neighbours whose discs can meet C_i within ``reach`` of x_i, in index order.

    Returns (positions, radii, visibilities, me): ``me`` is robot i's place in the lists.
    """
    near, me, vis, rads = _members(view, reach, unlimited)
    pos = [view.neighbour_positions[k] for k in near]
    pos.insert(me, view.position)
    return np.array(pos, float).reshape(-1, 2), np.array(rads, float), vis, me


def _union(env: Environment, pos, rads, vis, density, origin) -> float:
    """H of the robots given (eq. 2), exact arcs; for uniform φ, Green's theorem about ``origin``."""
    if density is not None:
        return coverage(env, pos, rads, density, vis)
    p = pack(vis, rads)
    ptr, idx = overlap_lists(pos, rads)
    area = uniform_union_area(
        ptr, idx, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, LENGTH_TOL * env.diameter, origin[0], origin[1]
    )
    return area / env.area


def local_step_gain(env: Environment, view: LocalView, target, unlimited: bool = False) -> float:
    """ΔH_i: the change of H when robot i alone moves to ``target`` and its neighbours stay put.

    ΔH_i = H({i} ∪ N_i) at ``target`` − H({i} ∪ N_i) now, with N_i the robots of
    B_c^i (eq. 12) whose discs can meet C_i at either position; it equals
    |C_i(new) \\ ∪_j C_j| − |C_i(old) \\ ∪_j C_j| (φ-weighted), since the union of
    the others does not change.  Exact: circles enter as arcs (Green's theorem).
    ``target`` must lie in A; its visibility polygon is computed from the map.

    Examples
    --------
    >>> from controllers.base import local_view
    >>> env = Environment([(0, 0), (8, 0), (8, 4), (0, 4)])
    >>> view = local_view(env, [(2.5, 2.0), (3.5, 2.0)], [1.0, 1.0], 0)
    >>> lens = 2 * math.acos(0.5) - math.sqrt(0.75)  # the overlap of two unit discs 1 apart
    >>> gain = local_step_gain(env, view, (1.5, 2.0))  # moving 1 away frees the lens
    >>> abs(gain * env.area - lens) < 1e-12
    True
    """
    target = np.asarray(env.check_inside(target, f"robot {view.index}: step target"), float)
    reach = float(np.hypot(*(target - view.position)))
    pos, rads, vis, me = _step_members(view, reach, unlimited)
    old = _union(env, pos, rads, vis, view.density, view.position)
    pos[me] = target
    vis = list(vis)
    vis[me] = visibility(env, target)
    new = _union(env, pos, rads, vis, view.density, view.position)
    return new - old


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
        scaling u by a positive factor keeps dH/dt ≥ 0 (eq. 32).  ``inf``: no cap.
    unlimited : bool
        Treat every sensor as unlimited: eq. (34), the Lu et al. (2011) case.
    line_search : bool
        Check the sampled step before taking it (see the module notes): if
        robot i's exact local objective :func:`local_step_gain` falls over the
        step x_i → x_i + period·u_i (neighbours held fixed), halve u_i, up to
        ``max_halvings`` times, then return 0.  Needs ``env`` and the view's
        ``period``.  Off by default, and then u_i is exactly the plain law's.
    max_halvings : int
        The most halvings of the line search (the shortest step tried is
        period·|u_i| / 2**max_halvings).
    slide : bool
        When even the shortest step along u_i lowers H_i, robot i sits on a
        kink of H; then try, with the same halvings, the part of ∂H/∂x_i
        tangent to the kink (normal to the jump of the gradient across it),
        which is how the continuous flow slides along a kink, before giving up.
    env : Environment or None
        The map of A; used only by the line search, to compute the visibility
        polygon at the end of a candidate step and to stop that step on ∂A.

    Examples
    --------
    >>> from controllers.base import local_views
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> views = local_views(env, [(0.3, 1.0), (1.7, 1.0)], [0.5, 0.5])
    >>> law = VisibilityPowerController()
    >>> u0 = law(views[0])
    >>> bool(u0[0] > 0), bool(abs(u0[1]) < 1e-12)  # pushed away from the wall x = 0
    (True, True)

    With the line search the map and the control period are needed:

    >>> checked = VisibilityPowerController(line_search=True, env=env)
    >>> views = local_views(env, [(0.3, 1.0), (1.7, 1.0)], [0.5, 0.5], period=0.05)
    >>> bool(np.array_equal(checked(views[0]), law(views[0])))  # far from any kink: no halving
    True
    """

    gain: float = 1.0
    max_speed: float = math.inf
    max_turn_rate: float = DEFAULT_TURN_RATE
    unlimited: bool = False
    line_search: bool = False
    max_halvings: int = 8
    slide: bool = True
    env: Environment | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        name = type(self).__name__
        check_gains(name, self.gain, self.max_speed)
        if not self.max_turn_rate > 0:
            raise InvalidParameter(name, "max_turn_rate", f"must be positive, got {self.max_turn_rate!r}")
        for key in ("line_search", "slide"):
            if not isinstance(getattr(self, key), bool):
                raise InvalidParameter(name, key, f"must be true or false, got {getattr(self, key)!r}")
        if isinstance(self.max_halvings, bool) or not isinstance(self.max_halvings, int):
            raise InvalidParameter(name, "max_halvings", f"must be a whole number, got {self.max_halvings!r}")
        if not 0 <= self.max_halvings <= 60:
            # 2**-60 of a step is below the round-off of any position
            raise InvalidParameter(
                name, "max_halvings", f"must be between 0 and 60, got {self.max_halvings!r}"
            )
        if self.env is not None and not isinstance(self.env, Environment):
            raise InvalidParameter(
                name,
                "env",
                f"must be a sim.geometry.environment.Environment or None, got {type(self.env).__name__}",
            )

    def __call__(self, view: LocalView) -> np.ndarray:
        g, reach = self._gradient(view)
        u = self._command(view, g, reach)
        if not self.line_search:
            return u
        return self._checked(view, g, reach, u)

    def _gradient(self, view: LocalView):
        """(the covered area's gradient, the gain's operand; distance to the nearest reflex vertex robot i sees)."""
        if view.density is None:
            return _uniform_gradient_and_reach(view, self.unlimited)
        return covered_area_gradient(view, local_gradient(view, self.unlimited)), _reflex_distance(view)

    def _command(self, view: LocalView, g: np.ndarray, reach: float) -> np.ndarray:
        """The direction g projected on ∂A (eqs. 30-31), scaled by the gain, then speed-limited."""
        u = project_at_boundary(view, g)
        return limit_speed(u, self.gain, min(self.max_speed, self.max_turn_rate * reach))

    def _checked(self, view: LocalView, g: np.ndarray, reach: float, u: np.ndarray) -> np.ndarray:
        """The line search: u, a shortened u, the slide along a kink, or 0 (module notes)."""
        env = self.env
        if env is None:
            raise InvalidParameter(
                f"robot {view.index}: VisibilityPowerController(line_search=True) has no map: pass env=..."
            )
        if view.period is None:
            raise InvalidParameter(
                f"robot {view.index}: VisibilityPowerController(line_search=True) needs the control period, "
                "but the local view has period=None (build it with local_view(..., period=dt))"
            )
        if view.area != env.area:
            raise InvalidParameter(
                f"robot {view.index}: the line search's map {env.name!r} has area {env.area!r}, "
                f"but the local view says |A| = {view.area!r}: the view is of another environment"
            )
        if not np.any(u):
            return u
        found, last = self._backtrack(view, u)
        if found is not None:
            return found
        if not self.slide or last is None:
            return np.zeros(2)
        # Every step along u, down to the shortest, crossed a kink of H beyond which H falls.
        # H is continuous, so across the kink only the normal part of its gradient jumps: the
        # jump g' - g, with g' the gradient at the shortest rejected step, is normal to the kink,
        # and the part of g tangent to the kink is the direction in which the continuous flow
        # slides along it (H rising at rate g·d > 0).
        target, vis = last
        g_far, _ = self._gradient(dataclasses.replace(view, position=target, visibility=vis))
        jump = g_far - g
        size = math.hypot(*jump)
        if not size > 1e-12 * max(math.hypot(*g), math.hypot(*g_far)):
            return np.zeros(2)
        n = jump / size
        u = self._command(view, g - (g @ n) * n, reach)
        if not np.any(u):
            return u
        found, _ = self._backtrack(view, u)
        return np.zeros(2) if found is None else found

    def _backtrack(self, view: LocalView, u: np.ndarray):
        """(u / 2**k for the least k ≤ max_halvings whose step does not lower H_i, or None; last try).

        ``last`` is (target, its visibility) of the shortest step tried that moved, or None.
        """
        env = self.env
        x = view.position
        step = view.period * u
        pos, rads, vis, me = _step_members(view, float(np.hypot(*step)), self.unlimited)
        old = _union(env, pos, rads, vis, view.density, x)
        vis = list(vis)
        scale = 1.0
        last = None
        for _ in range(self.max_halvings + 1):
            # the end of the move as the kinematic world makes it: stopped where it meets ∂A
            target = clip_step(env, x, scale * step)
            if np.any(target != x):
                pos[me] = target
                vis[me] = visibility(env, target)
                if _union(env, pos, rads, vis, view.density, x) >= old:
                    return (u if scale == 1.0 else scale * u), None
                last = (target, vis[me])
            # else round-off put x + step outside A and clip_step refused to move: try a shorter step
            scale *= 0.5
        return None, last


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
