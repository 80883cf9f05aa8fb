"""Pinches of A, the wedges of A there, and the segments that cross a pinch from one wedge to another.

Where a hole touches the outer ring or another hole at a point P (a *pinch*; see
:mod:`sim.geometry.cleaning`), A near P is k ≥ 2 wedges that meet only at P.  A
robot moves in the interior of A (it may touch ∂A), so it cannot pass through P
from one wedge into another, and the visibility of :mod:`sim.geometry.visibility`
is regularised the same way: a ray through a pinch stops there.  For geodesics
this means that P is one point per wedge: a path may run to P inside a wedge and
leave it again into the same wedge, never into another one.  Such a path bends at
P only inside a wedge wider than π; at most one wedge of a pinch is (the wedges
and the obstacle sectors between them add up to 2π).

The wedges are read off VP(P): the sweep returns, at a pinch, one fan per wedge,
each starting at P, whose first and last pieces are the two walls of its wedge
(:func:`wedge_fans`).  Which wedge a direction from P lies in is decided by the
nearest closed wedge (:meth:`Wedges.index`): a direction of a segment that lies in
A is in one of them up to round-off, and the obstacle sectors between them are far
wider than that round-off, so no tolerance is needed.

Examples
--------
>>> from sim.geometry import Environment
>>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)], [[(2, 0), (3, 1), (1, 1)]])
>>> pin = pinches(env)
>>> pin.points.tolist(), [round(float(w) * 4 / math.pi, 12) for w in pin.wedges[0].width]
([[2.0, 0.0]], [1.0, 1.0])
>>> pin.crossed((1.0, 0.0), [(3.0, 0.0), (1.0, 2.0)]).tolist()  # along the floor through (2, 0)
[True, False]
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from sim.geometry.constants import LENGTH_TOL, TWO_PI
from sim.geometry.environment import Environment
from sim.geometry.visibility import Visibility, visibility

__all__ = ["Pinches", "Wedges", "pinches", "wedge_fans"]


def wedge_fans(vis: Visibility) -> tuple[Visibility, ...]:
    """The fans of VP at a pinch, one per wedge of A there, each with its walls; ``()`` elsewhere.

    At a pinch the sweep returns the fans one after another, counter-clockwise, each
    starting at the pinch vertex (bit for bit); a fan's first piece runs along the
    wall its wedge starts at and its last piece back along the wall it ends at, so
    ``boundary = (t_out, t_in)`` of each fan is its wedge, as for any point of ∂A.

    Examples
    --------
    >>> from sim.geometry import Environment
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)], [[(2, 0), (3, 1), (1, 1)]])
    >>> [(f.vertices[0].tolist(), f.area) for f in wedge_fans(visibility(env, (2.0, 0.0)))]
    [([2.0, 0.0], 2.0), ([2.0, 0.0], 2.0)]
    >>> wedge_fans(visibility(env, (1.0, 0.0)))
    ()
    """
    if vis.boundary is None:
        return ()
    v = np.asarray(vis.vertices, dtype=float)
    apex = v[int(np.argmin(np.hypot(*(v - vis.point).T)))]
    starts = np.flatnonzero((v[:, 0] == apex[0]) & (v[:, 1] == apex[1]))
    if len(starts) < 2:
        return ()
    labels = np.asarray(vis.labels)
    ends = np.append(starts[1:], starts[0] + len(v))
    out = []
    for s, e in zip(starts, ends, strict=True):
        idx = np.arange(s, e) % len(v)
        fan = v[idx]
        t_out = fan[1] - apex
        t_in = fan[-1] - apex
        walls = (t_out / math.hypot(*t_out), t_in / math.hypot(*t_in))
        out.append(Visibility(vis.point, fan, labels[idx], walls))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class Wedges:
    """The wedges of A at a pinch: ``fans[k]`` spans the directions from ``start[k]`` to ``start[k] + width[k]``.

    Attributes
    ----------
    apex : ndarray, shape (2,)
    fans : tuple of Visibility
        The fan of VP(apex) in each wedge (:func:`wedge_fans`).
    start, width : ndarray, shape (k,)
        Angles (radians) of each wedge's first wall, and its opening counter-clockwise.
    """

    apex: np.ndarray
    fans: tuple
    start: np.ndarray
    width: np.ndarray

    @classmethod
    def of(cls, vis: Visibility) -> Wedges | None:
        fans = wedge_fans(vis)
        if not fans:
            return None
        t_out = np.array([f.boundary[0] for f in fans])
        t_in = np.array([f.boundary[1] for f in fans])
        start = np.arctan2(t_out[:, 1], t_out[:, 0])
        width = np.mod(np.arctan2(t_in[:, 1], t_in[:, 0]) - start, TWO_PI)
        return cls(fans[0].vertices[0].copy(), fans, start, width)

    @property
    def reflex(self) -> int:
        """The wedge wider than π (a path can bend at the apex inside it), or -1."""
        w = np.flatnonzero(self.width > math.pi)
        return int(w[0]) if len(w) else -1

    def index(self, d) -> np.ndarray:
        """For each direction (rows of ``d``), the nearest closed wedge; -1 for a zero direction."""
        d = np.asarray(d, dtype=float).reshape(-1, 2)
        rel = np.mod(np.arctan2(d[:, 1], d[:, 0])[:, None] - self.start[None, :], TWO_PI)
        gap = np.where(rel <= self.width, 0.0, np.minimum(rel - self.width, TWO_PI - rel))
        out = np.argmin(gap, axis=1)
        return np.where(np.any(d != 0, axis=1), out, -1)


@dataclass(frozen=True, eq=False)
class Pinches:
    """The pinches of A and their wedges.

    Attributes
    ----------
    points : ndarray, shape (p, 2)
        The points that are vertices of two or more rings (ring order of first occurrence).
    wedges : tuple of Wedges
    tol : float
        LENGTH_TOL · (diam(A) + the largest |coordinate|), far above the round-off of
        the coordinates and above the radius (1e-12 of the same scale) within which
        the visibility sweep takes a point as at a vertex.  A pinch this close to a
        segment is on it: a segment of A that passes this close to a pinch without
        going through it lies in one wedge, which the wedge test then finds on both
        sides.
    """

    points: np.ndarray
    wedges: tuple
    tol: float

    def at(self, env: Environment, a) -> int:
        """The pinch ``a`` is at (as the visibility sweep decides: VP(a) has one fan per wedge), or -1."""
        a = np.asarray(a, dtype=float)
        if not len(self.points):
            return -1
        d = np.hypot(*(self.points - a).T)
        j = int(np.argmin(d))
        if d[j] == 0.0:
            return j
        if d[j] > self.tol or len(wedge_fans(visibility(env, a))) < 2:
            return -1
        return j

    def crossed(self, a, pts) -> np.ndarray:
        """Whether the segment [a, p] passes through a pinch from one wedge into another, for each row p.

        A pinch at an end of the segment is not crossed: the segment leaves it, or arrives
        at it, inside one wedge.
        """
        a = np.asarray(a, dtype=float)
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        out = np.zeros(len(pts), dtype=bool)
        if not len(self.points) or not len(pts):
            return out
        ab = pts - a
        L2 = (ab * ab).sum(axis=1)[:, None]
        ap = self.points - a  # (p, 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (ab @ ap.T) / L2
            off2 = (ab[:, :1] * ap[:, 1] - ab[:, 1:] * ap[:, 0]) ** 2 / L2
        on = (L2 > 0) & (t > 0) & (t < 1) & (off2 <= self.tol * self.tol)
        for j in np.flatnonzero(on.any(axis=0)):
            P, W = self.points[j], self.wedges[j]
            hit = on[:, j] & np.any(pts != P, axis=1)
            if hit.any() and np.any(a != P):
                out[hit] |= W.index(pts[hit] - P) != W.index(a - P)[0]
        return out


_PINCHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def pinches(env: Environment) -> Pinches:
    """The pinches of ``env`` with their wedges (computed once per environment)."""
    pin = _PINCHES.get(env)
    if pin is None:
        v = np.asarray(env.vertices, dtype=float)
        _, first, counts = np.unique(v, axis=0, return_index=True, return_counts=True)
        points = v[np.sort(first[counts > 1])]
        wedges = tuple(Wedges.of(visibility(env, P)) for P in points)
        pin = Pinches(points, wedges, LENGTH_TOL * (env.diameter + float(np.abs(v).max())))
        _PINCHES[env] = pin
    return pin
