"""Regenerate the file references in this folder from the schema: ``python docs/generate.py``.

``scenario.md``, ``environment.md`` and ``sweep.md`` are written by
``sim.experiments.reference``; ``tests/experiments/test_reference.py`` fails
when they differ from what this script writes.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # the checkout's sim, not an installed one

from sim.experiments.reference import write_references  # noqa: E402

if __name__ == "__main__":
    for path in write_references(HERE):
        print(path)
