"""Reproduce the paper's simulation studies 1-5, the Fig. 19 sweep and Table 1; compare with its claims.

:func:`reproduce` runs, through :mod:`sim.experiments.sweep` (so an interrupted
reproduction resumes and finished runs are reused):

* the bundled scenarios ``study1`` ... ``study5`` and ``study3-geodesic`` (reconstructions: the
  paper draws its environments but gives no coordinates; each file says what it assumed);
* the Fig. 19 sweep ``assets/sweeps/fig19.toml`` (study-3 radii × k);
* Table 1 ``assets/sweeps/table1.toml`` (study 3 plus r = 0.5 nodes, N = 12, 14, 18), and in the
  full mode two other placements of the added nodes, to show how much Table 1 depends on them;
* in the full mode, the study-1 upper-bound probe ``assets/sweeps/study1-bound.toml`` (the study-1
  nodes in a convex domain of area 1), reported next to the study-1 claim.

It writes ``OUT/report.md`` and ``OUT/report.json`` (:mod:`sim.experiments.report`) with one
table, every claim of Section 4 next to our number and whether it is met, and the figures
(``OUT/figures``), which its ``figures`` hook draws (the command line passes
:func:`sim.viz.report_figures.draw_report_figures`).

It also runs an extension study that is not a claim of the paper (:mod:`sim.experiments.extension`):
packed starts on the bundled environments, with and without the escape of idle robots, reported
after the claims.

Quick mode (what CI runs, at most 90 s on two cores) is the same pipeline, coarser: every run at
ctrl_dt = 0.1 s and at most 20 s simulated (60 s for studies 4 and 5: taking turns, the 15 packed
robots of study 4 need that long to cross the passage), Fig. 19 at k = 0.5, 0.75, 1.0, 1.25, 1.5
only, H recorded every second control step, no placement-sensitivity or probe runs, and the
extension study on the study-3 environment only.
Its numbers are those of shorter runs and can differ from the full mode's; the report says which
mode made it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.experiments.bench import median_seconds
from sim.experiments.extension import extension_rows, extension_tasks
from sim.experiments.report import PAPER, Claim, percent, write_report
from sim.experiments.scenario import ASSETS, load_scenario
from sim.experiments.sweep import RunTask, load_spec, parse_spec, run_tasks
from sim.geometry import (
    Environment,
    cells,
    coverage,
    geodesic_cells,
    geodesic_coverage,
    halton_points,
    uniform_points,
    visibility_disc,
)
from sim.io import read_json
from sim.world import Recording

__all__ = [
    "DEFAULT_OUT",
    "FULL_PERCENT",
    "MONOTONE_TOL",
    "QUICK",
    "QUICK_K",
    "STUDIES",
    "FigureData",
    "reproduce",
]

DEFAULT_OUT = Path("reproduce")
"""Where ``viscov reproduce`` writes without ``--out``."""

STUDIES = ("study1", "study2", "study3", "study3-geodesic", "study4", "study5")

QUICK_K = [0.5, 0.75, 1.0, 1.25, 1.5]
"""The k of Fig. 19 in quick mode."""

QUICK = {"ctrl_dt": 0.1, "duration": 20.0, "duration_long": 60.0, "record_every": 2}
"""Quick-mode settings (see the module docstring)."""

STUDY1_RIGHT_PART_X = 1.202
"""x beyond which lies the right part of the study-1 environment (its three dead-end corridors)."""

STUDY4_UPPER_RIGHT = (2.6, 1.85)
"""The upper-right room of the study-4 environment: x ≥ 2.6, y ≥ 1.85 (see its description)."""

MONOTONE_TOL = 1e-4
"""Largest decrease of H(t) between two records still read as 'non-decreasing'."""

FULL_PERCENT = 0.995
"""H at or above this rounds to 100 % at the paper's precision (integer percents, Table 1)."""


@dataclass(frozen=True)
class FigureData:
    """What the report's figures show, as handed to :func:`reproduce`'s ``figures`` hook.

    Attributes
    ----------
    studies : Mapping[str, Recording]
        The recording of every study (Figs. 9-18), by name.
    geodesic_times, geodesic_coverage : ndarray
        H_g(t) of the geodesic law's study-3 run, under its own (geodesic) sensing model (Fig. 14).
    fig19 : list of dict
        One row per k: ``k``, ``final_coverage`` and ``max_coverage`` (Fig. 19).
    """

    studies: Mapping[str, Recording]
    geodesic_times: np.ndarray
    geodesic_coverage: np.ndarray
    fig19: list[dict]


FiguresHook = Callable[[FigureData, Path], None]
"""``figures(data, directory)`` draws the report's figures into ``directory``."""


# -- the runs -----------------------------------------------------------------------------------------


def _quick_set(scenario, long: bool = False) -> dict:
    d = QUICK["duration_long"] if long else QUICK["duration"]
    return {"run.ctrl_dt": QUICK["ctrl_dt"], "run.duration": min(d, scenario.run.duration)}


def _study_tasks(quick: bool) -> dict[str, RunTask]:
    out = {}
    for name in STUDIES:
        s = load_scenario(name)
        fixed = _quick_set(s, long=name in ("study4", "study5")) if quick else {}
        spec = parse_spec(
            {"name": name, "set": fixed, "record_every": QUICK["record_every"] if quick else 1}, scenario=s
        )
        out[name] = spec.tasks()[0]
    return out


def _fig19_tasks(quick: bool) -> list[RunTask]:
    spec = load_spec(ASSETS / "sweeps" / "fig19.toml")
    if not quick:
        return spec.tasks()
    data = {
        "name": "fig19-quick",
        "engine": spec.engine,
        "record_every": spec.record_every,
        "set": _quick_set(spec.scenario),
        "grid": {"robots.radii_scale": QUICK_K},
    }
    return parse_spec(data, scenario=spec.scenario).tasks()


def _table1_tasks(quick: bool) -> list[RunTask]:
    spec = load_spec(ASSETS / "sweeps" / "table1.toml")
    if not quick:
        return spec.tasks()
    data = {
        "name": "table1-quick",
        "engine": spec.engine,
        "record_every": spec.record_every,
        "set": _quick_set(spec.scenario),
        "variants": [dict(v) for v in spec.variants],
    }
    return parse_spec(data, scenario=spec.scenario).tasks()


def _placement_tasks() -> list[RunTask]:
    """Table 1 with two other placements of the added nodes (full mode only; a sensitivity check).

    ``later Halton``: the m added nodes take the Halton points after the eight that Table 1 uses;
    ``uniform``: m points drawn uniformly in A (numpy ``default_rng(N)``), at least 0.05 from ∂A.
    """
    spec = load_spec(ASSETS / "sweeps" / "table1.toml")
    base = spec.scenario
    env = base.env
    x = [list(p) for p in base.robots.positions]
    r = list(base.robots.radii)
    variants = []
    for n in (12, 14, 18):
        m = n - 10
        later = halton_points(env, m, margin=0.05, skip=9 + 8)
        for label, extra in (
            ("later Halton", later),
            ("uniform", uniform_points(env, m, np.random.default_rng(n), margin=0.05)),
        ):
            variants.append(
                {
                    "label": f"{label} N = {n}",
                    "robots.positions": x + [[round(float(c), 4) for c in p] for p in extra],
                    "robots.radii": r + [0.5] * m,
                }
            )
    data = {"name": "table1-placements", "engine": spec.engine, "record_every": spec.record_every}
    return parse_spec({**data, "variants": variants}, scenario=base).tasks()


# -- reading the runs ---------------------------------------------------------------------------------


def _load(out: Path, task: RunTask):
    d = out / "runs" / task.key
    env = Environment.from_file(d / "environment.json")
    return env, Recording.load(d / "trajectory.npz", env), read_json(d / "metrics.json")


def _min_step(cov) -> float:
    cov = np.asarray(cov, dtype=float)
    return float(np.min(np.diff(cov))) if len(cov) > 1 else 0.0


def _path_length(xy) -> float:
    """Length of the polyline of one robot's recorded positions, (T, 2)."""
    return float(np.sum(np.linalg.norm(np.diff(np.asarray(xy), axis=0), axis=1)))


def _clipped(env, x, r) -> list[dict]:
    """Robots whose final visibility disc is smaller than their sensing disc: part of B_i they cannot use."""
    out = []
    for i, (p, ri) in enumerate(zip(x, r, strict=True)):
        used = visibility_disc(env, p, ri).area / (math.pi * ri * ri)
        if used < 0.999:  # 0.1 %: far above the exact-area round-off, below any visible cut
            out.append(
                {"robot": i, "position": [round(float(c), 4) for c in p], "used": round(float(used), 4)}
            )
    return out


def _study_summary(rec, metrics) -> dict:
    cov = np.asarray(rec.coverage)
    return {
        "final_coverage": float(cov[-1]),
        "initial_coverage": float(cov[0]),
        "max_coverage": float(rec.max_coverage),
        "ratio": float(cov[-1] / rec.max_coverage),
        "min_step": _min_step(cov),
        "simulated_seconds": float(rec.times[-1]),
        "records": len(cov),
        "wall_seconds": float(metrics.get("wall_seconds", float("nan"))),
        "robots": len(rec.radii),
    }


def _monotone(claim_id: str, claim: str, s: dict) -> Claim:
    return Claim(
        claim_id,
        claim,
        "monotone",
        f"largest decrease between records {max(0.0, -s['min_step']):.2e}",
        s["min_step"] >= -MONOTONE_TOL,
        s["min_step"],
        f"tolerance {MONOTONE_TOL:g} per record",
    )


# -- one function per study ---------------------------------------------------------------------------


def _study1(report: dict, out: Path, bound) -> tuple[Claim, Claim]:
    """Study 1 (Figs. 9, 11): H ends at >= 99 % of C_max, and H(t) is non-decreasing (Theorem 1)."""
    s1 = report["studies"]["study1"]
    ratio = Claim(
        "study1",
        "Study 1 ends at >= 99 % of C_max (Fig. 11)",
        ">= 99 % of C_max = 1",
        f"{percent(s1['ratio'])} of C_max = {s1['max_coverage']:.3f}",
        s1["ratio"] >= PAPER["study1_ratio"],
        s1["ratio"],
        _bound_detail(out, bound, report),
    )
    return ratio, _monotone("study1-monotone", "Study 1: H(t) non-decreasing (Fig. 11)", s1)


def _bound_detail(out: Path, bound, report: dict) -> str:
    """The study-1 upper-bound probe (full mode): the same nodes in a convex domain of area 1."""
    if not bound:
        return "upper-bound probe (assets/sweeps/study1-bound.toml) runs in full mode only"
    ratios = []
    for t in bound:
        _, rec, _ = _load(out, t)
        ratios.append(float(rec.coverage[-1] / rec.max_coverage))
    report["study1_bound"] = {"ratios": ratios, "key": [t.key for t in bound]}
    return (
        f"upper-bound probe: the same 30 nodes in a convex regular 16-gon of area 1 (walls cut their "
        f"discs less than in any corridor layout) end at {', '.join(percent(r) for r in ratios)} of C_max "
        f"from {len(ratios)} Halton starts (best {percent(max(ratios))})"
    )


def _study2(report: dict, env, rec) -> list[Claim]:
    """Study 2 (Figs. 10, 11): below C_max, H non-decreasing, nodes blocked in the right part."""
    s2 = report["studies"]["study2"]
    clipped = _clipped(env, rec.positions[-1], rec.radii)
    right = [c for c in clipped if c["position"][0] > STUDY1_RIGHT_PART_X]
    s2["clipped_robots"] = clipped
    where = "; ".join(
        f"robot {c['robot']} at {tuple(c['position'])} uses {percent(c['used'])}" for c in clipped
    )
    return [
        Claim(
            "study2-below",
            "Study 2 ends below C_max (a local maximum)",
            "H < C_max = 0.587",
            f"H = {s2['final_coverage']:.4f} < C_max = {s2['max_coverage']:.4f} ({percent(s2['ratio'])})",
            s2["final_coverage"] < s2["max_coverage"],
            s2["ratio"],
        ),
        _monotone("study2-monotone", "Study 2: H(t) non-decreasing (Fig. 11)", s2),
        Claim(
            "study2-blocked",
            "Study 2: several nodes 'blocked' in the right part of the environment",
            "several, in the right part",
            f"{len(clipped)} robots with a cut visibility disc, {len(right)} of them in the right part "
            f"(x > {STUDY1_RIGHT_PART_X})",
            len(right) >= 2,
            float(len(right)),
            where or "no robot's visibility disc is cut by walls at the end",
        ),
    ]


def _study3(report: dict, loaded: dict) -> tuple[list[Claim], np.ndarray, np.ndarray]:
    """Study 3 (Figs. 12-14): the idle node, the geodesic law against ours, and tessellation times.

    Returns the claims and the geodesic run's H_g(t) samples (times, values) for Fig. 14.
    """
    env3, rec3, m3 = loaded["study3"]
    envg, recg, mg = loaded["study3-geodesic"]
    # "In both cases, a node remains idle throughout the simulation": ours and the geodesic law's run
    idle = int(np.argmin(rec3.radii))
    travel = _path_length(rec3.positions[:, idle])
    travel_g = _path_length(recg.positions[:, idle])
    step = max(1, len(recg.times) // 60)
    idx = sorted(set(range(0, len(recg.times), step)) | {len(recg.times) - 1})
    hg = np.array([geodesic_coverage(envg, recg.positions[k], recg.radii) for k in idx])
    s3, sg = report["studies"]["study3"], report["studies"]["study3-geodesic"]
    sg["final_geodesic_coverage"] = float(hg[-1])
    t_vis = median_seconds(lambda: cells(env3, rec3.positions[-1], rec3.radii), 5)
    t_geo = median_seconds(lambda: geodesic_cells(envg, recg.positions[-1], recg.radii), 3)
    report["tessellation_seconds"] = {
        "visibility_power_diagram": t_vis,
        "geodesic_power_diagram": t_geo,
        "note": "median wall time of one whole diagram at the final state of each run; "
        "sim.geometry.partition.cells (Algorithm 1, exact arcs) vs sim.geometry.geodesic.geodesic_cells "
        "(default grid resolution diam(A)/200 for the curved bisectors)",
    }
    for s, metrics in ((s3, m3), (sg, mg)):
        steps = max(1, round(s["simulated_seconds"] / float(metrics["ctrl_dt"])))
        s["wall_seconds_per_control_step"] = s["wall_seconds"] / steps
    claims = [
        Claim(
            "study3-idle",
            "Study 3: the node with the smallest range stays idle throughout, under both laws",
            "idle in both runs",
            f"r = {rec3.radii[idle]:g} node travelled {travel:.3f} (ours), {travel_g:.3f} (geodesic law)",
            # 1e-6: a node whose cell is empty gets u = 0 exactly; 1e-6 only absorbs the physics'
            # settling of a robot standing still
            max(travel, travel_g) < 1e-6,
            max(travel, travel_g),
        ),
        Claim(
            "study3-geodesic",
            "Study 3: the geodesic law of Thanou et al. (2013a) ends slightly higher (Fig. 14)",
            "geodesic slightly higher",
            f"geodesic H_g = {sg['final_geodesic_coverage']:.4f} (its own sensing model; true visibility "
            f"H of its run {sg['final_coverage']:.4f}) vs ours H = {s3['final_coverage']:.4f}",
            sg["final_geodesic_coverage"] > s3["final_coverage"],
            sg["final_geodesic_coverage"] - s3["final_coverage"],
            "at the end the geodesic run's H_g - H = "
            f"{sg['final_geodesic_coverage'] - sg['final_coverage']:.2e} "
            "(how much of its coverage lies in parts its robots cannot see); the rest of the gap is where "
            "each law's local maximum lies",
        ),
        Claim(
            "study3-tessellation",
            "Study 3: the geodesic power diagram is more expensive to compute than ours",
            "geodesic more expensive",
            f"{1e3 * t_geo:.2f} ms vs {1e3 * t_vis:.2f} ms per diagram ({t_geo / t_vis:.0f}x)",
            t_geo > t_vis,
            t_geo / t_vis,
        ),
    ]
    return claims, np.asarray(recg.times)[idx], hg


def _study4(report: dict, env, rec) -> list[Claim]:
    """Study 4 (Figs. 15-16): two nodes reach the upper right; the visibility polygons cover A at the end."""
    x4 = rec.positions[-1]
    upper_right = int(np.sum((x4[:, 0] >= STUDY4_UPPER_RIGHT[0]) & (x4[:, 1] >= STUDY4_UPPER_RIGHT[1])))
    inf = np.full(len(rec.radii), math.inf)
    vp0 = coverage(env, rec.positions[0], inf)
    vp1 = coverage(env, x4, inf)
    s4 = report["studies"]["study4"]
    s4.update(upper_right_robots=upper_right, vp_union_initial=vp0, vp_union_final=vp1)
    return [
        Claim(
            "study4-passage",
            "Study 4: two nodes traverse the narrow passage to the upper-right part",
            "2 nodes",
            f"{upper_right} nodes end in the upper-right room",
            upper_right >= 2,
            float(upper_right),
        ),
        Claim(
            "study4-partition",
            "Study 4: the visibility polygons do not cover A at t = 0 and cover A at the end",
            "|∪VP_i| < |A| initially, = |A| finally",
            f"|∪VP_i|/|A| = {percent(vp0)} initially, {percent(vp1)} finally; "
            f"H = {percent(s4['final_coverage'])} of C_max = {percent(s4['max_coverage'])}",
            vp0 < 1 and vp1 >= FULL_PERCENT,
            vp1,
        ),
    ]


def _study5(report: dict) -> list[Claim]:
    """Study 5 (Figs. 17-18): full coverage by two unlimited nodes, H increasing monotonically."""
    s5 = report["studies"]["study5"]
    return [
        Claim(
            "study5",
            "Study 5: two unlimited-range nodes reach full coverage (100 %)",
            "100 %",
            f"{percent(s5['final_coverage'])} (from {percent(s5['initial_coverage'])})",
            s5["final_coverage"] >= FULL_PERCENT,
            s5["final_coverage"],
            f"100 % at the paper's integer-percent precision means H >= {FULL_PERCENT}",
        ),
        _monotone("study5-monotone", "Study 5: H(t) increases monotonically (Fig. 18)", s5),
    ]


def _drops_text(ds) -> str:
    worst = max(ds, key=lambda d: d[2])
    return (
        f"{len(ds)} decrease{'s' if len(ds) > 1 else ''}, largest {worst[2]:.4f} "
        f"(k = {worst[0]:g} -> {worst[1]:g})"
    )


def _fig19(report: dict, out: Path, tasks) -> list[Claim]:
    """Fig. 19: H(k) increases monotonically until it reaches C_max, and reaches it once C_max = 1."""
    rows = []
    for t in tasks:
        _, rec, _ = _load(out, t)
        rows.append(
            {
                "k": float(t.overrides["robots.radii_scale"]),
                "final_coverage": float(rec.coverage[-1]),
                "max_coverage": float(rec.max_coverage),
                "key": t.key,
            }
        )
    rows.sort(key=lambda r: r["k"])
    report["fig19"] = rows
    hk = np.array([r["final_coverage"] for r in rows])
    drops = [
        (rows[j]["k"], rows[j + 1]["k"], float(hk[j] - hk[j + 1]))
        for j in range(len(rows) - 1)
        if hk[j + 1] < hk[j]
    ]
    # "increases monotonically with respect to the robots' sensing radii until it reaches a maximum
    # limit": checked strictly up to the first k at which H reaches C_max = 1 at the paper's
    # precision (FULL_PERCENT); from there on fig19-meets requires H to stay at that limit.
    k_reach = next(
        (r["k"] for r in rows if r["max_coverage"] >= 1.0 and r["final_coverage"] >= FULL_PERCENT), None
    )
    rising = [d for d in drops if k_reach is None or d[1] <= k_reach]
    after = [d for d in drops if d not in rising]
    reach_text = (
        f"up to k = {k_reach:g}, where H reaches C_max"
        if k_reach is not None
        else "over every k (H never reaches C_max)"
    )
    monotone = Claim(
        "fig19-monotone",
        "Fig. 19: achieved H increases monotonically in k until it reaches the maximum limit",
        "monotone in k up to C_max",
        (f"non-decreasing {reach_text}" if not rising else f"{_drops_text(rising)} {reach_text}")
        + (f"; after it: {_drops_text(after)}" if after else "; non-decreasing after it too"),
        not rising,
        float(max((d[2] for d in rising), default=0.0)),
        "; ".join(f"k {a:g} -> {b:g}: -{d:.4f}" for a, b, d in drops) or "no decrease at any k",
    )
    full = [r["k"] for r in rows if r["max_coverage"] >= 1.0]
    meets = [r["k"] for r in rows if r["max_coverage"] >= 1.0 and r["final_coverage"] >= FULL_PERCENT]
    k_star = next(
        (k for k in full if all(r["final_coverage"] >= FULL_PERCENT for r in rows if r["k"] >= k)), None
    )
    if full:
        stays = (
            f"H >= {percent(FULL_PERCENT)} for every k >= {k_star:g}"
            if k_star is not None
            else "never stays at C_max"
        )
        ours = f"{stays}; C_max = 1 from k = {full[0]:g}; H at k = {rows[-1]['k']:g}: {percent(hk[-1])}"
    else:
        ours = "C_max < 1 for every k run"
    reaches = Claim(
        "fig19-meets",
        "Fig. 19: achieved H reaches C_max once C_max = 1 (for large enough k)",
        "reaches C_max = 1",
        ours,
        k_star is not None,
        float(k_star) if k_star is not None else None,
        f"k with H >= {FULL_PERCENT}: {', '.join(f'{k:g}' for k in meets) or 'none'}",
    )
    return [monotone, reaches]


def _table1(report: dict, out: Path, tasks, placements) -> list[Claim]:
    """Table 1: the coverage reached with N = 12, 14, 18 nodes (and, in full mode, other placements)."""
    t1 = []
    for t in tasks:
        _, rec, _ = _load(out, t)
        t1.append(
            {
                "N": len(rec.radii),
                "final_coverage": float(rec.coverage[-1]),
                "max_coverage": float(rec.max_coverage),
            }
        )
    report["table1"] = t1
    claims = []
    for row in t1:
        paper = PAPER["table1"][row["N"]]
        claims.append(
            Claim(
                f"table1-N{row['N']}",
                f"Table 1: N = {row['N']} reaches {paper} % (C_max = 100 %)",
                f"{paper} %",
                f"{percent(row['final_coverage'])} (C_max {percent(row['max_coverage'])})",
                round(100 * row["final_coverage"]) >= paper,
                row["final_coverage"],
                "compared at the paper's precision: our H rounded to an integer percent",
            )
        )
    if placements:
        sens = []
        for t in placements:
            _, rec, _ = _load(out, t)
            sens.append({"placement": t.overrides["label"], "final_coverage": float(rec.coverage[-1])})
        report["table1_placements"] = sens
    return claims


def _analyse(out: Path, studies, fig19, table1, placements, bound, extension) -> tuple[dict, FigureData]:
    """The report (every number and claim) from the stored runs, and what its figures show."""
    report: dict = {"studies": {}}
    loaded = {}
    for name, task in studies.items():
        env, rec, metrics = _load(out, task)
        loaded[name] = (env, rec, metrics)
        report["studies"][name] = {"key": task.key, **_study_summary(rec, metrics)}
    study1, study1_monotone = _study1(report, out, bound)
    study2 = _study2(report, *loaded["study2"][:2])
    study3, geodesic_times, geodesic_coverage = _study3(report, loaded)
    claims = [
        study1,
        *study2,
        study1_monotone,
        *study3,
        *_study4(report, *loaded["study4"][:2]),
        *_study5(report),
        *_fig19(report, out, fig19),
        *_table1(report, out, table1, placements),
    ]
    report["claims"] = [c.as_dict() for c in claims]
    report["extension"] = extension_rows([(t, *_load(out, t)[1:]) for t in extension])
    data = FigureData(
        studies={name: rec for name, (_, rec, _) in loaded.items()},
        geodesic_times=geodesic_times,
        geodesic_coverage=geodesic_coverage,
        fig19=report["fig19"],
    )
    return report, data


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

    ``progress(done, total)`` is called as runs finish; ``figures(data,
    directory)`` draws the figures into ``out_dir/figures`` (none without it).
    ``workers`` and ``scheduler`` are those of :func:`sim.experiments.sweep.run_sweep`.

    Examples
    --------
    >>> sorted(PAPER["table1"].items())
    [(12, 95), (14, 97), (18, 100)]
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    studies = _study_tasks(quick)
    fig19 = _fig19_tasks(quick)
    table1 = _table1_tasks(quick)
    placements = [] if quick else _placement_tasks()
    bound = [] if quick else load_spec(ASSETS / "sweeps" / "study1-bound.toml").tasks()
    extension = extension_tasks(quick, QUICK["record_every"] if quick else 1)
    # The 30-robot studies first: the longest runs start early and the pool ends evenly.
    order = [
        studies["study1"],
        studies["study2"],
        *bound,
        *(studies[n] for n in STUDIES[2:]),
        *table1,
        *fig19,
        *placements,
        *extension,
    ]
    results = run_tasks(order, out, workers=workers, scheduler=scheduler, progress=progress)
    report, data = _analyse(out, studies, fig19, table1, placements, bound, extension)
    directory = out / "figures"
    if figures is not None:
        figures(data, directory)
    report.update(
        mode="quick" if quick else "full",
        runs=len(results),
        workers=f"scheduler {scheduler}"
        if scheduler is not None
        else f"{workers or 'one per core'} local workers",
        wall_seconds=time.perf_counter() - t0,
        quick_settings=QUICK if quick else None,
        figures=sorted(str(p.relative_to(out)) for p in directory.rglob("*.png")),
    )
    write_report(out, report)
    return report
