"""The office-grid generator: vertex counts, area and doors by closed form; points inside their rooms."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from sim.geometry import office_grid, room_points


@pytest.mark.parametrize(("nx", "ny"), [(1, 1), (2, 2), (3, 1), (4, 3), (16, 16)])
def test_counts_and_area(nx, ny):
    env = office_grid(nx, ny)
    # a plus-shaped hole (12 vertices) per inner crossing, a notch (4) per inner wall end, 4 corners
    assert len(env.holes) == (nx - 1) * (ny - 1)
    assert len(env.vertices) == 12 * (nx - 1) * (ny - 1) + 4 * (nx - 1 + ny - 1) * 2 + 4
    # inner walls: (nx - 1) columns and (ny - 1) rows, each 1/16 thick, with a 1/4 door per room side
    walls = ((nx - 1) * ny + (ny - 1) * nx) * (1 - 1 / 4) / 16 - (nx - 1) * (ny - 1) / 256
    assert env.area == pytest.approx(nx * ny - walls, rel=1e-12)


def test_rooms_are_joined_by_doors():
    env = office_grid(3)
    # the door between rooms (0, 0) and (1, 0) is open; the wall beside it is not
    assert env.polygon.covers(shapely.LineString([(0.5, 0.5), (1.5, 0.5)]))
    assert not env.polygon.covers(shapely.LineString([(0.5, 0.2), (1.5, 0.2)]))


def test_room_points_lie_in_their_rooms():
    env = office_grid(4, 3)
    x = room_points(4, 3, 5, np.random.default_rng(1), margin=0.05)
    assert x.shape == (60, 2)
    rooms = np.floor(x).astype(int)
    expect = np.repeat([(i, j) for j in range(3) for i in range(4)], 5, axis=0)
    assert np.array_equal(rooms, expect)
    assert all(env.contains(p) and env.boundary_distance(p) >= 0.05 for p in x)


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="nx must be a whole number of rooms >= 1, got 0"):
        office_grid(0)
    with pytest.raises(ValueError, match="door"):
        office_grid(2, wall=0.5, door=0.6)
