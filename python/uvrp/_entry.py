"""The `uvrp` command's first lines: Ctrl-C is answered cleanly (exit 130, one line; see
`interrupts`) from here on, through the command's own imports, then the command runs
(`uvrp.cli.main`). The package's own import (`import uvrp`, about 0.15 s) comes before this,
under the plain handler of `_uvrp_entry`, the command's entry point. Once the command has returned, Ctrl-C is ignored: its output is complete, and the
interpreter's shutdown, which puts back the default handler of any signal Python handles,
would otherwise be killed by it without a word (exit -2). An ignored signal stays ignored."""

import signal
import sys

from . import interrupts


def main() -> int:
    interrupts.install()
    # Worker processes an interrupt ends leave semaphores that multiprocessing's resource
    # tracker (a process of its own, started with this interpreter's -W options) cleans up, and
    # warns about on stderr after the command's one line: not a warning meant for a user.
    sys.warnoptions.append("ignore::UserWarning:multiprocessing.resource_tracker")
    from .cli import main as run

    code = run()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return code


if __name__ == "__main__":
    sys.exit(main())
