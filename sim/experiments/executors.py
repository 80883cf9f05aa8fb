"""Where the runs of a sweep execute: in this process, in local worker processes, or on a Dask cluster.

Each executor takes the unfinished tasks, a run function ``run_fn(task) ->
payload`` (by default :func:`execute_task`) and ``finish(task, payload=None,
error=None)``, which the driver (:func:`sim.experiments.sweep.run_tasks`)
uses to store each run as soon as it ends.
"""

from __future__ import annotations

import collections
import contextlib
import ctypes
import multiprocessing
import os
import shutil
import signal
import sys
import tempfile
import time
from multiprocessing.connection import wait
from pathlib import Path

from sim.errors import SweepError
from sim.experiments.run import headless_recording, metrics_of
from sim.io import graceful_stop, jsonable, stop_requested

__all__ = [
    "DASK_CONNECT_TIMEOUT",
    "TEMP_PREFIX",
    "execute_task",
    "remove_stale_temp",
    "run_dask",
    "run_pool",
    "run_serial",
]

DASK_CONNECT_TIMEOUT = "10s"
"""How long ``--scheduler`` waits for the Dask scheduler before giving up."""

TEMP_PREFIX = "viscov-run-"
"""The temporary folder of a running sweep run: ``viscov-run-PID-XXXX`` in the temporary directory."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temp(root=None) -> list[Path]:
    """Remove the temporary folders of sweep runs whose process is gone (a killed worker or driver).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> (root / "viscov-run-999999999-abc").mkdir()
    >>> [p.name for p in remove_stale_temp(root)]
    ['viscov-run-999999999-abc']
    """
    root = Path(root or tempfile.gettempdir())
    removed = []
    for d in root.glob(f"{TEMP_PREFIX}*-*"):
        pid = d.name[len(TEMP_PREFIX) :].split("-", 1)[0]
        if d.is_dir() and not d.is_symlink() and pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(d, ignore_errors=True)
            removed.append(d)
    return removed


def execute_task(task) -> dict:
    """Simulate one run headless; return its payload: ``metrics`` (dict) and ``trajectory`` (npz bytes).

    This is the default run function of a sweep; it runs in a worker process
    (or on a Dask worker) and writes nothing outside a temporary directory, so
    the driver alone decides what becomes a finished run.
    """
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"{TEMP_PREFIX}{os.getpid()}-") as tmp:
        scenario = task.scenario(tmp)
        recording = headless_recording(scenario, task.engine, task.record_every)
        npz = Path(tmp) / "trajectory.npz"
        recording.save(npz)
        trajectory = npz.read_bytes()
    metrics = metrics_of(recording, scenario, timing={"run": time.perf_counter() - t0})
    metrics["engine"] = task.engine
    return {"metrics": jsonable(metrics), "trajectory": trajectory}


def run_serial(todo, run_fn, finish) -> None:
    """One run after another, in this process.

    A stop signal (SIGINT, SIGTERM) ends the running run at its next control
    step (:func:`sim.io.graceful_stop`); that run is not finished, so it is
    dropped, and ``KeyboardInterrupt`` is raised for the driver.
    """
    for task in todo:
        with graceful_stop():
            try:
                payload = run_fn(task)
            except Exception as exc:
                if stop_requested():
                    raise KeyboardInterrupt from None
                finish(task, error=exc)
                continue
            if stop_requested():
                raise KeyboardInterrupt
        finish(task, payload)


def _ignore_sigint():
    """Worker initializer: Ctrl-C is the driver's to handle; workers are stopped by the driver."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _die_with_parent() -> None:
    """Linux: the kernel kills this worker when the driver dies, even by SIGKILL (no orphans)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            PR_SET_PDEATHSIG = 1
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() == 1:  # the driver died before the request took effect
            os._exit(1)


def _worker_loop(conn, run_fn) -> None:
    """A local worker: receive a task, reply ``("ok", payload)`` or ``("error", message)``; ``None`` ends.

    A driver that went away (its end of the pipe closed) ends the worker quietly.
    """
    _ignore_sigint()
    _die_with_parent()
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        try:
            reply = ("ok", run_fn(task))
        except BaseException as exc:  # the driver decides; the worker survives a failing run
            reply = ("error", f"{type(exc).__name__}: {exc}")
        try:
            conn.send(reply)
        except OSError:  # BrokenPipeError: the driver stopped; nobody waits for this run
            return


class _Worker:
    """One local worker process and the pipe to it; ``task`` is what it is running."""

    def __init__(self, ctx, run_fn):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_loop, args=(child, run_fn), daemon=True)
        self.proc.start()
        child.close()
        self.task = None

    def stop(self, terminate: bool) -> None:
        if terminate:
            self.proc.terminate()
        else:
            try:
                self.conn.send(None)
            except OSError:
                self.proc.terminate()
        self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


def run_pool(todo, run_fn, workers: int, finish, retries: int) -> None:
    """Local worker processes, one run at a time each.

    Each worker gets one run at a time, so when a worker dies (killed, out of
    memory, a crash in native code) the driver knows exactly which run it was
    running: that run is retried on a fresh worker up to ``retries`` times and
    then reported as failed; no other run is affected.
    """
    # spawn, not fork: the parent may hold MuJoCo/numba/BLAS threads, which fork does not copy safely.
    ctx = multiprocessing.get_context("spawn")
    pending = collections.deque(todo)
    deaths: collections.Counter = collections.Counter()
    pool = [_Worker(ctx, run_fn) for _ in range(min(workers, len(todo)))]
    clean = False
    try:
        while True:
            for w in pool:
                if w.task is None and pending:
                    w.task = pending.popleft()
                    w.conn.send(w.task)
            busy = [w for w in pool if w.task is not None]
            if not busy:
                break
            ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy]))
            for k, w in enumerate(pool):
                if w.task is None or (w.conn not in ready and w.proc.sentinel not in ready):
                    continue
                task, w.task = w.task, None
                try:
                    status, data = w.conn.recv() if w.conn.poll() else (None, None)
                except (EOFError, OSError):
                    status, data = None, None
                if status == "ok":
                    finish(task, data)
                elif status == "error":
                    finish(task, error=data)
                else:
                    deaths[task.key] += 1
                    if deaths[task.key] > retries:
                        finish(
                            task, error=f"a worker process died while running it ({deaths[task.key]} times)"
                        )
                    else:
                        pending.appendleft(task)
                    w.stop(terminate=True)
                    pool[k] = _Worker(ctx, run_fn)
        clean = True
    finally:
        # Ctrl-C or an error in the driver: stop the running runs now; they are not finished.
        for w in pool:
            w.stop(terminate=not clean)


def run_dask(todo, run_fn, scheduler, finish) -> None:
    """On a Dask distributed cluster: ``scheduler`` is an address, a ``Client`` or a cluster object."""
    try:
        # dask is an optional extra (viscov[dask]) and slow to import: only a sweep on a cluster needs it
        import distributed
    except ImportError:
        raise SweepError(
            "--scheduler needs Dask distributed, the optional extra: pip install 'viscov[dask]'"
        ) from None
    own = isinstance(scheduler, str)
    if own:
        try:
            client = distributed.Client(scheduler, timeout=DASK_CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler ({exc})") from None
    elif isinstance(scheduler, distributed.Client):
        client = scheduler
    else:
        client = distributed.Client(scheduler, set_as_default=False)
        own = True
    try:
        futures = [client.submit(run_fn, t, key=f"viscov-run-{t.key}", pure=False, retries=0) for t in todo]
        by_key = {f.key: t for f, t in zip(futures, todo, strict=True)}
        try:
            for f in distributed.as_completed(futures, loop=client.loop):
                task = by_key[f.key]
                try:
                    payload = f.result()
                except Exception as exc:
                    finish(task, error=exc)
                else:
                    finish(task, payload)
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if own:
            client.close()
