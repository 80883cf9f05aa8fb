"""``sweep`` and ``reproduce``: many runs, kept and resumed in one output directory.

Finished runs are kept: an interrupted sweep or reproduction (Ctrl-C, exit
code 130) resumes where it stopped when run again.  When some runs fail the
others are stored and the exit code is 1.
"""

from __future__ import annotations

from pathlib import Path

from sim.cli.common import PROG, UNITS_NOTE, out_path, positive_int, say
from sim.experiments.reproduction import DEFAULT_OUT, reproduce
from sim.experiments.sweep import load_spec, run_sweep
from sim.io import Progress
from sim.viz.report_figures import draw_report_figures

__all__ = ["add_commands"]


def _executor_options(p) -> None:
    p.add_argument(
        "--workers", type=positive_int, default=None, help="local worker processes (default: one per core)"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on this Dask distributed scheduler, e.g. tcp://host:8786 (needs viscov[dask])",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on standard error")


def add_commands(sub) -> None:
    """Add ``sweep`` and ``reproduce`` to the subcommands ``sub``."""
    s = sub.add_parser(
        "sweep",
        help="parameter sweeps over a scenario",
        description="Run a grid of scenario overrides x seeds; finished runs are kept and skipped.",
        epilog=f"{UNITS_NOTE} Every key of a spec is in docs/sweep.md.",
    )
    s.add_argument("spec", type=Path, help="the sweep spec (TOML)")
    s.add_argument(
        "--out", type=out_path, default=None, metavar="DIR", help="output directory (default: sweeps/NAME)"
    )
    _executor_options(s)
    s.set_defaults(handler=sweep)

    r = sub.add_parser(
        "reproduce",
        help="reproduce the paper's studies",
        description="Reproduce the paper's Section 4 (studies 1-5, Fig. 19, Table 1) and write "
        "report.md and report.json with every claim next to our number.",
    )
    r.add_argument(
        "--out",
        type=out_path,
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"output directory (default: {DEFAULT_OUT})",
    )
    r.add_argument(
        "--quick", action="store_true", help="the CI variant: shorter runs, coarser k grid, no probe runs"
    )
    _executor_options(r)
    r.set_defaults(handler=reproduction)


def sweep(args) -> int:
    """``viscov sweep``: 0 when every run finished."""
    spec = load_spec(args.spec)
    out = args.out or spec.default_out
    with Progress(f"sweep {spec.name}", enabled=not args.quiet) as bar:
        results = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler, progress=bar)
    say(f"{PROG}: {len(results)} runs in {out} (summary: {out / 'summary.csv'})")
    return 0


def reproduction(args) -> int:
    """``viscov reproduce``: 0 when the report is written, whether or not every claim is met."""
    with Progress("reproduce", enabled=not args.quiet) as bar:
        report = reproduce(
            args.out,
            quick=args.quick,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=bar,
            figures=draw_report_figures,
        )
    s = report["summary"]
    say(
        f"{PROG}: {s['reproduced']} of {s['checks']} checks reproduced ({s['by_construction']} by-construction "
        f"rows not counted), mean robustness {s['mean_robustness']:.2f}; report in {args.out / 'report.md'}"
    )
    return 0
