"""Writing a scenario: the resolved :class:`~sim.experiments.scenario.Scenario` as a TOML table and text.

Every default is written out, so a run directory's ``scenario.toml`` says
exactly what was simulated, and reading the text back gives an equal
:class:`~sim.experiments.scenario.Scenario`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import tomli_w

if TYPE_CHECKING:
    from sim.experiments.scenario.schema import Scenario

__all__ = ["radius_value", "to_dict", "to_toml"]


def radius_value(r: float):
    """A sensing radius as a scenario file holds it: the number, or ``"inf"`` for an unlimited sensor.

    Examples
    --------
    >>> radius_value(0.5), radius_value(float("inf"))
    (0.5, 'inf')
    """
    return "inf" if math.isinf(r) else r


def to_dict(scenario: Scenario, environment: str | None = None) -> dict:
    """The scenario as the TOML-shaped table of its file; ``environment`` replaces the (absolute) path.

    Examples
    --------
    >>> from sim.experiments.scenario import ASSETS, parse_scenario
    >>> small = ASSETS.parent / "tests" / "data" / "small.toml"
    >>> to_dict(parse_scenario(small), "env.json")["run"]["ctrl_dt"]
    0.05
    """
    controller = scenario.controller
    ctrl = {"kind": controller.kind, "gain": controller.gain, "max_speed": controller.max_speed}
    if controller.params:
        ctrl["params"] = dict(controller.params)
    density: dict = {"kind": scenario.density.kind}
    if scenario.density.components:
        density["components"] = [
            {"mean": list(c.mean), "sigma": c.sigma, "weight": c.weight} for c in scenario.density.components
        ]
    table = {
        "name": scenario.name,
        "description": scenario.description,
        "environment": environment if environment is not None else str(scenario.environment),
        "robots": {
            "positions": [list(p) for p in scenario.robots.positions],
            "radii": [radius_value(r) for r in scenario.robots.radii],
            "radii_scale": scenario.robots.radii_scale,
        },
        "controller": ctrl,
        "run": dataclasses.asdict(scenario.run),
        "density": density,
        "video": {
            "enabled": scenario.video.enabled,
            "fps": scenario.video.fps,
            "size": list(scenario.video.size),
            "speed": scenario.video.speed,
        },
        "world": scenario.world.table(),
    }
    if scenario.events:  # a scenario without events writes the file it always wrote
        table["events"] = [_event_table(e) for e in scenario.events]
    return table


def _event_table(e) -> dict:
    """One ``[[events]]`` entry; a fail has no position or radius."""
    entry = {"time": e.time, "robot": e.robot, "kind": e.kind}
    if e.position is not None:
        entry["position"] = list(e.position)
        entry["radius"] = radius_value(e.radius)
    return entry


def to_toml(scenario: Scenario, environment: str | None = None) -> str:
    """The resolved scenario as TOML text (through tomli-w), every default written out.

    ``environment`` is the path to write for the environment file (relative
    to where the TOML will live); by default the absolute path.  Parsing the
    result gives back an equal :class:`~sim.experiments.scenario.Scenario`.

    Examples
    --------
    >>> from sim.experiments.scenario import ASSETS, parse_scenario
    >>> small = ASSETS.parent / "tests" / "data" / "small.toml"
    >>> print(to_toml(parse_scenario(small), "env.json").splitlines()[2])
    environment = "env.json"
    """
    return tomli_w.dumps(to_dict(scenario, environment))
