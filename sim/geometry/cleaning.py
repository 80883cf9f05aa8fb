"""Checking and cleaning the rings of a domain A: what :class:`~sim.geometry.Environment` accepts.

A is accepted exactly when shapely calls the polygon valid (``shapely.is_valid``,
the OGC rules): the rings are simple, holes lie inside the outer ring and
outside each other, and rings may touch each other at single points as long
as the interior stays connected.  Floor plans are full of such points, where
two walls meet at a corner.  Before the check each ring is cleaned:

* repeated consecutive vertices (and a closing vertex) are dropped, and so is a vertex closer to
  the one before it than :data:`~sim.geometry.constants.ON_BOUNDARY` of the map's scale (a jog of an
  ulp where two walls nearly line up): the visibility sweep cannot tell such vertices apart, and
  translated to a query point they round to one;
* straight vertices (the ring goes straight on through them, exactly) are dropped;
* where a vertex of one ring lies inside an edge of another ring (a touching
  point), that edge is split there, so that every touching point is a vertex
  of every ring through it.  Visibility then sees each such *pinch* as a
  vertex shared by two or more rings (see :mod:`sim.geometry.visibility`).

Otherwise the point set A is never changed.  Decisions that must be exact (a vertex on
an edge, a straight vertex) use exact orientation tests: a floating-point
filter with a :class:`fractions.Fraction` fallback.

Examples
--------
>>> import numpy as np
>>> ring, n = drop_straight(np.array([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (2.0, 1.0)]))
>>> ring.tolist(), n
([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]], 1)
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import shapely

from sim.errors import InvalidEnvironment

__all__ = [
    "Cleaning",
    "clean_ring",
    "drop_straight",
    "explain_invalid",
    "merge_close",
    "orientation",
    "split_at_touches",
]

# Relative rounding of a 2x2 determinant of float differences is below 3.4e-16 (Shewchuk's
# ccwerrboundA); a value within this much larger margin of 0 is recomputed exactly.
_FILTER = 1e-14


@dataclass(frozen=True)
class Cleaning:
    """What cleaning changed in the input rings; the domain A, as a point set, is unchanged.

    Attributes
    ----------
    repeated : int
        Repeated consecutive vertices dropped (a closing vertex equal to the first is not counted).
    straight : int
        Straight (collinear) vertices dropped.
    split : int
        Vertices inserted into an edge at a point where another ring touches it.
    pinches : int
        Points where two or more rings meet (after splitting, each is a vertex of every ring through it).

    Examples
    --------
    >>> Cleaning(repeated=2, pinches=1).summary()
    'dropped 2 repeated vertices; rings touch at 1 point'
    >>> Cleaning().summary()
    'clean'
    """

    repeated: int = 0
    straight: int = 0
    split: int = 0
    pinches: int = 0

    def __bool__(self) -> bool:
        return bool(self.repeated or self.straight or self.split or self.pinches)

    def summary(self) -> str:
        """One line for listings and import reports."""
        parts = []
        if self.repeated:
            parts.append(f"dropped {self.repeated} repeated vertices")
        if self.straight:
            parts.append(f"dropped {self.straight} collinear vertices")
        if self.pinches:
            where = "point" if self.pinches == 1 else "points"
            split = f" (split {self.split} edges there)" if self.split else ""
            parts.append(f"rings touch at {self.pinches} {where}{split}")
        return "; ".join(parts) if parts else "clean"


def orientation(a, b, c) -> int:
    """Exact sign of the cross product (b − a) × (c − a) of float points: +1 left turn, −1 right, 0 collinear.

    Examples
    --------
    >>> orientation((0.0, 0.0), (1.0, 0.0), (0.5, 1e-300)), orientation((0.1, 0.2), (0.3, 0.6), (0.2, 0.4))
    (1, 0)
    """
    p1 = (b[0] - a[0]) * (c[1] - a[1])
    p2 = (b[1] - a[1]) * (c[0] - a[0])
    v = p1 - p2
    if abs(v) > _FILTER * (abs(p1) + abs(p2)):
        return 1 if v > 0 else -1
    ax, ay = Fraction(float(a[0])), Fraction(float(a[1]))
    e = (Fraction(float(b[0])) - ax) * (Fraction(float(c[1])) - ay) - (Fraction(float(b[1])) - ay) * (
        Fraction(float(c[0])) - ax
    )
    return (e > 0) - (e < 0)


def clean_ring(coords, where: str) -> tuple[np.ndarray, int]:
    """``coords`` as a float (k, 2) array without closing or repeated vertices, and how many were repeated."""
    if not isinstance(coords, (list, tuple, np.ndarray)):
        raise InvalidEnvironment(f"{where}: expected a list of [x, y] pairs, got {type(coords).__name__}")
    for k, v in enumerate(coords):
        if not isinstance(v, (list, tuple, np.ndarray)) or any(
            isinstance(c, (str, bool, bytes)) or c is None for c in v
        ):
            raise InvalidEnvironment(f"{where}: vertex {k} coordinates are not numbers: {v!r}")
    try:
        ring = np.asarray(coords, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidEnvironment(f"{where}: coordinates are not numbers ({exc})") from None
    if ring.ndim != 2 or ring.shape[1] != 2:
        raise InvalidEnvironment(f"{where}: expected a list of [x, y] pairs, got shape {ring.shape}")
    bad = ~np.isfinite(ring).all(axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InvalidEnvironment(f"{where}: vertex {k} has a non-finite coordinate {ring[k].tolist()}")
    if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    n_in = len(ring)
    if len(ring):
        keep = np.any(ring != np.roll(ring, 1, axis=0), axis=1)
        keep[0] = True if len(ring) == 1 else keep[0]
        ring = ring[keep]
    distinct = len(np.unique(ring, axis=0))
    if distinct < 3:
        raise InvalidEnvironment(f"{where}: needs at least 3 distinct vertices, has {distinct}")
    return ring, n_in - len(ring)


def merge_close(ring: np.ndarray, tol: float) -> tuple[np.ndarray, int]:
    """Drop each vertex within ``tol`` of the last vertex kept (cyclically); (ring, how many dropped).

    Examples
    --------
    >>> ring = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.1, 1.0), (0.15 - 0.05, 1.0), (0.0, 1.0)])
    >>> merge_close(ring, 1e-14)[1]  # 0.09999999999999999 and 0.1 are one vertex
    1
    """
    keep = [0]
    for k in range(1, len(ring)):
        if np.hypot(*(ring[k] - ring[keep[-1]])) > tol:
            keep.append(k)
    while len(keep) > 1 and np.hypot(*(ring[keep[-1]] - ring[0])) <= tol:
        keep.pop()
    return ring[keep], len(ring) - len(keep)


def drop_straight(ring: np.ndarray) -> tuple[np.ndarray, int]:
    """Drop the vertices the ring goes straight on through (exactly collinear, not folding back)."""
    k = len(ring)
    with np.errstate(over="ignore", invalid="ignore"):
        return _drop_straight(ring, k)


def _drop_straight(ring, k):
    prv = np.roll(ring, 1, axis=0)
    nxt = np.roll(ring, -1, axis=0)
    u = ring - prv
    w = nxt - ring
    p1, p2 = u[:, 0] * w[:, 1], u[:, 1] * w[:, 0]
    maybe = np.abs(p1 - p2) <= _FILTER * (np.abs(p1) + np.abs(p2))
    straight = np.zeros(k, dtype=bool)
    for i in np.flatnonzero(maybe):
        if orientation(prv[i], ring[i], nxt[i]) == 0 and float(u[i] @ w[i]) > 0:
            straight[i] = True
    if straight.all():
        return ring, 0
    return ring[~straight], int(straight.sum())


def split_at_touches(rings: list[np.ndarray]) -> tuple[list[np.ndarray], int, int]:
    """Insert, into each edge, the vertices of other rings that lie inside it; (rings, splits, pinches).

    ``rings`` must form a valid polygon (checked by shapely before), so rings meet only at single
    points.  A pinch is a point that is a vertex of two or more rings afterwards.
    """
    if len(rings) < 2:
        return rings, 0, 0
    owner = np.concatenate([np.full(len(r), i) for i, r in enumerate(rings)])
    verts = np.concatenate(rings)
    starts = np.concatenate([r for r in rings])
    ends = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    tree = shapely.STRtree(shapely.linestrings(np.stack([starts, ends], axis=1)))
    hits_v, hits_e = tree.query(shapely.points(verts), predicate="intersects")
    inserts: dict[int, list] = {}
    for v, e in zip(hits_v.tolist(), hits_e.tolist(), strict=True):
        if owner[v] == owner[e]:
            continue
        p, a, b = verts[v], starts[e], ends[e]
        if np.array_equal(p, a) or np.array_equal(p, b) or orientation(a, b, p) != 0:
            continue
        inserts.setdefault(e, []).append(p)
    out, base, n_split = [], 0, 0
    for r in rings:
        pieces = []
        for k in range(len(r)):
            pieces.append(r[k : k + 1])
            extra = inserts.get(base + k)
            if extra:
                d = r[(k + 1) % len(r)] - r[k]
                pts = np.unique(np.array(extra), axis=0)
                pts = pts[np.argsort((pts - r[k]) @ d)]
                pieces.append(pts)
                n_split += len(pts)
        out.append(np.concatenate(pieces))
        base += len(r)
    keys = [{(float(x), float(y)) for x, y in r} for r in out]
    seen: dict = {}
    for ks in keys:
        for key in ks:
            seen[key] = seen.get(key, 0) + 1
    return out, n_split, sum(1 for c in seen.values() if c > 1)


_PLAIN = {
    "hole lies outside shell": "a hole is not inside the outer ring",
    "holes are nested": "a hole lies inside another hole",
    "interior is disconnected": "the rings cut A into pieces (a domain is one connected polygon)",
    "self-intersection": "rings cross, overlap or share a segment",
    "ring self-intersection": "a ring touches itself",
    "invalid coordinate": "a coordinate is not a number",
    "too few points": "a ring has too few points",
}


def explain_invalid(polygon, rings: list[np.ndarray], where: str, names=None) -> InvalidEnvironment:
    """A one-line error for an invalid polygon: what is wrong, shapely's reason, and the rings and vertices there.

    ``names`` names the rings (default: outer ring, hole 0, hole 1, ...).

    Examples
    --------
    >>> from shapely.geometry import Polygon
    >>> sq = np.array([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)])
    >>> hole = np.array([(5.0, 5.0), (5.0, 6.0), (6.0, 6.0)])
    >>> print(explain_invalid(Polygon(sq, [hole]), [sq, hole], "env"))
    env: not a valid polygon: a hole is not inside the outer ring (shapely: Hole lies outside shell) at [5.0, 5.0] (hole 0 vertex 0)
    """
    if names is None:
        names = ["outer ring"] + [f"hole {i}" for i in range(len(rings) - 1)]
    reason = shapely.is_valid_reason(polygon)
    m = re.match(r"\s*([^\[]*?)\s*\[\s*([-+0-9.eE]+)\s+([-+0-9.eE]+)\s*\]", reason)
    head = m.group(1) if m else reason
    plain = _PLAIN.get(head.lower(), head)
    places = []
    if m:
        pt = np.array([float(m.group(2)), float(m.group(3))])
        scale = max(1.0, float(np.abs(np.concatenate(rings)).max()))
        for name, r in zip(names, rings, strict=True):
            d = np.hypot(*(r - pt).T)
            k = int(np.argmin(d))
            if d[k] <= 1e-9 * scale:
                places.append(f"{name} vertex {k}")
                continue
            a, b = r, np.roll(r, -1, axis=0)
            ab = b - a
            t = np.clip(((pt - a) * ab).sum(1) / (ab**2).sum(1), 0.0, 1.0)
            dist = np.hypot(*(a + t[:, None] * ab - pt).T)
            e = int(np.argmin(dist))
            if dist[e] <= 1e-9 * scale:
                places.append(f"{name} edge {e}")
        at = f" at {pt.tolist()}" + (f" ({', '.join(places)})" if places else "")
    else:
        at = ""
    return InvalidEnvironment(f"{where}: not a valid polygon: {plain} (shapely: {head}){at}")
