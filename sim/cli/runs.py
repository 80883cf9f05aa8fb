"""``run``, ``list``, ``render`` and ``compare``: one scenario's run directory and what is drawn from it.

``run`` checks everything it can (the scenario, the environment, robots
against the walls, the controller, the output directory) before it creates
the run directory, so bad input writes nothing.  The run directory then
receives, each file written atomically::

    scenario.toml      the resolved scenario (defaults filled in)
    environment.json   the environment, so the directory is self-contained
    model.xml          the MJCF model that was simulated
    trajectory.npz     the recording (Recording.save)
    metrics.json       time, coverage H(t), max_coverage, final_coverage, cell_areas, wall_seconds, ...
    plots/             coverage.{png,svg} (Fig. 11), states.{png,svg} (Fig. 9)
    video.mp4          H.264 / yuv420p rendering of the run

``metrics.json``'s ``timing`` holds the seconds of ``simulate``, ``plots`` and
``video``, and ``video_stats`` (what :func:`sim.viz.render.render_video` reports).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sim.cli.common import (
    PROG,
    UNITS_NOTE,
    assignment,
    interrupted_code,
    nonneg_int,
    out_path,
    positive_float,
    positive_int,
    say,
    video_size,
)
from sim.errors import UsageError
from sim.experiments.run import default_out_dir, load_run, run_scenario
from sim.experiments.scenario import DEFAULT_SCENARIO, catalogue, load_scenario, with_overrides
from sim.viz.plots import compare_runs
from sim.viz.report_figures import render_run_video, run_outputs

__all__ = ["add_commands"]


def add_commands(sub) -> None:
    """Add ``run``, ``list``, ``render`` and ``compare`` to the subcommands ``sub``."""
    r = sub.add_parser(
        "run",
        help="simulate a scenario and write a run directory",
        description="Simulate a scenario and write its run directory: scenario.toml, environment.json, "
        "model.xml, trajectory.npz, metrics.json, plots/ and video.mp4.",
        epilog=f"{UNITS_NOTE} Every scenario key, with its default and unit, is in docs/scenario.md.",
    )
    r.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help=f"scenario file or bundled name (default: {DEFAULT_SCENARIO})",
    )
    r.add_argument(
        "--out",
        type=out_path,
        default=None,
        metavar="DIR",
        help="run directory (default: runs/NAME-TIMESTAMP)",
    )
    r.add_argument(
        "--video",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="render video.mp4 (default: the scenario's video.enabled)",
    )
    r.add_argument("--seed", type=nonneg_int, default=None, metavar="N", help="override run.seed")
    r.add_argument("--fps", type=positive_int, default=None, metavar="N", help="override video.fps")
    r.add_argument(
        "--size",
        type=video_size,
        default=None,
        metavar="WxH",
        help="override video.size, e.g. 1280x720: the bound of the frame, which takes A's aspect "
        "(plus the strip with time, H and the scale bar) at the largest even size within it",
    )
    r.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        metavar="SECONDS",
        help="override run.duration (simulated seconds)",
    )
    r.add_argument(
        "--set",
        dest="overrides",
        type=assignment,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override any scenario key (VALUE in TOML), e.g. --set robots.radii_scale=0.7 or "
        "--set world.friction=0.5; repeatable",
    )
    r.add_argument(
        "--force", action="store_true", help="replace the run files in an existing, non-empty --out directory"
    )
    r.set_defaults(handler=run)

    lst = sub.add_parser(
        "list",
        help="list the bundled scenarios and environments",
        description="List the bundled scenarios and environments, with what each holds.",
    )
    lst.set_defaults(handler=list_bundled)

    v = sub.add_parser(
        "render",
        help="re-render video.mp4 of a saved run (no simulation)",
        description="Re-render video.mp4 of a saved run directory from its trajectory; nothing is simulated.",
    )
    v.add_argument("run_dir", type=Path, help="a run directory written by 'run'")
    v.add_argument("--fps", type=positive_int, default=None, help="frames per second (default: the run's)")
    v.add_argument(
        "--size",
        type=video_size,
        default=None,
        metavar="WxH",
        help="bound of the frame (default: the run's video.size); the frame takes the aspect of A's "
        "bounding box plus the strip under it (time, H(t) and its plot, a scale bar), at the largest "
        "even size within the bound: a wide A fills the width, a tall one the height",
    )
    v.add_argument(
        "--speed",
        type=positive_float,
        default=None,
        help="simulated seconds per video second (default: the run's)",
    )
    v.set_defaults(handler=render)

    c = sub.add_parser(
        "compare",
        help="plot H(t) of several runs together (Fig. 14)",
        description="Plot H(t) of several run directories in one figure, each with its C_max (Fig. 14).",
    )
    c.add_argument("run_dirs", type=Path, nargs="+", help="run directories (each with a metrics.json)")
    c.add_argument("--out", type=out_path, required=True, help="output stem: writes STEM.png and STEM.svg")
    c.add_argument("--title", default=None, help="figure title (default: none)")
    c.set_defaults(handler=compare)


def run(args) -> int:
    """``viscov run``: 0 when done, 130/143 when stopped by SIGINT/SIGTERM (the finished files are kept)."""
    scenario = load_scenario(args.scenario or DEFAULT_SCENARIO)
    overrides = {}
    if args.seed is not None:
        overrides["run.seed"] = args.seed
    if args.fps is not None:
        overrides["video.fps"] = args.fps
    if args.size is not None:
        overrides["video.size"] = list(args.size)
    if args.video is not None:
        overrides["video.enabled"] = args.video
    if args.duration is not None:
        overrides["run.duration"] = args.duration
    overrides.update(args.overrides)
    if overrides:
        scenario = with_overrides(scenario, overrides)
    out = args.out if args.out is not None else default_out_dir(scenario.name)
    summary = run_scenario(scenario, out, force=args.force, outputs=run_outputs(scenario), say=say)
    if summary["interrupted"]:
        return interrupted_code()
    total = sum(v for k, v in summary["timing"].items() if k in ("simulate", "plots", "video"))
    # C_max bounds the covered area fraction; next to a density-weighted H it would mislead
    bound = f" (C_max = {summary['max_coverage']:.4f})" if scenario.density.kind == "uniform" else ""
    weighted = "" if scenario.density.kind == "uniform" else f", weighted by the {scenario.density.kind} φ"
    say(f"{PROG}: done in {total:.1f} s: H = {summary['final_coverage']:.4f} of A{weighted}{bound} -> {out}")
    for warning in summary["warnings"]:
        say(f"{PROG}: MuJoCo warned: {warning}")
    print(out)
    return 0


def list_bundled(args) -> int:
    """``viscov list``."""
    for line in catalogue():
        print(line)
    return 0


def render(args) -> int:
    """``viscov render``: a new ``video.mp4`` in the run directory, nothing else touched."""
    saved = load_run(args.run_dir)
    overrides = {}
    if args.fps is not None:
        overrides["video.fps"] = args.fps
    if args.size is not None:
        overrides["video.size"] = list(args.size)
    if args.speed is not None:
        overrides["video.speed"] = args.speed
    scenario = saved.scenario
    if overrides:
        scenario = with_overrides(scenario, overrides, check_controller=False)
    stats = render_run_video(saved.recording, args.run_dir, scenario.video, saved.model_xml)
    say(
        f"{PROG}: wrote {args.run_dir / 'video.mp4'}: {stats.frames} frames {stats.size[0]}x{stats.size[1]} "
        f"in {stats.seconds:.1f} s ({stats.frames_per_second:.1f} frames/s)"
    )
    return 0


def compare(args) -> int:
    """``viscov compare``: prints the two figure paths."""
    for d in args.run_dirs:
        if not (d / "metrics.json").is_file():
            raise UsageError(f"{d}: not a run directory (no metrics.json)")
    if not args.out.parent.is_dir():
        raise UsageError(f"--out {args.out}: directory {args.out.parent} does not exist")
    try:
        paths = compare_runs(args.run_dirs, args.out, title=args.title)
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as exc:
        raise UsageError(f"cannot compare: {type(exc).__name__}: {exc}") from None
    for p in paths:
        print(p)
    return 0
