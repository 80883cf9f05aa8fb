"""``python -m sim reproduce --quick``: the report's claims, checked against the stored runs.

The test does not require every claim of the paper to hold (on reconstructed environments some do not,
and the report says so); it requires that every claim carries its source, tolerance, kind and
robustness, that each "ours" number is the one the stored runs give, that each verdict follows from
those numbers, and that the claims the bundled reconstructions do reproduce keep holding
(``EXPECTED_MET``), so that a change to a law, the world or a scenario that loses one fails here.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from sim.cli import main
from sim.experiments.claims import BY_CONSTRUCTION, CHECK, FULL_PERCENT
from sim.experiments.reproduction import MODES, STUDIES
from sim.experiments.scenario import ASSETS
from sim.experiments.study3 import FIG19_QUICK_K, PAPER_TABLE1
from sim.geometry import Environment, coverage, geodesic_coverage, max_coverage
from sim.world import Recording

CLAIMS = {c.id for s in STUDIES for c in s.claims}


def reproduce_main(argv) -> int:
    """``viscov reproduce ARGV``, through the command line's one parser and error mapping."""
    return main(["reproduce", *argv])


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reproduce")
    assert reproduce_main(["--quick", "--out", str(out), "--quiet"]) == 0
    return out


def load(out: Path):
    return json.loads((out / "report.json").read_text())


def metrics(out: Path, key: str) -> dict:
    return json.loads((out / "runs" / key / "metrics.json").read_text())


def recording(out: Path, key: str) -> Recording:
    d = out / "runs" / key
    return Recording.load(d / "trajectory.npz", Environment.from_file(d / "environment.json"))


@pytest.mark.slow
def test_every_claim_has_source_tolerance_kind_and_robustness(quick):
    report = load(quick)
    assert report["mode"] == "quick" and report["trials"] == MODES["quick"].trials >= 3
    claims = {c["id"]: c for c in report["claims"]}
    assert set(claims) == CLAIMS
    for c in claims.values():
        assert c["source"] and c["tolerance"] and c["paper"] and c["ours"] and isinstance(c["met"], bool)
        assert c["kind"] in (CHECK, BY_CONSTRUCTION)
        r = c["robustness"]
        if report["sections"][c["study"]]["trials"] is None:
            # a study without a trial family (the extension study's fixed packed starts): no robustness
            assert not report["sections"][c["study"]]["extension"] or (r["trials"], r["met"]) == (0, 0)
            assert report["sections"][c["study"]]["extension"], c["id"]  # every paper study has trials
            continue
        assert r["trials"] == report["trials"] and 0 <= r["met"] <= r["trials"]
        assert r["met"] == sum(r["verdicts"]) and len(r["values"]) == r["trials"]
        assert r["seed"].startswith("numpy.random.default_rng([2015") and r["rule"] and r["environment"]
    s = report["summary"]
    paper = [c for c in claims.values() if not report["sections"][c["study"]]["extension"]]
    checks = [c for c in paper if c["kind"] == CHECK]
    assert s["reproduced"] == sum(c["met"] for c in checks)  # by-construction rows are not counted
    assert s["checks"] + s["by_construction"] == len(paper)
    ratios = [c["robustness"]["met"] / c["robustness"]["trials"] for c in checks]
    assert s["mean_robustness"] == pytest.approx(np.mean(ratios), abs=1e-15)


@pytest.mark.slow
def test_report_md_reads_on_its_own_with_its_figures(quick):
    report = load(quick)
    md = (quick / "report.md").read_text()
    s = report["summary"]
    assert f"**{s['reproduced']} of {s['checks']} checks reproduced**" in md
    assert f"**Mean robustness {s['mean_robustness']:.2f}**" in md
    for c in report["claims"]:
        row = f"| {c['id']} | {c['claim'].replace('|', chr(92) + '|')} | "
        assert md.count(row) == 2, c["id"]  # the overview and its study's table
        assert c["source"].replace("|", "\\|") in md
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(links) >= 12
    for link in links:
        assert not Path(link).is_absolute() and (quick / link).is_file() and link.endswith(".png")
    for study in STUDIES:
        for f in study.figures:
            assert report["figure_paths"][f] in links, f


def running_drawdown(series) -> float:
    """The oracle: the largest fall below the running maximum, by a plain loop."""
    top, worst = -math.inf, 0.0
    for v in series:
        top = max(top, v)
        worst = max(worst, top - v)
    return worst


@pytest.mark.slow
def test_convergence_rows_follow_from_the_stored_runs(quick):
    report = load(quick)
    claims = {c["id"]: c for c in report["claims"]}
    runs = {
        "study1-convergence": "study1",
        "study2-convergence": "study2",
        "study2-hall-convergence": "study2-hall",
        "study3-convergence": "study3",
        "study4-convergence": "study4",
        "study5-convergence": "study5",
    }
    for cid, run in runs.items():
        coarse, fine = (metrics(quick, report["studies"][r]["key"]) for r in (run, f"{run}@tau/2"))
        assert fine["ctrl_dt"] == coarse["ctrl_dt"] / 2 and fine["sim_dt"] == coarse["sim_dt"] / 2, cid
        t0, t1 = (recording(quick, report["studies"][r]["key"]).times for r in (run, f"{run}@tau/2"))
        assert np.allclose(t0, t1, rtol=0, atol=1e-9), cid  # records at the same times in seconds
        d0, d1 = running_drawdown(coarse["coverage"]), running_drawdown(fine["coverage"])
        assert claims[cid]["met"] == (d1 <= 1e-9 or d1 <= 0.75 * d0), cid
        assert f"{d0:.2e} at τ" in claims[cid]["ours"], cid
    # The geodesic law is judged on its own objective H_g, recomputed here from the stored trajectories.
    d = []
    for r in ("study3-geodesic", "study3-geodesic@tau/2"):
        rec = recording(quick, report["studies"][r]["key"])
        d.append(running_drawdown([geodesic_coverage(rec.env, p, rec.radii) for p in rec.positions]))
    assert claims["study3-geodesic-convergence"]["met"] == (d[1] <= 1e-9 or d[1] <= 0.75 * d[0])
    assert f"{d[0]:.2e} at τ" in claims["study3-geodesic-convergence"]["ours"]


@pytest.mark.slow
def test_study_numbers_come_from_the_stored_runs(quick):
    report = load(quick)
    claims = {c["id"]: c for c in report["claims"]}
    for name, s in report["studies"].items():
        m = metrics(quick, s["key"])
        assert s["final_coverage"] == m["coverage"][-1] == m["final_coverage"], name
        assert s["max_coverage"] == m["max_coverage"], name
    s1, s2, s5 = (report["studies"][n] for n in ("study1", "study2", "study5"))
    assert claims["study1"]["value"] == s1["final_coverage"] / s1["max_coverage"]
    assert claims["study1"]["met"] == (claims["study1"]["value"] >= 0.99)
    assert claims["study2-below"]["met"] == (s2["final_coverage"] <= 0.99 * s2["max_coverage"])
    hall = report["studies"]["study2-hall"]
    assert claims["study2-hall-below"]["met"] == (hall["final_coverage"] <= 0.99 * hall["max_coverage"])
    assert claims["study5"]["met"] == (s5["final_coverage"] >= FULL_PERCENT)
    # Section 4's C_max values: min(1.199, 1) = 1 and 1.199 * 0.7^2 = 0.587 (three decimals).
    assert s1["max_coverage"] == 1.0 and abs(s2["max_coverage"] - 0.587) < 1e-3
    assert s5["max_coverage"] == 1.0 and report["studies"]["study3"]["max_coverage"] == 1.0
    # study2-hall differs from study2 only in where the right cluster starts: none in a corridor.
    x0 = recording(quick, hall["key"]).positions[0]
    assert np.all(x0[:, 0] < 1.202)


@pytest.mark.slow
def test_fig19_and_table1_verdicts_follow_from_the_runs(quick):
    report = load(quick)
    claims = {c["id"]: c for c in report["claims"]}
    rows = report["fig19"]
    assert [r["k"] for r in rows] == list(FIG19_QUICK_K)
    radii = [0.18, 0.42, 0.47, 0.48, 0.5, 0.55, 0.58, 0.62, 0.67, 0.74]
    for r in rows:
        m = metrics(quick, r["key"])
        assert r["final_coverage"] == m["final_coverage"] and r["max_coverage"] == m["max_coverage"]
        expect = min(r["k"] ** 2 * math.pi * sum(x * x for x in radii) / 8, 1)
        assert r["max_coverage"] == pytest.approx(expect, rel=1e-12)  # two float sums: round-off only
    h = [r["final_coverage"] for r in rows]
    # every fall counts, before and after H first reaches C_max, above the paper's precision
    assert claims["fig19-monotone"]["met"] == all(a - b <= 1 - FULL_PERCENT for a, b in itertools.pairwise(h))
    assert claims["fig19-meets"]["met"] == (h[-1] >= FULL_PERCENT)
    t1 = {r["N"]: r for r in report["table1"]}
    assert sorted(t1) == sorted(PAPER_TABLE1)
    for n, paper in PAPER_TABLE1.items():
        assert claims[f"table1-N{n}"]["met"] == (round(100 * t1[n]["final_coverage"]) >= paper)
        assert t1[n]["max_coverage"] == 1.0
    hs = [t1[n]["final_coverage"] for n in sorted(t1)]
    assert claims["table1-increasing"]["met"] == (hs[0] < hs[1] < hs[2])


@pytest.mark.slow
def test_both_laws_on_both_objectives_and_a_fair_tessellation_cost(quick):
    report = load(quick)
    claims = {c["id"]: c for c in report["claims"]}
    t = report["sections"]["study3"]["summary"]["h_and_hg"]
    for law in ("ours", "geodesic"):
        # a visibility disc is a subset of the geodesic disc, so H_g >= H on the same state
        assert t[law]["H_g"] >= t[law]["H"] - 1e-9
    gap = t["geodesic"]["H_g"] - t["ours"]["H"]
    assert claims["study3-geodesic"]["met"] == (0 < gap <= 0.05)
    ts = report["tessellation_seconds"]
    for state in ("ours", "geodesic"):
        assert ts[state]["grid_spacing"] == ts["ours"]["grid_spacing"]  # one grid for both diagrams
    vis = sum(ts[s]["raster_visibility"] for s in ts)
    geo = sum(ts[s]["raster_geodesic"] for s in ts)
    assert claims["study3-tessellation"]["met"] == (geo > vis)


@pytest.mark.slow
def test_the_lu_choi_wang_baseline_runs_on_study5(quick):
    report = load(quick)
    laws = {r["law"].split(" ")[0]: r for r in report["study5_laws"]}
    assert {"visibility-power", "paper-unlimited", "visibility-voronoi-lloyd"} <= set(laws)
    lloyd = laws["visibility-voronoi-lloyd"]
    assert "VisibilityVoronoiLloydController" in lloyd["controller"]
    rec = recording(quick, lloyd["key"])
    study5 = Environment.from_file(ASSETS / "environments" / "study5.json")
    assert np.array_equal(rec.env.outer, study5.outer)
    assert min(lloyd["path_lengths"]) > 0.1 and 0 < lloyd["final_coverage"] <= 1


@pytest.mark.slow
def test_trials_ran_on_perturbed_environments_of_the_same_area(quick):
    report = load(quick)
    names = {p.stem for p in (quick / "trials").glob("*.json")}
    expected = {
        f"{f}-trial{t}" for f in ("hall", "study3", "study4", "study5") for t in range(report["trials"])
    }
    assert names == expected
    for name in names:
        env = Environment.from_file(quick / "trials" / f"{name}.json")
        base = {"hall": "study1"}.get(name.split("-")[0], name.split("-")[0])
        ref = Environment.from_file(ASSETS / "environments" / f"{base}.json")
        assert env.area == pytest.approx(ref.area, rel=1e-12) and not np.array_equal(env.outer, ref.outer)


@pytest.mark.slow
def test_rerun_reuses_every_finished_run(quick):
    before = {p: p.stat().st_mtime_ns for p in (quick / "runs").glob("*/result.json")}
    assert reproduce_main(["--quick", "--out", str(quick), "--quiet"]) == 0
    assert {p: p.stat().st_mtime_ns for p in (quick / "runs").glob("*/result.json")} == before


def test_bad_options(capsys):
    assert reproduce_main(["--workers", "0"]) == 2
    assert reproduce_main(["--bogus"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 2


# Every check of Section 4 that the bundled reconstructions reproduce in quick mode under the paper's
# law, so that a change to the law, the world or a scenario that loses one fails here.  Not among them:
# study 1's ">= 99 % of C_max" (the law's local maxima stay near 97 % even in a convex domain, the full
# report's probe), study 2 from outside the corridors (no node enters a corridor, H reaches C_max).
EXPECTED_MET = {
    "study1-convergence",
    "study2-convergence",
    "study2-hall-convergence",
    "study3-convergence",
    "study3-geodesic-convergence",
    "study4-convergence",
    "study3-idle",
    "study3-geodesic",
    "study3-tessellation",
    "study4-passage",
    "study4-vp-final",
    "study5",
    "study5-strip",
    "study5-convergence",
    "fig19-monotone",
    "fig19-meets",
    "table1-N12",
    "table1-N14",
    "table1-N18",
    "table1-increasing",
}


@pytest.mark.slow
def test_the_reproduced_paper_claims_hold(quick):
    report = load(quick)
    assert EXPECTED_MET <= CLAIMS
    kinds = {c["id"]: c["kind"] for c in report["claims"]}
    assert all(kinds[c] == CHECK for c in EXPECTED_MET)  # none of them holds by construction
    missed = {c["id"]: c["ours"] for c in report["claims"] if c["id"] in EXPECTED_MET and not c["met"]}
    assert not missed


@pytest.mark.slow
def test_the_failure_extension_follows_from_its_runs(quick):
    report = load(quick)
    assert report["sections"]["failures"]["extension"]
    f = report["sections"]["failures"]["summary"]["failures"]
    rec = recording(quick, report["studies"]["failures-run"]["key"])
    n = rec.positions.shape[1]
    assert f["failed"] == list(range(0, n, 3)) == [e.robot for e in rec.events]  # every third, by the rule
    k = int(np.searchsorted(rec.times, 10.0 - 1e-9))  # the first record at or after t = 10 s
    gone = np.array(f["failed"])
    assert rec.alive[:k, gone].all() and not rec.alive[k:, gone].any()
    assert np.all(rec.positions[k:, gone] == rec.positions[k, gone])  # stopped, exactly
    # H right after the failure and at the end: the survivors' discs only (the oracle: H of their positions)
    live = np.setdiff1d(np.arange(n), gone)
    assert f["after"] == pytest.approx(coverage(rec.env, rec.positions[k][live], rec.radii[live]), abs=1e-12)
    assert f["end"] == pytest.approx(coverage(rec.env, rec.positions[-1][live], rec.radii[live]), abs=1e-12)
    assert f["before"] == pytest.approx(coverage(rec.env, rec.positions[k], rec.radii), abs=1e-12)
    assert f["after"] < f["before"] and f["end"] > f["after"]
    assert f["recovered"] == pytest.approx((f["end"] - f["after"]) / (f["before"] - f["after"]), rel=1e-12)
    assert f["survivors_max_coverage"] == pytest.approx(max_coverage(rec.env, rec.radii[live]), rel=1e-12)
