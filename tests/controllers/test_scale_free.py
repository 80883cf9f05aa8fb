"""No law carries a length: the gain is a rate on the gradient of the covered area, the command
scales with the map, and a kinematic rollout gives the same H(t) at every scale."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import controllers
from controllers.base import local_views
from controllers.rollout import rollout
from sim.geometry import Environment, coverage, gaussian_mixture

# Two rooms joined by two doors, area 8 (a Table-1-like set-up: the paper's ten radii and two of 0.5).
ROOMS = [(0, 0), (1.45, 0), (1.45, 1.5), (1.6, 1.5), (1.6, 0), (4.5, 0), (4.5, 2.4), (3.05, 2.4)]
ROOMS += [(3.05, 0.9), (2.9, 0.9), (2.9, 2.4), (0, 2.4)]
RADII = [0.74, 0.42, 0.47, 0.48, 0.5, 0.55, 0.58, 0.62, 0.67, 0.18, 0.5, 0.5]
STARTS = [(0.4, 0.4), (1.0, 0.5), (0.5, 1.2), (1.1, 1.9), (2.0, 0.5), (2.4, 1.2), (2.2, 2.0), (3.5, 0.5)]
STARTS += [(4.0, 1.4), (3.6, 2.0), (0.3, 2.1), (2.6, 0.3)]


def _rooms(scale: float) -> Environment:
    k = math.sqrt(8.0 / Environment(ROOMS).area)
    return Environment(np.array(ROOMS) * k * scale, name="rooms")


def _swarm(scale: float):
    env = _rooms(scale)
    k = math.sqrt(8.0 / Environment(ROOMS).area)
    return env, np.array(STARTS) * k * scale, np.array(RADII) * scale


def _covered_area_gradient_fd(env, x, r, i, density=None, h=1e-6):
    """Central differences of |A| · H (the covered area, or the φ-weighted area |A| ∫ φ)."""
    g = np.zeros(2)
    for k in range(2):
        plus, minus = x.copy(), x.copy()
        plus[i, k] += h
        minus[i, k] -= h
        g[k] = env.area * (coverage(env, plus, r, density) - coverage(env, minus, r, density)) / (2 * h)
    return g


@pytest.mark.parametrize("density", [False, True], ids=["uniform", "gaussian"])
def test_the_gain_multiplies_the_gradient_of_the_covered_area(density):
    env, x, r = _swarm(1.0)
    phi = gaussian_mixture(env, [(1.0, 1.0), (3.5, 1.5)], [0.6, 0.8]) if density else None
    law = controllers.make("visibility-power", {"gain": 0.7, "max_turn_rate": math.inf})
    for i, view in enumerate(local_views(env, x, r, phi)):
        expected = 0.7 * _covered_area_gradient_fd(env, x, r, i, phi)
        # central differences: truncation O(h²) and round-off ~1e-16 · |A| / h = 1e-9 of the area's scale
        np.testing.assert_allclose(law(view), expected, rtol=1e-5, atol=1e-6)


def test_the_uniform_law_does_not_use_the_area():
    """Remark 3: with φ uniform the law is computed from the local view alone, |A| included."""
    env, x, r = _swarm(1.0)
    law = controllers.make("visibility-power")
    for view in local_views(env, x, r):
        u = law(view)
        assert np.array_equal(law(dataclasses.replace(view, area=123.0)), u)


@pytest.mark.parametrize("kind", sorted(controllers.KINDS))
def test_the_command_scales_with_the_map(kind):
    """u(s x; s A, s r) = s u(x; A, r): to round-off, bit for bit for a power of two (gradient laws)."""
    ref_env, x, r = _swarm(1.0)
    if kind == "unlimited-visibility":
        # two unlimited sensors in different rooms (twelve would see all of A between them)
        x, r = x[[0, 7]], np.full(2, math.inf)
    radii = r
    ref = [
        controllers.make(kind, {"env": ref_env} if kind in ("euclidean-power", "geodesic-power") else {})(v)
        for v in local_views(ref_env, x, radii)
    ]
    assert np.abs(ref).max() > 1e-2 * ref_env.diameter  # real commands, not round-off
    for s in (2.0, 0.01, 40.0, 1000.0):
        env = _rooms(s)
        law = controllers.make(kind, {"env": env} if kind in ("euclidean-power", "geodesic-power") else {})
        u = np.array([law(v) for v in local_views(env, x * s, radii * s)])
        if s == 2.0 and kind != "visibility-voronoi-lloyd":
            # (the Lloyd law's centroids come from GEOS, whose sums are not exact under scaling)
            np.testing.assert_array_equal(u / s, ref)
        else:
            scale = np.abs(ref).max()
            np.testing.assert_allclose(u / s, ref, rtol=0, atol=1e-12 * scale)


def test_a_kinematic_rollout_gives_the_same_H_at_every_scale():
    """H(t) over 10 s of the default law: to 1e-9 at s = 0.01, 40, 1000 (measured ≤ 2.7e-15 here; the
    law can amplify round-off where robots meet kinks of H, up to 3e-10 in other 10 s runs), bit for
    bit at powers of two."""
    env, x, r = _swarm(1.0)
    ref = rollout(env, x, r, controllers.make("visibility-power"), steps=200, dt=0.05).coverage
    assert ref[-1] - ref[0] > 0.05  # the robots did spread (measured: H rose by 0.104)
    for s in (0.01, 40.0, 1000.0, 2.0, 1.0 / 64):
        env, xs, rs = _swarm(s)
        h = rollout(env, xs, rs, controllers.make("visibility-power"), steps=200, dt=0.05).coverage
        if math.log2(s).is_integer():
            np.testing.assert_array_equal(h, ref)
        else:
            assert np.abs(h - ref).max() <= 1e-9, s
