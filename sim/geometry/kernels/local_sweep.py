"""Compiled range-limited visibility: the sweep of :mod:`sim.geometry.kernels.sweep` over the walls near x.

A query asks for VP(x) exact within a radius ρ.  The walls within a radius R > ρ of
x come from the grid of :mod:`sim.geometry.kernels.grid`, and the sweep runs over
them alone, closed by a square around x beyond all of them.  Inside the open disc
B(x, R) that polygon *is* VP(x): a point there is seen iff the segment from x to it
meets no wall, and every wall it could meet is within R.  Its corners inside B(x, R)
are VP's corners, computed by the same arithmetic from the same edge and the same
ray (every corner of VP is a vertex of ∂A, or the point where the ray through a
vertex of ∂A, nearer than it, meets an edge).

The answer is then checked, against ρ' = max(ρ, the distance to its nearest reflex
corner), so that the pieces meeting B(x, ρ') and the nearest reflex corner (which
the laws read) are VP's, bit for bit.  Every piece that meets B(x, ρ') must

* have both ends inside B(x, R) (less a relative 1e-9 for round-off); or
* be a frontier from a corner inside: its far end is then recomputed as the full
  sweep computes it, on the first edge past the corner along its ray (found by a
  walk through the grid); or
* be a wall whose triangle with x meets no edge beyond R, so that nothing beyond
  R hides any of it.

And no vertex outside the walls swept (nor one of the closing square) may lie within
1e-10 rad of the ray through a corner computed on an edge: the full sweep computes
such a corner along the first vertex in its direction, which might be that one.

When a check fails R doubles; the full sweep answers once R would take in a given
share of all edges.  An accepted answer differs from the full sweep only in pieces
outside B(x, ρ') and, as a cyclic sequence, may start at another corner.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.geometry.constants import CLOSURE, FRONTIER
from sim.geometry.kernels.grid import edges_near, ray_first_edge, ray_meets_vertex, triangle_meets_edge
from sim.geometry.kernels.primitives import reflex_reach, segment_distance
from sim.geometry.kernels.sweep import sweep_subset

__all__ = ["limited_sweeps"]

# the closing square's corners, turned so that its diagonals are unlikely to run through a vertex
_G = 0.6180339887498949
_CORNERS = np.array([(1.0, _G), (-_G, 1.0), (-1.0, -_G), (_G, -1.0)])
_RAY_TOL = 1e-10
_MARGIN = 1e-9


@numba.njit(cache=True)
def _local_arrays(px, py, R, V, nxt, prv, cand, n_cand, stamp_e, qid, stamp_v, loc):
    """The candidate walls as a polygon soup: (vertices, next, previous, live, their global numbers).

    Local vertices keep the order of their global numbers, so that ties between equal
    directions break as in the full sweep.  After them come the closing square's four
    corners and one dead vertex, the "previous" of every wall end whose previous edge
    is not a candidate.
    """
    count = 0
    ends = np.empty(2 * n_cand, dtype=np.int64)
    for s in range(n_cand):
        for g in (cand[s], nxt[cand[s]]):
            if stamp_v[g] != qid:
                stamp_v[g] = qid
                ends[count] = g
                count += 1
    glob = np.sort(ends[:count])
    far = 0.0
    for k in range(count):
        loc[glob[k]] = k
        far = max(far, math.hypot(V[glob[k], 0] - px, V[glob[k], 1] - py))
    n = count + 5
    Vl = np.empty((n, 2))
    nl = np.empty(n, dtype=np.int64)
    pl = np.empty(n, dtype=np.int64)
    live = np.zeros(n, dtype=np.bool_)
    dead = count + 4
    for k in range(count):
        g = glob[k]
        Vl[k, 0] = V[g, 0]
        Vl[k, 1] = V[g, 1]
        if stamp_e[g] == qid:
            nl[k] = loc[nxt[g]]
            live[k] = True
        else:
            nl[k] = k
        pl[k] = loc[prv[g]] if stamp_e[prv[g]] == qid else dead
    # the square's inscribed circle, of radius 0.83·half, holds every candidate and B(x, R)
    half = 2.0 * max(far, R)
    for q in range(4):
        k = count + q
        Vl[k, 0] = px + half * _CORNERS[q, 0]
        Vl[k, 1] = py + half * _CORNERS[q, 1]
        nl[k] = count + (q + 1) % 4
        pl[k] = count + (q + 3) % 4
        live[k] = True
    Vl[dead] = Vl[count]
    nl[dead] = dead
    pl[dead] = dead
    return Vl, nl, pl, live, glob


@numba.njit(cache=True)
def _off_ray(px, py, ux, uy, Vl, n_real, V, vgrid, stamp_v, qid, own):
    """Whether no vertex lies within ``_RAY_TOL`` rad of the ray from p along u.

    Checked are the closing square's corners, the dead vertex and every vertex outside the
    local set (through the grid); with ``own >= 0`` also the local real vertices but ``own``.
    """
    lo = n_real if own < 0 else 0
    for k in range(lo, Vl.shape[0]):
        if k == own:
            continue
        qx = Vl[k, 0] - px
        qy = Vl[k, 1] - py
        if qx * ux + qy * uy > 0.0 and abs(qx * uy - qy * ux) <= _RAY_TOL * math.hypot(qx, qy) * math.hypot(
            ux, uy
        ):
            return False
    return not ray_meets_vertex(px, py, ux, uy, V, vgrid, stamp_v, qid, _RAY_TOL)


@numba.njit(cache=True)
def _far_end(px, py, k, Vl, glob, V, nxt, grids, stamp_v, qid, pad):
    """The far end of the frontier from local vertex k as the full sweep computes it, or (nan, nan).

    The full sweep puts it on the first edge past the corner along the ray from p, at
    t·(corner − p) for that edge's t: the corner leads its direction when no other vertex lies
    on the ray, which is checked.  A near tie between two edges gives up.
    """
    egrid, vgrid = grids
    ux = (Vl[k, 0] - px) + 0.0
    uy = (Vl[k, 1] - py) + 0.0
    if not _off_ray(px, py, ux, uy, Vl, glob.shape[0], V, vgrid, stamp_v, qid, k):
        return math.nan, math.nan
    e, t, t2 = ray_first_edge(px, py, ux, uy, 1.0, glob[k], V, nxt, egrid, pad)
    if e < 0 or not t2 - t > 1e-9 * t:
        return math.nan, math.nan
    return t * ux + px, t * uy + py


@numba.njit(cache=True)
def _piece_distance(px, py, pts, s):
    n = pts.shape[0]
    t = (s + 1) % n
    return segment_distance(pts[s, 0] - px, pts[s, 1] - py, pts[t, 0] - px, pts[t, 1] - py)


@numba.njit(cache=True)
def _reach_out(px, py, pts, lab, pv, inner, outer, n_real, local, grids, stamps, qid, pad):
    """First pass of the check: patch frontier far ends, test walls that reach out of B(x, R).

    Returns (ok, trusted point?, patched point?, verified piece?); ``pts`` and ``pv`` are patched
    in place, and a patched frontier counts as verified.  ``local = (Vl, glob, V, nxt)``,
    ``grids = (edge grid, vertex grid)``.
    """
    Vl, glob, V, nxt = local
    stamp_e, stamp_v = stamps
    n = pts.shape[0]
    trusted = np.empty(n, dtype=np.bool_)
    for s in range(n):
        trusted[s] = math.hypot(pts[s, 0] - px, pts[s, 1] - py) < inner
    patched = np.zeros(n, dtype=np.bool_)
    verified = np.zeros(n, dtype=np.bool_)
    for s in range(n):
        t = (s + 1) % n
        if (trusted[s] and trusted[t]) or _piece_distance(px, py, pts, s) > outer:
            continue
        if lab[s] == FRONTIER:
            near = s if trusted[s] else t
            far = t if trusted[s] else s
            if not trusted[near] or patched[near] or not 0 <= pv[near] < n_real:
                return False, trusted, patched, verified
            fx, fy = _far_end(px, py, pv[near], Vl, glob, V, nxt, grids, stamp_v, qid, pad)
            if math.isnan(fx):
                return False, trusted, patched, verified
            pts[far, 0] = fx
            pts[far, 1] = fy
            pv[far] = -1
            trusted[far] = True
            patched[far] = True
            verified[s] = True
        elif 0 <= lab[s] < n_real and not (patched[s] or patched[t]):
            # walls ending at a vertex of the piece touch its triangle there only
            ends = (glob[pv[s]] if 0 <= pv[s] < n_real else -1, glob[pv[t]] if 0 <= pv[t] < n_real else -1)
            tri = (px, py, pts[s, 0], pts[s, 1], pts[t, 0], pts[t, 1])
            if triangle_meets_edge(tri, V, nxt, grids[0], stamp_e, qid, ends, pad):
                return False, trusted, patched, verified
            verified[s] = True
        else:
            return False, trusted, patched, verified
    return True, trusted, patched, verified


@numba.njit(cache=True)
def _certified(px, py, rho, R, pts, lab, pv, local, grids, stamps, qid, pad):
    """The checks of the module notes (patching frontier far ends in place); returns (accepted, ρ')."""
    Vl, glob, V, _nxt = local
    stamp_v = stamps[1]
    n = pts.shape[0]
    n_real = glob.shape[0]
    rho_eff = max(rho, reflex_reach(pts, 0, n, px, py))
    inner = R * (1.0 - _MARGIN)
    outer = rho_eff * (1.0 + _MARGIN)
    if not outer < inner:
        return False, rho_eff
    ok, trusted, patched, verified = _reach_out(
        px, py, pts, lab, pv, inner, outer, n_real, local, grids, stamps, qid, pad
    )
    if not ok:
        return False, rho_eff
    for s in range(n):
        t = (s + 1) % n
        if _piece_distance(px, py, pts, s) > outer:
            continue
        # the piece beyond a patched far end ran along the edge the sweep saw there, not the true one
        beyond_patch = (patched[s] or patched[t]) and not (verified[s] and lab[s] == FRONTIER)
        if beyond_patch or not (verified[s] or (trusted[s] and trusted[t])):
            return False, rho_eff
        for q in (s, t):
            ux = pts[q, 0] - px
            uy = pts[q, 1] - py
            if pv[q] >= 0 or patched[q] or (ux == 0.0 and uy == 0.0):
                continue
            if not _off_ray(px, py, ux, uy, Vl, n_real, V, grids[1], stamp_v, qid, -1):
                return False, rho_eff
    # the nearest reflex corner of the patched polygon must still lie in the checked disc
    if not reflex_reach(pts, 0, n, px, py) <= rho_eff:
        return False, rho_eff
    return True, rho_eff


@numba.njit(cache=True)
def _limited_one(px, py, rho, V, nxt, prv, tol, grids, full_share, scratch, qid):
    """One range-limited query; returns (points, labels, vertex, first_v, last_v, exact radius, next qid).

    The exact radius is ρ' of the module notes, or inf when the full sweep answered.
    """
    stamp_e, stamp_v, loc, cand = scratch
    egrid = grids[0]
    m = V.shape[0]
    pad = grids[2]
    R = 1.25 * rho
    while True:
        qid += 2
        n_cand = edges_near(px, py, R, V, nxt, egrid, stamp_e, qid, cand)
        if n_cand > full_share * m or n_cand == m:
            break
        Vl, nl, pl, live, glob = _local_arrays(
            px, py, R, V, nxt, prv, cand, n_cand, stamp_e, qid, stamp_v, loc
        )
        pts, lab, pv, f_v, l_v, _trimmed = sweep_subset(px, py, Vl, nl, pl, live, tol)
        n_real = glob.shape[0]
        rho_eff = rho
        if pts.shape[0] >= 3:
            ok, rho_eff = _certified(
                px,
                py,
                rho,
                R,
                pts,
                lab,
                pv,
                (Vl, glob, V, nxt),
                (egrid, grids[1]),
                (stamp_e, stamp_v),
                qid,
                pad,
            )
            if ok:
                for s in range(lab.shape[0]):
                    if lab[s] >= n_real:
                        lab[s] = CLOSURE
                    elif lab[s] >= 0:
                        lab[s] = glob[lab[s]]
                f_g = glob[f_v] if f_v >= 0 else -1
                l_g = glob[l_v] if l_v >= 0 else -1
                return pts, lab, f_g, l_g, rho_eff, qid
        R = max(2.0 * R, 1.25 * rho_eff) if math.isfinite(rho_eff) else 2.0 * R
    pts, lab, _pv, f_v, l_v, _trimmed = sweep_subset(px, py, V, nxt, prv, np.ones(m, dtype=np.bool_), tol)
    return pts, lab, f_v, l_v, np.inf, qid


@numba.njit(cache=True)
def limited_sweeps(P, rho, V, nxt, prv, tol, grids, full_share):
    """Range-limited sweeps about every point P[i], exact within rho[i] (inf: the full sweep).

    Returns (points, labels, ptr, first_v, last_v, exact radius): the polygon of point i is
    ``points[ptr[i]:ptr[i + 1]]``.
    """
    n = P.shape[0]
    m = V.shape[0]
    scratch = (
        np.zeros(m, dtype=np.int64),
        np.zeros(m, dtype=np.int64),
        np.zeros(m, dtype=np.int64),
        np.empty(m, dtype=np.int64),
    )
    parts = []
    labs = []
    ptr = np.zeros(n + 1, dtype=np.int64)
    first = np.empty(n, dtype=np.int64)
    last = np.empty(n, dtype=np.int64)
    exact = np.empty(n)
    qid = 1
    ones = np.ones(m, dtype=np.bool_)
    for i in range(n):
        if math.isfinite(rho[i]):
            pts, lab, f_v, l_v, ex, qid = _limited_one(
                P[i, 0], P[i, 1], rho[i], V, nxt, prv, tol, grids, full_share, scratch, qid
            )
        else:
            pts, lab, _pv, f_v, l_v, _t = sweep_subset(P[i, 0], P[i, 1], V, nxt, prv, ones, tol)
            ex = np.inf
        parts.append(pts)
        labs.append(lab)
        ptr[i + 1] = ptr[i] + pts.shape[0]
        first[i] = f_v
        last[i] = l_v
        exact[i] = ex
    out = np.empty((ptr[n], 2))
    lab_out = np.empty(ptr[n], dtype=np.int64)
    for i in range(n):
        out[ptr[i] : ptr[i + 1]] = parts[i]
        lab_out[ptr[i] : ptr[i + 1]] = labs[i]
    return out, lab_out, ptr, first, last, exact
