"""Every counted claim can fail: under at least one deliberately broken law, or on a constructed input.

A claim that cannot fail is a defect.  The slow test runs every study's quick-mode tasks under the
broken laws of :mod:`tests.support.broken` (:mod:`tests.support.falsify`) and requires every counted
claim (``kind == "check"``, extension studies included) to fail under at least one of them; the claims
that do not depend on the law (:data:`tests.support.falsify.LAW_INDEPENDENT`) fail on a constructed
Context instead.  The fast tests check the broken laws themselves on a 2-robot square.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import shapely

from controllers.base import announced, local_views, view_reach
from controllers.visibility_power import VisibilityPowerController
from sim.experiments.claims import Context, clipped
from sim.experiments.reproduction import STUDIES
from sim.experiments.run import headless_recording
from sim.experiments.scenario import ASSETS, load_scenario, with_overrides
from sim.experiments.studies import CORRIDORS
from sim.experiments.trials import region
from sim.geometry import Environment, coverage, max_coverage
from tests.support import falsify
from tests.support.broken import DELEGATED, HELD, Flipped, RandomStep, Still, held_for, hex_packing, stacked

SQUARE = Environment([(0, 0), (2, 0), (2, 2), (0, 2)], name="square")
X = [(0.7, 1.0), (1.3, 1.1)]
R = [0.5, 0.6]


def views(clock=0, period=0.1, x=X):
    return local_views(SQUARE, x, R, period=period, clock=clock)


LAW = VisibilityPowerController(gain=1.0)


# -- the broken laws --------------------------------------------------------------------------------


def test_still_is_zero():
    for v in views():
        assert Still()(v).tolist() == [0.0, 0.0]


def test_flipped_is_minus_the_law():
    for v in views():
        u = np.asarray(LAW(v), dtype=float)
        assert np.linalg.norm(u) > 0  # overlapping discs: the law moves them apart
        assert np.array_equal(Flipped(LAW)(v), -u)


def test_random_step_is_deterministic_at_the_laws_speed():
    for k in (0, 7):
        for v in views(clock=k):
            a, b = RandomStep(LAW, 3)(v), RandomStep(LAW, 3)(v)
            assert np.array_equal(a, b)
            assert math.hypot(*a) == pytest.approx(math.hypot(*LAW(v)), rel=1e-12)
            assert not np.allclose(a, RandomStep(LAW, 4)(v))  # another seed, another direction


def test_random_step_where_the_law_is_still_moves_at_a_fraction_of_the_radius():
    law = RandomStep(Still(), 0, fraction=0.1)
    for v in views():
        assert math.hypot(*law(v)) == pytest.approx(0.1 * min(v.radius, math.sqrt(SQUARE.area)))


def test_random_step_holds_its_direction_for_a_second_whatever_the_period():
    law = RandomStep(Still(), 0)
    coarse = [law(views(clock=k, period=0.1)[0]) for k in range(10)]
    fine = [law(views(clock=k, period=0.05)[0]) for k in range(20)]
    assert all(np.array_equal(u, coarse[0]) for u in coarse + fine)
    assert not np.allclose(law(views(clock=10, period=0.1)[0]), coarse[0])  # the next second
    every = RandomStep(Still(), 0, hold=None)
    assert not np.allclose(every(views(clock=1)[0]), every(views(clock=0)[0]))


def test_random_step_without_a_clock_counts_its_calls():
    v = local_views(SQUARE, X, R)[0]
    law = RandomStep(LAW, 1)
    first, second = law(v), law(v)
    assert not np.allclose(first, second)
    again = RandomStep(LAW, 1)
    assert np.array_equal(again(v), first) and np.array_equal(again(v), second)


def test_wrappers_keep_what_the_world_reads_from_the_law():
    checked = VisibilityPowerController(line_search=True)
    assert set(DELEGATED) == {"communication_reach", "announce"}
    for wrapped in (Flipped(checked), RandomStep(checked)):
        assert view_reach(wrapped, 0.1, 0.6) == view_reach(checked, 0.1, 0.6) > 0
        heard = announced(wrapped, views())
        assert [v.neighbour_free for v in heard] == [v.neighbour_free for v in announced(checked, views())]
    for bare in (Flipped(Still()), RandomStep(Still())):
        assert getattr(bare, "announce", None) is None and view_reach(bare, 0.1, 0.6) == 0.0


@pytest.mark.parametrize("engine", ["kinematic", "world"])
def test_headless_recording_runs_the_law_it_is_given(engine):
    s = load_scenario(ASSETS.parent / "tests" / "data" / "small.toml")
    s = with_overrides(s, {"run.duration": 0.3, "video.enabled": False})
    still = headless_recording(s, engine, law=Still())
    assert "Still" in still.controller
    assert np.abs(still.positions - still.positions[0]).max() < 1e-3
    own = headless_recording(s, engine)
    flipped = headless_recording(s, engine, law=Flipped(s.controller.make(s.env)))
    moved = [np.linalg.norm(r.positions[-1] - r.positions[0], axis=1).max() for r in (own, flipped)]
    assert min(moved) > 1e-3
    assert flipped.coverage[-1] < flipped.coverage[0] < own.coverage[-1]


# -- the held placements ----------------------------------------------------------------------------


def test_hex_packing_fills_the_study2_hall_with_disjoint_uncut_discs():
    s = load_scenario("study2")
    env, r = s.env, s.robots.effective_radii
    x = hex_packing(env, r, exclude=region(env, CORRIDORS))
    assert clipped(env, x, r) == []
    assert coverage(env, x, r) == pytest.approx(max_coverage(env, r), abs=1e-12)
    right = region(env, CORRIDORS)
    assert not any(right.covers(shapely.Point(p)) for p in x)


def test_stacked_hides_the_failing_robots():
    s = load_scenario("study1")
    x, r = s.robots.positions_array, s.robots.effective_radii
    hidden = [0, 3, 6]
    y = stacked(s.env, x, r, hidden)
    keep = [i for i in range(len(r)) if i not in hidden]
    assert np.array_equal(y[keep], x[keep])
    assert coverage(s.env, y, r) == pytest.approx(coverage(s.env, y[keep], r[keep]), abs=1e-12)


def test_every_held_placement_names_a_role_that_exists():
    roles = {(s.name, r.name) for s in STUDIES for r in s.roles}
    assert set(HELD) <= roles
    assert held_for("study2", "hall@tau/2") is HELD["study2", "hall"]
    assert held_for("study1", "run") is None


# -- claims that do not depend on the law: constructed inputs ---------------------------------------


def _stand_in(env, x, r):
    rec = SimpleNamespace(positions=np.asarray([x], dtype=float), radii=np.asarray(r, dtype=float))
    return SimpleNamespace(env=env, rec=rec)


def _tessellation_context(geodesic_seconds: float) -> Context:
    """Study 3's two runs ending at one state, with the diagrams' costs already measured: the raster of
    the geodesic diagram takes ``geodesic_seconds``, that of the visibility diagram 1 ms."""
    run = _stand_in(SQUARE, X, R)
    ctx = Context({"ours": [run], "geodesic": [run]}, "constructed")
    costs = {
        "grid_spacing": 0.01,
        "grid_points": 40000,
        "raster_visibility": 1e-3,
        "raster_geodesic": geodesic_seconds,
        "exact_visibility": 1e-4,
        "traced_geodesic": 1e-2,
        "labels_differ": 0.0,
    }
    # the evaluator measures wall-clock time; its measurement is memoised per context, which is the
    # one place a constructed input can enter (the report proposes a way that needs no memo key)
    ctx.memo("tessellation", lambda: {"ours": costs, "geodesic": costs})
    return ctx


CONSTRUCTED = {
    "study3-tessellation": (lambda: _tessellation_context(1e-3), lambda: _tessellation_context(5e-3)),
}
"""Claim id → (a Context where it must fail, one where it must hold), for every claim of
:data:`tests.support.falsify.LAW_INDEPENDENT`."""


def _claim(claim_id):
    return next(c for s in STUDIES for c in s.claims if c.id == claim_id)


def test_every_law_independent_claim_is_counted_and_has_a_constructed_input():
    counted = {c.id for _, c in falsify.counted()}
    assert set(falsify.LAW_INDEPENDENT) <= counted, "a law-independent claim that no study has"
    assert set(CONSTRUCTED) == set(falsify.LAW_INDEPENDENT)


@pytest.mark.parametrize("claim_id", sorted(CONSTRUCTED))
def test_a_law_independent_claim_fails_on_its_constructed_input(claim_id):
    failing, holding = CONSTRUCTED[claim_id]
    check = _claim(claim_id)
    assert check.evaluate(failing()).met is False
    assert check.evaluate(holding()).met is True


# -- every counted claim fails under some broken law ------------------------------------------------


@pytest.fixture(scope="module")
def tables():
    return {s.name: falsify.verdicts(s) for s in STUDIES}


@pytest.mark.slow
def test_every_counted_claim_fails_under_some_broken_law(tables):
    flat = {cid: row for t in tables.values() for cid, row in t.items()}
    assert {c.id for _, c in falsify.counted()} <= set(flat)
    survived = falsify.survivors(flat)
    assert not survived, (
        f"{len(survived)} counted claim(s) survived every broken law ({', '.join(falsify.LAWS)}): "
        f"{', '.join(survived)}\n" + falsify.table_text(tables)
    )


@pytest.mark.slow
def test_every_evaluator_judges_broken_runs(tables):
    """An evaluator that raises on a broken run would crash the report on a law that goes wrong."""
    broke = falsify.errors()
    assert not broke, "\n".join(f"{cid} under {law}: {e}" for (cid, law), e in broke.items())
