"""An extension study beyond the paper: packed starts on the bundled environments, with and without escape.

Not a claim of the paper.  The paper's law guarantees a local maximum of H
(Theorem 1); from a packed start most robots begin with their discs inside
the union of their neighbours', contribute nothing and get u = 0.  This study
runs the robots of each bundled study (their radii and their law, on local
data only: the certified line search of :mod:`controllers.local_check`) from
two packed starts on its environment,

* ``depot``: the robots on a square grid of spacing r/4 (r the median finite
  radius) around the study's first initial position, as if released from a
  depot where the study starts;
* ``corner``: the same grid anchored at the vertex of A nearest the lower-left
  corner of its bounding box, all robots in one corner,

once as the paper has it (``escape = false``) and once with the escape of idle
robots (``escape = true``), each until the swarm is still
(``run.until = "converged"``, :class:`sim.experiments.run.Convergence`) or the
cap.  The report lists H/C_max at the end, when the swarm became still, how
many robots contributed nothing at the start and at the end, and the largest
fall of H between records.
"""

from __future__ import annotations

import math

import numpy as np

from sim.experiments.scenario import load_scenario
from sim.experiments.sweep import RunTask, parse_spec
from sim.geometry import Environment, coverage
from sim.geometry.union import effective_radii
from sim.world import Recording
from sim.world.mjcf import DEFAULT_OPTIONS, resolved

__all__ = [
    "CAP",
    "EXTENSION_STUDIES",
    "QUICK_STUDIES",
    "STARTS",
    "extension_tasks",
    "idle_count",
    "packed_start",
]

EXTENSION_STUDIES = ("study1", "study3", "study4", "study5")
"""The studies whose robots and environments the extension study uses (one per bundled environment)."""

QUICK_STUDIES = ("study3",)
"""In quick mode only these (4 runs)."""

STARTS = ("depot", "corner")

CAP = 4.0
"""A run's cap is this many times its study's duration (packed starts take turns for longer)."""


def packed_start(env: Environment, n: int, spacing: float, anchor) -> list[list[float]]:
    """n points of the square grid of ``spacing`` nearest to ``anchor``, inside A and clear of the walls.

    Clear of the walls: at least two robot collision radii (:func:`sim.world.mjcf.resolved`)
    from ∂A, as the world needs.  Ties in distance go to the grid order, so the start is
    reproducible.

    Examples
    --------
    >>> sq = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> packed_start(sq, 3, 0.1, (0.5, 0.5))
    [[0.5, 0.5], [0.4, 0.5], [0.5, 0.4]]
    """
    clearance = 2.0 * resolved(env, DEFAULT_OPTIONS).robot_radius
    a = np.asarray(anchor, dtype=float)
    span = math.ceil(env.diameter / spacing) + 1
    k = np.arange(-span, span + 1)
    gx, gy = np.meshgrid(k, k, indexing="xy")
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    order = np.lexsort((grid[:, 1], grid[:, 0], np.hypot(grid[:, 0], grid[:, 1])))
    out = []
    for g in grid[order]:
        p = a + spacing * g
        if env.contains(p) and env.boundary_distance(p) >= clearance:
            out.append([round(float(c), 6) for c in p])
            if len(out) == n:
                return out
    raise ValueError(f"{env.name}: no room for {n} robots on a grid of spacing {spacing:g} near {a.tolist()}")


def _anchors(scenario) -> dict:
    env = scenario.env
    lo = env.vertices.min(axis=0)
    corner = env.vertices[np.argmin(np.hypot(*(env.vertices - lo).T))]
    return {"depot": scenario.robots.positions_array[0], "corner": corner}


def _spacing(scenario) -> float:
    r = scenario.robots.effective_radii
    finite = r[r < 2.0 * scenario.env.diameter - 1e-12]
    return 0.25 * float(np.median(finite)) if len(finite) else 0.02 * scenario.env.diameter


def extension_tasks(quick: bool, record_every: int = 1) -> list[RunTask]:
    """The runs of the extension study: each study × start × escape off/on."""
    tasks = []
    for name in QUICK_STUDIES if quick else EXTENSION_STUDIES:
        base = load_scenario(name)
        anchors = _anchors(base)
        variants = []
        for start in STARTS:
            x = packed_start(base.env, base.robots.n, _spacing(base), anchors[start])
            for escape in (False, True):
                variants.append(
                    {
                        "label": f"{name} {start} escape={'on' if escape else 'off'}",
                        "robots.positions": x,
                        "controller.params.escape": escape,
                    }
                )
        fixed = {"run.until": "converged", "run.duration": CAP * base.run.duration}
        data = {"name": f"extension-{name}", "engine": "world", "record_every": record_every}
        tasks += parse_spec({**data, "set": fixed, "variants": variants}, scenario=base).tasks()
    return tasks


def idle_count(env: Environment, positions, radii) -> int:
    """How many robots contribute nothing: H does not change without them (exact areas, 1e-12 of |A|)."""
    x = np.asarray(positions, dtype=float)
    r = effective_radii(env, radii)
    h = coverage(env, x, r)
    keep = np.ones(len(x), dtype=bool)
    idle = 0
    for i in range(len(x)):
        keep[i] = False
        # 1e-12 of |A|: far above the exact area's round-off, far below any disc's share
        idle += int(h - coverage(env, x[keep], r[keep]) <= 1e-12)
        keep[i] = True
    return idle


def extension_rows(loaded: list[tuple[RunTask, Recording, dict]]) -> list[dict]:
    """One report row per run of the extension study, from its task, recording and metrics."""
    rows = []
    for task, rec, metrics in loaded:
        name, start, escape = task.overrides["label"].split(" ")
        cov = np.asarray(rec.coverage, dtype=float)
        rows.append(
            {
                "study": name,
                "start": start,
                "escape": escape.split("=")[1],
                "final_coverage": float(cov[-1]),
                "max_coverage": float(rec.max_coverage),
                "ratio": float(cov[-1] / rec.max_coverage),
                "converged_at": metrics.get("converged_at"),
                "simulated_seconds": float(rec.times[-1]),
                "idle_start": idle_count(rec.env, rec.positions[0], rec.radii),
                "idle_end": idle_count(rec.env, rec.positions[-1], rec.radii),
                "largest_drop": float(max(0.0, -np.min(np.diff(cov)))) if len(cov) > 1 else 0.0,
                "key": task.key,
            }
        )
    return rows
