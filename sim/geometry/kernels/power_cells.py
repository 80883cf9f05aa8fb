"""Compiled range-limited visibility power cells V_i (eq. 10, Algorithm 1).

Inputs are packed as in :mod:`sim.geometry.kernels.exposed`.  Pieces of ∂V_i
come from ∂C_i, from the power bisectors and from the neighbours' frontiers;
each is split at every crossing with the other curves involved and each
sub-piece is kept when the point a distance ``eps`` on its left is in V_i and
the point on its right is not.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.geometry.constants import FRONTIER
from sim.geometry.kernels.clip import clip_ring_disc
from sim.geometry.kernels.primitives import (
    circle_breaks_segment,
    emit_piece,
    in_polygon,
    line_breaks_arc,
    line_breaks_segment,
    piece_frame,
    ring_breaks_arc,
    ring_breaks_segment,
    room_for_piece,
    segment_distance,
    sort_head,
)

__all__ = ["cell_one", "cells_all"]


@numba.njit(cache=True)
def _in_cell(qx, qy, i, nbs, mode, bx, by, bc, cx, cy, cr, V, vstart):
    """q ∈ V_i: in C_i and not taken by a power-closer neighbour that sees it."""
    dx = qx - cx[i]
    dy = qy - cy[i]
    if dx * dx + dy * dy > cr[i] * cr[i]:
        return False
    if not in_polygon(qx, qy, V, vstart[i], vstart[i + 1]):
        return False
    for q in range(nbs.shape[0]):
        j = nbs[q]
        if mode[q] == 2:
            continue
        if mode[q] == 0 and not (bx[q] * qx + by[q] * qy < bc[q]):
            continue
        if in_polygon(qx, qy, V, vstart[j], vstart[j + 1]):
            return False
    return True


@numba.njit(cache=True)
def _owner(qx, qy, nbs, cx, cy, cr, V, vstart):
    """The robot whose cell holds q (least power among those that see q within range), or -1."""
    best = -1
    best_p = 0.0
    for q in range(nbs.shape[0]):
        j = nbs[q]
        dx = qx - cx[j]
        dy = qy - cy[j]
        p = dx * dx + dy * dy - cr[j] * cr[j]
        if p < best_p and in_polygon(qx, qy, V, vstart[j], vstart[j + 1]):
            best = j
            best_p = p
    return best


@numba.njit(cache=True, inline="always")
def _on_emitted(out_seg, n_out, mx, my, dx, dy, tol):
    """Whether (mx, my) lies on an emitted piece running the same way (within ``tol``).

    Two candidates can lie on one line: a power bisector along a wall, or the frontiers of two
    neighbours on one line through a reflex vertex.  The first one emitted bounds the cell there.
    """
    for s in range(n_out):
        ax = out_seg[s, 0, 0]
        ay = out_seg[s, 0, 1]
        ex = out_seg[s, 1, 0] - ax
        ey = out_seg[s, 1, 1] - ay
        ll = math.hypot(ex, ey)
        if ll == 0.0 or ex * dx + ey * dy <= 0.0:
            continue
        if abs(ex * dy - ey * dx) > 1e-9 * ll * math.hypot(dx, dy):
            continue
        t = ((mx - ax) * ex + (my - ay) * ey) / (ll * ll)
        if 0.0 < t < 1.0 and abs((mx - ax) * ey - (my - ay) * ex) <= tol * ll:
            return True
    return False


@numba.njit(cache=True, inline="always")
def _candidates(i, nbs, mode, bx, by, bc, cx, cy, cr, V, L, vstart, seg1, lab1, org1, shared_base, eps):
    """Candidate pieces of ∂V_i as (P, Q) rows with label and origin: ∂C_i, bisector chords, frontiers.

    The origin is the VP_i edge a piece of ∂C_i lies on, and -1 for the other pieces.  A
    neighbour's frontier farther than r_i + 2·eps from x_i is left out: the side tests of its
    pieces would probe points outside B_i, which are in no V_i, so it could give no piece.
    """
    ox = cx[i]
    oy = cy[i]
    r = cr[i]
    nn = nbs.shape[0]
    m_fr = 0
    for q in range(nn):
        j = nbs[q]
        for k in range(vstart[j], vstart[j + 1]):
            if L[k] == FRONTIER:
                m_fr += 1
    cap = seg1.shape[0] + nn + m_fr
    cand = np.empty((cap, 2, 2))
    clab = np.empty(cap, dtype=np.int64)
    corg = np.empty(cap, dtype=np.int64)
    nc = 0
    for s in range(seg1.shape[0]):
        cand[nc] = seg1[s]
        clab[nc] = lab1[s]
        corg[nc] = org1[s]
        nc += 1
    for q in range(nn):
        if mode[q] != 0:
            continue
        # chord of circle i along the bisector, oriented with the V_i side (n·q > c) on the left
        nx = bx[q]
        ny = by[q]
        nrm = math.hypot(nx, ny)
        h = (bc[q] - (nx * ox + ny * oy)) / nrm
        if not -r < h < r:
            continue
        fx = ox + h * nx / nrm
        fy = oy + h * ny / nrm
        a = math.sqrt(r * r - h * h)
        dx = ny / nrm
        dy = -nx / nrm
        cand[nc, 0, 0] = fx - a * dx
        cand[nc, 0, 1] = fy - a * dy
        cand[nc, 1, 0] = fx + a * dx
        cand[nc, 1, 1] = fy + a * dy
        clab[nc] = shared_base - nbs[q]
        corg[nc] = -1
        nc += 1
    for q in range(nn):
        if mode[q] == 2:
            continue  # a coincident weaker robot takes nothing, so its frontiers bound nothing
        j = nbs[q]
        s0 = vstart[j]
        s1 = vstart[j + 1]
        for k in range(s0, s1):
            if L[k] != FRONTIER:
                continue
            k1 = s0 + (k - s0 + 1) % (s1 - s0)
            if segment_distance(V[k, 0] - ox, V[k, 1] - oy, V[k1, 0] - ox, V[k1, 1] - oy) > r + 2.0 * eps:
                continue
            # reversed, so that VP_j (which this frontier bounds on its left) is on the right
            cand[nc, 0, 0] = V[k1, 0]
            cand[nc, 0, 1] = V[k1, 1]
            cand[nc, 1, 0] = V[k, 0]
            cand[nc, 1, 1] = V[k, 1]
            clab[nc] = shared_base - j
            corg[nc] = -1
            nc += 1
    return cand[:nc], clab[:nc], corg[:nc]


@numba.njit(cache=True, inline="always")
def _break_buffer(i, nbs, vstart):
    """Room for the breakpoints of one piece: two per edge of every ring involved, four per neighbour."""
    nn = nbs.shape[0]
    m_edges = vstart[i + 1] - vstart[i]
    for q in range(nn):
        j = nbs[q]
        m_edges += vstart[j + 1] - vstart[j]
    return np.empty(2 * m_edges + 4 * nn + 8), m_edges


@numba.njit(cache=True, inline="always")
def _cell_segments(i, nbs, mode, bx, by, bc, cx, cy, cr, V, vstart, eps, shared_base, cand, clab, corg):
    """The sub-pieces of the candidates with V_i on their left and not on their right."""
    ox = cx[i]
    oy = cy[i]
    r = cr[i]
    nn = nbs.shape[0]
    nc = cand.shape[0]
    buf, _ = _break_buffer(i, nbs, vstart)
    out_seg = np.empty((nc + 8, 2, 2))  # grown as needed (room_for_piece)
    out_lab = np.empty(out_seg.shape[0], dtype=np.int64)
    out_org = np.empty(out_seg.shape[0], dtype=np.int64)
    n_out = 0
    last_s = -1
    last_t = -1.0
    # sub-pieces shorter than this are round-off slivers where a piece ends on another curve
    min_len = 1e-3 * eps
    for s in range(nc):
        P0, P1, Q0, Q1, Lh, nlx, nly = piece_frame(cand, s, eps)
        if Lh == 0.0:
            continue
        n = 0
        if corg[s] < 0:
            n = circle_breaks_segment(P0, P1, Q0, Q1, ox, oy, r, buf, n)
            n = ring_breaks_segment(P0, P1, Q0, Q1, V, vstart[i], vstart[i + 1], buf, n)
        for q in range(nn):
            j = nbs[q]
            n = ring_breaks_segment(P0, P1, Q0, Q1, V, vstart[j], vstart[j + 1], buf, n)
            if mode[q] == 0:
                n = line_breaks_segment(P0, P1, Q0, Q1, bx[q], by[q], bc[q], buf, n)
        ts = sort_head(buf, n)
        prev = 0.0
        for q in range(n + 1):
            nxt = ts[q] if q < n else 1.0
            if nxt > prev:
                tm = 0.5 * (prev + nxt)
                mx = P0 + tm * (Q0 - P0)
                my = P1 + tm * (Q1 - P1)
                if (nxt - prev) * Lh > min_len and _in_cell(
                    mx + nlx, my + nly, i, nbs, mode, bx, by, bc, cx, cy, cr, V, vstart
                ):
                    if not _in_cell(
                        mx - nlx, my - nly, i, nbs, mode, bx, by, bc, cx, cy, cr, V, vstart
                    ) and not _on_emitted(out_seg, n_out, mx, my, Q0 - P0, Q1 - P1, min_len):
                        w = _owner(mx - nlx, my - nly, nbs, cx, cy, cr, V, vstart)
                        lab_here = shared_base - w if w >= 0 else clab[s]
                        out_seg, out_lab, out_org = room_for_piece(out_seg, out_lab, out_org, n_out)
                        n_out, last_s, last_t = emit_piece(
                            out_seg, out_lab, out_org, n_out, last_s, last_t,
                            s, prev, nxt, P0, P1, Q0, Q1, lab_here, corg[s],
                        )  # fmt: skip
            prev = nxt
    return out_seg[:n_out], out_lab[:n_out], out_org[:n_out]


@numba.njit(cache=True, inline="always")
def _cell_arcs(i, nbs, mode, bx, by, bc, cx, cy, cr, V, vstart, eps, arcs1):
    """The sub-arcs of ∂C_i's arcs whose inner side is in V_i (on circle i nothing lies beyond)."""
    ox = cx[i]
    oy = cy[i]
    r = cr[i]
    nn = nbs.shape[0]
    buf, _ = _break_buffer(i, nbs, vstart)
    out_arc = np.empty((2 * arcs1.shape[0] + buf.shape[0] + 2, 2))
    n_arc = 0
    for s in range(arcs1.shape[0]):
        t0 = arcs1[s, 0]
        t1 = arcs1[s, 1]
        n = 0
        for q in range(nn):
            j = nbs[q]
            n = ring_breaks_arc(ox, oy, r, t0, t1, V, vstart[j], vstart[j + 1], buf, n)
            if mode[q] == 0:
                n = line_breaks_arc(ox, oy, r, t0, t1, bx[q], by[q], bc[q], buf, n)
        ts = sort_head(buf, n)
        prev = t0
        for q in range(n + 1):
            nxt = ts[q] if q < n else t1
            if nxt > prev:
                tm = 0.5 * (prev + nxt)
                ux = math.cos(tm)
                uy = math.sin(tm)
                if _in_cell(
                    ox + (r - eps) * ux, oy + (r - eps) * uy, i, nbs, mode, bx, by, bc, cx, cy, cr, V, vstart
                ):
                    out_arc[n_arc, 0] = prev
                    out_arc[n_arc, 1] = nxt
                    n_arc += 1
            prev = nxt
    return out_arc[:n_arc]


@numba.njit(cache=True)
def cell_one(i, nbs, mode, bx, by, bc, cx, cy, cr, V, L, vstart, eps, shared_base):
    """Robot i's cell: (segments, labels, origin, arcs).

    ``mode[q]`` for neighbour ``nbs[q]``: 0 = it takes the half-plane
    bx·x + by·y < bc of what it sees, 1 = it takes all it sees (coincident and
    stronger), 2 = nothing (coincident and weaker).  Pieces of ∂V_i come from
    ∂C_i, from the power bisectors, and from the neighbours' frontiers; each
    sub-piece is kept when the point on its left is in V_i and the point on
    its right is not.
    """
    seg1, lab1, org1, arcs1 = clip_ring_disc(V, L, vstart[i], vstart[i + 1], cx[i], cy[i], cr[i])
    cand, clab, corg = _candidates(
        i, nbs, mode, bx, by, bc, cx, cy, cr, V, L, vstart, seg1, lab1, org1, shared_base, eps
    )
    seg, lab, org = _cell_segments(
        i, nbs, mode, bx, by, bc, cx, cy, cr, V, vstart, eps, shared_base, cand, clab, corg
    )
    return seg, lab, org, _cell_arcs(i, nbs, mode, bx, by, bc, cx, cy, cr, V, vstart, eps, arcs1)


@numba.njit(cache=True)
def _cell_setup(i, nbs, cx, cy, cr, ids):
    """Per neighbour: the mode and the power bisector H_ij (see ``cell_one``)."""
    nn = nbs.shape[0]
    mode = np.zeros(nn, dtype=np.int64)
    bx = np.zeros(nn)
    by = np.zeros(nn)
    bc = np.zeros(nn)
    xi = cx[i]
    yi = cy[i]
    ri = cr[i]
    for q in range(nn):
        j = nbs[q]
        shadowed = False
        for w in range(nn):
            k = nbs[w]
            if k != j and cx[k] == cx[j] and cy[k] == cy[j]:
                if cr[k] > cr[j] or (cr[k] == cr[j] and ids[k] < ids[j]):
                    shadowed = True
                    break
        if shadowed:
            # a coincident stronger neighbour takes a superset of what j would
            mode[q] = 2
        elif xi == cx[j] and yi == cy[j]:
            stronger = cr[j] > ri or (cr[j] == ri and ids[j] < ids[i])
            mode[q] = 1 if stronger else 2
        else:
            # H_ij: 2 q·(x_i − x_j) < |x_i|² − |x_j|² − r_i² + r_j²
            bx[q] = 2.0 * (xi - cx[j])
            by[q] = 2.0 * (yi - cy[j])
            bc[q] = xi * xi + yi * yi - cx[j] * cx[j] - cy[j] * cy[j] - ri * ri + cr[j] * cr[j]
    return mode, bx, by, bc


@numba.njit(cache=True)
def cells_all(robots, nb_ptr, nb_idx, cx, cy, cr, V, L, vstart, ids, eps, shared_base):
    """``cell_one`` for each robot in ``robots``, concatenated.

    Returns (segments, labels, origin, seg_ptr, arcs, arc_ptr): robot
    ``robots[k]``'s pieces are rows ``seg_ptr[k]:seg_ptr[k+1]`` and ``arc_ptr[k]:arc_ptr[k+1]``.
    """
    nr = robots.shape[0]
    segs = []
    arcs = []
    labs = []
    orgs = []
    seg_ptr = np.zeros(nr + 1, dtype=np.int64)
    arc_ptr = np.zeros(nr + 1, dtype=np.int64)
    for k in range(nr):
        i = robots[k]
        nbs = nb_idx[nb_ptr[i] : nb_ptr[i + 1]]
        mode, bx, by, bc = _cell_setup(i, nbs, cx, cy, cr, ids)
        s, lab, org, a = cell_one(i, nbs, mode, bx, by, bc, cx, cy, cr, V, L, vstart, eps, shared_base)
        segs.append(s)
        labs.append(lab)
        orgs.append(org)
        arcs.append(a)
        seg_ptr[k + 1] = seg_ptr[k] + s.shape[0]
        arc_ptr[k + 1] = arc_ptr[k] + a.shape[0]
    S = np.empty((seg_ptr[nr], 2, 2))
    LB = np.empty(seg_ptr[nr], dtype=np.int64)
    OG = np.empty(seg_ptr[nr], dtype=np.int64)
    A = np.empty((arc_ptr[nr], 2))
    for k in range(nr):
        S[seg_ptr[k] : seg_ptr[k + 1]] = segs[k]
        LB[seg_ptr[k] : seg_ptr[k + 1]] = labs[k]
        OG[seg_ptr[k] : seg_ptr[k + 1]] = orgs[k]
        A[arc_ptr[k] : arc_ptr[k + 1]] = arcs[k]
    return S, LB, OG, seg_ptr, A, arc_ptr
