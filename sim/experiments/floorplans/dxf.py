"""DXF drawings (read with ezdxf): the faces that polylines and LINE entities enclose, by layer.

From the model space, on the chosen layers (default all): LWPOLYLINE and POLYLINE (bulges, i.e.
arcs, flattened to chords within the tolerance), LINE, and open polylines.  Closed polylines are
rings; lines and open polylines are lines, an end closer than the tolerance to another line joined
to it.  The free region is one face of that linework (:func:`~sim.experiments.floorplans.plan.drawn_faces`):
the one holding the seed, or the largest.
DXF coordinates are already world coordinates (y up), times ``scale``; ``$INSUNITS`` gives the unit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.errors import InvalidEnvironment
from sim.experiments.floorplans.plan import (
    DEFAULT_OPTIONS,
    Plan,
    PlanOptions,
    choose_component,
    default_name,
    drawn_faces,
    environment_of,
)

__all__ = ["INSUNITS", "read_dxf"]

INSUNITS = {1: "in", 2: "ft", 3: "mi", 4: "mm", 5: "cm", 6: "m", 7: "km", 8: "µin", 9: "mil", 10: "yd"}
"""DXF ``$INSUNITS`` codes and the unit names written to the environment file (0: unitless)."""

RELATIVE_TOLERANCE = 1e-3
"""Default tolerance, times the drawing's bounding-box diagonal."""


def _entities(doc, path, layers):
    msp = doc.modelspace()
    known = {layer.dxf.name for layer in doc.layers}
    missing = [name for name in layers if name not in known]
    if missing:
        raise InvalidEnvironment(f"{path}: unknown layer(s) {missing} (the drawing has {sorted(known)})")
    out = []
    for e in msp:
        if e.dxftype() not in ("LWPOLYLINE", "POLYLINE", "LINE"):
            continue
        if layers and e.dxf.layer not in layers:
            continue
        if e.dxftype() == "POLYLINE" and not (e.is_2d_polyline or e.is_3d_polyline):
            continue  # polyface and polygon meshes are not outlines
        out.append(e)
    if not out:
        where = f"on layer(s) {list(layers)}" if layers else "in the model space"
        raise InvalidEnvironment(f"{path}: no LINE, LWPOLYLINE or POLYLINE {where}")
    return out


def _extent(entities) -> float:
    pts = []
    for e in entities:
        if e.dxftype() == "LINE":
            pts += [e.dxf.start, e.dxf.end]
        elif e.dxftype() == "LWPOLYLINE":
            pts += [(x, y) for x, y, *_ in e.get_points("xy")]
        else:
            pts += [v.dxf.location for v in e.vertices]
    xy = np.array([(p[0], p[1]) for p in pts], dtype=float)
    return float(np.hypot(*(xy.max(0) - xy.min(0))))


def read_dxf(path, options: PlanOptions = DEFAULT_OPTIONS) -> Plan:
    """Import a DXF floor plan.

    Examples
    --------
    >>> import tempfile, pathlib, ezdxf
    >>> doc = ezdxf.new(); msp = doc.modelspace()
    >>> _ = msp.add_lwpolyline([(0, 0), (10, 0), (10, 6), (0, 6)], close=True)
    >>> for a, b in [((4, 2), (6, 2)), ((6, 2), (5, 4)), ((5, 4), (4, 2))]:
    ...     _ = msp.add_line(a, b)
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "room.dxf"; doc.saveas(p)
    >>> plan = read_dxf(p)
    >>> plan.env.area, len(plan.env.holes)
    (58.0, 1)
    """
    import ezdxf  # lazy: only DXF import needs it
    from ezdxf import path as dxf_path

    path = Path(path)
    try:
        doc = ezdxf.readfile(path)
    except OSError as exc:
        raise InvalidEnvironment(f"{path}: cannot read DXF file ({exc})") from None
    except ezdxf.DXFError as exc:
        raise InvalidEnvironment(f"{path}: not a valid DXF file ({' '.join(str(exc).split())})") from None
    entities = _entities(doc, path, options.layers)
    extent = _extent(entities)
    if not extent > 0:
        raise InvalidEnvironment(f"{path}: the drawing has no extent")
    tol = RELATIVE_TOLERANCE * extent if options.tolerance is None else options.tolerance
    closed, pieces = [], []
    for e in entities:
        if e.dxftype() == "LINE":
            pieces.append([(e.dxf.start[0], e.dxf.start[1]), (e.dxf.end[0], e.dxf.end[1])])
            continue
        pts = np.array([(v[0], v[1]) for v in dxf_path.make_path(e).flattening(tol)], dtype=float)
        if e.is_closed:
            closed.append(pts[:-1] if len(pts) > 1 and np.array_equal(pts[0], pts[-1]) else pts)
        else:
            pieces.append(pts)
    rings = [options.scale * np.asarray(r, dtype=float) for r in closed if len(r) >= 3]
    lines = [options.scale * np.asarray(p, dtype=float) for p in pieces]
    faces, dangling = drawn_faces(rings, lines, options.scale * tol, str(path))
    comp = choose_component(faces, options.seed, str(path), "region enclosed by the drawing's lines")
    code = int(doc.header.get("$INSUNITS", 0))
    # $INSUNITS names the drawing unit: the world unit only when the drawing is not rescaled
    units = (
        options.units if options.units is not None else (INSUNITS.get(code) if options.scale == 1 else None)
    )
    env = environment_of(comp, default_name(path, options), units, str(path))
    source = {
        "format": "dxf",
        "file": path.name,
        "layers": list(options.layers) or "all",
        "entities": len(entities),
        "rings": len(rings),
        "lines": len(lines),
        "dangling_lines": dangling,
        "tolerance": tol,
        "scale": options.scale,
        "insunits": code,
        "component": "largest" if options.seed is None else {"seed": list(options.seed)},
    }
    layer_text = ", ".join(options.layers) if options.layers else "all layers"
    desc = (
        f"Imported from the DXF drawing {path.name} ({layer_text}; {len(entities)} entities, {len(rings)} rings "
        f"and {len(lines)} open lines; {dangling} line pieces enclose nothing; curves within {tol:.3g} drawing "
        f"units, scale {options.scale:g}): "
        + (
            "the largest region the lines enclose."
            if options.seed is None
            else f"the region the lines enclose around {list(options.seed)}."
        )
    )
    return Plan(env, source, desc)
