"""The sampled law at a kink of H: a command that reverses slides along the kink instead of crossing back.

The oracles are the definition itself (the part of u normal to the jump û − l̂, by hand), the
first-order change of H along the result (never negative against the current gradient), and the
chatter check (sim.experiments.chatter) on a run where the plain sample-and-hold chatters.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from controllers.base import local_views, slide_on_reversal, with_commands
from controllers.geodesic_power import GeodesicPowerController
from controllers.visibility_power import VisibilityPowerController
from sim.errors import InvalidParameter
from sim.experiments import load_scenario
from sim.experiments.chatter import chatter_of
from sim.experiments.run import headless_recording
from sim.experiments.scenario import with_overrides
from sim.geometry import Environment

angles = st.floats(0.0, 2 * math.pi, allow_nan=False)
sizes = st.floats(1e-3, 1e3, allow_nan=False)


@given(angles, sizes, angles, sizes)
def test_the_slide_keeps_ascent_shrinks_the_step_and_is_normal_to_the_jump(a, ua, b, lb):
    u = ua * np.array([math.cos(a), math.sin(a)])
    last = lb * np.array([math.cos(b), math.sin(b)])
    out = slide_on_reversal(u, last)
    # tolerances: a few ulps of |u|², the scale of every product here
    eps = 1e-12 * ua * ua
    assert out @ u >= -eps  # first-order change of H along it, against the current gradient ∝ u
    assert out @ out <= u @ u + eps
    if u @ last < 0:
        jump = u / ua - last / lb
        assert abs(out @ jump) <= 1e-9 * ua * np.linalg.norm(jump)
    else:
        assert np.array_equal(out, u)


def test_a_reversal_by_hand():
    # u = (1, -2) after l = (1, 2): the jump û − l̂ is along -y, so the slide is (1, 0)
    assert slide_on_reversal(np.array([1.0, -2.0]), np.array([1.0, 2.0])).tolist() == pytest.approx(
        [1.0, 0.0]
    )
    assert slide_on_reversal(np.array([-3.0, 0.0]), np.array([2.0, 0.0])).tolist() == [0.0, 0.0]
    assert slide_on_reversal(np.array([1.0, 1.0]), None).tolist() == [1.0, 1.0]
    assert slide_on_reversal(np.array([1.0, 1.0]), np.zeros(2)).tolist() == [1.0, 1.0]


def test_the_law_slides_only_with_a_reversed_last_command_and_holds_when_told():
    env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
    view = local_views(env, [(0.3, 1.0), (1.7, 1.0)], [0.5, 0.5])[0]
    law, hold = VisibilityPowerController(), VisibilityPowerController(reversal="hold")
    u = law(view)
    assert u[0] > 0 and np.array_equal(u, hold(view))  # no last command: the plain law
    (same,) = with_commands([view], np.array([[1.0, 0.0], [0.0, 0.0]]))
    assert np.array_equal(law(same), u)  # the same way: no reversal
    (back,) = with_commands([view], np.array([[-1.0, 0.5], [0.0, 0.0]]))
    assert np.array_equal(hold(back), u)
    assert np.linalg.norm(law(back)) < np.linalg.norm(u) and law(back) @ u >= 0
    with pytest.raises(InvalidParameter, match="reversal"):
        VisibilityPowerController(reversal="bounce")
    with pytest.raises(InvalidParameter, match="reversal"):
        GeodesicPowerController(env=env, reversal="bounce")


def test_plain_sample_and_hold_chatters_at_study5s_kink_and_the_slide_does_not():
    """Study 5's lower node slides left along y = 1.05, the extension of the wall edge through the
    reflex vertex (2.3, 1.05): held commands step across it every period (7 reversals in a second
    while its cell shrinks), the slide follows it, and both reach full coverage."""
    base = load_scenario("study5")
    runs = {}
    for mode in ("hold", "slide"):
        s = with_overrides(base, {"controller.params.reversal": mode, "run.duration": 25.0})
        runs[mode] = headless_recording(s, "kinematic")
    assert [c.robot for c in chatter_of(runs["hold"])] == [1]
    assert chatter_of(runs["slide"]) == []
    for rec in runs.values():
        assert rec.coverage[-1] >= 0.995  # the study's full-coverage claim, at its precision
