"""Offscreen MuJoCo rendering of a recorded run: single frames, H.264 MP4 video, and their benchmark.

The public names of the drawing modules, in one place:

* :mod:`sim.viz.frames`: :class:`FrameRenderer` (one frame, the overlays as
  render-time hooks: scene geoms, then pixels), :class:`RenderStyle`, :func:`render_frame`,
  :func:`fitted_size` (the frame size that takes A's aspect);
* :mod:`sim.viz.video`: :func:`render_video`, :class:`RenderStats`,
  :func:`frame_indices`;
* :mod:`sim.viz.shapes`: :func:`simplify_indices` and the other drawing geometry;
* :mod:`sim.viz.colours`: :func:`robot_colors`.

and :func:`benchmark` / :func:`benchmark_office`, the throughput of rendering and encoding a
real run (a bundled scenario, or 1024 robots in 256 rooms).

Importing this module is cheap: mujoco and imageio load when a frame is
first rendered or written.  MUJOCO_GL must name a working backend before
mujoco is first imported; ``import sim`` picks ``egl`` unless the user chose one.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

import controllers
from sim.errors import RenderError
from sim.experiments.bench import scale_deployment
from sim.experiments.run import build_world
from sim.experiments.scenario import load_scenario
from sim.viz.cellworker import POOL_MIN_FRAMES
from sim.viz.colours import robot_colors
from sim.viz.frames import (
    CAMERA_NAME,
    FrameRenderer,
    Overlay,
    PixelOverlay,
    RenderStyle,
    fitted_size,
    render_frame,
)
from sim.viz.shapes import simplify_indices
from sim.viz.video import RenderStats, frame_indices, render_video, video_writer
from sim.world import MJCFOptions, World, WorldConfig

__all__ = [
    "CAMERA_NAME",
    "POOL_MIN_FRAMES",
    "FrameRenderer",
    "Overlay",
    "PixelOverlay",
    "RenderError",
    "RenderStats",
    "RenderStyle",
    "benchmark",
    "benchmark_office",
    "fitted_size",
    "frame_indices",
    "render_frame",
    "render_video",
    "robot_colors",
    "simplify_indices",
]


def benchmark(
    scenario: str = "study1",
    *,
    duration: float = 10.0,
    size: tuple[int, int] = (1280, 720),
    repeats: int = 2,
) -> dict:
    """Throughput of rendering + H.264 encoding at ``size`` on a real run of a bundled scenario.

    The scenario (default: study 1, 30 robots) is simulated for ``duration``
    seconds, then every recorded sample is rendered once, three ways (medians
    over ``repeats``, frames per wall-clock second):

    * ``precomputed``: render + encode, the cells triangulated beforehand (the
      scene-geom and GL cost alone);
    * ``inline``: :func:`render_video` computing each frame's cells in this process;
    * ``worker``: :func:`render_video` with the cells computed in a worker process.

    Also reported: per-frame seconds of cells, scene + render and encode, and
    scene geoms per frame.  Each repeat measures all three ways, one after
    the other, so slow spells of a shared machine hit them alike.

    Examples
    --------
    It needs a GL context, so this example is not a doctest::

        out = benchmark("study1", duration=10.0)
        print(out["fps_precomputed"], out["fps_inline"], out["fps_worker"])
    """
    rec = build_world(load_scenario(scenario)).run(duration)
    return {"scenario": scenario, **_throughput(rec, None, size, repeats)}


def benchmark_office(
    rooms: int = 256, *, duration: float = 2.0, size: tuple[int, int] = (1280, 720), repeats: int = 2
) -> dict:
    """:func:`benchmark` on a swarm the size of the ``bench scale`` suite: 4 robots in each of ``rooms`` rooms.

    The deployment is :func:`sim.experiments.bench.scale_deployment` (1024 robots in 256 rooms by
    default), run for ``duration`` seconds under the paper's law with room-sized bodies and walls
    (the diam(A)-relative MJCF defaults would make them as big as a room) and the default gain,
    which is scale-free (a rate on the covered area's gradient).  Every
    frame is rendered (``still_px=0``: no frame repeats the one before); at this size the
    overlays are drawn into the pixels (:mod:`sim.viz.raster`).

    Examples
    --------
    It needs a GL context, so this example is not a doctest::

        out = benchmark_office(256)
        print(out["robots"], out["fps_precomputed"], out["fps_inline"], out["fps_worker"])
    """
    env, x, r = scale_deployment(rooms)
    config = WorldConfig(mjcf=MJCFOptions(robot_radius=0.02, wall_height=0.3, wall_thickness=0.05))
    # clear of the walls by more than a body: the deployment's margin is 0.05 from the walls
    world = World(env, x, r, controllers.make("visibility-power", {}), config=config)
    rec = world.run(duration)
    return {"scenario": env.name, **_throughput(rec, world.xml, size, repeats, RenderStyle(still_px=0))}


def _throughput(rec, model_xml, size, repeats, style=None) -> dict:
    """The measurements of :func:`benchmark` on the recording ``rec``."""
    idx = np.arange(len(rec.times))
    rows = {"precomputed": [], "inline": [], "worker": []}
    parts = {"cells": [], "render": [], "encode": [], "geoms": []}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(repeats):
            with FrameRenderer(rec, size=size, model_xml=model_xml, style=style) as fr:
                fps, part = _precomputed(fr, idx, Path(tmp) / f"p{rep}.mp4")
                overlay = "raster" if fr.raster else "geoms"
            rows["precomputed"].append(fps)
            for key, value in part.items():
                parts[key].append(value)
            for mode, worker in (("inline", False), ("worker", True)):
                st = render_video(
                    rec,
                    Path(tmp) / f"{mode}{rep}.mp4",
                    frames=idx,
                    size=size,
                    worker=worker,
                    model_xml=model_xml,
                    style=style,
                )
                rows[mode].append(st.frames / st.seconds)
    return {
        "robots": len(rec.radii),
        "overlay": overlay,
        "size": list(size),
        "frames": len(idx),
        "repeats": repeats,
        "fps_precomputed": float(np.median(rows["precomputed"])),
        "fps_inline": float(np.median(rows["inline"])),
        "fps_worker": float(np.median(rows["worker"])),
        "cells_seconds_per_frame": float(np.median(parts["cells"])),
        "render_seconds_per_frame": float(np.median(parts["render"])),
        "encode_seconds_per_frame": float(np.median(parts["encode"])),
        "geoms_per_frame": float(np.median(parts["geoms"])),
    }


def _precomputed(fr: FrameRenderer, idx, path: Path) -> tuple[float, dict]:
    """Frames per second of rendering + encoding ``idx`` with the cells computed first; per-frame parts."""
    fr.render(0)  # warm-up: GL context, numba kernels
    t0 = time.perf_counter()
    prepared = {int(k): fr.prepare(int(k)) for k in idx}
    cells = (time.perf_counter() - t0) / len(idx)
    writer = video_writer(path, fps=30, faststart=False)
    t_render = t_encode = 0.0
    geoms = 0
    t0 = time.perf_counter()
    for k in idx:
        a = time.perf_counter()
        img = fr.render(int(k), prepared[int(k)])
        b = time.perf_counter()
        writer.append_data(img)
        t_render += b - a
        t_encode += time.perf_counter() - b
        geoms += fr.last_geoms
    writer.close()
    fps = len(idx) / (time.perf_counter() - t0)
    n = len(idx)
    return fps, {"cells": cells, "render": t_render / n, "encode": t_encode / n, "geoms": geoms / n}
