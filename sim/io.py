"""Atomic file output and JSON helpers for run directories.

Every file a run writes goes through :func:`atomic_path` (or the helpers built
on it): the content is written to a hidden temporary file next to the target
and moved into place with :func:`os.replace`, which is atomic on POSIX.  An
interrupted run therefore leaves either the complete previous file or nothing,
never a truncated file that looks complete.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "jsonable",
    "read_json",
    "write_json",
]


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
    """Read a JSON file (see :func:`write_json`)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))
