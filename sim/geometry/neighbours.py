"""Neighbour search through a uniform grid over the robots: the overlaps of eq. (10) and the B_c^i of eq. (12).

Both lists hold, for each robot i, the robots j ≠ i in ascending order, as the
all-pairs tests did, and decide every pair by the same floating-point test, so
they are those lists exactly; only the pairs in the 3 × 3 cells around each robot
are tested, which makes the search linear in n at a fixed density.

Examples
--------
>>> import numpy as np
>>> x = np.array([(0.0, 0.0), (1.0, 0.0), (3.0, 0.0)])
>>> ptr, idx = overlap_lists(x, np.array([0.6, 0.5, 0.5]))
>>> [idx[ptr[i] : ptr[i + 1]].tolist() for i in range(3)]
[[1], [0], []]
>>> ptr, idx = communication_lists(x, np.array([0.6, 0.5, 0.5]), 0.6)
>>> [idx[ptr[i] : ptr[i + 1]].tolist() for i in range(3)]
[[1], [0], []]
"""

from __future__ import annotations

import math

import numpy as np

from sim.geometry.kernels.neighbours import pairs_within

__all__ = ["communication_lists", "overlap_lists"]


def _search(x, a, b, strict: bool):
    x = np.ascontiguousarray(np.asarray(x, dtype=float).reshape(-1, 2))
    a = np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1))
    b = np.ascontiguousarray(np.asarray(b, dtype=float).reshape(-1))
    n = len(x)
    if n == 0:
        return np.zeros(1, np.int64), np.empty(0, np.int64)
    lo = x.min(axis=0)
    span = x.max(axis=0) - lo
    size = float(a.max() + b.max())
    # no more cells than about 4 per robot, and one cell when the thresholds span everything
    size = max(size, float(span.max()) / max(1.0, 2.0 * math.sqrt(n)), 1e-300)
    if not math.isfinite(size):
        size = float(span.max()) + 1.0
    nx, ny = (min(int(s // size) + 1, 1 << 20) for s in span)
    return pairs_within(x, a, b, strict, size, nx, ny, float(lo[0]), float(lo[1]))


def overlap_lists(positions, radii):
    """CSR neighbour lists: j is listed for i when ‖x_i − x_j‖ < r_i + r_j (j ≠ i), j ascending."""
    r = np.asarray(radii, dtype=float)
    return _search(positions, r, r, True)


def communication_lists(positions, radii, r_max: float):
    """CSR lists of B_c^i (eq. 12): the robots j ≠ i with ‖x_i − x_j‖ ≤ r_i + R_max, j ascending."""
    r = np.asarray(radii, dtype=float).reshape(-1)
    return _search(positions, r, np.full(len(r), float(r_max)), False)
