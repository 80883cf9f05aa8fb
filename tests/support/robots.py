"""Random robot configurations on the catalogue environments, shared by the control-layer tests."""

from __future__ import annotations

import math

import numpy as np

from sim.geometry.sampling import uniform_points


def random_configuration(env, rng, n_max=7, infinite=True):
    """Positions and heterogeneous radii scaled to the environment; sometimes an unlimited sensor."""
    n = int(rng.integers(1, n_max + 1))
    x = uniform_points(env, n, rng, margin=1e-3 * env.diameter)
    scale = math.sqrt(env.area / n)
    r = rng.uniform(0.15, 0.9, n) * scale
    if infinite and rng.random() < 0.2:
        r[rng.integers(n)] = math.inf
    return x, r


def packed_cluster(env, n, rng, spacing):
    """n robots on a tight random cluster in A, ``spacing`` apart about a random centre (most
    discs nested in their neighbours'), each at least 1e-3·diam(A) from ∂A."""
    c = uniform_points(env, 1, rng, margin=0.01 * env.diameter)[0]
    pts = []
    while len(pts) < n:
        p = c + rng.normal(size=2) * spacing
        if env.contains(p) and env.boundary_distance(p) > 1e-3 * env.diameter:
            pts.append(p)
    return np.array(pts)
