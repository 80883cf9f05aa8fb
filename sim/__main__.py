"""``python -m sim`` and the ``viscov`` console script; see :mod:`sim.cli`."""

import os
import signal
import sys

STOP = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))

if __name__ == "__main__":
    # Until the command line installs its own handlers, a stop signal during the imports exits quietly
    # with the documented code (128 + the signal) instead of a KeyboardInterrupt traceback.
    for _sig in STOP[:2]:
        signal.signal(_sig, lambda signum, frame: os._exit(128 + signum))

# after the handlers: importing the layers takes a second
from sim.cli import main  # noqa: E402

if __name__ == "__main__":
    code = main()
    # The exit code is settled: a late stop signal must not kill the interpreter while it shuts down
    # (shutdown resets Python-level handlers to the default action, which would exit with -signal).
    for _sig in STOP:
        if signal.getsignal(_sig) is not signal.SIG_IGN:
            signal.signal(_sig, signal.SIG_IGN)
    sys.exit(code)
