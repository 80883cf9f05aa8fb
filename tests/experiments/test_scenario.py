"""Scenario files: parsing, defaults, every rejection, resolved copies (written and read back), overrides."""

from __future__ import annotations

import dataclasses
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import controllers
from sim.experiments import scenario as scen
from sim.experiments.scenario import (
    ScenarioError,
    WorldSpec,
    load_scenario,
    parse_scenario,
    parse_size,
    reader,
    to_toml,
    with_overrides,
)
from sim.io import loads_toml

DATA = Path(__file__).parents[1] / "data"

SQUARE = '{"name": "sq", "outer": [[0, 0], [1, 0], [1, 1], [0, 1]]}'

MINIMAL = """
name = "my-room"
environment = "../environments/my-room.json"   # relative to this file
[robots]
positions = [[0.5, 0.5], [0.8, 0.7]]
radii = [0.4, "inf"]
[controller]
kind = "visibility-power"
[run]
duration = 20.0
"""


@pytest.fixture
def tree(tmp_path):
    """An assets-like tree: scenarios/ next to environments/, holding the minimal form of a scenario."""
    (tmp_path / "environments").mkdir()
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "environments" / "my-room.json").write_text(SQUARE)
    return tmp_path


def write(tree, text, name="s.toml") -> Path:
    p = tree / "scenarios" / name
    p.write_text(textwrap.dedent(text))
    return p


def test_minimal_form_and_defaults(tree, monkeypatch):
    path = write(tree, MINIMAL)
    monkeypatch.chdir(tree.parent)  # the environment path is relative to the file, not to the cwd
    s = parse_scenario(path)
    assert s.name == "my-room"
    assert s.environment == (tree / "environments" / "my-room.json").resolve()
    assert s.env.area == 1.0
    assert s.robots.positions == ((0.5, 0.5), (0.8, 0.7))
    assert s.robots.radii[0] == 0.4 and math.isinf(s.robots.radii[1])
    # the documented defaults
    assert (s.run.sim_dt, s.run.ctrl_dt, s.run.seed, s.run.sensing, s.run.rays) == (
        0.005,
        0.05,
        0,
        "analytic",
        360,
    )
    # no default carries a length or a speed: gain in 1/s, no speed cap
    assert (s.controller.gain, s.controller.max_speed, dict(s.controller.params)) == (1.0, math.inf, {})
    assert s.world == WorldSpec() and s.world.contact == "point" and s.world.friction == 0.0
    assert s.world.body_radius is None  # "auto": fitted to the map and the starts
    assert s.density.kind == "uniform" and s.density.make(s.env) is None
    assert (s.video.enabled, s.video.fps, s.video.size, s.video.speed) == (True, 30, (1280, 720), 1.0)
    assert s.robots.radii_scale == 1.0


def test_defaults_match_the_controller_defaults(tree):
    """The scenario's gain / speed-limit defaults are the control law's own (no silent disagreement)."""
    from controllers.visibility_power import VisibilityPowerController

    s = parse_scenario(write(tree, MINIMAL))
    c = s.controller.make()
    assert isinstance(c, VisibilityPowerController)
    d = VisibilityPowerController()
    assert (c.gain, c.max_speed) == (d.gain, d.max_speed)


@pytest.mark.parametrize("kind", sorted(controllers.KINDS))
def test_every_law_gives_its_own_gain_and_speed_defaults(tree, kind):
    """A file without gain / max_speed gets the values the law itself is built with when not given them."""
    s = parse_scenario(
        write(tree, MINIMAL.replace('"visibility-power"', f'"{kind}"')), check_controller=False
    )
    cls = controllers.controller_class(kind)
    takes_env = any(f.name == "env" for f in dataclasses.fields(cls))
    law = cls(env=s.env) if takes_env else cls()
    assert (s.controller.gain, s.controller.max_speed) == (law.gain, law.max_speed)


def test_everything_explicit(tree):
    text = (
        MINIMAL.replace('kind = "visibility-power"', 'kind = "visibility-power"\ngain = 2.0\nmax_speed = 0.3')
        + """
sim_dt = 0.002
ctrl_dt = 0.1
seed = 7
sensing = "rays"
rays = 90
[density]
kind = "gaussian-mixture"
[[density.components]]
mean = [0.3, 0.3]
sigma = 0.1
[[density.components]]
mean = [0.7, 0.6]
sigma = 0.2
weight = 2.0
[video]
enabled = false
fps = 24
size = [640, 360]
speed = 2.5
"""
    )
    s = parse_scenario(write(tree, text))
    assert (s.controller.gain, s.controller.max_speed) == (2.0, 0.3)
    assert (s.run.sim_dt, s.run.ctrl_dt, s.run.seed, s.run.sensing, s.run.rays) == (0.002, 0.1, 7, "rays", 90)
    assert [c.weight for c in s.density.components] == [1.0, 2.0]
    phi = s.density.make(s.env)
    assert phi(0.3, 0.3) > phi(0.95, 0.05)
    assert (s.video.enabled, s.video.fps, s.video.size, s.video.speed) == (False, 24, (640, 360), 2.5)


def test_resolved_copy_round_trips(tree):
    s = parse_scenario(write(tree, MINIMAL))
    text = to_toml(s)
    # every default is written out, read back by the standard TOML parser (not by our reader)
    table = loads_toml(text)
    assert table["run"] == {
        "duration": 20.0,
        "sim_dt": 0.005,
        "ctrl_dt": 0.05,
        "seed": 0,
        "sensing": "analytic",
        "rays": 360,
        "until": "duration",
        "converged_speed": 0.001,
        "converged_hold": 10.0,
    }
    assert table["controller"] == {"kind": "visibility-power", "gain": 1.0, "max_speed": math.inf}
    assert table["world"] == {
        "body_radius": "auto",
        "contact": "point",
        "friction": 0.0,
        "wall_height": "auto",
        "wall_thickness": "auto",
        "contact_timeconst": "auto",
        "contact_dampratio": 1.0,
        "contact_width": "auto",
    }
    assert table["robots"]["radii"] == [0.4, "inf"] and table["robots"]["radii_scale"] == 1.0
    assert table["video"] == {"enabled": True, "fps": 30, "size": [1280, 720], "speed": 1.0}
    assert table["density"] == {"kind": "uniform"}
    again = parse_scenario(write(tree, text, "resolved.toml"))
    assert again == s


def test_resolved_copy_with_relative_environment(tree):
    s = parse_scenario(write(tree, MINIMAL))
    run_dir = tree / "run"
    run_dir.mkdir()
    (run_dir / "environment.json").write_text(SQUARE)
    (run_dir / "scenario.toml").write_text(to_toml(s, environment="environment.json"))
    again = parse_scenario(run_dir / "scenario.toml")
    assert again.environment == (run_dir / "environment.json").resolve()
    assert again.robots == s.robots and again.run == s.run and again.video == s.video


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    radii=st.lists(st.one_of(st.floats(0.01, 5.0), st.just(math.inf)), min_size=1, max_size=5),
    scale=st.floats(0.1, 2.0),
    duration=st.floats(0.05, 100.0),
    name=st.text(
        st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), min_size=1, max_size=12
    ).filter(str.strip),
)
def test_round_trip_property(tree, radii, scale, duration, name):
    positions = [[0.1 + 0.15 * i, 0.2 + 0.1 * i] for i in range(len(radii))]
    base = parse_scenario(write(tree, MINIMAL))
    s = with_overrides(
        base,
        {
            "name": name,
            "robots.positions": positions,
            "robots.radii": ["inf" if math.isinf(r) else r for r in radii],
            "robots.radii_scale": scale,
            "run.duration": duration,
        },
        check_controller=False,
    )
    again = parse_scenario(write(tree, to_toml(s), "rt.toml"), check_controller=False)
    assert again == s
    np.testing.assert_array_equal(again.robots.effective_radii, s.robots.effective_radii)


def test_radii_scale_leaves_unlimited_sensors_alone(tree):
    s = with_overrides(parse_scenario(write(tree, MINIMAL)), {"robots.radii_scale": 0.7})
    r = s.robots.effective_radii
    assert r[0] == pytest.approx(0.28, rel=0, abs=1e-15) and math.isinf(r[1])


def test_overrides_are_checked_like_files(tree):
    s = parse_scenario(write(tree, MINIMAL))
    assert with_overrides(s, {"run.duration": 5, "controller.params.unlimited": True}).run.duration == 5.0
    with pytest.raises(ScenarioError, match=r"override 'run.durtion': unknown key"):
        with_overrides(s, {"run.durtion": 5})
    with pytest.raises(ScenarioError, match=r"key 'run.duration': must be a number, got string 'long'"):
        with_overrides(s, {"run.duration": "long"})
    with pytest.raises(ScenarioError, match=r"override 'name.x': 'name' is not a table"):
        with_overrides(s, {"name.x": 1})
    with pytest.raises(ScenarioError, match=r"controller.*unknown parameter 'bogus'"):
        with_overrides(s, {"controller.params.bogus": 1})


def test_bare_name_resolves_to_bundled_scenario(tmp_path, monkeypatch):
    assets = tmp_path / "assets"
    (assets / "scenarios").mkdir(parents=True)
    (assets / "environments").mkdir()
    (assets / "environments" / "my-room.json").write_text(SQUARE)
    (assets / "scenarios" / "demo.toml").write_text(MINIMAL)
    monkeypatch.setattr(reader, "ASSETS", assets)
    monkeypatch.chdir(tmp_path)
    assert load_scenario("demo").name == "my-room"
    assert [p.stem for p in scen.bundled_scenarios()] == ["demo"]
    with pytest.raises(
        ScenarioError, match=r"nope: no such scenario file, and no bundled scenario .*bundled: demo"
    ):
        load_scenario("nope")
    with pytest.raises(ScenarioError, match=r"missing\.toml: cannot read scenario file"):
        load_scenario("missing.toml")


def test_bundled_study1_is_the_default():
    path = scen.ASSETS / "scenarios" / f"{scen.DEFAULT_SCENARIO}.toml"
    if not path.exists():
        pytest.skip(f"{path} is not bundled yet (another issue's deliverable)")
    s = load_scenario(scen.DEFAULT_SCENARIO)
    assert s.robots.n == 30  # Section 4, study 1: n = 30 nodes


def test_paths_are_relative_to_the_scenario_file(tree, monkeypatch):
    path = write(tree, MINIMAL)
    monkeypatch.chdir(tree / "environments")
    assert parse_scenario(Path("..") / "scenarios" / path.name).env.name == "sq"


# -- rejections: each names the file and the key -----------------------------------------------------

BAD = [
    (
        "unknown top-level key",
        ('name = "my-room"', 'name = "my-room"\ncolour = "red"'),
        "colour",
        "unknown key",
    ),
    (
        "typo in a table",
        ("[run]\nduration", "[run]\ndurtion = 3\nduration"),
        "run.durtion",
        "did you mean 'duration'",
    ),
    ("missing name", ('name = "my-room"', ""), "name", "missing key"),
    (
        "missing environment",
        ('environment = "../environments/my-room.json"', ""),
        "environment",
        "missing key",
    ),
    ("missing positions", ("positions = [[0.5, 0.5], [0.8, 0.7]]", ""), "robots.positions", "missing key"),
    ("missing controller kind", ('kind = "visibility-power"', ""), "controller.kind", "missing key"),
    ("missing run table", ("[run]\nduration = 20.0", ""), "run", "missing key"),
    ("missing duration", ("duration = 20.0", ""), "run.duration", "missing key"),
    ("duration as string", ("duration = 20.0", 'duration = "20"'), "run.duration", "must be a number"),
    ("negative duration", ("duration = 20.0", "duration = -1.0"), "run.duration", "must be positive"),
    (
        "boolean radius",
        ('radii = [0.4, "inf"]', "radii = [true, 0.4]"),
        "robots.radii[0]",
        "positive number or",
    ),
    ("zero radius", ('radii = [0.4, "inf"]', "radii = [0.4, 0]"), "robots.radii[1]", "positive number or"),
    (
        "string radius",
        ('radii = [0.4, "inf"]', 'radii = [0.4, "big"]'),
        "robots.radii[1]",
        "positive number or",
    ),
    ("radii count", ('radii = [0.4, "inf"]', "radii = [0.4]"), "robots.radii", "has 1 entries but"),
    ("position not a pair", ("[0.8, 0.7]]", "[0.8, 0.7, 0.1]]"), "robots.positions[1]", "[x, y] pair"),
    ("position outside A", ("[0.8, 0.7]]", "[1.8, 0.7]]"), "robots.positions[1]", "outside the environment"),
    ("coincident robots", ("[0.8, 0.7]]", "[0.5, 0.5]]"), "robots.positions[1]", "same point"),
    ("robots is not a table", ("[robots]\n", "robots = 3\n[robots2]\n"), "robots", "must be a table"),
    ("environment missing", ("my-room.json", "no-room.json"), "environment", "no such file"),
    ("unknown controller", ('kind = "visibility-power"', 'kind = "teleport"'), "controller", "teleport"),
    (
        "ctrl_dt not a multiple",
        ("duration = 20.0", "duration = 20.0\nctrl_dt = 0.0123"),
        "run.ctrl_dt",
        "multiple",
    ),
    (
        "sensing mode",
        ("duration = 20.0", 'duration = 20.0\nsensing = "sonar"'),
        "run.sensing",
        "must be one of",
    ),
    ("seed negative", ("duration = 20.0", "duration = 20.0\nseed = -3"), "run.seed", "at least 0"),
    ("seed float", ("duration = 20.0", "duration = 20.0\nseed = 1.5"), "run.seed", "must be an integer"),
    (
        "odd video size",
        ("duration = 20.0", "duration = 20.0\n[video]\nsize = [641, 360]"),
        "video.size",
        "even",
    ),
    ("fps zero", ("duration = 20.0", "duration = 20.0\n[video]\nfps = 0"), "video.fps", "at least 1"),
    (
        "video enabled",
        ("duration = 20.0", 'duration = 20.0\n[video]\nenabled = "yes"'),
        "video.enabled",
        "true or",
    ),
    (
        "mixture without components",
        ("duration = 20.0", 'duration = 20.0\n[density]\nkind = "gaussian-mixture"'),
        "density.components",
        "at least one component",
    ),
    (
        "component without sigma",
        (
            "duration = 20.0",
            "duration = 20.0\n[density]\nkind = 'gaussian-mixture'\n"
            "[[density.components]]\nmean = [0.5, 0.5]",
        ),
        "density.components[0].sigma",
        "missing key",
    ),
    ("invalid TOML", ("duration = 20.0", "duration = = 20.0"), None, "not valid TOML"),
]


@pytest.mark.parametrize("label, edit, key, fragment", BAD, ids=[b[0] for b in BAD])
def test_bad_scenarios_name_file_and_key(tree, label, edit, key, fragment):
    old, new = edit
    assert old in MINIMAL, f"test edit {label!r} does not apply"
    path = write(tree, MINIMAL.replace(old, new, 1), "bad.toml")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(path)
    msg = str(info.value)
    assert str(path.resolve()) in msg or str(path) in msg, msg
    if key is not None:
        assert f"'{key}'" in msg, msg
    assert fragment in msg, msg
    assert "\n" not in msg


def test_invalid_environment_names_the_environment_file(tree):
    (tree / "environments" / "my-room.json").write_text('{"outer": [[0, 0], [1, 1], [1, 0], [0, 1]]}')
    with pytest.raises(
        ScenarioError, match=r"s\.toml: key 'environment': .*my-room\.json.*self-intersection"
    ):
        parse_scenario(write(tree, MINIMAL))


def test_bad_controller_parameter_is_named(tree):
    text = MINIMAL.replace(
        'kind = "visibility-power"', 'kind = "visibility-power"\n[controller.params]\ngian = 2'
    )
    with pytest.raises(ScenarioError, match=r"bad\.toml: key 'controller': .*unknown parameter 'gian'"):
        parse_scenario(write(tree, text, "bad.toml"))


def test_parse_size():
    assert parse_size("1920x1080") == (1920, 1080)
    assert parse_size([320, 240]) == (320, 240)
    for bad in ("1280", "axb", [1280], [1280, 720.0], [8, 8], "5000x720", [True, 720]):
        with pytest.raises(ValueError):
            parse_size(bad)


def test_small_test_scenario_is_valid():
    s = parse_scenario(DATA / "small.toml")
    assert s.robots.n == 3 and s.env.name == "small-room" and s.video.size == (320, 240)
