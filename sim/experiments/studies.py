"""The studies the reproduction runs, each with its runs (roles), its trial family and its claims.

:data:`STUDIES` is the list :func:`sim.experiments.reproduction.reproduce`
iterates over: every study, its runs, its claims and its figures come from
here, so a study is added by appending a :class:`Study` (with its
:class:`Role` s and :class:`~sim.experiments.claims.ClaimSpec` s).  Studies
1, 2, 4 and 5 are defined in this module, study 3, Fig. 19 and Table 1 in
:mod:`sim.experiments.study3`.

A :class:`Role` is one kind of run of a study: a bundled scenario and the
overrides of each of its runs, for the bundled reconstruction and for a
re-drawn one (a :class:`Redrawn`: the trial's :class:`~sim.experiments.trials.Draw`
and the file its environment was written to).  Trial runs are the bundled
scenario with only the environment, the starts and the radii replaced, so
they inherit its controller and run settings: a change to a bundled scenario
or to a law changes the trials with it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

from sim.experiments.claims import (
    BY_CONSTRUCTION,
    FULL_PERCENT,
    ClaimSpec,
    Context,
    Outcome,
    clipped,
    convergence_claim,
    path_length,
    percent,
    refined,
)
from sim.experiments.scenario import ASSETS, load_scenario, radius_value
from sim.experiments.sweep import RunTask, load_spec, parse_spec
from sim.experiments.trials import Draw, region
from sim.geometry import cells, coverage, visibility_polygon

__all__ = [
    "BELOW_RATIO",
    "QUICK",
    "Mode",
    "Redrawn",
    "Role",
    "Study",
    "hall_studies",
    "refined_roles",
    "study4",
    "study5",
    "trial_overrides",
]

QUICK = {"ctrl_dt": 0.1, "duration": 20.0, "duration_long": 40.0, "record_every": 1}
"""Quick-mode settings: every run at ctrl_dt = 0.1 s, at most 20 s simulated (40 s for the long roles:
studies 4 and 5, whose robots need that long to spread), studies recorded at every control step (the
convergence rows look for falls of H within a period)."""


@dataclass(frozen=True)
class Mode:
    """``quick`` (what CI runs) or ``full``, and how many re-drawn reconstructions each claim gets."""

    name: str
    trials: int

    @property
    def quick(self) -> bool:
        return self.name == "quick"

    def fixed(self, scenario, long: bool) -> dict:
        """The overrides every run of a role gets in this mode."""
        if not self.quick:
            return {}
        d = QUICK["duration_long"] if long else QUICK["duration"]
        return {"run.ctrl_dt": QUICK["ctrl_dt"], "run.duration": min(d, scenario.run.duration)}


@dataclass(frozen=True)
class Redrawn:
    """A trial's draw and the absolute path its environment was written to."""

    draw: Draw
    environment: Path


def trial_overrides(trial: Redrawn, positions=None, radii=None) -> dict:
    """The overrides that put a bundled scenario on the trial's environment, starts and radii."""
    x = trial.draw.positions if positions is None else positions
    r = trial.draw.radii if radii is None else radii
    return {
        "environment": str(trial.environment),
        "robots.positions": np.asarray(x, float).tolist(),
        "robots.radii": [radius_value(float(v)) for v in r],
    }


@dataclass(frozen=True)
class Role:
    """One kind of run of a study (module notes).

    ``source`` is a bundled scenario name, or a sweep spec ``sweeps/NAME.toml``
    whose runs (its variants or grid, its ``[set]`` and ``record_every``) are
    the role's bundled runs.  ``variants(mode, trial)`` gives the overrides of
    each run (``trial`` is ``None`` for the bundled reconstruction), or
    ``None`` for the default: a scenario role runs once (with the trial's
    overrides in a trial), a sweep role runs the spec's runs (in quick mode
    with the quick settings on top).  ``modes`` lists the modes the role runs
    in; ``in_trials`` is ``True`` (re-drawn), ``False`` (bundled only), or the
    name of another role whose trial runs this role's claims read.  ``refine = m``
    runs the role at ctrl_dt τ/m and sim_dt/m, recorded every m times as many
    control steps, so that its records fall at the same times in seconds
    (:func:`refined_roles`).
    """

    name: str
    source: str
    variants: Callable[[Mode, Redrawn | None], list[dict]] | None = None
    long: bool = False
    modes: tuple[str, ...] = ("quick", "full")
    in_trials: bool | str = True
    refine: int = 1

    @property
    def spec(self):
        return load_spec(ASSETS / self.source) if self.source.endswith(".toml") else None

    def tasks(self, study: str, mode: Mode, trial: Redrawn | None) -> list[RunTask]:
        """The runs of this role, resolved and checked."""
        spec = self.spec
        variants = self.variants(mode, trial) if self.variants is not None else None
        if variants is None and spec is not None and not mode.quick:
            return spec.tasks()
        base = spec.scenario if spec is not None else load_scenario(self.source)
        tag = "bundled" if trial is None else f"trial{trial.draw.trial}"
        fixed = {**(dict(spec.fixed) if spec is not None else {}), **mode.fixed(base, self.long)}
        every = spec.record_every if spec is not None else (QUICK["record_every"] if mode.quick else 1)
        if self.refine != 1:
            tau = fixed.get("run.ctrl_dt", base.run.ctrl_dt)
            fixed.update({"run.ctrl_dt": tau / self.refine, "run.sim_dt": base.run.sim_dt / self.refine})
            every *= self.refine
        data = {"name": f"{study}-{self.name}-{tag}", "set": fixed, "record_every": every}
        if spec is not None:
            data["engine"] = spec.engine
        if variants is not None:
            data["variants"] = variants
        elif spec is not None:
            data["variants"] = [dict(v) for v in spec.variants]
            data["grid"] = {k: list(v) for k, v in spec.grid}
        else:
            data["variants"] = [{}] if trial is None else [trial_overrides(trial)]
        return parse_spec(data, scenario=base).tasks()


def refined_roles(role: Role) -> tuple[Role, ...]:
    """``role`` and its reruns at ctrl_dt τ/2 (every mode) and τ/4 (full mode), for a convergence row.

    The τ/2 rerun is judged in the trials too (``in_trials`` follows ``role``'s), the τ/4 rerun on
    the bundled reconstruction only: a trial's convergence row compares τ and τ/2 in both modes
    (four times a trial's runs again, in ten trials, would more than double the full mode's time).

    Examples
    --------
    >>> [(r.name, r.refine, r.modes) for r in refined_roles(Role("run", "study1"))]
    [('run', 1, ('quick', 'full')), ('run@tau/2', 2, ('quick', 'full')), ('run@tau/4', 4, ('full',))]
    >>> [r.in_trials for r in refined_roles(Role("run", "study1"))]
    [True, True, False]
    """
    out = [role]
    for m in (2, 4):
        modes = tuple(k for k in role.modes if k == "full" or m == 2)
        trials = refined(role.in_trials, m) if isinstance(role.in_trials, str) else role.in_trials
        trials = trials if m == 2 else False
        out.append(
            dataclasses.replace(role, name=refined(role.name, m), modes=modes, in_trials=trials, refine=m)
        )
    return tuple(out)


@dataclass(frozen=True)
class Study:
    """A study of the paper (or of the reproduction): its runs, trial family, claims and figures.

    ``summarize(ctx)`` returns the numbers the report shows besides the
    claims (``None``: none); ``figures`` are ids of
    :data:`sim.experiments.reproduction.FIGURES`.  An ``extension`` study is
    the reproduction's own, not the paper's: its rows are reported and judged
    like the others but left out of the count of reproduced paper claims.
    """

    name: str
    title: str
    roles: tuple[Role, ...]
    claims: tuple[ClaimSpec, ...]
    family: str | None
    reconstruction: str
    selection: str
    figures: tuple[str, ...] = ()
    summarize: Callable[[Context], dict] | None = field(default=None, repr=False)
    extension: bool = False


# -- studies 1 and 2 ------------------------------------------------------------------------------------

CORRIDORS = ((2, 3, 4, 5), (6, 7, 8, 9), (10, 11, 12, 13))
"""The three dead-end corridors of the study-1 environment (the 'right part'), as outer-ring vertex indices."""

BLOCKED_SOURCE = (
    "Sec. 4, study 2: 'The area covered in the steady state does not reach the maximum limit, since several "
    "nodes have been 'blocked' in the right part of the environment. In other words, the network has "
    "reached a local, rather than the global maximum of H.'"
)
CORRIDOR_NOTE = (
    "certain on the bundled starts: the three nodes that start inside the corridor mouths (x > 1.202) stay "
    "there, and in a 0.08-wide corridor every study-2 disc (diameter 0.139-0.174) is cut by both walls, so "
    "H < C_max and >= 2 blocked nodes hold before anything runs; the check that could fail is {other}"
)


BELOW_RATIO = 0.99
"""H at most this fraction of C_max is visibly below Fig. 11's C_max line (about 1 % of its axis, the
resolution study 1's row reads the figure at)."""


def _below(role: str) -> Callable[[Context], Outcome]:
    def evaluate(ctx: Context) -> Outcome:
        run = ctx.one(role)
        h, cmax = float(run.coverage[-1]), float(run.rec.max_coverage)
        return Outcome(
            h <= BELOW_RATIO * cmax,
            h / cmax,
            f"H = {h:.4f}, C_max = {cmax:.4f} ({percent(h / cmax)} of it)",
            f"below means H <= {BELOW_RATIO:g} C_max: visibly below the C_max line of Fig. 11",
        )

    return evaluate


def _blocked(role: str) -> Callable[[Context], Outcome]:
    def evaluate(ctx: Context) -> Outcome:
        run = ctx.one(role)
        right = region(run.env, CORRIDORS)
        cut = clipped(run.env, run.rec.positions[-1], run.rec.radii)
        blocked = [c for c in cut if right.covers(shapely.Point(c["position"]))]
        x0 = run.rec.positions[0]
        started = int(sum(right.covers(shapely.Point(p)) for p in x0))
        where = "; ".join(
            f"robot {c['robot']} at {tuple(c['position'])} uses {percent(c['used'])}" for c in blocked
        )
        return Outcome(
            len(blocked) >= 2,
            float(len(blocked)),
            f"{len(blocked)} nodes end in the corridors with a cut disc ({len(cut)} cut in all); "
            f"{started} started in the corridors",
            where or "no node ends blocked in the corridors",
        )

    return evaluate


def _study1_ratio(ctx: Context) -> Outcome:
    run = ctx.one("run")
    ratio = float(run.coverage[-1] / run.rec.max_coverage)
    bound = ctx.runs.get("bound", [])
    if bound:
        best = [float(b.coverage[-1] / b.rec.max_coverage) for b in bound]
        detail = (
            "upper-bound probe (assets/sweeps/study1-bound.toml): the same 30 nodes in a convex regular "
            f"16-gon of area 1 end at {', '.join(percent(b) for b in best)} of C_max"
        )
    else:
        detail = "the upper-bound probe (assets/sweeps/study1-bound.toml) runs in full mode only"
    return Outcome(ratio >= 0.99, ratio, f"{percent(ratio)} of C_max = {run.rec.max_coverage:.3f}", detail)


HALL_SELECTION = (
    "Environment: of 37 layouts tried, the first whose study 2 ended at <= 97 % of C_max with >= 2 nodes "
    "blocked in the right part while study 1 stayed >= 96.5 % of C_max with H(t) non-decreasing "
    "(assets/environments/study1.json): chosen on the study-2 claims. Starts: three nodes of the right "
    "cluster placed inside the corridor mouths; jitter seeds fixed before any run (assets/scenarios/study1.toml)."
)


def hall_studies() -> tuple[Study, Study]:
    """Studies 1 and 2 (Figs. 9-11): the same nodes in the same environment, radii x 0.7 in study 2."""
    s1 = Study(
        "study1",
        "Study 1 (Figs. 9, 11): 30 nodes, sum |B_i| = 1.199, area 1",
        (
            *refined_roles(Role("run", "study1")),
            Role("bound", "sweeps/study1-bound.toml", modes=("full",), in_trials=False),
        ),
        (
            ClaimSpec(
                "study1",
                "Study 1 ends at the maximum coverage",
                ">= 99 % of C_max = 1",
                "Fig. 11 (the study-1 curve ends on its dotted C_max line); the text gives no number, only "
                "'The sensing radii of the nodes are sufficiently large to cover the concave environment'",
                "H/C_max >= 99 %: at Fig. 11's resolution (about 1 % of the axis) the curve meets the line",
                _study1_ratio,
            ),
            convergence_claim("study1-convergence", "Study 1", "run"),
        ),
        "hall",
        "a 1.202 x 0.8 hall with three dead-end corridors 0.08 wide on the right (area 1); radii drawn in "
        "[0.100, 0.125] and scaled to sum |B_i| = 1.199; two clusters of 15",
        HALL_SELECTION,
        ("fig11", "study1-states"),
    )
    s2 = Study(
        "study2",
        "Study 2 (Figs. 10, 11): the study-1 nodes with radii x 0.7, sum |B_i| = 0.587",
        (
            *refined_roles(Role("run", "study2")),
            *refined_roles(Role("hall", "study2-hall", in_trials="run")),
        ),
        (
            ClaimSpec(
                "study2-below",
                "Study 2 ends below C_max (a local maximum)",
                "H < C_max = 0.587",
                BLOCKED_SOURCE,
                f"H <= {BELOW_RATIO:g} C_max (visibly below Fig. 11's line: about 1 % of its axis)",
                _below("run"),
                BY_CONSTRUCTION,
                CORRIDOR_NOTE.format(other="study2-hall-below"),
            ),
            ClaimSpec(
                "study2-blocked",
                "Study 2: several nodes 'blocked' in the right part",
                ">= 2 nodes blocked in the right part",
                BLOCKED_SOURCE,
                "'several' read as >= 2; blocked = ends in a corridor with its visibility disc cut by walls",
                _blocked("run"),
                BY_CONSTRUCTION,
                CORRIDOR_NOTE.format(other="study2-hall-blocked"),
            ),
            ClaimSpec(
                "study2-hall-below",
                "Study 2 from starts outside the corridors ends below C_max",
                "H < C_max = 0.587",
                BLOCKED_SOURCE,
                f"H <= {BELOW_RATIO:g} C_max (visibly below Fig. 11's line: about 1 % of its axis)",
                _below("hall"),
            ),
            ClaimSpec(
                "study2-hall-blocked",
                "Study 2 from starts outside the corridors: several nodes end 'blocked' in the right part",
                ">= 2 nodes blocked in the right part",
                BLOCKED_SOURCE,
                "'several' read as >= 2; blocked = ends in a corridor with its visibility disc cut by walls",
                _blocked("hall"),
            ),
            convergence_claim(
                "study2-convergence",
                "Study 2",
                "run",
                source="Sec. 4, study 2: 'Note also that the covered area increases monotonically (Fig. 11), "
                "as expected.'",
            ),
            convergence_claim("study2-hall-convergence", "Study 2 from starts outside the corridors", "hall"),
        ),
        "hall",
        "study 1's environment and nodes, radii x 0.7; study2-hall: the right cluster 0.07 further left, so "
        "that no node starts inside a corridor",
        HALL_SELECTION,
        ("fig11", "study2-states", "study2-hall-states"),
    )
    return s1, s2


# -- study 4 --------------------------------------------------------------------------------------------

UPPER_RIGHT = ((10, 11, 12, 13),)
"""The upper-right room of the study-4 environment, as outer-ring vertex indices."""


def _passage(ctx: Context) -> Outcome:
    run = ctx.one("run")
    room = region(run.env, UPPER_RIGHT)
    inside = [i for i, p in enumerate(run.rec.positions[-1]) if room.covers(shapely.Point(p))]
    return Outcome(
        len(inside) >= 2,
        float(len(inside)),
        f"{len(inside)} nodes end in the upper-right room",
        f"robots {inside}" if inside else "",
    )


def _vp_union(ctx: Context, k: int) -> float:
    run = ctx.one("run")
    return coverage(run.env, run.rec.positions[k], np.full(len(run.rec.radii), np.inf))


def _vp_initial(ctx: Context) -> Outcome:
    v = _vp_union(ctx, 0)
    return Outcome(v < 1.0 - 1e-9, v, f"|union VP_i|/|A| = {percent(v)} at t = 0")


def _vp_final(ctx: Context) -> Outcome:
    v = _vp_union(ctx, -1)
    run = ctx.one("run")
    h, cmax = float(run.coverage[-1]), float(run.rec.max_coverage)
    return Outcome(
        v >= FULL_PERCENT,
        v,
        f"|union VP_i|/|A| = {percent(v)} at the end",
        f"H = {percent(h)} (C_max = {percent(cmax)}; Fig. 16's 'good results' give no number)",
    )


STUDY4_SOURCE = (
    "Sec. 4, study 4: 'in the initial topology, the area A is not fully partitioned, since it holds that "
    "union VP^i ⊂ A in contrast to the final topology where it holds that A \\ union VP^i = ∅'"
)


def study4() -> Study:
    """Study 4 (Figs. 15-16): 15 nodes from the upper-left room of a complex environment."""
    return Study(
        "study4",
        "Study 4 (Figs. 15, 16): 15 nodes start in the upper-left part of a complex environment",
        refined_roles(Role("run", "study4", long=True)),
        (
            ClaimSpec(
                "study4-passage",
                "Study 4: two nodes traverse the narrow passage to the upper-right part",
                "2 nodes",
                "Sec. 4, study 4: 'notice that two nodes have traversed the narrow passage and reached the "
                "upper right part of the domain'",
                ">= 2 nodes end in the upper-right room (the paper's example of a good result; more is no worse)",
                _passage,
            ),
            ClaimSpec(
                "study4-vp-initial",
                "Study 4: the visibility polygons do not cover A at t = 0",
                "union VP_i ⊂ A, not = A",
                STUDY4_SOURCE,
                "|union VP_i| < |A| (1 - 1e-9)",
                _vp_initial,
                BY_CONSTRUCTION,
                "certain from the paper's own setup: nodes in the upper-left room cannot see the whole "
                "upper-right room behind the solid block",
            ),
            ClaimSpec(
                "study4-vp-final",
                "Study 4: the visibility polygons cover A at the end",
                "A minus union VP_i = ∅",
                STUDY4_SOURCE,
                f"|union VP_i|/|A| >= {FULL_PERCENT} (100 % at the paper's integer-percent precision)",
                _vp_final,
            ),
            convergence_claim("study4-convergence", "Study 4", "run"),
        ),
        "study4",
        "a 4 x 1.2 lower hall, an upper-left room open to it, a solid block pierced by a 0.3 x 1.0 passage "
        "and an upper-right room reached only through it; radii drawn in [0.30, 0.50]; a jittered 5 x 3 grid "
        "in the upper-left room",
        "not recorded (assets/scenarios/study4.toml says what was assumed, not how it was chosen)",
        ("study4-states", "study4-coverage"),
    )


# -- study 5 --------------------------------------------------------------------------------------------

STRIP = ((3, 4, 5, 6),)
"""The narrow strip on the right of the study-5 environment, as outer-ring vertex indices."""


def _full(ctx: Context) -> Outcome:
    run = ctx.one("run")
    h = float(run.coverage[-1])
    return Outcome(h >= FULL_PERCENT, h, f"{percent(h)} (from {percent(run.coverage[0])})")


def _strip(ctx: Context) -> Outcome:
    run = ctx.one("run")
    x = run.rec.positions[-1]
    env = run.env
    strip = region(env, STRIP)
    upper, lower = (0, 1) if x[0, 1] >= x[1, 1] else (1, 0)
    seen_low = visibility_polygon(env, x[lower]).intersection(strip).area / strip.area
    cell = cells(env, x, [np.inf, np.inf])[upper].to_polygon()
    held = cell.intersection(strip).area / strip.area
    return Outcome(
        held >= FULL_PERCENT and seen_low <= 1 - FULL_PERCENT,
        held,
        f"the upper node's cell holds {percent(held)} of the strip; the lower node sees {percent(seen_low)}",
        f"upper = robot {upper} at ({x[upper, 0]:.3f}, {x[upper, 1]:.3f})",
    )


def _laws_summary(ctx: Context) -> dict:
    rows = []
    for run in [ctx.one("run"), *ctx.runs.get("laws", [])]:
        h = run.coverage
        reach = np.flatnonzero(h >= FULL_PERCENT)
        rows.append(
            {
                "law": run.task.overrides.get("label", "visibility-power (the paper's law, bundled)"),
                "controller": run.rec.controller,
                "final_coverage": float(h[-1]),
                "time_to_full": float(run.rec.times[reach[0]]) if len(reach) else None,
                "largest_drop": float(max(0.0, -np.min(np.diff(h)))) if len(h) > 1 else 0.0,
                "path_lengths": [path_length(run.rec.positions[:, i]) for i in range(len(run.rec.radii))],
                "key": run.task.key,
            }
        )
    return {"laws": rows}


def study5() -> Study:
    """Study 5 (Figs. 17-18): two unlimited-range nodes, and the baselines on the same start."""
    return Study(
        "study5",
        "Study 5 (Figs. 17, 18): two nodes with unlimited range",
        (
            *refined_roles(Role("run", "study5", long=True)),
            Role("laws", "sweeps/study5-laws.toml", long=True, in_trials=False),
        ),
        (
            ClaimSpec(
                "study5",
                "Study 5: two unlimited-range nodes reach full coverage",
                "100 %",
                "Sec. 4, study 5: 'the nodes have achieved full sensing coverage of the environment'",
                f"H >= {FULL_PERCENT} (100 % at the paper's integer-percent precision)",
                _full,
            ),
            ClaimSpec(
                "study5-strip",
                "Study 5: the narrow strip on the right is assigned to the upper node, which alone sees it",
                "strip in the upper node's cell",
                "Sec. 4, study 5: 'the narrow yellow strip on the right part of the environment is a region "
                "assigned to the upper node by the tessellation, since it is not visible by the lower one'",
                f"the upper node's cell holds >= {percent(FULL_PERCENT)} of the strip and the lower node sees "
                f"<= {percent(1 - FULL_PERCENT)} of it (the paper's precision)",
                _strip,
            ),
            convergence_claim(
                "study5-convergence",
                "Study 5",
                "run",
                source="Sec. 4, study 5: 'the covered area throughout the simulation (Fig. 18) is "
                "monotonically increasing, converging to the maximum limit'",
            ),
        ),
        "study5",
        "a 3 x 2 room split by a wall into two corridors joined on the right, a 0.12-wide strip rising from "
        "the upper corridor's top wall; both nodes start in the lower corridor",
        "not recorded (assets/scenarios/study5.toml says what was assumed, not how it was chosen)",
        ("study5-states", "study5-coverage", "study5-laws"),
        _laws_summary,
    )
