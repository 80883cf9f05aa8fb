"""Domains whose rings touch at points (pinches), as floor plans have wherever two walls meet at a corner.

Each is valid for shapely (``shapely.is_valid``), and was refused before touching rings were accepted.
Coordinates are dyadic rationals, so "a vertex exactly on an edge" means what it says in floating point.

``PINCHES[name]`` is ``(outer, holes)``; :func:`pinch_domain` builds the :class:`Environment`, and
:func:`pinch_points` gives query points on, near and around each pinch: the pinch itself, points at
distances 1e-9 to 0.25 around it (those inside A), and points on the walls leaving it.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sim.geometry.environment import Environment

__all__ = ["PINCHES", "pinch_domain", "pinch_points", "pinch_vertices"]

_SQ = [(0, 0), (8, 0), (8, 8), (0, 8)]

PINCHES = {
    # a hole touching a convex corner of the outer ring
    "hole_at_outer_vertex": (_SQ, [[(0, 0), (2, 1), (1, 2)]]),
    # a hole's vertex in the middle of an outer edge (the edge is split there)
    "hole_at_outer_edge": (_SQ, [[(4, 0), (5, 2), (3, 2)]]),
    # two square pillars touching corner to corner
    "two_holes_at_a_point": (_SQ, [[(2, 2), (4, 2), (4, 4), (2, 4)], [(4, 4), (6, 4), (6, 6), (4, 6)]]),
    # a chain of three triangles, each touching the next at a vertex
    "chain_of_holes": (_SQ, [[(1, 3), (3, 3), (2, 4)], [(3, 3), (5, 3), (4, 4)], [(5, 3), (7, 3), (6, 4)]]),
    # two rooms: a wall from the left outer wall, a second wall touching its end, a door on the right
    "two_rooms": (_SQ, [[(0, 4), (3, 3.75), (3, 4.25)], [(3, 4.25), (6, 4), (6, 4.5)]]),
    # a T: a wall tip on another wall's edge, and a third wall standing on the second one's top edge
    "tee_walls": (
        _SQ,
        [
            [(0, 4), (3, 3.75), (3, 4.25)],
            [(3, 4), (6, 3.75), (6, 4.25)],
            [(4.5, 4.125), (4.75, 7), (4.25, 7)],
        ],
    ),
    # two thin spikes touching tip to tip: one wedge of A at the tip is wider than 180 degrees
    "spikes_tip_to_tip": (_SQ, [[(4, 4), (6, 7), (5.5, 7.5)], [(4, 4), (1, 6), (1.5, 6.5)]]),
    # an L-shaped office whose inner corner is touched by a pillar (a reflex vertex that is a pinch)
    "l_office_pillar": (
        [(0, 0), (8, 0), (8, 4), (4, 4), (4, 8), (0, 8)],
        [[(4, 4), (3, 3), (3.5, 2.5)], [(1, 1), (2, 1), (2, 2)]],
    ),
}


@functools.cache
def pinch_domain(name: str) -> Environment:
    outer, holes = PINCHES[name]
    return Environment(outer, holes, name=name)


def pinch_vertices(env: Environment) -> np.ndarray:
    """The points that are vertices of two or more rings."""
    v, counts = np.unique(env.vertices, axis=0, return_counts=True)
    return v[counts > 1]


def pinch_points(
    env: Environment, radii=(1e-9, 1e-6, 1e-3, 0.25), directions=8
) -> list[tuple[str, np.ndarray]]:
    """(kind, point) pairs at and around each pinch: ``at``, ``near<r>`` (inside A), ``wall<r>`` (on ∂A)."""
    out = []
    for P in pinch_vertices(env):
        out.append(("at", P.copy()))
        for r in radii:
            for k in range(directions):
                a = 2 * math.pi * k / directions + 0.1
                q = P + r * np.array([math.cos(a), math.sin(a)])
                if env.contains(q) and env.boundary_distance(q) > 0:
                    out.append((f"near{r:g}", q))
        # on each wall leaving the pinch, a dyadic fraction of the way along
        for e in env.edges:
            for a, b in (e, e[::-1]):
                if np.array_equal(a, P):
                    for f in (2.0**-30, 2.0**-10, 0.25):
                        out.append((f"wall{f:g}", a + f * (b - a)))
    return out
