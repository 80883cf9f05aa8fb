"""The documentation site: ``mkdocs build --strict`` passes, and the concept figures are what docs/figures.py draws."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent


def _nav_pages(nav) -> list[str]:
    out = []
    for item in nav:
        for value in item.values():
            out += _nav_pages(value) if isinstance(value, list) else [value]
    return out


def test_every_page_of_the_nav_exists_and_the_readme_links_the_site():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    pages = _nav_pages(config["nav"])
    assert {"index.md", "quickstart.md", "concepts.md", "scenario.md", "api/geometry.md"} <= set(pages)
    assert all((ROOT / "docs" / p).is_file() for p in pages)
    assert "mkdocs build --strict" in (ROOT / "README.md").read_text()


@pytest.mark.slow
def test_mkdocs_build_strict_passes(tmp_path):
    """Broken links, missing pages or API references, and griffe's docstring warnings all fail --strict."""
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    for page in ("index.html", "concepts/index.html", "api/geometry/index.html", "scenario/index.html"):
        assert (tmp_path / "site" / page).is_file()
    api = (tmp_path / "site" / "api" / "geometry" / "index.html").read_text()
    assert 'id="sim.geometry.visibility_disc"' in api  # the reference documents the exported names
    for figure in ("visibility_polygon", "visibility_disc", "power_diagram", "law"):
        assert (tmp_path / "site" / "figures" / f"{figure}.png").is_file()


@pytest.mark.slow
def test_the_committed_figures_are_what_the_script_draws(tmp_path):
    import matplotlib.image as mpimg

    spec = importlib.util.spec_from_file_location("docs_figures", ROOT / "docs" / "figures.py")
    figures = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(figures)
    drawn = figures.draw(tmp_path)
    assert [p.name for p in drawn] == list(figures.NAMES)
    for path in drawn:
        new, old = mpimg.imread(path), mpimg.imread(ROOT / "docs" / "figures" / path.name)
        assert new.shape == old.shape, f"{path.name}: regenerate with python docs/figures.py"
        # the same figure; another FreeType may shade the glyphs' edges differently
        same = np.abs(new - old).max(axis=-1) <= 8 / 255
        assert same.mean() >= 0.98, f"{path.name} is stale: regenerate with python docs/figures.py"
        assert (new[..., :3].std(axis=(0, 1)) > 0.05).any()  # not blank
        assert path.stat().st_size < 100_000  # small enough to commit
