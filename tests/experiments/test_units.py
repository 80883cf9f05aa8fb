"""The environment's length unit, where an environment names one, reaches metrics.json, the plots' axes
and the video; an environment without one keeps the unit-free drawing of the paper's studies."""

from __future__ import annotations

import dataclasses

import numpy as np

from sim.experiments.run import build_world, metrics_of
from sim.experiments.scenario import load_scenario, with_overrides
from sim.geometry import Environment
from sim.viz.hud import Hud, text_mask
from sim.viz.plots import length_units, states_figure


@dataclasses.dataclass(frozen=True, eq=False)
class InMetres(Environment):
    """An environment that names its unit (the ``units`` key of an environment file)."""

    units: str = "m"


def _metres(env: Environment) -> InMetres:
    return InMetres(env.outer, env.holes, name=env.name)


def test_metrics_record_the_unit():
    s = with_overrides(load_scenario("study5"), {"run.duration": 0.1})
    rec = build_world(s).run(0.1)
    assert metrics_of(rec, s)["units"] is None  # the paper's studies have no unit
    assert metrics_of(rec, dataclasses.replace(s, env=_metres(s.env)))["units"] == "m"


def test_the_states_figure_labels_its_axes_with_the_unit():
    env = Environment([(0, 0), (40, 0), (40, 25), (0, 25)])
    x = np.array([[[5.0, 5.0], [30.0, 20.0]], [[6.0, 5.0], [29.0, 19.0]]])
    plain = states_figure(env, x, [5.0, 4.0])
    assert all(not ax.axison for ax in plain.axes)
    named = states_figure(_metres(env), x, [5.0, 4.0])
    assert [ax.get_xlabel() for ax in named.axes] == ["x (m)"] * 3
    assert [ax.get_ylabel() for ax in named.axes] == ["y (m)"] * 3
    assert length_units(env) is None and length_units(_metres(env)) == "m"


def test_the_video_scale_bar_is_labelled_with_the_unit():
    t = np.linspace(0.0, 1.0, 11)
    kw = dict(pixel=0.05, times=t, coverage=0.5 + 0.1 * t, max_coverage=1.0)
    named, plain = Hud((640, 400), 40, units="m", **kw), Hud((640, 400), 40, units=None, **kw)
    assert named.scale_length == plain.scale_length == 5.0  # 640 px x 0.05 / 5 = 6.4, nearest round: 5
    # the label is the only difference, and it says "5 m" where the other says "5"
    diff = np.argwhere((named.strip != plain.strip).any(axis=2))
    assert len(diff) > 20
    line = named.line
    assert text_mask("5 m", line).shape[1] > text_mask("5", line).shape[1]
    top, left, _, cols = named.scale_box
    assert (
        diff[:, 0].max() < top and diff[:, 1].min() >= left - line and diff[:, 1].max() < left + cols + line
    )
