"""``crosscheck`` and ``bench``: checks and measurements that write nothing but their report."""

from __future__ import annotations

import json
from pathlib import Path

from sim.cli.common import UNITS_NOTE, nonneg_int, positive_int
from sim.experiments import bench
from sim.geometry import Environment
from sim.viz import render
from sim.world import crosscheck as ray_crosscheck

__all__ = ["add_commands"]


def add_commands(sub) -> None:
    """Add ``crosscheck`` and ``bench`` to the subcommands ``sub``."""
    x = sub.add_parser(
        "crosscheck",
        help="MuJoCo ray casts vs analytic visibility; JSON report",
        description="Compare MuJoCo ray casts with the analytic visibility polygons at random points of "
        "an environment; print a JSON report.  Exit code 1 if the check fails.",
        epilog=f"{UNITS_NOTE} The file formats are in docs/environment.md.",
    )
    x.add_argument("env_file", type=Path, help="environment file (.json, .geojson or .wkt)")
    x.add_argument("--points", type=positive_int, default=200, help="query points (default: 200)")
    x.add_argument("--rays", type=positive_int, default=360, help="rays per point (default: 360)")
    x.add_argument("--seed", type=nonneg_int, default=0, help="seed of the random points (default: 0)")
    x.set_defaults(handler=crosscheck)

    b = sub.add_parser(
        "bench",
        help="benchmarks: geometry | control | world | scale | walls | render | all",
        description="Time the hot paths (medians over repeats) and print one row per measurement.  "
        "'scale' times a control step and H on office grids of 4 to 256 rooms (16 to 1024 robots).  "
        "'walls' builds the walls of 16,000- and 20,000-vertex plans (seconds, peak RSS).  "
        "'all' runs geometry, control, world, scale and walls.",
    )
    b.add_argument("suite", choices=[*bench.SUITES, "render", "all"], help="which suite to run")
    b.add_argument(
        "--repeats",
        type=positive_int,
        default=20,
        help="repeats of the geometry suite; the control suite uses half, scale a quarter (default: 20)",
    )
    b.add_argument("--json", action="store_true", help="print JSON instead of a table")
    b.set_defaults(handler=bench_command)


def crosscheck(args) -> int:
    """``viscov crosscheck``: 0 if the ray casts agree with the analytic visibility, 1 if not."""
    env = Environment.from_file(args.env_file)
    report = ray_crosscheck(env, points=args.points, rays=args.rays, seed=args.seed)
    print(json.dumps(report, indent=1, allow_nan=False))
    return 0 if report["passed"] else 1


def bench_command(args) -> int:
    """``viscov bench``."""
    names = bench.SUITES if args.suite == "all" else (args.suite,)
    rows = []
    for name in names:
        if name == "render":
            # rendering + encoding throughput on 10 s of study 1 (30 robots), two repeats, then on
            # 2 s of 1024 robots in 256 rooms
            rows.append(render.benchmark("study1", duration=10.0, repeats=2))
            rows.append(render.benchmark_office(256, duration=2.0, repeats=2))
        else:
            rows += bench.run_suite(name, args.repeats)
    if args.json:
        print(json.dumps({"machine": bench.machine(), "rows": rows}, indent=2))
    else:
        print(f"# {bench.machine()}")
        for row in rows:
            print(bench.row_text(row))
    return 0
