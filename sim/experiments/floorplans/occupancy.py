"""ROS map_server occupancy maps: a YAML file naming a PGM or PNG image, traced into a domain.

The YAML keys are map_server's: ``image`` (relative to the YAML file), ``resolution`` (metres per
pixel), ``origin`` ``[x, y, yaw]`` (the pose of the lower-left pixel), ``negate``,
``occupied_thresh``, ``free_thresh`` and ``mode`` (``trinary``, the default, or ``scale``).

Trinary semantics, as map_server: a pixel of value v (the mean of the colour channels) has
occupancy p = (255 − v) / 255, or v / 255 with ``negate: 1``; it is occupied when
p > occupied_thresh, free when p < free_thresh, unknown otherwise.  Only free pixels are in A: an
unknown pixel is treated as a wall, since nothing is known to be passable there.

Tracing is exact on the pixel grid: the free region is the union of the free pixels' squares
(row runs merged by shapely), so its boundary runs along pixel edges; then one connected
component is kept (the one holding the seed point, or the largest) and simplified with
Douglas-Peucker to the stated tolerance in pixels, keeping the topology (no ring crosses another).
Pixels that touch only at a corner give rings that touch at a point: a valid domain.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely
import yaml

from sim.errors import InvalidEnvironment
from sim.experiments.floorplans.plan import (
    DEFAULT_OPTIONS,
    Plan,
    PlanOptions,
    choose_component,
    default_name,
    environment_of,
)

__all__ = ["free_mask", "read_map_yaml", "read_occupancy", "trace_free"]

_KEYS = {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"}
DEFAULT_TOLERANCE_PX = 1.0
"""Douglas-Peucker tolerance of the traced boundary, in pixels: removes the staircase of diagonal walls."""


def read_map_yaml(path) -> dict:
    """The map_server YAML as a checked dict (image path resolved next to the YAML file)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidEnvironment(f"{path}: cannot read map file ({exc})") from None
    except yaml.YAMLError as exc:
        raise InvalidEnvironment(f"{path}: not valid YAML ({' '.join(str(exc).split())})") from None
    if not isinstance(data, dict):
        raise InvalidEnvironment(f"{path}: expected a YAML mapping of map_server keys")
    unknown = set(data) - _KEYS
    if unknown:
        raise InvalidEnvironment(
            f"{path}: unknown key(s) {sorted(unknown)} (map_server keys: {sorted(_KEYS)})"
        )
    for key in ("image", "resolution", "origin"):
        if key not in data:
            raise InvalidEnvironment(f"{path}: missing key {key!r}")
    out = {
        "image": data["image"],
        "resolution": _number(data["resolution"], path, "resolution", positive=True),
        "negate": data.get("negate", 0),
        "occupied_thresh": _number(data.get("occupied_thresh", 0.65), path, "occupied_thresh"),
        "free_thresh": _number(data.get("free_thresh", 0.196), path, "free_thresh"),
        "mode": data.get("mode", "trinary"),
    }
    if not isinstance(out["image"], str) or not out["image"]:
        raise InvalidEnvironment(f"{path}: 'image' must be a file name, got {out['image']!r}")
    origin = data["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise InvalidEnvironment(f"{path}: 'origin' must be [x, y, yaw], got {origin!r}")
    out["origin"] = [_number(v, path, f"origin[{k}]") for k, v in enumerate(origin)]
    if out["negate"] not in (0, 1, True, False):
        raise InvalidEnvironment(f"{path}: 'negate' must be 0 or 1, got {out['negate']!r}")
    out["negate"] = int(out["negate"])
    if not 0 <= out["free_thresh"] < out["occupied_thresh"] <= 1:
        raise InvalidEnvironment(
            f"{path}: need 0 <= free_thresh < occupied_thresh <= 1, got "
            f"free_thresh={out['free_thresh']} occupied_thresh={out['occupied_thresh']}"
        )
    if out["mode"] not in ("trinary", "scale"):
        raise InvalidEnvironment(f"{path}: mode {out['mode']!r} is not supported (trinary or scale)")
    image = Path(out["image"])
    out["image_path"] = image if image.is_absolute() else path.parent / image
    return out


def _number(value, path, key, positive=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidEnvironment(f"{path}: {key!r} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise InvalidEnvironment(f"{path}: {key!r} must be positive, got {value!r}")
    return float(value)


def free_mask(pixels: np.ndarray, meta: dict) -> np.ndarray:
    """Which pixels are free (trinary semantics); ``pixels`` is (rows, cols) or (rows, cols, channels).

    Examples
    --------
    >>> meta = {"negate": 0, "free_thresh": 0.196, "occupied_thresh": 0.65}
    >>> free_mask(np.array([[254, 205, 0]], dtype=np.uint8), meta).tolist()  # free, unknown, occupied
    [[True, False, False]]
    """
    v = pixels.astype(float)
    if v.ndim == 3:
        v = v[..., :3].mean(axis=2) if v.shape[2] >= 3 else v[..., 0]
    p = v / 255.0 if meta["negate"] else (255.0 - v) / 255.0
    return p < meta["free_thresh"]


def trace_free(mask: np.ndarray) -> shapely.Geometry:
    """The union of the free pixels' unit squares, in pixel coordinates (x = column, y = rows above the bottom)."""
    rows, cols = mask.shape
    boxes = []
    padded = np.zeros((rows, cols + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    d = np.diff(padded, axis=1)
    for r in range(rows):
        starts = np.flatnonzero(d[r] == 1)
        stops = np.flatnonzero(d[r] == -1)
        y0 = rows - r - 1
        boxes.extend(shapely.box(a, y0, b, y0 + 1) for a, b in zip(starts, stops, strict=True))
    return shapely.union_all(boxes) if boxes else shapely.Polygon()


def read_occupancy(path, options: PlanOptions = DEFAULT_OPTIONS) -> Plan:
    """Import a ROS map_server map (``path`` is the YAML file).

    Examples
    --------
    >>> import tempfile, pathlib, imageio.v3 as iio
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> img = np.zeros((10, 20), dtype=np.uint8); img[1:9, 1:19] = 254; img[4:6, 8:10] = 0
    >>> iio.imwrite(d / "m.png", img)
    >>> _ = (d / "m.yaml").write_text("image: m.png\\nresolution: 0.5\\norigin: [-1.0, -2.0, 0.0]\\n")
    >>> plan = read_occupancy(d / "m.yaml")
    >>> plan.env.area, plan.env.bounds, len(plan.env.holes), plan.env.units
    (35.0, (-0.5, -1.5, 8.5, 2.5), 1, 'm')
    """
    import imageio.v3 as iio  # lazy: only the occupancy reader needs images

    path = Path(path)
    meta = read_map_yaml(path)
    image = meta["image_path"]
    try:
        pixels = np.asarray(iio.imread(image))
    except FileNotFoundError:
        raise InvalidEnvironment(f"{path}: image {meta['image']!r} not found (looked for {image})") from None
    except Exception as exc:  # imageio raises many types for unreadable images
        raise InvalidEnvironment(f"{path}: cannot read image {meta['image']!r} ({exc})") from None
    if pixels.ndim not in (2, 3) or pixels.shape[0] < 2 or pixels.shape[1] < 2:
        raise InvalidEnvironment(
            f"{path}: image {meta['image']!r} is not a 2-D picture (shape {pixels.shape})"
        )
    mask = free_mask(pixels, meta)
    if not mask.any():
        raise InvalidEnvironment(f"{path}: image {meta['image']!r} has no free pixel")
    res = meta["resolution"]
    ox, oy, yaw = meta["origin"]
    c, s = math.cos(yaw), math.sin(yaw)

    def to_world(x, y):
        return ox + res * (c * x - s * y), oy + res * (s * x + c * y)

    # the map's pose is a similarity (rotation, scale res): trace, then go to world coordinates at once,
    # so the seed and every distance in messages are in world units; the tolerance scales by res
    region = shapely.transform(trace_free(mask), lambda xy: np.stack(to_world(xy[:, 0], xy[:, 1]), axis=1))
    where = f"{path}"
    comp = choose_component(region, options.seed, where, "free component")
    if options.min_hole > 0:
        keep = [r for r in comp.interiors if shapely.Polygon(r).area >= options.min_hole * res * res]
        comp = shapely.Polygon(comp.exterior, keep)
    tol = DEFAULT_TOLERANCE_PX if options.tolerance is None else options.tolerance
    # Douglas-Peucker keeps each ring's first point: start every ring at its lexicographically least
    # vertex (normalize), which is a corner of its hull, never a point along a straight wall
    world = shapely.simplify(
        shapely.normalize(shapely.simplify(comp, 0.0)), tol * res, preserve_topology=True
    )
    units = options.units if options.units is not None else "m"
    env = environment_of(world, default_name(path, options), units, where)
    source = {
        "format": "ros-map",
        "file": path.name,
        "image": meta["image"],
        "image_size": [int(pixels.shape[1]), int(pixels.shape[0])],
        "resolution": res,
        "origin": meta["origin"],
        "negate": meta["negate"],
        "occupied_thresh": meta["occupied_thresh"],
        "free_thresh": meta["free_thresh"],
        "mode": meta["mode"],
        "free_pixels": int(mask.sum()),
        "tolerance_px": tol,
        "component": "largest" if options.seed is None else {"seed": list(options.seed)},
        "min_hole_px2": options.min_hole,
    }
    desc = (
        f"Traced from the ROS map {path.name} ({pixels.shape[1]}x{pixels.shape[0]} px at {res:g} {units}/px): "
        f"free pixels (trinary: p < free_thresh = {meta['free_thresh']:g}; unknown counts as wall), "
        f"pixel boundaries simplified to {tol:g} px, "
        + (
            "the largest free component."
            if options.seed is None
            else f"the free component holding {list(options.seed)}."
        )
    )
    return Plan(env, source, desc)
