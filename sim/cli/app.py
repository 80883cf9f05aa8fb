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

Exit codes, the same for every subcommand (:data:`EXIT_CODES`):

    0    success
    1    a check that ran and failed (crosscheck), or some runs failed (sweep, reproduce: the
         others are kept); one line ``viscov: error: ...`` on standard error
    2    bad input: one line ``viscov: error: ...`` naming the fault and where, no traceback,
         nothing written
    3    the run failed after its input was accepted (a robot left A, a solver failure, a file
         that could not be written: disk full, file-size limit, read-only folder); one line, and
         what was complete is kept (a failed run keeps trajectory.npz and metrics.json up to the
         fault, marked ``"failed": true`` with the time of the fault)
    130  interrupted by Ctrl-C (SIGINT): what was finished is kept (``viscov: interrupted; ...``)
    143  stopped by SIGTERM: the same as Ctrl-C

A first SIGINT or SIGTERM stops a simulation at the next control step (the
recording so far is kept) and a sweep after stopping its workers (summary.csv
is rebuilt, finished runs are kept for the resume); a second one stops at once.
"""

from __future__ import annotations

import argparse
import signal
import sys

from sim.cli import checks, imports, runs, sweeps
from sim.cli.common import PROG, interrupted_code, say
from sim.errors import InvalidInput, RunFailure, RunsFailed, UsageError
from sim.io import stop_handlers, stop_signal

__all__ = ["EXIT_CODES", "build_parser", "main"]

EXIT_CODES = {
    0: "success",
    1: "a check failed (crosscheck), or some runs of a sweep or reproduction failed (the others are kept)",
    2: "bad input: one line naming the fault and where; nothing written",
    3: "the run failed after its input was accepted (a robot left A, a solver failure, a file that could "
    "not be written); what was complete is kept",
    128 + signal.SIGINT: "interrupted by Ctrl-C (SIGINT); what was finished is kept",
    128 + signal.SIGTERM: "stopped by SIGTERM; what was finished is kept",
}
"""Every exit code of ``viscov`` and what it means (also in ``viscov --help`` and the README)."""

EPILOG = "exit codes: " + "; ".join(f"{k} {v}" for k, v in EXIT_CODES.items())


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
        prog=PROG,
        description="Visibility-based coverage control simulations (Kantaros et al. 2015).",
        epilog=EPILOG,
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
    with stop_handlers():
        return _main(argv)


def _main(argv: list[str]) -> int:
    """:func:`main` inside the stop handlers: the one error mapping."""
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
    except RunFailure as exc:
        _error(exc)
        return 3
    except KeyboardInterrupt as exc:
        say(f"{PROG}: interrupted" + (f"; {exc}" if str(exc) else ""))
        return interrupted_code()
    except BrokenPipeError:
        return 0
    except Exception:
        # a stop signal handled inside compiled code surfaces as another error: a SystemError
        # from numba, an ImportError from an extension that was starting up
        if stop_signal() is None:
            raise
        say(f"{PROG}: interrupted")
        return interrupted_code()
    except RecursionError:
        _error("input nested too deeply to read")
        return 2
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        _error(f"I/O fault{where}: {exc.strerror or exc}; the files that were complete are kept")
        return 3
