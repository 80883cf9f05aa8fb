"""The reproduction's report: every claim of Section 4 with its source, tolerance, verdict and robustness.

:func:`sim.experiments.reproduction.reproduce` builds the report (a dict) and
:func:`write_report` writes it as ``report.json`` and ``report.md``.  The
Markdown reads on its own: what was reproduced and how, the count of
reproduced claims (checks only: the ``by-construction`` rows are listed but
not counted), then one section per study with how its reconstruction was
chosen, how its trials were drawn, its figures next to its claims, and one row
per claim.
"""

from __future__ import annotations

from pathlib import Path

from sim.experiments.claims import BY_CONSTRUCTION, percent
from sim.io import atomic_write_text, write_json

__all__ = ["markdown", "verdict", "write_report"]


def _cell(text) -> str:
    """Table-cell text: pipes escaped, newlines folded."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def verdict(claim: dict) -> str:
    """``met`` / ``**not met**``, marked when the row holds by construction.

    Examples
    --------
    >>> verdict({"met": True, "kind": "check"}), verdict({"met": False, "kind": "by-construction"})
    ('met', '**not met** (by construction)')
    """
    text = "met" if claim["met"] else "**not met**"
    return f"{text} (by construction)" if claim["kind"] == BY_CONSTRUCTION else text


def _robust(claim: dict) -> str:
    r = claim["robustness"]
    return f"{r['met']}/{r['trials']}" if r["trials"] else "no trials"


def _summary(report: dict) -> list[str]:
    s = report["summary"]
    mean = "n/a" if s["mean_robustness"] is None else f"{s['mean_robustness']:.2f}"
    bc = [c for c in report["claims"] if c["kind"] == BY_CONSTRUCTION]
    lines = [
        "## What was reproduced",
        "",
        f"- **{s['reproduced']} of {s['checks']} checks reproduced** on the bundled reconstructions "
        f"({s['by_construction']} further rows hold by construction and are not counted: "
        f"{', '.join(c['id'] for c in bc) or 'none'}).",
        f"- **Mean robustness {mean}**: the mean over the checks of (trials met / trials run) on "
        f"{report['trials']} re-drawn reconstructions each ({s['trials_met']} of {s['trials_run']} trial "
        "verdicts met in all).",
        f"- Not reproduced: {', '.join(s['not_reproduced']) or 'none'}.",
        "",
    ]
    return lines


def _how(report: dict) -> list[str]:
    quick = report["quick_settings"]
    settings = (
        f"quick mode: every run at ctrl_dt = {quick['ctrl_dt']} s, at most {quick['duration']:g} s simulated "
        f"({quick['duration_long']:g} s for studies 4 and 5), studies recorded every {quick['record_every']} "
        "control step(s), Fig. 19 at 5 of its 21 values of k; the numbers are those of shorter runs"
        if quick
        else "full mode: the bundled run settings (assets/scenarios/*.toml), Fig. 19 at all 21 values of k"
    )
    return [
        "## How",
        "",
        "- The paper draws its environments and initial states but gives no coordinates: every bundled study "
        "is a **reconstruction** (assets/environments/*.json, assets/scenarios/*.toml say what was assumed). "
        "Each section below says how its reconstruction was chosen; where the choice was made on the claims "
        "themselves, the verdict alone says little, and the robustness says more.",
        "- **Verdict**: the claim's check on the bundled reconstruction, at the tolerance stated in its row.",
        f"- **Robustness** k/n: the same check on n = {report['trials']} reconstructions re-drawn by a fixed "
        "rule (stated per section, seeded with numpy default_rng([2015, family, t])): environment vertices "
        "jittered (same area), starts and unstated radii re-drawn.",
        "- **Convergence rows** (Theorem 1 in discrete time): the paper's law is continuous-time and is "
        "sampled every ctrl_dt, so H may fall by a discretisation error; each study reruns at ctrl_dt τ/2 "
        "(and τ/4 in full mode, bundled reconstruction only; trials compare τ and τ/2), sim_dt scaled with "
        "it, records at the same times, and the row compares the largest drawdown of H below its running "
        "maximum.",
        "- **Kinds**: a *check* could come out either way; a *by-construction* row is certain on the bundled "
        "reconstruction before anything runs; it is shown with what makes it certain and the check that "
        "replaces it, and is not counted.",
        f"- Run settings, {settings}; trials run Fig. 19 at 5 values of k in both modes.",
        f"- {report['runs']} runs, {report['wall_seconds']:.0f} s wall time ({report['run_seconds']:.0f} s "
        f"running, the rest judging and drawing), {report['workers']}.",
        "",
    ]


def _overview(report: dict) -> list[str]:
    lines = ["## All claims", "", "| id | claim | kind | verdict | robustness |", "|---|---|---|---|---|"]
    for c in report["claims"]:
        lines.append(f"| {c['id']} | {_cell(c['claim'])} | {c['kind']} | {verdict(c)} | {_robust(c)} |")
    return [*lines, ""]


def _figures(report: dict, ids) -> list[str]:
    have = set(report["figures"])
    out = []
    for f in ids:
        path = report["figure_paths"][f]
        if path in have:
            out += [f"![{report['figure_captions'][f]}]({path})", ""]
    return out


def _claim_table(claims: list[dict]) -> list[str]:
    lines = [
        "| id | claim | source | tolerance | ours | verdict | robustness |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        lines.append(
            f"| {c['id']} | {_cell(c['claim'])} | {_cell(c['source'])} | {_cell(c['tolerance'])} | "
            f"{_cell(c['ours'])} | {verdict(c)} | {_robust(c)} |"
        )
    lines.append("")
    for c in claims:
        notes = [t for t in (c["detail"], c["note"] and f"By construction: {c['note']}") if t]
        values = c["robustness"]["values"]
        if values:
            shown = ", ".join("none" if v is None else f"{v:.4g}" for v in values)
            notes.append(
                f"trial values: {shown} (verdicts: {''.join('+' if m else '-' for m in c['robustness']['verdicts'])})"
            )
        if notes:
            lines.append(f"- **{c['id']}**: " + "; ".join(notes))
    return [*lines, ""]


def _section(report: dict, name: str, section: dict) -> list[str]:
    claims = [c for c in report["claims"] if c["study"] == name]
    trials = section["trials"]
    lines = [
        f"## {section['title']}",
        "",
        *(
            ["- An extension of the reproduction, not a study of the paper: not in the count above."]
            if section.get("extension")
            else []
        ),
        f"- Reconstruction: {section['reconstruction']}.",
        f"- How it was chosen: {section['selection']}",
    ]
    if trials:
        lines.append(
            f"- Trials ({trials['count']}, family {trials['family']!r}, seed {trials['seed']}): environment "
            f"{trials['environment']}; {trials['rule']}."
        )
    lines.append("")
    lines += _figures(report, section["figures"])
    lines += _claim_table(claims)
    lines += _extras(name, section.get("summary") or {})
    return lines


def _extras(name: str, summary: dict) -> list[str]:
    lines = []
    if "h_and_hg" in summary:
        t = summary["h_and_hg"]
        lines += [
            "Both laws on both objectives (end of the runs):",
            "",
            "| law | H (visibility discs) | H_g (geodesic discs) |",
            "|---|---|---|",
            f"| the paper's (visibility power diagram) | {t['ours']['H']:.4f} | {t['ours']['H_g']:.4f} |",
            f"| Thanou et al. (2013a) (geodesic) | {t['geodesic']['H']:.4f} | {t['geodesic']['H_g']:.4f} |",
            "",
        ]
    if "tessellation_seconds" in summary:
        lines += ["Tessellation time per diagram (ms, medians of 3):", ""]
        lines += [
            "| final state of | raster, visibility | raster, geodesic | exact (Alg. 1) | traced geodesic |"
        ]
        lines += ["|---|---|---|---|---|"]
        for role, c in summary["tessellation_seconds"].items():
            lines.append(
                f"| {role} | {1e3 * c['raster_visibility']:.2f} | {1e3 * c['raster_geodesic']:.2f} | "
                f"{1e3 * c['exact_visibility']:.2f} | {1e3 * c['traced_geodesic']:.2f} |"
            )
        lines.append("")
    if "laws" in summary:
        lines += ["Study 5's start under the unlimited-range laws (not a claim of the paper):", ""]
        lines += ["| law | H(end) | time to H >= 99.5 % (s) | largest fall of H |", "|---|---|---|---|"]
        for r in summary["laws"]:
            reach = "never" if r["time_to_full"] is None else f"{r['time_to_full']:.1f}"
            lines.append(f"| {r['law']} | {r['final_coverage']:.4f} | {reach} | {r['largest_drop']:.2e} |")
        lines.append("")
    if name == "fig19" and "rows" in summary:
        lines += ["| k | C_max | H |", "|---|---|---|"]
        lines += [
            f"| {r['k']:g} | {r['max_coverage']:.4f} | {r['final_coverage']:.4f} |" for r in summary["rows"]
        ]
        lines.append("")
    if name == "table1" and "rows" in summary:
        lines += ["| N | C_max | H (ours) |", "|---|---|---|"]
        lines += [
            f"| {r['N']} | {percent(r['max_coverage'])} | {percent(r['final_coverage'])} |"
            for r in summary["rows"]
        ]
        lines.append("")
    if "extension_rows" in summary:
        lines += [
            'Each run stops once the swarm is still (`run.until = "converged"`) or at its cap; `escape` lets '
            "a robot that contributes nothing move until it does (`controllers.local_check`).",
            "",
            "| study | start | escape | H/C_max | still at (s) | t (s) | idle at start | idle at end | "
            "largest fall |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in summary["extension_rows"]:
            still = "-" if r["converged_at"] is None else f"{r['converged_at']:.1f}"
            lines.append(
                f"| {r['study']} | {r['start']} | {r['escape']} | {percent(r['ratio'])} | {still} | "
                f"{r['simulated_seconds']:.1f} | {r['idle_start']} | {r['idle_end']} | {r['largest_drop']:.1e} |"
            )
        lines.append("")
    if "failures" in summary:
        f = summary["failures"]
        lines += [
            f"Coverage around the failure of robots {', '.join(map(str, f['failed']))} at t = {f['time']:g} s:",
            "",
            "| H just before | H just after | H at the end | recovered | C_max of the survivors | H at the end, "
            "no failure |",
            "|---|---|---|---|---|---|",
            f"| {f['before']:.4f} | {f['after']:.4f} | {f['end']:.4f} | {percent(f['recovered'])} of the loss, "
            f"{percent(f['recoverable'])} of the most the survivors could regain "
            f"| {f['survivors_max_coverage']:.4f} | {f['intact_end']:.4f} |",
            "",
        ]
    if summary.get("placements"):
        lines += ["Other placements of the added nodes (sensitivity, full mode):", ""]
        lines += [f"- {p['placement']}: {percent(p['final_coverage'])}" for p in summary["placements"]]
        lines.append("")
    return lines


CHATTER_CAUSE = (
    "A robot chatters (`sim.experiments.chatter`: in some 1 s window more than 3 reversals of its "
    "displacement, each faster than the convergence rule's still speed, while its cell gains less than "
    "1e-9 |A|) where the sampled law steps back and forth across a kink of H, a place where ∂H/∂x_i "
    "jumps: a frontier of VP_i sweeps a wall as x_i crosses the extension of a wall edge through a "
    "reflex vertex, or a disc's arc meets a wall or another disc.  The continuous flow stops at such a "
    "maximum or slides along the kink; its sampled version holds u_i for ctrl_dt and overshoots it by up "
    "to the speed times ctrl_dt, so a robot at a kink maximum can keep stepping across it, a period-2 "
    "oscillation (Theorem 1's discretisation error, the drawdown of the convergence rows); the default "
    '`reversal = "slide"` follows the kink instead, as the continuous flow does.  The τ/2 and τ/4 '
    "reruns are recorded every 2 or 4 periods and not judged (n/a): chatter at the period does not "
    "show in such records."
)


def _chatter(report: dict) -> list[str]:
    rows = [(name, c) for name, s in report["studies"].items() for c in s["chattering"] or []]
    if not rows:
        return ["No robot of the bundled runs chatters (`sim.experiments.chatter`).", ""]
    lines = [
        CHATTER_CAUSE,
        "",
        "| run | robot | window (s) | reversals | cell area change |",
        "|---|---|---|---|---|",
    ]
    for name, c in rows:
        lines.append(
            f"| {name} | {c['robot']} | {c['start']:.2f}-{c['end']:.2f} | {c['reversals']} | {c['rise']:.1e} |"
        )
    return [*lines, ""]


def _runs(report: dict) -> list[str]:
    lines = [
        "## The bundled runs",
        "",
        "| run | H(0) | H(end) | C_max | H/C_max | largest fall | drawdown | chattering | at the end | "
        "records | t (s) | wall (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in report["studies"].items():
        if s["chattering"] is None:  # records every few periods: chatter at the period does not show
            chat = end = "n/a"
        else:
            chat = ", ".join(str(c["robot"]) for c in s["chattering"]) or "none"
            end = ", ".join(map(str, s["chattering_at_end"])) or "none"
        lines.append(
            f"| {name} | {s['initial_coverage']:.4f} | {s['final_coverage']:.4f} | {s['max_coverage']:.4f} | "
            f"{percent(s['ratio'])} | {max(0.0, -s['min_step']):.1e} | {s['drawdown']:.1e} | {chat} | {end} | "
            f"{s['records']} | {s['simulated_seconds']:.1f} | {s['wall_seconds']:.1f} |"
        )
    return [*lines, "", *_chatter(report)]


def markdown(report: dict) -> str:
    """``report.md`` (module notes)."""
    lines = [
        "# Reproduction of Kantaros, Thanou & Tzes (2015), Section 4",
        "",
        f"Mode: **{report['mode']}**, {report['trials']} re-drawn reconstructions per claim.",
        "",
    ]
    lines += _summary(report) + _how(report) + _overview(report)
    for name, section in report["sections"].items():
        lines += _section(report, name, section)
    lines += _runs(report)
    lines += _figures(report, ["robustness"])
    return "\n".join(lines) + "\n"


def write_report(out: Path, report: dict) -> None:
    """Write ``out/report.json`` and ``out/report.md``, each atomically."""
    write_json(Path(out) / "report.json", report)
    atomic_write_text(Path(out) / "report.md", markdown(report))
