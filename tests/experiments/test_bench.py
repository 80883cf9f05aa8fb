"""The benchmark suites measure what they say; no timing is asserted beyond being positive and finite."""

import pytest

from sim.experiments.bench import benchmark_tessellation, benchmark_world, median_seconds
from sim.geometry import Environment

L_ROOM = Environment([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)], name="L_room")


def test_world_benchmark_reports_medians():
    env = Environment([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)], name="notch")
    out = benchmark_world(n=4, env=env, steps=3, rays_points=3, rays=64)
    assert out["n"] == 4 and out["crosscheck_passed"]
    assert 0 < out["mujoco_seconds"] < out["control_step_seconds"]
    assert 0 < out["mujoco_share"] < 1 and out["rays_per_second"] > 0


def test_tessellation_benchmark_reports_medians():
    res = benchmark_tessellation(L_ROOM, [(3.0, 1.0), (1.0, 3.0)], [1.6, 1.2], repeats=2)
    assert res["n"] == 2 and res["repeats"] == 2
    for key in ("visibility_power_cells", "geodesic_discs_and_arcs", "geodesic_power_cells"):
        assert 0 < res[key] < 60


def test_median_timer_rejects_zero_repeats():
    with pytest.raises(ValueError, match="repeats must be at least 1, got 0"):
        median_seconds(lambda: None, 0)


def test_scale_suite_rows_and_growth():
    from sim.experiments.bench import bench_scale, scale_deployment

    rows = bench_scale(repeats=1, rooms=(4, 16))
    grids, growth = rows[:-1], rows[-1]
    assert [(r["rooms"], r["vertices"], r["robots"]) for r in grids] == [(4, 32, 16), (16, 160, 64)]
    for r in grids:
        assert r["step_per_robot_ms"] == pytest.approx(r["step_cpu_ms"] / r["robots"])
        assert 0 < r["H_per_robot_ms"] and 0 < r["step_wall_ms"]
    assert growth["step"] == pytest.approx(grids[1]["step_per_robot_ms"] / grids[0]["step_per_robot_ms"])
    with pytest.raises(ValueError, match="rooms must be a square number, got 5"):
        scale_deployment(5)


def test_bench_command_knows_the_scale_suite():
    from sim.cli.app import build_parser

    assert build_parser().parse_args(["bench", "scale"]).suite == "scale"
