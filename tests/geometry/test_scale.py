"""A thousand robots in a 256-room building: H from local pieces is the sum of the cells (Lemma 5)."""

from __future__ import annotations

import numpy as np

from sim.geometry import cells, coverage, office_grid, room_points
from sim.geometry.visibility import visibilities, visibility


def test_lemma5_at_a_thousand_robots():
    """H·|A| = Σ|V_i| (Lemma 5) for 1024 robots, H from the exposed pieces of each robot's disc.

    The two sides are different sums of exact pieces (Green's theorem over ∂(∪ C_i) against the
    cells' boundaries, each about its own origin), so they agree to round-off: 1e-9 relative leaves
    room for ~10^4 pieces of rounding in each.
    """
    env = office_grid(16)
    rng = np.random.default_rng(2015)
    x = room_points(16, 16, 4, rng)
    r = rng.uniform(0.2, 0.35, len(x))
    vis = visibilities(env, x, r)
    h = coverage(env, x, r, visibilities=vis)
    total = sum(c.area for c in cells(env, x, r, vis))
    assert abs(h * env.area - total) <= 1e-9 * total
    # and the H of the range-limited polygons is the H of the full ones, to round-off (their discs
    # agree but for the last bits of the arcs, see test_range_limited)
    full = [visibility(env, p) for p in x[:64]]
    h_full = coverage(env, x[:64], r[:64], visibilities=full)
    assert abs(coverage(env, x[:64], r[:64], visibilities=vis[:64]) - h_full) <= 1e-12 * h_full


def test_cells_know_the_robots_of_their_communication_disc():
    """Cell.known is B_c^i (eq. 12), found through the grid; the oracle is the dense distance matrix."""
    env = office_grid(6)
    rng = np.random.default_rng(7)
    x = room_points(6, 6, 4, rng)
    r = rng.uniform(0.2, 0.35, len(x))
    d = np.hypot(x[:, None, 0] - x[None, :, 0], x[:, None, 1] - x[None, :, 1])
    for i, c in enumerate(cells(env, x, r)):
        want = [j for j in np.flatnonzero(d[i] <= r[i] + r.max()) if j != i]
        assert list(c.known) == want
