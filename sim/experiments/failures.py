"""An extension study: a third of study 1's robots fail at t = 10 s, and the rest recover coverage.

Not a study of the paper: the paper's law is distributed, so robots that fail
(:mod:`controllers.events`) only leave the others' views; nothing else is told
about it.  The robots that fail are fixed by a rule set before any run: every
third robot by index (0, 3, 6, …), a third of the swarm rounded up.  The study
runs study 1's bundled scenario (and each trial of the hall family) twice:
with the failures, and intact for reference (the same run as study 1's, so it
is not run again).

The summary shows H just before the failure, right after it, and at the end;
the recovered fraction ``(H_end − H_after) / (H_before − H_after)`` of the lost
coverage; the fraction ``(H_end − H_after) / (C_max' − H_after)`` of what the
survivors could regain at most (C_max' their C_max); and H at the end of the
intact run.

Examples
--------
>>> failing(30)[:4], len(failing(30))
([0, 3, 6, 9], 10)
"""

from __future__ import annotations

import numpy as np

from sim.experiments.claims import (
    BY_CONSTRUCTION,
    MONOTONE_TOL,
    ClaimSpec,
    Context,
    Outcome,
    convergence_claim,
    percent,
)
from sim.experiments.scenario import load_scenario
from sim.experiments.studies import (
    HALL_SELECTION,
    Mode,
    Redrawn,
    Role,
    Study,
    refined_roles,
    trial_overrides,
)

__all__ = ["FAIL_TIME", "after_failure", "failing", "failure_study", "recovery"]

FAIL_TIME = 10.0
"""When the robots fail (s): half of the quick mode's 20 s, so both modes leave time to recover."""


def failing(n: int) -> list[int]:
    """The robots that fail in a swarm of ``n``: every third by index, starting with robot 0."""
    return list(range(0, n, 3))


def _events(n: int) -> list[dict]:
    return [{"time": FAIL_TIME, "robot": i, "kind": "fail"} for i in failing(n)]


def _variants(mode: Mode, trial: Redrawn | None) -> list[dict]:
    if trial is None:
        return [{"events": _events(load_scenario("study1").robots.n)}]
    return [{**trial_overrides(trial), "events": _events(len(trial.draw.positions))}]


def after_failure(run) -> slice:
    """The records from the first failure on (the first of them holds H just after it)."""
    fails = [e for e in run.rec.events if e.kind == "fail"]
    return slice(int(np.searchsorted(run.rec.times, fails[0].fired_at - 1e-9)), None)


def recovery(run) -> dict:
    """H before the failure, right after it and at the end, the recovered fraction, and C_max of the
    survivors, from a run's recording (:class:`sim.experiments.claims.Loaded`)."""
    rec = run.rec
    fails = [e for e in rec.events if e.kind == "fail"]
    before, after = fails[0].coverage_before, fails[-1].coverage_after
    end = float(rec.coverage[-1])
    survivors = rec.alive_mask[-1]
    k = int(np.searchsorted(rec.times, fails[0].fired_at - 1e-9))
    moved = float(np.max(np.abs(rec.positions[k:, ~survivors] - rec.positions[k, ~survivors]), initial=0.0))
    tail = rec.coverage[k:]
    return {
        "failed": [e.robot for e in fails],
        "time": fails[0].fired_at,
        "before": before,
        "after": after,
        "end": end,
        "recovered": (end - after) / (before - after) if before > after else float("nan"),
        "recoverable": (end - after) / (rec.max_coverage - after)
        if rec.max_coverage > after
        else float("nan"),
        "survivors_max_coverage": float(rec.max_coverage),
        "failed_moved": moved,
        "largest_drop_after": float(max(0.0, -np.min(np.diff(tail)))) if len(tail) > 1 else 0.0,
    }


def _stop(ctx: Context) -> Outcome:
    r = ctx.memo("recovery", lambda: recovery(ctx.one("run")))
    met = r["failed_moved"] == 0.0 and r["after"] < r["before"]
    return Outcome(
        met,
        r["before"] - r["after"],
        f"H {r['before']:.4f} -> {r['after']:.4f} at t = {r['time']:g} s; the failed robots move "
        f"{r['failed_moved']:.1e} after it",
        f"{len(r['failed'])} robots fail: {r['failed']}",
    )


def _recover(ctx: Context) -> Outcome:
    r = ctx.memo("recovery", lambda: recovery(ctx.one("run")))
    intact = float(ctx.one("intact").coverage[-1])
    return Outcome(
        r["end"] > r["after"] + MONOTONE_TOL,
        r["recovered"],
        f"H_end = {r['end']:.4f}: {percent(r['recovered'])} of the lost {r['before'] - r['after']:.4f} recovered",
        f"C_max of the survivors {r['survivors_max_coverage']:.4f} (H_end = {percent(r['end'] / r['survivors_max_coverage'])} "
        f"of it; {percent(r['recoverable'])} of the most they could regain); intact run H_end = {intact:.4f}",
    )


def _summary(ctx: Context) -> dict:
    r = ctx.memo("recovery", lambda: recovery(ctx.one("run")))
    return {"failures": {**r, "intact_end": float(ctx.one("intact").coverage[-1])}}


def failure_study() -> Study:
    """The extension study of robot failures on study 1."""
    source = "Not the paper's: the law is distributed (Sec. 3), so the others adapt without being told"
    return Study(
        "failures",
        f"Extension: a third of study 1's robots fail at t = {FAIL_TIME:g} s",
        (*refined_roles(Role("run", "study1", variants=_variants)), Role("intact", "study1")),
        (
            ClaimSpec(
                "failures-stop",
                "The failed robots stop and H falls when they fail",
                "stop; H falls",
                source,
                "the failed robots' positions do not change after the failure, and H just after < H just before",
                _stop,
                BY_CONSTRUCTION,
                "certain by the simulator's construction: a failed robot is never moved again, and its "
                "disc leaves H; the checks that could fail are failures-recover and failures-convergence",
            ),
            ClaimSpec(
                "failures-recover",
                "The surviving robots recover coverage within the run",
                "H_end > H after the failure",
                source,
                f"H_end > H just after the failure + {MONOTONE_TOL:g} (claims.MONOTONE_TOL); the value is the "
                "recovered fraction of the lost coverage",
                _recover,
            ),
            convergence_claim(
                "failures-convergence",
                "After the failure",
                "run",
                source=source,
                part=after_failure,
            ),
        ),
        "hall",
        f"study 1's bundled scenario; robots {failing(30)[0]}, {failing(30)[1]}, … (every third by index, "
        f"{len(failing(30))} of 30) fail at t = {FAIL_TIME:g} s",
        "The failing robots: every third by index, a rule fixed before any run. " + HALL_SELECTION,
        ("failures-coverage", "failures-states"),
        _summary,
        extension=True,
    )
