"""Run every study's quick-mode tasks under the broken laws of :mod:`tests.support.broken`; judge each claim.

Usage::

    from tests.support.falsify import LAWS, broken_context, verdicts

    ctx = broken_context(study, "flipped")        # a Context of the study's runs under that law
    table = verdicts(study)                       # {claim id: {law: met}} over every law of LAWS

The broken runs are the study's quick-mode tasks (``MODES["quick"]`` of
:mod:`sim.experiments.reproduction`, the bundled reconstruction, no trials),
each simulated with the kinematic engine (:func:`sim.experiments.run.headless_recording`,
``law=``) and held in memory as a :class:`sim.experiments.claims.Loaded` whose
metrics are :func:`sim.experiments.run.metrics_of` of the recording.  Runs are
cached for the session by (task key, law, start), so a task shared by two
studies (the failure study's intact run is study 1's) runs once per law.

Durations: a broken run lasts as long as its quick-mode task (20 s simulated; 60 s for study 4,
30 s for study 5), about 100 s for every study and law on one core.  :data:`MAX_DURATION` cuts them
if that ever becomes too slow (the claims judge end states and whole series, and a broken law shows
what it is within 20 s); a run with events then keeps :data:`AFTER_EVENTS` seconds after its last one.

The laws (:data:`LAWS`): ``still`` (:class:`~tests.support.broken.Still`),
``flipped`` (:class:`~tests.support.broken.Flipped` of the run's own law),
``random`` (:class:`~tests.support.broken.RandomStep` of it, seed :data:`SEED`)
and ``held`` (:class:`~tests.support.broken.Still` from the placement of
:data:`tests.support.broken.HELD`, or from the run's own start where it names none).
"""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

import numpy as np

from sim.experiments.claims import CHECK, Context, Loaded
from sim.experiments.reproduction import MODES, STUDIES
from sim.experiments.run import headless_recording, metrics_of
from sim.experiments.scenario import with_overrides
from tests.support.broken import Flipped, RandomStep, Still, held_for

__all__ = [
    "AFTER_EVENTS",
    "LAWS",
    "LAW_INDEPENDENT",
    "MAX_DURATION",
    "SEED",
    "broken_context",
    "broken_run",
    "counted",
    "errors",
    "survivors",
    "table_text",
    "verdicts",
]

LAWS = ("still", "flipped", "random", "held")
"""The broken laws every claim is judged under (module notes)."""

SEED = 20150501
"""The seed of the ``random`` law's directions."""

MAX_DURATION: float | None = None
"""Simulated seconds of a broken run at most; ``None``: the task's own duration (module notes)."""

AFTER_EVENTS = 10.0
"""With :data:`MAX_DURATION`, the simulated seconds a broken run keeps after its last event."""

LAW_INDEPENDENT = {
    "study3-tessellation": (
        "the wall-clock cost of rasterising both power diagrams at the final states: every law gives "
        "final states whose geodesic raster costs more; shown to fail on a constructed Context in "
        "tests/experiments/test_falsify.py"
    ),
}
"""Counted claims that do not depend on the law, by id: each fails on a constructed input instead."""

MODE = MODES["quick"]

_RUNS: dict = {}
_ERRORS: dict = {}


def _law(name: str, scenario):
    own = scenario.controller.make(scenario.env)
    if name in ("still", "held"):
        return Still()
    if name == "flipped":
        return Flipped(own)
    if name == "random":
        return RandomStep(own, SEED)
    raise KeyError(f"unknown broken law {name!r} (known: {', '.join(LAWS)})")


def _duration(scenario) -> float:
    if MAX_DURATION is None:
        return scenario.run.duration
    last = max((e.time for e in scenario.schedule.events), default=0.0)
    return min(scenario.run.duration, max(MAX_DURATION, last + AFTER_EVENTS))


def broken_run(study: str, role: str, index: int, count: int, task, law: str) -> Loaded:
    """Run ``task`` (run ``index`` of the ``count`` of ``role`` of ``study``) under the broken law ``law``;
    cached for the session."""
    with tempfile.TemporaryDirectory(prefix="viscov-falsify-") as d:
        # the scenario names its environment file in d: overrides read it again
        scenario = task.scenario(Path(d))
        changes = {"run.duration": _duration(scenario)}
        held = held_for(study, role) if law == "held" else None
        if held is not None and held.applies(dict(task.overrides), index, count):
            changes["robots.positions"] = np.asarray(held.build(scenario), dtype=float).tolist()
        start = np.asarray(changes.get("robots.positions", scenario.robots.positions_array), dtype=float)
        # the held law without a placement is the still run: one cache entry for both
        kind = "still" if law == "held" else law
        key = (task.key, kind, hashlib.sha256(start.tobytes()).hexdigest()[:16], changes["run.duration"])
        if key not in _RUNS:
            scenario = with_overrides(scenario, changes)
            rec = headless_recording(scenario, "kinematic", task.record_every, law=_law(kind, scenario))
            _RUNS[key] = Loaded(task, scenario.env, rec, metrics_of(rec, scenario))
    return _RUNS[key]


def broken_context(study, law: str, mode=MODE) -> Context:
    """The Context of ``study`` (a :class:`~sim.experiments.studies.Study`) whose every role's runs are
    the broken law's runs of that role's tasks in ``mode`` (default: quick)."""
    runs = {}
    for role in study.roles:
        if mode.name not in role.modes:
            continue
        tasks = role.tasks(study.name, mode, None)
        runs[role.name] = [
            broken_run(study.name, role.name, k, len(tasks), t, law) for k, t in enumerate(tasks)
        ]
    return Context(runs, f"{study.name} under {law}")


def verdicts(study, laws=LAWS, mode=MODE) -> dict:
    """``{claim id: {law: met}}`` for every claim of ``study`` under every broken law of ``laws``.

    ``met`` is ``None`` where the evaluator raised (the error is in :func:`errors`).
    """
    table = {c.id: {} for c in study.claims}
    for law in laws:
        ctx = broken_context(study, law, mode)
        for c in study.claims:
            try:
                table[c.id][law] = bool(c.evaluate(ctx).met)
            except Exception as exc:  # an evaluator that breaks is reported, not a verdict
                table[c.id][law] = None
                _ERRORS[c.id, law] = f"{type(exc).__name__}: {exc}"
    return table


def errors() -> dict:
    """``{(claim id, law): message}`` of the evaluators that raised in :func:`verdicts`."""
    return dict(_ERRORS)


def counted(studies=STUDIES) -> list:
    """(study, claim) of every counted claim (``kind == "check"``), extension studies included."""
    return [(s, c) for s in studies for c in s.claims if c.kind == CHECK]


def survivors(table: dict, studies=STUDIES) -> list[str]:
    """The counted claims of ``table`` (``{claim id: {law: met}}``) that no broken law made fail,
    except those of :data:`LAW_INDEPENDENT`."""
    return [
        c.id
        for _, c in counted(studies)
        if c.id in table and c.id not in LAW_INDEPENDENT and not any(v is False for v in table[c.id].values())
    ]


def table_text(tables: dict) -> str:
    """The verdict table (claim id × law → met) as aligned text, a ``*`` marking the by-construction rows."""
    kinds = {c.id: c.kind for s in STUDIES for c in s.claims}
    rows = [(cid, row) for t in tables.values() for cid, row in t.items()]
    width = max(len(cid) for cid, _ in rows) + 2
    head = "claim".ljust(width) + "".join(law.ljust(9) for law in LAWS)
    lines = [head]
    for cid, row in rows:
        mark = "" if kinds.get(cid) == CHECK else " *"
        cells = "".join(
            {True: "met", False: "FAIL", None: "error"}.get(row.get(law, "-"), "-").ljust(9) for law in LAWS
        )
        lines.append((cid + mark).ljust(width) + cells)
    return "\n".join(lines)
