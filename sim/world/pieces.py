"""The wall pieces: one box per edge of ∂A, built in time O(E log E) for E edges.

Each edge e = a → b of ∂A (A on its left, unit direction u, outward normal n) gets the rectangle

    { p : m ≤ (p − a)·n ≤ m + t_e,  −s_a ≤ (p − a)·u ≤ |ab| + s_b },

the strip behind the edge from the margin m out to its thickness t_e, extended (s > 0) or
shortened (s < 0) at each end by the join with the neighbouring edge.  A box is a MuJoCo
primitive: its position, frame and size are float64 (no mesh: no float32 vertices, no convex
hull, no volume check, so a map of any size and any offset compiles).  The joins leave no gap:

* at a **convex** vertex of A (a left turn by φ), both boxes go on past the vertex by
  (m + t)·min(1, sin φ) on their own side of their edge's line, which lies outside A there;
  together they cover every point within m + t of the vertex outside the margin; past a turn
  above 90° each also reaches the point m·tan(φ/2) past the vertex where the two inner faces
  meet, and t beyond it, so that thin boxes overlap there too;
* at a **reflex** vertex (a right turn by ψ, the complement's wedge β = π − ψ), both boxes stop
  short of the vertex by m·tan(ψ/2) when ψ ≤ 90°, so that their inner corners meet on the
  bisector at distance m from both edges: the two boxes cover the wedge beyond the margin.  For
  ψ > 90° (a spike of the complement sharper than a right angle) a square end would poke into A;
  each box stops where its outer corner is m from the other edge's line, which is farther for a
  thicker box.  So the two edges also get a thinner pair of boxes, whose stop is at most
  ``pocket`` (below the body radius) and half the shorter edge, and whose outer corners lie in each
  other: they close the wedge that close to its tip, and the thick boxes wall it behind them.

A box may reach across a thin part of the complement into another part of A (a thin obstacle, a
narrow hole, the wall between a room and a corridor).  Where it meets another edge beside its own
edge, its thickness is cut to stay ``m`` away from it: boxes from both sides of a thin obstacle meet
in the middle.  Where it meets one only in its join, past an end of its own edge, it is shortened
instead, to stop ``m`` before it (the join's work is done by the box of the next edge, which is cut
the same way).  The candidates come from an STR-tree over the edges.  No box comes closer than m to A.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

__all__ = ["Boxes", "edge_boxes"]

_OVERLAP = 1e-6
"""Times margin + thickness: the least a box goes past a convex or straight vertex."""


@dataclass(frozen=True)
class Boxes:
    """Wall boxes in the plane: centres (k, 2), unit directions (k, 2), half-lengths and half-thicknesses (k,)."""

    centres: np.ndarray
    directions: np.ndarray
    half_lengths: np.ndarray
    half_thicknesses: np.ndarray

    def corners(self) -> np.ndarray:
        """(k, 4, 2): the rectangles, counter-clockwise."""
        u = self.directions
        v = np.stack([-u[:, 1], u[:, 0]], axis=1)
        hl, ht = self.half_lengths[:, None], self.half_thicknesses[:, None]
        c = self.centres
        return np.stack(
            [c - hl * u - ht * v, c + hl * u - ht * v, c + hl * u + ht * v, c - hl * u + ht * v], 1
        )


def _turns(u_in: np.ndarray, u_out: np.ndarray):
    """(sin, cos) of the turn from u_in to u_out (sin > 0: a left turn, a convex vertex of A)."""
    return u_in[:, 0] * u_out[:, 1] - u_in[:, 1] * u_out[:, 0], np.einsum("ij,ij->i", u_in, u_out)


def _end_shift(sin_t, cos_t, m: float, t) -> np.ndarray:
    """How far a box goes past a vertex (< 0: how far it stops short), for turns (sin_t, cos_t) there."""
    # (a hair of overlap at a straight vertex, so that boxes in line share more than a boundary)
    convex = (m + t) * np.where(cos_t > 0, np.maximum(np.abs(sin_t), _OVERLAP), 1.0)
    s = -sin_t  # sin ψ of a right turn by ψ
    with np.errstate(divide="ignore", invalid="ignore"):
        # past a turn φ ≥ 90° the inner faces meet on the bisector m·tan(φ/2) past the vertex: a thin
        # box goes on past that point by its thickness, so the two overlap there
        convex = np.where(cos_t > 0, convex, np.maximum(convex, m * sin_t / (1.0 + cos_t) + t))
        mild = m * s / (1.0 + cos_t)  # m tan(ψ/2)
        sharp = (m - (m + t) * cos_t) / s  # outer corner at m from the other edge's line
    reflex = np.where(cos_t >= 0, mild, sharp)
    return np.where(sin_t >= 0, convex, -reflex)


def _vertex_cap(sin_t, cos_t, m: float, half: np.ndarray, pocket: float) -> np.ndarray:
    """At each sharp reflex vertex, the largest common thickness of the two boxes that meet there for
    which each stops short of it by at most ``half`` (half the shorter edge) and by at most
    ``pocket``, and the outer corner of each lies within ``half`` of it along the other edge, inside
    the other box: the two then overlap and close the wedge that close to its tip.  ``inf`` at every
    other vertex."""
    c, s = -cos_t, -sin_t
    short = np.minimum(half, pocket)
    with np.errstate(divide="ignore", invalid="ignore"):
        cap = np.minimum((short * s - m * (1.0 + c)) / c - m, half * s - m * (1.0 + c))
    return np.where((sin_t < 0) & (cos_t < 0), cap, np.inf)


def edge_boxes(rings, margin: float, thickness: float, pocket: float = np.inf) -> Boxes:
    """The boxes of every edge of ``rings`` (each ring with A on its left); see the module notes.

    ``pocket`` bounds how far from a sharp reflex vertex the boxes that close its wedge may stop
    (the depth of the open tip; give it below the robots' body radius, so no body enters it).

    Coordinates are those of ``rings`` (centre them on the map for precision).  A box that its
    joins or its clearance leave no length or thickness is left out.

    Examples
    --------
    >>> sq = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    >>> b = edge_boxes([sq], 0.0, 0.1)
    >>> b.corners()[0].round(12).tolist()  # the floor's, extended by 0.1 past both corners
    [[-0.1, -0.1], [1.1, -0.1], [1.1, 0.0], [-0.1, 0.0]]
    """
    geo = []
    for ring in rings:
        a = np.asarray(ring, dtype=float)
        d = np.roll(a, -1, axis=0) - a
        length = np.hypot(d[:, 0], d[:, 1])
        u = d / length[:, None]
        n = np.stack([u[:, 1], -u[:, 0]], axis=1)
        k = np.arange(len(a))
        geo.append((a, u, n, length, *_turns(np.roll(u, 1, axis=0), u), (k - 1) % len(a), (k + 1) % len(a)))
    base = np.cumsum([0] + [len(g[0]) for g in geo[:-1]])
    a, u, n, length, sin0, cos0 = (np.concatenate([g[j] for g in geo]) for j in range(6))
    prev = np.concatenate([g[6] + o for g, o in zip(geo, base, strict=True)])
    nxt = np.concatenate([g[7] + o for g, o in zip(geo, base, strict=True)])
    sin1, cos1 = sin0[nxt], cos0[nxt]  # the turn at the end of edge k is the one at the start of k + 1
    t_v = _vertex_cap(sin0, cos0, margin, 0.5 * np.minimum(length, length[prev]), pocket)  # at a_k
    thin = np.minimum(t_v, t_v[nxt])
    # each edge's main box at the full thickness, and a thinner one wherever a sharp reflex end
    # needs it to close its wedge (the main box may then stop well short of that vertex, or vanish)
    owner = np.concatenate([np.arange(len(a)), np.flatnonzero(thin < thickness)])
    t = np.where(np.arange(len(owner)) < len(a), float(thickness), thin[owner])
    lo = -_end_shift(sin0[owner], cos0[owner], margin, np.maximum(t, 0.0))
    hi = length[owner] + _end_shift(sin1[owner], cos1[owner], margin, np.maximum(t, 0.0))
    # a box thinned below the thickness of its joins keeps them (a thinner box with the same ends
    # lies inside the thicker one, so it is as clear of A and joins as well)
    t, lo, hi = _clear_of_others(a, nxt, prev, owner, lo, hi, u[owner], n[owner], margin, t)
    # a box must lie behind its own edge: one shortened past the far end of its edge (and extended
    # beyond it) would float free of ∂A, where the clearance test cannot see it
    keep = (t > 1e-9 * thickness) & (hi - lo > 0) & (lo < length[owner]) & (hi > 0)
    e, lo, hi, t = owner[keep], lo[keep], hi[keep], t[keep]
    centres = a[e] + (0.5 * (lo + hi))[:, None] * u[e] + (margin + 0.5 * t)[:, None] * n[e]
    return Boxes(centres, u[e], 0.5 * (hi - lo), 0.5 * t)


def _clear_of_others(a, nxt, prev, owner, lo, hi, u, n, margin, t):
    """(thicknesses, starts, ends) cut so that no box comes within ``margin`` of an edge but its own and
    its neighbours'.

    An edge met only where a box runs on past an end of its own edge (its join with the next edge,
    up to m + t long) shortens the box to stop ``margin`` before it; the box still covers its whole
    edge.  An edge met beside the box's own edge thins the box instead.

    .. versionchanged:: 0.1.0
       A box is shortened where only its join meets another edge.  Thinning it there removed the
       whole side wall of a room whose join reached across a wall thinner than m + t into the
       corridor beyond (66 m of the bundled office's walls).
    """
    tt = np.maximum(t, 0.0)
    ao = a[owner]
    boxes = Boxes(
        ao + (0.5 * (lo + hi))[:, None] * u + (margin + 0.5 * tt)[:, None] * n, u, 0.5 * (hi - lo), 0.5 * tt
    )
    polys = shapely.polygons(boxes.corners())
    edges = shapely.linestrings(np.stack([a, a[nxt]], axis=1))
    tree = shapely.STRtree(edges)
    if margin > 0:
        pk, ej = tree.query(polys, predicate="dwithin", distance=margin * (1 - 1e-9))
    else:
        pk, ej = tree.query(polys, predicate="intersects")
    k = owner[pk]
    mine = (ej == k) | (ej == prev[k]) | (ej == nxt[k])
    pk, ej = pk[~mine], ej[~mine]
    if not len(pk):
        return t, lo, hi
    # In box j's frame (l along u from its edge's start, s along n): the part of edge e inside the
    # box widened by the margin, l in [lo - m, hi + m] and s in [0, t + 2m] (clipped slab by slab)
    u_j, n_j, base = u[pk], n[pk], ao[pk]
    p, q = a[ej] - base, a[nxt[ej]] - base
    lp, lq = np.einsum("ij,ij->i", p, u_j), np.einsum("ij,ij->i", q, u_j)
    sp, sq = np.einsum("ij,ij->i", p, n_j), np.einsum("ij,ij->i", q, n_j)
    t0, t1 = np.zeros(len(pk)), np.ones(len(pk))
    for v0, v1, low, high in (
        (lp, lq, lo[pk] - margin, hi[pk] + margin),
        (sp, sq, 0.0, tt[pk] + 2.0 * margin),
    ):
        dv = v1 - v0
        flat = dv == 0
        with np.errstate(divide="ignore", invalid="ignore"):
            ta, tb = (low - v0) / dv, (high - v0) / dv
        inside = (low <= v0) & (v0 <= high)
        t0 = np.where(flat, np.where(inside, t0, 1.0), np.maximum(t0, np.minimum(ta, tb)))
        t1 = np.where(flat, np.where(inside, t1, 0.0), np.minimum(t1, np.maximum(ta, tb)))
    meets = t0 <= t1
    l0, l1 = lp + t0 * (lq - lp), lp + t1 * (lq - lp)
    l_min, l_max = np.minimum(l0, l1), np.maximum(l0, l1)
    s_min = np.minimum(sp + t0 * (sq - sp), sp + t1 * (sq - sp))
    own = np.linalg.norm(a[nxt[owner[pk]]] - base, axis=1)  # the length of box j's own edge
    past_end = meets & (l_min - margin >= own)
    before_start = meets & ~past_end & (l_max + margin <= 0.0)
    beside = meets & ~past_end & ~before_start
    t, lo, hi = t.copy(), lo.copy(), hi.copy()
    np.minimum.at(hi, pk[past_end], l_min[past_end] - margin)
    np.maximum.at(lo, pk[before_start], l_max[before_start] + margin)
    np.minimum.at(t, pk[beside], s_min[beside] - 2.0 * margin)
    return t, lo, hi
