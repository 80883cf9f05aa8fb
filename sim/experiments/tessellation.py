"""A fair tessellation-cost comparison: both power diagrams rasterised on one grid, with one primitive.

The paper says the geodesic power diagram of Thanou et al. (2013a) "is
computationally more expensive than the tessellation process described in
this paper" (Sec. 4, study 3).  The visibility-based power diagram has an exact
construction (Algorithm 1, :func:`sim.geometry.cells`, straight edges and
arcs), the geodesic one does not: its bisectors are quartic curves
(:mod:`sim.geometry.geodesic`), which :func:`sim.geometry.geodesic_cells`
traces on a grid.  Timing the exact diagram against a traced one compares two
accuracies, not two diagrams, so the cost claim is judged here on the same
footing for both: every point q of one square grid of spacing h (default
diam(A)/200, the geodesic tracer's) is labelled with the robot whose cell
holds it,

* visibility power diagram (Def. 5): argmin over the robots i with q ∈ VP_i and
  ‖q − x_i‖ ≤ r_i of ‖q − x_i‖² − r_i²;
* geodesic power diagram: argmin over the robots with g_i(q) ≤ r_i of
  g_i(q)² − r_i², g_i(q) = min over the sources s of robot i (itself and the
  reflex vertices its geodesic disc bends round, :func:`robot_sources`) that
  see q of g_i(s) + ‖q − s‖;

and −1 where no robot covers q.  Both use the same point-in-polygon primitive
(shapely ``intersects_xy`` on prepared polygons) and compute the robots'
visibility polygons inside the timed call; what depends only on the map (the
reflex-vertex visibility graph and the reflex vertices' polygons, cached per
environment) is computed before timing, as a robot would have it from the map.
"""

from __future__ import annotations

import numpy as np
import shapely

from sim.experiments.bench import median_seconds
from sim.geometry import Environment, cells, geodesic_cells, validate_robots
from sim.geometry.geodesic import geodesic_radii, reflex_graph, robot_sources
from sim.geometry.visibility import visibility

__all__ = ["GRID_CELLS", "Grid", "geodesic_raster", "tessellation_costs", "visibility_raster"]

GRID_CELLS = 200
"""The grid spacing is diam(A) / GRID_CELLS: the default of :func:`sim.geometry.geodesic_cells`."""


class Grid:
    """The centres of a square grid of spacing ``h`` over A's bounding box, with the mask of those in A."""

    def __init__(self, env: Environment, h: float | None = None):
        self.h = float(h) if h is not None else env.diameter / GRID_CELLS
        x0, y0, x1, y1 = env.bounds
        qx, qy = np.meshgrid(np.arange(x0 + self.h / 2, x1, self.h), np.arange(y0 + self.h / 2, y1, self.h))
        inside = shapely.intersects_xy(env.polygon, qx, qy)
        self.x, self.y = qx[inside], qy[inside]


def _claim(label, best, i, power, cand, x, y, polygon):
    """Give robot i the candidate points that ``polygon`` holds and where its ``power`` is the least so far."""
    cand &= power < best
    if cand.any():
        idx = np.flatnonzero(cand)
        inside = shapely.intersects_xy(polygon, x[idx], y[idx])
        idx = idx[inside]
        best[idx] = power[idx]
        label[idx] = i


def visibility_raster(env: Environment, positions, radii, grid: Grid) -> np.ndarray:
    """The robot whose visibility-based power cell holds each grid point (Def. 5), −1 if none.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> labels = visibility_raster(env, [(0.5, 1.0), (1.5, 1.0)], [0.6, 0.6], Grid(env, 0.1))
    >>> sorted(set(labels.tolist())), int((labels == 0).sum()) == int((labels == 1).sum())
    ([-1, 0, 1], True)
    """
    x, r = validate_robots(env, positions, radii)
    best = np.full(grid.x.shape, np.inf)
    label = np.full(grid.x.shape, -1)
    for i, (p, ri) in enumerate(zip(x, r, strict=True)):
        polygon = visibility(env, p).polygon
        shapely.prepare(polygon)
        d2 = (grid.x - p[0]) ** 2 + (grid.y - p[1]) ** 2
        _claim(label, best, i, d2 - ri * ri, d2 <= ri * ri, grid.x, grid.y, polygon)
    return label


def geodesic_raster(env: Environment, positions, radii, grid: Grid) -> np.ndarray:
    """The robot whose geodesic power cell holds each grid point, −1 if none (module notes).

    Examples
    --------
    In a convex room the geodesic diagram is the visibility one:

    >>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> g = Grid(env, 0.1)
    >>> x, r = [(0.5, 1.0), (1.4, 1.1)], [0.7, 0.5]
    >>> bool((geodesic_raster(env, x, r, g) == visibility_raster(env, x, r, g)).all())
    True
    """
    x, r = validate_robots(env, positions, radii)
    r = geodesic_radii(env, r)
    best = np.full(grid.x.shape, np.inf)
    label = np.full(grid.x.shape, -1)
    for i, (p, ri) in enumerate(zip(x, r, strict=True)):
        g = np.full(grid.x.shape, np.inf)
        for s in robot_sources(env, i, p, float(ri)):
            dist = np.hypot(grid.x - s.point[0], grid.y - s.point[1])
            cand = (dist <= s.rho) & (dist + s.g < g)
            if cand.any():
                idx = np.flatnonzero(cand)
                idx = idx[shapely.intersects_xy(s.polygon, grid.x[idx], grid.y[idx])]
                g[idx] = dist[idx] + s.g
        reached = np.isfinite(g)
        power = np.where(reached, g * g - ri * ri, np.inf)
        better = reached & (power < best)
        best[better] = power[better]
        label[better] = i
    return label


def tessellation_costs(env: Environment, positions, radii, repeats: int = 5) -> dict:
    """Median seconds of each diagram at one state: the two rasters (the claim) and the exact/traced ones.

    ``robot_sources`` remembers recent robots; that memo is emptied before each
    geodesic call, so every call computes the geodesic discs afresh.
    """
    grid = Grid(env)
    graph = reflex_graph(env)  # per map, computed once (module notes)
    for k in range(len(graph.points)):
        graph.visibility(k)

    def fresh(fn):
        def call():
            graph.memo.clear()
            return fn()

        return call

    vis = visibility_raster(env, positions, radii, grid)
    geo = geodesic_raster(env, positions, radii, grid)
    return {
        "grid_spacing": grid.h,
        "grid_points": int(grid.x.size),
        "raster_visibility": median_seconds(lambda: visibility_raster(env, positions, radii, grid), repeats),
        "raster_geodesic": median_seconds(
            fresh(lambda: geodesic_raster(env, positions, radii, grid)), repeats
        ),
        "exact_visibility": median_seconds(lambda: cells(env, positions, radii), repeats),
        "traced_geodesic": median_seconds(fresh(lambda: geodesic_cells(env, positions, radii)), repeats),
        "labels_differ": float(np.mean(vis != geo)),
    }
