"""The video's heads-up strip (time, H(t), its plot, the scale bar) and the frame size that follows A."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.geometry import Environment
from sim.viz.hud import CURVE, INK, MARK, Hud, hud_height, nice_length
from sim.viz.style import RenderStyle, fitted_size, framed_box, strip_rows
from tests.viz.test_render import REC, Rec, needs_gl

T = np.linspace(0.0, 4.0, 81)
H = 0.55 + 0.3 * (1 - np.exp(-T))  # a rising H(t), like the law's


def _hud(size=(640, 400), pixel=0.01, units="m", cmax=0.9):
    return Hud(size, hud_height(size[0]), pixel=pixel, times=T, coverage=H, max_coverage=cmax, units=units)


def _frame(hud, k):
    img = np.zeros((hud.size[1], hud.size[0], 3), np.uint8)
    hud(img, k)
    return img


def test_nice_lengths_are_1_2_5_times_a_power_of_ten_within_a_factor_of_1_6():
    for target in np.geomspace(1e-4, 1e5, 200):
        v = nice_length(float(target))
        mantissa = v / 10 ** math.floor(math.log10(v) + 1e-12)
        assert round(mantissa, 9) in (1.0, 2.0, 5.0)
        # 1-2-5 steps are at most x2.5 apart, so the nearest in ratio is within sqrt(2.5)
        assert 1 / math.sqrt(2.5) - 1e-12 <= v / target <= math.sqrt(2.5) + 1e-12


@pytest.mark.parametrize("size", [(1280, 720), (640, 360), (320, 240)])
def test_the_scale_bar_is_its_stated_length_in_pixels(size):
    pixel = 0.0123
    hud = _hud(size, pixel)
    img = _frame(hud, 40)
    top, left, rows, cols = hud.scale_box
    row = img[hud.top + top + rows // 2]
    ink = np.flatnonzero(np.abs(row.astype(int) - INK).max(axis=1) <= 2)
    run = ink[(ink >= left - 1) & (ink <= left + cols)]
    # the bar is one run of ink columns; its length is the round length over the pixel size, to a pixel
    assert len(run) == run[-1] - run[0] + 1
    assert abs(len(run) - hud.scale_length / pixel) <= 1
    # about a fifth of the frame's width (1-2-5 steps: within a factor sqrt(2.5))
    assert 0.2 / 1.6 <= len(run) / size[0] <= 0.2 * 1.6


def test_the_time_and_h_text_change_between_frames_and_nothing_else_above_the_strip():
    hud = _hud()
    a, b = _frame(hud, 10), _frame(hud, 11)
    assert (a[: hud.top] == 0).all() and (b[: hud.top] == 0).all()  # the map is left alone
    text = slice(hud.pad, hud.pad + 2 * hud.line), slice(hud.pad, hud.pad + hud.text_cols)
    strip_a, strip_b = a[hud.top :], b[hud.top :]
    assert (strip_a[text] != strip_b[text]).any()
    assert hud.lines(10)[0] == f"t = {T[10]:.2f} s" and hud.lines(11)[0] == f"t = {T[11]:.2f} s"
    assert hud.lines(10)[1].startswith(f"H = {H[10]:.4f} ({100 * H[10] / 0.9:.1f}%")
    assert (_frame(hud, 10) == a).all()  # the same sample draws the same pixels


def test_the_plot_ends_at_the_current_h():
    hud = _hud()
    top, left, rows, cols = hud.plot_box
    lo, hi = hud.h_range
    for k in (5, 40, 80):
        strip = _frame(hud, k)[hud.top :]
        mark = np.argwhere((strip == MARK).all(axis=2))
        # the marker's centre pixel holds the point (t_k, H_k) of the plot's axes
        r, c = mark.mean(axis=0)
        want_c = left + 1.5 + (cols - 3) * (T[k] - T[0]) / (T[-1] - T[0])
        want_r = top + 1.5 + (rows - 3) * (hi - H[k]) / (hi - lo)
        assert abs(c + 0.5 - want_c) <= 1 and abs(r + 0.5 - want_r) <= 1
        # the curve reaches the marker and nothing right of it
        curve = np.argwhere((strip == CURVE).all(axis=2))
        assert curve[:, 1].max() <= c + hud.mark + 1 and curve[:, 1].min() <= left + 3
    # without a known C_max, H is shown alone
    assert _hud(cmax=float("nan")).lines(3)[1] == f"H = {H[3]:.4f}"


BOXES = {
    "tall": Environment([(0, 0), (1, 0), (1, 5), (0, 5)]),
    "wide": Environment([(0, 0), (6, 0), (6, 1), (0, 1)]),
    "square": Environment([(0, 0), (3, 0), (3, 3), (0, 3)]),
    "L": Environment([(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)]),
}


@pytest.mark.parametrize("name", sorted(BOXES))
@pytest.mark.parametrize("bound", [(1280, 720), (320, 240), (720, 1280), (642, 642), (16, 16), (320, 40)])
@pytest.mark.parametrize("hud", [True, False])
def test_the_frame_takes_the_aspect_of_a_within_the_bound(name, bound, hud):
    env = BOXES[name]
    W, H_ = fitted_size(env, bound, RenderStyle(hud=hud))
    assert W % 2 == 0 and H_ % 2 == 0 and W <= bound[0] and H_ <= bound[1]
    strip = strip_rows(RenderStyle(hud=hud), W, H_)
    assert strip == (hud_height(W) if hud and H_ >= 2 * hud_height(W) else 0)
    xmin, ymin, xmax, ymax = framed_box(env)
    aspect = (xmax - xmin) / (ymax - ymin)
    # the map's aspect to the rounding of its sides to even pixels
    assert abs(W / (H_ - strip) - aspect) <= 2.5 * aspect / min(W, H_ - strip) + 2.5 / (H_ - strip)
    # and as large as fits: one side meets the bound (rounded down to even)
    assert W == 2 * (bound[0] // 2) or H_ == 2 * (bound[1] // 2)


@needs_gl
@pytest.mark.parametrize("overlay", ["geoms", "raster"])
def test_the_strip_is_drawn_in_both_overlay_paths_and_the_map_is_not_black(overlay):
    from sim.viz.frames import FrameRenderer

    size = fitted_size(REC.env, (640, 400))
    with FrameRenderer(REC, size=size, style=RenderStyle(overlay=overlay)) as fr:
        img = fr.render(10)
        hud = fr.hud
        scale = hud.scale_length / fr.pixel
    assert img.shape == (size[1], size[0], 3)
    assert (img[hud.top :] == _frame(hud, 10)[hud.top :]).all()
    assert abs(hud.scale_px - scale) <= 0.5
    # no black bars: every column and row of the map shows the floor, a wall or an overlay
    assert (img[: hud.top].max(axis=2) > 40).mean() > 0.999


@needs_gl
def test_a_video_frame_shows_its_own_time_even_when_the_scene_repeats(tmp_path):
    import imageio.v2 as imageio

    from sim.viz.render import render_video

    still = Rec(REC.env, REC.radii, REC.times, np.repeat(REC.positions[:1], len(REC.times), axis=0))
    out = tmp_path / "s.mp4"
    stats = render_video(still, out, fps=10, size=(320, 240))
    assert stats.rendered == 1 and stats.frames == len(REC.times)
    frames = [f for f in imageio.get_reader(out)]  # the reader has no finite len for list()
    strip = stats.size[1] - hud_height(stats.size[0])
    assert np.abs(frames[0][strip:].astype(int) - frames[-1][strip:]).max() > 100  # the strip changed
    # the map did not: H.264 (crf 23) moves a pixel here and there by a few levels, on average under 1
    assert np.abs(frames[0][: strip - 4].astype(int) - frames[-1][: strip - 4]).mean() < 1.0
