"""Compiled angular sweep for the visibility polygon VP (eq. 3); see :mod:`sim.geometry.visibility`.

``V`` holds all vertices of ∂A, ring after ring; ``nxt`` and ``prv`` the index
of the next and previous vertex along each one's ring (edge k runs from
vertex k to vertex ``nxt[k]``).  Coordinates are translated to the query
point, so the sweep works with directions from the origin.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.geometry.constants import FRONTIER, TWO_PI

__all__ = ["in_closed_domain", "sweep", "sweep_subset"]


@numba.njit(cache=True, inline="always")
def _angle(x, y):
    return math.atan2(y + 0.0, x + 0.0)


@numba.njit(cache=True, inline="always")
def _point_on_edge_along(ax, ay, bx, by, ux, uy):
    """Distance parameter t with t·u on the line through a, b (u need not be unit)."""
    ex = bx - ax
    ey = by - ay
    return (ax * ey - ay * ex) / (ux * ey - uy * ex)


@numba.njit(cache=True, inline="always")
def _edge_point(X, Y, nxt, grp, mem, mstart, e, g):
    """The point of edge e in direction g (translated coordinates) and its vertex index or -1."""
    j = nxt[e]
    if grp[e] == g:
        return X[e], Y[e], e
    if grp[j] == g:
        return X[j], Y[j], j
    r = mem[mstart[g]]
    t = _point_on_edge_along(X[e], Y[e], X[j], Y[j], X[r], Y[r])
    return t * X[r], t * Y[r], -1


@numba.njit(cache=True, inline="always")
def _locate(X, Y, nxt, live, tol):
    """(the vertex the origin is on or -1, the (live) edge it is on or -1)."""
    m = X.shape[0]
    at_vertex = -1
    on_edge = -1
    tol2 = tol * tol
    # Vertices snap from 100x farther than edges: between the two radii the edge-wedge
    # sweep would work with a vertex closer than its own round-off.
    vtol2 = 1e4 * tol2
    for k in range(m):
        if X[k] * X[k] + Y[k] * Y[k] <= vtol2:
            at_vertex = k
            break
    if at_vertex < 0:
        for k in range(m):
            if not live[k]:
                continue
            j = nxt[k]
            ex = X[j] - X[k]
            ey = Y[j] - Y[k]
            t = -(X[k] * ex + Y[k] * ey) / (ex * ex + ey * ey)
            if 0.0 < t < 1.0:
                cx = X[k] + t * ex
                cy = Y[k] + t * ey
                if cx * cx + cy * cy <= tol2:
                    on_edge = k
                    break
    return at_vertex, on_edge


@numba.njit(cache=True, inline="always")
def _pinch_wedges(X, Y, nxt, prv, at_vertex):
    """The interior wedges at vertex ``at_vertex``: (first walls, last walls), one pair per wedge.

    A wedge runs counter-clockwise from its first wall (an edge leaving the vertex, named by
    its index) to its last wall (an edge arriving at it).  An ordinary vertex has one wedge,
    between its own two edges.  At a pinch, a point that is a vertex of several rings (where
    holes touch each other or the outer ring), the edges of all those rings alternate about
    it, and each wedge of A lies between a leaving edge and the next arriving edge.
    """
    dup = np.flatnonzero((X == X[at_vertex]) & (Y == Y[at_vertex]))
    n = dup.shape[0]
    if n == 1:
        return np.array([at_vertex]), np.array([prv[at_vertex]])
    ang = np.empty(2 * n)
    for q in range(n):
        d = dup[q]
        ang[2 * q] = _angle(X[nxt[d]] - X[d], Y[nxt[d]] - Y[d])  # leaving along edge d
        ang[2 * q + 1] = _angle(X[prv[d]] - X[d], Y[prv[d]] - Y[d])  # arriving along edge prv[d]
    order = np.argsort(ang, kind="mergesort")
    firsts = np.empty(n, dtype=np.int64)
    lasts = np.empty(n, dtype=np.int64)
    w = 0
    for s in range(2 * n):
        a = order[s]
        b = order[(s + 1) % (2 * n)]
        if a % 2 == 0 and b % 2 == 1:
            firsts[w] = dup[a // 2]
            lasts[w] = prv[dup[b // 2]]
            w += 1
    return firsts[:w], lasts[:w]


@numba.njit(cache=True, inline="always")
def _wedge(X, Y, nxt, prv, at_vertex, on_edge, e_first, e_last):
    """For a point on ∂A, the interior wedge to sweep: (excluded edges, wedge?, start, width, first, last).

    The wedge runs from wall ``e_first`` (leaving the point) counter-clockwise to wall
    ``e_last`` (arriving at it); ``first`` and ``last`` are the vertices at their far ends.
    Every edge through the point is excluded (at a pinch, the edges of every ring there).
    """
    m = X.shape[0]
    excluded = np.zeros(m, dtype=np.bool_)  # edges through the query point
    wedge = at_vertex >= 0 or on_edge >= 0
    alpha = 0.0
    width = TWO_PI
    first_v = -1
    last_v = -1
    if at_vertex >= 0:
        for k in range(m):
            if X[k] == X[at_vertex] and Y[k] == Y[at_vertex]:
                excluded[k] = True
                excluded[prv[k]] = True
    elif on_edge >= 0:
        excluded[on_edge] = True
    if wedge:
        first_v = nxt[e_first]
        last_v = e_last
        alpha = _angle(X[first_v], Y[first_v])
        width = _angle(X[last_v], Y[last_v]) - alpha
        if width <= 0.0:
            width += TWO_PI
    return excluded, wedge, alpha, width, first_v, last_v


@numba.njit(cache=True, inline="always")
def _directions(X, Y, at_vertex, wedge, alpha, width, first_v, last_v):
    """Vertex directions relative to ``alpha``, sorted and grouped: (rel, order, group of each, groups)."""
    m = X.shape[0]
    rel = np.empty(m)
    use = np.zeros(m, dtype=np.bool_)
    for k in range(m):
        if at_vertex >= 0 and X[k] == X[at_vertex] and Y[k] == Y[at_vertex]:
            continue  # the query point itself (at a pinch, a vertex of several rings)
        a = _angle(X[k], Y[k]) - alpha
        if wedge:
            if a < 0.0:
                a += TWO_PI
            if k == first_v:
                a = 0.0
            elif k == last_v:
                a = width
            if a > width:
                continue
        rel[k] = a
        use[k] = True
    idx = np.flatnonzero(use)
    order = idx[np.argsort(rel[idx], kind="mergesort")]
    n_use = order.shape[0]
    grp = np.full(m, -1, dtype=np.int64)
    n_groups = 0
    for s in range(n_use):
        k = order[s]
        same = False
        if s > 0:
            q = order[s - 1]
            same = rel[k] == rel[q] or (X[k] * Y[q] - Y[k] * X[q] == 0.0 and X[k] * X[q] + Y[k] * Y[q] > 0.0)
        if not same:
            n_groups += 1
        grp[k] = n_groups - 1
    if not wedge and n_groups > 1:
        # The first and last groups may be one direction split by the ±π cut of atan2.
        k0 = order[0]
        k1 = order[n_use - 1]
        if X[k0] * Y[k1] - Y[k0] * X[k1] == 0.0 and X[k0] * X[k1] + Y[k0] * Y[k1] > 0.0:
            last = grp[k1]
            for s in range(n_use):
                if grp[order[s]] == last:
                    grp[order[s]] = 0
            n_groups -= 1
    return rel, order, grp, n_groups


@numba.njit(cache=True, inline="always")
def _members(rel, order, grp, n_groups):
    """The members of each direction group, contiguous: (mem, mstart, the group angles closed by +2π)."""
    n_use = order.shape[0]
    mcount = np.zeros(n_groups + 1, dtype=np.int64)
    for s in range(n_use):
        mcount[grp[order[s]] + 1] += 1
    mstart = np.cumsum(mcount)
    mem = np.empty(n_use, dtype=np.int64)
    fill = mstart[:-1].copy()
    for s in range(n_use):
        g = grp[order[s]]
        mem[fill[g]] = order[s]
        fill[g] += 1
    gang = np.empty(n_groups + 1)
    for g in range(n_groups):
        gang[g] = rel[mem[mstart[g]]]
    gang[n_groups] = gang[0] + TWO_PI
    return mem, mstart, gang


@numba.njit(cache=True, inline="always")
def _sector_edges(X, Y, nxt, prv, excluded, mem, mstart, gang, alpha, n_sectors):
    """The nearest edge in each open sector, with an incremental active-edge set; (edges, all found?)."""
    m = X.shape[0]
    active = np.empty(m, dtype=np.int64)
    pos = np.full(m, -1, dtype=np.int64)
    n_active = 0
    th = alpha + 0.5 * (gang[0] + gang[1])
    dx = math.cos(th)
    dy = math.sin(th)
    for e in range(m):
        if excluded[e]:
            continue
        j = nxt[e]
        ca = dx * Y[e] - dy * X[e]
        cb = dx * Y[j] - dy * X[j]
        if (ca > 0.0 and cb < 0.0) or (ca < 0.0 and cb > 0.0):
            if _point_on_edge_along(X[e], Y[e], X[j], Y[j], dx, dy) > 0.0:
                pos[e] = n_active
                active[n_active] = e
                n_active += 1
    sec_edge = np.empty(n_sectors, dtype=np.int64)
    for g in range(n_sectors):
        if g > 0:
            for s in range(mstart[g], mstart[g + 1]):
                k = mem[s]
                for e in (k, prv[k]):
                    if excluded[e]:
                        continue
                    if pos[e] >= 0:
                        last = active[n_active - 1]
                        active[pos[e]] = last
                        pos[last] = pos[e]
                        pos[e] = -1
                        n_active -= 1
                    else:
                        pos[e] = n_active
                        active[n_active] = e
                        n_active += 1
        th = alpha + 0.5 * (gang[g] + gang[g + 1])
        dx = math.cos(th)
        dy = math.sin(th)
        best = -1
        best_t = np.inf
        for s in range(n_active):
            e = active[s]
            j = nxt[e]
            t = _point_on_edge_along(X[e], Y[e], X[j], Y[j], dx, dy)
            if 0.0 < t < best_t:
                best_t = t
                best = e
        if best < 0:
            return sec_edge, False
        sec_edge[g] = best
    return sec_edge, True


@numba.njit(cache=True, inline="always")
def _walls_along(X, Y, nxt, excluded, grp, mem, mstart, g, end_v, end_e, ivl_lo, ivl_hi, ivl_lab):
    """The walls lying along direction g, as distance intervals [lo, hi] from the origin and their edge.

    At the first and last direction of a wedge the wall through the origin, edge ``end_e``
    ending at vertex ``end_v``, counts too (both -1 otherwise).  Returns the count.
    """
    n_ivl = 0
    for s in range(mstart[g], mstart[g + 1]):
        k = mem[s]
        j = nxt[k]
        if not excluded[k] and grp[j] == g:
            dk = math.hypot(X[k], Y[k])
            dj = math.hypot(X[j], Y[j])
            ivl_lo[n_ivl] = min(dk, dj)
            ivl_hi[n_ivl] = max(dk, dj)
            ivl_lab[n_ivl] = k
            n_ivl += 1
    if end_v >= 0:
        ivl_lo[n_ivl] = 0.0
        ivl_hi[n_ivl] = math.hypot(X[end_v], Y[end_v])
        ivl_lab[n_ivl] = end_e
        n_ivl += 1
    return n_ivl


@numba.njit(cache=True, inline="always")
def _radial_jump(X, Y, mem, mstart, g, walls, n_ivl, cur_x, cur_y, cur_v, tx, ty, tv, out, n_out, bp_d, bp_v):
    """Append the radial jump from (cur_x, cur_y) to (tx, ty) along direction g to ``out``.

    The walls along g, ``walls = (lo, hi, edge)`` intervals, split the jump: a piece on a
    wall carries its edge, the rest is frontier.  Returns (count, the point reached).
    """
    ivl_lo, ivl_hi, ivl_lab = walls
    PX, PY, PV, LB = out
    d0 = math.hypot(cur_x, cur_y)
    d1 = math.hypot(tx, ty)
    lo = min(d0, d1)
    hi = max(d0, d1)
    nb = 0
    for s in range(mstart[g], mstart[g + 1]):
        k = mem[s]
        dk = math.hypot(X[k], Y[k])
        if lo < dk < hi:
            for w in range(n_ivl):
                if dk == ivl_lo[w] or dk == ivl_hi[w]:
                    bp_d[nb] = dk
                    bp_v[nb] = k
                    nb += 1
                    break
    o = np.argsort(bp_d[:nb])
    if d1 < d0:
        o = o[::-1]
    for q in range(nb + 1):
        if q < nb:
            nx = X[bp_v[o[q]]]
            ny = Y[bp_v[o[q]]]
            nv = bp_v[o[q]]
        else:
            nx, ny, nv = tx, ty, tv
        if nx == cur_x and ny == cur_y:
            continue
        mid = 0.5 * (math.hypot(cur_x, cur_y) + math.hypot(nx, ny))
        lab = FRONTIER
        for w in range(n_ivl):
            if ivl_lo[w] <= mid <= ivl_hi[w]:
                lab = ivl_lab[w]
                break
        if not (n_out > 0 and lab >= 0 and LB[n_out - 1] == lab):
            PX[n_out] = cur_x
            PY[n_out] = cur_y
            PV[n_out] = cur_v
            LB[n_out] = lab
            n_out += 1
        cur_x, cur_y, cur_v = nx, ny, nv
    return n_out, cur_x, cur_y, cur_v


@numba.njit(cache=True, inline="always")
def _boundary(X, Y, nxt, prv, excluded, grp, mem, mstart, sec_edge, n_groups, wedge, located, ends):
    """VP's boundary: sector pieces joined by radial pieces; (x, y, vertex or -1, label) per point, count."""
    at_vertex = located[0]
    first_v, last_v, e_first, e_last = ends
    m = X.shape[0]
    n_sectors = sec_edge.shape[0]
    cap = 2 * m + 2 * n_groups + 8
    PX = np.empty(cap)
    PY = np.empty(cap)
    PV = np.empty(cap, dtype=np.int64)  # input vertex index of each point, or -1
    LB = np.empty(cap, dtype=np.int64)
    walls = (np.empty(m + 2), np.empty(m + 2), np.empty(m + 2, dtype=np.int64))
    bp_d = np.empty(2 * m + 4)
    bp_v = np.empty(2 * m + 4, dtype=np.int64)
    n_out = 0
    if wedge:
        cur_x, cur_y, cur_v = 0.0, 0.0, at_vertex
    else:
        cur_x, cur_y, cur_v = _edge_point(X, Y, nxt, grp, mem, mstart, sec_edge[0], 0)
    start_x, start_y, start_v = cur_x, cur_y, cur_v
    for step in range(n_sectors + 1):
        if wedge:
            g = step if step < n_sectors else n_groups - 1
        else:
            g = step % n_groups
        if step < n_sectors:
            tx, ty, tv = _edge_point(X, Y, nxt, grp, mem, mstart, sec_edge[step], g)
        elif wedge:
            tx, ty, tv = 0.0, 0.0, at_vertex
        else:
            tx, ty, tv = start_x, start_y, start_v
        if tx != cur_x or ty != cur_y:
            # A radial jump at direction g.  Walls lying along g split it into pieces.
            end_v, end_e = -1, -1
            if wedge and (step == 0 or step == n_sectors):
                end_v = first_v if step == 0 else last_v
                end_e = e_first if step == 0 else e_last
            n_ivl = _walls_along(
                X, Y, nxt, excluded, grp, mem, mstart, g, end_v, end_e, walls[0], walls[1], walls[2]
            )
            n_out, cur_x, cur_y, cur_v = _radial_jump(
                X,
                Y,
                mem,
                mstart,
                g,
                walls,
                n_ivl,
                cur_x,
                cur_y,
                cur_v,
                tx,
                ty,
                tv,
                (PX, PY, PV, LB),
                n_out,
                bp_d,
                bp_v,
            )
        if step < n_sectors:
            e = sec_edge[step]
            g_end = g + 1 if (wedge or g + 1 < n_groups) else 0
            ex_, ey_, ev_ = _edge_point(X, Y, nxt, grp, mem, mstart, e, g_end)
            if ex_ != cur_x or ey_ != cur_y:
                if not (n_out > 0 and LB[n_out - 1] == e):
                    PX[n_out] = cur_x
                    PY[n_out] = cur_y
                    PV[n_out] = cur_v
                    LB[n_out] = e
                    n_out += 1
                cur_x, cur_y, cur_v = ex_, ey_, ev_
    return PX, PY, PV, LB, n_out


@numba.njit(cache=True)
def sweep(px, py, V, nxt, prv, tol):
    """Angular sweep about (px, py).

    Returns ``(points, labels, first_v, last_v)``: VP's vertices in
    counter-clockwise order and, for each, the label of the boundary piece that
    starts there: the index of the edge (named by its first vertex) for a wall,
    or ``FRONTIER``.  For a point on ∂A, ``first_v`` and ``last_v`` are the
    vertices along the two walls leaving it (A lies counter-clockwise from the
    first to the last); both are -1 for an interior point.  Fewer than three
    points mean a degenerate polygon.

    At a pinch (a vertex of several rings) A has several wedges there: each is
    swept on its own and VP is their fans one after another, counter-clockwise,
    its boundary passing through the point between them; ``first_v`` and
    ``last_v`` then belong to the widest wedge.
    """
    pts, labels, _verts, first_v, last_v, _trimmed = sweep_subset(
        px, py, V, nxt, prv, np.ones(V.shape[0], dtype=np.bool_), tol
    )
    return pts, labels, first_v, last_v


@numba.njit(cache=True)
def sweep_subset(px, py, V, nxt, prv, live, tol):
    """The sweep of :func:`sweep` over the edges k with ``live[k]`` only (edge k runs from k to nxt[k]).

    A vertex whose edge is not live still gives a direction, so the dead edges
    change nothing but the cut of the boundary into sectors.  Returns
    ``(points, labels, vertex, first_v, last_v, trimmed)``: as :func:`sweep`, plus
    the input vertex each point is a copy of (-1 for a point computed on an edge)
    and whether the sweep's starting point was dropped because the wall through
    it continues on both sides (then the polygon starts at its first corner; at a
    pinch, whose fans all start at the point itself, it is False).
    """
    m = V.shape[0]
    X = np.empty(m)
    Y = np.empty(m)
    for k in range(m):
        X[k] = (V[k, 0] - px) + 0.0
        Y[k] = (V[k, 1] - py) + 0.0
    at_vertex, on_edge = _locate(X, Y, nxt, live, tol)
    if at_vertex >= 0:
        firsts, lasts = _pinch_wedges(X, Y, nxt, prv, at_vertex)
    else:
        firsts = np.array([on_edge])
        lasts = np.array([on_edge])
    if firsts.shape[0] == 1:
        return _sweep_wedge(px, py, V, X, Y, nxt, prv, live, (at_vertex, on_edge), firsts[0], lasts[0])
    n_w = firsts.shape[0]
    parts = []
    part_labels = []
    part_verts = []
    best_first, best_last, best_width = -1, -1, -1.0
    total = 0
    for w in range(n_w):
        pts, labs, verts, f_v, l_v, _t = _sweep_wedge(
            px, py, V, X, Y, nxt, prv, live, (at_vertex, on_edge), firsts[w], lasts[w]
        )
        parts.append(pts)
        part_labels.append(labs)
        part_verts.append(verts)
        total += pts.shape[0]
        width = _angle(X[l_v] - X[at_vertex], Y[l_v] - Y[at_vertex])
        width -= _angle(X[f_v] - X[at_vertex], Y[f_v] - Y[at_vertex])
        if width <= 0.0:
            width += TWO_PI
        if width > best_width:
            best_first, best_last, best_width = f_v, l_v, width
    out = np.empty((total, 2))
    lab_out = np.empty(total, dtype=np.int64)
    v_out = np.empty(total, dtype=np.int64)
    n = 0
    for w in range(n_w):
        k = parts[w].shape[0]
        out[n : n + k] = parts[w]
        lab_out[n : n + k] = part_labels[w]
        v_out[n : n + k] = part_verts[w]
        n += k
    return out, lab_out, v_out, best_first, best_last, False


@numba.njit(cache=True)
def _sweep_wedge(px, py, V, X, Y, nxt, prv, live, located, e_first, e_last):
    """The sweep about (px, py) over one wedge (from wall e_first to wall e_last; all directions inside A)."""
    at_vertex, on_edge = located
    excluded, wedge, alpha, width, first_v, last_v = _wedge(
        X, Y, nxt, prv, at_vertex, on_edge, e_first, e_last
    )
    excluded |= ~live
    rel, order, grp, n_groups = _directions(X, Y, at_vertex, wedge, alpha, width, first_v, last_v)
    mem, mstart, gang = _members(rel, order, grp, n_groups)
    n_sectors = n_groups - 1 if wedge else n_groups
    none = (np.empty((0, 2)), np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64))
    if n_sectors <= 0:
        return none[0], none[1], none[2], first_v, last_v, False
    sec_edge, found = _sector_edges(X, Y, nxt, prv, excluded, mem, mstart, gang, alpha, n_sectors)
    if not found:
        return none[0], none[1], none[2], first_v, last_v, False
    PX, PY, PV, LB, n_out = _boundary(
        X,
        Y,
        nxt,
        prv,
        excluded,
        grp,
        mem,
        mstart,
        sec_edge,
        n_groups,
        wedge,
        (at_vertex, on_edge),
        (first_v, last_v, e_first, e_last),
    )
    first = 1 if (n_out > 1 and LB[0] >= 0 and LB[n_out - 1] == LB[0]) else 0
    out = np.empty((n_out - first, 2))
    lab_out = np.empty(n_out - first, dtype=np.int64)
    v_out = PV[first:n_out].copy()
    for s in range(first, n_out):
        v = PV[s]
        if v >= 0:
            # input vertices keep their exact coordinates
            out[s - first, 0] = V[v, 0]
            out[s - first, 1] = V[v, 1]
        elif wedge and PX[s] == 0.0 and PY[s] == 0.0:
            out[s - first, 0] = px
            out[s - first, 1] = py
        else:
            out[s - first, 0] = PX[s] + px
            out[s - first, 1] = PY[s] + py
        lab_out[s - first] = LB[s]
    return out, lab_out, v_out, first_v, last_v, first == 1


@numba.njit(cache=True)
def in_closed_domain(px, py, V, nxt, tol):
    """Even-odd crossing test, with points within ``tol`` of ∂A counted as inside."""
    inside = False
    tol2 = tol * tol
    for k in range(V.shape[0]):
        j = nxt[k]
        ax = V[k, 0] - px
        ay = V[k, 1] - py
        bx = V[j, 0] - px
        by = V[j, 1] - py
        if (ay > 0.0) != (by > 0.0):
            if (ax * by - ay * bx > 0.0) == (by > ay):
                inside = not inside
        ex = bx - ax
        ey = by - ay
        ll = ex * ex + ey * ey
        # an edge an ulp long can round to no length relative to p: its nearest point is its start
        t = 0.0 if ll == 0.0 else min(1.0, max(0.0, -(ax * ex + ay * ey) / ll))
        cx = ax + t * ex
        cy = ay + t * ey
        if cx * cx + cy * cy <= tol2:
            return True
    return inside
