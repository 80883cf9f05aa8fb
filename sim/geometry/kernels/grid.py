"""A uniform grid over the boundary of A: which edges lie near a point, which vertices lie on a ray.

The grid is built once per environment (:func:`grid_build`) and held as flat
arrays: ``(x0, y0, size, nx, ny)`` for the cells and two CSR lists, the edges
meeting each cell and the vertices in each cell.  Both lists are padded by
``pad``: an edge or vertex within ``pad`` of a cell is listed in it, so a query
that stays inside the listed cells cannot miss something within ``pad`` of its
region.  The queries answer with supersets, never with fewer items than asked.

Per query the kernels mark what they collect in a caller's scratch array
(``stamp[k] == qid``), so nothing of size m is cleared between queries.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "cell_range",
    "edges_near",
    "grid_build",
    "ray_first_edge",
    "ray_meets_vertex",
    "triangle_meets_edge",
]


@numba.njit(cache=True)
def _segment_box_distance(ax, ay, bx, by, x0, y0, x1, y1):
    """A lower bound ≥ 0 of the distance between segment ab and the box [x0, x1] × [y0, y1] (0 if they meet)."""
    # the segment's bounding box apart from the box
    gx = max(0.0, max(x0 - max(ax, bx), min(ax, bx) - x1))
    gy = max(0.0, max(y0 - max(ay, by), min(ay, by) - y1))
    if gx > 0.0 or gy > 0.0:
        return math.hypot(gx, gy)
    # the line through ab separates the box's corners by at least this much, else they meet
    dx = bx - ax
    dy = by - ay
    ln = math.hypot(dx, dy)
    if ln == 0.0:
        return 0.0
    lo = math.inf
    hi = -math.inf
    for cx, cy in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
        s = (dx * (cy - ay) - dy * (cx - ax)) / ln
        lo = min(lo, s)
        hi = max(hi, s)
    if lo > 0.0:
        return lo
    if hi < 0.0:
        return -hi
    return 0.0


@numba.njit(cache=True)
def cell_range(lo, hi, origin, size, n):
    """The cells [i0, i1] of one axis that meet [lo, hi], clipped to 0..n-1 (i0 > i1: none)."""
    i0 = math.floor((lo - origin) / size)
    i1 = math.floor((hi - origin) / size)
    return max(i0, 0), min(i1, n - 1)


@numba.njit(cache=True)
def grid_build(V, nxt, x0, y0, size, nx, ny, pad):
    """CSR lists of the edges meeting each cell and of the vertices in each cell, both padded by ``pad``.

    Returns (edge_ptr, edge_idx, vertex_ptr, vertex_idx); cell (i, j) is number ``j * nx + i``.
    """
    m = V.shape[0]
    n_cells = nx * ny
    for_edges = np.zeros(n_cells + 1, dtype=np.int64)
    for_verts = np.zeros(n_cells + 1, dtype=np.int64)
    for rnd in range(2):
        ecount = np.zeros(n_cells, dtype=np.int64)
        vcount = np.zeros(n_cells, dtype=np.int64)
        if rnd == 1:
            edge_idx = np.empty(for_edges[n_cells], dtype=np.int64)
            vert_idx = np.empty(for_verts[n_cells], dtype=np.int64)
        for k in range(m):
            ax = V[k, 0]
            ay = V[k, 1]
            bx = V[nxt[k], 0]
            by = V[nxt[k], 1]
            i0, i1 = cell_range(min(ax, bx) - pad, max(ax, bx) + pad, x0, size, nx)
            j0, j1 = cell_range(min(ay, by) - pad, max(ay, by) + pad, y0, size, ny)
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    cx0 = x0 + i * size
                    cy0 = y0 + j * size
                    if _segment_box_distance(ax, ay, bx, by, cx0, cy0, cx0 + size, cy0 + size) <= pad:
                        c = j * nx + i
                        if rnd == 1:
                            edge_idx[for_edges[c] + ecount[c]] = k
                        ecount[c] += 1
            i0, i1 = cell_range(ax - pad, ax + pad, x0, size, nx)
            j0, j1 = cell_range(ay - pad, ay + pad, y0, size, ny)
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    c = j * nx + i
                    if rnd == 1:
                        vert_idx[for_verts[c] + vcount[c]] = k
                    vcount[c] += 1
        if rnd == 0:
            for_edges[1:] = np.cumsum(ecount)
            for_verts[1:] = np.cumsum(vcount)
    return for_edges, edge_idx, for_verts, vert_idx


@numba.njit(cache=True)
def edges_near(px, py, radius, V, nxt, grid, stamp, qid, out):
    """The edges within ``radius`` of (px, py) (and perhaps a few more), marked ``stamp[e] = qid``.

    ``grid`` is ``(x0, y0, size, nx, ny, edge_ptr, edge_idx)``; the edges go to ``out[:count]``,
    in no particular order.  Returns the count.
    """
    x0, y0, size, nx, ny, edge_ptr, edge_idx = grid
    i0, i1 = cell_range(px - radius, px + radius, x0, size, nx)
    j0, j1 = cell_range(py - radius, py + radius, y0, size, ny)
    # a little more than the radius: round-off in the distance must not drop an edge
    reach = radius * (1.0 + 1e-9)
    count = 0
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            c = j * nx + i
            for s in range(edge_ptr[c], edge_ptr[c + 1]):
                e = edge_idx[s]
                if stamp[e] == qid:
                    continue
                stamp[e] = qid
                ax = V[e, 0] - px
                ay = V[e, 1] - py
                bx = V[nxt[e], 0] - px
                by = V[nxt[e], 1] - py
                dx = bx - ax
                dy = by - ay
                dd = dx * dx + dy * dy
                t = 0.0 if dd == 0.0 else min(1.0, max(0.0, -(ax * dx + ay * dy) / dd))
                if math.hypot(ax + t * dx, ay + t * dy) <= reach:
                    out[count] = e
                    count += 1
                else:
                    stamp[e] = qid - 1  # seen, but not taken
    return count


@numba.njit(cache=True)
def _near_ray(qx, qy, ux, uy, tol):
    """Whether the point q (relative to the ray's origin) lies within the angle ``tol`` of direction u."""
    dt = qx * ux + qy * uy
    if not dt > 0.0:
        return False
    cr = qx * uy - qy * ux
    return cr * cr <= tol * tol * (qx * qx + qy * qy) * (ux * ux + uy * uy)


@numba.njit(cache=True, inline="always")
def _gone(i, j, step_i, step_j, nx, ny):
    """Whether the walk is outside the grid and moving away from it."""
    return (
        (i < 0 and step_i < 0)
        or (i >= nx and step_i > 0)
        or (j < 0 and step_j < 0)
        or (j >= ny and step_j > 0)
    )


@numba.njit(cache=True, inline="always")
def _advance(i, j, t_max_x, t_max_y, step_i, step_j, t_dx, t_dy):
    """One step of the walk into the next cell the ray crosses: (i, j, next crossings)."""
    if t_max_x < t_max_y:
        return i + step_i, j, t_max_x + t_dx, t_max_y
    return i, j + step_j, t_max_x, t_max_y + t_dy


@numba.njit(cache=True)
def ray_meets_vertex(px, py, ux, uy, V, grid, skip, skip_id, tol):
    """Whether some vertex k with ``skip[k] != skip_id`` lies within the angle ``tol`` of the ray p + t·u, t > 0.

    The cells the ray crosses are walked in order (Amanatides and Woo); the vertex lists are padded,
    so a vertex closer to the ray than the pad is found in a cell the ray crosses.
    """
    x0, y0, size, nx, ny, vert_ptr, vert_idx = grid
    i, j, step_i, step_j, t_max_x, t_max_y, t_dx, t_dy = _walk_start(px, py, ux, uy, x0, y0, size)
    for _ in range(2 * (nx + ny) + 4):
        if 0 <= i < nx and 0 <= j < ny:
            c = j * nx + i
            for s in range(vert_ptr[c], vert_ptr[c + 1]):
                k = vert_idx[s]
                if skip[k] != skip_id and _near_ray(V[k, 0] - px, V[k, 1] - py, ux, uy, tol):
                    return True
        elif _gone(i, j, step_i, step_j, nx, ny):
            return False
        i, j, t_max_x, t_max_y = _advance(i, j, t_max_x, t_max_y, step_i, step_j, t_dx, t_dy)
    return False


@numba.njit(cache=True)
def _walk_start(px, py, ux, uy, x0, y0, size):
    """Amanatides-Woo set-up for the ray p + t·u: (cell i, j, steps, next crossings, crossing spacings)."""
    i = math.floor((px - x0) / size)
    j = math.floor((py - y0) / size)
    step_i = 1 if ux > 0.0 else -1
    step_j = 1 if uy > 0.0 else -1
    t_max_x = math.inf
    t_dx = math.inf
    t_max_y = math.inf
    t_dy = math.inf
    if ux != 0.0:
        t_max_x = (x0 + (i + (1 if ux > 0.0 else 0)) * size - px) / ux
        t_dx = size / abs(ux)
    if uy != 0.0:
        t_max_y = (y0 + (j + (1 if uy > 0.0 else 0)) * size - py) / uy
        t_dy = size / abs(uy)
    return i, j, step_i, step_j, t_max_x, t_max_y, t_dx, t_dy


@numba.njit(cache=True)
def ray_first_edge(px, py, ux, uy, t_from, skip_v, V, nxt, grid, pad):
    """The first edge the ray p + t·u crosses at t > t_from, not touching vertex ``skip_v``.

    Returns (edge, t of the crossing, t of the next crossing); (-1, inf, inf) if none.  Crossings
    are where the edge's ends lie strictly on both sides of the ray's line; the walk stops once
    the cells it reaches lie beyond the best crossing found by more than the pad.
    """
    x0, y0, size, nx, ny, edge_ptr, edge_idx = grid
    i, j, step_i, step_j, t_max_x, t_max_y, t_dx, t_dy = _walk_start(px, py, ux, uy, x0, y0, size)
    un = math.hypot(ux, uy)
    best = -1
    best_t = math.inf
    second_t = math.inf
    for _ in range(2 * (nx + ny) + 4):
        if 0 <= i < nx and 0 <= j < ny:
            c = j * nx + i
            for s in range(edge_ptr[c], edge_ptr[c + 1]):
                e = edge_idx[s]
                k = nxt[e]
                if e == skip_v or k == skip_v or e == best:
                    continue
                ax = V[e, 0] - px + 0.0
                ay = V[e, 1] - py + 0.0
                bx = V[k, 0] - px + 0.0
                by = V[k, 1] - py + 0.0
                ca = ux * ay - uy * ax
                cb = ux * by - uy * bx
                if not ((ca > 0.0 and cb < 0.0) or (ca < 0.0 and cb > 0.0)):
                    continue
                ex = bx - ax
                ey = by - ay
                t = (ax * ey - ay * ex) / (ux * ey - uy * ex)
                if t > t_from and t != best_t:
                    if t < best_t:
                        second_t = best_t
                        best_t = t
                        best = e
                    elif t < second_t:
                        second_t = t
        elif _gone(i, j, step_i, step_j, nx, ny):
            break
        if min(t_max_x, t_max_y) * un > best_t * un + 2.0 * pad:
            break
        i, j, t_max_x, t_max_y = _advance(i, j, t_max_x, t_max_y, step_i, step_j, t_dx, t_dy)
    return best, best_t, second_t


@numba.njit(cache=True)
def _side(nx_, ny_, c, qx, qy):
    return nx_ * qx + ny_ * qy - c


@numba.njit(cache=True)
def triangle_meets_edge(tri, V, nxt, grid, skip, skip_id, skip_v, eps):
    """Whether an edge e (``skip[e] != skip_id``, not ending at a vertex of ``skip_v``) comes within ``eps``
    of the triangle ``tri = (px, py, ax, ay, bx, by)``.

    The test separates by the triangle's three side normals and the edge's normal (exact for
    convex shapes), each widened by ``eps``, so an edge within round-off of the triangle counts.
    """
    px, py, ax, ay, bx, by = tri
    x0, y0, size, nx, ny, edge_ptr, edge_idx = grid
    i0, i1 = cell_range(min(px, ax, bx) - eps, max(px, ax, bx) + eps, x0, size, nx)
    j0, j1 = cell_range(min(py, ay, by) - eps, max(py, ay, by) + eps, y0, size, ny)
    ccw = 1.0 if (ax - px) * (by - py) - (ay - py) * (bx - px) >= 0.0 else -1.0
    # inward unit normals of the sides p→a, a→b, b→p and their offsets; a side of no length separates nothing
    sides = np.zeros((3, 3))
    real = np.zeros(3, dtype=np.bool_)
    corners = np.array([(px, py), (ax, ay), (bx, by)])
    for q in range(3):
        ux = corners[(q + 1) % 3, 0] - corners[q, 0]
        uy = corners[(q + 1) % 3, 1] - corners[q, 1]
        ln = math.hypot(ux, uy)
        if ln > 0.0:
            real[q] = True
            sides[q, 0] = -uy / ln * ccw
            sides[q, 1] = ux / ln * ccw
            sides[q, 2] = sides[q, 0] * corners[q, 0] + sides[q, 1] * corners[q, 1]
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            c = j * nx + i
            for s in range(edge_ptr[c], edge_ptr[c + 1]):
                e = edge_idx[s]
                k = nxt[e]
                if skip[e] == skip_id or e == skip_v[0] or e == skip_v[1] or k == skip_v[0] or k == skip_v[1]:
                    continue
                cx = V[e, 0]
                cy = V[e, 1]
                dx = V[k, 0]
                dy = V[k, 1]
                apart = False
                for q in range(3):
                    if real[q] and (
                        _side(sides[q, 0], sides[q, 1], sides[q, 2], cx, cy) < -eps
                        and _side(sides[q, 0], sides[q, 1], sides[q, 2], dx, dy) < -eps
                    ):
                        apart = True
                        break
                if not apart:
                    ex = dx - cx
                    ey = dy - cy
                    ln = math.hypot(ex, ey)
                    if ln > 0.0:
                        mx = -ey / ln
                        my = ex / ln
                        off = mx * cx + my * cy
                        s0 = _side(mx, my, off, px, py)
                        s1 = _side(mx, my, off, ax, ay)
                        s2 = _side(mx, my, off, bx, by)
                        apart = min(s0, s1, s2) > eps or max(s0, s1, s2) < -eps
                if not apart:
                    return True
    return False
