"""The range-limited visibility-based power diagram (Defs. 3-5, eqs. 7, 8, 10) and D_i^r (eq. 11).

How a cell is built
-------------------
Robot i knows only the robots in its communication disc B_c^i (eq. 12, radius
r_i + R_max) and their visibility polygons (Algorithm 1).  Its cell is

    V_i = B_i ∩ (VP_i \\ ∪_j (VP_j ∩ H_ij)),   H_ij = {q : ‖q−x_j‖² − r_j² < ‖q−x_i‖² − r_i²},

over the j with ‖x_i − x_j‖ < r_i + r_j.  Why this equals Def. 5: a point q of
C_i leaves V_i exactly when some j sees q and is power-closer (d of eq. 7).  In
B_i the power distance of i is ≤ 0, so a power-closer j has
‖q − x_j‖² < r_j²: q lies in B_j and hence in C_j, and such a j overlaps B_i.
So the subtraction may use VP_j instead of C_j, every boolean step is between
straight-edged polygons, and the circle of robot i enters once, in a final
exact clip (:func:`sim.geometry.discs.clip_rings_to_disc`): each cell is bounded by
straight segments and arcs of its own circle only.

Ties (Lemma 3): coincident robots with different radii give the smaller one an
empty cell through H_ij itself; coincident robots with equal radii (the set S
of eq. 13) are split deterministically: the lower index takes the shared cell,
so nothing is counted twice and H = Σ|V_i| (Lemma 5) still holds.

Unlimited sensors use the common radius R_∞ = 2·diam(A) in the power distance,
so two unlimited robots split what both see along their bisector (study 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from sim.geometry.constants import FRONTIER, LENGTH_TOL
from sim.geometry.discs import ArcRegion, clip_rings_to_disc
from sim.geometry.environment import Environment
from sim.geometry.kernels import cells_all
from sim.geometry.neighbours import communication_lists
from sim.geometry.union import effective_radii, overlap_lists, pack, robot_visibilities
from sim.geometry.visibility import Visibility, visibility

__all__ = ["SHARED_BASE", "Cell", "CellEdge", "cells", "neighbour_sets", "shared_label"]

SHARED_BASE = -10
"""Cell edge labels ≤ SHARED_BASE mean "shared with robot SHARED_BASE − label"."""


def shared_label(j: int) -> int:
    """The edge label for an edge shared with robot j."""
    return SHARED_BASE - int(j)


@dataclass(frozen=True)
class CellEdge:
    """A straight edge of a cell: ``kind`` is "wall", "frontier" or "shared"."""

    kind: str
    a: np.ndarray
    b: np.ndarray
    wall: int | None = None  # index into env.edges for walls
    reflex: np.ndarray | None = None  # p_r for frontier edges
    neighbour: int | None = None  # j for shared edges


@dataclass(frozen=True, eq=False)
class Cell:
    """V_i^{r,vpd}, robot i's range-limited visibility-based power cell (eq. 10).

    Attributes
    ----------
    index : int
    region : ArcRegion
        The exact region: straight pieces labelled wall (edge index ≥ 0),
        frontier (``FRONTIER``) or shared (≤ ``SHARED_BASE``), and the arcs
        ∂V_i ∩ ∂B_i as angle intervals.
    reflex : ndarray, shape (s, 2)
        Per straight piece, the reflex vertex p_r for frontier pieces (NaN otherwise).
    known : tuple of int
        The robots inside B_c^i that robot i used (Algorithm 1, line 1).
    """

    index: int
    region: ArcRegion
    reflex: np.ndarray
    known: tuple

    @property
    def area(self) -> float:
        """Exact |V_i|."""
        return self.region.area

    @property
    def arcs(self) -> np.ndarray:
        """∂V_i ∩ ∂B_i as counter-clockwise angle intervals."""
        return self.region.arcs

    @property
    def neighbours(self) -> tuple[int, ...]:
        """D_i^r (eq. 11): robots sharing a non-degenerate edge with this cell."""
        lab = self.region.labels
        seg = self.region.segments
        if len(seg) == 0:
            return ()
        d = seg[:, 1] - seg[:, 0]
        shared = (lab <= SHARED_BASE) & (np.hypot(d[:, 0], d[:, 1]) > 0)
        return tuple(np.unique(SHARED_BASE - lab[shared]).tolist())

    @property
    def edges(self) -> list[CellEdge]:
        """The straight edges, labelled wall / frontier / shared."""
        out = []
        for seg, lab, pr in zip(self.region.segments, self.region.labels, self.reflex, strict=True):
            if lab >= 0:
                out.append(CellEdge("wall", seg[0], seg[1], wall=int(lab)))
            elif lab == FRONTIER:
                out.append(CellEdge("frontier", seg[0], seg[1], reflex=pr))
            else:
                out.append(CellEdge("shared", seg[0], seg[1], neighbour=SHARED_BASE - int(lab)))
        return out

    def to_polygon(self, max_error: float = 1e-3):
        """A shapely polygon for drawing (arcs as chords within ``max_error``)."""
        return self.region.to_polygon(max_error)


# ---------------------------------------------------------------------------


def _halfplane_polygon(n, c, bounds):
    """The half-plane {q : n·q < c} cut to the box ``bounds``: a polygon, True (all) or False (none)."""
    x0, y0, x1, y1 = bounds
    box = np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    val = box @ np.asarray(n, float) - c
    inside = val < 0
    if bool(inside.all()):
        return True
    if not bool(inside.any()):
        return False
    out = []
    for k in range(4):
        p, q = box[k], box[(k + 1) % 4]
        vp, vq = val[k], val[(k + 1) % 4]
        if vp < 0:
            out.append(p)
        if (vp < 0) != (vq < 0):
            out.append(p + (q - p) * (vp / (vp - vq)))
    return shapely.Polygon(out)


def _power_region(xi, ri, xj, rj, i, j, bounds):
    """H_ij as a polygon, or True (everything) / False (nothing) for coincident robots."""
    d = xi - xj
    if d[0] == 0.0 and d[1] == 0.0:
        return bool(rj > ri or (rj == ri and j < i))
    # H_ij: 2 q·(x_i − x_j) < |x_i|² − |x_j|² − r_i² + r_j²
    c = float(xi @ xi - xj @ xj - ri * ri + rj * rj)
    return _halfplane_polygon(2.0 * d, c, bounds)


def _rings(poly) -> list[np.ndarray]:
    """Rings of a (multi)polygon with the interior on the left, without closing vertices."""
    out = []
    polys = getattr(poly, "geoms", [poly])
    for p in polys:
        if p.is_empty or p.geom_type != "Polygon":
            continue
        p = shapely.orient_polygons(p)
        out.append(np.asarray(p.exterior.coords)[:-1])
        out.extend(np.asarray(h.coords)[:-1] for h in p.interiors)
    return [r for r in (_remove_spikes(r) for r in out) if len(r) >= 3]


def _remove_spikes(ring: np.ndarray) -> np.ndarray:
    """Drop vertices where the ring doubles back on itself.

    GEOS can return rings with a zero-width spike along a wall when two inputs
    disagree there in the last bit; such a spike has no area but would confuse
    the entry/exit pairing of the circle clip.
    """
    ring = np.asarray(ring, float)
    scale = 1e-12 * (1.0 + float(np.abs(ring).max()))
    changed = True
    while changed and len(ring) >= 3:
        p = np.roll(ring, 1, axis=0)
        n = np.roll(ring, -1, axis=0)
        u = ring - p
        v = n - ring
        cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
        dot = np.einsum("ij,ij->i", u, v)
        seg = np.hypot(*(n - p).T)
        height = np.abs(cross) / np.maximum(seg, 1e-300)
        spike = ((dot < 0) & (height <= scale)) | (np.hypot(*u.T) == 0)
        changed = bool(spike.any())
        if changed:
            k = int(np.argmax(spike))
            ring = np.delete(ring, k, axis=0)
    return ring


def _line_params(P, Q):
    """Unit normals and offsets of the lines through P→Q."""
    D = Q - P
    L = np.hypot(D[:, 0], D[:, 1])
    n = np.column_stack([-D[:, 1], D[:, 0]]) / L[:, None]
    return n, np.einsum("ij,ij->i", n, P)


def _label_edges(ring, candidates, tol):
    """Label each ring edge by the first candidate line that holds both its endpoints."""
    P = ring
    Q = np.roll(ring, -1, axis=0)
    n, c, labels, reflex = candidates
    dP = np.abs(P @ n.T - c)
    dQ = np.abs(Q @ n.T - c)
    on = (dP <= tol) & (dQ <= tol)
    first = np.where(on.any(axis=1), on.argmax(axis=1), -1)
    lab = np.where(first >= 0, labels[np.maximum(first, 0)], FRONTIER)
    pr = np.where((first >= 0)[:, None], reflex[np.maximum(first, 0)], np.nan)
    return lab.astype(np.int64), pr


def _frontier_lines(vis: Visibility):
    """Unit normals and offsets of the lines of ``vis``'s frontiers, and the frontiers; None if it has none."""
    fr = vis.frontiers
    if not fr:
        return None
    n, c = _line_params(np.array([f.a for f in fr]), np.array([f.b for f in fr]))
    return n, c, fr


def _candidate_lines(env, vis_i, xi, ri, others):
    """Lines an edge of W_i can lie on, in priority order: walls, i's frontiers, bisectors, j's frontiers."""
    E = env.edges
    n_w, c_w = _line_params(E[:, 0], E[:, 1])
    rows = [(n_w, c_w, np.arange(len(E)), np.full((len(E), 2), np.nan))]
    lines = _frontier_lines(vis_i)
    if lines is not None:
        n, c, fr = lines
        rows.append((n, c, np.full(len(fr), FRONTIER), np.array([f.reflex for f in fr])))
    for j, xj, rj, _vj in others:
        d = xi - xj
        if d @ d == 0.0:
            continue
        n = 2.0 * d
        c = float(xi @ xi - xj @ xj - ri * ri + rj * rj)
        norm = math.hypot(*n)
        rows.append(
            (n[None] / norm, np.array([c / norm]), np.array([shared_label(j)]), np.full((1, 2), np.nan))
        )
    for j, _xj, _rj, vj in others:
        lines = _frontier_lines(vj)
        if lines is not None:
            n, c, fr = lines
            rows.append((n, c, np.full(len(fr), shared_label(j)), np.full((len(fr), 2), np.nan)))
    return tuple(np.concatenate([r[k] for r in rows]) for k in range(4))


def _assign_frontier_owner(region, reflex, xi, others):
    """An edge on i's frontier is shared with the robot that owns the space just beyond it."""
    lab = region.labels.copy()
    seg = region.segments
    for s in np.flatnonzero(lab == FRONTIER):
        p, q = seg[s]
        d = q - p
        L = math.hypot(*d)
        if L == 0:
            continue
        out_pt = 0.5 * (p + q) + np.array([d[1], -d[0]]) / L * LENGTH_TOL * max(L, 1.0)
        best, best_pow = None, math.inf
        for j, xj, rj, vj in others:
            pw = float((out_pt - xj) @ (out_pt - xj) - rj * rj)
            if pw < 0 and pw < best_pow and shapely.intersects_xy(vj.polygon, *out_pt):
                best, best_pow = j, pw
        if best is not None:
            lab[s] = shared_label(best)
    return ArcRegion(region.center, region.radius, region.segments, lab, region.arcs, region.area)


def cell_by_overlay(env: Environment, i: int, positions, radii, visibilities=None) -> Cell:
    """Robot i's cell by polygon overlay (GEOS) and an exact circle clip: a slow reference.

    :func:`cell` is the compiled route used everywhere else; this one builds
    W_i = VP_i \\ ∪_j (VP_j ∩ H_ij) with shapely and clips it to B_i, and is
    kept as an independent check of it (``tests/geometry/test_partition.py``).
    """
    x = np.asarray(positions, dtype=float)
    r = effective_radii(env, radii)
    r_max = float(r.max())
    xi, ri = x[i], float(r[i])
    d = np.hypot(*(x - xi).T)
    known = [j for j in np.flatnonzero(d <= ri + r_max) if j != i]
    vis = visibilities if visibilities is not None else {}

    def vis_of(j):
        if isinstance(vis, dict):
            if j not in vis:
                vis[j] = visibility(env, x[j])
            return vis[j]
        return vis[j]

    vis_i = vis_of(i)
    overlapping = [j for j in known if d[j] < ri + r[j]]
    # a margin keeps the box edges off ∂A, so they never become edges of a cell
    x0, y0, x1, y1 = env.bounds
    pad = 0.1 * env.diameter
    bounds = (x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    taken = []
    for j in overlapping:
        h = _power_region(xi, ri, x[j], float(r[j]), i, j, bounds)
        if h is True:
            taken.append(vis_of(j).polygon)
        elif h is not False:
            taken.append(shapely.intersection(vis_of(j).polygon, h))
    others = [(j, x[j], float(r[j]), vis_of(j)) for j in overlapping]
    if taken:
        w = shapely.difference(vis_i.polygon, shapely.union_all(taken))
        rings = _rings(w)
        tol = LENGTH_TOL * env.diameter
        cand = _candidate_lines(env, vis_i, xi, ri, others)
        labelled = [_label_edges(ring, cand, tol) for ring in rings]
        ring_labels = [lab for lab, _ in labelled]
        ring_reflex = np.concatenate([pr for _, pr in labelled]) if labelled else np.empty((0, 2))
    else:
        rings = [vis_i.vertices]
        ring_labels = [vis_i.labels]
        ring_reflex = _reflex_of_vis(vis_i)
    region = clip_rings_to_disc(rings, ring_labels, xi, ri)
    reflex = _reflex_for_segments(region, rings, ring_reflex)
    region = _assign_frontier_owner(region, reflex, xi, others)
    return Cell(i, region, reflex, tuple(int(j) for j in known))


def _reflex_of_vis(vis: Visibility) -> np.ndarray:
    pr = np.full((len(vis.vertices), 2), np.nan)
    v = vis.vertices
    for s in np.flatnonzero(vis.labels == FRONTIER):
        p, q = v[s], v[(s + 1) % len(v)]
        pr[s] = p if (p - vis.point) @ (p - vis.point) < (q - vis.point) @ (q - vis.point) else q
    return pr


def _reflex_for_segments(region: ArcRegion, rings, ring_reflex) -> np.ndarray:
    """Carry p_r from ring edges to the clipped pieces that came from them."""
    if len(region.segments) == 0:
        return np.empty((0, 2))
    P = np.concatenate(rings)
    Q = np.concatenate([np.roll(rg, -1, axis=0) for rg in rings])
    out = np.full((len(region.segments), 2), np.nan)
    fr = np.flatnonzero(region.labels == FRONTIER)
    for s in fr:
        m = region.segments[s].mean(axis=0)
        d = Q - P
        t = np.clip(np.einsum("ij,ij->i", m - P, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        dist = np.hypot(*(P + t[:, None] * d - m).T)
        out[s] = ring_reflex[int(np.argmin(dist))]
    return out


def cells(env: Environment, positions, radii, visibilities=None) -> list[Cell]:
    """All n cells of the range-limited visibility-based power diagram (Def. 5, Algorithm 1).

    Parameters
    ----------
    env : Environment
    positions : array_like, shape (n, 2)
    radii : array_like, shape (n,)
        ``math.inf`` marks an unlimited sensor.
    visibilities : sequence of Visibility, optional
        The robots' visibility polygons, when already computed this step.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> c = cells(env, [(1.5, 2.0), (2.5, 2.0)], [1.0, 1.0])
    >>> [round(v.area, 12) for v in c] == [round(math.pi - (2 * math.pi / 3 - math.sqrt(3) / 2) / 2, 12)] * 2
    True
    >>> c[0].neighbours, c[1].neighbours
    ((1,), (0,))
    """
    x = np.asarray(positions, dtype=float)
    r = effective_radii(env, radii)
    vis = visibilities if visibilities is not None else robot_visibilities(env, x, r)
    packed = pack(vis, r)
    # Algorithm 1 runs on each robot with the robots in B_c^i; by Lemma 4 the
    # cells equal those from every robot known, so one packed pass computes them all
    ptr, idx = communication_lists(x, r, float(r.max()))
    ids, at = idx.tolist(), ptr.tolist()
    known = [tuple(ids[at[i] : at[i + 1]]) for i in range(len(x))]
    return _cells_from_packed(env, list(range(len(x))), x, r, vis, packed, np.arange(len(x)), known)


def cell(env: Environment, i: int, positions, radii, visibilities=None) -> Cell:
    """Robot i's cell, computed as robot i does in Algorithm 1: from the robots in B_c^i only.

    Parameters
    ----------
    env : Environment
    i : int
    positions : array_like, shape (n, 2)
    radii : array_like, shape (n,)
        ``math.inf`` marks an unlimited sensor (replaced by R_∞).
    visibilities : sequence of Visibility, optional
        Precomputed visibility polygons of all robots.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> c = cell(env, 1, [(2.0, 2.0), (2.0, 2.0)], [1.0, 0.5])  # Lemma 3: swallowed
    >>> c.area, c.neighbours
    (0.0, ())
    """
    x = np.asarray(positions, dtype=float)
    r = effective_radii(env, radii)
    r_max = float(r.max())
    d = np.hypot(*(x - x[i]).T)
    known = [int(j) for j in np.flatnonzero(d <= r[i] + r_max) if j != i]
    # Algorithm 1, line 1: only the robots in B_c^i are used from here on
    local = [i, *known]
    if visibilities is not None:
        vis = [visibilities[j] for j in local]
    else:
        vis = robot_visibilities(env, x[local], r[local], ids=local)
    packed = pack(vis, r[local])
    ids = np.array(local, np.int64)
    return _cells_from_packed(env, [0], x[local], r[local], vis, packed, ids, [tuple(known)])[0]


def _cells_from_packed(env, robots, x, r, vis, packed, ids, known) -> list[Cell]:
    """Cells of the packed robots ``robots``; ``ids`` maps packed indices to robot labels."""
    p = packed
    ptr, idx = overlap_lists(x, r)
    seg, lab, org, seg_ptr, arcs, arc_ptr = cells_all(
        np.asarray(robots, np.int64),
        ptr,
        idx,
        p.cx,
        p.cy,
        p.cr,
        p.V,
        p.L,
        p.vstart,
        np.asarray(ids, np.int64),
        LENGTH_TOL * env.diameter,
        SHARED_BASE,
    )
    shared = lab <= SHARED_BASE
    lab[shared] = SHARED_BASE - ids[SHARED_BASE - lab[shared]]
    # p_r of each frontier piece: the end of its VP edge nearer to the robot
    reflex = np.full((len(seg), 2), np.nan)
    fr = np.flatnonzero(lab == FRONTIER)
    if len(fr):
        owner = np.searchsorted(seg_ptr, fr, side="right") - 1
        rob = np.asarray(robots)[owner]
        a = p.V[org[fr]]
        nxt = np.where(org[fr] + 1 == p.vstart[rob + 1], p.vstart[rob], org[fr] + 1)
        b = p.V[nxt]
        c = x[rob]
        nearer_a = np.einsum("ij,ij->i", a - c, a - c) <= np.einsum("ij,ij->i", b - c, b - c)
        reflex[fr] = np.where(nearer_a[:, None], a, b)
    # exact areas by Green's theorem about each robot's own centre, for all cells at once
    rob_of_seg = np.repeat(np.asarray(robots), np.diff(seg_ptr))
    P = seg[:, 0] - x[rob_of_seg]
    Q = seg[:, 1] - x[rob_of_seg]
    twice = np.zeros(len(robots))
    np.add.at(
        twice, np.repeat(np.arange(len(robots)), np.diff(seg_ptr)), P[:, 0] * Q[:, 1] - P[:, 1] * Q[:, 0]
    )
    rr = np.asarray(r, float)[np.asarray(robots)]
    sweep = np.zeros(len(robots))
    np.add.at(sweep, np.repeat(np.arange(len(robots)), np.diff(arc_ptr)), arcs[:, 1] - arcs[:, 0])
    areas = 0.5 * (twice + rr * rr * sweep)
    out = []
    for k, i in enumerate(robots):
        s0, s1 = seg_ptr[k], seg_ptr[k + 1]
        region = ArcRegion(
            x[i].copy(),
            float(r[i]),
            seg[s0:s1],
            lab[s0:s1],
            arcs[arc_ptr[k] : arc_ptr[k + 1]],
            float(areas[k]),
        )
        out.append(Cell(int(ids[i]), region, reflex[s0:s1], known[k]))
    return out


def neighbour_sets(cell_list) -> list[tuple[int, ...]]:
    """D_i^r for every cell (eq. 11)."""
    return [c.neighbours for c in cell_list]
