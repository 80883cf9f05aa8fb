"""The benchmark suites of ``python -m sim bench``: medians of the hot paths, one row per measurement.

``scale`` times a control step and H on office grids of 4 to 256 rooms
(:func:`sim.geometry.office_grid`) at a fixed robot density, so an
implementation whose cost per robot does not grow shows the same per-robot
numbers on every row.

Timings are medians over repeats (the machines are noisy, so compare ratios
within one run; the ``cpu_*`` columns, this process's CPU time, are steadier
than ``wall_*``).  Nothing here is a test.  The rendering suite belongs to
:func:`sim.viz.render.benchmark`; the command line runs it next to these.
"""

from __future__ import annotations

import functools
import itertools
import math
import os
import platform
import statistics
import time

import numpy as np

import controllers
from controllers.base import announced, local_views, view_reach
from controllers.visibility_power import VisibilityPowerController
from sim.errors import InvalidParameter
from sim.experiments.wallbench import bench_walls
from sim.geometry.buildings import office_grid, room_points
from sim.geometry.environment import Environment
from sim.geometry.geodesic import geodesic_cells, geodesic_discs, reflex_graph, union_boundary_arcs
from sim.geometry.partition import cells
from sim.geometry.sampling import uniform_points
from sim.geometry.union import coverage, validate_robots
from sim.geometry.visibility import visibilities, visibility, visibility_polygon
from sim.world import StepTiming, World, WorldConfig, crosscheck
from sim.world.mjcf import resolved

__all__ = [
    "SUITES",
    "bench_control",
    "bench_geometry",
    "bench_scale",
    "bench_world",
    "benchmark_tessellation",
    "benchmark_world",
    "machine",
    "median_seconds",
    "row_text",
    "run_suite",
    "scale_deployment",
]

SUITES = ("geometry", "control", "world", "scale", "walls")
"""The suites defined here, in the order ``bench all`` runs them."""


def median_seconds(fn, repeats: int, clock=time.perf_counter, *, warm: bool = True) -> float:
    """Median seconds of ``fn()`` over ``repeats`` calls, after one warm-up call (compiles, fills caches).

    Examples
    --------
    >>> median_seconds(lambda: None, 3) >= 0.0
    True
    """
    if int(repeats) < 1:
        raise InvalidParameter("bench", "repeats", f"must be at least 1, got {repeats!r}")
    if warm:
        fn()
    times = []
    for _ in range(int(repeats)):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return statistics.median(times)


def _both(fn, repeats: int) -> tuple[float, float]:
    """Median wall time and median CPU time of this process (less sensitive to other load)."""
    return median_seconds(fn, repeats), median_seconds(fn, repeats, time.process_time)


def _star(m: int, seed: int = 0):

    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 2 * math.pi, m))
    r = rng.uniform(0.35, 1.0, m)
    return Environment(np.c_[r * np.cos(t), r * np.sin(t)], name=f"star{m}")


def comb(scale: float = 1.0, teeth: int = 4):
    """A comb of unit area (times scale²): a corridor with ``teeth`` rooms, 4·teeth + 4 vertices."""

    w = 1.0 / (2 * teeth + 1)
    ring = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]
    for k in range(teeth, 0, -1):
        x1 = (2 * k) * w
        x0 = (2 * k - 1) * w
        ring += [(x1 + w * 0.0, 1.0), (x1, 0.35), (x0, 0.35), (x0, 1.0)]
    ring += [(0.0, 1.0)]
    ring = [(scale * x, scale * y) for x, y in ring]
    env = Environment(ring, name=f"comb{teeth}")
    return env


def _robots(n: int, seed: int = 0):
    """n robots at a fixed density: the comb scaled so |A| = n/30, radii as in study 1."""
    env = comb(math.sqrt(n / 30.0), teeth=5)
    rng = np.random.default_rng(seed)
    x = uniform_points(env, n, rng)
    r = rng.uniform(0.05, 0.15, n)
    return env, x, r


def bench_geometry(repeats: int = 20) -> list[dict]:

    rows = []
    for m in (12, 50, 200, 500):
        env = _star(m)
        pts = uniform_points(env, 200, np.random.default_rng(m))

        def query(env=env, pts=pts):
            for p in pts:
                visibility_polygon(env, p)

        wall, cpu = _both(query, max(3, repeats // 4))
        rows.append(
            {
                "what": "visibility_polygon",
                "m": m,
                "wall_us": 1e6 * wall / len(pts),
                "cpu_us": 1e6 * cpu / len(pts),
            }
        )
        ref = _visilibity_time(env, pts)
        if ref is not None:
            rows.append({"what": "VisiLibity1 (reference)", "m": m, "wall_us": 1e6 * ref})
    for n in (10, 30, 100):
        env, x, r = _robots(n)
        wall, cpu = _both(lambda env=env, x=x, r=r: (cells(env, x, r), coverage(env, x, r)), repeats)
        rows.append(
            {"what": "cells + H", "n": n, "m": len(env.vertices), "wall_ms": 1e3 * wall, "cpu_ms": 1e3 * cpu}
        )
    return rows


def _visilibity_time(env, pts):
    """VisiLibity1 per query, if the optional ``visilibity`` package is installed (never required)."""
    try:
        import visilibity as vis  # an optional reference implementation, absent from most installs
    except ImportError:
        return None
    eps = 1e-9
    rings = [[vis.Point(float(x), float(y)) for x, y in ring] for ring in env.rings]
    outer = vis.Polygon(rings[0])
    holes = []
    for ring in rings[1:]:
        holes.append(vis.Polygon(ring))
    environment = vis.Environment([outer, *holes])
    queries = [vis.Point(float(x), float(y)) for x, y in pts]
    for q in queries:
        q.snap_to_boundary_of(environment, eps)
        q.snap_to_vertices_of(environment, eps)

    def run():
        for q in queries:
            vis.Visibility_Polygon(q, environment, eps)

    return median_seconds(run, 3) / len(queries)


def bench_control(repeats: int = 10) -> list[dict]:

    rows = []
    for n in (30, 100):
        env, x, r = _robots(n)
        laws = {
            "cells + n control vectors": VisibilityPowerController(escape=False),
            # the opt-in step check on local data only (controllers.local_check), robots taking turns
            "cells + n control vectors, line search": VisibilityPowerController(
                line_search=True, escape=False
            ),
            # both extensions: the certified step with the escape of idle robots
            "cells + n control vectors, escape + line search": VisibilityPowerController(
                line_search=True, escape=True
            ),
            # every robot checks its step every period: the check's full cost
            "cells + n control vectors, escape + line search, no turns": VisibilityPowerController(
                line_search=True, escape=True, take_turns=False
            ),
        }
        plain = None
        for what, law in laws.items():
            reach = view_reach(law, 0.05, float(np.max(r)))

            clocks = itertools.count()

            def step(env=env, x=x, r=r, law=law, reach=reach, clocks=clocks):
                # one visibility polygon per robot per step, shared by the cells and the views,
                # as the world loop does; each repeat a new period of the shared clock, since
                # who waits for a turn (and so what the check costs) changes with it
                vis = [visibility(env, p) for p in x]
                cells(env, x, r, vis)
                clock = next(clocks)
                views = local_views(env, x, r, visibilities=vis, period=0.05, clock=clock, reach=reach)
                # and the second message round, for a law that announces (controllers.base.announced)
                return [law(v) for v in announced(law, views)]

            wall, cpu = _both(step, repeats)
            plain = cpu if plain is None else plain
            rows.append(
                {"what": what, "n": n, "wall_ms": 1e3 * wall, "cpu_ms": 1e3 * cpu, "cpu_ratio": cpu / plain}
            )
    rows.extend(_tessellation_comparison(repeats))
    return rows


def _tessellation_comparison(repeats: int) -> list[dict]:
    """Visibility power tessellation against the geodesic power tessellation (study 3's claim)."""
    rows = []
    for n in (10, 30):
        env, x, r = _robots(n)
        res = benchmark_tessellation(env, x, r, repeats=max(3, repeats // 2))
        rows.append({"what": "tessellation: visibility vs geodesic", "n": n, **res})
    return rows


def benchmark_tessellation(env: Environment, positions, radii, repeats: int = 5) -> dict:
    """Median wall-clock seconds of the geodesic vs the visibility power tessellation, same configuration.

    Measured:

    - ``"visibility_power_cells"``: :func:`sim.geometry.cells` (Algorithm 1);
    - ``"geodesic_discs_and_arcs"``: geodesic distances, geodesic discs and the
      exact cell arcs, i.e. all the geodesic law needs;
    - ``"geodesic_power_cells"``: :func:`sim.geometry.geodesic_cells`, the full diagram with
      curved bisectors (default resolution).

    The per-environment reflex-vertex graph and the visibility polygons of the
    reflex vertices are built (and cached) before timing, since a robot would
    hold them as part of its map; the robots' own visibility polygons and
    geodesic discs are recomputed in every repeat.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> res = benchmark_tessellation(env, [(1.5, 0.5), (0.5, 1.5)], [0.8, 0.8], repeats=1)
    >>> sorted(res)
    ['geodesic_discs_and_arcs', 'geodesic_power_cells', 'n', 'repeats', 'visibility_power_cells']
    """
    x, r = validate_robots(env, positions, radii)
    graph = reflex_graph(env)
    for k in range(len(graph.points)):
        graph.visibility(k)

    def arcs_only():
        graph.memo.clear()  # no reuse of the previous repeat's sources
        discs = geodesic_discs(env, x, r)
        union_boundary_arcs([s for d in discs for s in d.sources])

    def full_cells():
        graph.memo.clear()
        geodesic_cells(env, x, r)

    timed = functools.partial(median_seconds, repeats=repeats, warm=False)
    return {
        "n": len(x),
        "repeats": int(repeats),
        "visibility_power_cells": timed(lambda: cells(env, x, r)),
        "geodesic_discs_and_arcs": timed(arcs_only),
        "geodesic_power_cells": timed(full_cells),
    }


SCALE_ROOMS = (4, 64, 144, 256)
"""The office grids of the scale suite: 2 x 2 to 16 x 16 rooms."""


def scale_deployment(rooms: int, seed: int = 0):
    """The scale suite's set-up: a square office grid of ``rooms`` rooms (a square number), 4 robots per room.

    The robots stand at uniform random points of their rooms, at least 0.05 from the walls, with
    sensing radii uniform in 0.2-0.35 of a room's side.  Returns (env, positions, radii).

    Examples
    --------
    >>> env, x, r = scale_deployment(4)
    >>> len(env.vertices), x.shape, bool(r.min() >= 0.2 and r.max() <= 0.35)
    (32, (16, 2), True)
    """
    side = math.isqrt(rooms)
    if side * side != rooms:
        raise InvalidParameter("bench scale", "rooms", f"must be a square number, got {rooms!r}")
    rng = np.random.default_rng(seed)
    x = room_points(side, side, 4, rng)
    return office_grid(side), x, rng.uniform(0.2, 0.35, len(x))


def bench_scale(repeats: int = 5, rooms=SCALE_ROOMS) -> list[dict]:
    """A control step and H on office grids, cpu and wall medians, total and per robot (module notes).

    The step is what a world does each control step: every robot's visibility polygon
    (exact within its own radius), the cells, the local views and the paper's law; H is
    ``coverage`` from the positions alone (it computes its own visibility polygons).
    The last row is the growth of both per-robot costs from the first grid to the last.
    """
    law = VisibilityPowerController()
    rows = []
    for count in rooms:
        env, x, r = scale_deployment(count)

        def step(env=env, x=x, r=r):
            vis = visibilities(env, x, r)
            cells(env, x, r, vis)
            return [law(v) for v in announced(law, local_views(env, x, r, visibilities=vis, period=0.05))]

        step_wall, step_cpu = _both(step, repeats)
        h_wall, h_cpu = _both(lambda env=env, x=x, r=r: coverage(env, x, r), repeats)
        n = len(x)
        rows.append(
            {
                "what": "office grid",
                "rooms": count,
                "vertices": len(env.vertices),
                "robots": n,
                "step_cpu_ms": 1e3 * step_cpu,
                "step_per_robot_ms": 1e3 * step_cpu / n,
                "H_cpu_ms": 1e3 * h_cpu,
                "H_per_robot_ms": 1e3 * h_cpu / n,
                "step_wall_ms": 1e3 * step_wall,
                "H_wall_ms": 1e3 * h_wall,
            }
        )
    if len(rows) > 1:
        first, last = rows[0], rows[-1]
        rows.append(
            {
                "what": f"growth per robot, {first['robots']} -> {last['robots']} robots",
                "step": last["step_per_robot_ms"] / first["step_per_robot_ms"],
                "H": last["H_per_robot_ms"] / first["H_per_robot_ms"],
            }
        )
    return rows


def bench_world() -> list[dict]:
    """The world suite: the cost of one control step of 30 robots, and the cross-check's ray rate."""
    return [benchmark_world()]


def bench_environment() -> Environment:
    """A concave room of unit area with one pillar, like the paper's study-1 domain (Fig. 9).

    Examples
    --------
    >>> round(bench_environment().area, 12), len(bench_environment().holes)
    (1.0, 1)
    """
    s = 1.0 / math.sqrt(1.0 - 0.25 - 0.0225)
    outer = [(0, 0), (1, 0), (1, 0.5), (0.5, 0.5), (0.5, 1), (0, 1)]
    hole = [(0.2, 0.2), (0.35, 0.2), (0.35, 0.35), (0.2, 0.35)]
    return Environment(
        [(s * a, s * b) for a, b in outer], holes=[[(s * a, s * b) for a, b in hole]], name="bench-room"
    )


def benchmark_world(
    n: int = 30,
    *,
    env: Environment | None = None,
    steps: int = 10,
    controller=None,
    config: WorldConfig | None = None,
    rays_points: int = 20,
    rays: int = 360,
    seed: int = 0,
) -> dict:
    """Medians of the cost of a control step for ``n`` robots, and the rays per second of the cross-check.

    The MuJoCo share is the physics time (``n_substeps`` calls of ``mj_step``)
    over the whole control step (sensing, local views, controller, physics).
    In ``sensing="rays"`` the ray casts are counted in ``sense_seconds``.
    ``rays_per_second`` times ``mj_multiRay`` alone, in :func:`sim.world.crosscheck`.

    Examples
    --------
    >>> out = benchmark_world(n=3, steps=2, rays_points=2, rays=32)
    >>> sorted(out)[:3], 0 < out["mujoco_share"] < 1
    (['control_step_seconds', 'controller', 'controller_seconds'], True)
    """
    env = env if env is not None else bench_environment()
    config = config if config is not None else WorldConfig()
    rng = np.random.default_rng(seed)
    law = controller if controller is not None else controllers.make("visibility-power", {})
    clearance = 2.0 * resolved(env, config.mjcf).robot_radius
    x = uniform_points(env, n, rng, margin=clearance)
    # radii so that Σ|B_i| is 1.2 |A|, as in study 1 (Σ|B_i| = 1.199)
    w = rng.uniform(0.7, 1.3, n)
    r = w * math.sqrt(1.2 * env.area / (math.pi * float(np.sum(w * w))))
    world = World(env, x, r, law, config=config)
    world.step()  # warm-up: compiles numba kernels, fills caches
    world.timing = StepTiming()
    for _ in range(steps):
        world.step()
    per = np.array(world.timing.per_step)
    total = per.sum(axis=1)
    check = crosscheck(env, points=rays_points, rays=rays, seed=seed)
    return {
        "environment": env.name,
        "n": n,
        "steps": steps,
        "substeps": config.n_substeps,
        "sensing": config.sensing,
        "control_step_seconds": float(np.median(total)),
        "sense_seconds": float(np.median(per[:, 0])),
        "controller_seconds": float(np.median(per[:, 1])),
        "mujoco_seconds": float(np.median(per[:, 2])),
        "mujoco_share": float(np.median(per[:, 2] / total)),
        "rays_per_second": check["rays_per_second"],
        "crosscheck_passed": check["passed"],
        "controller": repr(law),
    }


def run_suite(name: str, repeats: int = 20) -> list[dict]:
    """The rows of the suite ``name`` (one of :data:`SUITES`); ``repeats`` sets the geometry suite's repeats.

    The control suite uses half as many (at least 3), the scale suite a quarter (at least 3);
    the world suite has its own.
    """
    if name == "geometry":
        return bench_geometry(repeats)
    if name == "control":
        return bench_control(max(3, repeats // 2))
    if name == "world":
        return bench_world()
    if name == "scale":
        return bench_scale(max(3, repeats // 4))
    if name == "walls":
        return bench_walls()
    raise InvalidParameter("bench", "suite", f"must be one of {', '.join(SUITES)}, got {name!r}")


def machine() -> str:
    """The processor, core count and Python version, for the heading of a benchmark table.

    Examples
    --------
    >>> "cores, Python" in machine()
    True
    """
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def row_text(row: dict) -> str:
    """One benchmark row as ``key=value`` pairs, floats to four significant digits.

    Examples
    --------
    >>> row_text({"what": "cells + H", "n": 10, "wall_ms": 1.23456})
    'what=cells + H  n=10  wall_ms=1.235'
    """
    return "  ".join(f"{k}={f'{v:.4g}' if isinstance(v, float) else v}" for k, v in row.items())
