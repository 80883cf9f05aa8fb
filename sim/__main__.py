"""``python -m sim`` and the ``viscov`` console script.

MUJOCO_GL has to be chosen before anything imports mujoco, so it is set here,
first, before the command line module (and through it the simulator) loads.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import sys


def main(argv=None) -> int:
    """Entry point of the ``viscov`` console script; see :mod:`sim.cli`."""
    from sim.cli import main as cli_main

    return cli_main(argv)


if __name__ == "__main__":
    sys.exit(main())
