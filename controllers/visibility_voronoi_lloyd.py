"""Baseline: Lloyd's algorithm on the visibility-based Voronoi diagram (Lu, Choi & Wang 2011), after Kantaros et al.'s description.

Source: B. Lu, J. Choi, Y. Wang, the visibility-based Voronoi diagram and a
Lloyd-type coverage algorithm for robots with omnidirectional visibility
sensors of unlimited range, implemented after Kantaros et al.'s description
of it (their Sec. 1: "the visibility-based Voronoi diagram is introduced and
an algorithm based on Lloyd's one is implemented for a team of robots with
unlimited range, omnidirectional visibility-based sensors"; their Remark 1:
disconnected components of the cells are "discarded as in Lu et al. (2011)"),
since Lu, Choi & Wang's own text was not available to us.  The law below is
built from those two statements, and the choices they leave open are named as
ours: it is not checked against Lu, Choi & Wang's own text.

The cell
--------
Robot i's visibility-based Voronoi cell is the set of points it sees that are
closer to it than to every other robot that sees them:

    V_i = {q ∈ VP_i : ‖q − x_i‖ ≤ ‖q − x_j‖ for every j ≠ i with q ∈ VP_j},

which is the paper's Definition 4 (eq. 8) with equal radii (the Laguerre
distance (7) becomes the Euclidean one) and unlimited range (VP_i, not the
visibility disc).  The cells tile ∪_i VP_i (the argument of Lemma 1).  A cell
need not be connected: a point q ∈ VP_i beyond a region that robot j sees and
claims, but hidden from j, is i's again (Remark 1, Fig. 5).  Robot i keeps
only V_i⁰, the connected component of V_i that contains x_i (x_i ∈ V_i, at
distance 0 from itself); the others are discarded.  It is computed exactly,
with polygons: V_i = VP_i \\ ∪_j (VP_j ∩ {q : ‖q − x_j‖ < ‖q − x_i‖}).

The law
-------
With c_i the φ-weighted centroid of V_i⁰, the target is p_i = c_i if c_i lies
in V_i⁰, otherwise the point of V_i⁰ nearest to c_i (our choice: a non-convex
component may have its centroid in a wall's shadow or in a wall; p_i ∈ V_i⁰ ⊂
VP_i, so the segment x_i → p_i lies in A).  Then

    u_i = gain · (p_i − x_i),   projected on ∂A (eqs. 30-31) and speed-limited,

the continuous-time Lloyd law (gain in 1/s: the fraction of the way to the
target closed per second).  Stopping: u_i = 0 once ‖p_i − x_i‖ ≤
``stop_distance``, so a robot at its (projected) centroid stands still instead
of dithering about it; by default :data:`STOP_FRACTION` · diam(A), read from the
view's R_∞ = 2 diam(A), so the law carries no length.  For the uniform density c_i is the polygon's centroid;
for another φ it is ∫ q φ / ∫ φ over a constrained Delaunay triangulation of
V_i⁰, with a 7-point degree-5 rule per triangle.

What it uses
------------
Local data only: its own visibility polygon VP_i and the positions and
visibility polygons of the robots in its communication disc B_c^i (eq. 12).
With unlimited sensors (the model of Lu et al., as Kantaros et al. describe
it) B_c^i holds every robot.
Radii play no part in the cell: every sensor is treated as unlimited, which
is this law's model; run with finite radii, the robot knows only the robots of
B_c^i, and its coverage is still scored by the true, range-limited H by
whoever runs it.  No map is needed.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.ops import nearest_points

from controllers.base import LocalView, check_gains, check_view, limit_speed, project_at_boundary
from sim.errors import InvalidParameter
from sim.geometry.union import Density

__all__ = [
    "STOP_FRACTION",
    "VisibilityVoronoiLloydController",
    "centroid_target",
    "voronoi_cell",
    "voronoi_component",
]

STOP_FRACTION = 2.5e-4
"""Times diam(A): the default ``stop_distance``; on the study-5 map (diam 3.91) it is 9.8e-4, close
to the absolute 1e-3 the bundled sweeps keep."""

# Strang-Fix / Dunavant 7-point rule, exact for degree 5 on a triangle (barycentric a, b, c; weight).
_A1, _B1 = 0.059715871789770, 0.470142064105115
_A2, _B2 = 0.797426985353087, 0.101286507323456
_W0, _W1, _W2 = 0.225, 0.132394152788506, 0.125939180544827
_TRI_RULE = np.array(
    [
        [1 / 3, 1 / 3, 1 / 3, _W0],
        [_A1, _B1, _B1, _W1],
        [_B1, _A1, _B1, _W1],
        [_B1, _B1, _A1, _W1],
        [_A2, _B2, _B2, _W2],
        [_B2, _A2, _B2, _W2],
        [_B2, _B2, _A2, _W2],
    ]
)


def _closer_half_plane(xi: np.ndarray, xj: np.ndarray, size: float) -> Polygon:
    """{q : ‖q − x_j‖ < ‖q − x_i‖} within a square of half-side ``size`` about the midpoint (a polygon)."""
    m = 0.5 * (xi + xj)
    d = xj - xi
    n = d / math.hypot(*d)
    t = np.array([-n[1], n[0]])
    return Polygon([m + size * t, m + size * t + 2 * size * n, m - size * t + 2 * size * n, m - size * t])


def voronoi_cell(view: LocalView):
    """V_i of robot ``view.index`` (module notes) as a shapely geometry, possibly in several parts."""
    xi = np.asarray(view.position, float)
    own = view.visibility.polygon
    x0, y0, x1, y1 = own.bounds
    size = 2.0 * math.hypot(x1 - x0, y1 - y0) + 2.0 * float(np.abs(xi).max()) + 1.0
    lost = []
    for xj, vis_j in zip(view.neighbour_positions, view.neighbour_visibility, strict=True):
        xj = np.asarray(xj, float)
        if not np.any(xj != xi):
            continue  # a coincident robot claims no point strictly closer to it
        vp_j = vis_j.polygon
        if not vp_j.intersects(own):
            continue
        lost.append(vp_j.intersection(_closer_half_plane(xi, xj, size)))
    if not lost:
        return own
    return own.difference(shapely.union_all(lost))


def voronoi_component(view: LocalView):
    """V_i⁰: the connected part of V_i that contains x_i (the nearest part if round-off puts x_i outside)."""
    cell = voronoi_cell(view)
    parts = [g for g in shapely.get_parts(cell) if isinstance(g, Polygon) and g.area > 0]
    if not parts:
        return None
    p = shapely.Point(view.position)
    return min(parts, key=lambda g: g.distance(p))


def _weighted_centroid(poly: Polygon, density: Density) -> np.ndarray:
    """∫ q φ / ∫ φ over ``poly``: constrained Delaunay triangles, a 7-point degree-5 rule on each."""
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(poly))
    corners = np.array([np.asarray(t.exterior.coords)[:3] for t in tris])  # (m, 3, 2)
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    q = np.einsum("kb,mbd->mkd", _TRI_RULE[:, :3], corners)  # (m, 7, 2)
    w = area[:, None] * _TRI_RULE[None, :, 3] * density(q[..., 0], q[..., 1])
    mass = w.sum()
    if not mass > 0:
        return np.asarray(poly.centroid.coords[0])
    return np.einsum("mk,mkd->d", w, q) / mass


def centroid_target(view: LocalView) -> np.ndarray | None:
    """p_i: the φ-centroid of V_i⁰, or the point of V_i⁰ nearest to it when it lies outside; None if V_i⁰ is empty."""
    comp = voronoi_component(view)
    if comp is None:
        return None
    c = (
        np.asarray(comp.centroid.coords[0])
        if view.density is None
        else _weighted_centroid(comp, view.density)
    )
    point = shapely.Point(c)
    if comp.covers(point):
        return c
    return np.asarray(nearest_points(comp, point)[0].coords[0])


@dataclass(frozen=True)
class VisibilityVoronoiLloydController:
    """Lu-Choi-Wang (2011) Lloyd law on the visibility-based Voronoi diagram, after Kantaros et al.'s description of it (see the module notes).

    Parameters
    ----------
    gain : float
        u_i = gain · (p_i − x_i) before the speed limit, in 1/s.
    max_speed : float
        The speed limit (length units per second); a faster command is scaled
        down, keeping its direction.  ``inf``, the default, for none.
    stop_distance : float or None
        A robot within this distance of its target p_i stands still (a length
        of A); ``None``, the default, is :data:`STOP_FRACTION` · diam(A).

    Examples
    --------
    Two robots in an L, one in each arm: robot 0 keeps the lower arm except the
    triangle (0, 0), (1, 1), (0, 1) that robot 1 sees and is closer to, a
    quadrilateral of area 3/2 whose centroid is (11/9, 4/9).

    >>> from controllers.base import local_views
    >>> from sim.geometry.environment import Environment
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> views = local_views(env, [(1.5, 0.5), (0.5, 1.5)], [math.inf, math.inf])
    >>> law = VisibilityVoronoiLloydController(gain=1.0, max_speed=10.0)
    >>> round(voronoi_cell(views[0]).area, 12)
    1.5
    >>> np.round(centroid_target(views[0]), 6).tolist()
    [1.222222, 0.444444]
    >>> np.round(law(views[0]), 6).tolist()
    [-0.277778, -0.055556]
    """

    gain: float = 1.0
    max_speed: float = math.inf
    stop_distance: float | None = None

    def __post_init__(self):
        name = type(self).__name__
        check_gains(name, self.gain, self.max_speed)
        s = self.stop_distance
        if s is not None and (
            isinstance(s, bool) or not isinstance(s, numbers.Real) or not (math.isfinite(s) and s >= 0)
        ):
            raise InvalidParameter(name, "stop_distance", f"must be a finite number >= 0 or None, got {s!r}")

    def direction(self, view: LocalView) -> np.ndarray:
        """p_i − x_i (before the stop rule, projection, gain and limit); zero if V_i⁰ is empty."""
        x = check_view(type(self).__name__, view)
        target = centroid_target(view)
        return np.zeros(2) if target is None else target - x

    def __call__(self, view: LocalView) -> np.ndarray:
        d = self.direction(view)
        stop = STOP_FRACTION * 0.5 * view.r_inf if self.stop_distance is None else self.stop_distance
        if math.hypot(*d) <= stop:
            return np.zeros(2)
        return limit_speed(project_at_boundary(view, d), self.gain, self.max_speed)
