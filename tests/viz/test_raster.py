"""Raster overlays (sim/viz/raster.py): the scanline fill against shapely, and frames against the GL overlays."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

from sim.geometry import office_grid, room_points
from sim.viz.raster import fill_outlines, region_outlines, segment_outlines
from sim.viz.render import RenderStyle
from tests.viz.test_render import LEVELS, REC, SIZE, Rec, _at, needs_gl

ROOT = Path(__file__).resolve().parents[2]

# -- the fill, without GL --------------------------------------------------------------------------


def _filled(polys, size=(64, 48)):
    """Fill shapely polygons (pixel units), each in its own colour index, with the raster kernel."""
    W, H = size
    img = np.zeros((H, W, 3), np.uint8)
    parts = []
    for p in polys:
        rings = [p.exterior, *p.interiors]
        parts.append(
            np.concatenate(
                [np.stack([np.asarray(r.coords)[:-1], np.asarray(r.coords)[1:]], axis=1) for r in rings]
            )
        )
    ptr = np.zeros(len(parts) + 1, np.int64)
    ptr[1:] = np.cumsum([len(p) for p in parts])
    rgb = np.array([[10 * (q + 1)] * 3 for q in range(len(polys))], np.uint8)
    fill_outlines(img, np.ones((H, W), bool), np.concatenate(parts), ptr, rgb)
    return img[:, :, 0]


def test_fill_matches_pixel_centres_inside_the_polygon():
    """A pixel is filled iff its centre is inside (even-odd, holes included); later shapes cover earlier."""
    ring = shapely.Polygon(
        [(3.3, 2.7), (50.2, 5.1), (40.7, 40.3), (20.1, 30.6), (5.5, 44.4)],
        [[(20.2, 10.1), (30.3, 12.2), (25.1, 20.3)]],
    )
    square = shapely.box(30.3, 20.3, 60.0, 47.0)
    img = _filled([ring, square])
    H, W = img.shape
    cy, cx = np.mgrid[0:H, 0:W] + 0.5
    in_ring = shapely.contains_xy(ring, cx, cy)
    in_square = shapely.contains_xy(square, cx, cy)
    want = np.where(in_square, 20, np.where(in_ring, 10, 0))
    # a centre exactly on an edge may go either way; none of these lies on one
    assert np.array_equal(img, want)


def test_segment_rectangles_cover_their_segments():
    edges, ptr = segment_outlines(np.array([(5.0, 5.0), (30.0, 20.0), (30.0, 40.0)]), np.array([0, 3]), 4.0)
    assert ptr.tolist() == [0, 8]
    img = _filled([shapely.Polygon(edges[k * 4 : k * 4 + 4, 0]) for k in range(2)])
    for t in np.linspace(0, 1, 11):
        for a, b in (((5, 5), (30, 20)), ((30, 20), (30, 40))):
            x, y = np.add(a, t * np.subtract(b, a))
            assert img[int(y), int(x)] > 0


def test_region_outlines_fill_the_cells():
    """The outline of a cell (segments + chorded arcs) encloses its area, to the chord error.

    A chord within ``tol`` of its arc cuts off a circular segment of at most (2/3)·tol·chord, so the
    outline falls short of the cell by less than tol·(the arcs' length) ≤ tol·2πr.
    """
    from sim.geometry import cells

    env = office_grid(2)
    x = room_points(2, 2, 3, np.random.default_rng(0))
    cs = cells(env, x, np.full(len(x), 0.3))
    edges, ptr = region_outlines([c.region for c in cs], 1e-4)
    for k, c in enumerate(cs):
        e = edges[ptr[k] : ptr[k + 1]]
        # Green's theorem over the outline (orientation-free pieces: the region is on their left)
        area = 0.5 * np.sum(e[:, 0, 0] * e[:, 1, 1] - e[:, 1, 0] * e[:, 0, 1])
        assert c.area - 1e-4 * 2 * np.pi * 0.3 <= area <= c.area + 1e-12


# -- frames ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def raster_frames():
    from sim.viz.render import FrameRenderer

    out = {}
    for name, style in {
        "raster": RenderStyle(overlay="raster"),
        "geoms": RenderStyle(overlay="geoms"),
        "bare": RenderStyle(cells=False, sensing=False, trails=False, overlay="geoms"),
    }.items():
        with FrameRenderer(REC, size=SIZE, style=style) as fr:
            out[name] = fr.render(10).astype(int)
            out["raster_mode_" + name] = fr.raster
            out["map"], out["colors"], out["alpha"] = fr.world_to_pixel, fr.colors, style.cell_alpha
            out["geoms_" + name] = fr.last_geoms
    return out


@needs_gl
def test_raster_overlays_have_the_colours_of_the_gl_ones(raster_frames):
    f = raster_frames
    img, bare, fmap = f["raster"], f["bare"], f["map"]
    assert f["raster_mode_raster"] and not f["raster_mode_geoms"] and f["geoms_raster"] == 0
    # cell fill: the robot colour blended over the floor
    for i, xy in {0: (0.7, 0.62), 1: (1.5, 0.35)}.items():
        want = f["alpha"] * 255 * f["colors"][i, :3] + (1 - f["alpha"]) * _at(bare, fmap, xy)
        assert np.abs(_at(img, fmap, xy) - want).max() <= LEVELS
    # sensing circle, trail and bodies in the robot colour; the floor untouched outside the discs
    # the ring's centre line, half a pixel inwards: _at rounds to the nearest pixel index, and the
    # raster ring's chords lie up to tolerance_px inside the true circle
    half = 0.5 / (fmap(np.array([1.0, 0.0]))[0] - fmap(np.array([0.0, 0.0]))[0])
    assert np.abs(_at(img, fmap, (1.5, 0.5 - 0.3 + half)) - 255 * f["colors"][1, :3]).max() <= LEVELS
    assert np.abs(_at(img, fmap, (0.45, 0.5)) - 255 * f["colors"][0, :3]).max() <= LEVELS
    assert np.abs(_at(img, fmap, REC.positions[10, 1]) - 255 * f["colors"][1, :3]).max() <= LEVELS
    assert np.abs(_at(img, fmap, (1.1, 0.1)) - _at(bare, fmap, (1.1, 0.1))).max() <= 1


@needs_gl
def test_raster_frame_is_the_gl_frame_but_at_edges(raster_frames):
    """The two overlays differ only where a shape's edge crosses a pixel (and on the shaded bodies)."""
    differ = np.abs(raster_frames["raster"] - raster_frames["geoms"]).max(axis=2) > LEVELS
    assert differ.mean() < 0.02


def _many_robots():
    env = office_grid(5)
    x0 = room_points(5, 5, 4, np.random.default_rng(9), margin=0.1)
    steps = np.linspace(0, 1, 6)[:, None, None] * np.array([0.05, -0.03])
    return Rec(env, np.random.default_rng(9).uniform(0.2, 0.35, len(x0)), np.linspace(0, 0.5, 6), x0 + steps)


@needs_gl
def test_many_robots_take_the_raster_overlays_and_the_worker_agrees():
    from sim.viz.cellworker import ProcessGeometry
    from sim.viz.render import FrameRenderer

    rec = _many_robots()
    with FrameRenderer(rec, size=(320, 240)) as fr:
        assert fr.raster and fr.n == 100
        pool = ProcessGeometry(fr)
        try:
            remote = pool.submit(fr, 3).result()
        finally:
            pool.shutdown()
        frame_remote = fr.render(3, remote)
    with FrameRenderer(rec, size=(320, 240)) as fr:
        local = fr.prepare(3)
        frame_local = fr.render(3)
    np.testing.assert_array_equal(remote[0], local[0])
    np.testing.assert_array_equal(remote[1], local[1])
    assert np.array_equal(frame_remote, frame_local)


@pytest.mark.slow
@needs_gl
def test_the_worker_does_not_deadlock_when_requests_and_results_outgrow_the_pipes():
    """1024 robots: 8 requests ahead are 128 kB (a pipe holds 64 kB) and each result is larger still."""
    code = """
import numpy as np
from sim.experiments.bench import scale_deployment
from sim.viz.cellworker import ProcessGeometry
from sim.viz.render import FrameRenderer
from tests.viz.test_render import Rec
env, x, r = scale_deployment(256)
rec = Rec(env, r, np.linspace(0, 0.7, 8), np.repeat(x[None], 8, axis=0) + np.linspace(0, 0.01, 8)[:, None, None])
with FrameRenderer(rec, size=(320, 240)) as fr:
    pool = ProcessGeometry(fr)
    try:
        handles = [pool.submit(fr, k) for k in range(8)]
        print(sum(len(h.result()[1]) - 1 for h in handles))
    finally:
        pool.shutdown()
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert int(done.stdout.split()[-1]) == 8 * 1024  # every frame's cells came back, one region per robot
