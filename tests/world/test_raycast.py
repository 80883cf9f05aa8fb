"""Ray casting (sim/world/raycast.py): the cross-check against the analytic VP, and ray-cast sensing."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from sim.geometry.environment import Environment
from sim.geometry.visibility import FRONTIER, visibility
from sim.world.mjcf import MJCFOptions, build, resolved
from sim.world.raycast import (
    RaySensor,
    cast,
    crosscheck,
    radial_function,
    ray_angles,
    rays_to_visibility,
    visibility_from_rays,
)
from tests.support.catalogue import CASES, environment, points
from tests.support.strategies import environments


def _interior_points(name):
    """The catalogue's special points that are strictly inside A (robots cannot sit on ∂A)."""
    env = environment(name)
    return [p for p in points(name).values() if env.contains(p) and env.boundary_distance(p) > 0]


@pytest.mark.parametrize("case", CASES, ids=str)
def test_crosscheck_passes_on_the_catalogue(case):
    report = crosscheck(case.env, points=40, rays=180, seed=1, extra=_interior_points(case.name))
    assert report["passed"], report["worst"]
    assert report["rays_checked"] > 0.99 * report["rays"]
    assert report["rays_missed"] == 0
    # the faces are float64 planes on the edges: the worst error is rounding, far below the 1e-6 bound
    # (rays 2e-6 rad from a vertex direction meet walls at grazing incidence and lose a few more ulps)
    assert report["worst_error_relative"] < 1e-11
    json.dumps(report, allow_nan=False)  # plain JSON, no NaN/Infinity


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(environments(holes=True))
def test_crosscheck_passes_on_random_polygons_with_holes(env):
    report = crosscheck(env, points=8, rays=90, seed=2)
    assert report["passed"], report["worst"]
    assert report["rays_missed"] == 0


@pytest.mark.parametrize("name", ["L", "holes", "rooms"])
def test_walls_shifted_by_their_thickness_fail_the_crosscheck(name):
    env = environment(name)
    t = resolved(env).thickness
    report = crosscheck(env, points=20, rays=90, seed=3, options=MJCFOptions(wall_offset=t))
    assert not report["passed"]
    # every ray then travels at least the extra thickness (1/cos of its incidence times it)
    assert report["worst_error"] >= t


def test_collision_boxes_as_ray_surfaces_miss_what_planes_keep():
    # the measurement behind the plane faces: same rays, the collision boxes on ∂A vs exact planes.  The
    # boxes are float64 too, but their square ends stop short of the complement's sharp spikes (the
    # star's inner vertices), so rays into a spike's tip run on into the pocket there
    env = environment("star")
    planes = crosscheck(env, points=60, rays=180, seed=4)
    boxes = crosscheck(env, points=60, rays=180, seed=4, options=MJCFOptions(ray_surface="mesh"))
    assert planes["worst_error_relative"] < 1e-12  # measured 1.9e-13
    assert boxes["worst_error_relative"] > 1e-3  # measured 0.7: a ray runs deep into a pocket


def test_range_limited_rays_count_as_such():
    env = environment("square")
    report = crosscheck(env, points=10, rays=64, seed=5, radius=0.3, near_vertex=0.0)
    assert report["passed"] and report["radius"] == 0.3
    assert 0 < report["rays_range_limited"] < report["rays_checked"]


def test_crosscheck_rejects_points_outside():
    with pytest.raises(ValueError, match=r"cross-check point \(3.0, 3.0\) is outside"):
        crosscheck(environment("square"), points=1, rays=8, extra=[(3.0, 3.0)])


def test_robot_rays_see_walls_only_and_start_at_the_sensor_site():
    env = environment("square")
    # robot 1 sits between robot 0 and the wall x = 2, robot 2 right next to robot 0
    x = [(0.5, 1.0), (1.5, 1.0), (0.52, 1.0)]
    model = mujoco.MjModel.from_xml_string(build(env, x, [0.5] * 3))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    sensor = RaySensor(model)
    assert sensor.n == 3
    th = ray_angles(64, 0.01)
    d = sensor.distances(data, 0, th)
    empty = mujoco.MjModel.from_xml_string(build(env))
    edata = mujoco.MjData(empty)
    mujoco.mj_forward(empty, edata)
    ref = cast(empty, edata, (0.5, 1.0, resolved(env).sensor_height), th)
    np.testing.assert_array_equal(d, ref)
    np.testing.assert_allclose(d, radial_function(env.outer, (0.5, 1.0), th), rtol=1e-14)
    with pytest.raises(IndexError, match="robot 3 does not exist"):
        sensor.distances(data, 3, th)


def test_misses_are_minus_one():
    env = environment("square")
    model = mujoco.MjModel.from_xml_string(build(env))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # from above the walls every horizontal ray misses
    assert (cast(model, data, (1.0, 1.0, 10.0), ray_angles(16)) == -1).all()


# -- rebuilding VP from rays --------------------------------------------------------------------------


def _analytic_rays(env, p, k, phase=1e-3):
    th = ray_angles(k, phase)
    return th, radial_function(visibility(env, p).vertices, p, th)


@pytest.mark.parametrize("name", ["L", "one_hole", "holes", "rooms", "comb"])
def test_rays_rebuild_converges_to_the_analytic_polygon(name):
    env = environment(name)
    for p in _interior_points(name):
        vis = visibility(env, p)
        gaps = []
        for k in (64, 512, 4096):
            th, d = _analytic_rays(env, p, k)
            rebuilt = rays_to_visibility(p, th, d)
            assert rebuilt.polygon.is_valid
            gap = rebuilt.polygon.symmetric_difference(vis.polygon).area
            # walls and corners are rebuilt exactly; each frontier errs by at most two thin wedges of
            # angle Δθ (near side and far side), each at most R² Δθ / 2, R the farthest VP vertex
            R = np.hypot(*(vis.vertices - p).T).max()
            nf = len(vis.frontiers) + len(rebuilt.frontiers)
            assert gap <= nf * R * R * (2 * math.pi / k) + 1e-12 * vis.area, (p, k)
            gaps.append(gap)
        assert gaps[-1] <= gaps[0] + 1e-12


def test_rays_rebuild_finds_each_frontier_and_its_reflex_vertex():
    env = environment("holes")
    # generic points: from (2.5, 1.5) or (5.5, 1.0) some wall is seen exactly edge-on, and which of its
    # ends is "the" reflex vertex is a matter of convention
    for p in [(0.5, 0.5), (2.5, 1.45), (5.5, 1.1), (3.1, 3.6)]:
        vis = visibility(env, p)
        th, d = _analytic_rays(env, p, 4096)
        rebuilt = rays_to_visibility(p, th, d)
        assert len(rebuilt.frontiers) == len(vis.frontiers)
        for f in vis.frontiers:
            # the nearer endpoint is the last hit before the reflex vertex: within one ray spacing of
            # it along the wall, i.e. ‖p_r − x‖ Δθ / sin(incidence); 0.02 allows incidence down to ~5°
            est = min(rebuilt.frontiers, key=lambda g: np.hypot(*(g.reflex - f.reflex)))
            assert np.hypot(*(est.reflex - f.reflex)) < 0.02
            assert np.hypot(*(est.b - f.b)) < 0.05


def test_rays_rebuild_labels_walls_with_edge_indices():
    env = environment("L")
    model = mujoco.MjModel.from_xml_string(build(env, [(0.75, 0.25)], [1.0]))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    vis = visibility_from_rays(model, data, 0, 720)
    ref = visibility(env, (0.75, 0.25))
    assert len(vis.frontiers) == len(ref.frontiers) == 1
    # every wall piece lies on the edge its label names; only the far end of a frontier (placed at the
    # far hit's distance on the near ray) is off its wall, by about one ray spacing (R Δθ < 0.01)
    v, lab = vis.vertices, vis.labels
    nv = len(v)
    for s in np.flatnonzero(lab != FRONTIER):
        a, b = env.edges[lab[s]]
        n = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a)
        for j, next_to_frontier in (
            (s, lab[s - 1] == FRONTIER),
            ((s + 1) % nv, lab[(s + 1) % nv] == FRONTIER),
        ):
            assert abs((v[j] - a) @ n) < (0.01 if next_to_frontier else 1e-12)
    # corners are intersections of fitted wall lines: the convex corners of A appear exactly
    for c in [(0, 0), (1, 0), (1, 0.5)]:
        assert np.hypot(*(v - c).T).min() < 1e-12


def test_jump_rule_keeps_grazing_walls_and_corners():
    # a long corridor seen from one end: the side walls are met at grazing incidence by many rays,
    # and there is no frontier at all
    env = Environment([(0, 0), (10, 0), (10, 0.5), (0, 0.5)], name="corridor")
    p = (0.25, 0.25)
    th, d = _analytic_rays(env, p, 2048)
    rebuilt = rays_to_visibility(p, th, d)
    assert rebuilt.frontiers == ()
    assert abs(rebuilt.area - env.area) <= 1e-12 * env.area


def test_rays_rebuild_rejects_too_few_hits():
    with pytest.raises(ValueError, match="only 2 rays hit a wall"):
        rays_to_visibility((0, 0), [0.0, 1.0, 2.0], [1.0, -1.0, 1.0])
