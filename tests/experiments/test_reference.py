"""docs/: the file references are what the schema generates, and they list what the readers accept."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest

import controllers
from sim.errors import InvalidEnvironment, SweepError
from sim.experiments.reference import ENVIRONMENT_KEYS, REFERENCES, SWEEP_KEYS, environment_reference
from sim.experiments.scenario import ASSETS, load_scenario, schema, to_dict
from sim.experiments.sweep import parse_spec
from sim.geometry import Environment

DOCS = Path(__file__).resolve().parents[2] / "docs"


@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_the_committed_reference_is_what_the_schema_generates(name):
    committed = (DOCS / name).read_text()
    assert committed == REFERENCES[name]() + "\n", f"docs/{name} is stale: run python docs/generate.py"


def _documented(text: str) -> set[str]:
    return set(re.findall(r"^\| `([a-z_]+)` \|", text, flags=re.M))


def test_every_key_a_scenario_file_holds_is_documented():
    text = (DOCS / "scenario.md").read_text()
    table = to_dict(load_scenario("study3"))
    keys = set()
    for k, v in table.items():
        keys |= set(v) if isinstance(v, dict) else {k}  # a table's keys, or a top-level key
    keys |= {"kind", "gain", "max_speed", "params", "mean", "sigma", "weight", "components"}
    missing = keys - _documented(text)
    assert not missing, missing
    for table_name in ("robots", "controller", "run", "world", "density", "video"):
        assert f"## `[{table_name}]`" in text


@pytest.mark.parametrize("kind", sorted(controllers.KINDS))
def test_every_law_parameter_is_documented_with_its_default(kind):
    text = (DOCS / "scenario.md").read_text()
    section = text.split(f'### `kind = "{kind}"`', 1)[1].split("\n### ", 1)[0].split("\n## ", 1)[0]
    cls = controllers.KINDS[kind]
    for f in dataclasses.fields(cls):
        if not f.init or f.name in (*schema.SHARED_LAW_PARAMETERS, "env"):
            continue
        row = re.search(rf"^\| `{f.name}` \| ([^|]+) \| (.+) \|$", section, flags=re.M)
        assert row, f"{kind}: {f.name} undocumented"
        assert row.group(2).strip(), f"{kind}: {f.name} has no description"


def test_environment_keys_are_the_ones_the_reader_accepts(tmp_path):
    documented = _documented(environment_reference())
    assert documented <= set(ENVIRONMENT_KEYS)
    values = {
        "name": "room",
        "outer": [[0, 0], [4, 0], [4, 3], [0, 3]],
        "holes": [[[1, 1], [2, 1], [2, 2]]],
        "description": "d",
        "source": "s",
        "units": "m",
    }
    path = tmp_path / "env.json"
    path.write_text(json.dumps({k: values[k] for k in documented}))
    assert Environment.from_file(path).name == "room"  # every documented key is accepted
    for key in set(values) - documented:  # a key the docs leave out is one the reader refuses
        path.write_text(json.dumps({"outer": values["outer"], key: values[key]}))
        with pytest.raises(InvalidEnvironment, match="unknown key"):
            Environment.from_file(path)
    path.write_text(json.dumps({"outer": values["outer"], "colour": "red"}))
    with pytest.raises(InvalidEnvironment, match="unknown key"):
        Environment.from_file(path)


def test_sweep_keys_are_the_ones_the_reader_accepts():
    with pytest.raises(SweepError, match=r"known keys: ([a-z_, ]+)\)") as info:
        parse_spec({"scenario": str(ASSETS / "scenarios" / "study5.toml"), "colour": 1})
    known = re.search(r"known keys: ([a-z_, ]+)\)", str(info.value)).group(1).split(", ")
    assert set(known) == set(SWEEP_KEYS) == _documented((DOCS / "sweep.md").read_text())
