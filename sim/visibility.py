"""Visibility polygons (eq. 3), their frontiers, and exact visibility discs (Def. 2).

(API skeleton; implementation in progress.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Frontier:
    """A frontier segment of VP: ``reflex`` p_r, endpoints ``a`` p_a, ``b`` p_b with ‖a−x‖ < ‖b−x‖ (eq. 16)."""

    reflex: np.ndarray
    a: np.ndarray
    b: np.ndarray


@dataclass(frozen=True, eq=False)
class Visibility:
    point: np.ndarray
    vertices: np.ndarray
    frontiers: tuple


def visibility(env, point) -> Visibility:
    raise NotImplementedError


def visibility_polygon(env, point):
    raise NotImplementedError


def visibility_disc(env, point, radius):
    raise NotImplementedError
