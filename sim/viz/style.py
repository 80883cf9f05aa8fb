"""How a frame looks and what it frames: :class:`RenderStyle`, the view of A, and the frame size that fits A.

Nothing here imports mujoco.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.errors import InvalidParameter
from sim.viz.hud import hud_height
from sim.world import resolved

__all__ = [
    "OVERLAYS",
    "RASTER_MIN_ROBOTS",
    "RenderStyle",
    "fitted_size",
    "framed_box",
    "strip_rows",
    "view_of",
]

RASTER_MIN_ROBOTS = 100
"""From this many robots on, ``RenderStyle(overlay="auto")`` draws the overlays into the pixels."""

OVERLAYS = ("auto", "geoms", "raster")
"""How the overlays are drawn: scene geoms, into the pixels, or by the robot count (``RASTER_MIN_ROBOTS``)."""


@dataclass(frozen=True)
class RenderStyle:
    """What the overlays show and how thick they are.

    Attributes
    ----------
    cells, sensing, trails : bool
        Draw each robot's cell, sensing circle, trajectory so far.
    cell_alpha : float
        Opacity of the cell fill.
    cell_blend : {"floor", "gl"}
        How the translucent fill is made.  ``"floor"`` (default): cells lie on
        the uniform floor inside A, where nothing else is under them, so the
        blend α·colour + (1 − α)·floor is computed once and drawn opaque; the
        pixels are the same as GL blending gives, at half the fill cost (MuJoCo
        draws a transparent geom in two passes).  Falls back to ``"gl"`` when
        the model has no geom named ``floor``.  ``"gl"``: GL alpha blending.
    trail_tolerance_px : float
        Largest distance between a drawn trajectory and the recorded one, in pixels.
    line_px : float
        Width of sensing circles and trajectories, in pixels.
    tolerance_px : float
        Largest distance between a drawn polygon or polyline and the true curve, in pixels.
    margin : float
        Empty border around the environment's bounding box, as a fraction of its size.
    robot_px : float
        Smallest drawn radius of a robot's body, in pixels (bodies smaller than
        that are enlarged in the picture only).
    still_px : float
        :func:`sim.viz.video.render_video` repeats the previous frame instead of
        rendering when no robot has moved by more than this many pixels since
        it (0: render every frame that shows a new sample).
    overlay : {"auto", "geoms", "raster"}
        ``"geoms"``: the overlays are MuJoCo scene geoms.  ``"raster"``: they are
        filled into the frame's pixels (:mod:`sim.viz.raster`; needs a plain floor,
        else geoms are used), robot bodies as flat discs.  ``"auto"``: raster from
        ``RASTER_MIN_ROBOTS`` robots on.
    hud : bool
        Draw the strip under the map (:mod:`sim.viz.hud`): time, H(t) as a number and a live
        plot, a scale bar in the environment's unit.

    Examples
    --------
    >>> RenderStyle(cell_alpha=0)
    Traceback (most recent call last):
    ...
    sim.errors.InvalidParameter: RenderStyle.cell_alpha must be a positive number, got 0
    """

    cells: bool = True
    sensing: bool = True
    trails: bool = True
    cell_alpha: float = 0.35
    cell_blend: str = "floor"
    line_px: float = 2.5
    tolerance_px: float = 0.75
    trail_tolerance_px: float = 1.0
    margin: float = 0.04
    robot_px: float = 6.0
    still_px: float = 0.1
    overlay: str = "auto"
    hud: bool = True

    def __post_init__(self):
        if self.overlay not in OVERLAYS:
            raise InvalidParameter(f"RenderStyle.overlay must be one of {OVERLAYS}, got {self.overlay!r}")
        if self.cell_blend not in ("floor", "gl"):
            raise InvalidParameter(f"RenderStyle.cell_blend must be 'floor' or 'gl', got {self.cell_blend!r}")
        for name in ("cell_alpha", "line_px", "tolerance_px", "trail_tolerance_px", "robot_px"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and v > 0 and math.isfinite(v)):
                raise InvalidParameter(f"RenderStyle.{name} must be a positive number, got {v!r}")
        if not 0 < self.cell_alpha <= 1:
            raise InvalidParameter(f"RenderStyle.cell_alpha must be in (0, 1], got {self.cell_alpha}")
        if not (isinstance(self.still_px, int | float) and 0 <= self.still_px < 1):
            raise InvalidParameter(f"RenderStyle.still_px must be in [0, 1) pixels, got {self.still_px!r}")
        if not 0 <= self.margin < 1:
            raise InvalidParameter(f"RenderStyle.margin must be in [0, 1), got {self.margin}")


def framed_box(env) -> tuple[float, float, float, float]:
    """The bounding box (xmin, ymin, xmax, ymax) a frame shows: A's, with the walls around it."""
    # frame the walls too: they stand outside A, as thick as the default MJCF makes them
    walls = resolved(env)
    pad = walls.margin + walls.thickness
    xmin, ymin, xmax, ymax = env.bounds
    return xmin - pad, ymin - pad, xmax + pad, ymax + pad


def view_of(env, size: tuple[int, int], margin: float, strip: int = 0) -> tuple[np.ndarray, float]:
    """Centre and vertical extent (world units) of the view of an image of ``size``.

    The top ``H - strip`` rows frame A and its walls (with ``margin``); the bottom ``strip``
    rows are left below them for the heads-up display.
    """
    W, H = size
    xmin, ymin, xmax, ymax = framed_box(env)
    width, height = xmax - xmin, ymax - ymin
    rows = H - strip
    pixel = max(height, width * rows / W) * (1 + 2 * margin) / rows
    return np.array([(xmin + xmax) / 2, (ymin + ymax) / 2 - strip * pixel / 2]), pixel * H


def fitted_size(env, bound: tuple[int, int], style: RenderStyle | None = None) -> tuple[int, int]:
    """The frame size for ``env`` within ``bound``: A's aspect plus the strip, even, as large as fits.

    The map (A's bounding box with its walls and ``style.margin``) keeps its aspect; the
    heads-up strip (``style.hud``, :func:`sim.viz.hud.hud_height` rows) goes under it.  The
    frame is the widest one whose width and height are even and within ``bound``
    (width, height): a wide A fills the bound's width, a tall one its height.  Both sides are
    even because H.264 (yuv420p) needs it.

    Examples
    --------
    >>> from sim.geometry import Environment
    >>> square = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> wide = Environment([(0, 0), (4, 0), (4, 1), (0, 1)])
    >>> fitted_size(square, (1280, 720)), fitted_size(wide, (1280, 720))
    ((676, 720), (1280, 442))
    >>> fitted_size(square, (1280, 720), RenderStyle(hud=False))
    (720, 720)
    """
    style = style or RenderStyle()
    xmin, ymin, xmax, ymax = framed_box(env)
    aspect = (xmax - xmin) / (ymax - ymin)
    Wb, Hb = 2 * (int(bound[0]) // 2), 2 * (int(bound[1]) // 2)
    rows = max(2, 2 * round(Wb / aspect / 2))
    frame = rows + strip_rows(style, Wb, rows + hud_height(Wb))
    if frame <= Hb:
        return Wb, frame  # as wide as the bound
    # as tall as the bound: the widest even width whose map (above the strip) is at least that wide
    w = Wb
    while w > 2 and w > (Hb - strip_rows(style, w, Hb)) * aspect + 1:
        w -= 2
    return w, Hb


def strip_rows(style: RenderStyle, width: int, height: int) -> int:
    """Rows of the heads-up strip in a frame (width, height): none without ``style.hud``, or when it
    would take more than half the frame.

    Examples
    --------
    >>> strip_rows(RenderStyle(), 1280, 720), strip_rows(RenderStyle(), 320, 40)
    (84, 0)
    """
    rows = hud_height(width)
    return rows if style.hud and height >= 2 * rows else 0
