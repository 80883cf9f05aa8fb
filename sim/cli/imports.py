"""``import``: a floor plan (ROS map, DXF, SVG) to an environment file that every command reads."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from sim.cli.common import PROG, positive_float, say
from sim.errors import UsageError
from sim.experiments.floorplans import PlanOptions, import_plan
from sim.io import write_json

__all__ = ["add_commands"]


def _seed(text: str) -> tuple[float, float]:
    """``X,Y`` in world coordinates."""
    parts = text.replace(",", " ").split()
    try:
        x, y = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y (two numbers), got {text!r}") from None
    return x, y


def _nonneg_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative number, got {text!r}") from None
    if not 0 <= v < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a non-negative finite number, got {text!r}")
    return v


def add_commands(sub) -> None:
    """Add ``import`` to the subcommands ``sub``."""
    p = sub.add_parser(
        "import",
        help="floor plan (ROS map .yaml, .dxf, .svg) -> environment JSON",
        description="Turn a floor plan into an environment file: a ROS map_server map (YAML naming a PGM "
        "or PNG image; free pixels traced on the pixel grid), a DXF drawing (polylines and LINEs: "
        "wall outlines, double-line walls, loose lines) or an SVG drawing (paths, polygons, rects; y flipped "
        "to point up).  The free region is one region the drawn lines enclose (a drawing) or one connected "
        "component of free pixels (a map): the one holding --seed, or the largest.  The output records "
        "the units, the source and the options.  GeoJSON and WKT environments need no import.",
    )
    p.add_argument("plan", type=Path, help="the floor plan: .yaml (ROS map), .dxf or .svg")
    p.add_argument("-o", "--out", type=Path, required=True, help="environment file to write (.json)")
    p.add_argument(
        "--seed",
        type=_seed,
        default=None,
        metavar="X,Y",
        help="a point of the wanted free region, in world coordinates; write --seed=X,Y when X is "
        "negative (default: the largest region)",
    )
    p.add_argument(
        "--tolerance",
        type=positive_float,
        default=None,
        help="ROS maps: boundary simplification in pixels (default 1); DXF/SVG: chord error of curves and "
        "gap joining line ends, in drawing units (default 1e-3 of the drawing's diagonal)",
    )
    p.add_argument(
        "--layer",
        action="append",
        default=[],
        metavar="NAME",
        help="DXF: read only this layer (repeatable; default all layers)",
    )
    p.add_argument(
        "--scale", type=positive_float, default=1.0, help="DXF/SVG: world units per drawing unit (default 1)"
    )
    p.add_argument(
        "--units",
        default=None,
        help="length unit written to the file, e.g. m or mm (default: the file's own: ROS maps m, DXF $INSUNITS)",
    )
    p.add_argument("--name", default=None, help="environment name (default: the plan's file stem)")
    p.add_argument(
        "--min-hole",
        type=_nonneg_float,
        default=0.0,
        metavar="PX2",
        help="ROS maps: drop obstacles smaller than this many square pixels (default 0: keep all)",
    )
    p.add_argument("--force", action="store_true", help="overwrite the output file if it exists")
    p.set_defaults(handler=import_command)


def import_command(args) -> int:
    """``viscov import``: write the environment file, print one summary line."""
    if args.out.exists() and not args.force:
        raise UsageError(f"import: {args.out} exists (use --force to overwrite)")
    if args.out.suffix.lower() != ".json":
        raise UsageError(f"import: the output {args.out} must be a .json environment file")
    options = PlanOptions(
        tolerance=args.tolerance,
        seed=args.seed,
        layers=tuple(args.layer),
        scale=args.scale,
        units=args.units,
        name=args.name,
        min_hole=args.min_hole,
    )
    t0 = time.perf_counter()
    plan = import_plan(args.plan, options)
    seconds = time.perf_counter() - t0
    write_json(args.out, plan.to_json())
    env = plan.env
    units = f" {env.units}²" if env.units else " (no unit)"
    say(
        f"{PROG}: imported {args.plan} ({plan.source['format']}) in {seconds:.2f} s -> {args.out}: "
        f"area {env.area:.6g}{units}, {len(env.vertices)} vertices, {len(env.holes)} holes; "
        f"cleaning: {env.cleaning.summary()}"
    )
    return 0
