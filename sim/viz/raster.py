"""The overlays of a frame drawn straight into its pixels: cells, sensing circles, trails and robot bodies.

With hundreds of robots the scene-geom overlays of :mod:`sim.viz.frames` cost
one draw call per triangle, ring and trail segment (1024 robots: ~10 000 geoms,
~0.4 s a frame).  Here every overlay is a set of closed polygons, filled by one
compiled even-odd scanline pass per frame; the cells, circles and trails go on
the pixels of the floor only (the walls stand over them, as in the GL scene),
the robot bodies on top.  Each pixel takes the colour of the last shape whose
polygon holds the pixel's centre; no blending is needed, since the cells do not
overlap and are drawn in the colour the floor blend of ``RenderStyle`` gives.

Nothing here imports mujoco; the kernels work in pixel units.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.geometry.arcs import chord_step
from sim.geometry.kernels.primitives import sort_head

__all__ = [
    "RasterOverlays",
    "annulus_outlines",
    "disc_outlines",
    "fill_outlines",
    "floor_mask",
    "region_outlines",
    "segment_outlines",
]


@numba.njit(cache=True)
def fill_outlines(img, allowed, edges, ptr, rgb):
    """Fill shape q, the closed curves ``edges[ptr[q]:ptr[q + 1]]`` (pixel units), even-odd, with ``rgb[q]``.

    A pixel (row, col) is filled when its centre (col + ½, row + ½) lies inside and
    ``allowed[row, col]``; shapes are drawn in order, so later ones cover earlier ones.
    """
    H, W = allowed.shape
    n = ptr.shape[0] - 1
    xs = np.empty(max(1, int(np.max(np.diff(ptr))) if n else 1))
    for q in range(n):
        a, b = ptr[q], ptr[q + 1]
        if b - a < 2:
            continue
        ylo = np.inf
        yhi = -np.inf
        for e in range(a, b):
            ylo = min(ylo, edges[e, 0, 1], edges[e, 1, 1])
            yhi = max(yhi, edges[e, 0, 1], edges[e, 1, 1])
        r0 = max(0, math.ceil(ylo - 0.5))
        r1 = min(H - 1, math.floor(yhi - 0.5))
        for r in range(r0, r1 + 1):
            y = r + 0.5
            m = 0
            for e in range(a, b):
                y0 = edges[e, 0, 1]
                y1 = edges[e, 1, 1]
                # half-open in y, so a vertex on the scanline counts once
                if (y0 <= y < y1) or (y1 <= y < y0):
                    x0 = edges[e, 0, 0]
                    xs[m] = x0 + (y - y0) * (edges[e, 1, 0] - x0) / (y1 - y0)
                    m += 1
            if m < 2:
                continue
            sort_head(xs, m)  # in place: a scanline crosses a handful of edges
            for s in range(0, m - 1, 2):
                c0 = max(0, math.ceil(xs[s] - 0.5))
                c1 = min(W - 1, math.ceil(xs[s + 1] - 0.5) - 1)
                for c in range(c0, c1 + 1):
                    if allowed[r, c]:
                        img[r, c, 0] = rgb[q, 0]
                        img[r, c, 1] = rgb[q, 1]
                        img[r, c, 2] = rgb[q, 2]


def _circle_points(center, radius, tol):
    """Points of a closed polygon within ``tol`` of the circle (pixel units), first point not repeated."""
    k = int(min(max(math.ceil(2 * math.pi / chord_step(radius, tol)), 8), 720)) if radius > tol else 8
    th = np.linspace(0.0, 2.0 * math.pi, k, endpoint=False)
    return np.c_[center[0] + radius * np.cos(th), center[1] + radius * np.sin(th)]


def _closed(points):
    """The edges (k, 2, 2) of the closed polygon through ``points``."""
    return np.stack([points, np.roll(points, -1, axis=0)], axis=1)


def _join(parts):
    """Edge lists per shape into (edges, ptr)."""
    ptr = np.zeros(len(parts) + 1, np.int64)
    ptr[1:] = np.cumsum([len(p) for p in parts])
    edges = np.concatenate(parts) if parts else np.empty((0, 2, 2))
    return edges.reshape(-1, 2, 2), ptr


def annulus_outlines(centers, radii, width, tol):
    """Per circle, the two curves bounding the ring of ``width`` around it (pixel units)."""
    parts = []
    for c, r in zip(centers, radii, strict=True):
        outer = _closed(_circle_points(c, r + width / 2, tol))
        inner = (
            _closed(_circle_points(c, max(r - width / 2, 0.0), tol)) if r > width / 2 else np.empty((0, 2, 2))
        )
        parts.append(np.concatenate([outer, inner]))
    return _join(parts)


def disc_outlines(centers, radius, tol):
    """Per centre, the polygon of a disc of ``radius`` (pixel units)."""
    return _join([_closed(_circle_points(c, radius, tol)) for c in centers])


def segment_outlines(points, ptr, width):
    """Per polyline (``points[ptr[i]:ptr[i+1]]``, pixel units) its segments as rectangles ``width`` wide.

    Each rectangle runs ``width / 2`` past both ends of its segment, like the box geoms of the GL trails,
    so consecutive segments overlap at the joints.  Returns (edges, ptr by polyline).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    ptr = np.asarray(ptr, np.int64)
    owner = np.repeat(np.arange(len(ptr) - 1), np.diff(ptr))
    same = owner[1:] == owner[:-1] if len(p) > 1 else np.zeros(0, bool)
    a, b, who = p[:-1][same], p[1:][same], owner[:-1][same]
    d = b - a
    ln = np.hypot(d[:, 0], d[:, 1])
    keep = ln > 0
    a, b, d, ln, who = a[keep], b[keep], d[keep], ln[keep], who[keep]
    u = d / ln[:, None] * (width / 2)
    v = np.c_[-u[:, 1], u[:, 0]]
    corners = np.stack([a - u - v, b + u - v, b + u + v, a - u + v], axis=1)  # (s, 4, 2)
    edges = np.stack([corners, np.roll(corners, -1, axis=1)], axis=2).reshape(-1, 2, 2)
    counts = np.bincount(who, minlength=len(ptr) - 1) * 4
    out_ptr = np.zeros(len(ptr), np.int64)
    out_ptr[1:] = np.cumsum(counts)
    return edges, out_ptr


def region_outlines(regions, tol):
    """All the regions' boundary edges in world units: segments, and arcs as chords within ``tol``.

    ``regions`` are :class:`~sim.geometry.discs.ArcRegion` (a cell's ``region``).  Returns
    (edges (e, 2, 2), ptr by region); the even-odd fill of a region's edges is the region.
    """
    segs = [np.asarray(g.segments, dtype=float).reshape(-1, 2, 2) for g in regions]
    arcs = [np.asarray(g.arcs, dtype=float).reshape(-1, 2) for g in regions]
    n = len(segs)
    seg_owner = np.repeat(np.arange(n), [len(a) for a in segs])
    arc_owner = np.repeat(np.arange(n), [len(a) for a in arcs])
    S = np.concatenate(segs) if n else np.empty((0, 2, 2))
    A = np.concatenate(arcs) if n else np.empty((0, 2))
    chords = np.empty((0, 2, 2))
    chord_owner = np.empty(0, np.int64)
    if len(A):
        radius = np.array([float(g.radius) for g in regions])[arc_owner]
        center = np.array([np.asarray(g.center, dtype=float) for g in regions]).reshape(-1, 2)[arc_owner]
        ratio = np.minimum(tol / radius, 1.0)
        step = np.where(ratio < 1.0, 2.0 * np.arccos(1.0 - ratio), math.pi / 2)
        k = np.maximum(1, np.ceil((A[:, 1] - A[:, 0]) / step).astype(np.int64))
        which = np.repeat(np.arange(len(A)), k)
        j = np.arange(len(which)) - np.repeat(np.cumsum(k) - k, k)
        t0, t1 = A[which, 0], A[which, 1]
        th0 = t0 + (t1 - t0) * j / k[which]
        th1 = t0 + (t1 - t0) * (j + 1) / k[which]
        c, r = center[which], radius[which]
        p0 = c + r[:, None] * np.c_[np.cos(th0), np.sin(th0)]
        p1 = c + r[:, None] * np.c_[np.cos(th1), np.sin(th1)]
        chords = np.stack([p0, p1], axis=1)
        chord_owner = arc_owner[which]
    owner = np.concatenate([seg_owner, chord_owner])
    order = np.argsort(owner, kind="stable")
    ptr = np.zeros(n + 1, np.int64)
    ptr[1:] = np.cumsum(np.bincount(owner, minlength=n))
    return np.concatenate([S, chords])[order], ptr


def _translated(rel, rel_ptr, centers):
    """Shapes given relative to their centres (edges ``rel``, ``rel_ptr`` per shape) moved to ``centers``."""
    owner = np.repeat(np.arange(len(rel_ptr) - 1), np.diff(rel_ptr))
    return rel + np.asarray(centers, dtype=float)[owner][:, None, :], rel_ptr


class RasterOverlays:
    """The raster overlays of one recording at one view (see the module notes).

    Parameters
    ----------
    positions : ndarray, shape (T, n, 2)
    radii : ndarray, shape (n,)
        Sensing radii (world units); rings are drawn for the finite ones.
    to_pixel : callable
        World points (..., 2) to pixel coordinates (column, row), an affine map with ``pixel``
        world units per pixel.
    pixel : float
    colors : ndarray, shape (n, 3)
        The robots' colours as shown (0-1), for circles, trails and bodies.
    cell_rgb : ndarray, shape (n, 3)
        The cells' colours as shown (0-1).
    widths : (float, float, float)
        Line width, drawing tolerance and smallest body radius, in pixels.
    trail_keep : list of ndarray
        Per robot, the recording indices of its simplified trajectory.
    floor : ndarray, shape (H, W), bool
        Where the floor shows.
    show : (bool, bool, bool)
        Draw the cells, the sensing circles, the trails.
    """

    def __init__(
        self, *, positions, radii, to_pixel, pixel, colors, cell_rgb, widths, trail_keep, floor, show
    ):
        self.positions = positions
        self.to_pixel = to_pixel
        self.pixel = float(pixel)
        line, tol, body = widths
        self.line = float(line)
        self.tol_px = float(tol)
        self.show = show
        self.floor = np.ascontiguousarray(floor, dtype=bool)
        self.anywhere = np.ones_like(self.floor)
        self.rgb = np.clip(np.round(255 * np.asarray(colors, dtype=float)[:, :3]), 0, 255).astype(np.uint8)
        self.cell_rgb = np.clip(np.round(255 * np.asarray(cell_rgb, dtype=float)[:, :3]), 0, 255).astype(
            np.uint8
        )
        finite = np.flatnonzero(np.isfinite(radii))
        self.ringed = finite
        self.rings = annulus_outlines(
            np.zeros((len(finite), 2)), np.asarray(radii)[finite] / self.pixel, line, tol
        )
        n = positions.shape[1]
        self.bodies = disc_outlines(np.zeros((n, 2)), float(body), tol)
        # the simplified trails as one sorted key per (robot, index), to cut them at a frame at once
        lens = [len(kp) for kp in trail_keep]
        self.trail_robot = np.repeat(np.arange(n), lens)
        self.trail_index = np.concatenate(trail_keep) if n else np.empty(0, np.int64)
        self.trail_ptr = np.zeros(n + 1, np.int64)
        self.trail_ptr[1:] = np.cumsum(lens)
        self.trail_key = self.trail_robot * (len(positions) + 1) + self.trail_index

    def trails(self, k: int):
        """Every robot's simplified trajectory up to recording index ``k``, as (points, ptr by robot)."""
        n = self.positions.shape[1]
        stride = len(self.positions) + 1
        upto = np.searchsorted(self.trail_key, np.arange(n) * stride + k, side="right")
        count = upto - self.trail_ptr[:-1]
        rank = np.arange(len(self.trail_key)) - np.repeat(self.trail_ptr[:-1], np.diff(self.trail_ptr))
        take = rank < np.repeat(count, np.diff(self.trail_ptr))
        idx, who = self.trail_index[take], self.trail_robot[take]
        # the current position ends each trail unless it is a kept point already
        last = np.where(count > 0, self.trail_index[np.maximum(upto - 1, 0)], -1)
        extra = np.flatnonzero(last != k)
        idx = np.concatenate([idx, np.full(len(extra), k)])
        who = np.concatenate([who, extra])
        order = np.argsort(who, kind="stable")
        ptr = np.zeros(n + 1, np.int64)
        ptr[1:] = np.cumsum(np.bincount(who, minlength=n))
        return self.positions[idx[order], who[order]], ptr

    def layers(self, k: int, cells):
        """The shapes of frame ``k`` in drawing order: (edges in pixels, ptr, colours, on the floor only)."""
        xy = self.positions[k]
        centers = self.to_pixel(xy)
        out = []
        cells_on, rings_on, trails_on = self.show
        if cells_on and cells is not None:
            edges, ptr = cells
            out.append((self.to_pixel(edges), ptr, self.cell_rgb, True))
        if rings_on and len(self.ringed):
            edges, ptr = _translated(*self.rings, centers[self.ringed])
            out.append((edges, ptr, self.rgb[self.ringed], True))
        if trails_on:
            pts, ptr = self.trails(k)
            edges, eptr = segment_outlines(self.to_pixel(pts), ptr, self.line)
            out.append((edges, eptr, self.rgb, True))
        edges, ptr = _translated(*self.bodies, centers)
        out.append((edges, ptr, self.rgb, False))
        return out

    def paint(self, img, k: int, cells=None):
        """Draw frame ``k``'s overlays into ``img`` (H, W, 3) uint8; ``cells`` = :func:`region_outlines`."""
        for edges, ptr, rgb, on_floor in self.layers(k, cells):
            if len(ptr) > 1 and ptr[-1] > 0:
                fill_outlines(
                    img,
                    self.floor if on_floor else self.anywhere,
                    np.ascontiguousarray(edges, dtype=float),
                    np.ascontiguousarray(ptr, dtype=np.int64),
                    np.ascontiguousarray(rgb, dtype=np.uint8),
                )
        return img


def floor_mask(background, floor_rgb) -> np.ndarray:
    """The pixels of ``background`` (H, W, 3) uint8 showing the floor colour ``floor_rgb`` (0-1), to 2 levels."""
    return (np.abs(background.astype(int) - np.round(255 * np.asarray(floor_rgb))) <= 2).all(axis=2)
