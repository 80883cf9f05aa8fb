"""A robot's local view as fixed-size arrays: the map scale, the pad sizes, the spaces and the encoder.

Lengths are divided by the map scale L (:func:`map_scale`), the power of two
at or above diam(A).  A power of two because dividing or multiplying by it is
exact in floating point: an action a = u / V (V = :data:`SPEED_FRACTION` · L
per second) gives back exactly the velocity u, so a law driven through the
environments moves the robots bit for bit as :meth:`sim.world.World.run` does.

One robot's observation (a :class:`gymnasium.spaces.Dict`, float32 boxes):

===================  ==========  =====================================================
key                  shape       content
===================  ==========  =====================================================
``position``         (2,)        (x_i − c) / L, c the centre of A's bounding box; in [−½, ½]
``radius``           (1,)        r_i / L (an unlimited sensor has R_∞ = 2 diam(A))
``vp``               (K, 2)      VP_i's vertices, counter-clockwise, (v − x_i) / L; 0 past the end
``vp_frontier``      (K,)        1 where the edge from vertex k to k + 1 is a frontier (eq. 16)
``vp_mask``          (K,)        1 for the real vertices
``neighbours``       (M, 2)      (x_j − x_i) / L for j ∈ B_c^i (eq. 12), nearest first
``neighbour_radii``  (M,)        r_j / L
``neighbour_mask``   (M,)        1 for the real neighbours
===================  ==========  =====================================================

K is a bound on the vertex count of any visibility polygon in A
(:func:`vertex_bound`); M is n − 1 unless the caller caps it (then the M
nearest neighbours are kept).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from sim.errors import InvalidParameter, WorldError
from sim.geometry import FRONTIER, Environment, effective_radii
from sim.world import MIN_RAYS

__all__ = [
    "SPEED_FRACTION",
    "Layout",
    "encode",
    "map_scale",
    "unstack",
    "vertex_bound",
]

SPEED_FRACTION = 0.25
"""An action component of 1 is a velocity of SPEED_FRACTION · L per second (a power of two, so exact)."""


def map_scale(env: Environment) -> float:
    """L, the smallest power of two ≥ diam(A): the unit of every length in an observation.

    Examples
    --------
    >>> map_scale(Environment([(0, 0), (3, 0), (3, 3), (0, 3)]))  # diameter 3√2 = 4.24
    8.0
    >>> map_scale(Environment([(0, 0), (4, 0), (2, 1)]))  # diameter exactly 4
    4.0
    """
    mantissa, exponent = math.frexp(env.diameter)
    return math.ldexp(1.0, exponent - 1 if mantissa == 0.5 else exponent)


def vertex_bound(env: Environment, sensing: str = "analytic", rays: int = MIN_RAYS) -> int:
    """K, the most vertices a robot's visibility polygon can have.

    Analytic: every vertex of VP is a vertex of ∂A, the far end of the one
    frontier a vertex of ∂A can cast, or the robot itself when it stands on
    ∂A, so at most 2·v + 1 for v vertices of ∂A.  From K rays
    (:func:`sim.world.rays_to_visibility`): one hit per ray plus at most one
    inserted corner or jump point after it, so at most 2·K.

    Examples
    --------
    >>> ell = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> vertex_bound(ell), vertex_bound(ell, "rays", 360)
    (13, 720)
    """
    if sensing == "rays":
        return 2 * int(rays)
    return 2 * len(env.vertices) + 1


@dataclass(frozen=True)
class Layout:
    """The fixed sizes and scales of the observations of one scenario.

    Attributes
    ----------
    scale : float
        L of :func:`map_scale`.
    centre : ndarray, shape (2,)
        c, the centre of A's bounding box.
    vertices : int
        K, the VP pad size (:func:`vertex_bound`).
    neighbours : int
        M, the neighbour pad size.
    radius_high : float
        The largest r / L of the swarm (the upper bound of the radius boxes).

    Examples
    --------
    >>> ell = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> lay = Layout.of(ell, [0.5, float("inf")])
    >>> lay.scale, lay.centre.tolist(), lay.vertices, lay.neighbours, lay.radius_high
    (4.0, [1.0, 1.0], 13, 1, 1.4142135623730951)
    """

    scale: float
    centre: np.ndarray
    vertices: int
    neighbours: int
    radius_high: float

    @classmethod
    def of(cls, env, radii, *, sensing="analytic", rays=MIN_RAYS, max_neighbours=None) -> Layout:
        """The layout for robots of ``radii`` in ``env``; ``max_neighbours`` caps M (``None``: n − 1)."""
        n = len(radii)
        m = n - 1
        if max_neighbours is not None:
            if isinstance(max_neighbours, bool) or not isinstance(max_neighbours, int) or max_neighbours < 0:
                raise InvalidParameter(
                    "coverage env",
                    "max_neighbours",
                    f"must be an integer >= 0 or None, got {max_neighbours!r}",
                )
            m = min(m, max_neighbours)
        x0, y0, x1, y1 = env.bounds
        scale = map_scale(env)
        return cls(
            scale=scale,
            centre=np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1)]),
            vertices=vertex_bound(env, sensing, rays),
            neighbours=m,
            radius_high=float(np.max(effective_radii(env, radii))) / scale,
        )

    def space(self) -> spaces.Dict:
        """One robot's observation space (a new object on every call)."""
        return spaces.Dict({key: _space(low, high, shape) for key, (low, high, shape) in self.bounds()})

    def stacked_space(self, n: int) -> spaces.Dict:
        """The observation space of all ``n`` robots at once: every array with a leading axis of n."""
        return spaces.Dict({key: _space(low, high, (n, *shape)) for key, (low, high, shape) in self.bounds()})

    def bounds(self):
        """``(key, (low, high, shape))`` of one robot's observation; ``low = None`` marks binary flags."""
        k, m, r = self.vertices, self.neighbours, self.radius_high
        return (
            ("position", (-0.5, 0.5, (2,))),
            ("radius", (0.0, r, (1,))),
            ("vp", (-1.0, 1.0, (k, 2))),
            ("vp_frontier", (None, None, (k,))),
            ("vp_mask", (None, None, (k,))),
            ("neighbours", (-1.0, 1.0, (m, 2))),
            ("neighbour_radii", (0.0, r, (m,))),
            ("neighbour_mask", (None, None, (m,))),
        )


def _space(low, high, shape):
    """A float32 box from float64 bounds (cast once, as the encoder casts), or binary flags."""
    if low is None:
        return spaces.MultiBinary(shape)
    return spaces.Box(np.float32(low), np.float32(high), shape, np.float32)


def encode(views, layout: Layout) -> dict:
    """The observations (see the module table) of the robots of ``views``, stacked along a leading axis.

    ``views`` are :class:`controllers.base.LocalView` objects; row i of every
    array is the observation of ``views[i]`` (:func:`unstack` splits them).
    Values are clipped to their boxes before the float32 cast: a ray-built
    vertex can lie a rounding error outside A.

    Examples
    --------
    >>> from controllers.base import local_views
    >>> ell = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> views = local_views(ell, [(0.5, 0.5), (1.5, 0.5), (0.5, 1.5)], [0.6, 0.4, 0.5])
    >>> obs = unstack(encode(views, Layout.of(ell, [0.6, 0.4, 0.5])))[1]
    >>> obs["position"].tolist(), int(obs["vp_mask"].sum()), int(obs["vp_frontier"].sum())
    ([0.125, -0.125], 5, 1)
    >>> obs["neighbours"].tolist(), obs["neighbour_mask"].tolist()  # robot 2 is 1.41 away > 0.4 + 0.6
    ([[-0.25, 0.0], [0.0, 0.0]], [1, 0])
    """
    n, k_max, m_max = len(views), layout.vertices, layout.neighbours
    x = np.array([v.position for v in views], dtype=float).reshape(n, 2)
    out = {
        "position": x - layout.centre,
        "radius": np.array([[v.radius] for v in views], dtype=float).reshape(n, 1),
        "vp": np.zeros((n, k_max, 2)),
        "vp_frontier": np.zeros((n, k_max), np.int8),
        "vp_mask": np.zeros((n, k_max), np.int8),
        "neighbours": np.zeros((n, m_max, 2)),
        "neighbour_radii": np.zeros((n, m_max)),
        "neighbour_mask": np.zeros((n, m_max), np.int8),
    }
    for i, view in enumerate(views):
        vis = view.visibility
        k = len(vis.vertices)
        if k > k_max:
            raise WorldError(
                f"robot {view.index}: its visibility polygon has {k} vertices, more than the bound K = {k_max}"
            )
        out["vp"][i, :k] = vis.vertices - x[i]
        out["vp_frontier"][i, :k] = vis.labels == FRONTIER
        out["vp_mask"][i, :k] = 1
        if len(view.neighbour_ids) and m_max:
            rel = np.asarray(view.neighbour_positions, dtype=float) - x[i]
            order = np.argsort(np.hypot(rel[:, 0], rel[:, 1]), kind="stable")[:m_max]
            m = len(order)
            out["neighbours"][i, :m] = rel[order]
            out["neighbour_radii"][i, :m] = np.asarray(view.neighbour_radii, dtype=float)[order]
            out["neighbour_mask"][i, :m] = 1
    for key, (low, high, _) in layout.bounds():
        if low is not None:
            out[key] = np.clip(out[key] / layout.scale, low, high).astype(np.float32)
    return out


def unstack(stacked: dict) -> list[dict]:
    """The per-robot observations of :func:`encode`'s arrays (views into them, one dict per robot)."""
    n = len(stacked["position"])
    return [{key: value[i] for key, value in stacked.items()} for i in range(n)]
