"""Geodesic distance in A: the reflex-vertex visibility graph, cached per environment.

g(x, q) = min over sources s that see q of (g(x, s) + ‖s − q‖), the sources
being x and the reflex vertices of ∂A (see :mod:`sim.geometry.geodesic`).

Where rings touch (pinches, :mod:`~sim.geometry.geodesic.pinches`), a path never
passes through the pinch from one wedge of A into another.  A pinch is then a
vertex of the graph only through its wedge wider than π, if it has one (the only
wedge a path can bend in), and that node sees, and is seen, only inside that
wedge.
"""

from __future__ import annotations

import weakref
from collections import OrderedDict

import numpy as np
import shapely

from sim.geometry.arcs import vertex_turns
from sim.geometry.constants import LENGTH_TOL
from sim.geometry.environment import Environment
from sim.geometry.geodesic.pinches import Pinches, pinches
from sim.geometry.visibility import Visibility, visibility

__all__ = ["ReflexGraph", "checked_point", "geodesic_distance", "reflex_distances", "reflex_graph", "sees"]


def sees(env: Environment, a, pts: np.ndarray) -> np.ndarray:
    """Whether the closed segment [a, p] lies in A, for each row p of ``pts`` (eq. 3), through no pinch.

    A segment that passes through a pinch from one wedge of A into another (see
    :mod:`~sim.geometry.geodesic.pinches`) is not seen, as in the regularised
    visibility polygon; a point ``a`` that the visibility sweep takes as at a pinch
    is the pinch.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)], [[(2, 0), (3, 1), (1, 1)]])
    >>> sees(env, (1.0, 0.0), [(3.0, 0.0), (1.0, 2.0), (2.0, 0.0)]).tolist()
    [False, True, True]
    """
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    pin = pinches(env)
    single = np.ndim(a) == 1
    if len(pin.points) and single:
        j = pin.at(env, a)
        if j >= 0:
            a = pin.points[j]
    a = np.broadcast_to(np.asarray(a, dtype=float), pts.shape)
    same = np.all(a == pts, axis=1)
    out = np.ones(len(pts), dtype=bool)
    if (~same).any():
        lines = shapely.linestrings(np.stack([a[~same], pts[~same]], axis=1))
        out[~same] = shapely.covers(env.polygon, lines)
    if same.any():
        out[same] = shapely.intersects_xy(env.polygon, pts[same, 0], pts[same, 1])
    if len(pin.points) and out.any():
        sel = np.flatnonzero(out & ~same)
        if single:
            out[sel] = ~pin.crossed(a[0], pts[sel])
        else:
            for k in sel:
                out[k] = not pin.crossed(a[k], pts[k : k + 1])[0]
    return out


class ReflexGraph:
    """Reflex vertices of A, their visibility graph, all-pairs geodesic distances, their VPs.

    At a pinch the node is the pinch's wedge wider than π (if any): ``prev`` and
    ``next`` are then the far ends of that wedge's walls, its visibility polygon is
    its fan of VP, and ``wedge[k]`` (``(pinch, wedge)``, ``-1`` for an ordinary
    vertex) restricts what it sees to that wedge.
    """

    def __init__(self, env: Environment):
        self._env_ref = weakref.ref(env)
        self.pinches = pin = pinches(env)
        self.points, self.prev, self.next, self.wedge = _nodes(env, pin)
        k = len(self.points)
        self.pinch_nodes = np.flatnonzero(self.wedge[:, 0] >= 0)
        dist = np.full((k, k), np.inf)
        pred = np.full((k, k), -1, dtype=np.int64)
        for u in range(k):
            dist[u, u] = 0.0
            pred[u, u] = u
            if u + 1 < k:
                rest = np.arange(u + 1, k)
                vis = self.node_sees(u, self.points[rest]) & self.holds(rest, self.points[u])
                w = rest[vis]
                dd = np.hypot(*(self.points[w] - self.points[u]).T)
                dist[u, w] = dd
                dist[w, u] = dd
                pred[u, w] = u
                pred[w, u] = w
        # Floyd-Warshall with predecessors: pred[u, v] is the vertex before v on a shortest u -> v path.
        for m in range(k):
            alt = dist[:, m, None] + dist[None, m, :]
            better = alt < dist
            if better.any():
                dist = np.where(better, alt, dist)
                pred = np.where(better, np.broadcast_to(pred[m][None, :], pred.shape), pred)
        self.dist = dist
        self.pred = pred
        self._vis: list[Visibility | None] = [None] * k
        self.index = {(float(p[0]), float(p[1])): m for m, p in enumerate(self.points)}
        self.tol = LENGTH_TOL * env.diameter  # "within round-off of a frontier" (then decided exactly)
        # Sources of recently seen (robot, position, radius): neighbours recompute each other's discs.
        self.memo: OrderedDict = OrderedDict()

    @property
    def env(self) -> Environment:
        return self._env_ref()

    def visibility(self, k: int) -> Visibility:
        if self._vis[k] is None:
            j, w = self.wedge[k]
            if j >= 0:
                self._vis[k] = self.pinches.wedges[j].fans[w]
            else:
                self._vis[k] = visibility(self._env_ref(), self.points[k])
        return self._vis[k]

    def holds(self, nodes, x) -> np.ndarray:
        """Whether x lies in the wedge of each of ``nodes`` (always, but for a pinch node)."""
        nodes = np.asarray(nodes, dtype=np.int64).reshape(-1)
        out = np.ones(len(nodes), dtype=bool)
        if len(self.pinch_nodes):
            for m in np.flatnonzero(np.isin(nodes, self.pinch_nodes)):
                out[m] = self._in_wedge(int(nodes[m]), np.asarray(x, dtype=float).reshape(1, 2))[0]
        return out

    def node_sees(self, k: int, pts) -> np.ndarray:
        """Whether node k sees each row of ``pts``: the segment test, inside the node's wedge."""
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        out = sees(self.env, self.points[k], pts)
        if self.wedge[k, 0] >= 0 and out.any():
            out[out] = self._in_wedge(k, pts[out])
        return out

    def _in_wedge(self, k: int, pts: np.ndarray) -> np.ndarray:
        j, w = self.wedge[k]
        side = self.pinches.wedges[j].index(pts - self.points[k])
        return (side == w) | (side < 0)


def _nodes(env: Environment, pin: Pinches):
    """(points, prev, next, wedge) of the graph's nodes, ring after ring (see :class:`ReflexGraph`)."""
    pts, prev, nxt = [], [], []
    if not len(pin.points):
        for ring in env.rings:
            idx = np.flatnonzero(vertex_turns(ring) < 0)
            pts.append(ring[idx])
            prev.append(np.roll(ring, 1, axis=0)[idx])
            nxt.append(np.roll(ring, -1, axis=0)[idx])
        points = np.concatenate(pts) if pts else np.empty((0, 2))
        wedge = np.full((len(points), 2), -1, dtype=np.int64)
        return points, np.concatenate(prev), np.concatenate(nxt), wedge
    where = {(float(p[0]), float(p[1])): j for j, p in enumerate(pin.points)}
    done = set()
    wedge = []
    for ring in env.rings:
        turns = vertex_turns(ring)
        for i, p in enumerate(ring):
            j = where.get((float(p[0]), float(p[1])))
            if j is None:
                if turns[i] < 0:
                    pts.append(p)
                    prev.append(ring[i - 1])
                    nxt.append(ring[(i + 1) % len(ring)])
                    wedge.append((-1, -1))
            elif j not in done:
                done.add(j)
                w = pin.wedges[j].reflex
                if w >= 0:
                    fan = pin.wedges[j].fans[w].vertices
                    pts.append(p)
                    prev.append(fan[-1])
                    nxt.append(fan[1])
                    wedge.append((j, w))
    arr = [np.array(a, dtype=float).reshape(-1, 2) for a in (pts, prev, nxt)]
    return (*arr, np.array(wedge, dtype=np.int64).reshape(-1, 2))


_GRAPHS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def reflex_graph(env: Environment) -> ReflexGraph:
    if not isinstance(env, Environment):
        raise TypeError(f"expected an Environment, got {type(env).__name__}")
    g = _GRAPHS.get(env)
    if g is None:
        g = ReflexGraph(env)
        _GRAPHS[env] = g
    return g


def checked_point(env: Environment, point, what: str) -> np.ndarray:
    if not isinstance(env, Environment):
        raise TypeError(f"expected an Environment, got {type(env).__name__}")
    x, y = env.check_inside(point, what)
    return np.array([x, y])


def reflex_distances(env: Environment, point) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Geodesic distances from ``point`` to every reflex vertex of A.

    Returns
    -------
    points : ndarray, shape (k, 2)
        The reflex vertices (``env.reflex_vertices`` order, ring after ring).
    g : ndarray, shape (k,)
        g(point, v).
    first : ndarray of int, shape (k,)
        Index of the first reflex vertex on a shortest path to v (v itself
        when v is seen directly).

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])  # an L
    >>> pts, g, first = reflex_distances(env, (1.5, 0.5))
    >>> pts.tolist(), np.round(g, 12).tolist()
    ([[1.0, 1.0]], [0.707106781187])
    """
    x = checked_point(env, point, "point")
    G = reflex_graph(env)
    k = len(G.points)
    if k == 0:
        return G.points, np.empty(0), np.empty(0, dtype=np.int64)
    d = np.hypot(*(G.points - x).T)
    vis = sees(env, x, G.points) & G.holds(np.arange(k), x)
    tot = np.where(vis[:, None], d[:, None] + G.dist, np.inf)
    first = np.argmin(tot, axis=0)
    g = tot[first, np.arange(k)]
    return G.points, g, first


def geodesic_distance(env: Environment, source, targets) -> np.ndarray:
    """Shortest-path distance inside A from ``source`` to each of ``targets``.

    Parameters
    ----------
    env : Environment
    source : array_like, shape (2,)
    targets : array_like, shape (2,) or (m, 2)

    Returns
    -------
    ndarray, shape (m,) (or a float for one target)

    Examples
    --------
    Around the corner of an L-shaped room, the path bends at the reflex vertex (1, 1):

    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> d = geodesic_distance(env, (1.9, 0.9), (0.9, 1.9))
    >>> bool(np.isclose(d, 2 * np.hypot(0.9, 0.1), rtol=0, atol=1e-14))
    True
    """
    x = checked_point(env, source, "source")
    q = np.asarray(targets, dtype=float)
    single = q.ndim == 1
    q = q.reshape(-1, 2)
    for m, p in enumerate(q):
        env.check_inside(p, f"target {m}")
    pts, g, _ = reflex_distances(env, x)
    G = reflex_graph(env)
    best = np.where(sees(env, x, q), np.hypot(*(q - x).T), np.inf)
    for k, (v, gv) in enumerate(zip(pts, g, strict=True)):
        if np.isfinite(gv):
            cand = gv + np.hypot(*(q - v).T)
            upd = cand < best
            if upd.any():
                upd[upd] = G.node_sees(k, q[upd])
                best = np.where(upd, cand, best)
    return float(best[0]) if single else best
