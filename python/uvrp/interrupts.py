"""Ctrl-C in the `uvrp` command, answered by one design so that no moment is left out:

- an interrupt that aborts leaves at once, with one line and exit code 130, from the signal
  handler itself (`abort`). It never becomes a KeyboardInterrupt raised wherever the main thread
  happens to be: raised inside an import, OR-Tools turns it into an `ImportError` and protobuf
  prints it as a traceback, and raised inside a file write it skips the write's clean-up;
- a file write is a section an abort waits for (`writing`): the write finishes (or fails and
  cleans up) and the abort follows, so a file is whole or absent and no temporary is left;
- `uvrp solve` lets the first Ctrl-C stop the search and keep its best plan (see `cli`); the
  next one aborts like any other.

Outside the command (the library used from Python) nothing here is installed: `writing` only
counts, and Ctrl-C raises KeyboardInterrupt as Python's default handler does.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager

_writing = 0
_pending = False
_owner: int | None = None
"""The command's own process: forked workers inherit the handler, and leave without a word."""


def abort() -> None:
    """Leaves now: exit 130 after one line. Only what the process has finished writing stays;
    solver threads still running native code (CP-SAT) cannot abort the exit this way. Worker
    processes (experiments, a local Dask cluster) are stopped first: a SIGINT sent to this
    process alone would otherwise leave them running as orphans."""
    if _owner is not None and os.getpid() != _owner:
        os._exit(130)  # a worker: the command says it once
    try:
        for child in multiprocessing.active_children():
            child.terminate()
    except Exception:  # noqa: BLE001 - the exit must happen whatever a child does
        pass
    try:
        sys.stdout.flush()
    except Exception:  # noqa: BLE001 - a broken pipe must not stop the exit
        pass
    say(b"uvrp: interrupted")
    os._exit(130)


def say(line: bytes) -> None:
    """One line on stderr in one write (a second Ctrl-C cannot cut it in half); on a terminal a
    new line first, since a progress bar may stand on the current one."""
    os.write(_stderr, (b"\n" if os.isatty(_stderr) else b"") + line + b"\n")


_stderr = 2
"""Where `say` writes: file descriptor 2, or a copy of it while 2 points elsewhere."""


@contextmanager
def stderr_moved(copy: int) -> Iterator[None]:
    """While file descriptor 2 is silenced (pybullet and PyFlyt write to it as they load),
    `say` writes to `copy`, a duplicate of the real one, so an abort still says why."""
    global _stderr
    before, _stderr = _stderr, copy
    try:
        yield
    finally:
        _stderr = before


def abort_when_safe() -> None:
    """`abort`, or once the file being written is whole."""
    global _pending
    if _writing:
        _pending = True
    else:
        abort()


def on_sigint(signum: int, frame: object) -> None:
    abort_when_safe()


def install() -> None:
    global _owner
    _owner = os.getpid()
    signal.signal(signal.SIGINT, on_sigint)


@contextmanager
def writing() -> Iterator[None]:
    """A file write that an abort waits for."""
    global _writing
    _writing += 1
    try:
        yield
    finally:
        _writing -= 1
        if not _writing and _pending:
            abort()
