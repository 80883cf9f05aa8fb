"""Fuzz tests: hostile environment files, scenario files, sweep specs and command lines.

Each test asserts the documented contract: the input is accepted (and then
holds what the file said), or it raises the one documented error class for its
kind (:class:`InvalidEnvironment`, :class:`ScenarioError`, :class:`SweepError`,
exit code 2 with one line), never anything else.

The counts: ``FUZZ_EXAMPLES`` examples per test (default 2,500; four tests give
10,000), read from the environment variable ``VISCOV_FUZZ_EXAMPLES`` so a quick
local check can run fewer (``VISCOV_FUZZ_EXAMPLES=100``) and a long hunt more.
Everything runs in-process (parsing and validation), so the default costs
about a minute on two cores; the end-to-end runs are in test_faults.py.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim.cli import app, runs
from sim.errors import InvalidEnvironment, ScenarioError, SweepError
from sim.experiments.run import safe_name
from sim.experiments.scenario import parse_scenario
from sim.experiments.sweep import parse_spec
from sim.geometry import Environment

FUZZ_EXAMPLES = int(os.environ.get("VISCOV_FUZZ_EXAMPLES", "2500"))
"""Examples per fuzz test (four tests)."""

FUZZ = settings(
    max_examples=FUZZ_EXAMPLES,
    deadline=None,
    derandomize=True,  # the same examples on every machine: a failure reproduces
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

ROOM = {"name": "room", "outer": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}

HOSTILE_NUMBERS = st.sampled_from(
    [
        0,
        -1,
        1,
        2,
        5,
        7,
        10**30,
        -(10**30),
        10**400,
        -(10**400),
        0.0,
        -0.0,
        1e-320,
        1e-300,
        1e300,
        1e308,
        math.inf,
        -math.inf,
        math.nan,
        0.05,
        0.07,
        0.1,
        0.5,
        1.5,
        2.0,
        3.0,
    ]
)
HOSTILE_SCALARS = st.one_of(
    HOSTILE_NUMBERS,
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**40), max_value=10**40),
    st.booleans(),
    st.sampled_from(
        [
            "",
            "inf",
            "-inf",
            "nan",
            "auto",
            "uniform",
            "rays",
            "analytic",
            "1",
            "x" * 300,
            "../x",
            "a\x00b",
            "\n",
            "visibility-power",
            "gaussian-mixture",
            "point",
            "body",
        ]
    ),
    st.text(max_size=12),
)


def hostile_values(depth: int = 2):
    if depth == 0:
        return HOSTILE_SCALARS
    inner = hostile_values(depth - 1)
    return st.one_of(
        HOSTILE_SCALARS,
        st.lists(inner, max_size=4),
        st.dictionaries(st.sampled_from(["a", "mean", "sigma", "weight", "x"]), inner, max_size=3),
    )


# -- a TOML writer for fuzzed documents (the standard library only reads TOML) -------------------------


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_document(data: dict) -> str:
    lines = [f"{json.dumps(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{json.dumps(k)}]")
            lines += [f"{json.dumps(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


BASE = {
    "name": "fuzz",
    "environment": "room.json",
    "robots": {"positions": [[0.3, 0.3], [0.55, 0.35]], "radii": [0.5, 0.6]},
    "controller": {"kind": "visibility-power"},
    "run": {"duration": 0.1},
    "video": {"enabled": False},
}

KEYS = [
    ("name",),
    ("description",),
    ("environment",),
    ("robots", "positions"),
    ("robots", "radii"),
    ("robots", "radii_scale"),
    ("controller", "kind"),
    ("controller", "gain"),
    ("controller", "max_speed"),
    ("run", "duration"),
    ("run", "sim_dt"),
    ("run", "ctrl_dt"),
    ("run", "seed"),
    ("run", "sensing"),
    ("run", "rays"),
    ("density", "kind"),
    ("density", "components"),
    ("video", "fps"),
    ("video", "size"),
    ("video", "speed"),
    ("world", "body_radius"),
    ("world", "contact"),
    ("world", "friction"),
    ("world", "wall_thickness"),
    ("robots", "nope"),
    ("run", "nope"),
    ("nope",),
]


@st.composite
def scenario_documents(draw):
    data = json.loads(json.dumps(BASE))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(KEYS))
        node = data
        for part in path[:-1]:
            node = node.setdefault(part, {})
        if draw(st.booleans()) and path[-1] in node:
            del node[path[-1]]
        else:
            node[path[-1]] = draw(hostile_values())
    return data


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz")
    (d / "room.json").write_text(json.dumps(ROOM))
    return d


@pytest.mark.slow
@FUZZ
@given(doc=scenario_documents())
def test_scenario_files_parse_or_name_the_key(room, doc):
    path = room / "s.toml"
    path.write_text(toml_document(doc), encoding="utf-8")
    try:
        s = parse_scenario(path)
    except ScenarioError as exc:
        msg = str(exc)
        assert "\n" not in msg, msg
        assert str(path.resolve()) in msg, msg  # names the file
        return
    # accepted: what the file holds is what the scenario holds, within the documented bounds
    assert s.run.duration >= s.run.ctrl_dt > 0 and math.isfinite(s.run.duration)
    assert all(r > 0 for r in s.robots.effective_radii)
    assert len(s.robots.positions) == len(s.robots.radii) >= 1
    assert all(s.env.contains(p) for p in s.robots.positions)


def ring(draw, n):
    return [
        [draw(HOSTILE_NUMBERS | st.floats(-3, 3)), draw(HOSTILE_NUMBERS | st.floats(-3, 3))] for _ in range(n)
    ]


@st.composite
def environment_texts(draw):
    kind = draw(st.sampled_from(["json", "geojson", "wkt", "mutated", "raw"]))
    if kind == "raw":
        return draw(st.text(max_size=60)), ".json"
    if kind == "wkt":
        pts = ring(draw, draw(st.integers(0, 6)))
        body = ", ".join(f"{toml_value(x)} {toml_value(y)}" for x, y in pts)
        return f"POLYGON (({body}))", ".wkt"
    if kind == "geojson":
        outer = ring(draw, draw(st.integers(0, 6)))
        return json.dumps(
            {"type": draw(st.sampled_from(["Polygon", "Feature", "Point"])), "coordinates": [outer]}
        ), ".json"
    data = dict(ROOM)
    if kind == "json":
        data["outer"] = ring(draw, draw(st.integers(0, 7)))
    for _ in range(draw(st.integers(0, 2))):
        data[draw(st.sampled_from(["outer", "holes", "units", "name", "extra"]))] = draw(hostile_values())
    return json.dumps(data), ".json"


@pytest.mark.slow
@FUZZ
@given(case=environment_texts())
def test_environment_files_load_or_raise_invalid_environment(tmp_path_factory, case):
    text, suffix = case
    path = tmp_path_factory.getbasetemp() / f"env{suffix}"
    path.write_text(text, encoding="utf-8")
    try:
        env = Environment.from_file(path)
    except InvalidEnvironment as exc:
        assert str(exc).strip(), text
        return
    assert env.area > 0 and math.isfinite(env.area) and math.isfinite(env.diameter)


SPEC_KEYS = ["name", "engine", "seeds", "record_every", "set", "grid", "variants", "extra"]
OVERRIDE_KEYS = [
    "run.duration",
    "run.seed",
    "robots.radii_scale",
    "controller.kind",
    "robots.count",
    "environment",
    "controller.gain",
    "seed",
    "label",
    "run.nope",
    "robots.radii",
]


@st.composite
def spec_documents(draw):
    data = {"scenario": "s.toml", "engine": "kinematic"}
    for _ in range(draw(st.integers(1, 3))):
        key = draw(st.sampled_from(SPEC_KEYS))
        if key in ("set", "grid"):
            table = {
                draw(st.sampled_from(OVERRIDE_KEYS)): draw(hostile_values(1))
                for _ in range(draw(st.integers(1, 2)))
            }
            if key == "grid" and draw(st.booleans()):
                table = {k: v if isinstance(v, list) else [v] for k, v in table.items()}
            data[key] = table
        elif key == "variants":
            data[key] = draw(
                st.lists(
                    st.dictionaries(st.sampled_from(OVERRIDE_KEYS), hostile_values(1), max_size=2), max_size=2
                )
            )
        else:
            data[key] = draw(hostile_values(1))
    return data


@pytest.mark.slow
@FUZZ
@given(doc=spec_documents())
def test_sweep_specs_resolve_or_raise_sweep_error(room, doc):
    base = room / "s.toml"
    if not base.exists():
        base.write_text(toml_document(BASE))
    path = room / "spec.toml"
    try:
        spec = parse_spec(doc, source=path, base_dir=room)
        tasks = spec.tasks()[:50]
    except SweepError as exc:
        assert str(exc).strip()
        return
    assert len({t.key for t in tasks}) == len(tasks)
    assert spec.default_out.parent == Path("sweeps") and spec.default_out.name == safe_name(spec.name)


TOKENS = [
    "run",
    "sweep",
    "render",
    "compare",
    "list",
    "import",
    "crosscheck",
    "--out",
    "--seed",
    "--fps",
    "--size",
    "--duration",
    "--set",
    "--force",
    "--video",
    "--no-video",
    "--workers",
    "--quiet",
    "0",
    "-1",
    "3",
    "9" * 400,
    "1e400",
    "nan",
    "inf",
    "0x0",
    "640x360",
    "31x31",
    "robots.radii=[1, 1]",
    "run.duration=0.07",
    "=1",
    "name=../x",
    "run.rays=5",
    "controller.kind=nope",
    "SCEN",
    "OUTDIR",
    "",
    "-",
    "--",
    "--out=",
    "study1",
    "--seed=2",
]


@pytest.mark.slow
@FUZZ
@given(argv=st.lists(st.sampled_from(TOKENS), min_size=1, max_size=7))
def test_command_lines_exit_0_or_2_with_one_line(room, tmp_path_factory, monkeypatch, capsys, argv):
    scen = room / "scen.toml"
    if not scen.exists():
        scen.write_text(toml_document(BASE))
    out = tmp_path_factory.getbasetemp() / "cli-out"
    argv = [str(scen) if a == "SCEN" else str(out) if a == "OUTDIR" else a for a in argv]
    # everything but the simulation and the long-running commands: the run is checked, not simulated
    ran = []
    monkeypatch.setattr(
        runs,
        "run_scenario",
        lambda scenario, out, **kw: (
            ran.append(out)
            or {
                "interrupted": False,
                "timing": {},
                "final_coverage": 0.0,
                "max_coverage": 1.0,
                "warnings": [],
            }
        ),
    )
    if any(a in ("sweep", "render", "compare", "import", "crosscheck") for a in argv[:1]):
        argv = [*argv[:1], "--help-is-not-an-option"]
    monkeypatch.chdir(room)
    code = app.main(argv)
    err = capsys.readouterr().err
    assert code in (0, 2), (argv, code, err)
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("viscov: error: "), (argv, err)
    if ran and "--out" not in argv and not any(a.startswith("--out=") for a in argv):
        assert Path(ran[0]).parent == Path("runs"), ran  # the default folder is a child of runs/
