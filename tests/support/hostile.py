"""A battery of hostile inputs and faults for ``python -m sim``, run as subprocesses against any checkout.

Usage::

    python tests/support/hostile.py --repo /work/main --json before.json
    python tests/support/hostile.py --repo . --json after.json [--only NAME ...] [--jobs 2]

Each case runs in its own scratch folder ``W``: the inputs in ``W/in``, the
working directory ``W/cwd``, ``TMPDIR=W/tmp``.  A case is classified as

* ``traceback`` - "Traceback" on standard error, or an exit code outside 0, 1, 2, 3, 130, 143;
* ``hang`` - no exit within the case's time limit;
* ``outside`` - a file appeared in ``W`` outside ``W/cwd/runs``, ``W/cwd/sweeps`` and ``W/out*``,
  or a temporary file (``.tmp``) or ``viscov-run-*`` folder was left behind;
* ``lost`` - a run that failed or was interrupted mid-simulation kept no ``trajectory.npz`` and
  ``metrics.json``;
* ``wrong`` - the case's own check of the result failed (a silent wrong result);
* ``ok`` - anything else (a clear one-line error, or a correct run).

The cases differ from the ones listed in issue 13 (other values, other file types, other keys).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOM = {"name": "room", "outer": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}
OK_CODES = {0, 1, 2, 3, 129, 130, 143}


def scenario(
    *,
    positions="[[0.3, 0.3], [0.55, 0.35], [0.35, 0.6]]",
    radii="[0.5, 0.6, 0.7]",
    name='"hostile"',
    env='"room.json"',
    run="duration = 0.1",
    controller='kind = "visibility-power"',
    extra="",
    video="enabled = false",
):
    return (
        f"name = {name}\nenvironment = {env}\n\n[robots]\npositions = {positions}\nradii = {radii}\n\n"
        f"[controller]\n{controller}\n\n[run]\n{run}\n\n[video]\n{video}\n{extra}\n"
    )


def spec(body: str, scen: str = '"s.toml"') -> str:
    return f'scenario = {scen}\nengine = "kinematic"\n{body}\n'


class Case:
    def __init__(
        self, name, argv, files=None, *, check=None, fault=False, action=None, limit=120, rlimit=None
    ):
        self.name, self.argv, self.files = name, argv, files or {}
        self.check, self.fault, self.action, self.limit, self.rlimit = check, fault, action, limit, rlimit


def _metrics(w: Path):
    found = sorted(w.glob("out*/metrics.json")) + sorted(w.glob("cwd/runs/*/metrics.json"))
    return json.loads(found[0].read_text()) if found else None


def check_bounded_h(w, rc, err):
    m = _metrics(w)
    if rc != 0 or m is None:
        return None
    h, cmax = m["final_coverage"], m["max_coverage"]
    if not (isinstance(h, float) and 0 <= h <= 1 + 1e-9 and 0 <= cmax <= 1 + 1e-9):
        return f"H = {h}, C_max = {cmax}"
    return None


def check_duration(expected_steps):
    def check(w, rc, err):
        m = _metrics(w)
        if rc != 0 or m is None:
            return None
        steps = round(m["simulated_seconds"] / m["ctrl_dt"])
        if steps != expected_steps or m["simulated_seconds"] + 1e-12 < m["duration"] - 1e-9 * m["duration"]:
            return f"duration {m['duration']} simulated {m['simulated_seconds']} ({steps} steps)"
        return None

    return check


def check_separate(w, rc, err):
    m = _metrics(w)
    if rc != 0 or m is None:
        return None
    import numpy as np

    npz = sorted(w.glob("out*/trajectory.npz"))
    if not npz:
        return "no trajectory"
    x = np.load(npz[0])["positions"][-1]
    d = min(float(np.hypot(*(x[i] - x[j]))) for i in range(len(x)) for j in range(i))
    return None if d > 1e-6 else f"robots still {d:g} apart"


def check_cmax_bound(w, rc, err):
    """Whatever C_max the summary prints must bound the H it prints next to it."""
    for line in err.splitlines():
        if "H = " in line and "C_max = " in line:
            h = float(line.split("H = ")[1].split()[0])
            c = float(line.split("C_max = ")[1].split(")")[0])
            if h > c + 1e-9:
                return f"printed H = {h} above printed C_max = {c}"
    return None


def check_no_dir(name):
    def check(w, rc, err):
        return f"{name} created" if (w / name).exists() else None

    return check


def _cases() -> list[Case]:
    s = scenario
    c: list[Case] = []
    run = ["run", "s.toml", "--out", "OUT"]
    # -- numbers ------------------------------------------------------------------------------------
    for r in ("6.0", "5e3", "1e100", "1.7976931348623157e308", "[8, 9, 10]"):
        radii = r if r.startswith("[") else f"[{r}, {r}, {r}]"
        c.append(Case(f"radius-{r}", run, {"s.toml": s(radii=radii)}, check=check_bounded_h))
    for r in ("-inf", "nan", '"nan"', '"-1"', "0", "-0.0", "1e-320", "true", "[0.5]", '"infinite"'):
        c.append(Case(f"radius-bad-{r}", run, {"s.toml": s(radii=f"[{r}, 0.6, 0.7]")}))
    for p in (
        "[[nan, 0.3], [0.5, 0.5]]",
        "[[inf, 0.3], [0.5, 0.5]]",
        f"[[{10**30}, 0.3], [0.5, 0.5]]",
        f"[[-{'7' * 500}, 0.3], [0.5, 0.5]]",
        "[[0.3, 0.3, 0.3], [0.5, 0.5]]",
        "[[0.3], [0.5, 0.5]]",
        "[]",
        "[[true, false], [0.5, 0.5]]",
        '[["0.3", "0.3"], [0.5, 0.5]]',
        "[[1e-320, 1e-320], [0.5, 0.5]]",
    ):
        c.append(Case(f"positions-{p[:30]}", run, {"s.toml": s(positions=p, radii="[0.5, 0.6]")}))
    c.append(
        Case(
            "robots-1e-12-apart",
            run,
            {
                "s.toml": s(
                    positions="[[0.5, 0.5], [0.500000000001, 0.5]]", radii="[0.5, 0.5]", run="duration = 0.5"
                )
            },
            check=check_separate,
        )
    )
    c.append(
        Case(
            "robots-3-1e-10-apart",
            run,
            {
                "s.toml": s(
                    positions="[[0.5, 0.5], [0.5000000001, 0.5], [0.5, 0.5000000001]]", run="duration = 0.5"
                )
            },
            check=check_separate,
        )
    )
    c.append(
        Case(
            "robot-on-reflex-vertex",
            run,
            {"s.toml": s(positions="[[1.0, 1.0], [0.5, 0.5]]", radii="[0.5, 0.6]")},
        )
    )
    c.append(
        Case("robot-on-edge", run, {"s.toml": s(positions="[[2.0, 0.5], [0.5, 0.5]]", radii="[0.5, 0.6]")})
    )
    c.append(
        Case(
            "robot-just-outside",
            run,
            {"s.toml": s(positions="[[2.000000000000001, 0.5], [0.5, 0.5]]", radii="[0.5, 0.6]")},
        )
    )
    for d, steps in (("0.051", 2), ("0.15", 3), ("0.3000000000000001", 6), ("0.0999", 2)):
        c.append(
            Case(f"duration-{d}", run, {"s.toml": s(run=f"duration = {d}")}, check=check_duration(steps))
        )
    for rn in (
        "duration = 1e300",
        "duration = 1e20",
        f"duration = {'9' * 450}",
        "duration = 1979-05-27T07:32:00Z",
        'duration = "1"',
        "duration = 0.1\nsim_dt = 1e-300",
        "duration = 0.1\nsim_dt = 1e-9",
        "duration = 0.1\nctrl_dt = 1e300",
        f"duration = 0.1\nseed = {10**30}",
        "duration = 0.1\nseed = -3",
        'duration = 0.1\nrays = 0\nsensing = "rays"',
        f'duration = 0.1\nrays = {"9" * 420}\nsensing = "rays"',
        'duration = 0.1\nsensing = "RAYS"',
        "duration = 0.1\nctrl_dt = 0.0125\nsim_dt = 0.005",
        "duration = [0.1]",
        "duration = 0.1\nextra = 1",
    ):
        c.append(Case(f"run-{rn[:40]}", run, {"s.toml": s(run=rn)}, limit=90))
    for ctl in (
        'kind = ""',
        'kind = "visibility-power"\nmax_speed = 0',
        'kind = "visibility-power"\ngain = -1',
        f'kind = "visibility-power"\ngain = {"1" * 410}',
        'kind = "visibility-power"\ngain = 1e308',
        'kind = "visibility-power"\nparams = {x = {y = 1}}',
        'kind = "visibility-power"\nparams = {nope = 1}',
        'kind = "visibility-power"\nmax_speed = "fast"',
        'kind = ["visibility-power"]',
    ):
        c.append(Case(f"controller-{ctl[19:50] or ctl}", run, {"s.toml": s(controller=ctl)}))
    c.append(
        Case(
            "gain-1e6-fault",
            ["run", "s.toml", "--out", "OUT", "--set", "controller.gain=1e6"],
            {"s.toml": s(run="duration = 1.0")},
            fault=True,
        )
    )
    gauss = '[density]\nkind = "gaussian-mixture"\n[[density.components]]\n'
    for comp, tag in (
        ("mean = [0.5, 0.5]\nsigma = 1e-300", "sigma-tiny"),
        ("mean = [1e6, 1e6]\nsigma = 0.1", "far-mean"),
        (
            "mean = [0.5, 0.5]\nsigma = 0.3\nweight = 1e308\n[[density.components]]\nmean = [0.6, 0.6]\nsigma = 0.3\nweight = 1e308",
            "weights-overflow",
        ),
        ("mean = [0.5, 0.5]\nsigma = 1e308", "sigma-huge"),
        ("mean = [nan, 0.5]\nsigma = 0.1", "mean-nan"),
    ):
        c.append(Case(f"density-{tag}", run, {"s.toml": s(extra=gauss + comp)}, check=check_bounded_h))
    c.append(
        Case(
            "density-cmax-printed",
            ["run", "s.toml", "--out", "OUT"],
            {
                "s.toml": s(
                    positions="[[0.5, 0.5]]", radii="[0.1]", extra=gauss + "mean = [0.5, 0.5]\nsigma = 0.03"
                )
            },
            check=check_cmax_bound,
        )
    )
    for v in (
        "size = [100000, 100000]",
        "size = [17, 17]",
        "fps = 0",
        f"fps = {10**20}",
        "speed = 1e-300",
        "speed = 0",
        'size = "640x"',
        "enabled = 1",
    ):
        c.append(Case(f"video-{v}", run, {"s.toml": s(video=v)}, limit=90))
    # -- names --------------------------------------------------------------------------------------
    for nm in (
        '"a/../../b"',
        '"~root"',
        '"x\\\\..\\\\..\\\\y"',
        '"\\u202eevil"',
        '"a/b"',
        '"name."',
        '"  x  "',
        '"%2e%2e"',
        '"\\u00e9' * 1 + "\\u00e9" * 200 + '"',
        '"."',
        '".."',
        '"\\t"',
        '"\\u0001x"',
        '"-rf"',
        '"runs"',
        '"COM1"',
        '"/"',
    ):
        c.append(Case(f"name-{nm[:24]}", ["run", "s.toml"], {"s.toml": s(name=nm)}))
    # -- environment files --------------------------------------------------------------------------
    envs = {
        "nan-token": '{"outer": [[0, 0], [NaN, 0], [1, 1]]}',
        "inf-number": '{"outer": [[0, 0], [1e999, 0], [1, 1], [0, 1]]}',
        "top-array": "[[0, 0], [1, 0], [1, 1]]",
        "top-null": "null",
        "two-points": '{"outer": [[0, 0], [1, 0]]}',
        "collinear": '{"outer": [[0, 0], [1, 0], [2, 0]]}',
        "bowtie": '{"outer": [[0, 0], [1, 1], [1, 0], [0, 1]]}',
        "hole-outside": '{"outer": [[0, 0], [2, 0], [2, 2], [0, 2]], "holes": [[[5, 5], [6, 5], [6, 6]]]}',
        "hole-covers": '{"outer": [[0, 0], [2, 0], [2, 2], [0, 2]], "holes": [[[-1, -1], [3, -1], [3, 3], [-1, 3]]]}',
        "3d-coords": '{"outer": [[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]]}',
        "string-coords": '{"outer": [["0", "0"], ["2", "0"], ["2", "2"], ["0", "2"]]}',
        "bool-coords": '{"outer": [[false, false], [true, false], [true, true], [false, true]]}',
        "deep-outer": '{"outer": [[[0, 0]], [[2, 0]], [[2, 2]]]}',
        "empty-outer": '{"outer": []}',
        "holes-not-list": '{"outer": [[0, 0], [2, 0], [2, 2], [0, 2]], "holes": 3}',
        "unknown-key": '{"outr": [[0, 0], [2, 0], [2, 2], [0, 2]]}',
        "units-number": '{"outer": [[0, 0], [2, 0], [2, 2], [0, 2]], "units": 5}',
        "huge-int": '{"outer": [[0, 0], [' + "3" * 500 + ", 0], [2, 2], [0, 2]]}",
        "deep-arrays": "[" * 60000 + "]" * 60000,
        "deep-objects": '{"a":' * 30000 + "1" + "}" * 30000,
        "empty": "",
        "feature-null": '{"type": "Feature", "geometry": null}',
        "geojson-point": '{"type": "Point", "coordinates": [0, 0]}',
        "geojson-multi": '{"type": "MultiPolygon", "coordinates": [[[[0,0],[1,0],[1,1],[0,0]]], [[[2,2],[3,2],[3,3],[2,2]]]]}',
        "geojson-collection": '{"type": "GeometryCollection", "geometries": []}',
    }
    for tag, text in envs.items():
        c.append(
            Case(
                f"env-{tag}",
                run,
                {"s.toml": s(positions="[[0.3, 0.3]]", radii="[0.5]", env='"e.json"'), "e.json": text},
            )
        )
    for tag, text in {
        "empty": "POLYGON EMPTY",
        "unclosed": "POLYGON ((0 0, 1 0, 1 1, 0 0",
        "nan": "POLYGON ((nan 0, 1 0, 1 1, 0 0))",
        "z": "POLYGON Z ((0 0 0, 2 0 0, 2 2 0, 0 2 0, 0 0 0))",
        "garbage": "POLYGON banana",
    }.items():
        c.append(
            Case(
                f"wkt-{tag}",
                run,
                {"s.toml": s(positions="[[0.3, 0.3]]", radii="[0.5]", env='"e.wkt"'), "e.wkt": text},
            )
        )
    for tag, data in {
        "utf16": '{"outer": [[0,0],[2,0],[2,2],[0,2]]}'.encode("utf-16"),
        "utf8-bom": b"\xef\xbb\xbf" + b'{"outer": [[0,0],[2,0],[2,2],[0,2]]}',
        "latin1": b'{"name": "caf\xe9", "outer": [[0,0],[2,0],[2,2],[0,2]]}',
        "nul": b'{"outer": \x00[[0,0],[2,0],[2,2],[0,2]]}',
    }.items():
        c.append(
            Case(
                f"envbytes-{tag}",
                run,
                {"s.toml": s(positions="[[0.3, 0.3]]", radii="[0.5]", env='"e.json"'), "e.json": data},
            )
        )
    c.append(Case("env-fifo", run, {"s.toml": s(env='"fifo.json"'), "fifo.json": "FIFO"}, limit=60))
    c.append(
        Case(
            "env-dangling-link",
            run,
            {"s.toml": s(env='"dangling.json"'), "dangling.json": "LINK:nowhere.json"},
        )
    )
    c.append(Case("env-empty-string", run, {"s.toml": s(env='""')}))
    c.append(
        Case(
            "env-proc",
            ["run", "s.toml", "--out", "OUT", "--set", "environment=/proc/self/status"],
            {"s.toml": s()},
        )
    )
    c.append(Case("env-number", run, {"s.toml": s(env="5")}))
    # -- scenario files -----------------------------------------------------------------------------
    for tag, text in {
        "binary": b"\x89PNG\r\n\x1a\n\x00\x00",
        "empty": b"",
        "robots-aot": b'name="x"\nenvironment="room.json"\n[[robots]]\n',
        "robots-string": b'name="x"\nenvironment="room.json"\nrobots = "many"\n',
        "run-number": scenario(run="")
        .replace("[run]\n", "")
        .replace("\n\n[video]", "\nrun = 5\n[video]")
        .encode(),
        "deep-arrays": b"x = " + b"[" * 50000 + b"]" * 50000,
        "deep-inline": b"x = " + b"{a = " * 20000 + b"1" + b"}" * 20000,
    }.items():
        c.append(Case(f"scenario-{tag}", run, {"s.toml": text}))
    c.append(Case("scenario-is-dir", ["run", "sdir", "--out", "OUT"], {"sdir/x": "1"}))
    c.append(Case("scenario-fifo", ["run", "f.toml", "--out", "OUT"], {"f.toml": "FIFO"}, limit=60))
    c.append(Case("scenario-empty-arg", ["run", "", "--out", "OUT"], {}))
    # -- command-line arguments ---------------------------------------------------------------------
    for extra in (
        ["--size", "0x0"],
        ["--size", "99999x99999"],
        ["--size", "-2x2"],
        ["--size", "31x31"],
        ["--fps", "0"],
        ["--fps", "9" * 400],
        ["--duration", "nan"],
        ["--duration", "1e-320"],
        ["--duration", "1e400"],
        ["--duration", "0x10"],
        ["--seed", "9" * 400],
        ["--set", "=1"],
        ["--set", "robots.positions=[[1e400, 0]]"],
        ["--set", "run=5"],
        ["--set", "robots=1"],
        ["--set", "controller.params.=1"],
        ["--set", "a.b.c.d.e=1"],
        ["--set", "name=../../esc"],
        ["--set", "environment=/etc/passwd"],
        ["--set", "run.duration=" + "4" * 401],
        ["--set", "robots.radii=[1e999, 1, 1]"],
    ):
        c.append(
            Case(
                f"cli-{' '.join(extra)[:40]}",
                [*run, *extra],
                {"s.toml": s()},
                check=check_no_dir("x") if "esc" in extra[-1] else None,
            )
        )
    for out in ("/proc/viscov-out", "/sys/viscov-out", "/dev/null", "", "in/s.toml"):
        c.append(Case(f"out-{out or 'empty'}", ["run", "s.toml", "--out", out], {"s.toml": s()}))
    # -- render / compare on damaged run directories ------------------------------------------------
    c.append(Case("render-npz-is-dir", ["render", "OUT"], {"s.toml": s()}, action="damage:npz-dir"))
    c.append(Case("render-npz-wrong-arrays", ["render", "OUT"], {"s.toml": s()}, action="damage:npz-wrong"))
    c.append(
        Case(
            "render-model-truncated",
            ["render", "OUT", "--size", "64x64"],
            {"s.toml": s()},
            action="damage:model",
        )
    )
    c.append(Case("render-scenario-garbage", ["render", "OUT"], {"s.toml": s()}, action="damage:scenario"))
    for tag in ("array", "empty-object", "nan", "deep"):
        c.append(
            Case(
                f"compare-metrics-{tag}",
                ["compare", "OUT", "OUT", "--out", "OUT2"],
                {"s.toml": s()},
                action=f"damage:metrics-{tag}",
            )
        )
    # -- sweeps -------------------------------------------------------------------------------------
    sweep = ["sweep", "spec.toml", "--out", "OUT", "--quiet", "--workers", "1"]
    for body in (
        '[grid]\n"run.seed" = []',
        f"seeds = [{10**30}]",
        "seeds = [-1]",
        "seeds = [1, 1]",
        'seeds = "abc"',
        '[grid]\n"run.nope" = [1]',
        "record_every = 0",
        f"record_every = {10**30}",
        "record_every = 1.5",
        'engine = "WORLD"',
        "variants = {a = 1}",
        "[[variants]]\nlabel = 5",
        'name = "sweeps/../../x"',
        'name = "a\\tb"',
        'name = ""',
        'name = "."',
        f'[grid]\n"run.duration" = [{"5" * 420}]',
        '[grid]\n"robots.count" = [0]',
        '[set]\n"run.duration" = -1',
        '[grid]\n"robots.radii_scale" = [1e308]',
    ):
        c.append(Case(f"sweep-{body[:36]}", sweep, {"s.toml": s(), "spec.toml": spec(body)}, limit=150))
    c.append(Case("sweep-scenario-is-spec", sweep, {"spec.toml": spec("", '"spec.toml"')}))
    c.append(
        Case("sweep-scenario-fifo", sweep, {"spec.toml": spec("", '"f.toml"'), "f.toml": "FIFO"}, limit=60)
    )
    c.append(
        Case(
            "sweep-default-out-abs",
            ["sweep", "spec.toml", "--quiet", "--workers", "1"],
            {"s.toml": s(), "spec.toml": spec('name = "/tmp/../abs-sweep"')},
        )
    )
    c.append(
        Case(
            "sweep-world-fault",
            ["sweep", "spec.toml", "--out", "OUT", "--quiet", "--workers", "1"],
            {
                "s.toml": s(run="duration = 1.0"),
                "spec.toml": 'scenario = "s.toml"\n[grid]\n"controller.gain" = [1.0, 1e6]\n',
            },
            limit=200,
        )
    )
    # -- import -------------------------------------------------------------------------------------
    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{chr(98 + k)}: &{chr(98 + k)} [*{chr(97 + k)}, *{chr(97 + k)}, *{chr(97 + k)}, *{chr(97 + k)}, *{chr(97 + k)}, *{chr(97 + k)}, *{chr(97 + k)}, *{chr(97 + k)}, *{chr(97 + k)}]\n"
        for k in range(8)
    )
    for tag, fname, text in (
        ("yaml-empty", "m.yaml", ""),
        ("yaml-no-image", "m.yaml", "image: none.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"),
        ("yaml-bomb", "m.yaml", bomb + "image: i.pgm\n"),
        ("svg-empty", "p.svg", "<svg xmlns='http://www.w3.org/2000/svg'/>"),
        (
            "svg-entities",
            "p.svg",
            '<?xml version="1.0"?><!DOCTYPE s [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;"><!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;"><!ENTITY e "&d;&d;&d;&d;&d;&d;&d;&d;&d;&d;">]><svg xmlns="http://www.w3.org/2000/svg"><text>&e;&e;&e;</text></svg>',
        ),
        ("dxf-garbage", "p.dxf", "0\nSECTION\n2\nENTITIES\n0\nLWPOLYLINE\n10\nbanana\n"),
        (
            "yaml-resolution-nan",
            "m.yaml",
            "image: i.pgm\nresolution: .nan\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        ),
    ):
        c.append(
            Case(
                f"import-{tag}",
                ["import", fname, "-o", "OUT.json"],
                {fname: text, "i.pgm": b"P5\n2 2\n255\n\xff\xff\xff\xff"},
                limit=60,
            )
        )
    # -- faults -------------------------------------------------------------------------------------
    long = {"s.toml": s(run="duration = 30.0")}
    for sig in ("TERM", "INT", "INT2", "TERM2", "HUP"):
        c.append(
            Case(
                f"signal-run-{sig}",
                ["run", "s.toml", "--out", "OUT"],
                long,
                fault=sig != "HUP",
                action=f"signal:{sig}",
            )
        )
    sweeps_long = {
        "s.toml": s(run="duration = 3.0"),
        "spec.toml": 'scenario = "s.toml"\nseeds = [0, 1, 2, 3, 4, 5]\n',
    }
    for sig, workers in (("TERM", "2"), ("INT", "2"), ("TERM", "1"), ("KILL", "1"), ("KILL", "2")):
        c.append(
            Case(
                f"signal-sweep-{sig}-w{workers}",
                ["sweep", "spec.toml", "--out", "OUT", "--workers", workers],
                sweeps_long,
                action=f"sweep-signal:{sig}",
                limit=300,
            )
        )
    c.append(
        Case(
            "fsize-run-64k",
            ["run", "s.toml", "--out", "OUT"],
            {"s.toml": s(run="duration = 2.0")},
            rlimit=64_000,
        )
    )
    c.append(Case("fsize-run-2k", ["run", "s.toml", "--out", "OUT"], {"s.toml": s()}, rlimit=2_000))
    c.append(
        Case(
            "fsize-sweep",
            ["sweep", "spec.toml", "--out", "OUT", "--quiet", "--workers", "1"],
            {"s.toml": s(), "spec.toml": spec("seeds = [0, 1]")},
            rlimit=20_000,
        )
    )
    c.append(Case("out-under-file", ["run", "s.toml", "--out", "in/s.toml/sub"], {"s.toml": s()}))
    return c


def _write_inputs(w: Path, case: Case) -> None:
    (w / "in").mkdir(parents=True)
    (w / "cwd").mkdir()
    (w / "tmp").mkdir()
    (w / "in" / "room.json").write_text(json.dumps(ROOM))
    for rel, content in case.files.items():
        p = w / "in" / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if content == "FIFO":
            os.mkfifo(p)
        elif isinstance(content, str) and content.startswith("LINK:"):
            p.symlink_to(content[5:])
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)


def _argv(w: Path, argv) -> list[str]:
    out = []
    for a in argv:
        if a in ("OUT", "OUT2", "OUT.json"):
            out.append(str(w / a.lower()))
        elif a.startswith("in/"):
            out.append(str(w / a))
        elif a and len(a) < 200 and not a.startswith(("-", "/")) and "=" not in a and (w / "in" / a).exists():
            out.append(str(w / "in" / a))
        else:
            out.append(a)
    return out


def _snapshot(w: Path) -> set[str]:
    return {str(p.relative_to(w)) for p in w.rglob("*")}


def _allowed(rel: str) -> bool:
    return rel.startswith(("cwd/runs", "cwd/sweeps", "out", "tmp")) or rel in ("cwd",)


def _damage(w: Path, env, kind: str, repo: Path) -> None:
    prep = subprocess.run(
        [sys.executable, "-m", "sim", "run", str(w / "in" / "s.toml"), "--out", str(w / "out")],
        cwd=w / "cwd",
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    if prep.returncode != 0:
        raise RuntimeError(f"preparing the run failed: {prep.stderr}")
    out = w / "out"
    if kind == "npz-dir":
        (out / "trajectory.npz").unlink()
        (out / "trajectory.npz").mkdir()
    elif kind == "npz-wrong":
        import numpy as np

        np.savez(out / "trajectory.npz", positions=np.zeros(3))
    elif kind == "model":
        (out / "model.xml").write_text((out / "model.xml").read_text()[:200])
    elif kind == "scenario":
        (out / "scenario.toml").write_text("= = =")
    elif kind.startswith("metrics-"):
        text = {
            "array": "[]",
            "empty-object": "{}",
            "nan": '{"time": [0, NaN], "coverage": [NaN, NaN], "max_coverage": NaN}',
            "deep": "[" * 100000 + "]" * 100000,
        }[kind[8:]]
        (out / "metrics.json").write_text(text)


def _signal_run(proc, w: Path, sig: str, err_path: Path):
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return
        if "simulate: " in err_path.read_text(errors="replace"):
            break
        time.sleep(0.2)
    time.sleep(1.0)
    s = {"TERM": signal.SIGTERM, "INT": signal.SIGINT, "HUP": signal.SIGHUP}[sig.rstrip("2")]
    proc.send_signal(s)
    if sig.endswith("2"):
        time.sleep(0.05)
        proc.send_signal(s)


def _signal_sweep(proc, w: Path, sig: str):
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if list((w / "out").glob("runs/*/result.json")):
            break
        time.sleep(0.2)
    s = {"TERM": signal.SIGTERM, "INT": signal.SIGINT, "KILL": signal.SIGKILL}[sig]
    if proc.poll() is None:
        proc.send_signal(s)


def _members(pgid: int) -> list[int]:
    alive = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":  # zombies are dead, only not reaped yet
                alive.append(int(d.name))
    return alive


def _survivors(pgid: int, wait: float = 15.0) -> list[int]:
    """Live processes of the case's session ``wait`` seconds after the command exited."""
    deadline = time.monotonic() + wait
    while _members(pgid) and time.monotonic() < deadline:
        time.sleep(0.2)
    return _members(pgid)


def run_case(case: Case, repo: Path, keep: bool = False) -> dict:
    w = Path(tempfile.mkdtemp(prefix=f"hostile-{case.name[:20].replace('/', '_')}-"))
    try:
        _write_inputs(w, case)
        env = {
            **os.environ,
            "PYTHONPATH": str(repo),
            "TMPDIR": str(w / "tmp"),
            "MUJOCO_GL": "egl",
        }
        if case.action and case.action.startswith("damage:"):
            _damage(w, env, case.action[7:], repo)
        before = _snapshot(w)
        argv = [sys.executable, "-m", "sim", *_argv(w, case.argv)]
        err_path = w / "stderr.txt"
        before.add("stderr.txt")

        def pre():
            os.setsid()
            if case.rlimit:
                resource.setrlimit(resource.RLIMIT_FSIZE, (case.rlimit, case.rlimit))

        t0 = time.monotonic()
        with open(err_path, "w") as err_fh:
            proc = subprocess.Popen(
                argv,
                cwd=w / "cwd",
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=err_fh,
                stdin=subprocess.DEVNULL,
                preexec_fn=pre,
            )
            if case.action and case.action.startswith("signal:"):
                _signal_run(proc, w, case.action[7:], err_path)
            elif case.action and case.action.startswith("sweep-signal:"):
                _signal_sweep(proc, w, case.action[13:])
            try:
                rc = proc.wait(timeout=case.limit)
                hang = False
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                rc, hang = None, True
        seconds = time.monotonic() - t0
        time.sleep(0.3)
        orphans = bool(_survivors(proc.pid))
        if orphans:
            for pid in _survivors(proc.pid):
                os.kill(pid, signal.SIGKILL)
        err = err_path.read_text(errors="replace")
        resumed = None
        if case.action and case.action.startswith("sweep-signal:") and not hang:
            again = subprocess.run(argv, cwd=w / "cwd", env=env, capture_output=True, text=True, timeout=600)
            import csv

            rows = (
                list(csv.DictReader(open(w / "out" / "summary.csv")))
                if (w / "out" / "summary.csv").exists()
                else []
            )
            resumed = (again.returncode, len(rows))
        after = _snapshot(w)
        new = sorted(after - before)
        outside = [p for p in new if not _allowed(p)]
        leftovers = [p for p in after if ".tmp" in Path(p).name or Path(p).name.startswith("viscov-run-")]
        # every flag is judged on its own (a case can both crash and lose its recording); the verdict is
        # the first flag in this order
        flags: dict[str, str] = {}
        if hang:
            flags["hang"] = f"no exit in {case.limit} s"
        if "Traceback" in err or (
            not hang and rc not in OK_CODES and not (case.action or "").endswith("KILL")
        ):
            flags["traceback"] = f"rc {rc}: " + " | ".join(err.strip().splitlines()[-2:])[:300]
        if outside or leftovers or orphans:
            flags["outside"] = f"outside {outside[:3]} leftovers {leftovers[:3]} orphans {orphans}"
        if case.fault and rc != 0:
            have = {p.name for p in (w / "out").glob("*")} if (w / "out").is_dir() else set()
            if not {"trajectory.npz", "metrics.json"} <= have:
                flags["lost"] = f"rc {rc}, kept {sorted(have)}"
        if resumed is not None and resumed != (0, 6):
            flags["wrong"] = f"resume gave rc {resumed[0]}, {resumed[1]} of 6 rows"
        if case.check is not None and not hang:
            problem = case.check(w, rc, err)
            if problem:
                flags.setdefault("wrong", problem)
        order = ("hang", "traceback", "outside", "lost", "wrong")
        verdict = next((f for f in order if f in flags), "ok")
        detail = flags.get(verdict, "")
        if verdict == "ok":
            lines = [ln for ln in err.splitlines() if ln.startswith("viscov: error")]
            detail = f"rc {rc}: " + (lines[-1][:200] if lines else "")
        return {
            "name": case.name,
            "verdict": verdict,
            "flags": sorted(flags),
            "rc": rc,
            "seconds": round(seconds, 1),
            "detail": detail,
        }
    except Exception as exc:  # the battery itself failed on this case
        return {"name": case.name, "verdict": "battery-error", "rc": None, "seconds": 0, "detail": repr(exc)}
    finally:
        if not keep:
            shutil.rmtree(w, ignore_errors=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repo", type=Path, default=Path("."))
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--only", nargs="*", default=None)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--keep", action="store_true")
    args = p.parse_args(argv)
    repo = args.repo.resolve()
    cases = _cases()
    if args.only:
        cases = [c for c in cases if any(o in c.name for o in args.only)]
    with ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(lambda c: run_case(c, repo, args.keep), cases))
    counts: dict[str, int] = {}
    for r in results:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
        if r["verdict"] != "ok" or args.only:
            print(f"{r['verdict']:<10} {r['name']:<44} {r['detail']}")
    print(f"{len(results)} cases: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    flagged: dict[str, int] = {}
    for r in results:
        for f in r.get("flags", ()):
            flagged[f] = flagged.get(f, 0) + 1
    print("cases with each fault: " + (", ".join(f"{k} {v}" for k, v in sorted(flagged.items())) or "none"))
    if args.json:
        args.json.write_text(json.dumps({"counts": counts, "flags": flagged, "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
