"""Baseline: the range-limited power-diagram law with Euclidean sensing discs, blind to occlusion.

Source: J. Cortés, S. Martínez, F. Bullo, "Spatially-distributed coverage
optimization and control with limited-range interactions", ESAIM: Control,
Optimisation and Calculus of Variations 11 (2005) 691-719 — the area objective
H_E(X) = ∫_{∪_i B_i ∩ A} φ and its gradient over the range-limited Voronoi
cells — in its heterogeneous power-diagram form (the range-limited power
diagram of Definition 3 with the cells clipped to B_i), which is eq. (33) of
Kantaros, Thanou & Tzes (2015) applied as if nothing ever blocked the view.
It is what a user would run without the paper.

Law
---
Cell_i = B_i ∩ A ∩ V^i_pd, the power cell of Definition 3 taken over the
robots of B_c^i only (eq. 12; a disc B_j can touch B_i only if
‖x_i − x_j‖ < r_i + r_j ≤ r_i + R_max, so this is exact), and

    u_i = gain · ∫_{∂Cell_i ∩ ∂B_i} φ(q) n_o(q) dq,       (eq. 33 form)

projected onto ∂A for a robot on the boundary (eqs. 30-31, as the paper's law,
so that no law pushes a robot out of A) and followed by the direction-keeping
speed limit.  Units are those of the paper's law: H_E is a fraction of A (the
uniform density is φ = 1/|A|), and the gain (1/s) multiplies |A| · ∂H_E/∂x_i,
the gradient of the covered area
(:func:`controllers.base.covered_area_gradient`).  On the circle ∂B_i the power
distance of i is 0, so a point of it is in i's power cell iff it lies outside
every other (open) disc B_j: the arcs are the parts of the circle that lie in A
and in no other disc, found exactly (circle-segment and circle-circle
intersections, each piece classified at its midpoint).  For uniform φ the
integral is closed-form, ∫ (cos θ, sin θ) r dθ; otherwise Gauss-Legendre
quadrature on each arc.  Of two coincident robots with equal radii (the set S
of eq. 13) the lower index keeps the common circle, so the pair is counted
once, as in Lemma 3.

What of A it uses
-----------------
A Euclidean disc ignores walls, so the arcs of B_i that pass behind a wall,
out of sight, still count: the law clips with A's full polygon within B_i, not
with the robot's visibility polygon.  It therefore needs a map of A (the
``env`` field): every edge of ∂A within distance r_i of x_i, including the
parts it cannot see.  In a non-convex A the "cell" may hence contain points of
another room; that is the baseline's model, not a bug.  Of the visibility
data of the local view it uses only the two walls meeting at x_i when the
robot is on ∂A (the projection of eqs. 30-31).  Its coverage is still scored by the true,
visibility-limited H (``sim.geometry.union.coverage``) by whoever runs it.

In a convex A (VP_i = A, no frontiers) this law equals the paper's law
(Remark 3, eq. 33); ``tests/controllers/test_baselines.py`` checks that, and checks the
law against central finite differences of |∪ B_i ∩ A|.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from controllers.base import (
    LocalView,
    check_map_law,
    covered_area_gradient,
    limit_speed,
    project_at_boundary,
    require_map,
    validate_robots,
)
from sim.geometry.arcs import arc_density_integrals, circle_circle_angles, circle_segment_angles
from sim.geometry.constants import TWO_PI
from sim.geometry.environment import Environment
from sim.geometry.union import effective_radii

__all__ = ["EuclideanPowerController", "euclidean_arcs", "euclidean_gradient"]


def euclidean_arcs(env: Environment, center, radius: float, others, other_radii, covers_ties=None):
    """The arcs of ∂B(center, radius) that lie in A and in no other open disc.

    Parameters
    ----------
    env : Environment
    center : array_like, shape (2,)
    radius : float
    others, other_radii : array_like, shapes (k, 2) and (k,)
        The other discs.
    covers_ties : array_like of bool, shape (k,), optional
        For an other disc identical to this one, whether it takes the common
        circle (then this disc gets nothing there).

    Returns
    -------
    lo, hi : ndarray
        Angle intervals [lo, hi] (radians about ``center``).

    Examples
    --------
    A unit disc centred on a wall of a square keeps the half circle inside:

    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> lo, hi = euclidean_arcs(env, (0.0, 2.0), 1.0, np.empty((0, 2)), [])
    >>> np.round((hi - lo) / np.pi, 12).tolist()
    [1.0]
    """
    c = np.asarray(center, dtype=float)
    C = np.asarray(others, dtype=float).reshape(-1, 2)
    R = np.asarray(other_radii, dtype=float).reshape(-1)
    ties = np.zeros(len(C), dtype=bool) if covers_ties is None else np.asarray(covers_ties, dtype=bool)
    d = np.hypot(*(C - c).T) if len(C) else np.empty(0)
    # Discs whose circle crosses this one, contain part of it, or coincide with it (tie rule below).
    near = ((d < radius + R) & (d + R > radius)) | ((d == 0.0) & (R == radius))
    C, R, d, ties = C[near], R[near], d[near], ties[near]
    edges = env.edges
    a, b = edges[:, 0], edges[:, 1]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", c - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    closest = np.hypot(*(a + t[:, None] * ab - c).T)
    farthest = np.maximum(np.hypot(*(a - c).T), np.hypot(*(b - c).T))
    crossing = (closest <= radius) & (farthest >= radius)
    ang = np.concatenate(
        [circle_segment_angles(c, radius, edges[crossing]), circle_circle_angles(c, radius, C, R)]
    )
    if len(ang) == 0:
        lo, hi = np.array([0.0]), np.array([TWO_PI])
    else:
        u = np.unique(ang)
        lo, hi = u, np.append(u[1:], u[0] + TWO_PI)
    mid = 0.5 * (lo + hi)
    mx = c[0] + radius * np.cos(mid)
    my = c[1] + radius * np.sin(mid)
    keep = shapely.contains_xy(env.polygon, mx, my)
    for cj, rj, tie, dj in zip(C, R, ties, d, strict=True):
        if dj == 0.0 and rj == radius:
            # An identical disc covers the whole circle iff it wins the tie; round-off must not decide.
            if tie:
                keep[:] = False
            continue
        keep &= ~(np.hypot(mx - cj[0], my - cj[1]) < rj)
    return lo[keep], hi[keep]


def _arc_gradient(env, center, radius, others, other_radii, ties, density, area) -> np.ndarray:
    lo, hi = euclidean_arcs(env, center, radius, others, other_radii, ties)
    if len(lo) == 0:
        return np.zeros(2)
    vec, _ = arc_density_integrals(density, center, radius, lo, hi)
    # Uniform density is φ = 1/|A|, as for H (eq. 2) and the paper's law.
    return vec.sum(axis=0) / area if density is None else vec.sum(axis=0)


def euclidean_gradient(env: Environment, positions, radii, density=None) -> np.ndarray:
    """∂H_E/∂x_i = ∫_{∂Cell_i ∩ ∂B_i} φ n_o dq for every robot, H_E = ∫_{∪ B_i ∩ A} φ.

    Like H (eq. 2) in ``sim.geometry.union``, H_E is a fraction of A: the uniform
    density (``density=None``) is φ = 1/|A|; otherwise ``density`` is a
    normalised ``sim.geometry.densities.Density``.  ``radii`` may contain ``inf`` (an
    unlimited disc has no circle inside A and covers everything, so every
    gradient is then zero).

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> g = euclidean_gradient(env, [(0.5, 2.0), (3.5, 2.0)], [1.0, 1.0])
    >>> (np.round(g * env.area, 12) + 0.0).tolist()  # ∫ n_o over the half circle inside: (±√3, 0)
    [[1.732050807569, 0.0], [-1.732050807569, 0.0]]
    """
    x, r = validate_robots(env, positions, radii)
    r = effective_radii(env, r)  # R_∞ > diam(A): no arc of an unlimited disc lies in A
    out = np.zeros((len(x), 2))
    for i in range(len(x)):
        others = np.delete(np.arange(len(x)), i)
        ties = others < i
        out[i] = _arc_gradient(env, x[i], r[i], x[others], r[others], ties, density, env.area)
    return out


@dataclass(frozen=True)
class EuclideanPowerController:
    """Cortés-Martínez-Bullo (2005) coverage law with heterogeneous power cells and Euclidean discs.

    ``u_i = limit(gain · proj(|A| ∫_{∂Cell_i ∩ ∂B_i} φ n_o dq), max_speed)``, see the module docstring;
    proj is the projection onto ∂A of eqs. (30-31) for a robot on the boundary.

    Parameters
    ----------
    gain : float
        Positive finite gain (1/s) on the gradient of the covered area |A| · ∂H_E/∂x_i.
    max_speed : float
        Positive speed limit (length units per second); ``inf``, the default, for none.
    env : Environment
        The map of A the law assumes (it clips B_i with A's polygon, including
        walls the robot cannot see).  Required when the controller is called.

    Examples
    --------
    >>> from controllers.base import local_views
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> law = EuclideanPowerController(env=env)
    >>> views = local_views(env, [(0.5, 2.0), (3.5, 2.0)], [1.0, 1.0])
    >>> (np.round(law(views[0]), 12) + 0.0).tolist()  # gain 1/s times ∫ n_o over the half circle
    [1.732050807569, 0.0]
    """

    gain: float = 1.0
    max_speed: float = math.inf
    env: Environment | None = None

    def __post_init__(self):
        check_map_law(self)

    def gradient(self, view: LocalView) -> np.ndarray:
        """∂H_E/∂x_i = ∫_{∂Cell_i ∩ ∂B_i} φ n_o dq from robot i's local view (H_E a fraction; before scaling)."""
        env = require_map(self, view)
        if math.isinf(view.radius) or view.radius >= view.r_inf:
            return np.zeros(2)
        ids = np.asarray(view.neighbour_ids, dtype=int)
        ties = ids < view.index
        return _arc_gradient(
            env,
            view.position,
            view.radius,
            view.neighbour_positions,
            view.neighbour_radii,
            ties,
            view.density,
            view.area,
        )

    def __call__(self, view: LocalView) -> np.ndarray:
        g = covered_area_gradient(view, self.gradient(view))
        return limit_speed(project_at_boundary(view, g), self.gain, self.max_speed)
