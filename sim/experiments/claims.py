"""The claims of the paper's Section 4 as checks: one evaluator per claim, applied to any reconstruction.

A :class:`ClaimSpec` holds what the paper says (``paper``), where it says it
(``source``: the sentence, or the figure or table it is read from), the
tolerance and why it has that size, whether the check could fail at all
(``kind``), and ``evaluate``, a function of one reconstruction's loaded runs
(a :class:`Context`) that returns an :class:`Outcome`.  The reproduction
applies the same function to the bundled reconstruction (the verdict) and to
every re-drawn one (:mod:`sim.experiments.trials`; the robustness).

Kinds
-----
``check``
    The verdict follows from the runs and could come out either way.
``by-construction``
    The bundled reconstruction makes the verdict certain before anything runs
    (e.g. nodes that start inside the corridors are "blocked" there).  Such
    rows are reported, with what makes them certain, but are left out of the
    count of reproduced claims; a ``check`` that could fail stands next to
    each where one exists.  Their robustness is still measured: the trials'
    rule removes the construction.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from sim.geometry import Environment, geodesic_coverage, visibility_disc
from sim.io import read_json
from sim.world import Recording

__all__ = [
    "BY_CONSTRUCTION",
    "CHECK",
    "CONVERGENCE_FLOOR",
    "CONVERGENCE_RATIO",
    "FULL_PERCENT",
    "MONOTONE_SOURCE",
    "MONOTONE_TOL",
    "USED_FRACTION",
    "ClaimSpec",
    "Context",
    "Loaded",
    "Outcome",
    "clipped",
    "convergence_claim",
    "drawdown",
    "largest_drop",
    "path_length",
    "percent",
    "refined",
    "robustness",
]

CHECK = "check"
BY_CONSTRUCTION = "by-construction"

MONOTONE_TOL = 1e-6
"""Largest fall of H between two records still read as non-decreasing (the rows of the extension that
certifies its steps, :mod:`controllers.local_check`), and the least rise read as a rise (the failure
extension's recovery): H is computed exactly (true arcs), to ~1e-12, and a certified run falls by at
most ~1e-15 between records, physics included.  The paper's law is sampled, so its rows are
:func:`convergence_claim` instead.
"""

FULL_PERCENT = 0.995
"""H at or above this is 100 % at the precision the paper reports coverage (integer percents, Table 1)."""

USED_FRACTION = 0.999
"""A visibility disc below this fraction of its sensing disc is cut by walls (0.1 %: far above the
exact-area round-off, below any cut visible in a figure)."""

MONOTONE_SOURCE = (
    "Theorem 1 (dH/dt >= 0 under the law (17)) and Sec. 5: 'The proposed distributed coordination "
    "scheme guarantees maximization of the covered area in a non-decreasing way.'"
)


def percent(v: float) -> str:
    """A fraction as a percentage with one decimal.

    Examples
    --------
    >>> percent(0.9876)
    '98.8 %'
    """
    return f"{100 * v:.1f} %"


@dataclass(frozen=True, eq=False)
class Loaded:
    """One stored run: its task, environment, recording and metrics."""

    task: object
    env: Environment
    rec: Recording
    metrics: dict

    @classmethod
    def of(cls, out, task, envs: dict | None = None) -> Loaded:
        """The stored run of ``task`` under ``out``; ``envs`` caches environments by file content
        (the runs of one environment share it, and loading one costs more than its recording)."""
        d = out / "runs" / task.key
        text = (d / "environment.json").read_bytes()
        envs = {} if envs is None else envs
        if text not in envs:
            envs[text] = Environment.from_file(d / "environment.json")
        env = envs[text]
        return cls(task, env, Recording.load(d / "trajectory.npz", env), read_json(d / "metrics.json"))

    @property
    def coverage(self) -> np.ndarray:
        return np.asarray(self.rec.coverage, dtype=float)


class Context:
    """The loaded runs of one reconstruction of one study, by role, and a memo for derived numbers."""

    def __init__(self, runs: Mapping[str, list[Loaded]], label: str, trial: int | None = None):
        self.runs = dict(runs)
        self.label = label
        self.trial = trial
        self._memo: dict = {}

    def one(self, role: str) -> Loaded:
        (run,) = self.runs[role]
        return run

    def memo(self, key, fn):
        """``fn()``, computed once per context."""
        if key not in self._memo:
            self._memo[key] = fn()
        return self._memo[key]

    def geodesic_series(self, role: str) -> np.ndarray:
        """H_g at every record of ``role``'s run (exact, as H)."""
        run = self.one(role)

        def series():
            return np.array([geodesic_coverage(run.env, p, run.rec.radii) for p in run.rec.positions])

        return self.memo(("H_g", role), series)

    def geodesic_final(self, role: str) -> float:
        """H_g at the last record of ``role``'s run (from the series if it was already computed)."""
        if ("H_g", role) in self._memo:
            return float(self._memo["H_g", role][-1])
        run = self.one(role)
        return float(
            self.memo(
                ("H_g end", role), lambda: geodesic_coverage(run.env, run.rec.positions[-1], run.rec.radii)
            )
        )


@dataclass(frozen=True)
class Outcome:
    """What one reconstruction gives for one claim."""

    met: bool
    value: float | None
    ours: str
    detail: str = ""


@dataclass(frozen=True)
class ClaimSpec:
    """One claim of Section 4 (module notes)."""

    id: str
    claim: str
    paper: str
    source: str
    tolerance: str
    evaluate: Callable[[Context], Outcome] = field(repr=False)
    kind: str = CHECK
    note: str = ""

    def __post_init__(self):
        if self.kind not in (CHECK, BY_CONSTRUCTION):
            raise ValueError(f"claim {self.id!r}: kind must be {CHECK!r} or {BY_CONSTRUCTION!r}")

    def row(self, outcome: Outcome, robust: dict, study: str) -> dict:
        """The claim as ``report.json`` holds it."""
        return {
            "id": self.id,
            "study": study,
            "claim": self.claim,
            "kind": self.kind,
            "paper": self.paper,
            "source": self.source,
            "tolerance": self.tolerance,
            "ours": outcome.ours,
            "met": bool(outcome.met),
            "value": None if outcome.value is None else float(outcome.value),
            "detail": outcome.detail,
            "note": self.note,
            "robustness": robust,
        }


def robustness(outcomes: list[Outcome], rule: dict) -> dict:
    """``{"trials": n, "met": k, ...}`` over the trial outcomes, with the rule that drew them.

    Examples
    --------
    >>> robustness([Outcome(True, 1.0, ""), Outcome(False, 0.5, "")], {"rule": "r"})["met"]
    1
    """
    return {
        "trials": len(outcomes),
        "met": sum(bool(o.met) for o in outcomes),
        **rule,
        "values": [None if o.value is None else float(o.value) for o in outcomes],
        "verdicts": [bool(o.met) for o in outcomes],
        "ours": [o.ours for o in outcomes],
    }


def largest_drop(series) -> float:
    """The largest fall between consecutive values (0 if none).

    Examples
    --------
    >>> largest_drop([0.1, 0.3, 0.25, 0.4])
    0.04999999999999999
    """
    s = np.asarray(series, dtype=float)
    return float(max(0.0, -np.min(np.diff(s)))) if len(s) > 1 else 0.0


def path_length(xy) -> float:
    """Length of the polyline of one robot's recorded positions, (T, 2)."""
    return float(np.sum(np.linalg.norm(np.diff(np.asarray(xy), axis=0), axis=1)))


def clipped(env, x, r) -> list[dict]:
    """Robots whose visibility disc is cut by walls (below :data:`USED_FRACTION` of the sensing disc)."""
    out = []
    for i, (p, ri) in enumerate(zip(x, r, strict=True)):
        used = visibility_disc(env, p, ri).area / (math.pi * ri * ri)
        if used < USED_FRACTION:
            out.append(
                {"robot": i, "position": [round(float(c), 4) for c in p], "used": round(float(used), 4)}
            )
    return out


def drawdown(series) -> float:
    """The largest fall of a series below its running maximum (0 if it never falls).

    Unlike the largest fall between consecutive records, this does not shrink when the same
    descent is sampled more finely, so a law that keeps lowering H fails the convergence row.

    Examples
    --------
    >>> drawdown([0.1, 0.3, 0.25, 0.2, 0.4])
    0.09999999999999998
    >>> largest_drop([0.1, 0.3, 0.25, 0.2, 0.4])
    0.04999999999999999
    """
    s = np.asarray(series, dtype=float)
    return float(np.max(np.maximum.accumulate(s) - s)) if len(s) else 0.0


def refined(role: str, m: int) -> str:
    """The name of the role that reruns ``role`` at ctrl_dt τ/m (sim_dt scaled with it).

    Examples
    --------
    >>> refined("run", 4)
    'run@tau/4'
    """
    return f"{role}@tau/{m}"


CONVERGENCE_RATIO = {2: 0.75, 4: 0.5}
"""m → the most the drawdown of H at ctrl_dt τ/m may be, as a fraction of its drawdown at τ.

Theorem 1 holds for the continuous flow; the sampled law departs from it by a
discretisation error that vanishes with the control period.  Halving τ twice
must at least halve the drawdown (full mode, τ/4), halving it once must cut it
by a quarter (quick mode, τ/2): an error of order τ^(1/2) or faster.  A law that
descends does not pass: its drawdown is the descent itself, the same at every τ."""

CONVERGENCE_FLOOR = 1e-9
"""A drawdown of H at or below this (of |A|) at the finest τ is met outright: H is exact to ~1e-12,
and a run that never falls by more than 1e-9 has nothing left to shrink."""


def convergence_claim(
    claim_id: str,
    what: str,
    role: str,
    *,
    geodesic: bool = False,
    source: str = MONOTONE_SOURCE,
    part: Callable[[Loaded], slice] | None = None,
) -> ClaimSpec:
    """Theorem 1 in discrete time for one run: its drawdown of H shrinks with ctrl_dt (H_g for the geodesic law).

    The context holds ``role`` (the run at its ctrl_dt τ) and :func:`refined` roles at
    τ/2 and, in full mode, τ/4, with records at the same times in seconds.  Met when the
    drawdown at the finest τ/m is at most :data:`CONVERGENCE_RATIO` [m] of the drawdown at
    τ, or at most :data:`CONVERGENCE_FLOOR`.  ``part(run)`` picks the records judged (all
    of them without it), e.g. those after a failure.
    """
    name = "H_g" if geodesic else "H"

    def evaluate(ctx: Context) -> Outcome:
        ms = [m for m in sorted(CONVERGENCE_RATIO) if refined(role, m) in ctx.runs]
        if not ms:
            raise KeyError(f"claim {claim_id!r}: no run of {role!r} at a finer control period")
        names = [role] + [refined(role, m) for m in ms]
        series = [ctx.geodesic_series(r) if geodesic else ctx.one(r).coverage for r in names]
        if part is not None:
            series = [s[part(ctx.one(r))] for s, r in zip(series, names, strict=True)]
        downs = [drawdown(s) for s in series]
        m, first, last = ms[-1], downs[0], downs[-1]
        met = last <= CONVERGENCE_FLOOR or last <= CONVERGENCE_RATIO[m] * first
        tau = float(ctx.one(role).metrics["ctrl_dt"])
        steps = ", ".join(
            f"{d:.2e} at τ/{k}" if k > 1 else f"{d:.2e} at τ = {tau:g} s"
            for k, d in zip([1, *ms], downs, strict=True)
        )
        detail = f"drawdown of {name} below its running maximum: {steps}"
        if geodesic:
            detail += f"; its true visibility H: {drawdown(ctx.one(role).coverage):.2e} at τ"
        return Outcome(
            met,
            last / first if first > 0 else 0.0,
            f"drawdown {first:.2e} at τ → {last:.2e} at τ/{m} (×{last / first:.2f})"
            if first > 0
            else f"drawdown {first:.2e} at τ → {last:.2e} at τ/{m}",
            detail,
        )

    return ClaimSpec(
        claim_id,
        f"{what}: {name}(t) non-decreasing up to a discretisation error that shrinks with ctrl_dt",
        "monotone (continuous time)",
        source,
        "drawdown at τ/4 <= 0.5 × drawdown at τ (quick: τ/2 <= 0.75 ×), or <= 1e-9 "
        "(claims.CONVERGENCE_RATIO: an error of order τ^(1/2) or faster vanishes with τ; a falling law's does not)",
        evaluate,
    )
