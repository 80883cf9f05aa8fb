"""The command line: ``python -m sim`` (also installed as ``viscov``); one parser and one error mapping.

Subcommands (``viscov COMMAND --help`` describes every option)::

    run [SCENARIO] [--out DIR] [--video/--no-video] [--seed N] [--fps N] [--size WxH]
        [--duration S] [--set KEY=VALUE ...] [--force]             sim.cli.runs
    list
    render RUN_DIR [--fps N] [--size WxH] [--speed X]
    compare RUN_DIR ... --out STEM [--title T]
    crosscheck ENV_FILE [--points N] [--rays K] [--seed N]         sim.cli.checks
    bench {geometry,control,world,scale,walls,render,all} [--repeats N] [--json]
    sweep SPEC [--out DIR] [--workers N] [--scheduler ADDRESS] [--quiet]     sim.cli.sweeps
    reproduce [--out DIR] [--quick] [--workers N] [--scheduler ADDRESS] [--quiet]
    import PLAN -o ENV.json [--seed X,Y] [--tolerance T] [--layer NAME ...] [--scale S]
        [--units U] [--name N] [--min-hole PX2] [--force]            sim.cli.imports

``run`` without a scenario runs the paper's simulation study 1.

Exit codes, the same for every subcommand:

    0    success
    1    a check that ran and failed (crosscheck), or some runs failed (sweep, reproduce: the
         others are kept); one line ``viscov: error: ...`` on standard error
    2    bad input: one line ``viscov: error: ...`` on standard error, no traceback, nothing written
    130  interrupted by Ctrl-C: what was finished is kept (``viscov: interrupted; ...``)
"""

from __future__ import annotations

import argparse
import sys

from sim.cli import checks, imports, runs, sweeps
from sim.cli.common import PROG, say
from sim.errors import InvalidInput, RunsFailed, UsageError

__all__ = ["build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """argparse that raises :class:`UsageError` instead of printing a usage block, so bad input is one line."""

    def error(self, message):
        # "viscov run" -> "run: ...": the subcommand names where the fault is; the top level needs no prefix.
        sub = self.prog.split()[1:]
        raise UsageError(f"{' '.join(sub)}: {message}" if sub else message)


def build_parser() -> argparse.ArgumentParser:
    """The parser of every subcommand; each sets ``handler(args) -> exit code``.

    Examples
    --------
    >>> build_parser().parse_args(["run", "study5", "--no-video"]).handler.__name__
    'run'
    """
    p = _Parser(
        prog=PROG, description="Visibility-based coverage control simulations (Kantaros et al. 2015)."
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    runs.add_commands(sub)
    checks.add_commands(sub)
    sweeps.add_commands(sub)
    imports.add_commands(sub)
    return p


def _error(exc: BaseException) -> None:
    say(f"{PROG}: error: {exc}")


def main(argv=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Examples
    --------
    >>> main(["run", "--seed", "minus-one"])
    2
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # --help exits through argparse
            return int(exc.code or 0)
        return args.handler(args)
    except RunsFailed as exc:
        _error(exc)
        return 1
    except InvalidInput as exc:
        _error(exc)
        return 2
    except KeyboardInterrupt as exc:
        say(f"{PROG}: interrupted" + (f"; {exc}" if str(exc) else ""))
        return 130
    except BrokenPipeError:
        return 0
