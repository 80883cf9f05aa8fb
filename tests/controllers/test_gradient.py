"""The paper's gradient (eq. 29) against central differences of the exact H, and its special cases."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from controllers.base import local_view, local_views
from controllers.visibility_power import (
    VisibilityPowerController,
    _exposed,
    arc_term,
    frontier_term,
    gradient,
    local_gradient,
)
from sim.geometry.environment import Environment
from sim.geometry.partition import cells
from sim.geometry.union import coverage, effective_radii, gaussian_mixture
from sim.geometry.visibility import visibility
from tests.support.catalogue import CASES
from tests.support.oracle import central_differences
from tests.support.robots import random_configuration

H_STEP = 1e-6  # times diam(A): central differences' truncation ~h² and round-off ~1e-16/h, both ≪ 1e-4
AGREE = 1e-4  # the required relative agreement of ∂H/∂x_i with the central differences


def _fd(env, x, r, density, h):
    return central_differences(lambda y: coverage(env, y, r, density), x, h)


def _one_sided(env, x, r, density, i, k, h, sign):
    xp = x.copy()
    xp[i, k] += sign * h
    return sign * (coverage(env, xp, r, density) - coverage(env, x, r, density)) / h


def _relative_error(g, fd, env):
    # Relative to the largest component, floored at 1e-3/diam(A): when every robot is idle (H
    # saturated) fd is pure round-off, ~1e-16/h = 1e-10, and a relative error would be noise.
    return float(np.abs(g - fd).max() / max(np.abs(fd).max(), 1e-3 / env.diameter))


def _kinks_near(env, x, r, delta):
    """Non-differentiable events within ``delta`` of the configuration, by kind.

    H is piecewise smooth; its derivative jumps when a sensing circle passes a
    vertex of ∂A or a vertex of another robot's visibility polygon, when two
    circles become tangent, or when a frontier (a ray from x_i through a reflex
    vertex) sweeps across another vertex.
    """
    re = effective_radii(env, r)
    verts = env.vertices
    found = []
    for i, (p, ri) in enumerate(zip(x, re, strict=True)):
        d = np.hypot(*(verts - p).T)
        if np.isfinite(ri) and np.any(np.abs(d - ri) < delta):
            found.append(("circle through a vertex", i))
        for j in range(len(x)):
            if j != i:
                dij = math.hypot(*(x[j] - p))
                if abs(dij - (ri + re[j])) < delta or abs(dij - abs(ri - re[j])) < delta:
                    found.append(("tangent circles", i, j))
        # frontier through a vertex: two vertices seen from x_i in almost the same direction
        ang = np.arctan2(verts[:, 1] - p[1], verts[:, 0] - p[0])
        for a, b in itertools.combinations(range(len(verts)), 2):
            gap = abs((ang[a] - ang[b] + math.pi) % (2 * math.pi) - math.pi)
            if gap * min(d[a], d[b]) < delta and max(d[a], d[b]) > 0:
                found.append(("frontier through a vertex", i, a, b))
                break
        if env.boundary_distance(p) < delta:
            found.append(("robot on the boundary", i))
    return found


def _configs(n_per_case, seed):
    rng = np.random.default_rng(seed)
    for case in CASES:
        env = case.env
        for _ in range(n_per_case):
            yield case.name, env, *random_configuration(env, rng)


def _check(configs, density_of=None):
    results = []
    for name, env, x, r in configs:
        density = density_of(env) if density_of else None
        g = gradient(env, x, r, density)
        fd = _fd(env, x, r, density, H_STEP * env.diameter)
        results.append((name, env, x, r, density, g, fd, _relative_error(g, fd, env)))
    return results


def _explain(name, env, x, r, density, g, fd):
    """A disagreement must sit at a kink: a kink nearby, and g a one-sided derivative there."""
    kinks = _kinks_near(env, x, r, 100 * H_STEP * env.diameter)
    assert kinks, f"{name}: gradient disagrees with no kink nearby: x={x.tolist()} r={r.tolist()}"
    i, k = np.unravel_index(np.argmax(np.abs(g - fd)), g.shape)
    sides = [_one_sided(env, x, r, density, i, k, 1e-9 * env.diameter, s) for s in (1.0, -1.0)]
    scale = max(np.abs(fd).max(), 1e-12)
    # one-sided differences with a 1e-9 step carry round-off ~1e-16/1e-9 ≈ 1e-7 relative
    assert min(abs(g[i, k] - s) for s in sides) <= 1e-5 * scale, (name, kinks, g[i, k], sides)


def test_gradient_matches_central_differences_uniform():
    results = _check(_configs(21, seed=29))
    assert len(results) >= 200
    bad = [res for res in results if res[-1] > AGREE]
    assert len(bad) <= 0.02 * len(results), [(b[0], b[-1]) for b in bad]
    for name, env, x, r, density, g, fd, _ in bad:
        _explain(name, env, x, r, density, g, fd)


def test_gradient_matches_central_differences_gaussian_mixture():
    def density_of(env):
        x0, y0, x1, y1 = env.bounds
        means = [(x0 + 0.3 * (x1 - x0), y0 + 0.3 * (y1 - y0)), (x0 + 0.7 * (x1 - x0), y0 + 0.6 * (y1 - y0))]
        return gaussian_mixture(env, means, [0.25 * env.diameter, 0.15 * env.diameter], [1.0, 2.0])

    results = _check(_configs(6, seed=31), density_of)
    assert len(results) >= 60
    bad = [res for res in results if res[-1] > AGREE]
    assert len(bad) <= 0.02 * len(results) + 1, [(b[0], b[-1]) for b in bad]
    for name, env, x, r, density, g, fd, _ in bad:
        _explain(name, env, x, r, density, g, fd)


def test_convex_domain_reduces_to_eq33():
    """In a convex A there are no frontiers: u_i is the arc integral of Cortés et al. (eq. 33)."""
    env = Environment([(0, 0), (3, 0), (3, 2), (0, 2)])
    rng = np.random.default_rng(3)
    x = rng.uniform((0.2, 0.2), (2.8, 1.8), (6, 2))
    r = rng.uniform(0.3, 0.8, 6)
    for view in local_views(env, x, r):
        ex = _exposed(view)
        assert not np.any(frontier_term(ex, view, None, env.area))
        assert np.array_equal(local_gradient(view), arc_term(ex, None, env.area))
        # eq. 33 from the cell itself: ∫ n_o over ∂V_i ∩ ∂B_i, closed form on the cell's arcs
        c = cells(env, x, r)[view.index]
        t0, t1 = c.arcs[:, 0], c.arcs[:, 1]
        eq33 = (
            view.radius
            / env.area
            * np.array([np.sum(np.sin(t1) - np.sin(t0)), np.sum(np.cos(t0) - np.cos(t1))])
        )
        assert np.allclose(local_gradient(view), eq33, rtol=0, atol=1e-14)


def test_infinite_radius_reduces_to_eq34():
    """Unlimited sensors: no arc lies inside A, so only the frontier term of eq. (34) remains."""
    env = CASES[1].env  # L
    x = np.array([(0.25, 0.25), (0.75, 0.25)])
    views = local_views(env, x, [math.inf, math.inf])
    for view in views:
        ex = _exposed(view)
        assert len(ex.arcs) == 0
        assert np.array_equal(local_gradient(view), frontier_term(ex, view, None, env.area))
    law = VisibilityPowerController(unlimited=True)
    finite = local_views(env, x, [0.3, 0.3])
    assert np.array_equal(law(finite[0]), VisibilityPowerController()(views[0]))


def test_swallowed_node_has_zero_gradient():
    """A disc inside a bigger robot's disc has an empty cell and no exposed boundary (study 3's idle node)."""
    env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    x = np.array([(2.0, 2.0), (2.05, 2.0)])
    r = [1.0, 0.2]
    assert cells(env, x, r)[1].area == 0.0
    assert np.array_equal(gradient(env, x, r)[1], [0.0, 0.0])


@pytest.mark.parametrize("case", CASES, ids=str)
def test_locality(case):
    """u_i from every robot known equals u_i from only the robots in B_c^i."""
    env = case.env
    rng = np.random.default_rng(17)
    x, r = random_configuration(env, rng, n_max=10, infinite=False)
    law = VisibilityPowerController(gain=1.0, max_speed=10.0)
    for i in range(len(x)):
        view = local_view(env, x, r, i)
        everyone = _view_knowing_everyone(env, x, r, i)
        assert len(everyone.neighbour_ids) == len(x) - 1
        assert np.array_equal(law(view), law(everyone))


def _view_knowing_everyone(env, x, r, i):
    view = local_view(env, x, r, i)
    others = [j for j in range(len(x)) if j != i]
    return replace(
        view,
        neighbour_ids=tuple(others),
        neighbour_positions=x[others],
        neighbour_radii=effective_radii(env, r)[others],
        neighbour_visibility=tuple(visibility(env, x[j]) for j in others),
    )


@pytest.mark.parametrize(
    ("positions", "radii", "message"),
    [
        ([(0.5, 0.5), (5.0, 0.5)], [0.2, 0.2], "robot 1: position [5.0, 0.5] is outside"),
        ([(0.5, 0.5), (float("nan"), 0.5)], [0.2, 0.2], "robot 1: position [nan, 0.5] is not finite"),
        ([(0.5, 0.5), (0.6, 0.5)], [0.2, 0.0], "robot 1: sensing radius must be positive"),
        ([(0.5, 0.5), (0.6, 0.5)], [-1.0, 0.2], "robot 0: sensing radius must be positive"),
    ],
)
def test_bad_input_names_the_robot(positions, radii, message):
    env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        gradient(env, positions, radii)


def test_coincident_equal_robots_are_handled():
    """X ∈ S (eq. 13): the lower index keeps the cell, the other has none and does not move."""
    env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    x = np.array([(1.5, 2.0), (1.5, 2.0), (2.5, 2.0)])
    g = gradient(env, x, [0.8, 0.8, 0.5])
    assert np.array_equal(g[1], [0.0, 0.0])
    assert g[0][0] < 0  # the kept cell is pushed away from the overlapping robot on its right


def test_plain_callable_density_is_normalised_and_differentiated():
    """A vectorised callable φ(x, y) is normalised over A; H and eq. (29) follow it."""
    env = CASES[1].env  # L

    def phi(x, y):
        return 1.0 + 4.0 * x * x * y

    # generic radii: none of these circles is tangent to a wall
    x = np.array([(0.23, 0.27), (0.71, 0.22), (0.26, 1.03)])
    r = np.array([0.31, 0.26, 0.37])
    g = gradient(env, x, r, phi)
    fd = _fd(env, x, r, phi, H_STEP * env.diameter)
    assert _relative_error(g, fd, env) <= AGREE
    assert 0 < coverage(env, x, r, phi) < 1
