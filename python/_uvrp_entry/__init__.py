"""The `uvrp` command's very first lines. They live outside the `uvrp` package so that they run
before `import uvrp` (numpy and the engine, 0.15-0.25 s): a Ctrl-C in that time would otherwise
print a traceback, or an ImportError from numpy when it lands inside numpy's import. From here
on Ctrl-C gives one line and exit code 130 (then `uvrp.interrupts` takes over)."""

import os
import signal


def _interrupted(signum, frame):  # noqa: ANN001
    os.write(2, b"\nuvrp: interrupted\n" if os.isatty(2) else b"uvrp: interrupted\n")
    os._exit(130)  # nothing has been written yet


def main() -> int:
    signal.signal(signal.SIGINT, _interrupted)
    from uvrp._entry import main as run

    return run()
