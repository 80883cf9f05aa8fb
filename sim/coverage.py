"""H(X), eq. (2).  (API skeleton; implementation in progress.)"""

from __future__ import annotations


class Density:
    pass


def coverage(env, positions, radii, density=None) -> float:
    raise NotImplementedError


def max_coverage(env, radii) -> float:
    raise NotImplementedError
