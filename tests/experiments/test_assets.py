"""The bundled environments, scenarios and sweep specs: they load, and they say what the paper says.

The paper (Section 4) draws its environments but never gives coordinates, so every bundled
study is a reconstruction; these tests pin the numbers the text does give.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sim.experiments.scenario import ASSETS, bundled_environments, bundled_scenarios, load_scenario
from sim.geometry.environment import Environment
from sim.world.mjcf import check_robots

PAPER_STUDY3_RADII = [0.18, 0.42, 0.47, 0.48, 0.5, 0.55, 0.58, 0.62, 0.67, 0.74]
STUDIES = ["study1", "study2", "study3", "study3-geodesic", "study4", "study5"]

# Shoelace areas of vertices given with two decimals: exact up to float rounding of a few
# products of size ~1-10, so 1e-12 is ~1e4 ulps of slack and still catches any real misfit.
AREA_TOL = 1e-12


def disc_sum(scenario) -> float:
    """Σ|B_i| = π Σ r_i² of the radii the run uses."""
    return float(np.pi * np.sum(scenario.robots.effective_radii**2))


PAPER_ENVIRONMENTS = [p for p in bundled_environments() if p.stem.startswith("study")]


@pytest.mark.parametrize("path", PAPER_ENVIRONMENTS, ids=lambda p: p.stem)
def test_every_environment_loads_and_says_it_is_a_reconstruction(path):
    env = Environment.from_file(path)
    data = json.loads(path.read_text())
    assert set(data) <= {"name", "outer", "holes", "description", "source"}
    assert data["name"] == path.stem == env.name
    assert "reconstruction" in data["description"].lower()
    assert "assumed" in data["description"].lower()
    assert env.area > 0 and len(env.reflex_vertices) >= 1  # every study is concave


def test_bundled_files_exist():
    names = {p.stem for p in bundled_scenarios()}
    assert set(STUDIES) <= names
    assert {"study1", "study3", "study4", "study5"} <= {p.stem for p in bundled_environments()}


@pytest.mark.parametrize("path", bundled_scenarios(), ids=lambda p: p.stem)
def test_every_scenario_parses_with_robots_inside_and_clear_of_walls(path):
    s = load_scenario(path)  # also builds the controller, so the kind and its params are valid
    assert path.read_text().lstrip().startswith("#")
    # the paper's studies say they are reconstructions; the others say they are not from the paper
    head = path.read_text().split("\n\n")[0]
    assert ("RECONSTRUCTION" in head) if path.stem.startswith("study") else ("Not from the paper" in head)
    for i, p in enumerate(s.robots.positions):
        assert s.env.contains(p), f"{path.name}: robot {i}"
    check_robots(s.env, s.robots.positions_array, s.robots.effective_radii)  # raises naming the robot


def test_the_study1_bound_domain_is_a_convex_polygon_of_area_1():
    env = Environment.from_file(ASSETS / "environments" / "regular16.json")
    # 16 vertices rounded to 15 decimals: the area is 1 to ~1e-15; 1e-12 as above
    assert abs(env.area - 1.0) < AREA_TOL and len(env.outer) == 16 and not len(env.reflex_vertices)
    assert (
        "not a paper environment"
        in json.loads((ASSETS / "environments" / "regular16.json").read_text())["description"]
    )


def test_areas_are_the_papers():
    assert abs(Environment.from_file(ASSETS / "environments" / "study1.json").area - 1.0) < AREA_TOL
    assert abs(Environment.from_file(ASSETS / "environments" / "study3.json").area - 8.0) < AREA_TOL


def test_study1_and_study2_numbers():
    s1, s2 = load_scenario("study1"), load_scenario("study2")
    assert s1.robots.n == s2.robots.n == 30
    # The paper prints Σ|B_i| with three decimals: 1.199 and 1.199 · 0.7² = 0.587.
    assert abs(disc_sum(s1) - 1.199) < 1e-3
    assert abs(disc_sum(s2) - 0.587) < 1e-3
    assert s1.robots.positions == s2.robots.positions and s1.robots.radii == s2.robots.radii
    assert s2.robots.radii_scale == 0.7 and s1.robots.radii_scale == 1.0
    assert len(set(s1.robots.radii)) > 1  # heterogeneous
    assert s1.env.name == s2.env.name == "study1"
    # Two clusters: single-linkage at 0.15 splits the 30 starting points into two groups of 15.
    x = s1.robots.positions_array
    link = np.linalg.norm(x[:, None] - x[None], axis=-1) < 0.15
    label = np.arange(len(x))
    for _ in range(len(x)):
        label = np.array([label[link[i]].min() for i in range(len(x))])
    assert sorted(np.bincount(np.unique(label, return_inverse=True)[1]).tolist()) == [15, 15]


def test_study3_numbers_and_the_idle_node():
    from sim.geometry.partition import cells

    s = load_scenario("study3")
    g = load_scenario("study3-geodesic")
    assert sorted(s.robots.radii) == PAPER_STUDY3_RADII
    assert s.env.name == "study3" and s.controller.kind == "visibility-power"
    assert g.controller.kind == "geodesic-power"
    assert g.robots == s.robots and g.environment == s.environment
    # The node with r = 0.18 starts inside the disc of the r = 0.58 node: its power cell is empty,
    # so the law gives it no motion ('a node remains idle', Section 4).
    i = s.robots.radii.index(0.18)
    host = s.robots.radii.index(0.58)
    x = s.robots.positions_array
    assert np.hypot(*(x[i] - x[host])) + 0.18 < 0.58
    cs = cells(s.env, x, s.robots.effective_radii)
    assert cs[i].area == 0.0


def test_study3_and_table1_starts_follow_the_stated_halton_rule():
    """The headers say where the nodes start; the files must hold exactly those points (4 decimals)."""
    from sim.experiments.sweep import load_spec
    from sim.geometry.sampling import halton_points

    s = load_scenario("study3")
    pts = np.round(halton_points(s.env, 17, margin=0.05), 4)
    others = [j for j, r in enumerate(s.robots.radii) if r != 0.18]
    assert list(s.robots.radii[:9]) == [0.74, 0.42, 0.47, 0.48, 0.5, 0.55, 0.58, 0.62, 0.67]
    assert np.array_equal(s.robots.positions_array[others], pts[:9])
    spec = load_spec(ASSETS / "sweeps" / "table1.toml")
    for v in spec.variants:
        x = np.array(v["robots.positions"])
        n = len(x)
        assert np.array_equal(
            x[:10], s.robots.positions_array
        )  # 'the other nodes' positions remain the same'
        assert np.array_equal(x[10:], pts[9 : 9 + n - 10])
        assert v["robots.radii"][10:] == [0.5] * (n - 10)


def test_study4_starts_in_the_upper_left_and_has_a_narrow_passage():
    s = load_scenario("study4")
    assert s.robots.n == 15
    x = s.robots.positions_array
    xmin, ymin, xmax, ymax = s.env.bounds
    assert np.all(x[:, 0] < xmin + 0.4 * (xmax - xmin)) and np.all(x[:, 1] > ymin + 0.5 * (ymax - ymin))
    # The upper-right part is joined to the rest only through a passage narrower than every sensing
    # diameter: cutting A along the passage's mouth leaves two pieces.
    from shapely.geometry import box

    passage = box(1.6, 2.55, 2.6, 2.85)
    assert passage.within(s.env.polygon.buffer(1e-9))
    assert s.env.polygon.difference(passage).geom_type == "MultiPolygon"
    assert 0.3 < 2 * min(s.robots.radii)
    # At t = 0 the visibility polygons do not cover A (Section 4: "the area A is not fully partitioned").
    from sim.geometry.union import coverage

    assert box(2.6, 1.85, 4, 3).within(s.env.polygon.buffer(1e-9))  # the upper-right room
    assert coverage(s.env, x, np.full(15, np.inf)) < 0.99


def test_study5_two_unlimited_nodes_that_start_blind_to_part_of_A():
    from sim.geometry.union import coverage

    s = load_scenario("study5")
    assert s.robots.n == 2 and all(math.isinf(r) for r in s.robots.radii)
    h0 = coverage(s.env, s.robots.positions_array, s.robots.effective_radii)
    assert 0.2 < h0 < 0.9  # the upper corridor and the strip are hidden at t = 0


def test_bundled_sweeps_resolve():
    from sim.experiments.sweep import load_spec

    specs = sorted((ASSETS / "sweeps").glob("*.toml"))
    assert specs
    for p in specs:
        tasks = load_spec(p).tasks()
        assert tasks, p.name
        assert "reconstruct" in p.read_text().lower()
