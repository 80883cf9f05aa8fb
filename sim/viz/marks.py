"""The video's marks of robot failures and arrivals (:mod:`controllers.events`), for
:class:`sim.viz.frames.FrameRenderer`: failed robots grey with a grey cross, robots that have not
joined yet hidden, cells of the robots in play only.

``alive`` is a recording's (T, n) boolean array (:attr:`sim.world.Recording.alive`); a robot is
*failed* at record k if it was in play at some record up to k and is not at k, and *waiting* if it
has not been in play yet.

Examples
--------
>>> alive = np.array([[True, True, False], [True, False, True]])
>>> failed(alive, 1).tolist(), waiting(alive, 0).tolist()
([False, True, False], [False, False, True])
"""

from __future__ import annotations

import math

import numpy as np

from sim.viz.colours import FAILED_RGB
from sim.viz.shapes import cell_triangles

__all__ = ["draw_crosses", "failed", "live_cell_triangles", "robot_rgba", "waiting"]


def failed(alive: np.ndarray, k: int) -> np.ndarray:
    """The robots failed at record ``k``."""
    return alive[: k + 1].any(axis=0) & ~alive[k]


def waiting(alive: np.ndarray, k: int) -> np.ndarray:
    """The robots that have not joined by record ``k``."""
    return ~alive[: k + 1].any(axis=0)


def robot_rgba(colors: np.ndarray, light_gain, alive: np.ndarray, k: int) -> np.ndarray:
    """The bodies' colours at record ``k``: failed ones grey (lit to show exactly that grey), waiting
    ones transparent, the others ``colors`` (n, 4)."""
    rgba = np.array(colors, dtype=float, copy=True)
    rgba[failed(alive, k), :3] = np.clip(np.asarray(FAILED_RGB) / 255.0 / light_gain, 0.0, 1.0)
    rgba[waiting(alive, k), 3] = 0.0
    return rgba


def live_cell_triangles(cells_fn, env, positions, radii, on: np.ndarray, tol: float) -> list[np.ndarray]:
    """Per robot, the triangles of its cell among the robots in play ``on``; none (0, 3, 2) for the rest.

    Examples
    --------
    >>> from sim.geometry import Environment, cells
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (0, 1)])
    >>> x, r = np.array([(0.5, 0.5), (1.5, 0.5)]), np.array([0.4, 0.4])
    >>> [t.shape[0] > 0 for t in live_cell_triangles(cells, env, x, r, np.array([False, True]), 1e-3)]
    [False, True]
    """
    out = [np.zeros((0, 3, 2)) for _ in on]
    if on.any():
        for i, t in zip(
            np.flatnonzero(on), cell_triangles(cells_fn, env, positions[on], radii[on], tol), strict=True
        ):
            out[i] = t
    return out


def draw_crosses(mj, scn, box, points, arm: float, width: float, z: float, light_gain=1.0) -> int:
    """Append a grey cross (two flat boxes of half-length ``arm``, width ``width``) at each of
    ``points`` to the scene ``scn``, lit to show exactly the grey; return how many boxes did not fit."""
    size = np.array([arm, width / 2, 1e-3 * width])
    grey = np.r_[np.clip(np.asarray(FAILED_RGB) / 255.0 / light_gain, 0.0, 1.0), 1.0].astype(np.float32)
    h, g, dropped = math.sqrt(0.5), scn.ngeom, 0
    for p in points:
        for s in (h, -h):
            if g >= scn.maxgeom:
                dropped += 1
                continue
            rot = np.array([h, -s, 0.0, s, h, 0.0, 0.0, 0.0, 1.0])
            mj.mjv_initGeom(scn.geoms[g], box, size, np.array([p[0], p[1], z]), rot, grey)
            scn.geoms[g].specular = 0.0
            g += 1
    scn.ngeom = g
    return dropped
