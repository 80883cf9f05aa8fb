"""What every floor-plan reader shares: the options, the result, and turning rings into one domain.

A reader turns a file into closed rings in world coordinates (``plan.py`` does not care how).
:func:`region_of_rings` makes the free region from them by the even-odd rule (a point is free
when it is inside an odd number of rings: the building outline, minus the walls and pillars drawn
inside it), and :func:`choose_component` keeps one connected piece of it: the one holding the
seed point, or the largest.  :class:`Plan` is the result: the :class:`~sim.geometry.Environment`
and a description of where it came from, written out as an environment file.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from sim.errors import InvalidEnvironment
from sim.geometry import Environment
from sim.io import jsonable

__all__ = [
    "DEFAULT_OPTIONS",
    "Plan",
    "PlanOptions",
    "choose_component",
    "default_name",
    "environment_of",
    "region_of_rings",
    "snap_chains",
]


@dataclass(frozen=True)
class PlanOptions:
    """Options of :func:`sim.experiments.floorplans.import_plan`.

    Attributes
    ----------
    tolerance : float or None
        How far the traced boundary may stray from the drawing.  Occupancy maps: in map pixels
        (default 1 pixel), the Douglas-Peucker tolerance of the traced pixel boundary.  DXF and
        SVG: in drawing units (default 1e-3 of the drawing's bounding-box diagonal), the error of
        the chords that replace curves and bulges, and the gap below which line ends are joined.
    seed : (float, float) or None
        A point of the wanted free region, in world coordinates; ``None`` keeps the largest.
    layers : tuple of str
        DXF only: the layers to read (default all).
    scale : float
        World units per drawing unit (DXF and SVG; occupancy maps have their resolution).
    units : str or None
        The world length unit written to the file; default: the file's own (ROS maps: "m",
        DXF: $INSUNITS), else none.
    name : str or None
        The environment's name; default the file's stem.
    min_hole : float
        Occupancy maps: obstacles smaller than this many square pixels are dropped (speckle).
    """

    tolerance: float | None = None
    seed: tuple | None = None
    layers: tuple = ()
    scale: float = 1.0
    units: str | None = None
    name: str | None = None
    min_hole: float = 0.0

    def __post_init__(self):
        if self.tolerance is not None and not (math.isfinite(self.tolerance) and self.tolerance > 0):
            raise InvalidEnvironment(f"tolerance must be a positive number, got {self.tolerance!r}")
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise InvalidEnvironment(f"scale must be a positive number, got {self.scale!r}")
        if not (math.isfinite(self.min_hole) and self.min_hole >= 0):
            raise InvalidEnvironment(f"min_hole must be a non-negative number, got {self.min_hole!r}")
        if self.seed is not None:
            seed = tuple(float(c) for c in self.seed)
            if len(seed) != 2 or not all(math.isfinite(c) for c in seed):
                raise InvalidEnvironment(f"seed must be a finite (x, y) pair, got {self.seed!r}")
            object.__setattr__(self, "seed", seed)
        object.__setattr__(self, "layers", tuple(self.layers))


DEFAULT_OPTIONS = PlanOptions()
"""The defaults: the largest region, default tolerances, scale 1, the file's own units."""


@dataclass(frozen=True, eq=False)
class Plan:
    """An imported floor plan: the environment and a description of its source and options."""

    env: Environment
    source: dict = field(default_factory=dict)
    description: str = ""

    def to_json(self) -> dict:
        """The environment file: what :meth:`Environment.from_file` reads, plus ``description`` and ``source``."""
        out = self.env.to_json()
        out["description"] = self.description
        out["source"] = jsonable(self.source)
        return out


def region_of_rings(rings, where) -> shapely.Geometry:
    """The even-odd region of closed rings (each an (k, 2) array in world coordinates)."""
    polys = []
    for ring in rings:
        poly = shapely.make_valid(Polygon(ring))
        poly = shapely.union_all([g for g in shapely.get_parts(poly) if g.geom_type == "Polygon"])
        if not poly.is_empty and poly.area > 0:
            polys.append(poly)
    if not polys:
        raise InvalidEnvironment(f"{where}: no closed outline with an area")
    # largest first keeps the running symmetric difference small
    polys.sort(key=lambda p: -p.area)
    return functools.reduce(shapely.symmetric_difference, polys)


def choose_component(region, seed, where, what="free region") -> Polygon:
    """The polygon of ``region`` holding ``seed`` (its closure), or the largest when ``seed`` is None."""
    parts = [g for g in shapely.get_parts(region) if g.geom_type == "Polygon" and g.area > 0]
    if not parts:
        raise InvalidEnvironment(f"{where}: the {what} is empty")
    if seed is None:
        return max(parts, key=lambda g: g.area)
    pt = shapely.Point(seed)
    hits = [g for g in parts if g.covers(pt)]
    if not hits:
        near = min(parts, key=lambda g: g.distance(pt))
        raise InvalidEnvironment(
            f"{where}: no {what} contains the seed {list(seed)} "
            f"({len(parts)} components; the nearest is {near.distance(pt):.4g} away)"
        )
    return max(hits, key=lambda g: g.area)


def environment_of(poly: Polygon, name: str, units, where) -> Environment:
    """The Environment of a shapely polygon, an error naming ``where`` if it is not a usable domain."""
    try:
        return Environment(
            np.asarray(poly.exterior.coords), tuple(np.asarray(r.coords) for r in poly.interiors), name, units
        )
    except InvalidEnvironment as exc:
        raise InvalidEnvironment(f"{where}: {exc}") from None


def snap_chains(pieces, gap, where) -> list[np.ndarray]:
    """Join open polylines end to end into closed rings; ends closer than ``gap`` are one point.

    A piece whose own ends meet is a ring by itself.  Otherwise every end must meet exactly one
    end of another piece; the error names a dangling or branching end.

    Examples
    --------
    >>> sq = [[(0, 0), (1, 0)], [(1, 1), (1, 0)], [(1, 1), (0, 1), (0, 0)]]
    >>> [r.tolist() for r in snap_chains(sq, 1e-9, "plan")]
    [[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]]
    """
    rings, open_ = [], []
    for p in pieces:
        p = np.asarray(p, dtype=float)
        if len(p) < 2:
            continue
        if len(p) >= 3 and math.dist(p[0], p[-1]) <= gap:
            rings.append(p[:-1])
        else:
            open_.append(p)
    if not open_:
        return rings
    ends = np.array([[p[0], p[-1]] for p in open_]).reshape(-1, 2)
    tree = shapely.STRtree(shapely.points(ends))
    near_a, near_b = tree.query(shapely.points(ends), predicate="dwithin", distance=gap)
    mate: dict[int, list[int]] = {}
    for a, b in zip(near_a.tolist(), near_b.tolist(), strict=True):
        if a // 2 != b // 2:
            mate.setdefault(a, []).append(b)
    used = set()
    for start in range(len(open_)):
        if start in used:
            continue
        used.add(start)
        chain, end = [open_[start]], 2 * start + 1
        while True:
            nxt = mate.get(end, [])
            if len(nxt) != 1:
                x, y = ends[end]
                what = "meets no other end" if not nxt else f"meets {len(nxt)} other ends"
                raise InvalidEnvironment(f"{where}: open outline: the line end at ({x:.6g}, {y:.6g}) {what}")
            b = nxt[0]
            if b == 2 * start:
                break
            k = b // 2
            if k in used:
                x, y = ends[b]
                raise InvalidEnvironment(f"{where}: lines branch at ({x:.6g}, {y:.6g})")
            used.add(k)
            piece = open_[k] if b % 2 == 0 else open_[k][::-1]
            chain.append(piece[1:])
            end = 2 * k + 1 if b % 2 == 0 else 2 * k
        rings.append(np.concatenate(chain)[:-1])  # the last point closes onto the first
    return rings


def default_name(path, options: PlanOptions) -> str:
    """The environment's name: the option, else the file's stem."""
    return options.name if options.name else Path(path).stem
