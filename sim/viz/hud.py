"""The heads-up display of a video frame: a strip under the map with the time, H(t), its live plot and a scale bar.

The strip is part of the frame (the view of :mod:`sim.viz.frames` leaves it below the map), so
nothing of A is hidden, and it is drawn into the pixels after the scene, the same way for the
scene-geom and the raster overlays.  Everything that does not change between frames (the strip's
background, the scale bar and its label, the plot's frame and its C_max line, the whole H curve
with, per pixel, the first sample that reaches it) is drawn once; a frame then costs a copy of
the strip, two short strings of cached glyphs and one comparison over the plot's pixels.

Text is DejaVu Sans Mono (shipped with matplotlib), each glyph rasterised once per size by
matplotlib's Agg and kept as an alpha mask; the font is monospaced, so a string is its glyphs
side by side.

Examples
--------
>>> nice_length(0.27), nice_length(3.4), nice_length(80.0)
(0.2, 5.0, 100.0)
>>> hud_height(1280), hud_height(320)
(84, 30)
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = ["HUD_MIN_PX", "Hud", "glyph", "hud_height", "nice_length", "text_mask"]

HUD_MIN_PX = 30
"""Smallest height of the strip, in pixels (two lines of ~11-pixel text)."""

HUD_FRACTION = 0.065
"""Height of the strip as a fraction of the frame's width (84 pixels at 1280 wide)."""

SCALE_FRACTION = 0.2
"""The scale bar is the round length (1, 2 or 5 × 10^k) nearest, in ratio, to this fraction of the frame's width."""

INK = np.array([34, 34, 34], dtype=float)
PAPER = np.array([244, 244, 242], dtype=np.uint8)
CURVE = np.array([31, 119, 180], dtype=np.uint8)
MARK = np.array([214, 39, 40], dtype=np.uint8)
GUIDE = np.array([150, 150, 150], dtype=np.uint8)


def hud_height(width: int) -> int:
    """Rows of the strip under a map ``width`` pixels wide: ``HUD_FRACTION`` of it, even, at least ``HUD_MIN_PX``."""
    return max(HUD_MIN_PX, 2 * round(HUD_FRACTION * width / 2))


def nice_length(target: float) -> float:
    """The length 1, 2 or 5 × 10^k nearest to ``target`` in ratio (the scale bar's length).

    Examples
    --------
    >>> nice_length(1.0), nice_length(1.5), nice_length(0.0031)
    (1.0, 2.0, 0.002)
    """
    if not (target > 0 and math.isfinite(target)):
        raise ValueError(f"a scale bar needs a positive finite length, got {target}")
    k = math.floor(math.log10(target))
    options = [m * 10.0**j for j in (k - 1, k, k + 1) for m in (1, 2, 5)]
    best = min(options, key=lambda v: abs(math.log(v / target)))
    return float(f"{best:.12g}")


@functools.lru_cache(maxsize=512)
def glyph(char: str, rows: int) -> np.ndarray:
    """The alpha mask (rows, cols) float in [0, 1] of one character in a text line ``rows`` pixels high.

    Examples
    --------
    >>> m = glyph("8", 20)
    >>> m.shape[0], bool(m.max() > 0.9), bool(glyph(" ", 20).max() == 0)
    (20, True, True)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # lazy: matplotlib only for the text
    from matplotlib.figure import Figure

    em = 0.8 * rows
    cols = max(1, math.ceil(0.61 * em))
    dpi = 100
    fig = Figure(figsize=(cols / dpi, rows / dpi), dpi=dpi)
    fig.patch.set_alpha(0.0)
    fig.text(0.0, 0.24, char, fontsize=em * 72 / dpi, family="DejaVu Sans Mono", va="baseline", ha="left")
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba(), dtype=float)[..., 3] / 255.0


def text_mask(text: str, rows: int) -> np.ndarray:
    """The alpha mask of ``text`` in a line ``rows`` pixels high: its glyphs side by side.

    Examples
    --------
    >>> text_mask("t = 1 s", 20).shape == (20, 7 * glyph("t", 20).shape[1])
    True
    """
    if not text:
        return np.zeros((rows, 0))
    return np.concatenate([glyph(c, rows) for c in text], axis=1)


def _blend(img, mask, top, left, ink=INK) -> None:
    """Alpha-blend ``ink`` into ``img`` (H, W, 3) uint8 through ``mask`` at (top, left), clipped to the image."""
    h = min(mask.shape[0], img.shape[0] - top)
    w = min(mask.shape[1], img.shape[1] - left)
    if h <= 0 or w <= 0:
        return
    a = mask[:h, :w, None]
    region = img[top : top + h, left : left + w].astype(float)
    img[top : top + h, left : left + w] = np.round(region * (1 - a) + ink * a).astype(np.uint8)


def _first_reach(points, shape, radius) -> np.ndarray:
    """Per pixel of ``shape``, the first index k whose polyline ``points[:k + 1]`` (pixel centres) covers it.

    A pixel is covered when its centre is within ``radius`` of the polyline; pixels never covered
    hold ``len(points)``.
    """
    rows, cols = shape
    first = np.full(shape, len(points), dtype=np.int64)
    step = 0.25
    pts, labels = [points[:1]], [np.zeros(1, np.int64)]
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        m = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        s = np.arange(1, m + 1)[:, None] / m
        pts.append(a + s * (b - a))
        labels.append(np.full(m, i + 1, np.int64))
    p, lab = np.concatenate(pts), np.concatenate(labels)
    reach = math.ceil(radius)
    for dr in range(-reach, reach + 1):
        for dc in range(-reach, reach + 1):
            r = np.floor(p[:, 1]).astype(np.int64) + dr
            c = np.floor(p[:, 0]).astype(np.int64) + dc
            ok = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
            ok &= np.hypot(c + 0.5 - p[:, 0], r + 0.5 - p[:, 1]) <= radius
            np.minimum.at(first, (r[ok], c[ok]), lab[ok])
    return first


class Hud:
    """The strip of a frame (W, H): rows ``H - height`` to ``H``, under the map; call it to draw frame k.

    Parameters
    ----------
    size : (int, int)
        The frame's width and height in pixels.
    height : int
        Rows of the strip (:func:`hud_height`).
    pixel : float
        World units per pixel of the map.
    times, coverage : ndarray, shape (T,)
        The recording's sample times (s) and H(t).
    max_coverage : float
        C_max (``nan`` or not positive: unknown, H is shown without a percentage).
    units : str or None
        The environment's length unit, for the scale bar's label.

    Attributes
    ----------
    scale_length : float
        The scale bar's length in world units; ``scale_px`` its drawn length in pixels and
        ``scale_box`` its (top, left, rows, cols).
    plot_box : (int, int, int, int)
        (top, left, rows, cols) of the H plot's drawing area.
    h_range : (float, float)
        The H values at the bottom and the top of ``plot_box``.

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 21)
    >>> hud = Hud((320, 240), 30, pixel=0.01, times=t, coverage=0.5 + 0.1 * t, max_coverage=1.0, units="m")
    >>> img = np.zeros((240, 320, 3), np.uint8)
    >>> hud(img, 20)
    >>> hud.scale_length, bool((img[:210] == 0).all()), bool((img[210:] > 0).all())
    (0.5, True, True)
    """

    def __init__(self, size, height, *, pixel, times, coverage, max_coverage, units):
        W, H = int(size[0]), int(size[1])
        self.size, self.height, self.top = (W, H), int(height), H - int(height)
        self.times = np.asarray(times, dtype=float)
        self.coverage = np.asarray(coverage, dtype=float)
        cmax = float(max_coverage)
        self.max_coverage = cmax if math.isfinite(cmax) and cmax > 0 else None
        s = self.height
        self.pad = max(2, round(0.1 * s))
        self.line = (s - 2 * self.pad) // 2
        self.strip = np.empty((s, W, 3), np.uint8)
        self.strip[:] = PAPER
        right = self._plot(W - self.pad)
        right = self._scale_bar(right - 2 * self.pad, pixel, units)
        self.text_cols = right - 2 * self.pad
        self.decimals = 2 if len(self.times) < 2 or np.min(np.diff(self.times)) >= 0.01 else 3

    # -- the parts drawn once ------------------------------------------------------------------------

    def _plot(self, right: int) -> int:
        """Frame, C_max line and the H curve's first-reach map, in the plot ending at column ``right``."""
        cols = max(24, round(0.2 * self.size[0]))
        rows = self.height - 2 * self.pad
        left = right - cols
        self.plot_box = (self.pad, left, rows, cols)
        self.strip[self.pad : self.pad + rows, left:right] = 255
        self.strip[self.pad : self.pad + rows, [left, right - 1]] = GUIDE
        self.strip[[self.pad, self.pad + rows - 1], left:right] = GUIDE
        h = self.coverage
        lo = float(np.min(h)) if len(h) else 0.0
        hi = max(float(np.max(h)) if len(h) else 1.0, self.max_coverage or -math.inf)
        span = max(hi - lo, 1e-9 * max(1.0, abs(hi)))
        self.h_range = (lo - 0.08 * span, hi + 0.08 * span)
        if self.max_coverage is not None:
            row = round(self.plot_point(self.times[0], self.max_coverage)[1] - 0.5)
            dashed = np.arange(left + 2, right - 2)
            self.strip[row, dashed[(dashed // 3) % 2 == 0]] = GUIDE
        pts = np.array([self.plot_point(t, v) for t, v in zip(self.times, h, strict=True)]).reshape(-1, 2)
        width = max(1.0, rows / 22)
        self.first = _first_reach(pts - [left, self.pad], (rows, cols), width / 2 + 0.25)
        self.mark = max(1, round(width))
        return left

    def plot_point(self, t: float, h: float) -> tuple[float, float]:
        """Strip coordinates (column, row; pixel centres at +0.5) of the point (t, H) of the plot."""
        top, left, rows, cols = self.plot_box
        t0, t1 = (float(self.times[0]), float(self.times[-1])) if len(self.times) else (0.0, 1.0)
        lo, hi = self.h_range
        x = left + 1.5 + (cols - 3) * ((t - t0) / (t1 - t0) if t1 > t0 else 1.0)
        y = top + 1.5 + (rows - 3) * (hi - h) / (hi - lo)
        return float(x), float(y)

    def _scale_bar(self, right: int, pixel: float, units) -> int:
        """The scale bar and its label, ending at column ``right``; returns the column where they start."""
        W = self.size[0]
        self.scale_length = nice_length(SCALE_FRACTION * W * pixel)
        self.scale_px = round(self.scale_length / pixel)
        label = f"{self.scale_length:g}" + (f" {units}" if units else "")
        mask = text_mask(label, self.line)
        thick = max(2, round(self.line / 4))
        left = right - max(self.scale_px, mask.shape[1])
        bar_left = left + (right - left - self.scale_px) // 2
        bar_top = self.pad + self.line + (self.line - thick) // 2
        self.scale_box = (bar_top, bar_left, thick, self.scale_px)
        self.strip[bar_top : bar_top + thick, bar_left : bar_left + self.scale_px] = INK.astype(np.uint8)
        _blend(self.strip, mask, self.pad, left + (right - left - mask.shape[1]) // 2)
        return left

    def mark_time(self, t: float, rgb=GUIDE) -> None:
        """Mark time ``t`` on the plot with a vertical dotted line in every frame (an event, say).

        Examples
        --------
        >>> t = np.linspace(0.0, 2.0, 21)
        >>> hud = Hud((320, 240), 30, pixel=0.01, times=t, coverage=0.5 + 0.1 * t, max_coverage=1.0, units=None)
        >>> before = hud.strip.copy()
        >>> hud.mark_time(1.0, rgb=(255, 0, 0))
        >>> col = {int(c) for c in np.argwhere((hud.strip != before).any(axis=2))[:, 1]}
        >>> col == {math.floor(hud.plot_point(1.0, 0.5)[0])}
        True
        """
        top, _, rows, _ = self.plot_box
        col = math.floor(self.plot_point(t, self.h_range[0])[0])
        dotted = np.arange(top + 1, top + rows - 1)
        self.strip[dotted[dotted % 2 == 0], col] = np.asarray(rgb, dtype=np.uint8)

    # -- per frame -----------------------------------------------------------------------------------

    def lines(self, k: int) -> tuple[str, str]:
        """The two text lines of sample ``k``: the time, and H (with its share of C_max when known)."""
        t, h = float(self.times[k]), float(self.coverage[k])
        first = f"t = {t:.{self.decimals}f} s"
        if self.max_coverage is None:
            return first, f"H = {h:.4f}"
        share = 100.0 * h / self.max_coverage
        for second in (f"H = {h:.4f} ({share:.1f}% of C_max)", f"H = {h:.4f} ({share:.1f}%)", f"H = {h:.3f}"):
            if len(second) * glyph("0", self.line).shape[1] <= self.text_cols:
                break
        return first, second

    def __call__(self, img: np.ndarray, k: int) -> None:
        """Draw the strip of sample ``k`` into the bottom rows of ``img`` (H, W, 3) uint8, in place."""
        strip = self.strip.copy()
        top, left, rows, cols = self.plot_box
        area = strip[top : top + rows, left : left + cols]
        area[self.first <= k] = CURVE
        x, y = self.plot_point(self.times[k], self.coverage[k])
        c, r, m = math.floor(x), math.floor(y), self.mark
        strip[max(r - m, 0) : r + m + 1, max(c - m, 0) : c + m + 1] = MARK
        for j, text in enumerate(self.lines(k)):
            _blend(strip, text_mask(text, self.line), self.pad + j * self.line, self.pad)
        img[self.top :] = strip
