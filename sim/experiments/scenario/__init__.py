"""Scenario files: the schema (frozen dataclasses), the reader (TOML to a checked scenario) and the writer.

Examples
--------
>>> from sim.experiments.scenario import load_scenario, to_toml, with_overrides
>>> s = with_overrides(load_scenario("study5"), {"run.duration": 1.0})
>>> s.robots.n, s.run.duration, "duration = 1.0" in to_toml(s)
(2, 1.0, True)
"""

from sim.errors import ScenarioError
from sim.experiments.scenario.reader import (
    ASSETS,
    DEFAULT_SCENARIO,
    bundled_environments,
    bundled_scenarios,
    catalogue,
    load_scenario,
    parse_scenario,
    with_overrides,
)
from sim.experiments.scenario.schema import (
    AUTO,
    DENSITY_KINDS,
    RUN_UNTIL,
    ControllerSpec,
    DensitySpec,
    EventSpec,
    GaussianSpec,
    RobotsSpec,
    RunSpec,
    Scenario,
    VideoSpec,
    WorldSpec,
    law_defaults,
    parse_size,
)
from sim.experiments.scenario.writer import radius_value, to_dict, to_toml

__all__ = [
    "ASSETS",
    "AUTO",
    "DEFAULT_SCENARIO",
    "DENSITY_KINDS",
    "RUN_UNTIL",
    "ControllerSpec",
    "DensitySpec",
    "EventSpec",
    "GaussianSpec",
    "RobotsSpec",
    "RunSpec",
    "Scenario",
    "ScenarioError",
    "VideoSpec",
    "WorldSpec",
    "bundled_environments",
    "bundled_scenarios",
    "catalogue",
    "law_defaults",
    "load_scenario",
    "parse_scenario",
    "parse_size",
    "radius_value",
    "to_dict",
    "to_toml",
    "with_overrides",
]
