"""Geodesic discs GD(x, r) as unions of source visibility discs, their coverage H_g and its gradient (G).

See :mod:`sim.geometry.geodesic` for the construction and the derivation of (G).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely

from sim.errors import InvalidParameter, InvalidRobots
from sim.geometry.arcs import arc_density_integrals, chord_step
from sim.geometry.constants import FRONTIER, TANGENT_TOL, TWO_PI
from sim.geometry.environment import Environment
from sim.geometry.geodesic.distance import ReflexGraph, checked_point, reflex_graph, sees
from sim.geometry.kernels import source_arcs
from sim.geometry.union import coverage, validate_robots
from sim.geometry.visibility import Visibility, visibility

__all__ = [
    "GeodesicDisc",
    "SourceDisc",
    "geodesic_coverage",
    "geodesic_disc",
    "geodesic_discs",
    "geodesic_gradient",
    "geodesic_radii",
    "gradient_from_arcs",
    "robot_sources",
    "union_boundary_arcs",
    "unlimited_geodesic_radius",
    "visible_reflex",
]


@dataclass(frozen=True, eq=False)
class SourceDisc:
    """One visibility disc VP(s) ∩ B(s, ρ) of a geodesic disc.

    Attributes
    ----------
    robot : int
        The robot whose geodesic disc this is part of.
    point : ndarray, shape (2,)
        The source s: the robot itself or a reflex vertex.
    g : float
        g(x_robot, s).
    rho : float
        ρ = r − g > 0.
    direction : ndarray, shape (2,) or None
        e_s, the unit vector from the robot to the first vertex of its shortest
        path to s (``None`` for the robot's own position).
    visibility : Visibility
        VP(s).
    wedge : tuple of float
        ``(start, width)``: the directions θ ∈ [start, start + width] about s
        in which a taut shortest path can leave s (full circle for the robot
        itself).  A shortest path that bends at a reflex vertex turns towards
        the obstacle, from the incoming direction to the nearer of the two
        walls at s, so GD = ∪_s VP(s) ∩ B(s, ρ_s) ∩ wedge_s as well; the wedge
        only saves work and removes the tangencies between consecutive sources.
    """

    robot: int
    point: np.ndarray
    g: float
    rho: float
    direction: np.ndarray | None
    visibility: Visibility
    wedge: tuple = (0.0, TWO_PI)

    @cached_property
    def polygon(self):
        poly = self.visibility.polygon
        shapely.prepare(poly)
        return poly

    def to_polygon(self, max_error: float):
        """VP(s) ∩ an inscribed polygon of B(s, ρ) whose chords deviate at most ``max_error`` (drawing only)."""
        return self.polygon.intersection(_disc_polygon(self.point, self.rho, max_error))


def _disc_polygon(center, radius: float, max_error: float):
    """Inscribed regular polygon of B(center, radius) with sagitta ≤ max_error."""
    if not (max_error > 0):
        raise InvalidParameter("SourceDisc.to_polygon", "max_error", f"must be positive, got {max_error}")
    n = max(8, math.ceil(TWO_PI / chord_step(radius, max_error)))
    th = np.linspace(0.0, TWO_PI, n, endpoint=False)
    return shapely.Polygon(
        np.stack([center[0] + radius * np.cos(th), center[1] + radius * np.sin(th)], axis=1)
    )


def visible_reflex(G: ReflexGraph, x: np.ndarray, vis_x: Visibility) -> np.ndarray:
    """Which reflex vertices x sees.

    A visible reflex vertex is a corner of VP(x) (the wall turns there, or a
    frontier starts there), which ``sim.geometry.visibility`` copies bit for bit, so an
    exact coordinate match finds it; the one exception is a vertex grazed by a
    frontier that starts at another reflex vertex on the same ray from x.
    Vertices within round-off of a frontier piece are therefore decided by the
    segment-in-A test of eq. (3).  ``tests/geometry/test_geodesic.py`` checks the result
    against that test for every vertex across the catalogue.  A node at a pinch is seen
    only from inside its wedge.
    """
    out = np.zeros(len(G.points), dtype=bool)
    verts = np.asarray(vis_x.vertices, dtype=float)
    for row in verts:
        k = G.index.get((row[0], row[1]))
        if k is not None:
            out[k] = True
    if len(G.pinch_nodes):
        # a pinch is a corner of VP(x) from whichever wedge x sees it; its node only from its own
        out[G.pinch_nodes] &= G.holds(G.pinch_nodes, x)
    fr = np.flatnonzero(np.asarray(vis_x.labels) == FRONTIER)
    if len(fr) and not out.all():
        a = verts[fr]
        b = verts[(fr + 1) % len(verts)]
        ab = b - a
        P = G.points[~out]
        t = np.clip(
            ((P[:, None, :] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300)[None], 0, 1
        )
        off = P[:, None, :] - (a[None] + t[..., None] * ab[None])
        near = (np.hypot(off[..., 0], off[..., 1]) <= G.tol).any(axis=1)
        if near.any():
            idx = np.flatnonzero(~out)[near]
            out[idx] = sees(G.env, x, G.points[idx]) & G.holds(idx, x)
    return out


def robot_sources(
    env: Environment, robot: int, x: np.ndarray, r: float, vis_x: Visibility | None = None
) -> list[SourceDisc]:
    """The kept sources of GD(x, r): the robot itself and the reflex vertices a taut path can bend at."""
    G = reflex_graph(env)
    key = (robot, float(x[0]), float(x[1]), float(r))
    hit = G.memo.get(key)
    if hit is not None:
        G.memo.move_to_end(key)
        return list(hit)
    if vis_x is None:
        vis_x = visibility(env, x)
    out = [SourceDisc(robot, x, 0.0, float(r), None, vis_x)]
    k = len(G.points)
    if k and math.isfinite(r):
        d = np.hypot(*(G.points - x).T)
        seen = visible_reflex(G, x, vis_x) & (d > 0)
        tot = np.where(seen[:, None], d[:, None] + G.dist, np.inf)
        first = np.argmin(tot, axis=0)
        g = tot[first, np.arange(k)]
        cand = np.flatnonzero((g < r) & (d > 0))
        if len(cand):
            u = first[cand]
            direct = u == cand
            pred = np.where(direct[:, None], x[None, :], G.points[G.pred[u, cand]])
            start, width = _turn_wedges(pred, G.points[cand], G.prev[cand], G.next[cand])
            e = G.points[u] - x
            e = e / np.hypot(e[:, 0], e[:, 1])[:, None]
            for m in np.flatnonzero(width > 0):
                v = int(cand[m])
                out.append(
                    SourceDisc(
                        robot,
                        G.points[v],
                        float(g[v]),
                        float(r - g[v]),
                        e[m],
                        G.visibility(v),
                        (float(start[m]), float(width[m])),
                    )
                )
    G.memo[key] = tuple(out)
    if len(G.memo) > 1024:
        G.memo.popitem(last=False)
    return out


def _turn_wedges(pred, v, a, b) -> tuple[np.ndarray, np.ndarray]:
    """Directions in which a taut path arriving at reflex vertex v from ``pred`` can leave (rows).

    The walls at v go to its ring neighbours a and b.  A shortest path bends
    at v only around the obstacle, so both walls lie on one side of the line
    pred→v (otherwise the ray pred→v runs into the obstacle); it then leaves
    between the straight continuation d = v − pred and the nearer wall on that
    side.  A wall running straight ahead along d leaves no room to bend.
    Returns ``(start, width)`` with width 0 where no taut path bends at v.
    """
    d = v - pred
    th = np.arctan2(d[:, 1], d[:, 0])

    def cross(w):
        e = w - v
        return (
            d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0],
            np.einsum("ij,ij->i", d, e),
            np.arctan2(e[:, 1], e[:, 0]),
        )

    ca, da, ta = cross(a)
    cb, db, tb = cross(b)
    sa, sb = np.sign(ca), np.sign(cb)
    side = np.where(sa != 0, sa, sb)
    ahead = ((sa == 0) & (da > 0)) | ((sb == 0) & (db > 0))
    ok = (sa * sb >= 0) & (side != 0) & ~ahead
    turn_a = np.where(sa == 0, math.pi, np.mod((ta - th) * side, TWO_PI))
    turn_b = np.where(sb == 0, math.pi, np.mod((tb - th) * side, TWO_PI))
    width = np.minimum(turn_a, turn_b)
    ok &= (width > 0) & (width < math.pi)
    width = np.where(ok, width, 0.0)
    start = np.mod(np.where(side > 0, th, th - width), TWO_PI)
    return start, width


@dataclass(frozen=True, eq=False)
class GeodesicDisc:
    """GD(x, r) = {q ∈ A : g(x, q) ≤ r}, as a union of source visibility discs.

    Attributes
    ----------
    env : Environment
    center : ndarray, shape (2,)
    radius : float
    sources : tuple of SourceDisc
    """

    env: Environment
    center: np.ndarray
    radius: float
    sources: tuple = field(repr=False)

    @cached_property
    def area(self) -> float:
        """|GD|, exact (exact union of the source visibility discs, ``sim.geometry.union.coverage``)."""
        return _union_coverage(self.env, self.sources) * self.env.area

    def contains(self, points) -> np.ndarray:
        """Whether each point lies in GD (closed), by the segment tests of eq. (3)."""
        q = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.zeros(len(q), dtype=bool)
        G = reflex_graph(self.env)
        for s in self.sources:
            near = ~out & (np.hypot(*(q - s.point).T) <= s.rho)
            if near.any():
                if s.direction is None:
                    out[near] = sees(self.env, s.point, q[near])
                else:  # a reflex vertex: at a pinch it sees only inside its wedge
                    out[near] = G.node_sees(G.index[(float(s.point[0]), float(s.point[1]))], q[near])
        return out

    def to_polygon(self, max_error: float):
        """A polygon for drawing: union of the sources' inscribed disc polygons."""
        return shapely.union_all([s.to_polygon(max_error) for s in self.sources])


def geodesic_disc(env: Environment, point, radius: float) -> GeodesicDisc:
    """The geodesic disc of ``radius`` about ``point``.

    Examples
    --------
    In a convex room the geodesic disc is the visibility disc:

    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> round(geodesic_disc(env, (2, 2), 1.0).area, 12) == round(np.pi, 12)
    True
    """
    x = checked_point(env, point, "point")
    r = float(radius)
    if not (r > 0):
        raise InvalidRobots(f"radius must be positive, got {radius!r}")
    return GeodesicDisc(env, x, r, tuple(robot_sources(env, 0, x, r)))


def unlimited_geodesic_radius(env: Environment) -> float:
    """The geodesic radius that stands for an unlimited sensor: 2·(perimeter of A).

    An unlimited sensor covers every point of the connected set A: any geodesic radius
    above the longest shortest path does, and twice the perimeter bounds every one.
    """
    return 2.0 * float(env.polygon.length)


def geodesic_radii(env: Environment, r: np.ndarray) -> np.ndarray:
    """Radii with ``inf`` replaced by :func:`unlimited_geodesic_radius`."""
    return np.where(np.isinf(r), unlimited_geodesic_radius(env), r)


def geodesic_discs(env: Environment, positions, radii, visibilities=None) -> list[GeodesicDisc]:
    """The geodesic discs of all robots (``radii`` may be ``inf``: the whole of A).

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> [len(d.sources) for d in geodesic_discs(env, [(1.5, 0.5), (0.5, 0.5)], [1.0, 1.0])]
    [2, 1]
    """
    x, r = validate_robots(env, positions, radii)
    r = geodesic_radii(env, r)
    vis = visibilities if visibilities is not None else [None] * len(x)
    return [
        GeodesicDisc(env, x[i], float(r[i]), tuple(robot_sources(env, i, x[i], float(r[i]), vis[i])))
        for i in range(len(x))
    ]


def geodesic_coverage(env: Environment, positions, radii, density=None) -> float:
    """H_g(X): the φ-weighted area of ∪_i GD_i as a fraction of ∫_A φ (compare H, eq. 2).

    Exact: ∪_i GD_i is the union of the source visibility discs, which
    ``sim.geometry.union.coverage`` integrates with true arcs.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> from sim.geometry.union import coverage
    >>> X, r = [(1.5, 0.5)], [1.2]
    >>> geodesic_coverage(env, X, r) >= coverage(env, X, r)
    True
    """
    discs = geodesic_discs(env, positions, radii)
    return _union_coverage(env, [s for d in discs for s in d.sources], density)


def _union_coverage(env: Environment, sources, density=None) -> float:
    """The φ-weighted area of ∪_s VP(s) ∩ B(s, ρ_s) as a fraction of ∫_A φ, each with its own VP.

    A source at a pinch covers only its wedge's fan of VP, so the sources' own
    visibility polygons are passed on (``coverage`` would sweep every wedge there).
    """
    pts = np.array([s.point for s in sources])
    rho = np.array([s.rho for s in sources])
    return float(coverage(env, pts, rho, density, [s.visibility for s in sources]))


def _pack(sources):
    C = np.array([s.point for s in sources], dtype=float).reshape(-1, 2)
    R = np.array([s.rho for s in sources], dtype=float)
    W0 = np.array([s.wedge[0] for s in sources], dtype=float)
    WW = np.array([s.wedge[1] for s in sources], dtype=float)
    rings = [np.asarray(s.visibility.vertices, dtype=float) for s in sources]
    vs = np.zeros(len(sources) + 1, dtype=np.int64)
    vs[1:] = np.cumsum([len(v) for v in rings])
    V = np.concatenate(rings) if rings else np.empty((0, 2))
    return C, R, W0, WW, V, vs


def union_boundary_arcs(sources, which=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Arcs of ∂B(s, ρ_s) on the boundary of ∪_k VP(s_k) ∩ B(s_k, ρ_k) ∩ wedge_k, for each source in ``which``.

    A point of the circle about source k is on the boundary of the union iff it
    is in VP(s_k) and in k's wedge, and in the interior of no other source
    region.  The circle is split where it meets the boundary of VP(s_k), k's
    wedge rays, or the boundary of any other region that reaches it (the part
    of its polygon inside its disc, its wedge rays, its circle); each piece is
    classified at its midpoint.  Of two identical source discs (same point and
    radius, the set S of eq. 13) the one listed first keeps the arc.  Circles
    tangent within ``TANGENT_TOL`` relative are taken as not crossing: consecutive
    sources of one geodesic disc are tangent by construction.

    Parameters
    ----------
    sources : sequence of SourceDisc
    which : sequence of int, optional
        Indices of the sources whose arcs are wanted (default: all).

    Returns
    -------
    list of (lo, hi)
        For each requested source, the angle intervals θ ∈ [lo, hi] (radians,
        hi > lo, about the source point).

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> src = geodesic_disc(env, (0.0, 2.0), 1.0).sources
    >>> [np.round((hi - lo) / np.pi, 12).tolist() for lo, hi in union_boundary_arcs(src)]
    [[1.0]]
    """
    n = len(sources)
    idx = np.arange(n, dtype=np.int64) if which is None else np.asarray(list(which), dtype=np.int64)
    if n == 0 or len(idx) == 0:
        return [(np.empty(0), np.empty(0)) for _ in idx]
    rows = source_arcs(idx, *_pack(sources), TANGENT_TOL)
    out = []
    for k in idx:
        sel = rows[:, 0] == k
        out.append((rows[sel, 1].copy(), rows[sel, 2].copy()))
    return out


def gradient_from_arcs(sources, own: list[int], arcs, density, area: float) -> np.ndarray:
    """(G) over the given arcs; ``density=None`` is φ = 1/|A| (``area``), as for H (eq. 2)."""
    u = np.zeros(2)
    for k, (lo, hi) in zip(own, arcs, strict=True):
        if len(lo) == 0:
            continue
        s = sources[k]
        vec, mass = arc_density_integrals(density, s.point, s.rho, lo, hi)
        if s.direction is None:
            u += vec.sum(axis=0)
        else:
            u += s.direction * mass.sum()
    return u / area if density is None else u


def geodesic_gradient(env: Environment, positions, radii, density=None) -> np.ndarray:
    """∂H_g/∂x_i for every robot by (G) (module docstring).

    H_g is the covered fraction, as H of eq. (2) in ``sim.geometry.union``: the
    uniform density is φ = 1/|A|, so the gradient has units 1/length, like
    ``controllers.visibility_power.gradient``.

    Parameters
    ----------
    env : Environment
    positions : array_like, shape (n, 2)
    radii : array_like, shape (n,)
    density : sim.geometry.densities.Density or None
        A normalised density, called as φ(x, y); ``None`` for φ = 1/|A|.

    Returns
    -------
    ndarray, shape (n, 2)

    Examples
    --------
    A lone robot in a convex room moves away from the wall that clips its disc:

    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> g = geodesic_gradient(env, [(0.5, 2.0)], [1.0])
    >>> bool(g[0, 0] > 0), round(float(g[0, 1]), 12) == 0.0
    (True, True)
    """
    discs = geodesic_discs(env, positions, radii)
    src = [s for d in discs for s in d.sources]
    owner = np.array([s.robot for s in src])
    out = np.zeros((len(discs), 2))
    for i in range(len(discs)):
        own = [int(k) for k in np.flatnonzero(owner == i)]
        out[i] = gradient_from_arcs(src, own, union_boundary_arcs(src, own), density, env.area)
    return out
