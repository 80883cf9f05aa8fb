"""Generated buildings: an office grid of square rooms joined by doors, and points spread over its rooms.

The grid has ``nx × ny`` rooms of side 1 (centre to centre).  The walls between
rooms are ``wall`` thick and each has one door of width ``door`` in its middle;
the outer wall is ∂A itself.  Where walls cross, inside the building, they form
a plus-shaped hole of 12 vertices; where an inner wall meets the outer one, a
notch of 4 vertices, so the building has 12·(nx − 1)(ny − 1) + 8·(nx + ny) − 12
vertices (4 rooms: 32; 256 rooms: 2944).  Every coordinate is a multiple of
1/64 for the defaults, so the vertices are exact in binary.

Examples
--------
>>> env = office_grid(2)
>>> len(env.vertices), len(env.holes), env.name
(32, 1, 'office2x2')
>>> x = room_points(2, 2, 4, np.random.default_rng(0))
>>> x.shape, all(env.contains(p) for p in x)
((16, 2), True)
"""

from __future__ import annotations

import numpy as np

from sim.errors import InvalidParameter
from sim.geometry.environment import Environment

__all__ = ["office_grid", "room_points"]


def _check_rooms(owner: str, nx, ny) -> None:
    for key, v in (("nx", nx), ("ny", ny)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise InvalidParameter(owner, key, f"must be a whole number of rooms >= 1, got {v!r}")


def office_grid(nx: int, ny: int | None = None, *, wall: float = 1 / 16, door: float = 1 / 4) -> Environment:
    """The office grid of ``nx × ny`` rooms (``ny`` defaults to ``nx``); see the module notes.

    Examples
    --------
    >>> round(office_grid(3, 1).area, 6)  # three rooms in a row: two walls, two doors
    2.90625
    """
    ny = nx if ny is None else ny
    _check_rooms("office_grid", nx, ny)
    if not (0 < wall < 1 and 0 < door and wall + door < 1):
        raise InvalidParameter(
            "office_grid", "door", f"wall {wall!r} and door {door!r} must be positive and sum to less than 1"
        )
    h = wall / 2
    a = (1 - door) / 2  # the wall from a crossing to the door beside it
    ring = [(0.0, 0.0)]
    ring += [p for i in range(1, nx) for p in ((i - h, 0), (i - h, a), (i + h, a), (i + h, 0))]
    ring.append((nx, 0.0))
    ring += [p for j in range(1, ny) for p in ((nx, j - h), (nx - a, j - h), (nx - a, j + h), (nx, j + h))]
    ring.append((nx, ny))
    ring += [
        p for i in range(nx - 1, 0, -1) for p in ((i + h, ny), (i + h, ny - a), (i - h, ny - a), (i - h, ny))
    ]
    ring.append((0.0, ny))
    ring += [p for j in range(ny - 1, 0, -1) for p in ((0, j + h), (a, j + h), (a, j - h), (0, j - h))]
    # the plus-shaped hole where the walls cross at (i, j), counter-clockwise from its right arm
    plus = np.array(
        [
            (h, -h),
            (a, -h),
            (a, h),
            (h, h),
            (h, a),
            (-h, a),
            (-h, h),
            (-a, h),
            (-a, -h),
            (-h, -h),
            (-h, -a),
            (h, -a),
        ]
    )
    holes = [plus + np.array([i, j]) for i in range(1, nx) for j in range(1, ny)]
    return Environment(ring, holes, name=f"office{nx}x{ny}")


def room_points(
    nx: int, ny: int, per_room: int, rng: np.random.Generator, *, margin: float = 0.05, wall=1 / 16
):
    """``per_room`` uniform random points in every room of an office grid, room after room (row by row).

    Each point lies at least ``margin`` from the room's walls.  Returns an array (nx·ny·per_room, 2).
    """
    _check_rooms("room_points", nx, ny)
    if not 0 <= margin < 0.5 - wall / 2:
        raise InvalidParameter("room_points", "margin", f"must be in [0, {0.5 - wall / 2}), got {margin!r}")
    lo = wall / 2 + margin
    out = [
        rng.uniform((i + lo, j + lo), (i + 1 - lo, j + 1 - lo), (per_room, 2))
        for j in range(ny)
        for i in range(nx)
    ]
    return np.concatenate(out).reshape(-1, 2)
