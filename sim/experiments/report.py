"""The reproduction's report: the claims of the paper's Section 4 next to ours, as JSON and Markdown.

:func:`sim.experiments.reproduction.reproduce` builds the report (a dict) and
:func:`write_report` writes it as ``report.json`` and ``report.md``: one table
with every claim, what the paper says, our number and whether it is met, then
the details, the studies, Fig. 19, Table 1, the tessellation times and the
figures.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sim.io import atomic_write_text, write_json

__all__ = ["PAPER", "Claim", "markdown", "percent", "write_report"]

PAPER = {"study1_ratio": 0.99, "table1": {12: 95, 14: 97, 18: 100}}
"""The paper's numbers that the claims are checked against (Section 4, Fig. 11, Table 1)."""


@dataclass(frozen=True)
class Claim:
    """One row of the report: what the paper says, what we measured, and whether it holds."""

    id: str
    claim: str
    paper: str
    ours: str
    met: bool
    value: float | None = None
    detail: str = ""

    def as_dict(self) -> dict:
        """The claim as ``report.json`` holds it.

        Examples
        --------
        >>> Claim("x", "H grows", "monotone", "yes", True, 0.5).as_dict()["met"]
        True
        """
        return {
            "id": self.id,
            "claim": self.claim,
            "paper": self.paper,
            "ours": self.ours,
            "met": bool(self.met),
            "value": self.value,
            "detail": self.detail,
        }


def percent(v: float) -> str:
    """A fraction as a percentage with one decimal.

    Examples
    --------
    >>> percent(0.9876)
    '98.8 %'
    """
    return f"{100 * v:.1f} %"


def markdown(report: dict) -> str:
    """``report.md``: the claims table first, then the details behind it."""
    lines = [
        "# Reproduction of Kantaros, Thanou & Tzes (2015), Section 4",
        "",
        f"Mode: **{report['mode']}** ({report['runs']} runs, {report['wall_seconds']:.0f} s wall time, "
        f"{report['workers']}).  Every environment is a reconstruction (the paper draws them only); "
        "see `assets/environments/*.json` and `assets/scenarios/*.toml` for what was assumed.",
        "",
        "| Claim | Paper | Ours | Met |",
        "|---|---|---|---|",
    ]
    for c in report["claims"]:
        lines.append(f"| {c['claim']} | {c['paper']} | {c['ours']} | {'yes' if c['met'] else '**no**'} |")
    lines += ["", "## Details", ""]
    for c in report["claims"]:
        if c["detail"]:
            lines.append(f"- **{c['id']}**: {c['detail']}")
    lines += _studies(report) + _fig19_and_table1(report) + _tessellation_and_figures(report)
    lines += _extension(report)
    return "\n".join(lines) + "\n"


def _extension(report: dict) -> list[str]:
    """The extension study (:mod:`sim.experiments.extension`): not a claim of the paper."""
    rows = report.get("extension") or []
    if not rows:
        return []
    lines = [
        "",
        "## Extension (not a claim of the paper): packed starts, with and without escape",
        "",
        "The robots of each study on its environment, released packed (`depot`: around the study's "
        "first start; `corner`: in the corner of A nearest its bounding box's lower left), the law on "
        "local data only; `escape` lets a robot that contributes nothing move until it does "
        "(`controllers.local_check`).  Each run stops once the swarm is still (`run.until = "
        '"converged"`) or at its cap.',
        "",
        "| Study | Start | Escape | H/C_max | still at (s) | t (s) | idle at start | idle at end | "
        "largest drop |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        still = "-" if r["converged_at"] is None else f"{r['converged_at']:.1f}"
        lines.append(
            f"| {r['study']} | {r['start']} | {r['escape']} | {percent(r['ratio'])} | {still} | "
            f"{r['simulated_seconds']:.1f} | {r['idle_start']} | {r['idle_end']} | {r['largest_drop']:.1e} |"
        )
    return lines


def _studies(report: dict) -> list[str]:
    lines = [
        "",
        "## Studies",
        "",
        "| Study | H(0) | H(end) | C_max | H/C_max | largest drop | t (s) | wall (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, s in report["studies"].items():
        lines.append(
            f"| {name} | {s['initial_coverage']:.4f} | {s['final_coverage']:.4f} | {s['max_coverage']:.4f} | "
            f"{percent(s['ratio'])} | {max(0.0, -s['min_step']):.1e} | {s['simulated_seconds']:.1f} | "
            f"{s['wall_seconds']:.1f} |"
        )
    return lines


def _fig19_and_table1(report: dict) -> list[str]:
    lines = ["", "## Fig. 19", "", "| k | C_max | H |", "|---|---|---|"]
    lines += [
        f"| {r['k']:g} | {r['max_coverage']:.4f} | {r['final_coverage']:.4f} |" for r in report["fig19"]
    ]
    lines += ["", "## Table 1", "", "| N | C_max | H (ours) | H (paper) |", "|---|---|---|---|"]
    lines += [
        f"| {r['N']} | {percent(r['max_coverage'])} | {percent(r['final_coverage'])} | "
        f"{PAPER['table1'][r['N']]} % |"
        for r in report["table1"]
    ]
    if report.get("table1_placements"):
        lines += ["", "Other placements of the added nodes (sensitivity):", ""]
        lines += [f"- {p['placement']}: {percent(p['final_coverage'])}" for p in report["table1_placements"]]
    return lines


def _tessellation_and_figures(report: dict) -> list[str]:
    ts = report["tessellation_seconds"]
    lines = [
        "",
        "## Tessellation time (study 3, final states)",
        "",
        f"- visibility power diagram: {1e3 * ts['visibility_power_diagram']:.2f} ms",
        f"- geodesic power diagram: {1e3 * ts['geodesic_power_diagram']:.2f} ms",
        f"- {ts['note']}",
        "",
        "## Figures",
        "",
    ]
    return lines + [f"- `{f}`" for f in report["figures"]]


def write_report(out: Path, report: dict) -> None:
    """Write ``out/report.json`` and ``out/report.md``, each atomically."""
    write_json(Path(out) / "report.json", report)
    atomic_write_text(Path(out) / "report.md", markdown(report))
