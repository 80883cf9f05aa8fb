"""The Lu, Choi & Wang (2011) baseline, after Kantaros et al.'s description: Lloyd's law on the visibility-based Voronoi diagram.

The oracle is a raster of the cell built from the definition alone: a grid point q belongs to V_i iff
the segment x_i q lies in A (shapely ``covered_by``, not the project's visibility code) and no robot j
that sees q is strictly closer to it; the components are found by flood fill.  A raster sum differs
from the exact integral only in pixels that the cell's boundary crosses, and each of those misplaces at
most one pixel area h²; so |area − raster area| ≤ N_b h² and the centroid is off by at most
N_b h² · R / area, with N_b the pixels next to the raster's boundary (8-neighbourhood) and R the largest
distance of those pixels from the centroid, plus one pixel diagonal.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely

import controllers
from controllers.base import local_views
from controllers.rollout import rollout
from controllers.visibility_voronoi_lloyd import (
    VisibilityVoronoiLloydController,
    centroid_target,
    voronoi_cell,
    voronoi_component,
)
from sim.experiments.scenario import load_scenario
from sim.geometry.environment import Environment
from sim.geometry.sampling import uniform_points
from sim.geometry.union import coverage
from tests.support.catalogue import environment

INF = math.inf
L_ROOM = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], name="L")
# A hall with a long thin plate: robot 1 above the plate claims the floor left of it, but cannot see
# under it, so robot 0 keeps the strip under the plate: a cell in two parts (Remark 1).
PLATE = Environment(
    [(0, 0), (4, 0), (4, 1), (0, 1)],
    holes=[[(2.2, 0.45), (3.8, 0.45), (3.8, 0.55), (2.2, 0.55)]],
    name="plate",
)
PLATE_X = [(0.2, 0.1), (2.0, 0.9)]


@dataclasses.dataclass
class Raster:
    qx: np.ndarray
    qy: np.ndarray
    h: float
    cell: np.ndarray  # bool mask of V_i
    labels: np.ndarray  # component label of each cell pixel, -1 outside

    def component_of(self, x) -> np.ndarray:
        d = np.where(self.cell, np.hypot(self.qx - x[0], self.qy - x[1]), np.inf)
        return self.labels == self.labels[np.unravel_index(np.argmin(d), d.shape)]

    def centroid(self, mask, phi=None) -> np.ndarray:
        w = np.ones(int(mask.sum())) if phi is None else phi(self.qx[mask], self.qy[mask])
        return np.array([np.sum(w * self.qx[mask]), np.sum(w * self.qy[mask])]) / np.sum(w)

    def area(self, mask) -> float:
        return float(mask.sum()) * self.h**2

    def bounds(self, mask) -> tuple[float, float]:
        """(area bound, centroid bound) of the module docstring for the pixel set ``mask``."""
        pad = np.pad(mask, 1)
        near = np.zeros_like(pad)
        for du in (-1, 0, 1):
            for dv in (-1, 0, 1):
                near |= np.roll(np.roll(pad, du, 0), dv, 1) != pad
        near = near[1:-1, 1:-1]
        c = self.centroid(mask)
        reach = np.hypot(self.qx[near] - c[0], self.qy[near] - c[1]).max() + self.h * math.sqrt(2)
        nb = int(near.sum()) * self.h**2
        return nb, nb * reach / self.area(mask)


def raster(env: Environment, x, i: int, h: float) -> Raster:
    x = np.asarray(x, float)
    x0, y0, x1, y1 = env.bounds
    qx, qy = np.meshgrid(np.arange(x0 + h / 2, x1, h), np.arange(y0 + h / 2, y1, h))
    inside = shapely.contains_xy(env.polygon, qx, qy)
    idx = np.flatnonzero(inside.ravel())
    pts = np.column_stack([qx.ravel()[idx], qy.ravel()[idx]])

    def sees(p):
        seen = np.zeros(qx.size, bool)
        lines = shapely.linestrings(np.stack([np.broadcast_to(p, pts.shape), pts], axis=1))
        seen[idx] = shapely.covered_by(lines, env.polygon)
        return seen.reshape(qx.shape)

    vis = [sees(p) for p in x]
    dist = [np.hypot(qx - p[0], qy - p[1]) for p in x]
    cell = vis[i].copy()
    for j in range(len(x)):
        if j != i:
            cell &= ~(vis[j] & (dist[j] < dist[i]))
    labels = np.full(cell.shape, -1)
    k = 0
    for seed in zip(*np.nonzero(cell), strict=True):
        if labels[seed] >= 0:
            continue
        labels[seed] = k
        stack = [seed]
        while stack:
            a, b = stack.pop()
            for u, v in ((a + 1, b), (a - 1, b), (a, b + 1), (a, b - 1)):
                if 0 <= u < cell.shape[0] and 0 <= v < cell.shape[1] and cell[u, v] and labels[u, v] < 0:
                    labels[u, v] = k
                    stack.append((u, v))
        k += 1
    return Raster(qx, qy, h, cell, labels)


def check_against_raster(env, x, h):
    views = local_views(env, x, [INF] * len(x))
    for i, view in enumerate(views):
        ras = raster(env, x, i, h)
        comp = ras.component_of(x[i])
        da, dc = ras.bounds(comp)
        law = voronoi_component(view)
        assert abs(law.area - ras.area(comp)) <= da, (i, law.area, ras.area(comp))
        assert np.hypot(*(np.asarray(law.centroid.coords[0]) - ras.centroid(comp))) <= dc, i
        whole_da, _ = ras.bounds(ras.cell)
        assert abs(voronoi_cell(view).area - ras.area(ras.cell)) <= whole_da, i


def test_cell_in_an_l_is_the_hand_computed_quadrilateral():
    # Robot 0 keeps the lower arm minus the triangle (0,0), (1,1), (0,1) that robot 1 sees and is closer
    # to: the quadrilateral (0,0), (2,0), (2,1), (1,1), area 3/2, centroid (11/9, 4/9) (two triangles).
    views = local_views(L_ROOM, [(1.5, 0.5), (0.5, 1.5)], [INF, INF])
    cell = voronoi_cell(views[0])
    assert cell.area == pytest.approx(1.5, abs=1e-12)  # exact polygon operations: round-off only
    assert centroid_target(views[0]) == pytest.approx([11 / 9, 4 / 9], abs=1e-12)
    law = VisibilityVoronoiLloydController(gain=2.0, max_speed=math.inf)
    assert law(views[0]) == pytest.approx(2.0 * (np.array([11 / 9, 4 / 9]) - [1.5, 0.5]), abs=1e-12)


def test_disconnected_cell_keeps_only_the_part_holding_the_robot():
    view = local_views(PLATE, PLATE_X, [INF, INF])[0]
    ras = raster(PLATE, PLATE_X, 0, 0.02)
    assert ras.labels.max() == 1  # the oracle too finds V_0 in two parts
    comp = ras.component_of(PLATE_X[0])
    _, dc = ras.bounds(comp)
    assert len(shapely.get_parts(voronoi_cell(view))) == 2
    target = centroid_target(view)
    assert np.hypot(*(target - ras.centroid(comp))) <= dc
    # The discarded part matters: the centroid of the whole cell is far from the target.
    assert np.hypot(*(target - ras.centroid(ras.cell))) > 10 * dc


@pytest.mark.parametrize("name, seed", [("L", 1), ("rooms", 2), ("holes", 3)])
def test_cells_match_the_raster_in_catalogue_rooms(name, seed):
    env = environment(name)
    x = uniform_points(env, 3, np.random.default_rng(seed), margin=0.02 * env.diameter)
    check_against_raster(env, x, env.diameter / 150)


def test_the_cells_tile_the_union_of_the_visibility_polygons():
    """The argument of Lemma 1: every point some robot sees belongs to exactly one cell."""
    env = environment("rooms")
    x = uniform_points(env, 4, np.random.default_rng(7))
    views = local_views(env, x, [INF] * 4)
    cells = [voronoi_cell(v) for v in views]
    union_vp = coverage(env, x, [INF] * 4) * env.area  # the project's exact |∪ VP_i|
    # exact polygons on both sides; 1e-9·|A| absorbs the slivers of polygon round-off
    assert sum(c.area for c in cells) == pytest.approx(union_vp, abs=1e-9 * env.area)
    for a in range(4):
        for b in range(a):
            assert cells[a].intersection(cells[b]).area <= 1e-9 * env.area


def test_weighted_centroid_is_exact_for_a_linear_density():
    # φ = 1 + x on the L: the 7-point rule is exact up to degree 5, so the weighted centroid is exact.
    # Oracle by hand, the L as [0,2]x[0,1] plus [0,1]x[1,2]: ∫φ = 4 + 3/2, ∫xφ = 14/3 + 5/6,
    # ∫yφ = 2 + 9/4.
    view = local_views(L_ROOM, [(0.3, 0.3)], [INF], density=lambda x, y: 1.0 + x)[0]
    mass = 4 + 1.5
    assert centroid_target(view) == pytest.approx([(14 / 3 + 5 / 6) / mass, (2 + 9 / 4) / mass], abs=1e-12)


def test_target_outside_a_non_convex_component_is_pulled_into_it():
    # Alone in the corner square of a thin L, the robot sees all of it; the L's centroid lies in the
    # notch between the arms, outside A, and the target is the nearest point of A to it.
    thin = Environment([(0, 0), (2, 0), (2, 0.2), (0.2, 0.2), (0.2, 2), (0, 2)])
    view = local_views(thin, [(0.1, 0.1)], [INF])[0]
    c = np.asarray(voronoi_component(view).centroid.coords[0])
    assert not thin.contains(c)
    target = centroid_target(view)
    assert thin.contains(target)
    assert shapely.Point(target).distance(shapely.Point(c)) == pytest.approx(
        thin.polygon.distance(shapely.Point(c)), abs=1e-12
    )


def test_stop_rule():
    sq = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    view = local_views(sq, [(2.0005, 2.0)], [INF])[0]  # the target is the square's centre
    assert VisibilityVoronoiLloydController(stop_distance=1e-3)(view).tolist() == [0.0, 0.0]
    moving = VisibilityVoronoiLloydController(gain=1.0, max_speed=1.0, stop_distance=1e-4)(view)
    assert moving == pytest.approx([-0.0005, 0.0], abs=1e-12)


def test_registry_parameters_and_speed_limit():
    law = controllers.make("visibility-voronoi-lloyd", {"gain": 3.0, "max_speed": 0.05})
    assert type(law) is VisibilityVoronoiLloydController
    u = law(local_views(L_ROOM, [(1.8, 0.2), (0.5, 1.5)], [INF, INF])[0])
    assert np.linalg.norm(u) == pytest.approx(0.05, rel=1e-12)
    with pytest.raises(ValueError, match="stop_distance must be a finite number >= 0"):
        VisibilityVoronoiLloydController(stop_distance=-1.0)
    with pytest.raises(ValueError, match="gain must be a positive finite number"):
        VisibilityVoronoiLloydController(gain=0.0)
    with pytest.raises(TypeError, match=r"must be called on a controllers\.base\.LocalView"):
        law({"position": (1.0, 1.0)})


def test_runs_on_study5_and_leaves_no_robot_outside():
    """Study 5's environment and start: the baseline moves both robots and keeps them in A."""
    s = load_scenario("study5")
    env, x0 = s.env, s.robots.positions_array
    law = VisibilityVoronoiLloydController(gain=1.0, max_speed=0.3)
    run = rollout(env, x0, [INF, INF], law, steps=40, dt=0.1)
    assert all(env.contains(p) for p in run.positions.reshape(-1, 2))
    assert np.linalg.norm(run.positions[-1] - x0, axis=1).min() > 0.1
    assert np.isfinite(run.coverage).all()
