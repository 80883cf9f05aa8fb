"""Compiled exposed boundary of the union of visibility discs: H (eq. 2) and its uniform gradient (eq. 29).

The robots' visibility polygons are packed into flat arrays: ``V`` (all
vertices), ``L`` (the label of the piece starting at each vertex: a wall edge
index or ``FRONTIER``), ``vstart`` (run boundaries), and the centres and radii
``cx, cy, cr``.  Neighbour lists are in CSR form (``nb_ptr, nb_idx``).

The pieces of ∂C_i, segments and arcs, are split at every crossing with the
other discs' curves, and each sub-piece is classified by testing the points a
distance ``eps`` to either side of its midpoint.  Those tests step at most half
way to another disc's boundary that crosses their line within ``eps`` (a frontier
grazing a wall, a circle touching one; :func:`_probe_step`): stepping over it they
would test the wrong side.  Between two crossings the true side does not change,
so every disc classifies a shared stretch alike, whatever other discs split it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.geometry.constants import FRONTIER
from sim.geometry.kernels.clip import clip_ring_disc
from sim.geometry.kernels.primitives import (
    COINCIDENT,
    circle_breaks_arc,
    circle_breaks_segment,
    emit_piece,
    in_visibility_disc,
    piece_frame,
    probe_gap,
    reflex_reach,
    ring_breaks_grazing,
    ring_grazes_arc,
    room_for_piece,
    sort_head,
)

__all__ = ["exposed_one", "uniform_gradient", "uniform_union_area"]


@numba.njit(cache=True)
def _covered_by(qx, qy, nbs, upto, cx, cy, cr, V, vstart):
    for q in range(nbs.shape[0]):
        j = nbs[q]
        if j >= upto:
            continue
        if in_visibility_disc(qx, qy, j, cx, cy, cr, V, vstart):
            return True
    return False


@numba.njit(cache=True, inline="always")
def _probe_gap(mx, my, ux, uy, nbs, cx, cy, cr, V, vstart, eps, grazed):
    """How far the side tests may step from (mx, my) along ±(ux, uy), a unit normal of the piece,
    before they cross another disc's boundary: its circle, or (if ``grazed``) a polygon edge that
    runs along the piece (:func:`~sim.geometry.kernels.primitives.probe_gap`); ``eps`` if none is
    that near.  A boundary nearer than ``COINCIDENT``·eps lies on the piece (a wall two robots see,
    two equal circles), and the tie rule decides it."""
    floor = COINCIDENT * eps
    gap = eps
    for q in range(nbs.shape[0]):
        j = nbs[q]
        if grazed:
            gap = min(gap, probe_gap(mx, my, ux, uy, V, vstart[j], vstart[j + 1], eps, floor))
        if not math.isfinite(cr[j]):
            continue
        fx = mx - cx[j]
        fy = my - cy[j]
        d2 = fx * fx + fy * fy
        lo = max(cr[j] - gap, 0.0)
        if d2 >= (cr[j] + gap) * (cr[j] + gap) or d2 <= lo * lo:
            continue  # m is farther than gap from the circle
        # |m + s·u − c_j| = r_j, with |u| = 1
        b = fx * ux + fy * uy
        disc = b * b - (d2 - cr[j] * cr[j])
        if disc >= 0.0:
            sq = math.sqrt(disc)
            for step in (-b - sq, -b + sq):
                if floor < abs(step) < gap:
                    gap = abs(step)
    return gap


@numba.njit(cache=True, inline="always")
def _probe_step(mx, my, nlx, nly, nbs, cx, cy, cr, V, vstart, eps, grazed):
    """The side tests' step (along the left normal, length ``eps``), shortened to half the gap to
    the nearest other boundary across the probes' line (:func:`_probe_gap`), so that a sliver
    thinner than ``eps`` (a frontier grazing a wall, a circle touching one) is classified by its
    true side.  Between two crossings of the boundaries the true side does not change, so each
    sub-piece is then classified as every point of it, by every disc alike."""
    if eps == 0.0:
        return nlx, nly
    gap = _probe_gap(mx, my, nlx / eps, nly / eps, nbs, cx, cy, cr, V, vstart, eps, grazed)
    if gap >= eps:
        return nlx, nly
    return 0.5 * gap / eps * nlx, 0.5 * gap / eps * nly


@numba.njit(cache=True)
def exposed_one(i, nbs, cx, cy, cr, V, L, vstart, eps):
    """Exposed pieces of ∂C_i: (segments, labels, origin, arcs).

    A sub-piece is exposed when the point just outside it is in no C_j (j in
    ``nbs``) and the point just inside it is in no C_j with j < i (ties on
    shared pieces go to the lowest index).
    """
    seg, lab, org, arcs = clip_ring_disc(V, L, vstart[i], vstart[i + 1], cx[i], cy[i], cr[i])
    m_edges = 0
    for q in range(nbs.shape[0]):
        j = nbs[q]
        m_edges += vstart[j + 1] - vstart[j]
    buf = np.empty(4 * nbs.shape[0] + 2 * m_edges + 8)
    big = cx.shape[0] + 1
    out_seg = np.empty((seg.shape[0] + 8, 2, 2))  # grown as needed (room_for_piece)
    out_lab = np.empty(out_seg.shape[0], dtype=np.int64)
    out_org = np.empty(out_seg.shape[0], dtype=np.int64)
    n_out = 0
    last_s = -1
    last_t = -1.0
    for s in range(seg.shape[0]):
        P0, P1, Q0, Q1, Lh, nlx, nly = piece_frame(seg, s, eps)
        if Lh == 0.0:
            continue
        n = 0
        grazed = False
        for q in range(nbs.shape[0]):
            j = nbs[q]
            if math.isfinite(cr[j]):
                n = circle_breaks_segment(P0, P1, Q0, Q1, cx[j], cy[j], cr[j], buf, n)
            n, grazes = ring_breaks_grazing(P0, P1, Q0, Q1, V, vstart[j], vstart[j + 1], buf, n, eps)
            grazed = grazed or grazes
        ts = sort_head(buf, n)
        prev = 0.0
        for q in range(n + 1):
            nxt = ts[q] if q < n else 1.0
            if nxt > prev:
                tm = 0.5 * (prev + nxt)
                mx = P0 + tm * (Q0 - P0)
                my = P1 + tm * (Q1 - P1)
                sx, sy = _probe_step(mx, my, nlx, nly, nbs, cx, cy, cr, V, vstart, eps, grazed)
                if not _covered_by(mx - sx, my - sy, nbs, big, cx, cy, cr, V, vstart):
                    if not _covered_by(mx + sx, my + sy, nbs, i, cx, cy, cr, V, vstart):
                        out_seg, out_lab, out_org = room_for_piece(out_seg, out_lab, out_org, n_out)
                        n_out, last_s, last_t = emit_piece(
                            out_seg,
                            out_lab,
                            out_org,
                            n_out,
                            last_s,
                            last_t,
                            s,
                            prev,
                            nxt,
                            P0,
                            P1,
                            Q0,
                            Q1,
                            lab[s],
                            org[s],
                        )
            prev = nxt
    out_arc = np.empty((2 * arcs.shape[0] + buf.shape[0] + 2, 2))
    n_arc = 0
    ox = cx[i]
    oy = cy[i]
    r = cr[i]
    for s in range(arcs.shape[0]):
        t0 = arcs[s, 0]
        t1 = arcs[s, 1]
        n = 0
        grazed = False
        for q in range(nbs.shape[0]):
            j = nbs[q]
            n = circle_breaks_arc(ox, oy, r, t0, t1, cx[j], cy[j], cr[j], buf, n)
            n, grazes = ring_grazes_arc(ox, oy, r, t0, t1, V, vstart[j], vstart[j + 1], buf, n, eps)
            grazed = grazed or grazes
        ts = sort_head(buf, n)
        prev = t0
        for q in range(n + 1):
            nxt = ts[q] if q < n else t1
            if nxt > prev:
                tm = 0.5 * (prev + nxt)
                ux = math.cos(tm)
                uy = math.sin(tm)
                # radial probes, shortened as for segments (_probe_step)
                gap = _probe_gap(ox + r * ux, oy + r * uy, ux, uy, nbs, cx, cy, cr, V, vstart, eps, grazed)
                h = eps if gap >= eps else 0.5 * gap
                if not _covered_by(ox + (r + h) * ux, oy + (r + h) * uy, nbs, big, cx, cy, cr, V, vstart):
                    if not _covered_by(ox + (r - h) * ux, oy + (r - h) * uy, nbs, i, cx, cy, cr, V, vstart):
                        out_arc[n_arc, 0] = prev
                        out_arc[n_arc, 1] = nxt
                        n_arc += 1
            prev = nxt
    return out_seg[:n_out], out_lab[:n_out], out_org[:n_out], out_arc[:n_arc]


@numba.njit(cache=True)
def uniform_union_area(nb_ptr, nb_idx, cx, cy, cr, V, L, vstart, eps, ox, oy):
    """|∪ C_i| by Green's theorem over the exposed pieces (coordinates relative to o)."""
    total = 0.0
    for i in range(cx.shape[0]):
        seg, _lab, _org, arcs = exposed_one(
            i, nb_idx[nb_ptr[i] : nb_ptr[i + 1]], cx, cy, cr, V, L, vstart, eps
        )
        for s in range(seg.shape[0]):
            total += (seg[s, 0, 0] - ox) * (seg[s, 1, 1] - oy) - (seg[s, 0, 1] - oy) * (seg[s, 1, 0] - ox)
        a = cx[i] - ox
        b = cy[i] - oy
        r = cr[i]
        for s in range(arcs.shape[0]):
            t0 = arcs[s, 0]
            t1 = arcs[s, 1]
            total += r * a * (math.sin(t1) - math.sin(t0)) - r * b * (math.cos(t1) - math.cos(t0))
            total += r * r * (t1 - t0)
    return 0.5 * total


@numba.njit(cache=True)
def uniform_gradient(i, nbs, cx, cy, cr, V, L, vstart, eps, area):
    """∂H/∂x_i for the uniform density (eq. 29) and the distance to the nearest reflex vertex of VP_i.

    The arc term is r/|A| ∫(cos θ, sin θ) dθ over the exposed arcs (eq. 22); the
    frontier term is −n_o (δmax² − δmin²) / (2|A| ‖p_r − x_i‖) per exposed frontier
    piece (eq. 28), with p_r the end of the piece's VP edge nearer to x_i.
    """
    seg, lab, org, arcs = exposed_one(i, nbs, cx, cy, cr, V, L, vstart, eps)
    gx = 0.0
    gy = 0.0
    r = cr[i]
    for s in range(arcs.shape[0]):
        t0 = arcs[s, 0]
        t1 = arcs[s, 1]
        gx += r * (math.sin(t1) - math.sin(t0))
        gy += r * (math.cos(t0) - math.cos(t1))
    xi = cx[i]
    yi = cy[i]
    s0 = vstart[i]
    s1 = vstart[i + 1]
    for s in range(seg.shape[0]):
        if lab[s] != FRONTIER:
            continue
        dx = seg[s, 1, 0] - seg[s, 0, 0]
        dy = seg[s, 1, 1] - seg[s, 0, 1]
        ln = math.hypot(dx, dy)
        if ln == 0.0:
            continue
        a = org[s]
        b = a + 1 if a + 1 < s1 else s0
        da = math.hypot(V[a, 0] - xi, V[a, 1] - yi)
        db = math.hypot(V[b, 0] - xi, V[b, 1] - yi)
        k = a if da <= db else b
        prx = V[k, 0]
        pry = V[k, 1]
        dist = min(da, db)
        d0 = math.hypot(seg[s, 0, 0] - prx, seg[s, 0, 1] - pry)
        d1 = math.hypot(seg[s, 1, 0] - prx, seg[s, 1, 1] - pry)
        integral = 0.5 * abs(d1 * d1 - d0 * d0)
        # the piece runs with C_i on its left: the outward normal is its right normal
        gx -= dy / ln * integral / dist
        gy -= -dx / ln * integral / dist
    best = reflex_reach(V, s0, s1, xi, yi)
    return gx / area, gy / area, best
