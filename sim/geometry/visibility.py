"""Visibility polygons VP (eq. 3), their frontiers (eq. 16) and exact visibility discs C (Def. 2).

Algorithm
---------
The visibility polygon of a point x is computed by an angular sweep about x.
Between two consecutive vertex directions no vertex of ∂A lies, so the set of
edges crossing a ray, and their order along it, is constant: the boundary of VP
in that open sector is a piece of one edge, the nearest one on the sector's
bisecting ray.  At a vertex direction the boundary either continues on the same
edge, turns at a vertex, or jumps radially.  A radial jump is a frontier: a
segment of ∂VP \\ ∂A that starts at a reflex vertex p_r of ∂A (eq. 16).  Edges
lying exactly along a vertex direction (collinear with x) are walls seen
edge-on; they are cut out of the jump so that a frontier never runs along ∂A.

Every output vertex is either an input vertex, copied bit for bit, or the
intersection of an edge with the ray from x through an input vertex; nothing is
sampled.  The active-edge set is updated incrementally, so a query costs
O(m log m + m·k) for m vertices and k edges crossing a typical ray.  The sweep
is compiled with numba (:mod:`sim.geometry.kernels.sweep`): the pure-Python loop
costs ~50x more (see ``python -m sim bench geometry``).

A point on ∂A (on an edge, or exactly on a vertex, reflex or not) is handled by
sweeping only the interior wedge at that point; the edges through the point are
then walls of VP that start at the point itself.

Pinches
-------
Where rings touch (a hole touching the outer ring or another hole at one point;
:mod:`sim.geometry.cleaning` makes every such point a vertex of each ring through
it), a ray from an interior point through the pinch meets two walls that end
there, so VP stops at the pinch: VP is the closure of its interior (the segment
that continues past a pinch has no area and no frontier).  At the pinch itself A
has one wedge per gap between the rings' edges there; each is swept on its own
and VP is their union, whose boundary passes through the point once per wedge.

Range-limited visibility
------------------------
A robot with sensing radius r needs VP only inside its disc.  :func:`visibilities`
with ``exact_within`` sweeps only the walls near each point, through a grid over
∂A built once per environment, and returns polygons that are VP exactly inside
that radius: every boundary piece of VP that meets the disc is a piece of the
answer, with the same vertices bit for bit (and so is every reflex corner nearer
than the nearest the robot sees).  Beyond it the polygon is closed by pieces
labelled ``CLOSURE``.  The answer is checked, and widened or replaced by the
full sweep when a check fails (see :mod:`sim.geometry.kernels.local_sweep`).
Environments with fewer than ``LIMITED_MIN_VERTICES`` vertices take the full
sweep always.

Visibility discs
----------------
``C = VP ∩ B(x, r)`` is returned as an :class:`~sim.geometry.discs.ArcRegion`:
straight pieces of ∂VP inside the disc plus true circular arcs, with exact area
by Green's theorem (see :mod:`sim.geometry.discs`).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
import shapely.ops

from sim.errors import InvalidInput, InvalidRobots
from sim.geometry.arcs import signed_area
from sim.geometry.constants import CLOSURE, FRONTIER, LIMITED_FULL_SHARE, LIMITED_MIN_VERTICES, ON_BOUNDARY
from sim.geometry.discs import ArcRegion, clip_rings_to_disc, star_disc
from sim.geometry.environment import Environment
from sim.geometry.kernels import grid_build, in_closed_domain, limited_sweeps, sweep

__all__ = [
    "CLOSURE",
    "FRONTIER",
    "ArcRegion",
    "Frontier",
    "Visibility",
    "clip_rings_to_disc",
    "frontiers",
    "resolves",
    "star_disc",
    "visibilities",
    "visibility",
    "visibility_disc",
    "visibility_polygon",
]


@dataclass(frozen=True)
class _Arrays:
    vertices: np.ndarray  # (m, 2), ring after ring
    nxt: np.ndarray  # index of the next vertex along its ring
    prv: np.ndarray
    tol: float  # distance below which a point counts as on ∂A

    @cached_property
    def grids(self) -> tuple:
        """The uniform grid over ∂A of the range-limited sweep: (edge lists, vertex lists, pad), as the kernels take them.

        Cells of side 2·sqrt(|bounding box| / m) hold a few edges each; the lists are padded
        by 1e-9 of the coordinate scale, above the 1e-10 rad of the sweep's ray checks.
        """
        V = self.vertices
        lo = V.min(axis=0)
        hi = V.max(axis=0)
        span = np.maximum(hi - lo, 1e-300)
        size = 2.0 * math.sqrt(float(span[0] * span[1]) / len(V)) or float(span.max())
        size = max(size, float(span.max()) / 1024.0)
        nx, ny = (math.floor(s / size) + 1 for s in span)
        pad = 1e-9 * (float(np.abs(V).max()) + float(span.max()))
        x0, y0 = float(lo[0]), float(lo[1])
        e_ptr, e_idx, v_ptr, v_idx = grid_build(V, self.nxt, x0, y0, size, nx, ny, pad)
        return (x0, y0, size, nx, ny, e_ptr, e_idx), (x0, y0, size, nx, ny, v_ptr, v_idx), pad


_ARRAYS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _arrays(env: Environment) -> _Arrays:
    arrays = _ARRAYS.get(env)
    if arrays is None:
        vertices = np.ascontiguousarray(env.vertices, dtype=float)
        nxt, prv, base = [], [], 0
        for ring in env.rings:
            k = len(ring)
            idx = np.arange(k)
            nxt.append(base + (idx + 1) % k)
            prv.append(base + (idx - 1) % k)
            base += k
        scale = float(np.abs(vertices).max()) + env.diameter
        # 1e-14 relative (1e-12 for vertices, see kernels.sweep): a few ulps above the rounding of
        # inputs such as edge midpoints, and small enough that the jump of VP at a reflex vertex
        # is blurred only for points closer to it than that.
        arrays = _Arrays(vertices, np.concatenate(nxt), np.concatenate(prv), ON_BOUNDARY * scale)
        _ARRAYS[env] = arrays
    return arrays


@dataclass(frozen=True, eq=False)
class Frontier:
    """A frontier segment of VP: a piece of ∂VP \\ ∂A (eq. 16).

    Attributes
    ----------
    reflex : ndarray, shape (2,)
        p_r, the reflex vertex of ∂A that blocks the view.
    a, b : ndarray, shape (2,)
        p_a and p_b, the endpoints, ordered so that ‖p_a − x‖ < ‖p_b − x‖.
        On VP itself p_a = p_r; range limits can move p_a and p_b inward.
    """

    reflex: np.ndarray
    a: np.ndarray
    b: np.ndarray

    @property
    def length(self) -> float:
        return float(math.hypot(*(self.b - self.a)))


@dataclass(frozen=True, eq=False)
class Visibility:
    """The visibility polygon of ``point`` with the label of every boundary piece.

    Attributes
    ----------
    point : ndarray, shape (2,)
    vertices : ndarray, shape (k, 2)
        VP's vertices, counter-clockwise.
    labels : ndarray, shape (k,)
        ``labels[s]`` describes the piece from ``vertices[s]`` to ``vertices[s+1]``:
        the index of the edge of ∂A it lies on (an index into ``env.edges``), or
        ``FRONTIER``.
    boundary : tuple of two (2,) arrays, or None
        For a point on ∂A, the unit directions ``(t_out, t_in)`` of the two
        walls leaving it, with A counter-clockwise from ``t_out`` to ``t_in``
        (opposite directions on an edge); ``None`` for an interior point.  At a
        pinch (a vertex shared by rings that touch there) A has several wedges
        at the point; this is the widest, and VP holds all of them.
    exact_within : float
        The polygon is VP exactly within this distance of ``point`` (inf: everywhere):
        every piece of ∂VP that meets that disc is one of its pieces, vertex for
        vertex; outside it, pieces may be frontiers or ``CLOSURE`` pieces that VP has
        not (see :func:`visibilities`).
    """

    point: np.ndarray
    vertices: np.ndarray
    labels: np.ndarray
    boundary: tuple | None = None
    exact_within: float = math.inf

    @cached_property
    def polygon(self) -> shapely.Polygon:
        """VP as a shapely polygon; at a pinch, a MultiPolygon of the fans that meet at ``point``."""
        poly = _polygon(self.vertices)
        if self.boundary is not None and len(np.unique(self.vertices, axis=0)) < len(self.vertices):
            # the ring passes through the point once per wedge: shapely wants the fans apart
            poly = shapely.make_valid(poly)
            poly = shapely.union_all([g for g in getattr(poly, "geoms", [poly]) if g.area > 0])
        return poly

    @property
    def area(self) -> float:
        """|VP|, by the shoelace formula about ``point``."""
        return signed_area(self.vertices, origin=self.point)

    @cached_property
    def frontiers(self) -> tuple[Frontier, ...]:
        """The frontier segments of VP, each oriented as in eq. (16)."""
        out = []
        v = self.vertices
        for s in np.flatnonzero(self.labels == FRONTIER):
            p, q = v[s], v[(s + 1) % len(v)]
            if _dist2(p, self.point) > _dist2(q, self.point):
                p, q = q, p
            out.append(Frontier(reflex=p.copy(), a=p.copy(), b=q.copy()))
        return tuple(out)


def _dist2(p, q) -> float:
    return float((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2)


def visibility(env: Environment, point) -> Visibility:
    """The visibility polygon of ``point`` in ``env``, with labelled boundary pieces.

    Parameters
    ----------
    env : Environment
    point : array_like, shape (2,)
        Any point of A: interior, on an edge, or exactly on a vertex.

    Raises
    ------
    sim.errors.InvalidInput
        A ``ValueError``: ``point`` is not a finite (x, y) pair or is outside A (the
        message names the point).

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> vis = visibility(env, (1.5, 0.5))
    >>> vis.area
    2.5
    >>> [(f.reflex.tolist(), f.b.tolist()) for f in vis.frontiers]
    [([1.0, 1.0], [0.0, 2.0])]
    >>> visibility(env, (0.5, 0.5)).area  # sees the whole L
    3.0
    """
    arrays = _arrays(env)
    x, y, pts, labels, first_v, last_v = _swept(env, point, arrays)
    return _visibility_of(arrays, np.array([x, y]), pts, labels, first_v, last_v, math.inf)


def _visibility_of(arrays: _Arrays, p, pts, labels, first_v, last_v, exact) -> Visibility:
    boundary = None
    if first_v >= 0:
        t_out = arrays.vertices[first_v] - p
        t_in = arrays.vertices[last_v] - p
        boundary = (t_out / math.hypot(*t_out), t_in / math.hypot(*t_in))
    return Visibility(p, pts, labels, boundary, float(exact))


def visibilities(
    env: Environment,
    points,
    exact_within=None,
    *,
    limited: bool | None = None,
    full_share: float = LIMITED_FULL_SHARE,
) -> list:
    """The visibility polygons of many points, each exact within its radius (see "Range-limited visibility").

    Parameters
    ----------
    env : Environment
    points : array_like, shape (n, 2)
    exact_within : array_like, shape (n,), optional
        Per point, the radius within which the polygon must be VP exactly (a robot's
        sensing radius); ``inf`` or ``None`` asks for VP itself.
    limited : bool, optional
        Force (True) or forbid (False) the range-limited sweep; by default it is taken
        in environments of at least ``LIMITED_MIN_VERTICES`` vertices.  Either gives
        the same polygon inside the radius.
    full_share : float
        A range-limited sweep that would take in more than this share of the edges runs the
        full sweep instead (1: only when it would take in all of them).

    Raises
    ------
    sim.errors.InvalidInput
        As :func:`visibility`, naming the first bad point.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> near, full = visibilities(env, [(1.5, 0.5), (1.5, 0.5)], [0.3, math.inf], limited=True)
    >>> near.exact_within >= 0.3, full.exact_within
    (True, inf)
    >>> np.array_equal(star_disc(near, 0.3).segments, star_disc(full, 0.3).segments)
    True
    """
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    exact = np.full(len(P), np.inf) if exact_within is None else np.asarray(exact_within, float).reshape(-1)
    if len(exact) != len(P):
        raise InvalidInput(f"{len(P)} points but {len(exact)} exact_within radii")
    use = (len(env.vertices) >= LIMITED_MIN_VERTICES) if limited is None else bool(limited)
    arrays = _arrays(env)
    if not use or len(P) == 0:
        return [visibility(env, p) for p in P]
    _check_points(env, P, arrays)
    pts, labels, ptr, first, last, ex = limited_sweeps(
        P, np.where(exact > 0, exact, np.inf), arrays.vertices, arrays.nxt, arrays.prv, arrays.tol,
        arrays.grids, float(full_share),
    )  # fmt: skip
    out = []
    for i in range(len(P)):
        a, b = ptr[i], ptr[i + 1]
        if b - a < 3:
            out.append(visibility(env, P[i]))  # the full sweep, and a hair beside (_swept_beside)
            continue
        out.append(_visibility_of(arrays, P[i].copy(), pts[a:b], labels[a:b], first[i], last[i], ex[i]))
    return out


def _check_points(env: Environment, P: np.ndarray, arrays: _Arrays) -> None:
    """Raise as :func:`visibility` does for the first point that is not a finite point of A."""
    bad = ~np.isfinite(P).all(axis=1)
    inside = np.zeros(len(P), dtype=bool)
    inside[~bad] = shapely.intersects_xy(env.polygon, P[~bad, 0], P[~bad, 1])
    for i in np.flatnonzero(~inside):
        # the full test counts points within round-off of ∂A as inside; _swept raises for the others
        _swept(env, P[i], arrays)


def _swept(env: Environment, point, arrays: _Arrays):
    """(x, y, VP's vertices, their labels, first_v, last_v) of the sweep about ``point`` (see ``sweep``)."""
    try:
        x, y = point
        x, y = float(x), float(y)
    except (TypeError, ValueError):
        raise InvalidInput(f"point {point!r} is not an (x, y) pair") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidInput(f"point ({x!r}, {y!r}) has a non-finite coordinate")
    if not in_closed_domain(x, y, arrays.vertices, arrays.nxt, arrays.tol):
        raise InvalidInput(f"point ({x!r}, {y!r}) is outside the environment {env.name!r}")
    try:
        pts, labels, first_v, last_v = sweep(x, y, arrays.vertices, arrays.nxt, arrays.prv, arrays.tol)
    except ZeroDivisionError:
        # a point an ulp from a vertex, along a wall: translated to it, the two vertices round to one
        pts = ()
    if len(pts) < 3:
        pts, labels, first_v, last_v = _swept_beside(env, x, y, arrays)
    return x, y, pts, labels, first_v, last_v


def resolves(env: Environment, point) -> bool:
    """Whether the sweep about ``point`` (a point of A) finds a polygon there, without the fallback
    of :func:`_swept_beside`: a point of ∂A that resolves is on ∂A as the sweep sees it.

    Examples
    --------
    >>> resolves(Environment([(0, 0), (1, 0), (1, 1), (0, 1)]), (0.5, 0.0))
    True
    """
    arrays = _arrays(env)
    x, y = float(point[0]), float(point[1])
    if not (math.isfinite(x) and math.isfinite(y)) or not in_closed_domain(
        x, y, arrays.vertices, arrays.nxt, arrays.tol
    ):
        return False
    return len(sweep(x, y, arrays.vertices, arrays.nxt, arrays.prv, arrays.tol)[0]) >= 3


_BESIDE = tuple((math.cos(k * math.pi / 4.0), math.sin(k * math.pi / 4.0)) for k in range(8))


def _swept_beside(env: Environment, x: float, y: float, arrays: _Arrays):
    """The sweep about a point of A a hair beside (x, y), which counts as on ∂A but sees nothing.

    A point within round-off of a reflex vertex of ∂A (a robot a few ulps below a door jamb)
    passes the on-boundary test while the sweep from it finds no sector; a point an ulp from a
    vertex along a wall makes the sweep divide by a zero-length edge.  Its visibility is
    the limit of its neighbours' on its own side of the walls: the sweep is taken about the
    point moved 2, 20 or 200 times the on-boundary tolerance straight away from the nearest
    point of ∂A (into A), or failing that in one of eight directions, the first that lies
    inside A and sees a polygon (the difference is below any length the laws resolve).
    """
    near = shapely.ops.nearest_points(env.polygon.boundary, shapely.Point(x, y))[0]
    away = np.array([x - near.x, y - near.y])
    size = math.hypot(*away)
    first = (
        []
        if size == 0.0
        else [tuple(away / size * (1.0 if shapely.contains_xy(env.polygon, x, y) else -1.0))]
    )
    for scale in (2.0, 20.0, 200.0):
        for dx, dy in first + list(_BESIDE):
            qx, qy = x + scale * arrays.tol * dx, y + scale * arrays.tol * dy
            if not shapely.contains_xy(env.polygon, qx, qy):
                continue
            try:
                pts, labels, first_v, last_v = sweep(
                    qx, qy, arrays.vertices, arrays.nxt, arrays.prv, arrays.tol
                )
            except ZeroDivisionError:
                continue
            if len(pts) >= 3:
                return pts, labels, first_v, last_v
    raise InvalidInput(f"visibility of point ({x!r}, {y!r}) is degenerate in {env.name!r}")


_RING_OFFSETS = (np.array([0, 0], dtype=np.int64), np.array([0, 1], dtype=np.int64))


def _polygon(vertices: np.ndarray) -> shapely.Polygon:
    """A shapely polygon from an open ring; the ragged-array route is the cheapest shapely offers."""
    closed = np.concatenate([vertices, vertices[:1]])
    offsets = (np.array([0, len(closed)], dtype=np.int64), _RING_OFFSETS[1])
    return shapely.from_ragged_array(shapely.GeometryType.POLYGON, closed, offsets)[0]


def visibility_polygon(env: Environment, point) -> shapely.Polygon:
    """VP (eq. 3): the points of A visible from ``point``, as a shapely polygon.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> visibility_polygon(env, (2.0, 0.5)).area  # on an edge
    2.25
    """
    _x, _y, pts, _labels, _f, _l = _swept(env, point, _arrays(env))
    return _polygon(pts)


def frontiers(env: Environment, point) -> tuple[Frontier, ...]:
    """The frontier segments ∂VP \\ ∂A of ``point``'s visibility polygon (eq. 16).

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> f, = frontiers(env, (1.5, 0.5))
    >>> f.reflex.tolist(), f.a.tolist(), f.b.tolist()
    ([1.0, 1.0], [1.0, 1.0], [0.0, 2.0])
    """
    return visibility(env, point).frontiers


def visibility_disc(env: Environment, point, radius, vis: Visibility | None = None) -> ArcRegion:
    """The visibility disc C = VP ∩ B(point, radius) (Def. 2, eq. 4), exact.

    Parameters
    ----------
    env : Environment
    point : array_like, shape (2,)
    radius : float
        Sensing radius r > 0; ``math.inf`` for an unlimited sensor (Lu et al. 2011).
    vis : Visibility, optional
        A precomputed ``visibility(env, point)``.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> disc = visibility_disc(env, (2, 2), 1.0)
    >>> disc.area == math.pi, disc.arcs.tolist()
    (True, [[-3.141592653589793, 3.141592653589793]])
    >>> round(visibility_disc(env, (0, 0), 1.0).area / math.pi, 12)  # a corner keeps a quarter
    0.25
    """
    r = float(radius)
    if not r > 0:
        raise InvalidRobots(f"sensing radius must be positive, got {radius!r}")
    if vis is None:
        # the polygon need only be exact in the disc: range-limited in large environments
        vis = visibilities(env, [point], [r])[0]
    return star_disc(vis, r)
