"""Where a sweep keeps its runs: ``OUT/runs/KEY/`` per run, ``sweep.json`` and ``summary.csv``.

A run is finished when its ``result.json`` exists; :func:`store` writes that
file last and atomically, after the run's other files, so an interrupted sweep
(Ctrl-C, a killed worker or driver) leaves every run either finished or
absent, and the next invocation recomputes only the absent ones.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from sim.errors import SweepError
from sim.io import atomic_write_bytes, atomic_write_text, jsonable, write_json

__all__ = [
    "SUMMARY_COLUMNS",
    "finished",
    "read_results",
    "remove_partial",
    "run_dir",
    "store",
    "write_manifest",
    "write_summary",
]

SUMMARY_COLUMNS = (
    "key",
    "engine",
    "n",
    "final_coverage",
    "max_coverage",
    "ratio",
    "min_step",
    "wall_seconds",
)
"""The columns of ``summary.csv`` after the overrides' columns."""


def run_dir(out: Path, key: str) -> Path:
    """The directory of the run ``key`` in the sweep directory ``out``."""
    return Path(out) / "runs" / key


def _result(path: Path, key: str) -> dict | None:
    try:
        result = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return result if isinstance(result, dict) and result.get("key") == key else None


def finished(out: Path, task) -> dict | None:
    """The stored ``result.json`` of ``task`` (a :class:`~sim.experiments.sweep.RunTask`), or ``None``."""
    return _result(run_dir(out, task.key) / "result.json", task.key)


def store(out: Path, task, payload: Mapping) -> dict:
    """Write a finished run: its files first, ``result.json`` (the finish mark) last, each atomically.

    ``payload`` is what the run function returned: ``metrics`` (the
    ``metrics.json`` content) and ``trajectory`` (``trajectory.npz`` bytes).
    """
    if not isinstance(payload, Mapping) or "metrics" not in payload:
        raise SweepError(f"run {task.key}: the run function returned {type(payload).__name__}, not a payload")
    d = run_dir(out, task.key)
    d.mkdir(parents=True, exist_ok=True)
    atomic_write_text(d / "scenario.toml", task.scenario_toml)
    atomic_write_text(d / "environment.json", task.environment_json)
    if payload.get("trajectory") is not None:
        atomic_write_bytes(d / "trajectory.npz", payload["trajectory"])
    metrics = payload["metrics"]
    write_json(d / "metrics.json", metrics)
    cov = metrics.get("coverage") or []
    final = metrics.get("final_coverage")
    cmax = metrics.get("max_coverage")
    diffs = [b - a for a, b in itertools.pairwise(cov)]
    result = {
        "key": task.key,
        "index": task.index,
        "overrides": jsonable(dict(task.overrides)),
        "engine": task.engine,
        "n": metrics.get("n"),
        "final_coverage": final,
        "max_coverage": cmax,
        "ratio": (final / cmax) if isinstance(final, int | float) and cmax else None,
        "min_step": min(diffs) if diffs else None,
        "wall_seconds": metrics.get("wall_seconds"),
        "finished": time.time(),
    }
    write_json(d / "result.json", result)
    return result


def remove_partial(out: Path, tasks: Sequence) -> list[Path]:
    """Remove what a killed sweep left half-written: the hidden temporary files of :func:`sim.io.atomic_path`
    in ``out`` and in the directories of the unfinished ``tasks`` (a finished run's files are complete).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (out / ".summary.x1.tmp.csv").write_text("half")
    >>> [p.name for p in remove_partial(out, [])]
    ['.summary.x1.tmp.csv']
    """
    out = Path(out)
    dirs = [out] + [run_dir(out, t.key) for t in tasks if finished(out, t) is None]
    removed = []
    for d in dirs:
        for p in d.glob(".*.tmp*") if d.is_dir() else ():
            if p.is_file():
                p.unlink()
                removed.append(p)
    return removed


def read_results(out_dir, tasks: Sequence | None = None) -> list[dict]:
    """The finished results in ``out_dir``, in run order (of ``tasks``, or of ``sweep.json``)."""
    out = Path(out_dir)
    if tasks is None:
        manifest = json.loads((out / "sweep.json").read_text(encoding="utf-8"))
        keys = [r["key"] for r in manifest["runs"]]
    else:
        keys = [t.key for t in tasks]
    results = []
    for key in keys:
        r = _result(run_dir(out, key) / "result.json", key)
        if r is not None:
            results.append(r)
    return results


def write_manifest(out: Path, spec: dict, tasks: Sequence) -> Path:
    """Write ``sweep.json``: the spec (as :meth:`~sim.experiments.sweep.SweepSpec.to_dict`) and the runs."""
    return write_json(
        Path(out) / "sweep.json",
        {"spec": spec, "runs": [{"key": t.key, "overrides": jsonable(dict(t.overrides))} for t in tasks]},
    )


def write_summary(out: Path, tasks: Sequence) -> Path:
    """Rebuild ``summary.csv`` from the finished runs (one row each, in run order)."""
    out = Path(out)
    results = read_results(out, tasks)
    cols: list[str] = []
    for t in tasks:
        for k in t.overrides:
            if k not in cols:
                cols.append(k)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*cols, *SUMMARY_COLUMNS])
    for r in results:
        ov = r.get("overrides", {})
        w.writerow([_cell(ov.get(c, "")) for c in cols] + [_cell(r.get(c)) for c in SUMMARY_COLUMNS])
    return atomic_write_text(out / "summary.csv", buf.getvalue())


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list | dict):
        return json.dumps(v, separators=(",", ":"))
    return str(v)
