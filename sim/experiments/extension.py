"""An extension study beyond the paper: packed starts on the bundled environments, with and without escape.

Not a claim of the paper: :func:`extension_study` is a
:class:`~sim.experiments.studies.Study` with ``extension=True``, judged and
reported like the others but left out of the count of reproduced paper
claims.  The paper's law guarantees a local maximum of H (Theorem 1); from a
packed start most robots begin with their discs inside the union of their
neighbours', contribute nothing and get u = 0.  This study runs the robots of
studies 3, 4 and 5 (their radii and their law, on local data only: the
certified line search of :mod:`controllers.local_check`) from two packed
starts on its environment,

* ``depot``: the robots on a square grid of spacing r/4 (r the median finite
  radius) around the study's first initial position, as if released from a
  depot where the study starts;
* ``corner``: the same grid anchored at the vertex of A nearest the lower-left
  corner of its bounding box, all robots in one corner,

once as the paper has it (``escape = false``) and once with the escape of idle
robots (``escape = true``), each until the swarm is still
(``run.until = "converged"``, :class:`sim.experiments.stopping.Convergence`) or the
cap.  The report lists H/C_max at the end, when the swarm became still, how
many robots contributed nothing at the start and at the end, and the largest
fall of H between records.  Quick mode runs the study-3 environment only, at
the quick settings (no convergence stop: the quick cap comes first).
"""

from __future__ import annotations

import math

import numpy as np

from sim.experiments.claims import MONOTONE_TOL, ClaimSpec, Context, Outcome, largest_drop, percent
from sim.experiments.scenario import load_scenario
from sim.experiments.studies import Mode, Redrawn, Role, Study
from sim.geometry import Environment, coverage
from sim.geometry.union import effective_radii
from sim.world.mjcf import DEFAULT_OPTIONS, resolved

__all__ = [
    "CAP",
    "EXTENSION_STUDIES",
    "QUICK_STUDIES",
    "STARTS",
    "extension_study",
    "idle_count",
    "packed_start",
]

EXTENSION_STUDIES = ("study3", "study4", "study5")
"""The studies whose robots and environments the extension study uses (one per bundled paper
environment but study 1's hall).

.. versionchanged:: 0.2.0
   Study 1 left: its 30 robots taking turns under the certified step for 4 durations (140 s)
   cost 40 % of the full reproduction's run time (380 of 940 core-seconds)."""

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


def _variants(name: str):
    """The role's runs: each start × escape off/on (module notes)."""

    def variants(mode: Mode, trial: Redrawn | None) -> list[dict]:
        base = load_scenario(name)
        anchors = _anchors(base)
        # quick: the quick cap (Mode.fixed) ends the run; full: convergence, at most CAP durations
        stop = {} if mode.quick else {"run.until": "converged", "run.duration": CAP * base.run.duration}
        out = []
        for start in STARTS:
            x = packed_start(base.env, base.robots.n, _spacing(base), anchors[start])
            for escape in (False, True):
                label = f"{name} {start} escape={'on' if escape else 'off'}"
                out.append(
                    {
                        "label": label,
                        "robots.positions": x,
                        # the extension's certified step (no longer the studies' own setting)
                        "controller.params.line_search": True,
                        "controller.params.escape": escape,
                        **stop,
                    }
                )
        return out

    return variants


def _runs(ctx: Context):
    return [run for name in EXTENSION_STUDIES for run in ctx.runs.get(name, [])]


def extension_rows(ctx: Context) -> list[dict]:
    """One report row per run of the extension study."""
    rows = []
    for run in _runs(ctx):
        name, start, escape = run.task.overrides["label"].split(" ")
        cov, rec = run.coverage, run.rec
        rows.append(
            {
                "study": name,
                "start": start,
                "escape": escape.split("=")[1],
                "final_coverage": float(cov[-1]),
                "max_coverage": float(rec.max_coverage),
                "ratio": float(cov[-1] / rec.max_coverage),
                "converged_at": run.metrics.get("converged_at"),
                "simulated_seconds": float(rec.times[-1]),
                "idle_start": idle_count(rec.env, rec.positions[0], rec.radii),
                "idle_end": idle_count(rec.env, rec.positions[-1], rec.radii),
                "largest_drop": largest_drop(cov),
                "key": run.task.key,
            }
        )
    return rows


def _monotone(ctx: Context) -> Outcome:
    drops = [largest_drop(run.coverage) for run in _runs(ctx)]
    worst = max(drops)
    return Outcome(
        worst <= MONOTONE_TOL,
        worst,
        f"largest fall of H between records {worst:.2e} over {len(drops)} runs",
        "",
    )


def _escape_helps(ctx: Context) -> Outcome:
    rows = ctx.memo("rows", lambda: extension_rows(ctx))
    by = {(r["study"], r["start"], r["escape"]): r for r in rows}
    gains = {k[:2]: by[(*k[:2], "on")]["ratio"] - r["ratio"] for k, r in by.items() if k[2] == "off"}
    worst = min(gains, key=gains.get)
    return Outcome(
        all(g >= 0.0 for g in gains.values()),
        gains[worst],
        f"H/C_max with escape minus without: at least {100 * gains[worst]:+.1f} points ({' '.join(worst)})",
        "; ".join(
            f"{' '.join(k)}: {percent(by[(*k, 'off')]['ratio'])} -> {percent(by[(*k, 'on')]['ratio'])}"
            for k in gains
        ),
    )


def extension_study() -> Study:
    """The extension study (module notes) as a :class:`~sim.experiments.studies.Study`."""
    roles = tuple(
        Role(
            name,
            name,
            _variants(name),
            modes=("quick", "full") if name in QUICK_STUDIES else ("full",),
            in_trials=False,
        )
        for name in EXTENSION_STUDIES
    )
    claims = (
        ClaimSpec(
            "extension-monotone",
            "Packed starts, with and without escape: H(t) non-decreasing",
            "monotone",
            "Theorem 1 (and, for escape, controllers.local_check: a robot that contributes nothing "
            "cannot lower H)",
            f"a fall of at most {MONOTONE_TOL:g} per record in every run (claims.MONOTONE_TOL)",
            _monotone,
        ),
        ClaimSpec(
            "extension-escape",
            "Packed starts: the escape of idle robots ends with at least the coverage of the paper's law",
            "not in the paper",
            "controllers.local_check (the escape of idle robots)",
            "H/C_max with escape >= without, for every study and start",
            _escape_helps,
        ),
    )
    return Study(
        "extension",
        "Extension (not a claim of the paper): packed starts, with and without escape",
        roles,
        claims,
        None,
        "the robots and law of studies 3, 4 and 5 on their environments, released packed "
        "(depot: around the study's first start; corner: in the corner of A nearest its bounding box's "
        "lower left), the law on local data only",
        "two packed starts fixed by rule (sim.experiments.extension), before any run",
        summarize=lambda ctx: {"extension_rows": ctx.memo("rows", lambda: extension_rows(ctx))},
        extension=True,
    )
