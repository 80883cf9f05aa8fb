"""Where :func:`sim.viz.video.render_video` gets each frame's cell triangles: inline, or from a worker process.

Computing a frame's cells (:func:`sim.geometry.cells`, the drawing polygons,
their triangulation) is Python and GEOS work that holds the GIL, as does the
rendering loop; on two cores a second process is what lets them overlap.
The worker is a fresh interpreter (``python -c``; not a fork, since the
rendering process holds a GL context and its threads, and not
multiprocessing's spawn, which re-runs the caller's main script) in its own
session, so Ctrl-C reaches only the rendering process, which then ends the
worker.  Requests and results are pickles over its stdin and stdout, in
order.  It takes ~1 s to start, hence :data:`POOL_MIN_FRAMES`.  Requests are
written by a thread of their own: with hundreds of robots a request and a
result each outgrow a pipe's buffer, and a renderer that wrote its requests
ahead itself would block on a full stdin while the worker blocks on a full
stdout, waiting for it to read.

This module imports only the geometry, :mod:`sim.viz.shapes` and
:mod:`sim.viz.raster`, so the worker starts without loading MuJoCo or the renderer.
"""

from __future__ import annotations

import os
import pickle
import queue
import subprocess
import sys
import threading
from collections import deque
from pathlib import Path

from sim.errors import InvalidParameter, RenderError
from sim.geometry import Environment, cells
from sim.viz.raster import region_outlines
from sim.viz.shapes import cell_triangles

__all__ = ["POOL_MIN_FRAMES", "InlineGeometry", "ProcessGeometry", "geometry_pool", "serve"]

POOL_MIN_FRAMES = 60
"""From this many rendered frames on, :func:`sim.viz.video.render_video` computes cells in a worker process."""

WORKER_COMMAND = "from sim.viz.cellworker import serve; serve()"
"""What the worker interpreter runs (``python -c``)."""


class Done:
    """A finished result with the ``result()`` of a future."""

    def __init__(self, value):
        self.value = value

    def result(self):
        return self.value


class InlineGeometry:
    """Cells computed in the rendering process, when they are cheap or cannot be shipped."""

    def submit(self, fr, k: int):
        """A handle on the prepared geometry of recording index ``k`` of the renderer ``fr``."""
        return Done(fr.prepare(k))

    def shutdown(self) -> None:
        pass


class ProcessGeometry:
    """Cells computed ahead in a worker process, in parallel with rendering (see the module docstring).

    Parameters
    ----------
    fr : FrameRenderer
        The renderer whose recording, radii and drawing tolerance the worker
        uses; results go into its cell cache.
    """

    def __init__(self, fr):
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        self.proc = subprocess.Popen(
            [sys.executable, "-c", WORKER_COMMAND],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            start_new_session=True,
        )
        self.fr = fr
        self.pending: deque = deque()
        self._outbox: queue.SimpleQueue = queue.SimpleQueue()
        self._closing = False
        self._writer = threading.Thread(target=self._write_requests, daemon=True)
        self._writer.start()
        self._send(("env", fr.recording.env.to_json(), fr.radii, fr.tolerance, fr.raster))

    def _send(self, msg) -> None:
        self._outbox.put(msg)

    def _write_requests(self) -> None:
        """The writer thread: pickle each queued request to the worker's stdin, until ``None``."""
        while (msg := self._outbox.get()) is not None and not self._closing:
            try:
                pickle.dump(msg, self.proc.stdin, protocol=pickle.HIGHEST_PROTOCOL)
                self.proc.stdin.flush()
            except (OSError, ValueError):
                return  # the worker ended (receive() reports it) or its input was closed

    def submit(self, fr, k: int):
        """Ask the worker for the cells of recording index ``k`` (unless cached); return a handle."""
        if fr.cached_cells(k) is not None or not fr.style.cells:
            return Done(fr.prepare(k))
        self._send(("cells", k, fr.positions[k]))
        self.pending.append(k)
        return Pending(self, k)

    def receive(self, k: int):
        """Read the worker's answers in order up to that for ``k``, caching each; return ``k``'s."""
        while True:
            want = self.pending.popleft()
            try:
                kind, got, value = pickle.load(self.proc.stdout)
            except EOFError:
                raise RenderError("the cell worker process ended unexpectedly") from None
            if kind == "error":
                raise RenderError(f"the cell worker failed at recording index {got}: {value}")
            if got != want:
                raise RenderError(f"the cell worker answered index {got} for {want}")
            self.fr.add_cells(got, value)
            if got == k:
                return value

    def shutdown(self) -> None:
        """Close the worker's input and wait for it to end (kill it after 2 s)."""
        self._closing = True  # requests still queued are dropped
        self._outbox.put(None)
        self._writer.join(timeout=2)
        if self._writer.is_alive():
            self.proc.kill()  # the writer waits on a full pipe the worker no longer reads: free it
            self._writer.join()
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.proc.stdout.close()


class Pending:
    """The handle of a request to a :class:`ProcessGeometry`; ``result()`` waits for the answer."""

    def __init__(self, owner: ProcessGeometry, k: int):
        self.owner, self.k = owner, k

    def result(self):
        cached = self.owner.fr.cached_cells(self.k)
        return cached if cached is not None else self.owner.receive(self.k)


def serve() -> None:
    """The worker loop of :class:`ProcessGeometry` (reads pickled requests on stdin, answers on stdout)."""
    inp, out = sys.stdin.buffer, sys.stdout.buffer
    env = radii = tol = None
    outlines = False
    while True:
        try:
            msg = pickle.load(inp)
        except EOFError:
            return
        if msg[0] == "env":
            data, radii, tol, outlines = msg[1], msg[2], msg[3], msg[4]
            env = Environment(data["outer"], tuple(data["holes"]), name=data["name"])
            continue
        _, k, positions = msg
        try:
            if outlines:  # a raster renderer fills the cells' outlines (sim.viz.raster)
                value = region_outlines([c.region for c in cells(env, positions, radii)], tol)
            else:
                value = cell_triangles(cells, env, positions, radii, tol)
            answer = ("cells", k, value)
        except Exception as exc:  # reported to the parent, which raises it as a RenderError
            answer = ("error", k, f"{type(exc).__name__}: {exc}")
        pickle.dump(answer, out, protocol=pickle.HIGHEST_PROTOCOL)
        out.flush()


def geometry_pool(fr, cells_fn, n_render: int, worker: bool | None):
    """The cell source for rendering ``n_render`` frames with ``fr``: a worker process or inline.

    ``worker=None`` picks the worker for at least :data:`POOL_MIN_FRAMES`
    frames with the default cells (a custom ``cells_fn`` cannot be shipped); a recording with
    robot events (whose cells are those of the robots in play) has its cells computed inline.
    """
    if worker is None:
        worker = cells_fn is None and n_render >= POOL_MIN_FRAMES
    if worker and cells_fn is not None:
        raise InvalidParameter(
            "a custom cells_fn runs in this process; it cannot be combined with worker=True"
        )
    if worker and fr.style.cells and fr.alive is None:  # the worker draws cells of every robot
        return ProcessGeometry(fr)
    return InlineGeometry()
