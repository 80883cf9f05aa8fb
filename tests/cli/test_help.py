"""The help of the commands that read files states the units and points to the reference in docs/."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from sim.cli import main

DOCS = Path(__file__).resolve().parents[2] / "docs"


@pytest.mark.parametrize(
    ("command", "reference"),
    [("run", "scenario.md"), ("sweep", "sweep.md"), ("crosscheck", "environment.md")],
)
def test_help_states_the_units_and_the_reference(command, reference, capsys):
    assert main([command, "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())  # argparse wraps lines
    assert "environment's own unit" in out and "times in seconds" in out
    assert f"docs/{reference}" in out
    assert (DOCS / reference).is_file()


def test_every_option_with_a_value_names_what_it_takes(capsys):
    """No option shows argparse's placeholder (its own name in capitals): each says DIR, N, SECONDS..."""
    for command in ("run", "sweep", "reproduce"):
        assert main([command, "--help"]) == 0
        usage = capsys.readouterr().out.split("\n\n")[0]
        assert not re.search(r"--(out|seed|fps|size|duration) (OUT|SEED|FPS|SIZE|DURATION)\b", usage), usage
