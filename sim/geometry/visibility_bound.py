"""What a robot can certify about a move from what it sees: a map-free visibility bound and exclusive areas.

The bound
---------
Robot i at x sees VP(x) (eq. 3), a polygon whose edges are walls of ∂A or
frontiers.  For a point y of VP(x), let VP_x(y) be the visibility polygon of y
*inside the polygon VP(x)*, with the frontiers treated as opaque walls
(:func:`bounded_visibility`).  Then

    VP_x(y) ⊆ VP(y).

Proof: VP(x) ⊆ A (Definition 1).  If q ∈ VP_x(y), the segment [y, q] lies in
VP(x), hence in A, so q is visible from y in A: q ∈ VP(y).  ∎

Consequently C_x(y) = VP_x(y) ∩ B(y, r) ⊆ C(y) = VP(y) ∩ B(y, r) (Def. 2), and
for any set U, |C_x(y) \\ U| ≤ |C(y) \\ U| (φ ≥ 0): a lower bound of what the
robot would cover at y, computed from VP(x) alone, without the map of A.  The
bound is exact for the part of C(y) that lies in VP(x) and is seen from y
through VP(x); it misses what a move would newly reveal beyond the frontiers,
which no local data can certify (behind a frontier a wall may stand arbitrarily
close).

Exclusive areas
---------------
:func:`exclusive_area` is |D \\ ∪ C_j| (φ-weighted), the area that D alone
covers among the discs C_j: exact, with true arcs (Green's theorem over the
boundary pieces of :func:`sim.geometry.kernels.exclusive_pieces`).  For a
robot, H(X) − H(X without i) = |C_i \\ ∪_{j≠i} C_j|, its contribution; moving
robot i alone from x to y changes H by |C(y) \\ U| − |C(x) \\ U| with U the
others' union, so |C_x(y) \\ U| − |C(x) \\ U| ≥ 0 certifies that the move does
not lower H.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.errors import InvalidInput
from sim.geometry.constants import FRONTIER, LENGTH_TOL, ON_BOUNDARY
from sim.geometry.densities import Density, arcs_integral, segments_integral
from sim.geometry.kernels import (
    exclusive_pieces,
    in_closed_domain,
    nearest_on_pieces,
    pieces_moments,
    sweep,
    uniform_exclusive_area,
)
from sim.geometry.union import Packed
from sim.geometry.visibility import Visibility

__all__ = [
    "bounded_visibility",
    "clearance_parameter",
    "exclusive_area",
    "exclusive_boundary",
    "exclusive_centroid",
    "exit_parameter",
    "nearest_boundary_point",
    "pieces_centroid",
    "ring_arrays",
]


@numba.njit(cache=True)
def exit_parameter(V, px, py, dx, dy):
    """The least t > 0 at which p + t·d meets an edge of the ring V (inf if none).

    Edges through p itself (a point on ∂A is a vertex of its VP) are met at t ≈ 0 and ignored.

    Examples
    --------
    >>> square = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    >>> float(exit_parameter(square, 0.5, 0.5, 2.0, 0.0))
    0.25
    """
    best = np.inf
    k = V.shape[0]
    for s in range(k):
        ax = V[s, 0]
        ay = V[s, 1]
        ex = V[(s + 1) % k, 0] - ax
        ey = V[(s + 1) % k, 1] - ay
        den = dx * ey - dy * ex
        if den == 0.0:
            continue
        wx = ax - px
        wy = ay - py
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
        if 0.0 <= u <= 1.0 and 1e-12 < t < best:
            best = t
    return best


@numba.njit(cache=True)
def _ray_capsule(px, py, dx, dy, ax, ay, bx, by, c):
    """The least t ≥ 0 at which p + t·d enters the capsule of radius c about [a, b] (inf if never)."""
    best = np.inf
    aa = dx * dx + dy * dy
    for qx, qy in ((ax, ay), (bx, by)):
        fx = px - qx
        fy = py - qy
        bb = fx * dx + fy * dy
        cc = fx * fx + fy * fy - c * c
        disc = bb * bb - aa * cc
        if disc >= 0.0 and aa > 0.0:
            t = (-bb - math.sqrt(disc)) / aa
            if 0.0 <= t < best:
                best = t
    ex = bx - ax
    ey = by - ay
    ll = math.hypot(ex, ey)
    if ll == 0.0:
        return best
    ux = ex / ll
    uy = ey / ll
    nd = -uy * dx + ux * dy
    if nd == 0.0:
        return best
    npa = -uy * (px - ax) + ux * (py - ay)
    for side in (c, -c):
        t = (side - npa) / nd
        if 0.0 <= t < best:
            s = ux * (px + t * dx - ax) + uy * (py + t * dy - ay)
            if 0.0 <= s <= ll:
                best = t
    return best


@numba.njit(cache=True)
def clearance_parameter(V, px, py, dx, dy, c):
    """(the least t ≥ 0 at which p + t·d comes within c of an edge of the ring V, or inf; blocking side).

    An edge p is already within c of does not stop a move away from it (or along it),
    and stops at t = 0 a move toward it; the second value is then the unit vector from
    that edge to p (the side the move must not go against), else (0, 0).  With V a
    visibility polygon VP(p), keeping c from every edge of VP (walls and frontiers)
    keeps c from ∂A: a wall point nearer than c to a point q of VP is either on ∂VP or
    beyond ∂VP along a segment shorter than c.

    Examples
    --------
    >>> square = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    >>> t, _side = clearance_parameter(square, 0.5, 0.5, 1.0, 0.0, 0.1)
    >>> round(float(t), 12)
    0.4
    >>> clearance_parameter(square, 0.95, 0.5, 1.0, 0.0, 0.1)  # within 0.1 of x = 1, moving at it
    (0.0, (-1.0, 0.0))
    """
    best = np.inf
    k = V.shape[0]
    for s in range(k):
        ax = V[s, 0]
        ay = V[s, 1]
        bx = V[(s + 1) % k, 0]
        by = V[(s + 1) % k, 1]
        ex = bx - ax
        ey = by - ay
        ll = ex * ex + ey * ey
        t = 0.0 if ll == 0.0 else min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / ll))
        vx = px - (ax + t * ex)
        vy = py - (ay + t * ey)
        # a relative 1e-9: a robot stopped at distance c by an earlier step is at c up to round-off
        if vx * vx + vy * vy <= (c * (1.0 + 1e-9)) ** 2:
            # toward the edge by more than 1e-9 rad: a move along it, slid there, is not blocked
            if vx * dx + vy * dy < -1e-9 * math.hypot(vx, vy) * math.hypot(dx, dy):
                n = math.hypot(vx, vy)
                return 0.0, (vx / n, vy / n)
            continue
        t = _ray_capsule(px, py, dx, dy, ax, ay, bx, by, c)
        if t < best:
            best = t
    return best, (0.0, 0.0)


def ring_arrays(vis: Visibility):
    """(vertices, next, previous, on-boundary tolerance) of VP's ring, the form the sweep takes."""
    v = np.ascontiguousarray(vis.vertices, dtype=float)
    return (v, *_ring_links(v))


@numba.njit(cache=True)
def _ring_links(v):
    """(next, previous, tolerance) of the ring ``v``; the tolerance is the one the sweep uses for a
    domain (:mod:`sim.geometry.visibility`): ON_BOUNDARY of its scale, max |coordinate| + its widest extent."""
    k = v.shape[0]
    nxt = np.empty(k, dtype=np.int64)
    prv = np.empty(k, dtype=np.int64)
    big = 0.0
    lo = np.full(2, np.inf)
    hi = np.full(2, -np.inf)
    for a in range(k):
        nxt[a] = (a + 1) % k
        prv[a] = (a - 1) % k
        for c in range(2):
            big = max(big, abs(v[a, c]))
            lo[c] = min(lo[c], v[a, c])
            hi[c] = max(hi[c], v[a, c])
    span = max(hi[0] - lo[0], hi[1] - lo[1]) if k else 0.0
    return nxt, prv, ON_BOUNDARY * (big + span)


@numba.njit(cache=True)
def _relabelled(labels, ring_labels, frontier):
    """The sweep's piece labels as VP's own: an edge of the ring keeps its label, a new radial piece is a frontier."""
    out = np.empty(labels.shape[0], dtype=np.int64)
    for a in range(labels.shape[0]):
        out[a] = ring_labels[labels[a]] if labels[a] >= 0 else frontier
    return out


def bounded_visibility(vis: Visibility, target, arrays=None) -> Visibility:
    """VP_x(y): the visibility polygon of ``target`` inside the polygon ``vis``, frontiers opaque.

    A subset of the true VP(target) (see the module notes), computed without the map.
    Pieces on an edge of ``vis`` keep its label (a wall of ∂A, or ``FRONTIER``);
    the new radial pieces from ``target`` are frontiers.  ``arrays`` is
    :func:`ring_arrays` of ``vis``, when already computed.

    Raises
    ------
    sim.errors.InvalidInput
        ``target`` is not in the closed polygon ``vis``.

    Examples
    --------
    >>> from sim.geometry.environment import Environment
    >>> from sim.geometry.visibility import visibility
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> here = visibility(env, (1.5, 0.5))  # sees the lower arm and part of the upper one
    >>> bound = bounded_visibility(here, (0.5, 0.5))
    >>> bound.area, visibility(env, (0.5, 0.5)).area  # VP_x(y) ⊆ VP(y)
    (2.5, 3.0)
    """
    v, nxt, prv, tol = arrays if arrays is not None else ring_arrays(vis)
    x, y = (float(c) for c in target)
    if not (math.isfinite(x) and math.isfinite(y)) or not in_closed_domain(x, y, v, nxt, tol):
        raise InvalidInput(f"point ({x!r}, {y!r}) is outside the visibility polygon of {vis.point.tolist()}")
    pts, labels, first_v, last_v = sweep(x, y, v, nxt, prv, tol)
    if len(pts) < 3:
        raise InvalidInput(f"visibility of point ({x!r}, {y!r}) inside a visibility polygon is degenerate")
    lab = _relabelled(labels, np.asarray(vis.labels, dtype=np.int64), FRONTIER)
    p = np.array([x, y])
    boundary = None
    if first_v >= 0:
        t_out = v[first_v] - p
        t_in = v[last_v] - p
        boundary = (t_out / math.hypot(*t_out), t_in / math.hypot(*t_in))
    return Visibility(p, pts, lab, boundary)


def exclusive_area(packed: Packed, d: int, others, scale: float, density: Density | None = None):
    """(|C_d \\ ∪_{j ∈ others} C_j|, number of its boundary pieces), φ-weighted; exact arcs.

    ``packed`` holds the discs (:func:`sim.geometry.union.pack`); ``d`` and ``others``
    index into it.  ``scale`` is a length of the order of diam(A) (the side tests step
    ``LENGTH_TOL``·scale off each piece).  With ``density=None`` the area is in units
    of length² (not a fraction of |A|).  No pieces means the region is empty: D lies
    inside the union of the others.

    Examples
    --------
    >>> from sim.geometry.environment import Environment
    >>> from sim.geometry.union import pack
    >>> from sim.geometry.visibility import visibility
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> p = pack([visibility(env, (2.0, 2.0)), visibility(env, (2.5, 2.0))], [1.0, 0.4])
    >>> area, pieces = exclusive_area(p, 0, [1], env.diameter)
    >>> round(area, 12) == round(math.pi * (1.0 - 0.16), 12), pieces  # the small disc lies inside
    (True, 2)
    >>> exclusive_area(p, 1, [0], env.diameter)
    (0.0, 0)
    """
    nbs = np.asarray(others, dtype=np.int64).reshape(-1)
    p = packed
    eps = LENGTH_TOL * scale
    if density is None:
        area, pieces = uniform_exclusive_area(
            d, nbs, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, eps, p.cx[d], p.cy[d]
        )
        return float(area), int(pieces)
    seg, arcs = exclusive_pieces(d, nbs, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, eps)
    total = segments_integral(density, seg[:, 0], seg[:, 1]) if len(seg) else 0.0
    for row in arcs:
        j = int(row[0])
        total += row[3] * arcs_integral(density, (p.cx[j], p.cy[j]), p.cr[j], row[None, 1:3])
    return float(total), len(seg) + len(arcs)


def exclusive_boundary(packed: Packed, d: int, others, scale: float):
    """The boundary of C_d \\ ∪_{j ∈ others} C_j: (segments (s, 2, 2), arcs (a, 4)) as in
    :func:`sim.geometry.kernels.exclusive_pieces` (arc rows: circle index, θ0, θ1, sign)."""
    nbs = np.asarray(others, dtype=np.int64).reshape(-1)
    p = packed
    return exclusive_pieces(d, nbs, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, LENGTH_TOL * scale)


def exclusive_centroid(packed: Packed, d: int, others, scale: float):
    """(|D \\ ∪_{j ∈ others} C_j|, its centroid or None if empty), D = C_d: exact arcs, uniform φ.

    Green's theorem on the boundary pieces of :func:`exclusive_boundary`: the area is
    ∮ (x dy − y dx)/2 and the first moments ∮ x²/2 dy and −∮ y²/2 dx, in closed form on the
    segments and by Gauss–Legendre on the arcs (16 nodes on panels of at most π/8: the
    integrands are trigonometric polynomials of degree 3, integrated to round-off).
    Coordinates are taken about D's centre, which keeps the products small far from (0, 0).

    Examples
    --------
    The half of a unit disc that a wall at x = 0 cuts off has its centroid at 4/(3π):

    >>> from sim.geometry.environment import Environment
    >>> from sim.geometry.union import pack
    >>> from sim.geometry.visibility import visibility
    >>> env = Environment([(0, -2), (2, -2), (2, 2), (0, 2)])
    >>> p = pack([visibility(env, (0.0, 0.0))], [1.0])
    >>> area, c = exclusive_centroid(p, 0, [], env.diameter)
    >>> bool(abs(area - math.pi / 2) < 1e-12), bool(abs(c[0] - 4 / (3 * math.pi)) < 1e-12), bool(abs(c[1]) < 1e-12)
    (True, True, True)
    """
    segs, arcs = exclusive_boundary(packed, d, others, scale)
    return pieces_centroid(packed, segs, arcs, (packed.cx[d], packed.cy[d]))


def pieces_centroid(packed: Packed, segs, arcs, origin):
    """(area, centroid or None) of the region bounded by the pieces of :func:`exclusive_boundary`.

    ``origin`` is a point near the region (coordinates are taken about it); see
    :func:`exclusive_centroid` and :func:`sim.geometry.kernels.pieces_moments`.
    """
    ox, oy = float(origin[0]), float(origin[1])
    area, mx, my = pieces_moments(_segments(segs), _arcs(arcs), packed.cx, packed.cy, packed.cr, ox, oy)
    if not area > 0.0:
        return 0.0, None
    return area, np.array([ox + mx / area, oy + my / area])


def nearest_boundary_point(packed: Packed, segs, arcs, point):
    """The point of the pieces of :func:`exclusive_boundary` nearest to ``point``, or None if there are none."""
    x, y, dist = nearest_on_pieces(
        float(point[0]), float(point[1]), _segments(segs), _arcs(arcs), packed.cx, packed.cy, packed.cr
    )
    return np.array([x, y]) if dist < math.inf else None


def _segments(segs):
    return np.ascontiguousarray(np.asarray(segs, dtype=float).reshape(-1, 2, 2))


def _arcs(arcs):
    return np.ascontiguousarray(np.asarray(arcs, dtype=float).reshape(-1, 4))
