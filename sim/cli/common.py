"""What every command group shares: the program name, messages on standard error and argument types.

Each argument type raises ``argparse.ArgumentTypeError``, which the parser
turns into the one-line ``viscov: error: COMMAND: argument --OPTION: ...``.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from sim.experiments.scenario import parse_size
from sim.io import TOMLDecodeError, loads_toml, stop_signal

__all__ = [
    "PROG",
    "UNITS_NOTE",
    "assignment",
    "interrupted_code",
    "nonneg_int",
    "out_path",
    "positive_float",
    "positive_int",
    "say",
    "video_size",
]

PROG = "viscov"

UNITS_NOTE = (
    "Lengths are in the environment's own unit (any: metres, millimetres, ...), times in seconds; "
    "no default carries a length."
)
"""The units line of the help of every command that reads scenario or environment files."""


def say(message: str) -> None:
    """One line on standard error (progress and summaries; standard output holds results)."""
    sys.stderr.write(message + "\n")


def interrupted_code() -> int:
    """The exit code of a stopped command: 128 + the signal (130 for Ctrl-C, 143 for SIGTERM).

    Examples
    --------
    >>> interrupted_code() in (130, 143)
    True
    """
    return 128 + (stop_signal() or signal.SIGINT)


def video_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT``, checked as a scenario's ``video.size``.

    Examples
    --------
    >>> video_size("640x360")
    (640, 360)
    """
    try:
        return parse_size(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def positive_int(text: str) -> int:
    """An integer >= 1.

    Examples
    --------
    >>> positive_int("3")
    3
    """
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def nonneg_int(text: str) -> int:
    """An integer >= 0.

    Examples
    --------
    >>> nonneg_int("0")
    0
    """
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {v}")
    return v


def out_path(text: str) -> Path:
    """A path to write to; not empty (``Path("")`` would silently be the current directory).

    Examples
    --------
    >>> out_path("runs/a").as_posix()
    'runs/a'
    """
    if not text.strip() or "\0" in text:
        raise argparse.ArgumentTypeError(f"expected a path, got {text!r}")
    return Path(text)


def positive_float(text: str) -> float:
    """A finite number > 0.

    Examples
    --------
    >>> positive_float("2.5")
    2.5
    """
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return v


def assignment(text: str) -> tuple[str, object]:
    """``KEY=VALUE`` with VALUE read as a TOML value (bare words are strings).

    Examples
    --------
    >>> assignment("robots.radii_scale=0.7"), assignment("controller.kind=geodesic-power")
    (('robots.radii_scale', 0.7), ('controller.kind', 'geodesic-power'))
    """
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        parsed = loads_toml(f"v = {value}")["v"]
    except TOMLDecodeError:
        parsed = value
    return key.strip(), parsed
