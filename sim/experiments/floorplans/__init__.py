"""Floor-plan import: ROS occupancy maps, DXF and SVG drawings turned into environment files.

Reading and tracing files is input handling, so it lives here (layer 4, which may use imageio
and ezdxf); the domain it produces is an ordinary :class:`~sim.geometry.Environment`.

==================  ==============================================================
``plan``            options, the result, the faces of a drawing and the choice of one
``occupancy``       ROS map_server maps (YAML + PGM/PNG), traced on the pixel grid
``dxf``             DXF drawings via ezdxf: polylines, LINEs, layers
``svg``             SVG paths (lines and curves), polygons, rects, transforms
==================  ==============================================================

Examples
--------
>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "room.svg"
>>> _ = p.write_text('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 4 3"><rect width="4" height="3"/></svg>')
>>> plan = import_plan(p, PlanOptions(units="m"))
>>> plan.env.area, plan.to_json()["units"]
(12.0, 'm')
"""

from __future__ import annotations

from pathlib import Path

from sim.errors import InvalidEnvironment
from sim.experiments.floorplans.dxf import read_dxf
from sim.experiments.floorplans.occupancy import read_occupancy
from sim.experiments.floorplans.plan import DEFAULT_OPTIONS, Plan, PlanOptions
from sim.experiments.floorplans.svg import read_svg

__all__ = ["FORMATS", "Plan", "PlanOptions", "import_plan", "read_dxf", "read_occupancy", "read_svg"]

FORMATS = {".yaml": read_occupancy, ".yml": read_occupancy, ".dxf": read_dxf, ".svg": read_svg}
"""File suffix -> reader.  GeoJSON, WKT and JSON environments need no import: Environment.from_file reads them."""


def import_plan(path, options: PlanOptions = DEFAULT_OPTIONS) -> Plan:
    """Import the floor plan ``path`` (format by suffix: .yaml/.yml ROS map, .dxf, .svg).

    Raises
    ------
    sim.errors.InvalidEnvironment
        One line naming the file and the fault (a ``ValueError``).
    """
    path = Path(path)
    reader = FORMATS.get(path.suffix.lower())
    if reader is None:
        raise InvalidEnvironment(
            f"{path}: unknown floor-plan format {path.suffix or '(no suffix)'!r}: expected a ROS map (.yaml), "
            ".dxf or .svg; .json, .geojson and .wkt environments need no import"
        )
    if not path.is_file():
        raise InvalidEnvironment(f"{path}: no such file")
    return reader(path, options)
