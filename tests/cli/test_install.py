"""Installs that work from anywhere: the packaging ships every package and the bundled assets.

.ci/run builds the wheel and runs it in a fresh virtual environment; these tests check the
packaging configuration against the source tree, and the installed layout (the assets as
``sim/assets``) without building anything.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sim.experiments.scenario import ASSETS
from sim.io import read_toml

ROOT = Path(__file__).resolve().parents[2]


def _setuptools() -> dict:
    return read_toml(ROOT / "pyproject.toml", ValueError, "pyproject")["tool"]["setuptools"]


def test_the_package_list_names_every_package_and_asset_folder():
    config = _setuptools()
    code = {
        ".".join(p.parent.relative_to(ROOT).parts)
        for top in ("sim", "controllers")
        for p in (ROOT / top).rglob("__init__.py")
    }
    data = {"sim.assets"} | {
        "sim.assets." + ".".join(d.relative_to(ROOT / "assets").parts)
        for d in (ROOT / "assets").rglob("*")
        if d.is_dir() and d.name != "__pycache__"
    }
    assert set(config["packages"]) == code | data
    assert config["package-dir"] == {"sim.assets": "assets"}  # assets/ stays at the top level
    assert config["package-data"]["sim.assets"] == ["**/*"]


def test_a_checkout_uses_its_top_level_assets():
    assert ASSETS == ROOT / "assets"
    assert sorted(p.name for p in (ASSETS / "scenarios").glob("*.toml"))


@pytest.mark.slow
def test_the_installed_layout_finds_its_assets_from_any_directory(tmp_path):
    """sim/ with assets/ as sim/assets (what the wheel holds), run from an unrelated directory."""
    site = tmp_path / "site"
    shutil.copytree(ROOT / "sim", site / "sim", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "controllers", site / "controllers", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "assets", site / "sim" / "assets")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site), "MUJOCO_GL": "egl"}
    listing = subprocess.run(
        [sys.executable, "-m", "sim", "list"], cwd=elsewhere, env=env, capture_output=True, text=True
    )
    assert listing.returncode == 0, listing.stderr
    n = len(list((ROOT / "assets" / "scenarios").glob("*.toml")))
    assert listing.stdout.startswith(f"scenarios ({n}):"), listing.stdout
    where = subprocess.run(
        [sys.executable, "-c", "from sim.experiments.scenario import ASSETS; print(ASSETS)"],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
    )
    assert Path(where.stdout.strip()) == site / "sim" / "assets"
