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
from sim.coverage import Density, Exposed, exposed_boundary
from sim.environment import Environment
from sim.visibility import FRONTIER, ArcRegion, clip_rings_to_disc

__all__ = [
    "VisibilityPowerController",
    "arc_term",
    "frontier_term",
    "gradient",
    "local_gradient",
    "project_at_boundary",
]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def _own_disc(view: LocalView, radius: float) -> ArcRegion:
    vis = view.visibility
    return clip_rings_to_disc([vis.vertices], [vis.labels], vis.point, radius)


def _exposed(view: LocalView, unlimited: bool = False) -> Exposed:
    r_i = view.r_inf if unlimited else view.radius
    radii = np.full(len(view.neighbour_radii), view.r_inf) if unlimited else view.neighbour_radii
    d = np.hypot(*(view.neighbour_positions - view.position).T) if len(radii) else np.empty(0)
    lower, higher = [], []
    for j, dj, rj, vj in zip(view.neighbour_ids, d, radii, view.neighbour_visibility, strict=True):
        if dj < r_i + rj:
            (lower if j < view.index else higher).append((vj, float(rj)))
    return exposed_boundary(_own_disc(view, r_i), lower, higher, 0.5 * view.r_inf)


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


def _reflex_of(pieces: np.ndarray, view: LocalView) -> np.ndarray:
    """p_r of each exposed frontier piece: the VP frontier it lies on, nearest end to x_i."""
    fr = view.visibility.frontiers
    A = np.array([f.a for f in fr])
    B = np.array([f.b for f in fr])
    R = np.array([f.reflex for f in fr])
    mid = pieces.mean(axis=1)
    d = B - A
    L2 = np.einsum("ij,ij->i", d, d)
    # distance of each midpoint to each frontier segment
    t = np.clip(((mid[:, None, :] - A[None]) * d[None]).sum(-1) / L2[None], 0.0, 1.0)
    gap = np.hypot(*(A[None] + t[..., None] * d[None] - mid[:, None, :]).transpose(2, 0, 1))
    return R[np.argmin(gap, axis=1)]


def frontier_term(ex: Exposed, view: LocalView, density: Density | None, area: float) -> np.ndarray:
    """Σ_l −n_o/‖p_r − x_i‖ ∫ φ(p_r + δ n_p) δ dδ over the pieces P_i (eq. 28)."""
    pieces = ex.segments[ex.labels == FRONTIER]
    if len(pieces) == 0:
        return np.zeros(2)
    x = view.position
    pr = _reflex_of(pieces, view)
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


def local_gradient(view: LocalView, unlimited: bool = False) -> np.ndarray:
    """∂H/∂x_i (eq. 29) from robot i's local view alone.

    With ``unlimited=True`` every radius is treated as infinite, which is the law
    of eq. (34) (Lu et al. 2011 sensors): then no arc lies inside A.
    """
    ex = _exposed(view, unlimited)
    return arc_term(ex, view.density, view.area) + frontier_term(ex, view, view.density, view.area)


def _boundary_directions(view: LocalView):
    """Unit directions (t_out, t_in) of ∂A leaving x_i, if x_i is on ∂A (else None).

    Read from the wall pieces of VP_i through x_i: A lies counter-clockwise
    from t_out to t_in.
    """
    vis = view.visibility
    v = vis.vertices
    w = np.roll(v, -1, axis=0)
    x = view.position
    d = w - v
    L2 = np.einsum("ij,ij->i", d, d)
    t = np.clip(np.einsum("ij,ij->i", x - v, d) / L2, 0.0, 1.0)
    gap = np.hypot(*(v + t[:, None] * d - x).T)
    # 1e-12 of the sensing scale: the tolerance the sweep itself uses for "on ∂A"
    on = np.flatnonzero((gap <= 1e-12 * view.r_inf) & (vis.labels >= 0))
    if len(on) == 0:
        return None
    t_out = t_in = None
    for k in on:
        dk = d[k] / math.sqrt(L2[k])
        if 0.0 < t[k] < 1.0:
            return dk, -dk
        if t[k] == 0.0:
            t_out = dk
        else:
            t_in = -dk
    if t_out is None or t_in is None:
        return None
    return t_out, t_in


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
    dirs = _boundary_directions(view)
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
    unlimited: bool = False

    def __post_init__(self):
        if not (self.gain > 0 and math.isfinite(self.gain)):
            raise ValueError(f"gain must be a positive number, got {self.gain!r}")
        if not self.max_speed > 0:
            raise ValueError(f"max_speed must be positive, got {self.max_speed!r}")

    def __call__(self, view: LocalView) -> np.ndarray:
        g = local_gradient(view, self.unlimited)
        return limit_speed(project_at_boundary(view, g), self.gain, self.max_speed)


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
