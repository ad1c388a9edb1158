"""The `uvrp` command's first lines: Ctrl-C is answered cleanly (exit 130, one line) from here
on, through the command's own imports, then the command runs (`uvrp.cli.main`). Only the
package's own import (`import uvrp`, about 0.15 s) comes before this."""

import os
import signal
import sys


def _interrupted(signum, frame):  # noqa: ANN001
    os.write(2, b"\nuvrp: interrupted\n")
    os._exit(130)  # nothing has been written: output files are written whole or not at all


def main() -> int:
    signal.signal(signal.SIGINT, _interrupted)
    from .cli import main as run

    return run()


if __name__ == "__main__":
    sys.exit(main())
