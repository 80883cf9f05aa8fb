"""Reproduce the paper's Section 4 (studies 1-5, Fig. 19, Table 1) and judge every claim, with its robustness.

:func:`reproduce` iterates over :data:`STUDIES` (:mod:`sim.experiments.studies`,
:mod:`sim.experiments.study3`): for each study it runs the bundled
reconstruction's runs and those of ``n`` re-drawn reconstructions of its trial
family (:mod:`sim.experiments.trials`), all through
:mod:`sim.experiments.sweep` (so an interrupted reproduction resumes and
finished runs are reused), then applies each claim's evaluator to the bundled
runs (the verdict) and to every trial (the robustness ``{"trials": n, "met":
k}``).  It writes ``OUT/report.json`` and ``OUT/report.md``
(:mod:`sim.experiments.report`), and the figures into ``OUT/figures`` through
its ``figures`` hook (the command line passes
:func:`sim.viz.report_figures.draw_report_figures`); the perturbed trial
environments go to ``OUT/trials``.

Modes.  ``full``: the bundled run settings, 10 trials per claim.  ``quick``
(what CI runs): the same pipeline with 3 trials and coarser runs (every run at
ctrl_dt = 0.1 s, at most 20 s simulated, 60 s for studies 4 and 5, studies
recorded every second control step) and Fig. 19 at 5 of its 21 values of k;
its numbers are those of shorter runs and can differ from the full mode's.
Trials run Fig. 19 at those 5 values of k in both modes.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.experiments.chatter import chatter_at_end, chatter_of
from sim.experiments.claims import BY_CONSTRUCTION, CHECK, Context, Loaded, drawdown, refined, robustness
from sim.experiments.extension import extension_study
from sim.experiments.failures import failure_study
from sim.experiments.report import write_report
from sim.experiments.studies import QUICK, Mode, Redrawn, Study, hall_studies, study4, study5
from sim.experiments.study3 import fig19, study3, table1
from sim.experiments.sweep import RunTask, run_tasks
from sim.experiments.trials import FAMILIES
from sim.world import Recording

__all__ = ["DEFAULT_OUT", "FIGURES", "MODES", "STUDIES", "FigureData", "reproduce"]

DEFAULT_OUT = Path("reproduce")
"""Where ``viscov reproduce`` writes without ``--out``."""

MODES = {"quick": Mode("quick", 3), "full": Mode("full", 10)}
"""The modes and their number of re-drawn reconstructions per claim."""

STUDIES: tuple[Study, ...] = (
    *hall_studies(),
    study3(),
    study4(),
    study5(),
    fig19(),
    table1(),
    extension_study(),
    failure_study(),
)
"""Every study the reproduction runs, in report order; a new study is appended here."""

FIGURES = {
    "fig11": (
        "figures/fig11.png",
        "Fig. 11: H(t) of studies 1 and 2 and of study 2 from outside the corridors",
    ),
    "study1-states": ("figures/study1/states.png", "Fig. 9: study 1, initial and final states"),
    "study2-states": ("figures/study2/states.png", "Fig. 10: study 2, initial and final states"),
    "study2-hall-states": ("figures/study2-hall/states.png", "Study 2 from outside the corridors"),
    "fig14": ("figures/fig14.png", "Fig. 14: H and H_g of both laws, study 3"),
    "study3-states": ("figures/study3/states.png", "Fig. 12: study 3, the paper's law"),
    "study3-geodesic-states": ("figures/study3-geodesic/states.png", "Fig. 13: study 3, the geodesic law"),
    "study4-states": ("figures/study4/states.png", "Fig. 15: study 4, initial and final states"),
    "study4-coverage": ("figures/study4/coverage.png", "Fig. 16: H(t) of study 4"),
    "study5-states": ("figures/study5/states.png", "Fig. 17: study 5, initial and final states"),
    "study5-coverage": ("figures/study5/coverage.png", "Fig. 18: H(t) of study 5"),
    "study5-laws": ("figures/study5-laws.png", "Study 5's start under the three unlimited-range laws"),
    "fig19": ("figures/fig19.png", "Fig. 19: H and C_max against k (grey: the trials)"),
    "robustness": ("figures/robustness.png", "Each claim: trials met out of trials run"),
    "failures-coverage": (
        "figures/failures-run/coverage.png",
        "Extension: H(t) of study 1 with every third robot failing at t = 10 s (dashed line)",
    ),
    "failures-states": (
        "figures/failures-run/states.png",
        "Extension: study 1 with failures, initial and final states (failed robots crossed)",
    ),
}
"""Figure id → (path relative to OUT, caption); the ``figures`` hook draws them, the report embeds them."""


@dataclass(frozen=True)
class FigureData:
    """What the report's figures show, as handed to :func:`reproduce`'s ``figures`` hook.

    Attributes
    ----------
    runs : Mapping[str, Recording]
        The recording of every single-run role of the bundled reconstruction, by run label
        (``study1``, ``study2-hall``, ``study3-geodesic``, ...).
    geodesic : Mapping[str, list]
        H_g(t) at every record of the two study-3 runs (``"ours"``, ``"geodesic"``).
    fig19, fig19_trials : list
        Rows (``k``, ``final_coverage``, ``max_coverage``) of the bundled sweep and of each trial.
    laws : list of (str, Recording)
        Study 5's start under each unlimited-range law.
    claims : list of dict
        The claim rows of ``report.json``.
    paths : Mapping[str, tuple]
        :data:`FIGURES`.
    """

    runs: Mapping[str, Recording]
    geodesic: Mapping[str, list]
    fig19: list
    fig19_trials: list
    laws: list
    claims: list
    paths: Mapping[str, tuple]

    def path(self, figure: str) -> str:
        """Where figure ``figure`` goes, relative to OUT."""
        return self.paths[figure][0]


FiguresHook = Callable[[FigureData, Path], None]
"""``figures(data, out)`` draws the report's figures under ``out`` (at the paths of :data:`FIGURES`)."""


# -- planning -------------------------------------------------------------------------------------------


@dataclass
class Planned:
    """The tasks of one study: by role for the bundled reconstruction, and for each trial."""

    study: Study
    main: dict
    trials: list


def _plan(mode: Mode, out: Path) -> list[Planned]:
    draws = {}
    plans = []
    for study in STUDIES:
        roles = [r for r in study.roles if mode.name in r.modes]
        main = {r.name: r.tasks(study.name, mode, None) for r in roles}
        trials = []
        if study.family is not None:
            family = FAMILIES[study.family]
            for t in range(mode.trials):
                if (family.name, t) not in draws:
                    draw = family.draw(t)
                    draws[family.name, t] = Redrawn(draw, draw.write_environment(out / "trials"))
                trial = draws[family.name, t]
                tasks = {r.name: r.tasks(study.name, mode, trial) for r in roles if r.in_trials is True}
                tasks.update({r.name: tasks[r.in_trials] for r in roles if isinstance(r.in_trials, str)})
                trials.append(tasks)
        plans.append(Planned(study, main, trials))
    return plans


def _unique(plans: list[Planned]) -> list[RunTask]:
    """Every task once, the bundled runs first and the 30-robot studies before the rest."""
    seen, order = set(), []
    for group in ([p.main for p in plans], [t for p in plans for t in p.trials]):
        for tasks in group:
            for role_tasks in tasks.values():
                for task in role_tasks:
                    if task.key not in seen:
                        seen.add(task.key)
                        order.append(task)
    return order


# -- judging --------------------------------------------------------------------------------------------


def _context(out: Path, tasks: dict, label: str, trial: int | None, cache: dict, envs: dict) -> Context:
    """The loaded runs of one reconstruction; ``cache`` holds them by task key, ``envs`` their maps."""

    def load(task):
        if task.key not in cache:
            cache[task.key] = Loaded.of(out, task, envs)
        return cache[task.key]

    return Context({role: [load(t) for t in ts] for role, ts in tasks.items()}, label, trial)


def _run_summary(run: Loaded) -> dict:
    cov = run.coverage
    every_step = run.task.record_every == 1
    steps = max(1, round(float(run.rec.times[-1]) / float(run.metrics["ctrl_dt"])))
    return {
        "key": run.task.key,
        "final_coverage": float(cov[-1]),
        "initial_coverage": float(cov[0]),
        "max_coverage": float(run.rec.max_coverage),
        "ratio": float(cov[-1] / run.rec.max_coverage),
        "min_step": float(np.min(np.diff(cov))) if len(cov) > 1 else 0.0,
        "simulated_seconds": float(run.rec.times[-1]),
        "records": len(cov),
        "record_every": run.task.record_every,
        "wall_seconds": float(run.metrics["wall_seconds"]),
        "wall_seconds_per_control_step": float(run.metrics["wall_seconds"]) / steps,
        "robots": len(run.rec.radii),
        "controller": run.rec.controller,
        "drawdown": drawdown(cov),
        # chatter at the control period shows only in records of every period (sim.experiments.chatter)
        "chattering": [dataclasses.asdict(c) for c in chatter_of(run.rec)] if every_step else None,
        "chattering_at_end": [c.robot for c in chatter_at_end(run.rec)] if every_step else None,
    }


def _section(study: Study, mode: Mode) -> dict:
    family = FAMILIES[study.family] if study.family else None
    return {
        "title": study.title,
        "extension": study.extension,
        "reconstruction": study.reconstruction,
        "selection": study.selection,
        "claims": [c.id for c in study.claims],
        "figures": list(study.figures),
        "trials": None
        if family is None
        else {
            "family": family.name,
            "count": mode.trials,
            "rule": family.rule,
            "seed": family.seed_text,
            "environment": family.environment_text,
        },
    }


def _judge(out: Path, plans: list[Planned], mode: Mode) -> tuple[dict, dict]:
    """The report's claims, sections and run summaries, and the material of the figures."""
    cache: dict = {}
    envs: dict = {}
    report: dict = {"claims": [], "sections": {}, "studies": {}}
    material: dict = {"runs": {}, "trial_summaries": {}, "contexts": {}}
    for plan in plans:
        study = plan.study
        ctx = _context(out, plan.main, study.name, None, cache, envs)
        trials = [_context(out, t, study.name, k, cache, envs) for k, t in enumerate(plan.trials)]
        section = _section(study, mode)
        rule = (
            {} if section["trials"] is None else {k: v for k, v in section["trials"].items() if k != "count"}
        )
        for claim in study.claims:
            outcome = claim.evaluate(ctx)
            report["claims"].append(
                claim.row(outcome, robustness([claim.evaluate(c) for c in trials], rule), study.name)
            )
        if study.summarize is not None:
            section["summary"] = study.summarize(ctx)
            material["trial_summaries"][study.name] = [study.summarize(c) for c in trials]
        report["sections"][study.name] = section
        material["contexts"][study.name] = ctx
        for role in study.roles:
            runs = ctx.runs.get(role.name, [])
            if len(runs) == 1 and not role.source.endswith(".toml"):
                # a role with its own variants is not its scenario's run: it gets its own name
                if role.variants is not None:
                    name = f"{study.name}-{role.name}"
                else:
                    name = role.source if role.refine == 1 else refined(role.source, role.refine)
                report["studies"][name] = _run_summary(runs[0])
                if role.refine == 1:  # the reruns at τ/m are in the table, not in the figures
                    material["runs"][name] = runs[0].rec
    return report, material


def _counts(claims: list[dict], extensions=()) -> dict:
    """The reproduced count (paper checks only) and the mean robustness over them."""
    claims = [c for c in claims if c["study"] not in extensions]
    checks = [c for c in claims if c["kind"] == CHECK]
    ratios = [c["robustness"]["met"] / c["robustness"]["trials"] for c in checks if c["robustness"]["trials"]]
    every = [c["robustness"]["met"] / c["robustness"]["trials"] for c in claims if c["robustness"]["trials"]]
    return {
        "claims": len(claims),
        "checks": len(checks),
        "by_construction": sum(c["kind"] == BY_CONSTRUCTION for c in claims),
        "reproduced": sum(c["met"] for c in checks),
        "not_reproduced": [c["id"] for c in checks if not c["met"]],
        "mean_robustness": float(np.mean(ratios)) if ratios else None,
        "mean_robustness_all_rows": float(np.mean(every)) if every else None,
        "trials_met": sum(c["robustness"]["met"] for c in checks),
        "trials_run": sum(c["robustness"]["trials"] for c in checks),
    }


def _figure_data(report: dict, material: dict) -> FigureData:
    sections = report["sections"]
    five = material["contexts"]["study5"]
    labels = [row["law"] for row in sections["study5"]["summary"]["laws"]]
    recs = [run.rec for run in [five.one("run"), *five.runs.get("laws", [])]]
    return FigureData(
        runs=material["runs"],
        geodesic=sections["study3"]["summary"]["geodesic_series"],
        fig19=sections["fig19"]["summary"]["rows"],
        fig19_trials=[s["rows"] for s in material["trial_summaries"].get("fig19", [])],
        laws=list(zip(labels, recs, strict=True)),
        claims=report["claims"],
        paths=FIGURES,
    )


def reproduce(
    out_dir=DEFAULT_OUT,
    *,
    quick: bool = False,
    workers: int | None = None,
    scheduler=None,
    progress=None,
    figures: FiguresHook | None = None,
) -> dict:
    """Run everything (finished runs in ``out_dir/runs`` are reused) and write the report; return it.

    ``progress(done, total)`` is called as runs finish; ``figures(data, out)``
    draws the figures under ``out_dir`` (none without it).  ``workers`` and
    ``scheduler`` are those of :func:`sim.experiments.sweep.run_sweep`.

    Examples
    --------
    >>> [s.name for s in STUDIES]
    ['study1', 'study2', 'study3', 'study4', 'study5', 'fig19', 'table1', 'extension', 'failures']
    >>> MODES["quick"].trials, MODES["full"].trials
    (3, 10)
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    mode = MODES["quick" if quick else "full"]
    plans = _plan(mode, out)
    order = _unique(plans)
    results = run_tasks(order, out, workers=workers, scheduler=scheduler, progress=progress)
    t_runs = time.perf_counter() - t0
    report, material = _judge(out, plans, mode)
    data = _figure_data(report, material)
    if figures is not None:
        figures(data, out)
    report.update(
        mode=mode.name,
        trials=mode.trials,
        summary=_counts(report["claims"], {s.name for s in STUDIES if s.extension}),
        runs=len(results),
        workers=f"scheduler {scheduler}"
        if scheduler is not None
        else f"{workers or 'one per core'} local workers",
        run_seconds=t_runs,
        wall_seconds=time.perf_counter() - t0,
        quick_settings=QUICK if quick else None,
        figures=sorted(str(p.relative_to(out)) for p in (out / "figures").rglob("*.png")),
        figure_paths={k: v[0] for k, v in FIGURES.items()},
        figure_captions={k: v[1] for k, v in FIGURES.items()},
    )
    sections = report["sections"]
    report["fig19"] = sections["fig19"]["summary"]["rows"]
    report["table1"] = sections["table1"]["summary"]["rows"]
    report["table1_placements"] = sections["table1"]["summary"].get("placements")
    report["tessellation_seconds"] = sections["study3"]["summary"]["tessellation_seconds"]
    report["study5_laws"] = sections["study5"]["summary"]["laws"]
    write_report(out, report)
    return report
