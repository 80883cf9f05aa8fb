"""The paper's law driven through PettingZoo (examples/pettingzoo_law.py) reproduces ``python -m sim run``.

The comparison is bit for bit: the action is the law's velocity divided by a
power of two, which the environment multiplies back exactly, and an
environment step is one ``World.step`` with that velocity held.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from examples.pettingzoo_law import drive, reference
from sim.experiments import load_scenario, with_overrides
from sim.experiments.scenario import ASSETS
from sim.world import Recording

ROOT = ASSETS.parent
SMALL = ROOT / "tests" / "data" / "small.toml"


def _assert_same_run(got: Recording, want: Recording):
    assert np.array_equal(got.times, want.times)
    assert np.array_equal(got.positions, want.positions)
    assert np.array_equal(got.coverage, want.coverage)
    assert np.array_equal(got.cell_areas, want.cell_areas)
    assert got.neighbours == want.neighbours


@pytest.mark.slow
def test_the_example_reproduces_the_command_line_run(tmp_path):
    def run(*args):
        subprocess.run([sys.executable, "-m", *args], cwd=ROOT, check=True, capture_output=True, timeout=600)

    run("sim", "run", str(SMALL), "--out", str(tmp_path / "cli"), "--no-video")
    run("examples.pettingzoo_law", str(SMALL), "--out", str(tmp_path / "law.npz"))
    env = load_scenario(SMALL).env
    cli = Recording.load(tmp_path / "cli" / "trajectory.npz", env)
    law = Recording.load(tmp_path / "law.npz", env)
    assert len(cli.times) == 21
    _assert_same_run(law, cli)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name, overrides",
    [
        ("study1", {"run.duration": 3.0}),
        ("study5", {"run.duration": 3.0}),
        (str(SMALL), {"run.sensing": "rays", "run.rays": 90}),
    ],
)
def test_the_law_through_pettingzoo_is_world_run(name, overrides):
    s = with_overrides(load_scenario(name), overrides)
    rec, rewards = drive(s)
    _assert_same_run(rec, reference(s))
    assert rec.coverage[-1] > rec.coverage[0]  # the law did cover more
    # the rewards of the run add up to its gain in H (exact areas; 1e-12 for the rounding of 60 steps)
    assert abs(rewards.sum() - (rec.coverage[-1] - rec.coverage[0])) < 1e-12
