"""Compiled primitives of the kernels: point in ring, turn angles, crossings, and piece output.

The crossing functions append to ``out[n:]`` the parameters at which a segment
P→Q (t ∈ (0, 1)) or an arc of the circle (o, r) (angle θ ∈ (t0, t1)) meets a
line n·q = c, the edges of a ring ``V[s0:s1]``, or a circle, and return the new
count.  An extra breakpoint only splits a piece; a missed one could merge two,
so the ring tests are generous by ``EDGE_SLACK`` in the edge parameter.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.geometry.constants import EDGE_SLACK, KINK_TURN

__all__ = [
    "COINCIDENT",
    "NEAR_PARALLEL",
    "circle_breaks_arc",
    "circle_breaks_segment",
    "edge_breaks",
    "emit_piece",
    "in_polygon",
    "in_visibility_disc",
    "line_breaks_arc",
    "line_breaks_segment",
    "piece_frame",
    "probe_gap",
    "push_angle",
    "reflex_reach",
    "ring_breaks_arc",
    "ring_breaks_grazing",
    "ring_breaks_segment",
    "ring_grazes_arc",
    "room_for_piece",
    "segment_breaks_arc",
    "segment_distance",
    "segment_grazes_arc",
    "sort_head",
    "turn",
    "uncovered_probe",
]


@numba.njit(cache=True)
def in_polygon(qx, qy, V, start, stop):
    """Even-odd point-in-polygon for the ring V[start:stop]."""
    inside = False
    j = stop - 1
    for k in range(start, stop):
        ay = V[j, 1]
        by = V[k, 1]
        if (ay > qy) != (by > qy):
            xs = V[j, 0] + (qy - ay) * (V[k, 0] - V[j, 0]) / (by - ay)
            if xs > qx:
                inside = not inside
        j = k
    return inside


@numba.njit(cache=True)
def turn(ux, uy, vx, vy):
    """Signed angle from u to v, in (−π, π]."""
    return math.atan2(ux * vy - uy * vx, ux * vx + uy * vy)


@numba.njit(cache=True)
def line_breaks_segment(P0, P1, Q0, Q1, nx, ny, c, out, n):
    """Append t ∈ (0, 1) where P + t(Q − P) meets the line n·q = c."""
    fp = nx * P0 + ny * P1 - c
    fq = nx * Q0 + ny * Q1 - c
    if (fp < 0.0) != (fq < 0.0) and fp != fq:
        t = fp / (fp - fq)
        if 0.0 < t < 1.0:
            out[n] = t
            n += 1
    return n


@numba.njit(cache=True)
def ring_breaks_segment(P0, P1, Q0, Q1, V, s0, s1, out, n):
    """Append t ∈ (0, 1) where P→Q crosses an edge of the ring V[s0:s1]."""
    n, _ = ring_breaks_grazing(P0, P1, Q0, Q1, V, s0, s1, out, n, 0.0)
    return n


@numba.njit(cache=True)
def ring_breaks_grazing(P0, P1, Q0, Q1, V, s0, s1, out, n, eps):
    """:func:`ring_breaks_segment` with the side tests' step ``eps`` (:func:`edge_breaks`): also
    whether an edge of the ring runs along P→Q within ``eps`` of it without lying on it."""
    grazed = False
    k0 = s1 - 1
    for k in range(s0, s1):
        n, grazes = edge_breaks(P0, P1, Q0, Q1, V[k0, 0], V[k0, 1], V[k, 0], V[k, 1], eps, out, n)
        grazed = grazed or grazes
        k0 = k
    return n, grazed


NEAR_PARALLEL = 1e-2
"""|sin| of the angle below which an edge counts as running along a piece (:func:`edge_breaks`)."""

COINCIDENT = 1e-6
"""Of the side tests' step: an edge this near a piece lies on it for the tests (:func:`probe_gap`)."""


@numba.njit(cache=True, inline="always")
def edge_breaks(P0, P1, Q0, Q1, A0, A1, B0, B1, eps, out, n):
    """Append t ∈ (0, 1) where P→Q crosses the edge A→B; (n, whether the edge grazes the piece).

    With ``eps`` > 0, the side tests' step: an edge that runs along the piece (|sin| below
    :data:`NEAR_PARALLEL`) within ``eps`` of it but not on it (a frontier grazing a wall from a
    point a hair off the wall's line) *grazes* it.  The side tests of such a piece step short of
    the edge (:func:`probe_gap`): stepping over it, they would test the wrong side.
    """
    dx = Q0 - P0
    dy = Q1 - P1
    ex = B0 - A0
    ey = B1 - A1
    den = dx * ey - dy * ex
    wx = A0 - P0
    wy = A1 - P1
    if den != 0.0:
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
        if 0.0 < t < 1.0 and -EDGE_SLACK <= u <= 1.0 + EDGE_SLACK:
            out[n] = t
            n += 1
    if not eps > 0.0:
        return n, False
    d2 = dx * dx + dy * dy
    if not (d2 > 0.0 and den * den < NEAR_PARALLEL * NEAR_PARALLEL * d2 * (ex * ex + ey * ey)):
        return n, False
    size = math.sqrt(d2)
    # signed distances of A and B from the piece's line
    da = (dx * wy - dy * wx) / size
    db = (dx * (B1 - P1) - dy * (B0 - P0)) / size
    lo = min(da, db)
    hi = max(da, db)
    floor = COINCIDENT * eps
    grazes = (lo < eps and hi > floor) or (lo < -floor and hi > -eps)
    return n, grazes


@numba.njit(cache=True)
def probe_gap(mx, my, nx, ny, V, s0, s1, eps, floor):
    """How far the side tests may step from (mx, my) along ±(nx, ny) (a unit normal) before they
    cross an edge of the ring V[s0:s1] that runs along the piece (:data:`NEAR_PARALLEL`): the
    nearest such crossing farther than ``floor`` and within ``eps``, or ``eps``.  An edge nearer
    than ``floor`` (:data:`COINCIDENT` of ``eps``) lies on the piece for the tests (a wall both
    discs see), and the tie rule decides it at any step.

    A probe that stepped over such an edge would test the wrong side of it: a frontier a hair
    inside another disc's wall would be taken for the union's boundary.
    """
    gap = eps
    k0 = s1 - 1
    for k in range(s0, s1):
        ex = V[k, 0] - V[k0, 0]
        ey = V[k, 1] - V[k0, 1]
        size = math.hypot(ex, ey)
        # along the piece: the edge is nearly normal to the probes' line
        den = nx * ey - ny * ex
        if size > 0.0 and abs(nx * ex + ny * ey) < NEAR_PARALLEL * size and den != 0.0:
            wx = V[k0, 0] - mx
            wy = V[k0, 1] - my
            step = (wx * ey - wy * ex) / den
            u = (wx * ny - wy * nx) / den
            if floor < abs(step) < gap and 0.0 <= u <= 1.0:
                gap = abs(step)
        k0 = k
    return gap


@numba.njit(cache=True)
def circle_breaks_segment(P0, P1, Q0, Q1, cx, cy, r, out, n):
    dx = Q0 - P0
    dy = Q1 - P1
    a = dx * dx + dy * dy
    fx = P0 - cx
    fy = P1 - cy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - r * r
    disc = b * b - a * c
    if disc > 0.0 and a > 0.0:
        sq = math.sqrt(disc)
        for t in ((-b - sq) / a, (-b + sq) / a):
            if 0.0 < t < 1.0:
                out[n] = t
                n += 1
    return n


@numba.njit(cache=True)
def push_angle(th, t0, t1, out, n):
    """Append every turn-equivalent of angle th that lies in (t0, t1); arcs span at most (−π, 3π]."""
    th = math.atan2(math.sin(th), math.cos(th))
    for w in (-2.0, 0.0, 2.0):
        tt = th + w * math.pi
        if t0 < tt < t1:
            out[n] = tt
            n += 1
    return n


@numba.njit(cache=True)
def segment_breaks_arc(ox, oy, r, t0, t1, ax, ay, bx, by, out, n):
    """Append the angles in (t0, t1) at which the segment a→b meets the circle (o, r)."""
    n, _ = segment_grazes_arc(ox, oy, r, t0, t1, ax, ay, bx, by, out, n, 0.0)
    return n


@numba.njit(cache=True, inline="always")
def segment_grazes_arc(ox, oy, r, t0, t1, ax, ay, bx, by, out, n, eps):
    """:func:`segment_breaks_arc`, and whether the segment touches the circle to within ``eps``: its
    line within ``eps`` of r from o, the foot of the perpendicular on the segment (the side tests of
    the arc then step short of it, :func:`probe_gap`)."""
    px = ax - ox
    py = ay - oy
    ex = bx - ax
    ey = by - ay
    a = ex * ex + ey * ey
    b = px * ex + py * ey
    c = px * px + py * py - r * r
    disc = b * b - a * c
    if disc > 0.0 and a > 0.0:
        sq = math.sqrt(disc)
        for u in ((-b - sq) / a, (-b + sq) / a):
            if -EDGE_SLACK <= u <= 1.0 + EDGE_SLACK:
                n = push_angle(math.atan2(py + u * ey, px + u * ex), t0, t1, out, n)
    # disc = a (r² − d²), d the distance of o from the line: |d − r| < eps where |disc| < 2 r eps a
    grazes = eps > 0.0 and a > 0.0 and abs(disc) < 2.0 * r * eps * a and 0.0 <= -b <= a
    return n, grazes


@numba.njit(cache=True)
def ring_breaks_arc(ox, oy, r, t0, t1, V, s0, s1, out, n):
    n, _ = ring_grazes_arc(ox, oy, r, t0, t1, V, s0, s1, out, n, 0.0)
    return n


@numba.njit(cache=True)
def ring_grazes_arc(ox, oy, r, t0, t1, V, s0, s1, out, n, eps):
    """:func:`ring_breaks_arc`, and whether an edge of the ring touches the circle to within ``eps``."""
    grazed = False
    k0 = s1 - 1
    for k in range(s0, s1):
        n, grazes = segment_grazes_arc(ox, oy, r, t0, t1, V[k0, 0], V[k0, 1], V[k, 0], V[k, 1], out, n, eps)
        grazed = grazed or grazes
        k0 = k
    return n, grazed


@numba.njit(cache=True)
def in_visibility_disc(qx, qy, j, cx, cy, cr, V, vstart):
    """Whether q is inside C_j: strictly inside robot j's disc and in its polygon ``V[vstart[j]:vstart[j+1]]``."""
    dx = qx - cx[j]
    dy = qy - cy[j]
    if dx * dx + dy * dy < cr[j] * cr[j]:
        return in_polygon(qx, qy, V, vstart[j], vstart[j + 1])
    return False


@numba.njit(cache=True)
def uncovered_probe(P, cx, cy, cr, V, vstart):
    """Whether one of the points P (in disc 0's disc) lies in C_0 but in none of C_1, C_2, ... (packed)."""
    for k in range(P.shape[0]):
        qx = P[k, 0]
        qy = P[k, 1]
        if not in_polygon(qx, qy, V, vstart[0], vstart[1]):
            continue
        covered = False
        for j in range(1, cx.shape[0]):
            if in_visibility_disc(qx, qy, j, cx, cy, cr, V, vstart):
                covered = True
                break
        if not covered:
            return True
    return False


@numba.njit(cache=True)
def circle_breaks_arc(ox, oy, r, t0, t1, cx, cy, cr, out, n):
    dx = cx - ox
    dy = cy - oy
    d = math.hypot(dx, dy)
    if d > 0.0 and math.isfinite(cr):
        cosa = (r * r + d * d - cr * cr) / (2.0 * r * d)
        if -1.0 < cosa < 1.0:
            phi = math.atan2(dy, dx)
            al = math.acos(cosa)
            n = push_angle(phi - al, t0, t1, out, n)
            n = push_angle(phi + al, t0, t1, out, n)
    return n


@numba.njit(cache=True)
def line_breaks_arc(ox, oy, r, t0, t1, nx, ny, c, out, n):
    """Angles where the circle (o, r) meets the line n·q = c."""
    nn = math.hypot(nx, ny)
    h = (c - (nx * ox + ny * oy)) / nn
    if -r < h < r:
        phi = math.atan2(ny, nx)
        al = math.acos(h / r)
        n = push_angle(phi - al, t0, t1, out, n)
        n = push_angle(phi + al, t0, t1, out, n)
    return n


@numba.njit(cache=True, inline="always")
def piece_frame(seg, s, eps):
    """Piece s of ``seg`` as (P0, P1, Q0, Q1, length, the step ``eps`` along its left normal (x, y)).

    The side tests probe the points a distance ``eps`` to the left and right of a sub-piece's
    midpoint; a piece of zero length has no normal (the step is 0).
    """
    P0 = seg[s, 0, 0]
    P1 = seg[s, 0, 1]
    Q0 = seg[s, 1, 0]
    Q1 = seg[s, 1, 1]
    Lh = math.hypot(Q0 - P0, Q1 - P1)
    if Lh == 0.0:
        return P0, P1, Q0, Q1, Lh, 0.0, 0.0
    return P0, P1, Q0, Q1, Lh, -(Q1 - P1) / Lh * eps, (Q0 - P0) / Lh * eps


@numba.njit(cache=True)
def emit_piece(out_seg, out_lab, out_org, n_out, last_s, last_t, s, prev, nxt, P0, P1, Q0, Q1, label, origin):
    """Append the sub-piece t ∈ [prev, nxt] of piece s (P→Q), merging it into the previous
    output when that one is the adjacent sub-piece of the same piece with the same label.
    Endpoints at t = 0 and t = 1 are copied, not recomputed, so input vertices stay exact.
    The caller makes room first (:func:`room_for_piece`).  Returns the updated (n_out, last_s, last_t)."""
    x1 = Q0 if nxt == 1.0 else P0 + nxt * (Q0 - P0)
    y1 = Q1 if nxt == 1.0 else P1 + nxt * (Q1 - P1)
    if n_out > 0 and last_s == s and last_t == prev and out_lab[n_out - 1] == label:
        out_seg[n_out - 1, 1, 0] = x1
        out_seg[n_out - 1, 1, 1] = y1
    else:
        out_seg[n_out, 0, 0] = P0 if prev == 0.0 else P0 + prev * (Q0 - P0)
        out_seg[n_out, 0, 1] = P1 if prev == 0.0 else P1 + prev * (Q1 - P1)
        out_seg[n_out, 1, 0] = x1
        out_seg[n_out, 1, 1] = y1
        out_lab[n_out] = label
        out_org[n_out] = origin
        n_out += 1
    return n_out, s, nxt


@numba.njit(cache=True)
def room_for_piece(out_seg, out_lab, out_org, n_out):
    """The output arrays of :func:`emit_piece`, copied into arrays twice as long when they are full.

    The union of two star-shaped polygons can have O(nm) boundary pieces, more than any
    buffer sized by counting edges, so the buffers grow instead of dropping a piece.
    """
    if n_out < out_seg.shape[0]:
        return out_seg, out_lab, out_org
    size = 2 * n_out + 8
    seg = np.empty((size, 2, 2))
    lab = np.empty(size, dtype=out_lab.dtype)
    org = np.empty(size, dtype=out_org.dtype)
    seg[:n_out] = out_seg[:n_out]
    lab[:n_out] = out_lab[:n_out]
    org[:n_out] = out_org[:n_out]
    return seg, lab, org


@numba.njit(cache=True)
def reflex_reach(V, s0, s1, xi, yi):
    """Distance from (xi, yi) to the nearest reflex corner of the ring V[s0:s1] (inf if none).

    A corner is reflex where the ring turns right by more than ``KINK_TURN`` rad (less is
    the round-off kink of a straight wall); a corner at (xi, yi) itself does not count.
    """
    best = math.inf
    for k in range(s0, s1):
        kp = k - 1 if k > s0 else s1 - 1
        kn = k + 1 if k + 1 < s1 else s0
        ex0 = V[k, 0] - V[kp, 0]
        ey0 = V[k, 1] - V[kp, 1]
        ex1 = V[kn, 0] - V[k, 0]
        ey1 = V[kn, 1] - V[k, 1]
        if ex0 * ey1 - ey0 * ex1 < -KINK_TURN * math.hypot(ex0, ey0) * math.hypot(ex1, ey1):
            d = math.hypot(V[k, 0] - xi, V[k, 1] - yi)
            if 0.0 < d < best:
                best = d
    return best


@numba.njit(cache=True)
def segment_distance(ax, ay, bx, by):
    """Distance from the origin to the segment ab."""
    dx = bx - ax
    dy = by - ay
    dd = dx * dx + dy * dy
    t = 0.0 if dd == 0.0 else min(1.0, max(0.0, -(ax * dx + ay * dy) / dd))
    return math.hypot(ax + t * dx, ay + t * dy)


@numba.njit(cache=True)
def sort_head(buf, n):
    """Sort ``buf[:n]`` in place and return that view: insertion sort, as a piece has few breakpoints.

    The order of a float array is unique up to equal values, so this gives what ``np.sort`` gives
    (which sorts the long ones).
    """
    if n > 48:
        buf[:n] = np.sort(buf[:n])
        return buf[:n]
    for u in range(1, n):
        v = buf[u]
        w = u - 1
        while w >= 0 and buf[w] > v:
            buf[w + 1] = buf[w]
            w -= 1
        buf[w + 1] = v
    return buf[:n]
