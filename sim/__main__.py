"""``python -m sim`` and the ``viscov`` console script; see :mod:`sim.cli`."""

import os
import signal
import sys

if __name__ == "__main__":
    # Until the command line installs its own handlers, a stop signal during the imports exits quietly
    # with the documented code (128 + the signal) instead of a KeyboardInterrupt traceback.
    for _sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(_sig, lambda signum, frame: os._exit(128 + signum))

# after the handlers: importing the layers takes a second
from sim.cli import main

if __name__ == "__main__":
    sys.exit(main())
