"""Layer 1, geometry: the domain A, visibility, the covered area H and the power diagrams.

Pure numpy, shapely and numba; nothing here imports mujoco or any layer above.

==================  ==============================================================
``environment``     the domain A (Section 2)
``visibility``      visibility polygons VP (eq. 3), frontiers (eq. 16), discs C (Def. 2)
``discs``           exact regions of segments and arcs (``ArcRegion``), clips to a disc
``union``           H (eq. 2), the exposed boundary of ∪ C_i; ``densities``: φ
``partition``       the range-limited visibility power cells (eq. 10, Algorithm 1)
``geodesic``        geodesic distance, discs, H_g, its gradient and cells (study 3)
``sampling``        Halton and uniform starting points
``buildings``       generated domains: the office grid of rooms joined by doors
``neighbours``      neighbour lists (eqs. 10, 12) through a grid over the robots
``arcs``            plane primitives: shoelace, circle crossings, arc integrals
``constants``       the labels and tolerances, each defined once
``kernels``         the compiled (numba) kernels, one module per family
==================  ==============================================================

Examples
--------
>>> import math
>>> from sim.geometry import Environment, cells, coverage, visibility_disc, visibility_polygon
>>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
>>> round(visibility_polygon(env, (0.5, 0.5)).area, 6)
3.0
>>> x, r = [(0.5, 0.5), (1.5, 0.5)], [0.6, math.inf]
>>> d = 0.5  # the disc about x[0] loses two circular segments, at x = 0 and at y = 0
>>> math.isclose(visibility_disc(env, x[0], r[0]).area, math.pi * 0.36 - 2 * (0.36 * math.acos(d / 0.6) - d * math.sqrt(0.36 - d * d)))
True
>>> V = cells(env, x, r)
>>> math.isclose(sum(c.area for c in V) / env.area, coverage(env, x, r))  # Lemma 5
True
"""

from sim.errors import InvalidEnvironment
from sim.geometry.buildings import office_grid, room_points
from sim.geometry.environment import Environment
from sim.geometry.geodesic import geodesic_cells, geodesic_coverage, geodesic_distance, geodesic_gradient
from sim.geometry.neighbours import communication_lists, overlap_lists
from sim.geometry.partition import Cell, CellEdge, cells, neighbour_sets
from sim.geometry.sampling import halton_points, uniform_points
from sim.geometry.union import (
    Density,
    GaussianMixture,
    coverage,
    effective_radii,
    gaussian_mixture,
    max_coverage,
    unlimited_radius,
    validate_robots,
)
from sim.geometry.visibility import (
    FRONTIER,
    ArcRegion,
    Frontier,
    Visibility,
    frontiers,
    visibilities,
    visibility_disc,
    visibility_polygon,
)

__all__ = [
    "FRONTIER",
    "ArcRegion",
    "Cell",
    "CellEdge",
    "Density",
    "Environment",
    "Frontier",
    "GaussianMixture",
    "InvalidEnvironment",
    "Visibility",
    "cells",
    "communication_lists",
    "coverage",
    "effective_radii",
    "frontiers",
    "gaussian_mixture",
    "geodesic_cells",
    "geodesic_coverage",
    "geodesic_distance",
    "geodesic_gradient",
    "halton_points",
    "max_coverage",
    "neighbour_sets",
    "office_grid",
    "overlap_lists",
    "room_points",
    "uniform_points",
    "unlimited_radius",
    "validate_robots",
    "visibilities",
    "visibility_disc",
    "visibility_polygon",
]
