"""Argument types for the benchmarks' command lines: a bad value is a one-line argparse error;
`run`, which turns Ctrl-C and uvrp's own errors into one line; and `command`, the line each
benchmark prints so that its figures can be reproduced."""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys


def size(text: str) -> tuple[int, int]:
    """`n,m`: at least one drone and one mission."""
    try:
        n, m = (int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected n,m (two integers), got {text!r}") from None
    if not (1 <= n <= 1000 and 1 <= m <= 100_000):
        raise argparse.ArgumentTypeError(f"expected 1 <= n <= 1000 and 1 <= m <= 100000, got {text!r}")
    return n, m


def _parsed(text: str, convert, ok, kind: str, allowed: str):
    """`convert(text)` if it parses and passes `ok`; else an error naming `kind` or `allowed`."""
    try:
        x = convert(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {kind}, got {text!r}") from None
    if not ok(x):
        raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}")
    return x


def fraction(text: str) -> float:
    """A number in [0, 1] (mu)."""
    return _parsed(text, float, lambda x: 0.0 <= x <= 1.0, "a number in [0, 1]", "a number in [0, 1]")


def seconds(text: str) -> float:
    """A positive, finite number of seconds, at most a day."""
    return _parsed(text, float, lambda x: math.isfinite(x) and 0.0 < x <= 86_400.0, "seconds", "seconds in (0, 86400]")


def count(text: str) -> int:
    """A positive integer, at most 10,000."""
    return _parsed(text, int, lambda x: 1 <= x <= 10_000, "a positive integer", "an integer in [1, 10000]")


def count_or_none(text: str) -> int:
    """A non-negative integer, at most 10,000 (0: skip that part)."""
    return _parsed(text, int, lambda x: 0 <= x <= 10_000, "a whole number", "an integer in [0, 10000]")


def seed(text: str) -> int:
    """A seed: an integer in [0, 2**32)."""
    return _parsed(text, int, lambda x: 0 <= x < 2**32, "a whole number", "an integer in [0, 4294967295]")


def pause(text: str) -> float:
    """A finite number of seconds in [0, 86400] (0 allowed: no pause)."""
    return _parsed(text, float, lambda x: math.isfinite(x) and 0.0 <= x <= 86_400.0, "seconds", "seconds in [0, 86400]")


def json_object(text: str) -> dict:
    """A JSON object, e.g. '{"strings": false}'."""
    try:
        x = json.loads(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}") from None
    if not isinstance(x, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return x


def command() -> str:
    """The line that reproduces this run, quoted so that it can be pasted back."""
    return "command: " + shlex.join([sys.executable, *sys.argv])


def run(main) -> None:
    """Runs a benchmark's `main`. Ctrl-C ends it with one line (no partial table) and exit code
    130; an error of uvrp's own (a value its API refuses, a failed job) with one line and 1."""
    from uvrp.errors import UvrpError

    try:
        main()
        sys.stdout.flush()  # here, where a reader that left is answered, not at exit
    except KeyboardInterrupt:
        print("interrupted: no table printed", file=sys.stderr)
        sys.exit(130)
    except UvrpError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
    except BrokenPipeError:
        # The reader left (`| head`): no traceback, and none again when Python flushes stdout.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(141)
