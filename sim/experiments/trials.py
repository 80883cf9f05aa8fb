"""Re-drawn reconstructions for the robustness of each claim: the rule, the seed, the perturbed environment.

The paper draws its environments and initial states but gives no coordinates,
so every bundled study is one reconstruction among many that fit the text,
and some were picked because they met the claims (the scenario headers say
which).  A claim's robustness is how often it holds on reconstructions drawn
by a fixed rule that nobody chose by outcome.  Trial t of a family draws
everything from ``numpy.random.default_rng([ROBUSTNESS_SEED, family.number,
t])``, in this order:

1. the environment: every vertex of the bundled one moved by an independent
   uniform offset in [−δ, δ]², then the polygon scaled about its centroid so
   that its area is the bundled one's again (the paper states the areas: 1 for
   studies 1-2, 8 for study 3); a draw that is not a valid domain is redrawn.
   δ is a tenth of the narrowest wall or passage, so every feature the text
   names (corridors, the narrow passage, the strip) survives;
2. the starts (and radii, where the paper does not give them) by the family's
   rule, in the perturbed environment.

Trials 0..n−1 are the same draws in every mode (quick mode uses the first 3,
full mode the first 10); only the run settings differ, as for the bundled runs.
Regions that claims refer to (the corridors of study 2, the upper-right room of
study 4, the strip of study 5) are given by vertex indices of the bundled
environment, so they move with the perturbation.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

from sim.errors import InvalidEnvironment
from sim.experiments.scenario import ASSETS
from sim.geometry import Environment

__all__ = [
    "FAMILIES",
    "ROBUSTNESS_SEED",
    "Draw",
    "Family",
    "draw_points",
    "perturbed",
    "region",
]

ROBUSTNESS_SEED = 2015
"""The first entry of every trial's seed sequence (the paper's year; fixed before any trial was run)."""

STUDY1_DISC_SUM = 1.199
"""Σ|B_i| of study 1 (Sec. 4); the radii are drawn and scaled to it."""

STUDY3_RADII = (0.74, 0.42, 0.47, 0.48, 0.5, 0.55, 0.58, 0.62, 0.67, 0.18)
"""The paper's study-3 radii (Sec. 4), in the bundled order: the r = 0.18 node last."""


def perturbed(env: Environment, rng: np.random.Generator, delta: float, name: str) -> Environment:
    """``env`` with every vertex jittered by U[−δ, δ]² and rescaled to the same area (module notes).

    Examples
    --------
    >>> sq = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> p = perturbed(sq, np.random.default_rng(0), 0.1, "sq")
    >>> abs(p.area - 4.0) < 1e-12, bool(np.abs(p.outer - sq.outer).max() > 0)
    (True, True)
    """
    for _ in range(100):
        rings = [r + rng.uniform(-delta, delta, r.shape) for r in env.rings]
        try:
            raw = Environment(rings[0], tuple(rings[1:]), name=name)
        except InvalidEnvironment:
            continue
        c = np.asarray(raw.polygon.centroid.coords[0])
        s = np.sqrt(env.area / raw.area)
        scaled = [c + s * (r - c) for r in raw.rings]
        try:
            return Environment(scaled[0], tuple(scaled[1:]), name=name)
        except InvalidEnvironment:
            continue
    raise InvalidEnvironment(
        f"{name}: no valid perturbation of {env.name!r} with delta = {delta} in 100 draws"
    )


def region(env: Environment, quads) -> shapely.Geometry:
    """The union of the polygons whose corners are the outer-ring vertices ``quads`` (tuples of indices)."""
    return shapely.union_all([shapely.Polygon(env.outer[list(q)]) for q in quads])


def draw_points(
    env: Environment,
    rng: np.random.Generator,
    count: int,
    *,
    box=None,
    margin: float,
    spacing: float,
    taken=(),
) -> np.ndarray:
    """``count`` points uniform in ``box`` ∩ A (A's bounding box by default), ≥ ``margin`` from ∂A and
    ≥ ``spacing`` from each other and from ``taken`` (rejection sampling).

    Examples
    --------
    >>> sq = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> p = draw_points(sq, np.random.default_rng(1), 5, margin=0.1, spacing=0.05)
    >>> p.shape, bool((p >= 0.1).all() and (p <= 0.9).all())
    ((5, 2), True)
    """
    x0, y0, x1, y1 = box if box is not None else env.bounds
    out = [np.asarray(p, float) for p in taken]
    new = []
    for _ in range(10000 * count):
        if len(new) == count:
            return np.array(new)
        p = rng.uniform((x0, y0), (x1, y1))
        if not env.contains(p) or env.boundary_distance(p) < margin:
            continue
        if any(np.hypot(*(p - q)) < spacing for q in out):
            continue
        out.append(p)
        new.append(p)
    raise InvalidEnvironment(
        f"{env.name}: could not place {count} points with margin {margin}, spacing {spacing}"
    )


@dataclass(frozen=True)
class Draw:
    """One re-drawn reconstruction: trial ``trial`` of ``family``."""

    family: str
    trial: int
    env: Environment
    positions: np.ndarray
    radii: np.ndarray
    extra: dict = field(default_factory=dict)

    def write_environment(self, directory) -> Path:
        """Write the perturbed environment as JSON into ``directory``; its path (what runs name)."""
        path = Path(directory) / f"{self.env.name}.json"
        data = {
            **self.env.to_json(),
            "description": f"Trial {self.trial} of the {self.family!r} robustness family "
            "(sim.experiments.trials): the bundled reconstruction with jittered vertices, same area.",
        }
        text = json.dumps(data, indent=1)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
        return path.resolve()


@dataclass(frozen=True)
class Family:
    """Bundled studies that share an environment and a start rule, and so share their trials."""

    name: str
    number: int
    environment: str
    delta: float
    rule: str
    draw_starts: Callable = field(repr=False)

    @property
    def seed_text(self) -> str:
        """How trial t is seeded, for the report."""
        return f"numpy.random.default_rng([{ROBUSTNESS_SEED}, {self.number}, t])"

    @property
    def environment_text(self) -> str:
        """How the environment of a trial is drawn, for the report."""
        return (
            f"assets/environments/{self.environment}.json with every vertex moved by U[-{self.delta:g}, "
            f"{self.delta:g}]^2, rescaled to the same area"
        )

    def draw(self, trial: int) -> Draw:
        """Trial ``trial``: the perturbed environment, then the starts, from the family's seed."""
        rng = np.random.default_rng([ROBUSTNESS_SEED, self.number, trial])
        base = Environment.from_file(ASSETS / "environments" / f"{self.environment}.json")
        env = perturbed(base, rng, self.delta, f"{self.name}-trial{trial}")
        positions, radii, extra = self.draw_starts(env, rng)
        return Draw(self.name, trial, env, np.asarray(positions, float), np.asarray(radii, float), extra)


def _hall_starts(env, rng):
    r = rng.uniform(0.100, 0.125, 30)
    r *= np.sqrt(STUDY1_DISC_SUM / (np.pi * np.sum(r * r)))
    left = draw_points(env, rng, 15, box=(0.06, 0.20, 0.34, 0.60), margin=0.02, spacing=0.03)
    right = draw_points(env, rng, 15, box=(0.96, 0.20, 1.17, 0.60), margin=0.02, spacing=0.03)
    return np.vstack([left, right]), r, {}


def _study3_starts(env, rng):
    nine = draw_points(env, rng, 9, margin=0.05, spacing=0.05)
    host = int(rng.integers(9))
    for _ in range(1000):
        a = rng.uniform(0.0, 2 * np.pi)
        p = nine[host] + 0.03 * np.array([np.cos(a), np.sin(a)])
        if env.contains(p) and env.boundary_distance(p) >= 0.05:
            break
    else:
        raise InvalidEnvironment(f"{env.name}: no room for the idle node next to robot {host}")
    added = draw_points(env, rng, 8, margin=0.05, spacing=0.05, taken=[*nine, p])
    return np.vstack([nine, p]), np.array(STUDY3_RADII), {"host": host, "table1_added": added}


def _study4_starts(env, rng):
    x = draw_points(env, rng, 15, box=(0.05, 1.65, 1.55, 2.95), margin=0.05, spacing=0.05)
    return x, rng.uniform(0.30, 0.50, 15), {}


def _study5_starts(env, rng):
    return draw_points(env, rng, 2, box=(0.05, 0.05, 2.25, 0.90), margin=0.05, spacing=0.05), [np.inf] * 2, {}


FAMILIES = {
    f.name: f
    for f in (
        Family(
            "hall",
            1,
            "study1",
            0.006,
            "30 radii uniform in [0.100, 0.125], scaled so that pi * sum r_i^2 = 1.199 (study 2: x 0.7); "
            "two clusters of 15: one uniform in [0.06, 0.34] x [0.20, 0.60], one uniform in "
            "[0.96, 1.17] x [0.20, 0.60], in front of the corridors and none inside them (they begin at "
            "x = 1.202); >= 0.02 from the walls, >= 0.03 apart",
            _hall_starts,
        ),
        Family(
            "study3",
            3,
            "study3",
            0.05,
            "the paper's radii; the nine larger nodes uniform in A, >= 0.05 from the walls and apart; the "
            "r = 0.18 node 0.03 from a host drawn uniformly among the nine, in a uniform direction; Table 1's "
            "added r = 0.5 nodes uniform in A (>= 0.05 from the walls and the others)",
            _study3_starts,
        ),
        Family(
            "study4",
            4,
            "study4",
            0.01,
            "15 radii uniform in [0.30, 0.50]; starts uniform in the upper-left room [0.05, 1.55] x "
            "[1.65, 2.95], >= 0.05 from the walls and apart",
            _study4_starts,
        ),
        Family(
            "study5",
            5,
            "study5",
            0.01,
            "two unlimited-range nodes uniform in the lower corridor, [0.05, 2.25] x [0.05, 0.90] within A, "
            ">= 0.05 from the walls and apart",
            _study5_starts,
        ),
    )
}
"""The trial families by name (each study names its family)."""
