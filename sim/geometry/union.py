"""The coverage objective H(X) (eq. 2): the φ-weighted area of the union of visibility discs.

Method
------
H is computed from the boundary of the covered union U = ∪ C_i, by Green's
theorem, without ever approximating a circle.  ∂U is made of the pieces of
each ∂C_i (segments and arcs of circle i) that no other disc covers: for every
piece of ∂C_i the breakpoints where it crosses circle j or ∂VP_j are found in
closed form, and each sub-piece is kept when the point just outside it is in no
other C_j.  A piece shared by two discs with the same inner side (a wall seen
by both, or two coincident robots) is kept once, by the lowest robot index:
the point just inside it must not be covered by a robot of lower index.

For the uniform density ½∮(x dy − y dx) is exact on every piece.  For a
density φ, ∫_U φ = ∮_{∂U} Φ dy with Φ(x, y) = ∫_{x₀}^{x} φ(s, y) ds, evaluated
in closed form for Gaussian mixtures (erf) and by Gauss–Legendre quadrature
along each piece (:mod:`sim.geometry.densities`, whose names this module
also exports).  The exposed pieces come from the compiled kernels of
:mod:`sim.geometry.kernels.exposed`.

The exposed pieces are also exactly what the gradient of H needs (eq. 29):
∂V_i ∩ ∂B_i are the exposed arcs of circle i, and P_i (eq. 16) the exposed
frontier pieces; ``controllers.visibility_power`` uses them.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import shapely

from sim.errors import InvalidRobots
from sim.geometry.constants import LENGTH_TOL
from sim.geometry.densities import (
    Density,
    GaussianMixture,
    arcs_integral,
    as_density,
    gaussian_mixture,
    segments_integral,
)
from sim.geometry.environment import Environment
from sim.geometry.kernels import exposed_one, uniform_union_area
from sim.geometry.neighbours import overlap_lists
from sim.geometry.visibility import Visibility, visibilities, visibility

__all__ = [
    "Density",
    "Exposed",
    "GaussianMixture",
    "Packed",
    "as_density",
    "coverage",
    "effective_radii",
    "exposed_boundary",
    "gaussian_mixture",
    "max_coverage",
    "overlap_lists",
    "pack",
    "robot_visibilities",
    "robot_visibility",
    "unlimited_radius",
    "validate_robots",
]

# ---------------------------------------------------------------------------
# Exposed boundary of the union of visibility discs
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Exposed:
    """The pieces of ∂C_i on the boundary of the covered union (each kept by one robot).

    Attributes
    ----------
    segments : ndarray, shape (s, 2, 2)
        Exposed straight pieces, oriented with C_i on the left.
    labels : ndarray, shape (s,)
        The edge of ∂A each lies on, or ``FRONTIER`` (then it belongs to P_i, eq. 16).
    arcs : ndarray, shape (a, 2)
        Exposed arcs of circle i, angle intervals: ∂V_i ∩ ∂B_i of eq. (22).
    """

    center: np.ndarray
    radius: float
    segments: np.ndarray
    labels: np.ndarray
    arcs: np.ndarray
    origin: np.ndarray = None  # per segment, the VP_i edge (by its first vertex) it lies on


@dataclass(frozen=True, eq=False)
class Packed:
    """Visibility polygons, centres and radii of several robots in the flat form of ``sim.geometry.kernels``."""

    cx: np.ndarray
    cy: np.ndarray
    cr: np.ndarray
    V: np.ndarray
    L: np.ndarray
    vstart: np.ndarray


def pack(visibilities, radii) -> Packed:
    """Pack visibility polygons and radii (already effective: no inf) for the kernels."""
    vis = list(visibilities)
    cr = np.asarray(radii, float).reshape(-1)
    if not vis:
        none = np.empty(0)
        return Packed(none, none, cr, np.empty((0, 2)), np.empty(0, np.int64), np.zeros(1, np.int64))
    # this runs once per robot and step in the laws: few numpy calls, each on a short list
    pts = np.concatenate([v.point for v in vis]).astype(float, copy=False)
    starts = [0]
    starts.extend(itertools.accumulate(len(v.vertices) for v in vis))
    V = np.concatenate([v.vertices for v in vis]).astype(float, copy=False)
    L = np.concatenate([v.labels for v in vis]).astype(np.int64, copy=False)
    return Packed(pts[0::2].copy(), pts[1::2].copy(), cr, V, L, np.array(starts, np.int64))


def exposed_boundary(packed: Packed, i: int, neighbours, scale: float = 1.0) -> Exposed:
    """The pieces of ∂C_i that no other visibility disc covers.

    Parameters
    ----------
    packed : Packed
        The robots' visibility polygons and radii (see :func:`pack`).
    i : int
        The robot, an index into ``packed``.
    neighbours : array_like of int
        Indices (into ``packed``) of the robots whose discs may overlap C_i.
        Lower indices win ties on shared boundary pieces.
    scale : float
        A length of the order of A's diameter; the side tests step ``LENGTH_TOL``·scale
        off each piece to decide which side is covered.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> packed = pack([visibility(env, (1.5, 2.0)), visibility(env, (2.5, 2.0))], [1.0, 1.0])
    >>> ex = exposed_boundary(packed, 0, [1])
    >>> ex.arcs.round(12).tolist()  # the arc of circle 0 outside circle 1, split at ±π
    [[-3.14159265359, -1.047197551197], [1.047197551197, 3.14159265359]]
    """
    nbs = np.asarray(neighbours, dtype=np.int64).reshape(-1)
    p = packed
    seg, lab, org, arcs = exposed_one(i, nbs, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, LENGTH_TOL * scale)
    return Exposed(np.array([p.cx[i], p.cy[i]]), float(p.cr[i]), seg, lab, arcs, org - p.vstart[i])


def unlimited_radius(env: Environment) -> float:
    """R_∞ = 2·diam(A): a disc this large about any point of A holds all of A, so a sensor is unlimited.

    :func:`validate_robots` turns every radius at least R_∞ into ``inf``, and
    the power distance uses R_∞ for every unlimited sensor (study 5).

    Examples
    --------
    >>> unlimited_radius(Environment([(0, 0), (3, 0), (3, 4), (0, 4)]))
    10.0
    """
    return 2.0 * env.diameter


def effective_radii(env: Environment, radii) -> np.ndarray:
    """Radii with ``inf``, and every radius beyond R_∞, replaced by R_∞ = 2·diam(A) (study 5).

    R_∞ exceeds diam(conv A), so the disc still holds all of A, and every
    unlimited sensor weighs the same in the power distance.
    """
    r = np.asarray(radii, dtype=float)
    big = unlimited_radius(env)
    return np.where(r >= big, big, r)


def validate_robots(env: Environment, positions, radii) -> tuple[np.ndarray, np.ndarray]:
    """Check robot positions and radii; return them as float arrays, radii ≥ R_∞ as ``inf``.

    A radius at least :func:`unlimited_radius` (R_∞) covers all of A from any
    point of A: it is returned as ``inf``, an unlimited sensor, so a huge finite
    radius gives the same H, cells and motion as ``"inf"``.  Raises :class:`sim.errors.InvalidRobots` (a ``ValueError``) naming the robot
    for a NaN position, a position outside A, or a radius that is not positive.

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> validate_robots(env, [(0.5, 0.5)], [0.0])
    Traceback (most recent call last):
    ...
    sim.errors.InvalidRobots: robot 0: sensing radius must be positive, got 0.0
    """
    x = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if x.ndim != 2 or x.shape[1] != 2:
        raise InvalidRobots(f"positions must have shape (n, 2), got {x.shape}")
    if len(r) != len(x):
        raise InvalidRobots(f"{len(x)} positions but {len(r)} radii")
    finite = np.isfinite(x).all(axis=1)
    inside = np.zeros(len(x), dtype=bool)
    inside[finite] = shapely.intersects_xy(env.polygon, x[finite, 0], x[finite, 1])
    for i in np.flatnonzero(~(finite & (r > 0) & inside)):
        p, ri = x[i], r[i]
        if not finite[i]:
            raise InvalidRobots(f"robot {i}: position {p.tolist()} is not finite")
        if not (ri > 0):
            raise InvalidRobots(f"robot {i}: sensing radius must be positive, got {ri}")
        raise InvalidRobots(f"robot {i}: position {p.tolist()} is outside the environment {env.name!r}")
    return x, np.where(r >= unlimited_radius(env), math.inf, r)


def robot_visibility(env: Environment, position, i: int) -> Visibility:
    """VP_i of robot i; an error from :func:`sim.geometry.visibility.visibility` is restated for the robot."""
    try:
        return visibility(env, position)
    except ValueError as exc:
        raise InvalidRobots(f"robot {i}: {exc}") from None


def robot_visibilities(env: Environment, positions, radii, ids=None) -> list[Visibility]:
    """Every VP_i, exact within robot i's (effective) radius: range-limited in large environments.

    An error is restated for the first robot it concerns, as :func:`robot_visibility` does;
    ``ids`` are the robots' labels in messages (default 0, 1, ...).
    """
    x = np.asarray(positions, dtype=float)
    try:
        return visibilities(env, x, radii)
    except ValueError:
        labels = range(len(x)) if ids is None else ids
        return [robot_visibility(env, p, i) for i, p in zip(labels, x, strict=True)]


def _prepare(env, positions, radii, visibilities=None):
    x, r = validate_robots(env, positions, radii)
    r = effective_radii(env, r)
    vis = visibilities or robot_visibilities(env, x, r)
    return x, r, vis, pack(vis, r)


def exposed_all(env: Environment, positions, radii, visibilities=None) -> list[Exposed]:
    """The exposed boundary pieces of every robot's visibility disc."""
    x, r, _vis_list, packed = _prepare(env, positions, radii, visibilities)
    ptr, idx = overlap_lists(x, r)
    return [exposed_boundary(packed, i, idx[ptr[i] : ptr[i + 1]], env.diameter) for i in range(len(x))]


def coverage(env: Environment, positions, radii, density: Density | None = None, visibilities=None) -> float:
    """H(X) (eq. 2): the φ-weighted area covered by the visibility discs.

    With the default uniform density φ = 1/|A| it is the covered fraction of A.

    Parameters
    ----------
    env : Environment
    positions : array_like, shape (n, 2)
    radii : array_like, shape (n,)
        Sensing radii; ``math.inf`` for unlimited sensors.
    density : Density or callable, optional
        A density (``∫_A φ = 1``; see :func:`gaussian_mixture`), or any
        vectorised callable φ(x, y) ≥ 0, which is normalised over A.  Its
        integral is taken by Gauss–Legendre quadrature along the exact boundary
        pieces (Green's theorem), closed form in x for Gaussian mixtures.
    visibilities : sequence of Visibility, optional
        The robots' visibility polygons, when already computed.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> h = coverage(env, [(1.5, 2.0), (2.5, 2.0)], [1.0, 1.0])
    >>> lens = 2 * math.acos(0.5) - 2 * 0.5 * math.sqrt(1 - 0.25)  # overlap of two unit discs, d = 1
    >>> abs(h * 16 - (2 * math.pi - lens)) < 1e-12
    True
    """
    o = env.outer.mean(axis=0)
    density = as_density(env, density)
    if density is None:
        x, r, _vis_list, p = _prepare(env, positions, radii, visibilities)
        ptr, idx = overlap_lists(x, r)
        eps = LENGTH_TOL * env.diameter
        area = uniform_union_area(ptr, idx, p.cx, p.cy, p.cr, p.V, p.L, p.vstart, eps, o[0], o[1])
        return area / env.area
    exposed = exposed_all(env, positions, radii, visibilities)
    total = 0.0
    for ex in exposed:
        total += segments_integral(density, ex.segments[:, 0], ex.segments[:, 1])
        if len(ex.arcs):
            total += arcs_integral(density, ex.center, ex.radius, ex.arcs)
    return total


def max_coverage(env: Environment, radii) -> float:
    """C_max = min(Σ|B_i| / |A|, 1), the bound of Section 4 (unlimited radii give 1).

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> round(max_coverage(env, [0.2, 0.3]), 12) == round(math.pi * 0.13, 12)
    True
    """
    r = np.asarray(radii, dtype=float)
    if np.isinf(r).any():
        return 1.0
    return float(min(math.pi * float(np.sum(r * r)) / env.area, 1.0))
