"""What the experiments draw: a run directory's ``plots/`` and ``video.mp4``, and the reproduction's figures.

The experiments layer does not draw; the command line hands it these:
:func:`run_outputs` to :func:`sim.experiments.run_scenario`, and
:func:`draw_report_figures` as the ``figures`` hook of
:func:`sim.experiments.reproduce`.  :func:`render_run_video` also re-renders a
saved run (``viscov render``).  Everything is built on :mod:`sim.viz.plots`
and :func:`sim.viz.render.render_video`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.experiments import FigureData, Finished
from sim.io import Progress
from sim.viz.plots import CoverageCurve, coverage_figure, save_figure, write_run_plots
from sim.viz.render import render_video

__all__ = ["draw_report_figures", "fig19_figure", "render_run_video", "robustness_figure", "run_outputs"]


def render_run_video(recording, directory, video, model_xml: str, *, quiet: bool = False):
    """Render ``directory/video.mp4`` of ``recording`` with the scenario's ``video`` settings; its RenderStats.

    The file is written atomically: on Ctrl-C the ``KeyboardInterrupt``
    raised says the previous ``video.mp4`` (if any) is left as it was.
    """
    path = Path(directory) / "video.mp4"
    with Progress("render", enabled=not quiet) as bar:
        try:
            return render_video(
                recording,
                path,
                fps=video.fps,
                size=video.size,
                speed=video.speed,
                model_xml=model_xml,
                progress=bar,
            )
        except KeyboardInterrupt:
            raise KeyboardInterrupt(f"{path} left as it was") from None


def _plots(done: Finished) -> None:
    write_run_plots(done.recording, done.out / "plots", label=done.scenario.name)


def _video(done: Finished) -> dict:
    return render_run_video(
        done.recording, done.out, done.scenario.video, done.model_xml, quiet=done.quiet
    ).as_dict()


def run_outputs(scenario) -> list:
    """The outputs ``viscov run`` adds to a run directory: ``plots/`` (Figs. 9, 11), and ``video.mp4`` if enabled."""
    outputs = [("plots", _plots)]
    if scenario.video.enabled:
        outputs.append(("video", _video))
    return outputs


def _new_figure(width: float, height: float):
    # matplotlib is heavy and only the figures need it
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def fig19_figure(rows, trials=()):
    """Fig. 19: achieved H (blue) and C_max (red) against k; the trials' H in grey.

    ``rows`` (and each trial of ``trials``) are dicts with ``k``, ``final_coverage``, ``max_coverage``.

    Examples
    --------
    >>> fig = fig19_figure([{"k": 0.5, "final_coverage": 0.3, "max_coverage": 0.4}])
    >>> [line.get_label() for line in fig.axes[0].get_lines()]
    ['C_max', 'achieved H']
    """
    fig = _new_figure(6.0, 3.7)
    ax = fig.add_subplot()
    for t, trial in enumerate(trials):
        ax.plot(
            [r["k"] for r in trial],
            [r["final_coverage"] for r in trial],
            ".-",
            color="0.6",
            lw=0.8,
            label="trials (H)" if t == 0 else "_nolegend_",
        )
    k = [r["k"] for r in rows]
    ax.plot(k, [r["max_coverage"] for r in rows], "o-", color="tab:red", label="C_max")
    ax.plot(k, [r["final_coverage"] for r in rows], "s-", color="tab:blue", label="achieved H")
    ax.set_xlabel("k (radii k r)")
    ax.set_ylabel("coverage (fraction of A)")
    ax.set_ylim(0, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    ax.set_title("Fig. 19: study 3 with radii k r")
    return fig


def robustness_figure(claims):
    """One bar per claim: trials met out of trials run (by-construction rows hatched).

    Examples
    --------
    >>> row = {"id": "a", "kind": "check", "robustness": {"trials": 3, "met": 2}}
    >>> len(robustness_figure([row]).axes[0].patches)
    1
    """
    fig = _new_figure(7.0, 0.22 * len(claims) + 1.2)
    ax = fig.add_subplot()
    names = [c["id"] for c in claims][::-1]
    share = [
        c["robustness"]["met"] / c["robustness"]["trials"] if c["robustness"]["trials"] else 0.0
        for c in claims
    ][::-1]
    kinds = [c["kind"] for c in claims][::-1]
    bars = ax.barh(names, share, color=["tab:blue" if k == "check" else "0.7" for k in kinds])
    for bar, kind in zip(bars, kinds, strict=True):
        if kind != "check":
            bar.set_hatch("//")
    ax.set_xlim(0, 1)
    ax.set_xlabel("trials met / trials run (grey, hatched: by-construction rows)")
    ax.tick_params(axis="y", labelsize="small")
    ax.grid(axis="x", alpha=0.3)
    return fig


def _curve(label: str, rec, with_max: bool = True) -> CoverageCurve:
    return CoverageCurve(
        label,
        np.asarray(rec.times),
        np.asarray(rec.coverage),
        float(rec.max_coverage) if with_max else None,
    )


def _stem(out: Path, data: FigureData, figure: str) -> Path:
    return (out / data.path(figure)).with_suffix("")


def draw_report_figures(data: FigureData, out) -> None:
    """The reproduction's figures under ``out``, at the paths of ``sim.experiments.reproduction.FIGURES``.

    Each bundled run's plots (its states and H(t)), Figs. 11, 14 and 19, study 5
    under the unlimited-range laws and the robustness of every claim.  This is
    the ``figures`` hook the command line gives :func:`sim.experiments.reproduce`.
    """
    out = Path(out)
    for name, rec in data.runs.items():
        write_run_plots(rec, out / "figures" / name, label=name)
    fig11 = [_curve(n, data.runs[n]) for n in ("study1", "study2", "study2-hall") if n in data.runs]
    save_figure(coverage_figure(fig11, title="Fig. 11: studies 1 and 2"), _stem(out, data, "fig11"))
    ours, geodesic = data.runs["study3"], data.runs["study3-geodesic"]
    fig14 = [
        _curve("the paper's law, H", ours),
        CoverageCurve("the paper's law, H_g", ours.times, data.geodesic["ours"], None),
        _curve("geodesic law, H", geodesic, with_max=False),
        CoverageCurve("geodesic law, H_g (its objective)", geodesic.times, data.geodesic["geodesic"], None),
    ]
    save_figure(coverage_figure(fig14, title="Fig. 14: study 3, two laws"), _stem(out, data, "fig14"))
    laws = [_curve(label, rec, with_max=k == 0) for k, (label, rec) in enumerate(data.laws)]
    save_figure(coverage_figure(laws, title="Study 5: unlimited-range laws"), _stem(out, data, "study5-laws"))
    save_figure(fig19_figure(data.fig19, data.fig19_trials), _stem(out, data, "fig19"))
    save_figure(robustness_figure(data.claims), _stem(out, data, "robustness"))
