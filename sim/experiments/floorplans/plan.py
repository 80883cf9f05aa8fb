"""What every floor-plan reader shares: the options, the result, and turning a drawing into one domain.

A DXF or SVG reader turns a file into lines in world coordinates: closed rings and open
polylines (``plan.py`` does not care how).  :func:`drawn_faces` nodes them where they cross or
touch, joins each line end that stops within the gap of another line to it, and returns the
faces of that network: the regions a flood fill reaches without crossing a drawn line.  The
free region is one face, :func:`choose_component`: the one holding the seed point, or the
largest.  So walls may be drawn as closed outlines inside a building outline, as pairs of lines
(double-line walls, with or without an outline), overlapping one another at T-junctions, or as
loose LINEs; lines that enclose nothing (a dimension line, a wall end left open) are ignored and
counted.  :class:`Plan` is the result: the :class:`~sim.geometry.Environment` and a description of
where it came from, written out as an environment file.

.. versionchanged:: 0.1.0
   The free region was the even-odd region of the rings, which took the walls themselves for the
   free region of a plan with double-line walls, freed the overlap of two walls, and refused lines
   that branch at T-junctions.
"""

from __future__ import annotations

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
    "drawn_faces",
    "environment_of",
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


def drawn_faces(rings, lines, gap: float, where) -> tuple[list[Polygon], int]:
    """(the faces of the drawing's lines, how many pieces of line, cut where lines cross, enclose nothing).

    ``rings`` are closed outlines and ``lines`` open polylines, each an (k, 2) array in world
    coordinates; an end of an open line within ``gap`` of another line (or of its own other end)
    is joined to the nearest point of it.

    Examples
    --------
    >>> room = np.array([(0, 0), (4, 0), (4, 3), (0, 3)], float)
    >>> wall = [np.array([(2, 0), (2, 2)], float)]  # a wall from the floor that stops short
    >>> faces, dangling = drawn_faces([room], wall, 1e-3, "plan")
    >>> [f.area for f in faces], dangling
    ([12.0], 1)
    """
    geoms = [shapely.LinearRing(r) for r in rings if len(r) >= 3]
    geoms += [shapely.LineString(p) for p in lines if len(p) >= 2]
    if not geoms:
        raise InvalidEnvironment(f"{where}: no closed outline with an area")
    geoms += _joins([p for p in lines if len(p) >= 2], geoms, gap)
    faces, _cuts, dangles, _invalid = shapely.polygonize_full(shapely.get_parts(shapely.union_all(geoms)))
    faces = [f for f in shapely.get_parts(faces) if f.area > 0]
    if not faces:
        raise InvalidEnvironment(f"{where}: no closed outline with an area")
    return faces, len(shapely.get_parts(dangles))


def _joins(lines, geoms, gap: float) -> list:
    """Short segments joining each end of an open line to the nearest other line within ``gap``."""
    if not lines or not gap > 0:
        return []
    tree = shapely.STRtree(geoms)
    first = len(geoms) - len(lines)  # the open lines are the last entries of ``geoms``
    out = []
    for k, line in enumerate(lines):
        for end, other in ((line[0], line[-1]), (line[-1], line[0])):
            pt = shapely.Point(end)
            best, target = gap, None
            for g in tree.query(pt, predicate="dwithin", distance=gap).tolist():
                if g == first + k:
                    d = math.dist(end, other)  # its own other end: a polyline drawn nearly closed
                    q = shapely.Point(other)
                else:
                    d = shapely.distance(pt, geoms[g])
                    q = shapely.shortest_line(pt, geoms[g]).boundary.geoms[-1] if d > 0 else pt
                if d == 0:
                    target = None
                    break
                if d <= best:
                    best, target = d, q
            if target is not None:
                out.append(shapely.LineString([end, (target.x, target.y)]))
    return out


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


def default_name(path, options: PlanOptions) -> str:
    """The environment's name: the option, else the file's stem."""
    return options.name if options.name else Path(path).stem
