"""The wall-building benchmark: floor plans of thousands of vertices (thin walls, or one staircase outline
as an occupancy grid gives), built into a MuJoCo model.

Each measurement runs in a fresh (spawned) process, so that its peak resident set is the build's
own: the MJCF document (:func:`sim.world.mjcf.build`) and ``mujoco.MjModel.from_xml_string``.
"""

from __future__ import annotations

import math
import multiprocessing
import resource
import time

import numpy as np

from sim.geometry.environment import Environment
from sim.world.mjcf import build

__all__ = ["WALL_PLANS", "bench_walls", "benchmark_walls", "staircase_room", "wall_plan"]

WALL_PLANS = (16_000, 20_000)
"""Vertex counts of the plans of ``bench walls`` (the targets: 16,000 in 30 s and 2 GiB, 20,000 in 10 s and
1 GB)."""


def wall_plan(vertices: int) -> Environment:
    """A square hall with a grid of thin walls, ``vertices`` vertices in all (rounded down to 4 + 4k).

    Walls 1.2 long and 0.05 thick, every other one turned by 90°, on a grid of spacing 2: much thinner
    than the wall pieces (0.02 · diam(A)), so every piece behind them must be thinned, as in a real plan.

    Examples
    --------
    >>> env = wall_plan(404)
    >>> len(env.vertices), len(env.holes)
    (404, 100)
    """
    k = max(0, (int(vertices) - 4) // 4)
    side = max(1, math.ceil(math.sqrt(k)))
    holes = []
    for j in range(k):
        cx, cy = 2.0 * (j % side) + 1.5, 2.0 * (j // side) + 1.5
        hx, hy = (0.6, 0.025) if (j % side + j // side) % 2 else (0.025, 0.6)
        holes.append([(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)])
    size = 2.0 * side + 1.0
    return Environment([(0, 0), (size, 0), (size, size), (0, size)], holes, name=f"wall-plan-{4 + 4 * k}")


def staircase_room(vertices: int) -> Environment:
    """A round room as an occupancy grid outlines it: one ring of unit steps, about ``vertices`` vertices.

    Examples
    --------
    >>> len(staircase_room(400).vertices) <= 400
    True
    """
    radius = max(2, int(vertices) // 8)
    for _ in range(2):  # rows where the outline steps by more than one cell have fewer vertices: rescale
        ring = _staircase(radius)
        radius = max(2, int(radius * int(vertices) / len(ring)))
    ring = _staircase(radius)
    while len(ring) > int(vertices) and radius > 2:
        radius -= 1
        ring = _staircase(radius)
    return Environment(ring, name=f"staircase-room-{len(ring)}")


def _staircase(radius: int) -> np.ndarray:
    """The outline of the cells of a disc of ``radius`` cells, without collinear vertices."""
    x = np.arange(radius + 1)
    y = np.floor(np.sqrt(radius**2 - x**2))
    pts = []
    for i in range(radius):
        if i == 0 or y[i] != y[i - 1]:
            pts.append((x[i], y[i]))
        if y[i + 1] != y[i]:
            pts.append((x[i + 1], y[i]))
    q = np.array(pts, dtype=float)
    ring = np.concatenate([q, q[::-1] * [1, -1], q * [-1, -1], q[::-1] * [-1, 1]])
    keep = np.ones(len(ring), dtype=bool)
    keep[1:] = np.any(ring[1:] != ring[:-1], axis=1)
    return ring[keep]


def _measure(vertices: int, queue, kind: str = "walls") -> None:
    import mujoco  # lazy: only the spawned child loads MuJoCo

    env = wall_plan(vertices) if kind == "walls" else staircase_room(vertices)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    xml = build(env)
    t1 = time.perf_counter()
    model = mujoco.MjModel.from_xml_string(xml)
    t2 = time.perf_counter()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    queue.put(
        {
            "what": f"wall build (MJCF + MjModel), {env.name}",
            "vertices": len(env.vertices),
            "wall_geoms": int(sum(1 for g in range(model.ngeom) if model.geom(g).name.startswith("wall"))),
            "mjcf_seconds": t1 - t0,
            "compile_seconds": t2 - t1,
            "build_seconds": t2 - t0,
            "peak_rss_mib": peak / 1024.0,
            "rss_before_build_mib": before / 1024.0,
        }
    )


def benchmark_walls(vertices: int, kind: str = "walls") -> dict:
    """Seconds and peak resident set (MiB) of building the walls of :func:`wall_plan` ``(vertices)``
    (``kind="walls"``) or :func:`staircase_room` (``kind="staircase"``).

    Examples
    --------
    >>> row = benchmark_walls(44)
    >>> row["vertices"], row["build_seconds"] > 0
    (44, True)
    """
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    child = ctx.Process(target=_measure, args=(int(vertices), queue, kind))
    child.start()
    row = queue.get()
    child.join()
    return row


def bench_walls(plans=WALL_PLANS) -> list[dict]:
    """The walls suite: one row per plan size and kind."""
    return [
        benchmark_walls(v, kind) for kind in ("walls", "staircase") for v in np.atleast_1d(plans).tolist()
    ]
