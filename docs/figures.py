"""Draw the concept figures of the documentation site from the library: ``python docs/figures.py [DIR]``.

Four PNGs go to ``docs/figures/`` (or ``DIR``): the visibility polygon VP (eq. 3) and its
frontiers (eq. 16), the visibility disc C = VP ∩ B (Def. 2), the range-limited visibility
power diagram (eq. 10, Algorithm 1), and the law's gradient (eq. 29) with its projection at
the boundary (eqs. 30-31).  Every shape is computed by ``sim.geometry`` and ``controllers``;
matplotlib only draws them.  ``tests/test_docs_site.py`` runs this script and checks its output.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # the checkout's sim, not an installed one

import matplotlib  # noqa: E402

matplotlib.use("Agg")  # files only, no display
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from matplotlib.patches import Polygon as MPolygon  # noqa: E402

from controllers.base import local_view, project_at_boundary  # noqa: E402
from controllers.visibility_power import gradient  # noqa: E402
from sim.experiments.scenario import load_scenario  # noqa: E402
from sim.geometry import cells, frontiers, visibility_disc, visibility_polygon  # noqa: E402
from sim.viz.colours import robot_colors  # noqa: E402

NAMES = ("visibility_polygon.png", "visibility_disc.png", "power_diagram.png", "law.png")
"""The files :func:`draw` writes."""

DPI = 80
SIZE = (5.6, 3.4)


def _axes(env):
    """A figure and axes showing ``env`` (A white, holes grey), equal aspect, no ticks."""
    fig = Figure(figsize=SIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    ax.add_patch(MPolygon(env.outer, closed=True, facecolor="white", edgecolor="black", lw=1.2, zorder=0))
    for hole in env.holes:
        ax.add_patch(MPolygon(hole, closed=True, facecolor="0.8", edgecolor="black", lw=1.2, zorder=5))
    xmin, ymin, xmax, ymax = env.bounds
    pad = 0.03 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return fig, ax


def _shape(ax, polygon, **style) -> None:
    """Draw a shapely polygon (or multipolygon) on ``ax``."""
    for part in getattr(polygon, "geoms", [polygon]):
        ax.add_patch(MPolygon(np.asarray(part.exterior.coords), closed=True, **style))


def _save(fig, out: Path) -> Path:
    fig.savefig(out, dpi=DPI)
    return out


def visibility_figure(env, x, out: Path) -> Path:
    """VP(x) shaded, its frontiers (eq. 16) in red, the reflex vertices they start at marked."""
    fig, ax = _axes(env)
    _shape(ax, visibility_polygon(env, x), facecolor="#9ecae1", edgecolor="#3182bd", lw=0.8, zorder=1)
    for f in frontiers(env, x):
        ax.plot([f.a[0], f.b[0]], [f.a[1], f.b[1]], color="#d62728", lw=2, zorder=3)
        ax.plot(*f.reflex, "o", color="#d62728", ms=4, zorder=4)
    ax.plot(*x, "ko", ms=5, zorder=6)
    ax.set_title("visibility polygon VP(x) (eq. 3) and its frontiers (eq. 16)", fontsize=9)
    return _save(fig, out)


def disc_figure(env, x, r, out: Path) -> Path:
    """C = VP(x) ∩ B(x, r) shaded (exact arcs, drawn as chords), the sensing circle dashed."""
    fig, ax = _axes(env)
    _shape(ax, visibility_polygon(env, x), facecolor="#deebf7", edgecolor="none", zorder=1)
    disc = visibility_disc(env, x, r).to_polygon(1e-3 * env.diameter)
    _shape(ax, disc, facecolor="#6baed6", edgecolor="#08519c", lw=1.0, zorder=2)
    ax.add_patch(Circle(x, r, fill=False, ls="--", lw=1.0, color="0.3", zorder=3))
    ax.plot(*x, "ko", ms=5, zorder=6)
    ax.set_title("visibility disc C = VP ∩ B(x, r) (Def. 2)", fontsize=9)
    return _save(fig, out)


def diagram_figure(env, x, r, out: Path) -> Path:
    """The range-limited visibility power cells W_i (eq. 10), one colour per robot."""
    fig, ax = _axes(env)
    colours = robot_colors(len(x))
    for i, cell in enumerate(cells(env, x, r)):
        poly = cell.to_polygon(1e-3 * env.diameter)
        if not poly.is_empty:
            _shape(ax, poly, facecolor=colours[i, :3], alpha=0.55, edgecolor="0.2", lw=0.6, zorder=1)
    ax.plot(x[:, 0], x[:, 1], "ko", ms=3, zorder=6)
    ax.set_title("range-limited visibility power diagram (eq. 10, Algorithm 1)", fontsize=9)
    return _save(fig, out)


def law_figure(env, x, r, out: Path) -> Path:
    """u_i ∝ ∂H/∂x_i (eq. 29) of every robot, and at a robot on ∂A the outward push projected (eqs. 30-31)."""
    fig, ax = _axes(env)
    colours = robot_colors(len(x))
    for i, cell in enumerate(cells(env, x, r)):
        poly = cell.to_polygon(1e-3 * env.diameter)
        if not poly.is_empty:
            _shape(ax, poly, facecolor=colours[i, :3], alpha=0.25, edgecolor="none", zorder=1)
    g = gradient(env, x, r)
    scale = 0.12 * env.diameter / max(float(np.max(np.hypot(g[:, 0], g[:, 1]))), 1e-12)
    ax.quiver(*x.T, *(g * scale).T, angles="xy", scale_units="xy", scale=1, width=0.004, zorder=4)
    ax.plot(x[:, 0], x[:, 1], "ko", ms=3, zorder=6)
    # a robot on the bottom wall pushed down and to the right: the wall keeps the tangential part
    xmin, ymin, xmax, _ = env.bounds
    wall = np.array([xmin + 0.3 * (xmax - xmin), ymin])
    u = np.array([1.0, -1.0]) * 0.08 * env.diameter
    p = project_at_boundary(local_view(env, [wall], [float(r[0])], 0), u)
    ax.annotate("", wall + u, wall, arrowprops={"arrowstyle": "->", "color": "#d62728", "ls": "--"}, zorder=7)
    ax.annotate("", wall + p, wall, arrowprops={"arrowstyle": "->", "color": "#d62728", "lw": 2}, zorder=7)
    ax.plot(*wall, "o", color="#d62728", ms=5, zorder=8)
    ax.set_ylim(ymin - 1.2 * float(np.hypot(*u)), ax.get_ylim()[1])  # room for the outward push
    ax.set_title("the law u = gain · ∂H/∂x (eq. 29); red: projected on ∂A (eqs. 30-31)", fontsize=9)
    return _save(fig, out)


def draw(folder: Path) -> list[Path]:
    """Write the four figures (:data:`NAMES`) into ``folder``; return their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    s = load_scenario("study1")
    env, x, r = s.env, np.asarray(s.robots.positions, dtype=float), s.robots.effective_radii
    xmin, ymin, xmax, ymax = env.bounds
    # a point of the main room that sees part of the three side rooms: several frontiers
    probe = np.array([xmin + 0.72 * (xmax - xmin), ymin + 0.55 * (ymax - ymin)])
    radius = 0.22 * env.diameter
    return [
        visibility_figure(env, probe, folder / NAMES[0]),
        disc_figure(env, probe, radius, folder / NAMES[1]),
        diagram_figure(env, x, r, folder / NAMES[2]),
        law_figure(env, x, r, folder / NAMES[3]),
    ]


if __name__ == "__main__":
    for path in draw(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "figures"):
        print(path)
