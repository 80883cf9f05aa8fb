"""Grid neighbour search against the all-pairs tests it replaces (the oracle is a dense distance matrix)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.geometry import communication_lists, overlap_lists


def _dense(x, threshold, strict):
    d = np.hypot(x[:, None, 0] - x[None, :, 0], x[:, None, 1] - x[None, :, 1])
    mask = d < threshold if strict else d <= threshold
    np.fill_diagonal(mask, False)
    return [np.flatnonzero(row).tolist() for row in mask]


def _rows(ptr, idx):
    return [idx[ptr[i] : ptr[i + 1]].tolist() for i in range(len(ptr) - 1)]


def _configurations():
    rng = np.random.default_rng(12)
    out = []
    for n in (0, 1, 2, 7, 60, 400):
        x = rng.uniform(0, 10, (n, 2))
        out.append((x, rng.uniform(0.1, 1.5, n)))
    x = rng.uniform(0, 10, (50, 2))
    x[10:20] = x[0]  # coincident robots
    out.append((x, np.full(50, 0.7)))
    # pairs exactly at the threshold distance (dyadic coordinates), and a very large radius
    g = np.array([(i, j) for i in range(8) for j in range(8)], float) * 0.5
    out.append((g, np.full(len(g), 0.25)))
    out.append((g, np.r_[100.0, np.full(len(g) - 1, 0.125)]))
    # far-spread robots with tiny radii: many cells, few pairs
    out.append((rng.uniform(0, 1e4, (300, 2)), rng.uniform(1e-3, 1e-2, 300)))
    return out


@pytest.mark.parametrize("config", range(len(_configurations())))
def test_overlap_lists_equal_all_pairs(config):
    x, r = _configurations()[config]
    assert _rows(*overlap_lists(x, r)) == _dense(x, r[:, None] + r[None, :], strict=True)


@pytest.mark.parametrize("config", range(len(_configurations())))
def test_communication_lists_equal_all_pairs(config):
    x, r = _configurations()[config]
    r_max = float(r.max()) if len(r) else 0.0
    assert _rows(*communication_lists(x, r, r_max)) == _dense(x, r[:, None] + r_max, strict=False)


def test_exact_threshold_is_strict_for_overlaps_and_not_for_communication():
    x = np.array([(0.0, 0.0), (1.0, 0.0)])
    r = np.array([0.5, 0.5])
    assert _rows(*overlap_lists(x, r)) == [[], []]
    assert _rows(*communication_lists(x, r, 0.5)) == [[1], [0]]


def test_unlimited_radius_sees_everyone():
    x = np.array([(0.0, 0.0), (5.0, 5.0), (9.0, 1.0)])
    r = np.array([math.inf, 0.1, 0.1])
    assert _rows(*overlap_lists(x, r)) == [[1, 2], [0], [0]]
