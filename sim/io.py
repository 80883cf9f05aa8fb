"""File and terminal I/O shared by every layer: atomic writes, JSON, TOML, progress on standard error.

Every file a run writes goes through :func:`atomic_path` (or the helpers built
on it): the content is written to a hidden temporary file next to the target
and moved into place with :func:`os.replace`, which is atomic on POSIX.  An
interrupted run therefore leaves either the complete previous file or nothing,
never a truncated file that looks complete.

A stop signal (Ctrl-C's SIGINT, or SIGTERM) is one request to stop, whichever
it is: :func:`stop_handlers` (the command line) makes both raise
``KeyboardInterrupt``; inside :func:`graceful_stop` the first one only sets a
flag that a simulation checks between control steps (:func:`stop_requested`),
so it stops cleanly at the next step boundary, and a second one forces the
stop; inside :func:`held_signals` both wait until a group of files is written.

TOML is read through :func:`read_toml` and :func:`loads_toml` only: the standard
library's ``tomllib`` from Python 3.11 on, its original ``tomli`` (a declared
dependency there) on 3.10.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np
from tqdm import tqdm

if sys.version_info >= (3, 11):
    import tomllib
else:  # tomllib joined the standard library in 3.11; tomli is the same parser
    import tomli as tomllib

__all__ = [
    "LOG_INTERVAL",
    "Progress",
    "TOMLDecodeError",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "file_problem",
    "graceful_stop",
    "held_signals",
    "is_infinity",
    "jsonable",
    "loads_toml",
    "read_json",
    "read_toml",
    "stop_handlers",
    "stop_requested",
    "stop_signal",
    "write_json",
]

TOMLDecodeError = tomllib.TOMLDecodeError
"""The exception :func:`loads_toml` raises for text that is not TOML."""

LOG_INTERVAL = 10.0
"""Seconds between two progress lines when standard error is not a terminal (a log, a pipe, CI)."""


def is_infinity(value) -> bool:
    """Does a file value stand for +∞?  The number itself, or the string ``"inf"`` (also ``"+inf"``,
    ``"infinity"``, in any case) that TOML and JSON files use for an unlimited radius or an absent cap.

    Examples
    --------
    >>> is_infinity("inf"), is_infinity(" Infinity"), is_infinity(float("inf")), is_infinity(1e308)
    (True, True, True, False)
    """
    if isinstance(value, str):
        return value.strip().lower() in ("inf", "+inf", "infinity", "+infinity")
    return isinstance(value, float) and value == math.inf


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that ask a run, a sweep or a reproduction to stop and keep what it finished."""


class _Stop:
    """The process's stop state: the first stop signal received, and how signals are handled now."""

    signum: int | None = None
    mode: str = "raise"  # "raise" KeyboardInterrupt, "flag" (graceful_stop) or "hold" (held_signals)
    held: bool = False


def _on_stop(signum, frame):
    first = _Stop.signum is None
    if first:
        _Stop.signum = signum
    if _Stop.mode == "hold":
        _Stop.held = True
        return
    if _Stop.mode == "flag" and first:
        return
    raise KeyboardInterrupt


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def stop_handlers() -> Iterator[None]:
    """Inside, SIGINT and SIGTERM (and SIGHUP, unless ignored) raise ``KeyboardInterrupt``; SIGXFSZ is ignored.

    With SIGXFSZ ignored, a write beyond the file-size limit (``RLIMIT_FSIZE``)
    fails with an ``OSError`` the caller reports, instead of killing the
    process.  The previous handlers are restored on exit; outside the main
    thread this does nothing.

    Examples
    --------
    >>> with stop_handlers():
    ...     stop_signal() is None
    True
    """
    if not _main_thread():
        yield
        return
    sigs = (*STOP_SIGNALS, signal.SIGXFSZ) if hasattr(signal, "SIGXFSZ") else STOP_SIGNALS
    hup = getattr(signal, "SIGHUP", None)
    if hup is not None and signal.getsignal(hup) is not signal.SIG_IGN:  # nohup ignores it: keep that
        sigs = (*sigs, hup)
    previous = {sig: signal.getsignal(sig) for sig in sigs}
    _Stop.signum, _Stop.mode = None, "raise"
    for sig in STOP_SIGNALS:
        signal.signal(sig, _on_stop)
    if hup in previous:
        signal.signal(hup, _on_stop)  # a closed terminal stops a run as SIGTERM does
    if hasattr(signal, "SIGXFSZ"):
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def stop_signal() -> int | None:
    """The first stop signal received since the handlers were installed (``None``: none)."""
    return _Stop.signum


def stop_requested() -> bool:
    """Whether a stop signal arrived inside :func:`graceful_stop`; checked between control steps."""
    return _Stop.signum is not None


@contextlib.contextmanager
def _signal_mode(mode: str):
    if not _main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    outer = _Stop.mode
    for sig in STOP_SIGNALS:
        signal.signal(sig, _on_stop)
    _Stop.mode = mode
    try:
        yield
    finally:
        _Stop.mode = outer
        for sig, handler in previous.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


@contextlib.contextmanager
def graceful_stop() -> Iterator[None]:
    """Inside, the first SIGINT or SIGTERM sets :func:`stop_requested`; a second raises ``KeyboardInterrupt``.

    A long computation checks :func:`stop_requested` at safe points (between
    control steps) and ends there, so no signal interrupts compiled code
    halfway.  The flag is cleared on entry.  Outside the main thread this does
    nothing (signals reach the main thread only).

    Examples
    --------
    >>> with graceful_stop():
    ...     stop_requested()
    False
    """
    if _main_thread():
        _Stop.signum = None
    with _signal_mode("flag"):
        yield


@contextlib.contextmanager
def held_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM while files that belong together are written; then raise ``KeyboardInterrupt``.

    Examples
    --------
    >>> with held_signals():
    ...     pass
    """
    _Stop.held = False
    with _signal_mode("hold"):
        yield
    if _Stop.held:
        _Stop.held = False
        raise KeyboardInterrupt


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` only on success.

    The temporary name keeps the target's suffix, so writers that insist on an
    extension (``numpy.savez`` adds ``.npz``, ffmpeg picks the container from
    it) behave as they would with the real name.  On any exception, including
    ``KeyboardInterrupt``, the temporary file is removed and ``path`` is left
    untouched.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> target.read_text()
    'done'
    """
    path = Path(path)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp = Path(name)
    try:
        # mkstemp makes the file private (0600); a run file should get the usual permissions.
        os.chmod(tmp, 0o666 & ~_umask())
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"{path}: the writer did not create its temporary file {tmp}")
        os.replace(tmp, path)
    finally:
        # After a successful replace the name no longer exists; otherwise this
        # is the clean-up that keeps half-written files out of the run directory.
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _umask() -> int:
    # There is no way to read the umask without setting it; set it back at once.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temp file, fsync, ``os.replace``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = atomic_write_bytes(pathlib.Path(tempfile.mkdtemp()) / "b.bin", b"xyz")
    >>> p.read_bytes()
    b'xyz'
    """
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    return path


def atomic_write_text(path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> atomic_write_text(pathlib.Path(tempfile.mkdtemp()) / "c.txt", "hi").read_text()
    'hi'
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def jsonable(value):
    """Convert ``value`` (numpy arrays and scalars, tuples, paths, dataclass-free data) to strict JSON data.

    Non-finite floats have no JSON form: ``inf`` becomes the string ``"inf"``
    (``"-inf"``), the spelling scenario files use for an unlimited radius, and
    NaN becomes ``null``.

    Examples
    --------
    >>> jsonable({"r": np.array([0.5, np.inf]), "n": np.int64(3), "p": (1, 2.0)})
    {'r': [0.5, 'inf'], 'n': 3, 'p': [1, 2.0]}
    """
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        x = float(value)
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f"cannot convert {type(value).__name__} to JSON")


def write_json(path, data, *, indent: int | None = 1) -> Path:
    """Write ``jsonable(data)`` as strict JSON (no NaN/Infinity tokens), atomically.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = write_json(pathlib.Path(tempfile.mkdtemp()) / "m.json", {"c": np.float64(0.5)})
    >>> read_json(p)
    {'c': 0.5}
    """
    text = json.dumps(jsonable(data), indent=indent, allow_nan=False)
    return atomic_write_text(path, text + "\n")


def read_json(path):
    """Read a JSON file (see :func:`write_json`); ``ValueError`` also for one nested too deeply to parse."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except RecursionError:
        raise ValueError(f"{path}: JSON nested too deeply to read") from None


def loads_toml(text: str) -> dict:
    """Parse TOML ``text``; :data:`TOMLDecodeError` if it is not TOML.

    Examples
    --------
    >>> loads_toml('v = [1, "inf"]')
    {'v': [1, 'inf']}
    """
    return tomllib.loads(text)


def file_problem(path) -> str | None:
    """Why ``path`` cannot be read as an input file, in a few words; ``None`` if it is a readable file.

    Checked without opening it, so a FIFO (which would block) or a device is
    refused, not read.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> file_problem(d), file_problem(d / "a.toml"), file_problem("/dev/null")
    ('a directory, not a file', 'no such file', 'a character device, not a file')
    """
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "a loop of symbolic links"
        if exc.errno == errno.ENOENT:
            return "a broken symbolic link" if os.path.islink(path) else "no such file"
        return exc.strerror or str(exc)
    except ValueError:  # an embedded NUL byte
        return "not a usable path (it holds a NUL byte)"
    kinds = (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    )
    for test, kind in kinds:
        if test(st.st_mode):
            return f"{kind}, not a file"
    return None if stat.S_ISREG(st.st_mode) else "not a regular file"


def read_toml(path, error: type[Exception], what: str) -> dict:
    """Read the TOML file ``path``; every fault is one ``error(message)`` naming the file.

    ``what`` says what the file is meant to be (``"scenario file"``), for the
    message when it cannot be read.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.toml"
    >>> _ = p.write_text("x = = 1")
    >>> read_toml(p, ValueError, "spec")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: .../a.toml: not valid TOML (...)
    """
    path = Path(path)
    problem = file_problem(path)
    if problem:
        raise error(f"{path}: cannot read {what} ({problem})")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    try:
        return loads_toml(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text ({exc})") from None
    except TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML ({exc})") from None
    except RecursionError:
        raise error(f"{path}: not readable TOML (arrays or tables nested too deeply)") from None


class _Lines:
    """A stream for tqdm off a terminal: each redraw becomes one plain line, without carriage returns."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> None:
        line = text.replace("\r", "").rstrip()
        if line:
            self.stream.write(line + "\n")

    def flush(self) -> None:
        self.stream.flush()


class Progress:
    """Progress of long work on standard error (a tqdm bar), usable as its ``progress(step, total)`` callback.

    On a terminal the bar redraws in place.  Anywhere else (a log file, a pipe,
    CI) it writes plain lines: one when the work starts, then at most one every
    :data:`LOG_INTERVAL` seconds, and one when it closes, so a log shows how far
    the work got without a flood of carriage returns.  ``enabled=False``
    (quiet) shows nothing.  The bar appears at the first call, when the total
    is known.

    Examples
    --------
    >>> import io
    >>> log = io.StringIO()
    >>> with Progress("simulate", stream=log) as bar:
    ...     for k in range(1, 4):
    ...         bar(k, 3)
    >>> [line.split(",")[0] for line in log.getvalue().splitlines()], bar.last
    (['simulate: 0/3 (0 %)', 'simulate: 3/3 (100 %)'], (3, 3))
    >>> with Progress("quiet", enabled=False, stream=log) as bar:
    ...     bar(1, 2)
    >>> len(log.getvalue().splitlines())
    2
    """

    def __init__(self, label: str, *, enabled: bool = True, stream=None):
        self.label = label
        self.enabled = enabled
        self.stream = sys.stderr if stream is None else stream
        self.last: tuple[int, int] | None = None
        self._bar: tqdm | None = None

    def _open(self, total: int) -> tqdm:
        isatty = getattr(self.stream, "isatty", None)
        if isatty is not None and isatty():
            return tqdm(total=total, desc=self.label, file=self.stream, dynamic_ncols=True, leave=True)
        return tqdm(
            total=total,
            desc=self.label,
            file=_Lines(self.stream),
            mininterval=LOG_INTERVAL,
            bar_format="{desc}: {n}/{total} ({percentage:.0f} %), {elapsed} elapsed, {remaining} left",
            leave=True,
        )

    def __call__(self, step: int, total: int) -> None:
        self.last = (int(step), int(total))
        if not self.enabled:
            return
        if self._bar is None:
            self._bar = self._open(int(total))
        elif self._bar.total != total:
            self._bar.total = int(total)
        self._bar.update(int(step) - self._bar.n)

    def close(self) -> None:
        """End the bar (writes its last state); nothing if it never appeared."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
