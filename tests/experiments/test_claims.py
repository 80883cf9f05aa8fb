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
    CONVERGENCE_FLOOR,
    CONVERGENCE_RATIO,
    ClaimSpec,
    Context,
    Outcome,
    convergence_claim,
    drawdown,
    largest_drop,
    refined,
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


def converging(*series, tau=0.1):
    """A context of one run at ctrl_dt τ and its reruns at τ/2 (and τ/4): ``series`` in that order."""
    runs = {}
    for m, cov in zip((1, 2, 4), series, strict=False):
        r = run(cov)
        r.metrics = {"ctrl_dt": tau / m}
        runs["run" if m == 1 else refined("run", m)] = [r]
    return Context(runs, "t")


def test_drawdown_is_the_fall_below_the_running_maximum_not_the_largest_step():
    # two steps of 0.1 each: the largest step is 0.1, the drawdown 0.2 (an oracle by hand)
    s = [0.5, 0.7, 0.6, 0.5, 0.8]
    assert drawdown(s) == pytest.approx(0.2, abs=1e-15) and largest_drop(s) == pytest.approx(0.1, abs=1e-15)
    assert drawdown([0.1, 0.2, 0.3]) == 0.0 == drawdown([0.4])


def test_convergence_row_is_met_when_the_drawdown_shrinks_with_the_control_period():
    check = convergence_claim("c", "test", "run")
    # full mode: τ/4 must be at most half of τ
    assert check.evaluate(
        converging([0.5, 0.6, 0.59, 0.7], [0.5, 0.6, 0.595, 0.7], [0.5, 0.6, 0.596, 0.7])
    ).met
    assert not check.evaluate(
        converging([0.5, 0.6, 0.59, 0.7], [0.5, 0.6, 0.59, 0.7], [0.5, 0.6, 0.594, 0.7])
    ).met
    # quick mode (no τ/4 run): τ/2 at most 0.75 of τ
    assert check.evaluate(converging([0.5, 0.6, 0.59, 0.7], [0.5, 0.6, 0.593, 0.7])).met
    assert not check.evaluate(converging([0.5, 0.6, 0.59, 0.7], [0.5, 0.6, 0.592, 0.7])).met
    # a drawdown at or below 1e-9 at the finest period is met whatever it was at τ
    assert check.evaluate(converging([0.5, 0.5 - 1e-12, 0.6], [0.5, 0.5 - 1e-12, 0.6])).met
    assert CONVERGENCE_FLOOR == 1e-9 and CONVERGENCE_RATIO == {2: 0.75, 4: 0.5}


def test_a_descending_law_fails_the_convergence_row_though_its_falls_per_record_shrink():
    """H falling steadily from 0.9 to 0.6: sampled twice as finely, each fall between records halves,
    but the drawdown (0.3) does not, so the row fails where a per-record monotone row would pass."""
    check = convergence_claim("c", "test", "run")
    coarse, fine, finer = (np.linspace(0.9, 0.6, 1 + 10 * m) for m in (1, 2, 4))
    assert largest_drop(finer) == pytest.approx(largest_drop(coarse) / 4, rel=1e-9)
    out = check.evaluate(converging(coarse, fine, finer))
    assert not out.met and out.value == pytest.approx(1.0, abs=1e-12)


def test_every_study_run_has_a_convergence_row():
    """Theorem 1 covers every run of the paper's law; the geodesic law is judged on its own H_g."""
    ids = {c.id for s in STUDIES for c in s.claims}
    expected = {
        "study1-convergence",
        "study2-convergence",
        "study2-hall-convergence",
        "study3-convergence",
        "study3-geodesic-convergence",
        "study4-convergence",
        "study5-convergence",
        "failures-convergence",
    }
    assert expected <= ids
    assert not {i for i in ids if i.endswith("-monotone") and not i.startswith(("fig19", "extension"))}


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
        "failures-stop",
    }
    for s in STUDIES:
        for c in s.claims:
            assert c.source and c.tolerance and c.paper
            if c.kind == BY_CONSTRUCTION:
                assert c.note  # says what makes it certain
