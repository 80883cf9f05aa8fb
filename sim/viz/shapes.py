"""Drawing geometry, without GL: cells as triangles, the sensing-ring mesh, simplified trails.

Drawing polygons approximate the exact cells (arcs replaced by chords within
``max_error``, a fraction of a pixel); every area and coverage number
elsewhere uses the exact arcs.  Nothing here imports mujoco, so the cell
worker process of :mod:`sim.viz.cellworker` can use it.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

__all__ = ["cell_triangles", "drawing_polygon", "ring_mesh", "simplify_indices", "triangulate"]


def simplify_indices(points, tol: float) -> np.ndarray:
    """Indices of a Douglas-Peucker simplification of the polyline ``points`` (first and last kept).

    Every dropped point lies within ``tol`` of the segment joining the kept
    points around it.

    Examples
    --------
    >>> simplify_indices([(0, 0), (1, 0.001), (2, 0), (2, 1)], tol=0.01).tolist()
    [0, 2, 3]
    """
    p = np.asarray(points, dtype=float)
    n = len(p)
    if n <= 2:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        seg = p[b] - p[a]
        rel = p[a + 1 : b] - p[a]
        length = math.hypot(*seg)
        if length == 0:
            dist = np.hypot(rel[:, 0], rel[:, 1])
        else:
            dist = np.abs(seg[0] * rel[:, 1] - seg[1] * rel[:, 0]) / length
        j = int(np.argmax(dist))
        if dist[j] > tol:
            m = a + 1 + j
            keep[m] = True
            stack.append((a, m))
            stack.append((m, b))
    return np.flatnonzero(keep)


def drawing_polygon(cell, max_error: float):
    """The drawing polygon of a cell (its own ``to_polygon``: arcs as chords within ``max_error``).

    Examples
    --------
    >>> from sim.geometry import Environment, cells
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> (cell,) = cells(env, [(2.0, 2.0)], [1.0])
    >>> abs(drawing_polygon(cell, 1e-6).area - math.pi) < 1e-5
    True
    """
    return cell.to_polygon(max_error)


def triangulate(polygon) -> np.ndarray:
    """Counter-clockwise triangles (m, 3, 2) covering a shapely (Multi)Polygon.

    Examples
    --------
    >>> triangulate(shapely.box(0, 0, 2, 1)).shape
    (2, 3, 2)
    """
    if polygon is None or polygon.is_empty:
        return np.empty((0, 3, 2))
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))
    if len(tris) == 0:
        return np.empty((0, 3, 2))
    rings = shapely.get_exterior_ring(tris)
    coords = shapely.get_coordinates(rings).reshape(len(tris), 4, 2)[:, :3]
    a = coords[:, 1] - coords[:, 0]
    b = coords[:, 2] - coords[:, 0]
    cw = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] < 0
    coords[cw] = coords[cw][:, ::-1]
    return coords


def ring_mesh(radius: float, width: float, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """A flat annulus around the circle of ``radius`` (outer edge within ``tol`` of a true circle).

    Returns the vertices (v, 3) and triangles (f, 3) of a thin slab: the
    annulus at z = 0 and a copy 1e-3 · ``width`` above it.

    Examples
    --------
    >>> verts, faces = ring_mesh(1.0, 0.1, 1e-3)
    >>> bool(np.allclose(np.hypot(*verts[:, :2].T).max(), 1.05)), faces.shape[1]
    (True, 3)
    """
    outer = radius + width / 2
    inner = max(radius - width / 2, 0.0)
    step = 2 * math.acos(max(-1.0, 1 - tol / outer)) if outer > tol else math.pi / 3
    nseg = int(min(max(math.ceil(2 * math.pi / step), 24), 720))
    th = np.linspace(0, 2 * math.pi, nseg, endpoint=False)
    c, s = np.cos(th), np.sin(th)
    z = np.zeros(nseg)
    # Two copies (bottom and top face) give the mesh a volume, which the model
    # compiler needs for its inertia computation; only the top is ever seen.
    h = 1e-3 * width
    verts = np.concatenate(
        [
            np.c_[outer * c, outer * s, z],
            np.c_[inner * c, inner * s, z],
            np.c_[outer * c, outer * s, z + h],
            np.c_[inner * c, inner * s, z + h],
        ]
    )
    k = np.arange(nseg)
    k1 = (k + 1) % nseg
    n = nseg
    faces = np.concatenate(
        [
            np.c_[k, n + k1, k1],
            np.c_[k, n + k, n + k1],
            np.c_[2 * n + k, 2 * n + k1, 3 * n + k1],
            np.c_[2 * n + k, 3 * n + k1, 3 * n + k],
        ]
    )
    return verts, faces


def cell_triangles(cells_fn, env, positions, radii, tol: float) -> list[np.ndarray]:
    """Per robot, the triangles (m, 3, 2) of its cell's drawing polygon (chords within ``tol``).

    ``cells_fn(env, positions, radii)`` gives the cells, e.g. :func:`sim.geometry.cells`.

    Examples
    --------
    >>> from sim.geometry import Environment, cells
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (0, 1)])
    >>> [t.shape[1:] for t in cell_triangles(cells, env, [(0.5, 0.5), (1.5, 0.5)], [0.4, 0.4], 1e-3)]
    [(3, 2), (3, 2)]
    """
    return [triangulate(drawing_polygon(c, tol)) for c in cells_fn(env, positions, radii)]
