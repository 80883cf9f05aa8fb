"""The paper's distributed coverage law: gradient ascent on H (Theorem 1, eqs. 17, 29-34).

∂H/∂x_i (eq. 29) has two terms:

* the arc term (eq. 22), ∫ φ n_o over ∂V_i ∩ ∂B_i, in closed form for the
  uniform density (r ∫ (cos θ, sin θ) dθ) and by Gauss–Legendre quadrature otherwise;
* the frontier term (eq. 28), −n_o / ‖p_r − x_i‖ · ∫_{δmin}^{δmax} φ(p_r + δ n_p) δ dδ
  over the frontier pieces P_i (eq. 16), in closed form ((δmax² − δmin²)/2) for
  the uniform density and by Gauss–Legendre quadrature otherwise.

Both are read off the exposed boundary of robot i's visibility disc
(:func:`sim.coverage.exposed_boundary`): the arcs of ∂C_i and the frontier
pieces of ∂C_i that no other disc covers.  These are exactly ∂V_i ∩ ∂B_i and
P_i: a point of circle i is in the closure of V_i iff no power-closer robot
sees it, and on circle i "power-closer" means "inside B_j"; a frontier piece of
V_i is shared with ∂V_j iff the space beyond it is seen by some j within range.
(``tests/test_gradient.py`` checks this equality against the cells.)

What of A the law uses (Remark 3): robot i's own visibility polygon, whose
pieces are labelled wall or frontier by its own sensing, and the visibility
polygons broadcast by the robots inside B_c^i.  On ∂A the projection of eqs.
(30-31) needs the tangent of ∂A at x_i, read from the two wall pieces of VP_i
that meet at x_i.  |A| enters only as the constant of the uniform density.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import LocalView, limit_speed, local_views
from sim import _kernels
from sim.coverage import Density, Exposed, exposed_boundary, pack
from sim.environment import Environment
from sim.visibility import FRONTIER

__all__ = [
    "VisibilityPowerController",
    "arc_term",
    "frontier_term",
    "gradient",
    "local_gradient",
    "project_at_boundary",
]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def _packed(view: LocalView, unlimited: bool = False):
    """Robot i and the neighbours overlapping B_i, packed in index order; returns (packed, me, nbs).

    Index order matters: ties on shared boundary pieces go to the lower index, as in H.
    """
    r_i = view.r_inf if unlimited else view.radius
    n = len(view.neighbour_ids)
    radii = np.full(n, view.r_inf) if unlimited else view.neighbour_radii
    vis, rads = [], []
    me = -1
    if n:
        d = np.hypot(
            view.neighbour_positions[:, 0] - view.position[0],
            view.neighbour_positions[:, 1] - view.position[1],
        )
        overlap = (d < r_i + radii).tolist()
    # neighbour_ids are ascending (they come from np.flatnonzero)
    for k, j in enumerate(view.neighbour_ids):
        if me < 0 and j > view.index:
            me = len(vis)
            vis.append(view.visibility)
            rads.append(r_i)
        if overlap[k]:
            vis.append(view.neighbour_visibility[k])
            rads.append(float(radii[k]))
    if me < 0:
        me = len(vis)
        vis.append(view.visibility)
        rads.append(r_i)
    nbs = np.array([k for k in range(len(vis)) if k != me], dtype=np.int64)
    return pack(vis, rads), me, nbs


def _exposed(view: LocalView, unlimited: bool = False) -> Exposed:
    """The exposed pieces of robot i's disc, from its own and its neighbours' visibility."""
    packed, me, nbs = _packed(view, unlimited)
    return exposed_boundary(packed, me, nbs, 0.5 * view.r_inf)


def _uniform_gradient_and_reach(view: LocalView, unlimited: bool = False):
    """(∂H/∂x_i, distance to the nearest reflex vertex of VP_i) in one compiled pass, uniform φ."""
    p, me, nbs = _packed(view, unlimited)
    gx, gy, reach = _kernels.uniform_gradient(
        me, nbs, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, 1e-9 * 0.5 * view.r_inf, view.area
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
        n = max(1, math.ceil((b - a) / (math.pi / 8)))
        e = np.linspace(a, b, n + 1)
        lo, hi = e[:-1, None], e[1:, None]
        th = (0.5 * (hi - lo) * _GL_X + 0.5 * (hi + lo)).ravel()
        w = (0.5 * (hi - lo) * _GL_W).ravel()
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
    # a right turn by less than 1e-9 rad is a round-off kink of a straight wall, not a corner
    mask = (turn < -1e-9 * size) & (d > 0)
    return float(d[mask].min()) if mask.any() else math.inf


def local_gradient(view: LocalView, unlimited: bool = False) -> np.ndarray:
    """∂H/∂x_i (eq. 29) from robot i's local view alone.

    With ``unlimited=True`` every radius is treated as infinite, which is the law
    of eq. (34) (Lu et al. 2011 sensors): then no arc lies inside A.
    """
    ex = _exposed(view, unlimited)
    return arc_term(ex, view.density, view.area) + frontier_term(ex, view, view.density, view.area)


def project_at_boundary(view: LocalView, u: np.ndarray) -> np.ndarray:
    """Eqs. (30-31): on ∂A, a direction pointing out of A is projected onto ∂A.

    At x_i on ∂A the feasible directions form the wedge between the two walls
    leaving x_i (a half-plane on an edge).  A direction inside it is kept;
    otherwise it is replaced by its projection ``(u·t) t`` on the wall
    direction t that keeps the larger part of it, which is eq. (31) with
    θ_i the angle between u and that wall, or by 0 if it points away from both.

    Examples
    --------
    >>> from controllers.base import local_view
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> view = local_view(env, [(1.0, 0.0)], [0.5], 0)
    >>> project_at_boundary(view, np.array([1.0, -1.0])).tolist()
    [1.0, 0.0]
    >>> project_at_boundary(view, np.array([1.0, 1.0])).tolist()
    [1.0, 1.0]
    """
    dirs = view.visibility.boundary
    if dirs is None or not np.any(u):
        return u
    t_out, t_in = dirs
    # the wedge from t_out counter-clockwise to t_in is the inside of A
    a_in = math.atan2(t_in[0] * t_out[1] - t_in[1] * t_out[0], t_in @ t_out)
    width = (-a_in) % (2 * math.pi)
    a_u = (-math.atan2(u[0] * t_out[1] - u[1] * t_out[0], u @ t_out)) % (2 * math.pi)
    if a_u <= width:
        return u
    best = max((max(0.0, float(u @ t)) * t for t in (t_out, t_in)), key=lambda p: float(p @ p))
    return best


@dataclass(frozen=True)
class VisibilityPowerController:
    """The paper's law u_i (eq. 17): gradient ascent on H, projected on ∂A (eqs. 30-31).

    Parameters
    ----------
    gain : float
        u_i = gain · ∂H/∂x_i before the speed limit (H is a fraction of A, so
        ∂H/∂x_i has units 1/length).
    max_speed : float
        The speed limit; a faster command is scaled down, keeping its direction.
    max_turn_rate : float
        The frontier term (eq. 28) grows like 1/‖p_r − x_i‖ and moves the robot
        around the reflex vertex p_r, turning its frontiers at |u|/‖p_r − x_i‖
        rad/s.  The speed is also capped at ``max_turn_rate · ‖p_r − x_i‖`` for
        the nearest reflex vertex the robot sees, so that a sampled controller
        (control period ~0.05 s) turns a frontier by a few milliradians per
        period and follows the monotone flow of Theorem 1 instead of hopping
        round the vertex.  Scaling u by a positive factor keeps dH/dt ≥ 0 (eq. 32).
    unlimited : bool
        Treat every sensor as unlimited: eq. (34), the Lu et al. (2011) case.

    Examples
    --------
    >>> from controllers.base import local_views
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> views = local_views(env, [(0.3, 1.0), (1.7, 1.0)], [0.5, 0.5])
    >>> law = VisibilityPowerController(gain=1.0, max_speed=1.0)
    >>> u0 = law(views[0])
    >>> bool(u0[0] > 0), bool(abs(u0[1]) < 1e-12)  # pushed away from the wall x = 0
    (True, True)
    """

    gain: float = 1.0
    max_speed: float = 0.2
    max_turn_rate: float = 0.1
    unlimited: bool = False

    def __post_init__(self):
        if not (self.gain > 0 and math.isfinite(self.gain)):
            raise ValueError(f"gain must be a positive number, got {self.gain!r}")
        if not self.max_speed > 0:
            raise ValueError(f"max_speed must be positive, got {self.max_speed!r}")
        if not self.max_turn_rate > 0:
            raise ValueError(f"max_turn_rate must be positive, got {self.max_turn_rate!r}")

    def __call__(self, view: LocalView) -> np.ndarray:
        if view.density is None:
            g, reach = _uniform_gradient_and_reach(view, self.unlimited)
        else:
            g, reach = local_gradient(view, self.unlimited), _reflex_distance(view)
        u = project_at_boundary(view, g)
        return limit_speed(u, self.gain, min(self.max_speed, self.max_turn_rate * reach))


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
