"""Geodesic distance, geodesic discs and the geodesic power diagram of Thanou, Stergiopoulos & Tzes (2013a).

This is the geometry of the baseline the paper compares against in simulation
study 3 (Figs. 13-14): robots whose sensing footprint is a *geodesic* disc
rather than the visibility disc C_i of Definition 2.

Geodesic distance
-----------------
``g(x, q)`` is the length of the shortest path from x to q in A: the infimum of
the lengths of paths in the interior of A, which may touch ∂A but never pass
through a *pinch* (a point where two rings of ∂A touch) from one wedge of A there
into another: no robot passes there, and the visibility polygon stops there too
(:mod:`~sim.geometry.geodesic.pinches`).  Such a path is a polyline whose
interior vertices are reflex vertices of ∂A (at a pinch, its wedge wider than π,
if it has one), so

    g(x, q) = min over sources s that see q of ( g(x, s) + ‖s − q‖ ),

where the sources are x itself (g = 0) and the reflex vertices.  The distances
g(x, v) to the reflex vertices come from the visibility graph of the reflex
vertices (segment-inside-A tests: shapely ``covers`` on the closed segment,
which is eq. (3)'s [x, q] ⊂ A, and no pinch crossed between wedges) and Floyd-Warshall, computed once per
environment and cached; a query point adds its own visibility edges (a
Dijkstra step over the precomputed all-pairs table).  For a robot these edges
are read off its visibility polygon VP(x), whose corners include every reflex
vertex it sees (see :func:`visible_reflex`).

Geodesic disc
-------------
The geodesic disc of radius r about x is

    GD(x, r) = { q ∈ A : g(x, q) ≤ r } = ∪_s VP(s) ∩ B(s, r − g(x, s)),

a union of ordinary visibility discs (Def. 2) of the sources s with reduced
radii ρ_s = r − g(x, s) > 0.  A reflex vertex v is kept as a source only if the
shortest path to it can bend there: the two boundary edges at v lie on one side
of the line from its predecessor on the path (the predecessor's ray continues
into A, i.e. v casts a frontier), and a path leaving v does so inside the
wedge between that ray and the nearer wall (``SourceDisc.wedge``).  Every
shortest path is taut, so the discs of the other vertices, and the parts of a
disc outside its wedge, are covered by the rest and the union is unchanged.
The VP(s) of a source at a pinch is the fan of VP in the source's wedge (a path
reaches the pinch, and leaves it, in that wedge), while a robot at a pinch has
the whole of VP there, every wedge.  The visibility disc of x is a subset of GD(x, r): the geodesic objective is
never below the visibility H (the remark on Figs. 12-13 of the paper).

Objective
---------
The coverage objective of the baseline is H_g(X) = ∫_{∪ GD_i} φ, reported, like
H of eq. (2), as a fraction of ∫_A φ.  Since ∪_i GD_i is itself a union of
visibility discs of points of A, it is computed by the exact union
(``sim.geometry.union.coverage``) of all source discs, each with its own VP:
exact arcs, no polygons.
(Consecutive source circles of one disc are internally tangent; there the
exact union's round-off grows from ~1e-16 to at most ~1e-9 of H in the
configurations tested, far below anything a plot or a comparison shows.)

Gradient (the control law of Thanou et al. 2013a, re-derived)
---------------------------------------------------------------
The geodesic power distance is g_i(q)² − r_i²; on ∂GD_i it is 0, so, exactly as
for eq. (14), a point of the circle-part of ∂GD_i belongs to i's geodesic power
cell iff it is not inside another robot's geodesic disc.  The Leibniz argument
of eqs. (18)-(21) carries over verbatim: ∂A does not move, and shared cell
boundaries cancel.  What is left is the part of ∂GD_i on the boundary of the
union.  ∂GD_i is the level set g_i(q) = r_i, made of circular arcs about the
sources s with radius ρ_s.  When x_i moves by dx, g_i(x_i, s) changes by
−e_s·dx, where e_s is the unit vector from x_i to the first vertex of the
shortest path to s (e_s is undefined for s = x_i), so the arc about s moves
outwards by e_s·dx, while an arc about x_i itself moves by n_o·dx as in eq. (22).
Hence

    ∂H_g/∂x_i = ∫_{arcs about x_i} φ n_o dq  +  Σ_{s ≠ x_i} e_s ∫_{arcs about s} φ dq,    (G)

over the arcs of ∂GD_i that lie on ∂(∪_j GD_j).  Unlike eq. (29) there is no
frontier term: the geodesic distance is continuous across a frontier, the
disc of the frontier's reflex vertex takes over there.  For uniform φ each arc
integral is closed-form (ρ(sin θ1 − sin θ0, cos θ0 − cos θ1) and ρ(θ1 − θ0));
for non-uniform φ it is Gauss-Legendre quadrature over the arc.  ``tests/geometry/test_geodesic.py``
checks (G) against central finite differences of the exact H_g.  The arcs are
found by a compiled kernel (:func:`union_boundary_arcs`): each circle is split
where it meets the boundary of any source region reaching it, and each piece
is classified at its midpoint.

The geodesic power cells themselves (needed only for drawing, Fig. 13, and for
the tessellation cost the paper mentions) have curved boundaries: the bisector
(g_i + ‖q − s‖)² − r_i² = (g_j + ‖q − s'‖)² − r_j² is a quartic curve.  They
are returned as polygons (see :func:`geodesic_cells` for their accuracy).

Modules: :mod:`~sim.geometry.geodesic.pinches` (pinches and their wedges),
:mod:`~sim.geometry.geodesic.distance` (the reflex-vertex graph and g),
:mod:`~sim.geometry.geodesic.discs` (GD, H_g and (G)) and
:mod:`~sim.geometry.geodesic.cells` (the power cells as polygons).

Examples
--------
>>> from sim.geometry import Environment
>>> from sim.geometry.geodesic import geodesic_coverage
>>> ell = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
>>> 0.0 < geodesic_coverage(ell, [(1.5, 0.5)], [1.0]) < 1.0
True
"""

from sim.geometry.arcs import (
    arc_density_integrals,
    arc_normal_integrals,
    circle_circle_angles,
    circle_segment_angles,
)
from sim.geometry.geodesic.cells import GeodesicCell, geodesic_cells
from sim.geometry.geodesic.discs import (
    GeodesicDisc,
    SourceDisc,
    geodesic_coverage,
    geodesic_disc,
    geodesic_discs,
    geodesic_gradient,
    geodesic_radii,
    gradient_from_arcs,
    robot_sources,
    union_boundary_arcs,
    unlimited_geodesic_radius,
    visible_reflex,
)
from sim.geometry.geodesic.distance import (
    ReflexGraph,
    geodesic_distance,
    reflex_distances,
    reflex_graph,
    sees,
)
from sim.geometry.geodesic.pinches import Pinches, Wedges, pinches, wedge_fans

__all__ = [
    "GeodesicCell",
    "GeodesicDisc",
    "Pinches",
    "ReflexGraph",
    "SourceDisc",
    "Wedges",
    "arc_density_integrals",
    "arc_normal_integrals",
    "circle_circle_angles",
    "circle_segment_angles",
    "geodesic_cells",
    "geodesic_coverage",
    "geodesic_disc",
    "geodesic_discs",
    "geodesic_distance",
    "geodesic_gradient",
    "geodesic_radii",
    "gradient_from_arcs",
    "pinches",
    "reflex_distances",
    "reflex_graph",
    "robot_sources",
    "sees",
    "union_boundary_arcs",
    "unlimited_geodesic_radius",
    "visible_reflex",
    "wedge_fans",
]
