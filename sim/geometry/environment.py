"""The domain A: a simple polygon, optionally with polygonal holes (obstacles).

The paper (Section 2) takes A to be a compact, connected set bounded by a
simple polygon.  Holes go beyond the paper: every formula of Sections 2-3 holds
unchanged when ∂A also contains hole boundaries, because the derivation only
uses that ∂A does not move and that frontiers start at reflex vertices.

Orientation convention, used everywhere below: the outer ring is
counter-clockwise and every hole ring is clockwise, so the interior of A is
always on the *left* of each directed edge.  A vertex is reflex (interior angle
greater than 180°) exactly when the boundary turns right there.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from sim.errors import InvalidEnvironment, InvalidInput
from sim.geometry.arcs import signed_area, vertex_turns
from sim.geometry.cleaning import (
    Cleaning,
    clean_ring,
    drop_straight,
    explain_invalid,
    merge_close,
    split_at_touches,
)
from sim.geometry.constants import ON_BOUNDARY
from sim.io import file_problem

__all__ = ["FARTHEST", "Cleaning", "Environment", "InvalidEnvironment"]


def _segments_cross(p1, p2, q1, q2) -> bool:
    """Closed segments [p1, p2] and [q1, q2] share a point (orientation tests)."""

    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return int(v > 0) - int(v < 0)

    def on_segment(a, b, c):
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    if o1 != o2 and o3 != o4 and o1 * o2 <= 0 and o3 * o4 <= 0:
        return True
    return (
        (o1 == 0 and on_segment(p1, p2, q1))
        or (o2 == 0 and on_segment(p1, p2, q2))
        or (o3 == 0 and on_segment(q1, q2, p1))
        or (o4 == 0 and on_segment(q1, q2, p2))
    )


def _check_simple(ring: np.ndarray, where: str) -> None:
    """Raise if two edges of ``ring`` meet anywhere except at their shared vertex."""
    k = len(ring)
    a = ring
    b = np.roll(ring, -1, axis=0)
    # A bounding-box prefilter keeps this O(k^2) check fast for a few hundred vertices.
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    overlap = (lo[:, None, 0] <= hi[None, :, 0]) & (lo[None, :, 0] <= hi[:, None, 0])
    overlap &= (lo[:, None, 1] <= hi[None, :, 1]) & (lo[None, :, 1] <= hi[:, None, 1])
    for i, j in zip(*np.nonzero(np.triu(overlap, 1)), strict=True):
        adjacent = j == i + 1 or (i == 0 and j == k - 1)
        if adjacent:
            # Neighbouring edges share one vertex; they are bad only if they fold back.
            shared = b[i] if j == i + 1 else a[i]
            u = a[i] - shared if j == i + 1 else b[i] - shared
            v = b[j] - shared if j == i + 1 else a[j] - shared
            if u[0] * v[1] - u[1] * v[0] == 0 and np.dot(u, v) > 0:
                raise InvalidEnvironment(
                    f"{where}: edges {i} and {j} fold back on each other at {shared.tolist()}"
                )
            continue
        if _segments_cross(a[i], b[i], a[j], b[j]):
            raise InvalidEnvironment(
                f"{where}: self-intersection between edge {i} {a[i].tolist()}->{b[i].tolist()} "
                f"and edge {j} {a[j].tolist()}->{b[j].tolist()}"
            )


FARTHEST = 1e7
"""How many times its own extent a ring may lie from (0, 0).  Double precision then still
resolves it to about 1e-9 of its extent: H of a swarm in an L-shaped room 2 across moves by
5e-10 (of |A|) at 1.5e7 extents out, against 0.44 at 1.5e9, where the predicates break."""


def _check_resolved(ring: np.ndarray, where: str) -> None:
    """Refuse a ring too small for its distance from (0, 0): its geometry would be round-off."""
    extent = float(np.ptp(ring, axis=0).max())
    far = float(np.abs(ring).max())
    if far > FARTHEST * extent:
        raise InvalidEnvironment(
            f"{where}: {extent:g} across but {far:g} from (0, 0), more than {FARTHEST:g} "
            "times its size, too far for double precision to resolve it; translate it nearer (0, 0)"
        )


def _merge_distance(ring: np.ndarray) -> float:
    """How close two vertices of a map with this outer ring may be before they are one: ON_BOUNDARY of
    its scale, max |coordinate| + extent."""
    return ON_BOUNDARY * (float(np.abs(ring).max()) + float(np.ptp(ring, axis=0).max()))


def _ring(coords, env_name: str, ring_name: str, merge: float | None = None) -> tuple[np.ndarray, int, int]:
    """One ring, cleaned and checked: (ring, repeated vertices dropped, straight vertices dropped).

    Vertices within ``merge`` of each other count as repeated (default: ON_BOUNDARY of the ring's
    own scale, max |coordinate| + extent, which is the map's for the outer ring).
    """
    where = f"{env_name}: {ring_name}"
    ring, repeated = clean_ring(coords, where)
    ring, close = merge_close(ring, _merge_distance(ring) if merge is None else merge)
    repeated += close
    if len(ring) < 3:
        raise InvalidEnvironment(f"{where}: needs at least 3 distinct vertices, has {len(ring)}")
    centred = ring - ring.mean(axis=0)
    if np.linalg.matrix_rank(centred) < 2:
        raise InvalidEnvironment(f"{where}: has zero area (all vertices collinear)")
    _check_resolved(ring, where)
    ring, straight = drop_straight(ring)
    alone = Polygon(ring)
    if not shapely.is_valid(alone):
        # the pairwise edge test names the two edges; shapely's reason covers anything it misses
        _check_simple(ring, where)
        raise explain_invalid(alone, [ring], env_name, names=[ring_name])
    if signed_area(ring) == 0:
        raise InvalidEnvironment(f"{where}: has zero area")
    return ring, repeated, straight


@dataclass(frozen=True, eq=False)
class Environment:
    """The environment A: an outer ring and optional holes.

    Parameters
    ----------
    outer : array_like, shape (k, 2)
        The outer boundary, in either orientation, closed or open.
    holes : sequence of array_like
        Obstacles inside the outer ring, with disjoint interiors.  A hole may touch the
        outer ring or another hole at single points (where walls meet at a corner), as
        long as A stays one connected polygon: whatever ``shapely.is_valid`` accepts.
    name : str, optional
        A label used in messages and file names.
    units : str, optional
        The length unit of the coordinates ("m", "mm", or free text); ``None`` if unstated.
        Nothing depends on it: it is carried to files, listings and plots.

    Attributes
    ----------
    cleaning : Cleaning
        What was cleaned from the input (repeated and collinear vertices dropped, edges
        split where rings touch); the point set A is the one given.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)])
    >>> env.area
    3.0
    >>> env.reflex_vertices.tolist()
    [[1.0, 1.0]]
    >>> env.contains((0.5, 0.5)), env.contains((1.0, 1.5))
    (True, False)

    A hole touching the outer ring at an edge's midpoint, with a repeated vertex:

    >>> env = Environment([(0, 0), (4, 0), (4, 4), (4, 4), (0, 4)], [[(2, 0), (3, 1), (1, 1)]], units="m")
    >>> env.cleaning.summary(), len(env.outer), env.units
    ('dropped 1 repeated vertices; rings touch at 1 point (split 1 edges there)', 5, 'm')
    """

    outer: np.ndarray
    holes: tuple = ()
    name: str = "environment"
    units: str | None = None
    polygon: Polygon = field(init=False, repr=False)
    cleaning: Cleaning = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        where = self.name
        if self.units is not None and (not isinstance(self.units, str) or not self.units.strip()):
            raise InvalidEnvironment(f"{where}: units must be a non-empty string, got {self.units!r}")
        outer, repeated, straight = _ring(self.outer, where, "outer ring")
        # the outer ring holds every hole: its scale is the map's (the sweep's, see ON_BOUNDARY)
        merge = _merge_distance(outer)
        given = [outer]  # as given (before orienting), so that messages count vertices as the input does
        if signed_area(outer) < 0:
            outer = outer[::-1].copy()
        holes = []
        for h, hole in enumerate(self.holes):
            ring, rep, st = _ring(hole, where, f"hole {h}", merge)
            repeated += rep
            straight += st
            given.append(ring)
            if signed_area(ring) > 0:
                ring = ring[::-1].copy()
            holes.append(ring)
        polygon = Polygon(outer, holes)
        if holes and not shapely.is_valid(polygon):
            raise explain_invalid(polygon, given, where)
        rings, split, pinches = split_at_touches([outer, *holes])
        outer, holes = rings[0], rings[1:]
        if split:
            polygon = Polygon(outer, holes)
        if not math.isfinite(polygon.area):
            raise InvalidEnvironment(f"{where}: coordinates too large, the area overflows")
        for arr in [outer, *holes]:
            arr.setflags(write=False)
        object.__setattr__(self, "outer", outer)
        object.__setattr__(self, "holes", tuple(holes))
        object.__setattr__(self, "polygon", polygon)
        object.__setattr__(self, "cleaning", Cleaning(repeated, straight, split, pinches))
        shapely.prepare(polygon)

    # -- derived geometry ---------------------------------------------------

    @cached_property
    def rings(self) -> tuple[np.ndarray, ...]:
        """The outer ring followed by the holes, each oriented with A on the left."""
        return (self.outer, *self.holes)

    @cached_property
    def area(self) -> float:
        """|A|, exact for the polygon (shoelace formula)."""
        return signed_area(self.outer) + sum(signed_area(h) for h in self.holes)

    @cached_property
    def edges(self) -> np.ndarray:
        """All boundary edges as an (m, 2, 2) array ``[[ax, ay], [bx, by]]``, A on the left."""
        return _frozen(np.concatenate([np.stack([r, np.roll(r, -1, axis=0)], axis=1) for r in self.rings]))

    @cached_property
    def vertices(self) -> np.ndarray:
        """All boundary vertices, ring after ring, as an (m, 2) array."""
        return _frozen(np.concatenate(self.rings))

    @cached_property
    def reflex_vertices(self) -> np.ndarray:
        """Vertices with interior angle greater than 180° (the boundary turns right)."""
        out = [r[vertex_turns(r) < 0] for r in self.rings]
        return _frozen(np.concatenate(out) if out else np.empty((0, 2)))

    @cached_property
    def diameter(self) -> float:
        """Diameter of A (and of its convex hull): the largest vertex-to-vertex distance."""
        v = self.outer
        if len(v) > 512:
            # the farthest pair are hull vertices; the hull keeps the input coordinates bit for bit
            v = np.asarray(self.polygon.convex_hull.exterior.coords)[:-1]
        d = v[:, None, :] - v[None, :, :]
        return float(np.sqrt((d**2).sum(-1)).max())

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)``."""
        return tuple(float(b) for b in self.polygon.bounds)

    def contains(self, point) -> bool:
        """Whether ``point`` lies in the closed set A (boundary included)."""
        x, y = _as_point(point)
        return bool(shapely.intersects_xy(self.polygon, x, y))

    def boundary_distance(self, point) -> float:
        """Euclidean distance from ``point`` to ∂A (zero on the boundary).

        Examples
        --------
        >>> Environment([(0, 0), (4, 0), (4, 4), (0, 4)]).boundary_distance((1, 2))
        1.0
        """
        x, y = _as_point(point)
        e = self.edges
        a, b = e[:, 0], e[:, 1]
        ab = b - a
        ax, ay = x - a[:, 0], y - a[:, 1]
        t = (ax * ab[:, 0] + ay * ab[:, 1]) / (ab**2).sum(1)
        # beside an edge, the distance to its line from the cross product: 0 for a point on an
        # axis-parallel wall, where the foot a + t·ab would be rounded off the point
        beside = np.abs(ax * ab[:, 1] - ay * ab[:, 0]) / np.hypot(ab[:, 0], ab[:, 1])
        ends = np.minimum(np.hypot(ax, ay), np.hypot(x - b[:, 0], y - b[:, 1]))
        return float(np.where((t > 0.0) & (t < 1.0), beside, ends).min())

    def check_inside(self, point, what: str = "point") -> tuple[float, float]:
        """Return ``point`` as floats, or raise :class:`~sim.errors.InvalidInput` naming it if it is not in A."""
        x, y = _as_point(point, what)
        if not self.contains((x, y)):
            raise InvalidInput(f"{what} ({x!r}, {y!r}) is outside the environment {self.name!r}")
        return x, y

    # -- input / output -------------------------------------------------------

    @classmethod
    def from_file(cls, path) -> Environment:
        """Read an environment from JSON, GeoJSON or WKT.

        JSON: ``{"name": ..., "outer": [[x, y], ...], "holes": [[[x, y], ...], ...]}``, with
        optional ``units`` (a string), ``description`` and ``source``.
        GeoJSON: a ``Polygon`` geometry, or a ``Feature`` holding one, or a ``FeatureCollection`` or
        ``MultiPolygon`` of exactly one polygon (as web editors export a single outline); a
        position's elevation, if any, is dropped.
        WKT: ``POLYGON ((...), (...))`` in a ``.wkt`` file.

        Examples
        --------
        >>> import json, tempfile, pathlib
        >>> p = pathlib.Path(tempfile.mkdtemp()) / "square.json"
        >>> _ = p.write_text(json.dumps({"name": "sq", "outer": [[0, 0], [1, 0], [1, 1], [0, 1]]}))
        >>> Environment.from_file(p).area
        1.0
        """
        path = Path(path)
        problem = file_problem(path)
        if problem:
            raise InvalidEnvironment(f"{path}: cannot read environment file ({problem})")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidEnvironment(f"{path}: cannot read environment file ({exc})") from None
        stripped = text.lstrip()
        head = stripped.split("(", 1)[0].strip().upper()
        if head in {"MULTIPOLYGON", "POINT", "LINESTRING", "GEOMETRYCOLLECTION", "MULTILINESTRING"}:
            raise InvalidEnvironment(f"{path}: WKT type {head} is not a POLYGON{_ONE_POLYGON}")
        if stripped[:7].upper() == "POLYGON":
            try:
                geom = shapely.from_wkt(text)
            except Exception as exc:  # shapely raises its own GEOSException
                raise InvalidEnvironment(f"{path}: not valid WKT ({exc})") from None
            geom = shapely.force_2d(geom)  # POLYGON Z: the plan is the (x, y) of its vertices
            outer = list(geom.exterior.coords)
            holes = [list(r.coords) for r in geom.interiors]
            return cls._checked(outer, holes, path.stem, path)
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InvalidEnvironment(f"{path}: not valid JSON or WKT ({exc})") from None
        except RecursionError:
            raise InvalidEnvironment(f"{path}: JSON nested too deeply to read") from None
        if not isinstance(data, dict):
            raise InvalidEnvironment(f"{path}: expected a JSON object")
        if "type" in data:
            rings = _geojson_rings(data, path)
            return cls._checked(rings[0], rings[1:], path.stem, path)
        unknown = set(data) - {"name", "outer", "holes", "units", "description", "source"}
        if unknown:
            raise InvalidEnvironment(f"{path}: unknown key(s) {sorted(unknown)}")
        if "outer" not in data:
            raise InvalidEnvironment(f"{path}: missing key 'outer'")
        holes = data["holes"] if "holes" in data else []
        if not isinstance(holes, list):
            raise InvalidEnvironment(f"{path}: 'holes' must be a list of rings, got {type(holes).__name__}")
        name = data["name"] if "name" in data else path.stem
        units = data["units"] if "units" in data else None
        if units is not None and (not isinstance(units, str) or not units.strip()):
            raise InvalidEnvironment(f"{path}: 'units' must be a non-empty string, got {units!r}")
        return cls._checked(data["outer"], holes, str(name), path, units)

    @classmethod
    def _checked(cls, outer, holes, name, path, units=None) -> Environment:
        try:
            return cls(outer, tuple(holes), name=name, units=units)
        except InvalidEnvironment as exc:
            raise InvalidEnvironment(f"{path}: {exc}") from None
        except (OverflowError, TypeError, ValueError) as exc:  # e.g. a 400-digit integer coordinate
            raise InvalidEnvironment(
                f"{path}: the rings must be lists of finite (x, y) numbers ({type(exc).__name__}: {exc})"
            ) from None

    def to_json(self) -> dict:
        """The JSON form read by :meth:`from_file` (``units`` only when stated)."""
        out = {"name": self.name, "outer": self.outer.tolist(), "holes": [h.tolist() for h in self.holes]}
        if self.units is not None:
            out["units"] = self.units
        return out


_ONE_POLYGON = " (a domain is one connected polygon; split it into separate environments)"


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _as_point(point, what: str = "point") -> tuple[float, float]:
    try:
        x, y = (float(c) for c in point)
    except (TypeError, ValueError):
        raise InvalidInput(f"{what} {point!r} is not an (x, y) pair") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidInput(f"{what} ({x!r}, {y!r}) has a non-finite coordinate")
    return x, y


def _geojson_rings(data: dict, path: Path) -> list:
    """The rings of a GeoJSON object that holds exactly one polygon, positions cut to (x, y)."""
    if data.get("type") == "FeatureCollection":
        data = _only(data.get("features"), "FeatureCollection", "features, not one polygon", path)
        data = data if isinstance(data, dict) else {}
    if data.get("type") == "Feature":
        data = data.get("geometry")
        if not isinstance(data, dict) or data.get("type") not in ("Polygon", "MultiPolygon"):
            raise InvalidEnvironment(f"{path}: GeoJSON Feature has no Polygon geometry")
    if data.get("type") == "MultiPolygon":
        data = {
            "type": "Polygon",
            "coordinates": _only(data.get("coordinates"), "MultiPolygon", "polygons, not one", path),
        }
    if data.get("type") != "Polygon":
        raise InvalidEnvironment(f"{path}: GeoJSON type {data.get('type')!r} is not a Polygon{_ONE_POLYGON}")
    rings = data.get("coordinates")
    if not isinstance(rings, list) or not rings:
        raise InvalidEnvironment(f"{path}: GeoJSON Polygon has no 'coordinates'")
    # a GeoJSON position is [x, y] or [x, y, elevation]: the plan is its (x, y)
    return [
        [p[:2] if isinstance(p, list) and len(p) == 3 else p for p in r] if isinstance(r, list) else r
        for r in rings
    ]


def _only(items, container: str, what: str, path: Path):
    """The one item of a GeoJSON ``container``'s list, or an error counting them."""
    if not isinstance(items, list) or len(items) != 1:
        n = len(items) if isinstance(items, list) else 0
        raise InvalidEnvironment(f"{path}: GeoJSON {container} holds {n} {what}{_ONE_POLYGON}")
    return items[0]
