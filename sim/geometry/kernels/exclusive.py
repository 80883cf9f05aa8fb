"""Compiled boundary of a disc's exclusive region D \\ ∪ C_j: what one robot alone adds to H (eq. 2).

For a visibility disc D (packed entry ``d``: a star-shaped ring clipped to a disc)
and discs C_j (the packed entries ``nbs``), the boundary of D \\ ∪ C_j is made of

* the pieces of ∂D whose inner side is in no C_j (they keep their orientation), and
* the pieces of ∂(∪ C_j) that run through the interior of D: pieces of ∂C_j whose
  outer side is in D and in no other C_m, and whose inner side is in D too (so a
  piece lying on ∂D is counted once, as a piece of ∂D); they are reversed, since
  the region lies on their outer side.  Of pieces shared by two discs with the same
  inner side, the lower index keeps it, as in :mod:`sim.geometry.kernels.exposed`.

Each piece is split at every crossing with the boundaries ∂C_m that can reach it
(the circle of m and the pieces of m's ring inside its disc: nothing else of m
decides whether a point is in C_m) and each sub-piece is classified by the points
a distance ``eps`` to either side of its midpoint.  The area follows by Green's
theorem with true arcs.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.geometry.constants import EDGE_SLACK
from sim.geometry.kernels.clip import clip_ring_disc
from sim.geometry.kernels.primitives import (
    circle_breaks_arc,
    circle_breaks_segment,
    in_visibility_disc,
    piece_frame,
    segment_breaks_arc,
)

__all__ = ["exclusive_pieces", "nearest_on_pieces", "pieces_moments", "uniform_exclusive_area"]


@numba.njit(cache=True)
def _covered(qx, qy, ents, skip, below, cx, cy, cr, V, vstart):
    """Is q in some C_m, m in ``ents``, m ≠ ``skip`` and m < ``below``?"""
    for q in range(ents.shape[0]):
        m = ents[q]
        if m == skip or m >= below:
            continue
        if in_visibility_disc(qx, qy, m, cx, cy, cr, V, vstart):
            return True
    return False


@numba.njit(cache=True)
def _seg_near_disc(P0, P1, Q0, Q1, ox, oy, r):
    """Does the segment P→Q come within r of (ox, oy)?"""
    dx = Q0 - P0
    dy = Q1 - P1
    ll = dx * dx + dy * dy
    t = 0.0 if ll == 0.0 else min(1.0, max(0.0, ((ox - P0) * dx + (oy - P1) * dy) / ll))
    return math.hypot(P0 + t * dx - ox, P1 + t * dy - oy) <= r


@numba.njit(cache=True)
def _discs_meet(a, b, cx, cy, cr):
    return math.hypot(cx[a] - cx[b], cy[a] - cy[b]) < cr[a] + cr[b]


@numba.njit(cache=True)
def _clip_all(ents, cx, cy, cr, V, L, vstart):
    """Every entry's disc boundary, once: segments (flat, with offsets) and arcs (flat, with offsets)."""
    n = ents.shape[0]
    seg_off = np.zeros(n + 1, dtype=np.int64)
    arc_off = np.zeros(n + 1, dtype=np.int64)
    size = 0
    for q in range(n):
        e = ents[q]
        size += vstart[e + 1] - vstart[e]
    segs = np.empty((size, 2, 2))
    arcs = np.empty((size + n, 2))
    for q in range(n):
        e = ents[q]
        s, _lab, _org, a = clip_ring_disc(V, L, vstart[e], vstart[e + 1], cx[e], cy[e], cr[e])
        seg_off[q + 1] = seg_off[q] + s.shape[0]
        arc_off[q + 1] = arc_off[q] + a.shape[0]
        segs[seg_off[q] : seg_off[q + 1]] = s
        arcs[arc_off[q] : arc_off[q + 1]] = a
    return segs, seg_off, arcs, arc_off


@numba.njit(cache=True)
def _segment_breaks(P0, P1, Q0, Q1, curves, ents, cx, cy, cr, segs, seg_off, buf):
    """Sorted t ∈ (0, 1) where P→Q crosses ∂C_m for the entries ``curves`` (positions in ``ents``)."""
    n = 0
    dx = Q0 - P0
    dy = Q1 - P1
    for q in range(curves.shape[0]):
        c = curves[q]
        m = ents[c]
        if math.isfinite(cr[m]):
            n = circle_breaks_segment(P0, P1, Q0, Q1, cx[m], cy[m], cr[m], buf, n)
        for s in range(seg_off[c], seg_off[c + 1]):
            ex = segs[s, 1, 0] - segs[s, 0, 0]
            ey = segs[s, 1, 1] - segs[s, 0, 1]
            den = dx * ey - dy * ex
            if den != 0.0:
                wx = segs[s, 0, 0] - P0
                wy = segs[s, 0, 1] - P1
                t = (wx * ey - wy * ex) / den
                u = (wx * dy - wy * dx) / den
                if 0.0 < t < 1.0 and -EDGE_SLACK <= u <= 1.0 + EDGE_SLACK:
                    buf[n] = t
                    n += 1
    return np.sort(buf[:n])


@numba.njit(cache=True)
def _arc_breaks(ox, oy, r, t0, t1, curves, ents, cx, cy, cr, segs, seg_off, buf):
    """Sorted angles in (t0, t1) where the arc of circle (o, r) crosses ∂C_m for the entries ``curves``."""
    n = 0
    for q in range(curves.shape[0]):
        c = curves[q]
        m = ents[c]
        n = circle_breaks_arc(ox, oy, r, t0, t1, cx[m], cy[m], cr[m], buf, n)
        for s in range(seg_off[c], seg_off[c + 1]):
            n = segment_breaks_arc(
                ox, oy, r, t0, t1, segs[s, 0, 0], segs[s, 0, 1], segs[s, 1, 0], segs[s, 1, 1], buf, n
            )
    return np.sort(buf[:n])


@numba.njit(cache=True)
def _keep(lx, ly, rx, ry, j, d, nbs, cx, cy, cr, V, vstart):
    """The classification of a sub-piece of ∂C_j with inner test point l and outer test point r.

    For j = d (a piece of ∂D): its inner side must be in no C_m.  For j in ``nbs``: its
    outer side must be in D and in no other C_m, its inner side in D and in no C_m of lower index.
    """
    if j == d:
        return not _covered(lx, ly, nbs, -1, cx.shape[0] + 1, cx, cy, cr, V, vstart)
    if not in_visibility_disc(rx, ry, d, cx, cy, cr, V, vstart):
        return False
    if not in_visibility_disc(lx, ly, d, cx, cy, cr, V, vstart):
        return False
    if _covered(rx, ry, nbs, j, cx.shape[0] + 1, cx, cy, cr, V, vstart):
        return False
    return not _covered(lx, ly, nbs, j, j, cx, cy, cr, V, vstart)


@numba.njit(cache=True)
def _curves_for(p, ents, cx, cy, cr):
    """Positions (in ``ents``) of the entries whose boundaries can split the pieces of entry ``ents[p]``."""
    out = np.empty(ents.shape[0], dtype=np.int64)
    k = 0
    for q in range(ents.shape[0]):
        if q != p and _discs_meet(ents[p], ents[q], cx, cy, cr):
            out[k] = q
            k += 1
    return out[:k]


@numba.njit(cache=True)
def _grow_segments(a, n):
    bigger = np.empty((2 * n + 8, 2, 2))
    bigger[:n] = a[:n]
    return bigger


@numba.njit(cache=True)
def _grow_arcs(a, n):
    bigger = np.empty((2 * n + 8, 4))
    bigger[:n] = a[:n]
    return bigger


@numba.njit(cache=True)
def _segment_pieces(p, ents, d, nbs, cx, cy, cr, V, vstart, eps, clipped, curves, buf, out, n_out):
    """Append the straight pieces of ∂C_{ents[p]} on the boundary of D \\ ∪ C_m (region on the left)."""
    segs, seg_off, _arcs, _arc_off = clipped
    j = ents[p]
    ox, oy, rd = cx[d], cy[d], cr[d]
    for s in range(seg_off[p], seg_off[p + 1]):
        P0, P1, Q0, Q1, Lh, nlx, nly = piece_frame(segs, s, eps)
        if Lh == 0.0 or (j != d and not _seg_near_disc(P0, P1, Q0, Q1, ox, oy, rd)):
            continue
        ts = _segment_breaks(P0, P1, Q0, Q1, curves, ents, cx, cy, cr, segs, seg_off, buf)
        prev = 0.0
        for q in range(ts.shape[0] + 1):
            nxt = ts[q] if q < ts.shape[0] else 1.0
            if nxt > prev:
                tm = 0.5 * (prev + nxt)
                mx = P0 + tm * (Q0 - P0)
                my = P1 + tm * (Q1 - P1)
                if _keep(mx + nlx, my + nly, mx - nlx, my - nly, j, d, nbs, cx, cy, cr, V, vstart):
                    if n_out == out.shape[0]:
                        out = _grow_segments(out, n_out)
                    a = prev if j == d else nxt
                    b = nxt if j == d else prev
                    out[n_out, 0, 0] = P0 if a == 0.0 else (Q0 if a == 1.0 else P0 + a * (Q0 - P0))
                    out[n_out, 0, 1] = P1 if a == 0.0 else (Q1 if a == 1.0 else P1 + a * (Q1 - P1))
                    out[n_out, 1, 0] = P0 if b == 0.0 else (Q0 if b == 1.0 else P0 + b * (Q0 - P0))
                    out[n_out, 1, 1] = P1 if b == 0.0 else (Q1 if b == 1.0 else P1 + b * (Q1 - P1))
                    n_out += 1
            prev = nxt
    return out, n_out


@numba.njit(cache=True)
def _arc_pieces(p, ents, d, nbs, cx, cy, cr, V, vstart, eps, clipped, curves, buf, out, n_out):
    """Append the arcs of ∂C_{ents[p]} on the boundary of D \\ ∪ C_m: rows (circle, θ0, θ1, sign)."""
    segs, seg_off, arcs, arc_off = clipped
    j = ents[p]
    r = cr[j]
    sign = 1.0 if j == d else -1.0
    for s in range(arc_off[p], arc_off[p + 1]):
        t0 = arcs[s, 0]
        t1 = arcs[s, 1]
        ts = _arc_breaks(cx[j], cy[j], r, t0, t1, curves, ents, cx, cy, cr, segs, seg_off, buf)
        prev = t0
        for q in range(ts.shape[0] + 1):
            nxt = ts[q] if q < ts.shape[0] else t1
            if nxt > prev:
                tm = 0.5 * (prev + nxt)
                ux = math.cos(tm)
                uy = math.sin(tm)
                lx = cx[j] + (r - eps) * ux
                ly = cy[j] + (r - eps) * uy
                rx = cx[j] + (r + eps) * ux
                ry = cy[j] + (r + eps) * uy
                if _keep(lx, ly, rx, ry, j, d, nbs, cx, cy, cr, V, vstart):
                    if n_out == out.shape[0]:
                        out = _grow_arcs(out, n_out)
                    out[n_out, 0] = j
                    out[n_out, 1] = prev
                    out[n_out, 2] = nxt
                    out[n_out, 3] = sign
                    n_out += 1
            prev = nxt
    return out, n_out


@numba.njit(cache=True)
def exclusive_pieces(d, nbs, cx, cy, cr, V, L, vstart, eps):
    """The boundary of D \\ ∪_{j ∈ nbs} C_j, with D = C_d: (segments (s, 2, 2), arcs (a, 4)).

    Segments run with the region on their left.  An arc row is (circle index, θ0, θ1,
    sign): sign +1 runs counter-clockwise from θ0 to θ1 (a piece of ∂D), −1 the other way
    (a piece of some ∂C_j inside D).  No pieces: the region is empty.
    """
    # only the discs that meet D can cover any of it
    ents = np.empty(nbs.shape[0] + 1, dtype=np.int64)
    ents[0] = d
    k = 1
    for q in range(nbs.shape[0]):
        if nbs[q] != d and _discs_meet(d, nbs[q], cx, cy, cr):
            ents[k] = nbs[q]
            k += 1
    ents = ents[:k]
    others = ents[1:]
    clipped = _clip_all(ents, cx, cy, cr, V, L, vstart)
    # at most 4 crossings with a circle and 4 with a segment per piece (arcs count each turn)
    buf = np.empty(4 * k + 4 * clipped[0].shape[0] + 8)
    out_seg = np.empty((16, 2, 2))
    out_arc = np.empty((8, 4))
    n_seg = 0
    n_arc = 0
    for p in range(k):
        curves = _curves_for(p, ents, cx, cy, cr)
        out_seg, n_seg = _segment_pieces(
            p, ents, d, others, cx, cy, cr, V, vstart, eps, clipped, curves, buf, out_seg, n_seg
        )
        out_arc, n_arc = _arc_pieces(
            p, ents, d, others, cx, cy, cr, V, vstart, eps, clipped, curves, buf, out_arc, n_arc
        )
    return out_seg[:n_seg], out_arc[:n_arc]


@numba.njit(cache=True)
def uniform_exclusive_area(d, nbs, cx, cy, cr, V, L, vstart, eps, ox, oy):
    """(|D \\ ∪_{j ∈ nbs} C_j| by Green's theorem about o, number of boundary pieces); see above."""
    seg, arcs = exclusive_pieces(d, nbs, cx, cy, cr, V, L, vstart, eps)
    total = 0.0
    for s in range(seg.shape[0]):
        total += (seg[s, 0, 0] - ox) * (seg[s, 1, 1] - oy) - (seg[s, 0, 1] - oy) * (seg[s, 1, 0] - ox)
    for s in range(arcs.shape[0]):
        j = int(arcs[s, 0])
        t0 = arcs[s, 1]
        t1 = arcs[s, 2]
        a = cx[j] - ox
        b = cy[j] - oy
        r = cr[j]
        part = r * a * (math.sin(t1) - math.sin(t0)) - r * b * (math.cos(t1) - math.cos(t0))
        total += arcs[s, 3] * (part + r * r * (t1 - t0))
    return 0.5 * total, seg.shape[0] + arcs.shape[0]


@numba.njit(cache=True)
def pieces_moments(segs, arcs, cx, cy, cr, ox, oy):
    """(∮ (x dy − y dx)/2, ∮ x²/2 dy, −∮ y²/2 dx) over the pieces of :func:`exclusive_pieces`, about (ox, oy).

    The area and the first moments of the region they bound: closed form on the segments,
    and on an arc of the circle (c, r) from θ0 to θ1 (c about the origin) the primitives
    ½[r c_x sin θ − r c_y cos θ + r² θ], ½ r[c_x² sin θ + 2 c_x r (θ/2 + sin 2θ/4) + r² (sin θ − sin³ θ/3)]
    and ½ r[−c_y² cos θ + 2 c_y r (θ/2 − sin 2θ/4) + r² (cos³ θ/3 − cos θ)], times the arc's sign.
    """
    area = 0.0
    mx = 0.0
    my = 0.0
    for k in range(segs.shape[0]):
        px = segs[k, 0, 0] - ox
        py = segs[k, 0, 1] - oy
        qx = segs[k, 1, 0] - ox
        qy = segs[k, 1, 1] - oy
        area += 0.5 * (px * qy - qx * py)
        mx += (qy - py) * (px * px + px * qx + qx * qx) / 6.0
        my -= (qx - px) * (py * py + py * qy + qy * qy) / 6.0
    for k in range(arcs.shape[0]):
        j = int(arcs[k, 0])
        x0 = cx[j] - ox
        y0 = cy[j] - oy
        r = cr[j]
        sign = arcs[k, 3]
        for end in range(2):
            t = arcs[k, 1 + end]
            w = sign if end == 1 else -sign
            s = math.sin(t)
            c = math.cos(t)
            s2 = math.sin(2.0 * t)
            area += w * 0.5 * (r * x0 * s - r * y0 * c + r * r * t)
            mx += (
                w * 0.5 * r * (x0 * x0 * s + 2.0 * x0 * r * (0.5 * t + 0.25 * s2) + r * r * (s - s**3 / 3.0))
            )
            my += (
                w * 0.5 * r * (-y0 * y0 * c + 2.0 * y0 * r * (0.5 * t - 0.25 * s2) + r * r * (c**3 / 3.0 - c))
            )
    return area, mx, my


@numba.njit(cache=True)
def nearest_on_pieces(qx, qy, segs, arcs, cx, cy, cr):
    """(x, y, distance) of the point of the pieces of :func:`exclusive_pieces` nearest to q (inf if none)."""
    best = np.inf
    bx = qx
    by = qy
    for k in range(segs.shape[0]):
        ax = segs[k, 0, 0]
        ay = segs[k, 0, 1]
        dx = segs[k, 1, 0] - ax
        dy = segs[k, 1, 1] - ay
        ll = dx * dx + dy * dy
        t = 0.0 if ll == 0.0 else min(1.0, max(0.0, ((qx - ax) * dx + (qy - ay) * dy) / ll))
        px = ax + t * dx
        py = ay + t * dy
        dist = math.hypot(px - qx, py - qy)
        if dist < best:
            best, bx, by = dist, px, py
    for k in range(arcs.shape[0]):
        j = int(arcs[k, 0])
        t0 = arcs[k, 1]
        t1 = arcs[k, 2]
        th = math.atan2(qy - cy[j], qx - cx[j])
        # the angle of q about the centre, brought into [t0, t0 + 2π), clamped to the arc's nearer end
        th = t0 + (th - t0) % (2.0 * math.pi)
        if th > t1:
            th = t1 if th - t1 < t0 + 2.0 * math.pi - th else t0
        px = cx[j] + cr[j] * math.cos(th)
        py = cy[j] + cr[j] * math.sin(th)
        dist = math.hypot(px - qx, py - qy)
        if dist < best:
            best, bx, by = dist, px, py
    return bx, by, best
