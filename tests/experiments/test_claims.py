"""The claim checks on hand-made runs: each one passes where the paper's statement holds and fails where not.

The runs here are small stand-ins (a coverage series, final positions) built by hand, so every verdict
below is known before the check runs; the end-to-end test (test_reproduce.py) applies the same checks
to the stored runs of the reproduction.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sim.experiments.claims import (
    BY_CONSTRUCTION,
    MONOTONE_TOL,
    ClaimSpec,
    Context,
    Outcome,
    monotone_claim,
    robustness,
)
from sim.experiments.reproduction import STUDIES
from sim.experiments.scenario import load_scenario


def run(coverage=(0.1, 0.2), positions=None, radii=(0.1,), env=None, max_coverage=1.0, overrides=None):
    """A stand-in for a loaded run: what the checks read (coverage, positions, radii, C_max, task)."""
    cov = np.asarray(coverage, dtype=float)
    pos = np.zeros((len(cov), len(radii), 2)) if positions is None else np.asarray(positions, dtype=float)
    rec = SimpleNamespace(
        positions=pos,
        radii=np.asarray(radii, dtype=float),
        max_coverage=max_coverage,
        times=np.arange(len(cov), dtype=float),
        controller="stand-in",
        coverage=cov,
    )
    task = SimpleNamespace(record_every=1, overrides=overrides or {}, key="k")
    return SimpleNamespace(coverage=cov, rec=rec, task=task, env=env)


def claim(study: str, claim_id: str) -> ClaimSpec:
    s = next(s for s in STUDIES if s.name == study)
    return next(c for c in s.claims if c.id == claim_id)


def test_monotone_tolerance_is_at_most_1e_minus_6_and_a_larger_fall_fails():
    assert MONOTONE_TOL <= 1e-6
    check = monotone_claim("m", "test", "run")
    ok = check.evaluate(Context({"run": [run([0.1, 0.2, 0.2 - 0.5e-6, 0.3])]}, "t"))
    bad = check.evaluate(Context({"run": [run([0.1, 0.2, 0.2 - 2e-6, 0.3])]}, "t"))
    assert ok.met and ok.value == pytest.approx(0.5e-6, rel=1e-6)
    assert not bad.met and bad.value == pytest.approx(2e-6, rel=1e-6)


def test_every_study_run_has_a_monotone_row():
    """Theorem 1 covers every run of the paper's law; the geodesic law is judged on its own H_g."""
    ids = {c.id for s in STUDIES for c in s.claims}
    expected = {
        "study1-monotone",
        "study2-monotone",
        "study2-hall-monotone",
        "study3-monotone",
        "study3-geodesic-monotone",
        "study4-monotone",
        "study5-monotone",
    }
    assert expected <= ids
    for s in STUDIES:
        for c in s.claims:
            if c.id.endswith("-monotone") and not c.id.startswith("fig19"):
                assert "1e-06" in c.tolerance


def test_fig19_counts_a_fall_after_h_reaches_c_max():
    check = claim("fig19", "fig19-monotone")
    cmax = [0.3, 0.7, 1.0, 1.0, 1.0]

    def grid(h):
        return Context(
            {
                "grid": [
                    run([0.0, v], max_coverage=m, overrides={"robots.radii_scale": k})
                    for k, v, m in zip([0.5, 0.75, 1.0, 1.25, 1.5], h, cmax, strict=True)
                ]
            },
            "t",
        )

    assert check.evaluate(grid([0.3, 0.6, 0.9, 0.999, 0.999])).met
    after = check.evaluate(grid([0.3, 0.6, 0.9, 0.999, 0.98]))  # falls by 0.019 once at the limit
    assert not after.met and after.value == pytest.approx(0.019)
    small = check.evaluate(grid([0.3, 0.6, 0.9, 0.999, 0.997]))  # 0.002: below the paper's 0.5 %
    assert small.met and "1.25 -> 1.5: -0.0020" in small.detail
    meets = claim("fig19", "fig19-meets")
    assert meets.evaluate(grid([0.3, 0.6, 0.9, 0.999, 0.999])).value == 1.25
    assert not meets.evaluate(grid([0.3, 0.6, 0.9, 0.999, 0.98])).met


def test_table1_rows_are_judged_at_integer_percent_and_must_increase():
    ctx = Context(
        {"variants": [run([0, h], radii=[0.5] * n) for n, h in ((12, 0.946), (14, 0.972), (18, 0.9951))]}, "t"
    )
    assert claim("table1", "table1-N12").evaluate(ctx).met  # 94.6 % is 95 % at the table's precision
    assert claim("table1", "table1-N14").evaluate(ctx).met
    assert claim("table1", "table1-N18").evaluate(ctx).met
    assert claim("table1", "table1-increasing").evaluate(ctx).met
    flat = Context(
        {"variants": [run([0, h], radii=[0.5] * n) for n, h in ((12, 0.96), (14, 0.95), (18, 1.0))]}, "t"
    )
    assert not claim("table1", "table1-increasing").evaluate(flat).met
    low = Context({"variants": [run([0, 0.944], radii=[0.5] * 12)]}, "t")
    assert not claim("table1", "table1-N12").evaluate(low).met


def test_blocked_counts_nodes_that_end_in_the_corridors_with_cut_discs():
    s = load_scenario("study2")
    env = s.env
    r = [0.08, 0.08, 0.08]
    corridors = [(1.29, 0.26), (1.29, 0.40), (0.5, 0.4)]  # two in corridors, one in the hall
    hall = [(0.3, 0.3), (0.6, 0.4), (0.9, 0.5)]
    end = np.array([hall, corridors])
    ctx = Context({"run": [run([0.1, 0.2], positions=end, radii=r, env=env)]}, "t")
    out = claim("study2", "study2-blocked").evaluate(ctx)
    assert out.met and out.value == 2 and "0 started in the corridors" in out.ours
    nowhere = Context(
        {"run": [run([0.1, 0.2], positions=np.array([corridors, hall]), radii=r, env=env)]}, "t"
    )
    assert not claim("study2", "study2-blocked").evaluate(nowhere).met


def test_study4_passage_and_study5_strip_read_their_regions_off_the_environment():
    env4 = load_scenario("study4").env
    end = [(3.0, 2.5), (3.5, 2.2), (1.0, 2.0)]
    ctx = Context({"run": [run([0.1, 0.2], positions=np.array([end, end]), radii=[0.4] * 3, env=env4)]}, "t")
    assert claim("study4", "study4-passage").evaluate(ctx).value == 2
    one = [(3.0, 2.5), (1.5, 2.2), (1.0, 2.0)]
    ctx = Context({"run": [run([0.1, 0.2], positions=np.array([one, one]), radii=[0.4] * 3, env=env4)]}, "t")
    assert not claim("study4", "study4-passage").evaluate(ctx).met

    env5 = load_scenario("study5").env
    inf = [math.inf, math.inf]
    # The upper node below the strip sees it; the lower one, behind the wall, does not.
    good = np.array([[(0.3, 0.3), (1.2, 0.5)], [(1.0, 0.5), (2.86, 1.5)]])
    ctx = Context({"run": [run([0.4, 1.0], positions=good, radii=inf, env=env5)]}, "t")
    assert claim("study5", "study5-strip").evaluate(ctx).met
    # Both in the lower corridor: nobody's cell holds the strip.
    bad = np.array([[(0.3, 0.3), (1.2, 0.5)], [(1.0, 0.5), (2.0, 0.5)]])
    ctx = Context({"run": [run([0.4, 1.0], positions=bad, radii=inf, env=env5)]}, "t")
    assert not claim("study5", "study5-strip").evaluate(ctx).met


def test_idle_node_must_stay_put_while_its_host_moves_away():
    env = load_scenario("study3").env
    r = [0.58, 0.18]

    def ctx(host_path, idle_path):
        pos = np.stack([host_path, idle_path], axis=1)
        return Context(
            {
                role: [run(np.zeros(len(pos)), positions=pos, radii=r, env=env)]
                for role in ("ours", "geodesic")
            },
            "t",
        )

    still = np.array([(1.0, 1.0)] * 3)
    moving_host = np.array([(1.03, 1.0), (1.2, 1.0), (1.3, 1.0)])
    check = claim("study3", "study3-idle")
    assert check.evaluate(ctx(moving_host, still)).met
    vacuous = check.evaluate(ctx(np.array([(1.03, 1.0)] * 3), still))
    assert not vacuous.met and "vacuous" in vacuous.detail
    assert not check.evaluate(ctx(moving_host, np.array([(1.0, 1.0), (1.0, 1.0), (1.01, 1.0)]))).met


def test_kinds_and_robustness_aggregation():
    with pytest.raises(ValueError, match="kind must be"):
        ClaimSpec("x", "c", "p", "s", "t", lambda ctx: Outcome(True, 0.0, ""), kind="maybe")
    r = robustness(
        [Outcome(True, 1.0, "a"), Outcome(False, None, "b"), Outcome(True, 2.0, "c")], {"rule": "r"}
    )
    assert (r["trials"], r["met"], r["values"], r["rule"]) == (3, 2, [1.0, None, 2.0], "r")
    by_construction = [c.id for s in STUDIES for c in s.claims if c.kind == BY_CONSTRUCTION]
    assert set(by_construction) == {
        "study2-below",
        "study2-blocked",
        "study3-idle-start",
        "study4-vp-initial",
    }
    for s in STUDIES:
        for c in s.claims:
            assert c.source and c.tolerance and c.paper
            if c.kind == BY_CONSTRUCTION:
                assert c.note  # says what makes it certain
