"""The paper's figures for a run, as PNG and SVG (matplotlib, Agg, no pyplot).

* :func:`coverage_figure`: H(t) with C_max dotted (Fig. 11); with several
  curves it is the comparison of Fig. 14.
* :func:`states_figure`: initial state, trajectories from red start dots to
  green end dots, final state with cells and sensing discs (Fig. 9, left,
  middle, right).
* :func:`write_run_plots` writes both for one recording; :func:`compare_runs`
  draws Fig. 14 from the ``metrics.json`` of several run directories.

Figures are built as ``matplotlib.figure.Figure`` objects with an Agg canvas:
nothing touches pyplot's global state or the global backend, so this is safe
inside a library, in threads and in workers.  Drawing polygons are
approximations of the exact cells (arcs as chords within a small error); the
numbers in the plots come from the exact computations.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

from sim.errors import InvalidInput
from sim.geometry import cells as default_cells
from sim.geometry import visibility_disc
from sim.io import atomic_write_bytes, read_json
from sim.viz.colours import CURVE_COLOURS, END_COLOUR, FAILED_COLOUR, HOLE_COLOUR, START_COLOUR, robot_colors

__all__ = [
    "CoverageCurve",
    "compare_runs",
    "coverage_figure",
    "length_units",
    "save_figure",
    "states_figure",
    "write_run_plots",
]


@dataclass(frozen=True, eq=False)
class CoverageCurve:
    """One H(t) curve: ``times`` (s), ``coverage`` H(t) as a fraction of A, and C_max (or ``None``);
    ``events`` are the robot failures and arrivals of the run (:class:`sim.world.FiredEvent`), each
    drawn as a vertical line at the time it fired."""

    label: str
    times: np.ndarray
    coverage: np.ndarray
    max_coverage: float | None = None
    color: str | None = None
    events: tuple = ()

    def __post_init__(self):
        t = np.asarray(self.times, dtype=float).reshape(-1)
        h = np.asarray(self.coverage, dtype=float).reshape(-1)
        if len(t) != len(h):
            raise InvalidInput(f"curve {self.label!r}: {len(t)} times but {len(h)} coverage values")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "coverage", h)


def _figure(width: float, height: float):
    # lazy: matplotlib takes ~0.4 s to import and only the figures need it
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, stem, *, dpi: int = 150) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg`` atomically; return both paths.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> fig = coverage_figure([CoverageCurve("run", [0, 1, 2], [0.2, 0.5, 0.6], 0.8)])
    >>> [p.name for p in save_figure(fig, pathlib.Path(tempfile.mkdtemp()) / "h")]
    ['h.png', 'h.svg']
    """
    stem = Path(stem)
    out = []
    for fmt in ("png", "svg"):
        buf = io.BytesIO()
        # A fixed (absent) date keeps SVG output reproducible run to run.
        meta = {"Date": None} if fmt == "svg" else {"Software": "viscov"}
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=meta)
        out.append(atomic_write_bytes(stem.with_suffix(f".{fmt}"), buf.getvalue()))
    return out


def coverage_figure(curves: Sequence[CoverageCurve], *, title: str | None = None, width: float = 6.0):
    """H(t) for one or more runs, each with its C_max as a dotted line of the same colour (Figs. 11, 14).

    Examples
    --------
    >>> fig = coverage_figure([CoverageCurve("study 1", [0, 1], [0.3, 0.9], 1.0)])
    >>> ax = fig.axes[0]
    >>> ax.get_ylabel(), [l.get_linestyle() for l in ax.get_lines()]
    ('H (fraction of A)', ['-', ':'])
    """
    if not curves:
        raise InvalidInput("coverage_figure needs at least one curve")
    fig = _figure(width, 0.62 * width)
    ax = fig.add_subplot()
    tmax = 0.0
    for k, c in enumerate(curves):
        colour = c.color or CURVE_COLOURS[k % len(CURVE_COLOURS)]
        ax.plot(c.times, c.coverage, "-", color=colour, lw=1.8, label=c.label)
        if len(c.times):
            tmax = max(tmax, float(c.times[-1]))
    _draw_events(ax, [e for c in curves for e in c.events])
    for k, c in enumerate(curves):
        if c.max_coverage is None:
            continue
        colour = c.color or CURVE_COLOURS[k % len(CURVE_COLOURS)]
        ax.axhline(c.max_coverage, ls=":", color=colour, lw=1.5, label=f"C_max ({c.label})")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("H (fraction of A)")
    top = max([1.0] + [float(np.nanmax(c.coverage)) for c in curves if len(c.coverage)])
    ax.set_ylim(0.0, min(1.05, top * 1.05) if top <= 1.0 else top * 1.05)
    ax.set_xlim(0.0, tmax if tmax > 0 else 1.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize="small")
    if title:
        ax.set_title(title)
    return fig


def _draw_events(ax, events) -> None:
    """One vertical line per firing time: grey dashed for failures, green dotted for arrivals."""
    seen = set()
    for e in events:
        fail = e.kind == "fail"
        key = (round(e.fired_at, 9), fail)
        if key in seen:
            continue
        label = None if any(f == fail for _, f in seen) else ("robot failure" if fail else "robot arrival")
        seen.add(key)
        ax.axvline(
            e.fired_at,
            ls="--" if fail else ":",
            color=FAILED_COLOUR if fail else END_COLOUR,
            lw=1.2,
            label=label,
        )


def _path_of(geom):
    """A matplotlib Path for a shapely (Multi)Polygon, holes included."""
    from matplotlib.path import Path as MPath  # lazy: matplotlib loads only when a figure is drawn

    verts, codes = [], []
    for poly in shapely.get_parts(geom):
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords)
            if len(xy) < 3:
                continue
            verts.append(xy)
            codes.append(np.r_[MPath.MOVETO, np.full(len(xy) - 2, MPath.LINETO), MPath.CLOSEPOLY])
    if not verts:
        return None
    return MPath(np.concatenate(verts), np.concatenate(codes).astype(np.uint8))


def length_units(env) -> str | None:
    """The length unit ``env`` names (its ``units``), or ``None`` when its coordinates have no unit.

    Examples
    --------
    >>> from sim.geometry import Environment
    >>> print(length_units(Environment([(0, 0), (1, 0), (1, 1)])))  # the paper's unit-free studies
    None
    """
    units = getattr(env, "units", None)
    return str(units) if units else None


def _draw_env(ax, env):
    from matplotlib.patches import Polygon as MPolygon  # lazy: matplotlib loads only when a figure is drawn

    ax.add_patch(MPolygon(env.outer, closed=True, facecolor="white", edgecolor="black", lw=1.2, zorder=0))
    for hole in env.holes:
        ax.add_patch(MPolygon(hole, closed=True, facecolor=HOLE_COLOUR, edgecolor="black", lw=1.2, zorder=4))
    xmin, ymin, xmax, ymax = env.bounds
    pad = 0.03 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    units = length_units(env)
    if units is None:
        ax.set_axis_off()
    else:
        # coordinates in a named unit: keep the axes, labelled with it
        ax.set_xlabel(f"x ({units})")
        ax.set_ylabel(f"y ({units})")
        ax.tick_params(labelsize="small")


def _draw_regions(ax, polygons, colors, *, fill: bool, alpha: float, lw: float, zorder: int):
    from matplotlib.patches import PathPatch  # lazy: matplotlib loads only when a figure is drawn

    for poly, colour in zip(polygons, colors, strict=True):
        path = _path_of(poly) if poly is not None else None
        if path is None:
            continue
        if fill:
            ax.add_patch(PathPatch(path, facecolor=colour, edgecolor="none", alpha=alpha, zorder=zorder))
        else:
            ax.add_patch(PathPatch(path, facecolor="none", edgecolor=colour, lw=lw, zorder=zorder))


def _sensing_polygons(env, positions, radii, max_error):
    out = []
    for p, r in zip(positions, radii, strict=True):
        out.append(visibility_disc(env, p, r).to_polygon(max_error))
    return out


def states_figure(
    env,
    positions,
    radii,
    *,
    cells_initial=None,
    cells_final=None,
    colors=None,
    max_error: float | None = None,
    width: float = 12.0,
    alive=None,
):
    """Fig. 9: (left) initial state, (middle) trajectories red start → green end, (right) final state.

    Parameters
    ----------
    env : Environment
    positions : array_like, shape (T, n, 2)
        The recorded trajectories.
    radii : array_like, shape (n,)
        Sensing radii (``inf`` allowed).
    cells_initial, cells_final : list, optional
        The cells (objects with ``to_polygon(max_error)``) at the first and
        last sample, filled translucent in the robot colours; omitted if ``None``.
    colors : array_like, shape (n, 4), optional
        Robot colours; by default :func:`sim.viz.colours.robot_colors`.
    alive : array_like of bool, shape (T, n), optional
        Which robots are in play at each sample (:attr:`sim.world.Recording.alive_mask`); by default
        all.  The initial and final states draw the robots in play (and then ``cells_*`` hold their
        cells only, in index order); the final state marks the failed ones with a grey cross.

    The sensing discs drawn are the visibility discs VP_i ∩ B_i (Def. 2),
    outlined in the robot colour.
    """
    x = np.asarray(positions, dtype=float)
    if x.ndim != 3 or x.shape[2] != 2 or len(x) == 0:
        raise InvalidInput(f"positions must have shape (T, n, 2), got {x.shape}")
    r = np.asarray(radii, dtype=float).reshape(-1)
    n = x.shape[1]
    colors = robot_colors(n) if colors is None else np.asarray(colors)
    if max_error is None:
        max_error = 2e-4 * env.diameter
    xmin, ymin, xmax, ymax = env.bounds
    aspect = (ymax - ymin) / max(xmax - xmin, 1e-12)
    fig = _figure(width, width / 3 * min(max(aspect, 0.3), 3.0) + 0.5)
    axes = fig.subplots(1, 3)
    live = np.ones(x.shape[:2], dtype=bool) if alive is None else np.asarray(alive, dtype=bool)
    for ax, k, cells, title in (
        (axes[0], 0, cells_initial, "initial state"),
        (axes[2], -1, cells_final, "final state"),
    ):
        _draw_env(ax, env)
        on = live[k]
        if cells is not None:
            _draw_regions(
                ax,
                [c.to_polygon(max_error) for c in cells],
                colors[on],
                fill=True,
                alpha=0.35,
                lw=0,
                zorder=1,
            )
        _draw_regions(
            ax,
            _sensing_polygons(env, x[k][on], r[on], max_error),
            colors[on],
            fill=False,
            alpha=1,
            lw=0.8,
            zorder=2,
        )
        ax.plot(x[k, on, 0], x[k, on, 1], "o", color="black", ms=3, zorder=5)
        if k == -1 and not on.all():
            ax.plot(
                x[k, ~on, 0], x[k, ~on, 1], "x", color=FAILED_COLOUR, ms=6, mew=1.5, zorder=6, label="failed"
            )
            ax.legend(loc="lower right", fontsize="small")
        ax.set_title(title)
    ax = axes[1]
    _draw_env(ax, env)
    for i in range(n):
        ax.plot(x[:, i, 0], x[:, i, 1], "-", color=colors[i], lw=1.0, zorder=2)
    ax.plot(x[0, :, 0], x[0, :, 1], "o", color=START_COLOUR, ms=3.5, zorder=5, label="start")
    ax.plot(x[-1, :, 0], x[-1, :, 1], "o", color=END_COLOUR, ms=3.5, zorder=6, label="end")
    ax.set_title("trajectories")
    return fig


def write_run_plots(
    recording,
    directory,
    *,
    label: str | None = None,
    cells_fn: Callable | None = None,
    cells: tuple | None = None,
) -> list[Path]:
    """Write ``coverage.{png,svg}`` (Fig. 11) and ``states.{png,svg}`` (Fig. 9) into ``directory``.

    ``cells`` is an optional pair (initial cells, final cells) already
    computed; otherwise ``cells_fn(env, positions, radii)`` (by default
    :func:`sim.geometry.cells`) is called for the first and last sample.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    env = recording.env
    x = np.asarray(recording.positions, dtype=float)
    r = np.asarray(recording.radii, dtype=float)
    curve = CoverageCurve(
        label or getattr(env, "name", "run"),
        np.asarray(recording.times, dtype=float),
        np.asarray(recording.coverage, dtype=float),
        float(recording.max_coverage) if recording.max_coverage is not None else None,
        events=tuple(getattr(recording, "events", ())),  # none in a recording-like object
    )
    out = save_figure(coverage_figure([curve], title=label), directory / "coverage")
    alive = getattr(recording, "alive", None)  # None: no robot events (or a recording-like object)
    alive = np.ones(x.shape[:2], dtype=bool) if alive is None else np.asarray(alive, dtype=bool)
    if cells is None:
        cells_fn = cells_fn or default_cells
        cells = tuple(cells_fn(env, x[k][alive[k]], r[alive[k]]) if alive[k].any() else [] for k in (0, -1))
    out += save_figure(
        states_figure(env, x, r, cells_initial=cells[0], cells_final=cells[1], alive=alive),
        directory / "states",
    )
    return out


def compare_runs(run_dirs: Sequence, stem, *, labels: Sequence[str] | None = None, title: str | None = None):
    """Fig. 14 from several run directories' ``metrics.json``; writes ``stem.png`` and ``stem.svg``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from sim.io import write_json
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> for name, h in (("a", [0.1, 0.5]), ("b", [0.2, 0.4])):
    ...     _ = (d / name).mkdir()
    ...     _ = write_json(d / name / "metrics.json", {"time": [0, 1], "coverage": h, "max_coverage": 0.6})
    >>> [p.suffix for p in compare_runs([d / "a", d / "b"], d / "cmp")]
    ['.png', '.svg']
    """
    curves = []
    for k, run in enumerate(run_dirs):
        run = Path(run)
        m = read_json(run / "metrics.json")
        label = labels[k] if labels is not None else str(m.get("scenario") or run.name)
        cmax = m.get("max_coverage")
        curves.append(
            CoverageCurve(
                label, m["time"], m["coverage"], float(cmax) if isinstance(cmax, int | float) else None
            )
        )
    return save_figure(coverage_figure(curves, title=title), stem)
