"""Baseline: the geodesic power-diagram law with geodesic-disc sensing.

Source: M. Thanou, Y. Stergiopoulos, A. Tzes, "Distributed coverage using
geodesic metric for non-convex environments", IEEE ICRA 2013, and its
extension to heterogeneous sensing radii with the geodesic power diagram
(Thanou, Stergiopoulos & Tzes 2013a in the paper's references), the law the
paper compares against in simulation study 3 (Figs. 13-14).

Sensing model and objective
---------------------------
Robot i senses its geodesic disc GD_i = {q ∈ A : g(x_i, q) ≤ r_i}, g the
shortest-path distance inside A.  The objective is H_g(X) = ∫_{∪ GD_i} φ, and
space is split by the range-limited geodesic power diagram
(cell_i = {q ∈ GD_i : g_i(q)² − r_i² ≤ g_j(q)² − r_j²}).  A visibility disc
is a subset of the geodesic one, so H_g ≥ H (eq. 2); a world scores this law
by the true H like every other and can report H_g next to it
(``sim.geometry.geodesic.geodesic_coverage``).

Law
---
``u_i = limit(gain · proj(|A| · ∂H_g/∂x_i), max_speed)`` — the gain (1/s) on the
gradient of the covered area, as for every law
(:func:`controllers.base.covered_area_gradient`), proj the projection onto
∂A of eqs. (30-31) for a robot on the boundary — with the gradient (G) derived in
``sim.geometry.geodesic``: the arcs of ∂GD_i on the boundary of the union (i.e. in i's
geodesic power cell), the arc about x_i weighted by its outward normal as in
eq. (22)/(33), and the arc about each reflex vertex s weighted by the unit
vector from x_i to the first vertex of its shortest path to s.  The closed
form of the law in Thanou et al. (2013a) was not available to us; (G) is the
exact gradient of their objective over their cells, derived with the Leibniz
argument of eqs. (18)-(21), and is checked against finite differences of the
exact H_g in ``tests/geometry/test_geodesic.py``.

What of A it uses
-----------------
Geodesic distances need a map: the law holds the environment (``env`` field)
and uses its reflex vertices and their visibility polygons (the reflex-vertex
visibility graph, computed once per map) and the visibility polygons of x_i
and of the neighbours (from the local view).  Only robots j with
‖x_i − x_j‖ < r_i + r_j can have a geodesic disc meeting GD_i (g ≥ Euclidean
distance), all of them inside B_c^i (eq. 12), so the law is local.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import (
    LocalView,
    check_map_law,
    check_reversal,
    covered_area_gradient,
    limit_speed,
    project_at_boundary,
    require_map,
    slide_on_reversal,
)
from sim.geometry.environment import Environment
from sim.geometry.geodesic import (
    gradient_from_arcs,
    robot_sources,
    union_boundary_arcs,
    unlimited_geodesic_radius,
)

__all__ = ["GeodesicPowerController"]


@dataclass(frozen=True)
class GeodesicPowerController:
    """Thanou-Stergiopoulos-Tzes (2013a) geodesic power-diagram coverage law.

    Parameters
    ----------
    gain : float
        Positive gain (1/s) on the gradient of the covered area |A| · ∂H_g/∂x_i.
    max_speed : float
        Positive speed limit (length units per second), the direction kept; ``inf``, the default, for none.
    env : Environment
        The map of A (geodesic distances need it).  Required when called.
    reversal : str
        How the sampled law meets a kink of H_g, as the paper's law does
        (:class:`controllers.visibility_power.VisibilityPowerController`): ``"slide"``
        (:func:`controllers.base.slide_on_reversal`) or ``"hold"``.

    Examples
    --------
    >>> from controllers.base import local_views
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> law = GeodesicPowerController(env=env)
    >>> views = local_views(env, [(0.5, 2.0), (3.5, 2.0)], [1.0, 1.0])
    >>> (np.round(law(views[0]), 12) + 0.0).tolist()  # convex room: the Euclidean law
    [1.732050807569, 0.0]
    """

    gain: float = 1.0
    max_speed: float = math.inf
    env: Environment | None = None
    reversal: str = "slide"

    def __post_init__(self):
        check_map_law(self)
        check_reversal(type(self).__name__, self.reversal)

    def gradient(self, view: LocalView) -> np.ndarray:
        """∂H_g/∂x_i from robot i's local view, by (G) of ``sim.geometry.geodesic`` (H_g a fraction of A)."""
        env = require_map(self, view)
        big = unlimited_geodesic_radius(env)

        def geo_radius(r):
            # The view stands R_∞ in for an unlimited sensor; geodesically that needs a longer radius.
            return big if (math.isinf(r) or r >= view.r_inf) else float(r)

        ri = geo_radius(view.radius)
        robots = [(view.index, view.position, ri, view.visibility)]
        for j, p, r, vis in zip(
            view.neighbour_ids,
            view.neighbour_positions,
            view.neighbour_radii,
            view.neighbour_visibility,
            strict=True,
        ):
            rj = geo_radius(r)
            if math.hypot(*(np.asarray(p) - view.position)) < ri + rj:
                robots.append((int(j), np.asarray(p, dtype=float), rj, vis))
        robots.sort(key=lambda t: t[0])  # list order breaks ties between identical discs, as globally
        src = []
        for j, p, r, vis in robots:
            src.extend(robot_sources(env, j, p, r, vis))
        own = [k for k, s in enumerate(src) if s.robot == view.index]
        return gradient_from_arcs(src, own, union_boundary_arcs(src, own), view.density, view.area)

    def __call__(self, view: LocalView) -> np.ndarray:
        g = covered_area_gradient(view, self.gradient(view))
        u = limit_speed(project_at_boundary(view, g), self.gain, self.max_speed)
        return slide_on_reversal(u, view.last_command) if self.reversal == "slide" else u
