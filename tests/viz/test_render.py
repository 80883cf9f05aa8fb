"""Offscreen rendering: pixels where robots, cells, circles and trails are; MP4 output."""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.geometry import Environment
from sim.viz.render import RenderStyle, frame_indices, robot_colors, simplify_indices

# -- helpers without GL ------------------------------------------------------------------------------


def test_frame_indices_resample_at_fps():
    t = np.arange(0, 1.0 + 1e-12, 0.05)  # 21 samples, 20 Hz
    idx = frame_indices(t, fps=10)
    assert len(idx) == 11 and idx[0] == 0 and idx[-1] == 20
    assert np.all(np.diff(idx) == 2)
    idx = frame_indices(t, fps=30)  # faster than the samples: each sample shown 1-2 times
    assert len(idx) == 31 and idx[-1] == 20 and np.all(np.diff(idx) >= 0)
    assert len(frame_indices(t, fps=10, speed=2.0)) == 6
    with pytest.raises(ValueError):
        frame_indices([], fps=10)


@settings(max_examples=60, deadline=None)
@given(
    pts=st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=1, max_size=60),
    tol=st.floats(1e-3, 1.0),
)
def test_simplified_trails_stay_within_tolerance(pts, tol):
    p = np.array(pts, dtype=float)
    keep = simplify_indices(p, tol)
    assert keep[0] == 0 and keep[-1] == len(p) - 1 and np.all(np.diff(keep) > 0)
    for a, b in itertools.pairwise(keep):
        seg = p[b] - p[a]
        for q in p[a + 1 : b]:
            rel = q - p[a]
            length = math.hypot(*seg)
            d = math.hypot(*rel) if length == 0 else abs(seg[0] * rel[1] - seg[1] * rel[0]) / length
            # 1e-9: the same float expression as the implementation, up to summation order
            assert d <= tol + 1e-9


def test_robot_colors_are_distinct():
    c = robot_colors(30)
    d = np.linalg.norm(c[:, None, :3] - c[None, :, :3], axis=-1)
    np.fill_diagonal(d, np.inf)
    assert d.min() > 0.05


def test_style_rejects_bad_values():
    with pytest.raises(ValueError, match="cell_alpha"):
        RenderStyle(cell_alpha=0)
    with pytest.raises(ValueError, match="line_px"):
        RenderStyle(line_px=-1)


# -- GL ----------------------------------------------------------------------------------------------


def _gl_reason() -> str | None:
    """Why no offscreen GL context can be made here, or None if one can."""
    try:
        import mujoco

        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
        r = mujoco.Renderer(model, 32, 32)
        r.close()
    except Exception as exc:  # any GL failure (no EGL, no display) means: skip, and say why
        return f"no offscreen GL context with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}: {exc}"
    return None


_NO_GL = _gl_reason()
needs_gl = pytest.mark.skipif(_NO_GL is not None, reason=_NO_GL or "")


@dataclass
class Rec:
    """The Recording fields the renderer uses."""

    env: Environment
    radii: np.ndarray
    times: np.ndarray
    positions: np.ndarray
    coverage: np.ndarray | None = None
    max_coverage: float = 1.0

    def __post_init__(self):
        if self.coverage is None:  # the heads-up display's H(t): any curve will do here
            self.coverage = np.linspace(0.5, 0.8, len(self.times))


ENV = Environment([(0, 0), (2, 0), (2, 1), (0, 1)], name="strip")
# robot 0 moves left to right along y = 0.5; robot 1 sits still.
T = 11
X0 = np.c_[np.linspace(0.3, 0.7, T), np.full(T, 0.5)]
X1 = np.tile([1.5, 0.5], (T, 1))
REC = Rec(ENV, np.array([0.25, 0.3]), np.linspace(0.0, 1.0, T), np.stack([X0, X1], axis=1))
SIZE = (640, 320)


@pytest.fixture(scope="module", params=["floor", "gl"])
def frames(request):
    """Frame 10 rendered with and without the overlays (cells blended either way), and the pixel map."""
    from sim.viz.render import FrameRenderer

    out = {}
    for name, style in {
        "all": RenderStyle(cell_blend=request.param),
        "bare": RenderStyle(cells=False, sensing=False, trails=False),
    }.items():
        with FrameRenderer(REC, size=SIZE, style=style) as fr:
            out[name] = fr.render(10).astype(int)
            out["map"] = fr.world_to_pixel
            out["colors"] = fr.colors
            out["pixel"] = fr.pixel
            out["alpha"] = style.cell_alpha
            if name == "all":
                assert fr.cell_blend == request.param  # the mjcf model has a plain floor
    return out


def _at(img, fr_map, xy):
    c, r = fr_map(np.asarray(xy, dtype=float))
    return img[round(r), round(c)]


# Tolerances: 8-bit rounding of the colour, of the light-gain compensation and of alpha
# blending give a few levels; MuJoCo's lighting of flat, upward-facing geoms is exact otherwise.
LEVELS = 8


@needs_gl
def test_frame_shape_and_not_blank(frames):
    img = frames["all"]
    assert img.shape == (SIZE[1], SIZE[0], 3)
    assert img.std() > 10


@needs_gl
def test_robot_pixels_have_the_robot_colour(frames):
    img, fmap = frames["all"], frames["map"]
    for i, xy in enumerate((X0[10], X1[10])):
        want = 255 * frames["colors"][i, :3]
        got = _at(img, fmap, xy)
        # the body is a lit sphere, so only its top is exactly the colour; compare hue by distance
        others = [255 * frames["colors"][1 - i, :3], _at(frames["bare"], fmap, (1.0, 0.9))]
        assert np.linalg.norm(got - want) < min(np.linalg.norm(got - o) for o in others), (i, got, want)


@needs_gl
def test_cell_pixels_are_the_robot_colour_blended_over_the_floor(frames):
    img, bare, fmap = frames["all"], frames["bare"], frames["map"]
    alpha = frames["alpha"]
    # points inside each robot's cell, away from circles, trails and bodies
    probes = {0: (0.7, 0.62), 1: (1.5, 0.35)}
    for i, xy in probes.items():
        floor = _at(bare, fmap, xy)
        want = alpha * 255 * frames["colors"][i, :3] + (1 - alpha) * floor
        got = _at(img, fmap, xy)
        assert np.abs(got - want).max() <= LEVELS, (i, got, want, floor)
    # outside both sensing discs nothing is drawn over the floor
    outside = (1.1, 0.1)
    assert np.abs(_at(img, fmap, outside) - _at(bare, fmap, outside)).max() <= 1


@needs_gl
def test_sensing_circle_outline(frames):
    img, bare, fmap = frames["all"], frames["bare"], frames["map"]
    x, r = X1[10], 0.3
    on = _at(img, fmap, (x[0], x[1] - r))
    assert np.abs(on - 255 * frames["colors"][1, :3]).max() <= LEVELS
    # a few line widths outside the circle the floor is untouched
    off = (x[0], x[1] - r - 8 * frames["pixel"] * RenderStyle().line_px)
    assert np.abs(_at(img, fmap, off) - _at(bare, fmap, off)).max() <= 1


@needs_gl
def test_trail_polyline(frames):
    img, fmap = frames["all"], frames["map"]
    # halfway along robot 0's path (it passed there between frames 0 and 10)
    got = _at(img, fmap, (0.45, 0.5))
    assert np.abs(got - 255 * frames["colors"][0, :3]).max() <= LEVELS


@needs_gl
def test_trail_grows_with_time():
    from sim.viz.render import FrameRenderer

    with FrameRenderer(REC, size=SIZE, style=RenderStyle(cells=False, sensing=False)) as fr:
        early, late = fr.render(2).astype(int), fr.render(10).astype(int)
        col = 255 * fr.colors[0, :3]
        probe = fr.world_to_pixel(np.array([0.6, 0.5]))
    c, r = round(probe[0]), round(probe[1])
    assert np.abs(late[r, c] - col).max() <= LEVELS
    assert np.abs(early[r, c] - col).max() > 60  # not reached yet at frame 2 (x = 0.38)


@pytest.mark.slow
@needs_gl
def test_render_video_writes_h264_atomically(tmp_path):
    import imageio.v2 as imageio

    from sim.viz.frames import fitted_size
    from sim.viz.render import render_video

    out = tmp_path / "v.mp4"
    stats = render_video(REC, out, fps=10, size=(320, 160))
    assert stats.frames == 11 and out.exists() and stats.size == fitted_size(REC.env, (320, 160))
    reader = imageio.get_reader(out)
    meta = reader.get_meta_data()
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p") and meta["size"] == stats.size
    n = sum(1 for _ in reader)
    assert n == 11
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]


@pytest.mark.slow
@needs_gl
def test_render_video_interrupted_leaves_nothing(tmp_path):
    from sim.viz.render import render_video

    calls = []

    def cells_fn(env, positions, radii):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        from sim.geometry.partition import cells

        return cells(env, positions, radii)

    with pytest.raises(KeyboardInterrupt):
        render_video(REC, tmp_path / "v.mp4", fps=10, size=(320, 160), cells_fn=cells_fn)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@needs_gl
def test_still_frames_are_repeated_not_rendered(tmp_path):
    from sim.viz.render import render_video

    still = Rec(ENV, REC.radii, REC.times, np.repeat(REC.positions[:1], T, axis=0))
    stats = render_video(still, tmp_path / "s.mp4", fps=10, size=(320, 160))
    assert stats.frames == 11 and stats.rendered == 1


@needs_gl
def test_extra_overlay_hooks_draw_after_the_built_in_ones():
    """An ``overlays`` hook appends its own scene geom; frames without hooks are unchanged by the option."""
    import mujoco

    from sim.viz.render import FrameRenderer

    calls = []
    spot, colour = np.array([1.0, 0.2]), np.array([0.0, 0.0, 1.0, 1.0], dtype=np.float32)

    def square(scene, k):
        calls.append((k, scene.ngeom))
        geom = scene.geoms[scene.ngeom]
        size = np.array([0.05, 0.05, 1e-4])
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_BOX, size, [*spot, 0.01], np.eye(3).ravel(), colour)
        geom.specular = 0.0  # no highlight: the face shows its lit colour only
        scene.ngeom += 1

    style = RenderStyle(trails=False)
    with FrameRenderer(REC, size=SIZE, style=style) as fr:
        plain = fr.render(10)
        plain_geoms = fr.last_geoms
        probe = fr.world_to_pixel(spot)
    with FrameRenderer(REC, size=SIZE, style=style, overlays=[square]) as fr:
        hooked = fr.render(10)
        assert fr.last_geoms == plain_geoms + 1
        gain = fr.light_gain
    # the hook ran once, for frame 10, after the cells and sensing circles were in the scene
    assert len(calls) == 1 and calls[0][0] == 10 and calls[0][1] > 0
    c, r = round(probe[0]), round(probe[1])
    # the square is lit like every upward face: its pixels are the colour times the light gain
    want = np.clip(255 * colour[:3] * gain, 0, 255)
    assert np.abs(hooked[r, c].astype(int) - want).max() <= LEVELS
    assert np.abs(plain[r, c].astype(int) - want).max() > 60
    # away from the square the two frames are the same pixels
    mask = np.ones(plain.shape[:2], dtype=bool)
    mask[r - 20 : r + 21, c - 20 : c + 21] = False
    assert np.array_equal(plain[mask], hooked[mask])


@needs_gl
def test_render_frame_from_a_saved_model(tmp_path):
    """``model_xml`` lets a run directory's model.xml be rendered as saved."""
    from sim.viz.render import render_frame
    from sim.world import mjcf

    xml = mjcf.build(ENV, REC.positions[0], REC.radii)
    a = render_frame(REC, 5, size=(320, 160), model_xml=xml)
    b = render_frame(REC, 5, size=(320, 160))
    assert np.array_equal(a, b)


def test_module_does_not_need_gl_to_import():
    import subprocess
    import sys

    code = "import sim.viz.render, sys; print('mujoco' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=Path(__file__).parents[2]
    )
    assert out.returncode == 0 and out.stdout.strip() == "False", out.stderr


@needs_gl
def test_cells_from_the_worker_process_match_inline(tmp_path):
    """The worker process computes exactly the triangles the renderer would compute itself."""
    from sim.viz.cellworker import ProcessGeometry
    from sim.viz.render import FrameRenderer

    with FrameRenderer(REC, size=(320, 160)) as fr:
        pool = ProcessGeometry(fr)
        try:
            handles = [pool.submit(fr, k) for k in (0, 5, 10)]
            remote = [h.result() for h in handles]
        finally:
            pool.shutdown()
        assert pool.proc.returncode == 0
    with FrameRenderer(REC, size=(320, 160)) as fr:
        local = [fr.prepare(k) for k in (0, 5, 10)]
    for a, b in zip(remote, local, strict=True):
        assert len(a) == len(b)
        for ta, tb in zip(a, b, strict=True):
            np.testing.assert_array_equal(ta, tb)


@pytest.mark.slow
@needs_gl
def test_render_video_with_worker(tmp_path):
    from sim.viz.render import render_video

    stats = render_video(REC, tmp_path / "w.mp4", fps=10, size=(320, 160), worker=True)
    assert stats.frames == 11 and stats.cell_frames == stats.rendered == 11
    assert [p.name for p in tmp_path.iterdir()] == ["w.mp4"]


@needs_gl
@pytest.mark.parametrize("scale", [1e3, 1e5])
def test_a_map_in_millimetres_renders_as_the_same_map_in_metres(scale):
    """The top camera is orthographic, its fovy the view's height in length units: MuJoCo's compiler
    refused 180 or more, so no map taller than 180 units (millimetres, a 200 m plan) rendered."""
    from sim.viz.render import FrameRenderer

    big = Rec(
        Environment(ENV.outer * scale, name="strip"), REC.radii * scale, REC.times, REC.positions * scale
    )
    style = RenderStyle(hud=False)
    with FrameRenderer(REC, size=SIZE, style=style) as fr:
        small_img = fr.render(10).astype(int)
    with FrameRenderer(big, size=SIZE, style=style) as fr:
        big_img = fr.render(10).astype(int)
    # the same picture up to the rounding of a few edge pixels (colour levels, anti-aliasing)
    assert np.mean(np.abs(big_img - small_img) > LEVELS) < 0.01
