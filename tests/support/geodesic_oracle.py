"""An independent oracle for geodesic distances in A: shortest paths in A shrunk by ε.

A_ε = A.buffer(−ε) (mitred) lies in the interior of A, at distance ≥ ε from ∂A.  Where
rings of A touch at a point (a pinch) A_ε falls apart into the wedges of A there, so a
path in A_ε never passes through a pinch, and its length bounds the regularised
geodesic distance g of A (paths in the interior of A, touching ∂A but never crossing a
pinch from one wedge into another) from above:

    g(q, q') ≤ g_ε(q, q')                      for q, q' in A_ε.

Conversely a shortest path of A, pushed off ∂A, runs in A_ε and is longer by at most
the offsets of its bends: g_ε ≤ g + O(ε), the constant set by the number of bends and
the sharpest corner (a mitred corner of angle β moves by ε / sin(β/2), capped at
``MITRE`` · ε).  So g_ε → g as ε → 0 from above.

A_ε is a polygon, so its shortest paths are polylines through its vertices: g_ε is
Dijkstra (here Floyd-Warshall) on the graph of *all* its vertices and the two end
points, with an edge wherever shapely says the closed segment lies in A_ε.  Nothing
here imports ``sim.geometry.geodesic`` or ``sim.geometry.visibility``; the wedges of A
at a pinch are found from the rings (:func:`wedges_at`), and the geodesic discs of A_ε
are built from the brute-force visibility polygons of :mod:`tests.support.oracle`.

Examples
--------
>>> from sim.geometry.environment import Environment
>>> env = Environment([(0, 0), (8, 0), (8, 8), (0, 8)], [[(2, 2), (4, 2), (4, 4), (2, 4)],
...                                                     [(4, 4), (6, 4), (6, 6), (4, 6)]])
>>> dom = Shrunk(env, 1e-9)
>>> float(dom.distances((3.0, 5.0), [(5.0, 3.0)])[0]) - (4 + 2 * math.sqrt(2)) < 1e-7  # round a pillar
True
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import shapely
from shapely.geometry import Polygon

from tests.support.oracle import first_hit, visibility_region

__all__ = ["MITRE", "Shrunk", "inside_wedge", "wedges_at"]

MITRE = 10.0
"""Mitre limit of the erosion: a corner of A_ε lies at most MITRE · ε from the corner of A it comes from."""


class Shrunk:
    """A_ε with the visibility graph of all its vertices and all-pairs shortest paths."""

    def __init__(self, env, eps: float):
        self.env = env
        self.eps = float(eps)
        shrunk = env.polygon.buffer(-self.eps, join_style="mitre", mitre_limit=MITRE)
        self.polygon = (
            shapely.geometry.polygon.orient(shrunk, 1.0) if shrunk.geom_type == "Polygon" else shrunk
        )
        shapely.prepare(self.polygon)
        parts = shapely.get_parts(self.polygon)
        self.parts = [shapely.geometry.polygon.orient(p, 1.0) for p in parts]
        rings = [np.asarray(r.coords)[:-1] for p in self.parts for r in (p.exterior, *p.interiors)]
        self.nodes = np.concatenate(rings)
        n = len(self.nodes)
        D = np.full((n, n), np.inf)
        np.fill_diagonal(D, 0.0)
        for u in range(n - 1):
            rest = self.nodes[u + 1 :]
            seg = shapely.linestrings(np.stack([np.broadcast_to(self.nodes[u], rest.shape), rest], axis=1))
            ok = np.flatnonzero(shapely.covers(self.polygon, seg)) + u + 1
            d = np.hypot(*(self.nodes[ok] - self.nodes[u]).T)
            D[u, ok] = d
            D[ok, u] = d
        for m in range(n):
            D = np.minimum(D, D[:, m, None] + D[None, m, :])
        self.D = D
        self._vp = {}

    def covers(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1, 2)
        return shapely.intersects_xy(self.polygon, q[:, 0], q[:, 1])

    def _sees(self, a, pts) -> np.ndarray:
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        a = np.broadcast_to(np.asarray(a, dtype=float), pts.shape)
        same = np.all(a == pts, axis=1)
        out = np.ones(len(pts), dtype=bool)
        if (~same).any():
            out[~same] = shapely.covers(
                self.polygon, shapely.linestrings(np.stack([a[~same], pts[~same]], 1))
            )
        return out

    def node_distances(self, source) -> np.ndarray:
        """g_ε(source, v) for every vertex v of A_ε."""
        s = np.asarray(source, dtype=float)
        if not self.covers(s)[0]:
            raise ValueError(f"oracle source {s.tolist()} is not in A_eps (eps = {self.eps})")
        first = np.where(self._sees(s, self.nodes), np.hypot(*(self.nodes - s).T), np.inf)
        return np.min(first[:, None] + self.D, axis=0)

    def distances(self, source, targets) -> np.ndarray:
        """g_ε(source, q) for each target q (each must lie in A_ε)."""
        s = np.asarray(source, dtype=float)
        q = np.asarray(targets, dtype=float).reshape(-1, 2)
        bad = ~self.covers(q)
        if bad.any():
            raise ValueError(f"oracle target {q[bad][0].tolist()} is not in A_eps (eps = {self.eps})")
        to_node = self.node_distances(s)
        out = np.where(self._sees(s, q), np.hypot(*(q - s).T), np.inf)
        for v, gv in zip(self.nodes, to_node, strict=True):
            if np.isfinite(gv):
                cand = gv + np.hypot(*(q - v).T)
                upd = cand < out
                if upd.any():
                    upd[upd] = self._sees(v, q[upd])
                    out = np.where(upd, cand, out)
        return out

    def _visibility(self, k: int):
        """The brute-force VP of vertex k of A_ε in its component (:func:`tests.support.oracle.visibility_region`)."""
        if k not in self._vp:
            p = self.nodes[k]
            part = next(g for g in self.parts if g.intersects(shapely.Point(p)))
            self._vp[k] = visibility_region(_rings(part), p)
        return self._vp[k]

    def disc(self, source, radius: float, n: int = 4096):
        """GD_ε(source, radius) as a shapely polygon, and the area its inscribed n-gons miss at most.

        GD_ε = ∪_s VP_ε(s) ∩ B(s, r − g_ε(source, s)) over s = source and the vertices of A_ε (the
        last bend of a shortest path to q is one of them and sees q).  Each disc is an inscribed
        regular n-gon, which misses (π − n/2 · sin(2π/n)) ρ² of it.
        """
        s = np.asarray(source, dtype=float)
        g = self.node_distances(s)
        part = next(p for p in self.parts if p.intersects(shapely.Point(s)))
        pieces = [visibility_region(_rings(part), s).intersection(_ngon(s, radius, n))]
        rho = [radius]
        for k in np.flatnonzero(g < radius):
            pieces.append(self._visibility(int(k)).intersection(_ngon(self.nodes[k], radius - g[k], n)))
            rho.append(radius - g[k])
        miss = (math.pi - 0.5 * n * math.sin(2 * math.pi / n)) * float(np.sum(np.square(rho)))
        return shapely.union_all(pieces), miss


def _rings(polygon):
    """The rings of an oriented shapely polygon as the oracle's ``env`` (domain on the left)."""
    rings = [np.asarray(r.coords)[:-1] for r in (polygon.exterior, *polygon.interiors)]
    return SimpleNamespace(rings=rings, vertices=np.concatenate(rings))


def _ngon(center, radius: float, n: int):
    th = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return Polygon(np.stack([center[0] + radius * np.cos(th), center[1] + radius * np.sin(th)], axis=1))


def wedges_at(env, point) -> list[tuple[float, float]]:
    """The wedges of A at a boundary point, ``(start, width)`` in radians, counter-clockwise.

    The directions of every edge of A that ends at ``point`` are sorted; each gap between
    two consecutive ones is either a wedge of A or a sector of an obstacle, told apart by
    the exact ray test of :func:`tests.support.oracle.first_hit` along its bisector.
    """
    p = np.asarray(point, dtype=float)
    dirs = []
    for a, b in np.asarray(env.edges, dtype=float):
        for u, w in ((a, b), (b, a)):
            if np.array_equal(u, p):
                dirs.append(math.atan2(w[1] - p[1], w[0] - p[0]))
    dirs = sorted(set(dirs))
    out = []
    for k, t0 in enumerate(dirs):
        t1 = dirs[(k + 1) % len(dirs)] + (2 * math.pi if k + 1 == len(dirs) else 0.0)
        if first_hit(env, p, 0.5 * (t0 + t1)) > 0:
            out.append((t0, t1 - t0))
    return out


def inside_wedge(env, point, wedge, delta: float) -> np.ndarray:
    """The point at distance ``delta`` from ``point`` along the bisector of ``wedge`` (in A, off ∂A)."""
    t0, w = wedge
    th = t0 + 0.5 * w
    return np.asarray(point, dtype=float) + delta * np.array([math.cos(th), math.sin(th)])
