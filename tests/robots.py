"""Random robot configurations on the catalogue environments, shared by the control-layer tests."""

from __future__ import annotations

import math

import numpy as np
import shapely


def random_points(env, n, rng, min_wall=0.0):
    """n points uniformly in A, at least ``min_wall`` from ∂A."""
    x0, y0, x1, y1 = env.bounds
    out = []
    while len(out) < n:
        p = rng.uniform((x0, y0), (x1, y1))
        if shapely.contains_xy(env.polygon, *p) and env.boundary_distance(p) > min_wall:
            out.append(p)
    return np.array(out)


def random_configuration(env, rng, n_max=7, infinite=True):
    """Positions and heterogeneous radii scaled to the environment; sometimes an unlimited sensor."""
    n = int(rng.integers(1, n_max + 1))
    x = random_points(env, n, rng, min_wall=1e-3 * env.diameter)
    scale = math.sqrt(env.area / n)
    r = rng.uniform(0.15, 0.9, n) * scale
    if infinite and rng.random() < 0.2:
        r[rng.integers(n)] = math.inf
    return x, r
