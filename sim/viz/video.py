"""H.264 MP4 video of a recorded run: which samples each frame shows, and the render-encode loop.

Rendering happens after the rollout, from a :class:`~sim.world.Recording`;
each frame is drawn by a :class:`~sim.viz.frames.FrameRenderer`.  Frames that
would look the same as the one before are encoded again, not re-rendered,
and during long videos the cells are computed ahead in a worker process
(:mod:`sim.viz.cellworker`), so geometry and rendering use both cores.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.errors import InvalidParameter
from sim.io import atomic_path
from sim.viz.cellworker import geometry_pool
from sim.viz.frames import FrameRenderer, Overlay, PixelOverlay, RenderStyle, fitted_size

__all__ = [
    "PREFETCH",
    "RenderStats",
    "frame_indices",
    "render_plan",
    "render_video",
    "video_writer",
]

PREFETCH = 8
"""Frames whose cells :func:`render_video` computes ahead of the one being rendered."""


@dataclass
class RenderStats:
    """Where the time of :func:`render_video` went (seconds) and how many frames it wrote.

    ``frames`` were encoded; ``rendered`` of them were drawn, the others repeat
    the frame before (no visible change, see ``RenderStyle.still_px``).

    Examples
    --------
    >>> RenderStats(frames=30, seconds=2.0).frames_per_second
    15.0
    """

    frames: int = 0
    rendered: int = 0
    size: tuple[int, int] = (0, 0)
    fps: int = 0
    seconds: float = 0.0
    geometry_seconds: float = 0.0
    render_seconds: float = 0.0
    encode_seconds: float = 0.0
    geoms_per_frame: float = 0.0
    dropped_geoms: int = 0
    cell_frames: int = 0

    @property
    def frames_per_second(self) -> float:
        """Throughput: frames rendered and encoded per wall-clock second."""
        return self.frames / self.seconds if self.seconds > 0 else float("nan")

    def as_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "frames": self.frames,
            "rendered": self.rendered,
            "size": list(self.size),
            "fps": self.fps,
            "seconds": self.seconds,
            "frames_per_second": self.frames_per_second,
            "geometry_seconds": self.geometry_seconds,
            "render_seconds": self.render_seconds,
            "encode_seconds": self.encode_seconds,
            "geoms_per_frame": self.geoms_per_frame,
            "dropped_geoms": self.dropped_geoms,
            "cell_frames": self.cell_frames,
        }


def frame_indices(times, fps: float, speed: float = 1.0) -> np.ndarray:
    """Recording indices shown by each video frame when playing ``speed`` simulated seconds per second.

    Video frame f shows simulated time ``t0 + f·speed/fps``, using the last
    recorded sample at or before that time; the last frame is the final sample.

    Examples
    --------
    >>> frame_indices([0.0, 0.5, 1.0], fps=4).tolist()
    [0, 0, 1, 1, 2]
    """
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or len(t) == 0:
        raise InvalidParameter("times must be a non-empty 1-d array")
    if not (fps > 0 and speed > 0):
        raise InvalidParameter(f"fps and speed must be positive, got fps={fps}, speed={speed}")
    span = float(t[-1] - t[0])
    count = math.floor(span * fps / speed + 1e-9) + 1
    want = t[0] + np.arange(count) * (speed / fps)
    idx = np.searchsorted(t, want + 1e-9 * max(1.0, abs(span)), side="right") - 1
    return np.clip(idx, 0, len(t) - 1)


def render_plan(positions, idx, still: float) -> list:
    """Per video frame, the recording index to render, or ``None`` to repeat the previous frame.

    A frame that would look the same as the one before (same sample, or no
    robot moved by more than ``still`` world units) is encoded again, not
    re-rendered.

    Examples
    --------
    >>> x = np.array([[[0.0, 0.0]], [[0.0, 0.0]], [[1.0, 0.0]]])
    >>> render_plan(x, [0, 0, 1, 2], still=0.1)
    [0, None, None, 2]
    """
    x = np.asarray(positions, dtype=float)
    plan, last = [], None
    for k in idx:
        k = int(k)
        same = last is not None and (k == last or np.abs(x[k] - x[last]).max() <= still)
        plan.append(None if same else k)
        if not same:
            last = k
    return plan


def video_writer(path, *, fps: int, crf: int = 23, preset: str = "superfast", faststart: bool = True):
    """An imageio writer of H.264 (libx264, yuv420p) frames to ``path``; close it when done.

    ``faststart`` moves the index to the front of the file (one more pass
    over it when closing) so players can start before the file is loaded.
    """
    import imageio.v2 as imageio  # lazy: imageio (and its ffmpeg) load only when a video is written

    params = ["-preset", preset, "-crf", str(crf)] + (["-movflags", "+faststart"] if faststart else [])
    return imageio.get_writer(
        path,
        format="FFMPEG",
        mode="I",
        fps=fps,
        codec="libx264",
        pixelformat="yuv420p",
        quality=None,
        macro_block_size=1,
        ffmpeg_log_level="error",
        output_params=params,
    )


def render_video(
    recording,
    path,
    *,
    fps: int = 30,
    size: tuple[int, int] = (1280, 720),
    frames: Sequence[int] | None = None,
    speed: float = 1.0,
    style: RenderStyle | None = None,
    model_xml: str | None = None,
    cells_fn: Callable | None = None,
    progress: Callable[[int, int], None] | None = None,
    crf: int = 23,
    preset: str = "superfast",
    worker: bool | None = None,
    overlays: Sequence[Overlay] = (),
    pixel_overlays: Sequence[PixelOverlay] = (),
    fit: bool = True,
) -> RenderStats:
    """Render ``recording`` to an H.264 (yuv420p) MP4 at ``path``, atomically.

    Parameters
    ----------
    recording : Recording
    path : path-like
        Output file; written to a temporary name and moved into place only when complete.
    fps : int
        Frames per second of the video.
    size : (int, int)
        Width and height; both even (yuv420p needs it).  With ``fit`` (default) they bound the
        frame, whose size is :func:`~sim.viz.style.fitted_size`: the aspect of A's bounding box
        plus the heads-up strip, even, as large as fits (no black side bars); else the frame is
        exactly ``size``.
    frames : sequence of int, optional
        Recording indices to show, one per video frame.  By default the
        recording is resampled at ``fps`` video frames per second, playing
        ``speed`` simulated seconds per second (see :func:`frame_indices`).
    style, model_xml, cells_fn, overlays, pixel_overlays
        As for :class:`~sim.viz.frames.FrameRenderer`.
    progress : callable, optional
        ``progress(done, total)`` after each frame.
    crf, preset : int, str
        libx264 quality (lower is better) and speed preset.  ``superfast`` at
        crf 23 costs ~14 ms of CPU per 1280x720 frame here, ``veryfast`` ~22 ms
        for files ~35% smaller.
    worker : bool, optional
        Compute the cells in a worker process, in parallel with rendering.
        ``None`` (default): when at least ``POOL_MIN_FRAMES`` frames are
        rendered with the default ``cells_fn``.

    Returns
    -------
    RenderStats
        Frame count and where the time went.

    Examples
    --------
    It needs a GL context, so this example is not a doctest::

        stats = render_video(recording, "video.mp4", fps=30, size=(1280, 720))
        assert stats.frames == len(frame_indices(recording.times, 30))
    """
    W, H = int(size[0]), int(size[1])
    if W % 2 or H % 2:
        raise InvalidParameter(f"video size must be even for yuv420p, got {W}x{H}")
    if fit:
        W, H = fitted_size(recording.env, (W, H), style)
    idx = frame_indices(recording.times, fps, speed) if frames is None else np.asarray(frames, dtype=int)
    if len(idx) == 0:
        raise InvalidParameter("no frames to render")
    stats = RenderStats(size=(W, H), fps=int(fps))
    t_start = time.perf_counter()
    with FrameRenderer(
        recording,
        size=(W, H),
        style=style,
        model_xml=model_xml,
        cells_fn=cells_fn,
        overlays=overlays,
        pixel_overlays=pixel_overlays,
    ) as fr:
        plan = render_plan(fr.positions, idx, fr.style.still_px * fr.pixel)
        with atomic_path(Path(path)) as tmp:
            writer = video_writer(tmp, fps=fps, crf=crf, preset=preset)
            try:
                pool = geometry_pool(fr, cells_fn, sum(k is not None for k in plan), worker)
                try:
                    _encode(fr, plan, idx, pool, writer, stats, progress)
                finally:
                    pool.shutdown()
            finally:
                writer.close()
        stats.dropped_geoms = fr.dropped_geoms
        stats.cell_frames = fr.cell_frames
    stats.seconds = time.perf_counter() - t_start
    return stats


def _encode(fr: FrameRenderer, plan: list, idx, pool, writer, stats: RenderStats, progress) -> None:
    """Render (or repeat) and encode the frames of ``plan``, ``PREFETCH`` frames' cells requested ahead.

    A repeated frame reuses the scene of the one before; its pixel overlays (the time and H of
    its own sample ``idx[f]``) are drawn again.
    """
    todo = iter([k for k in plan if k is not None])
    ahead: deque = deque()

    def refill():
        while len(ahead) < PREFETCH:
            k = next(todo, None)
            if k is None:
                return
            ahead.append(pool.submit(fr, k))

    base = None
    total_geoms = 0
    refill()
    for f, k in enumerate(plan):
        t0 = time.perf_counter()
        if k is not None:
            prepared = ahead.popleft().result()
            refill()
            t1 = time.perf_counter()
            base = fr.scene(k, prepared)
            stats.rendered += 1
            total_geoms += fr.last_geoms
        else:
            t1 = time.perf_counter()
        img = fr.decorate(base.copy(), int(idx[f])) if fr.pixel_overlays else base
        t2 = time.perf_counter()
        writer.append_data(img)
        t3 = time.perf_counter()
        stats.geometry_seconds += t1 - t0
        stats.render_seconds += t2 - t1
        stats.encode_seconds += t3 - t2
        stats.frames = f + 1
        if progress is not None:
            progress(f + 1, len(plan))
    stats.geoms_per_frame = total_geoms / max(stats.rendered, 1)
