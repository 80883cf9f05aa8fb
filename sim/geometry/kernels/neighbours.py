"""Compiled neighbour search: the pairs of robots closer than a per-pair threshold, through a uniform grid.

Robots are bucketed in square cells no smaller than the largest threshold, so a
robot's neighbours lie in its own cell and the eight around it.  Each pair is
then tested exactly as the all-pairs code tests it (``math.hypot`` of the
coordinate differences, which numba computes bit for bit as ``numpy.hypot``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["pairs_within"]


@numba.njit(cache=True)
def _buckets(x, size, nx, ny, x0, y0):
    """Robots sorted by cell: (cell of each robot, CSR pointer over cells, robots in cell order)."""
    n = x.shape[0]
    cell = np.empty(n, dtype=np.int64)
    count = np.zeros(nx * ny + 1, dtype=np.int64)
    for i in range(n):
        ci = min(max(math.floor((x[i, 0] - x0) / size), 0), nx - 1)
        cj = min(max(math.floor((x[i, 1] - y0) / size), 0), ny - 1)
        cell[i] = cj * nx + ci
        count[cell[i] + 1] += 1
    ptr = np.cumsum(count)
    fill = ptr[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        members[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return cell, ptr, members


@numba.njit(cache=True)
def pairs_within(x, a, b, strict, size, nx, ny, x0, y0):
    """CSR lists: j is listed for i (j ≠ i, ascending) when ‖x_i − x_j‖ < a_i + b_j (``strict``) or ≤ it.

    ``size`` must be at least the largest a_i + b_j; the grid has ``nx × ny`` cells from (x0, y0).
    """
    n = x.shape[0]
    cell, ptr, members = _buckets(x, size, nx, ny, x0, y0)
    out_ptr = np.zeros(n + 1, dtype=np.int64)
    found = np.empty(0, dtype=np.int64)
    cap = 0
    total = 0
    for i in range(n):
        ci = cell[i] % nx
        cj = cell[i] // nx
        start = total
        for dj in range(-1, 2):
            for di in range(-1, 2):
                ii = ci + di
                jj = cj + dj
                if ii < 0 or jj < 0 or ii >= nx or jj >= ny:
                    continue
                c = jj * nx + ii
                for s in range(ptr[c], ptr[c + 1]):
                    j = members[s]
                    if j == i:
                        continue
                    d = math.hypot(x[i, 0] - x[j, 0], x[i, 1] - x[j, 1])
                    lim = a[i] + b[j]
                    if d < lim or (not strict and d == lim):
                        if total == cap:
                            cap = 2 * cap + 16
                            grown = np.empty(cap, dtype=np.int64)
                            grown[:total] = found[:total]
                            found = grown
                        found[total] = j
                        total += 1
        found[start:total] = np.sort(found[start:total])
        out_ptr[i + 1] = total
    return out_ptr, found[:total].copy()
