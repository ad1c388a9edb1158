"""Argument types for the benchmarks' command lines: a bad value is a one-line argparse error;
and `run`, which turns Ctrl-C into a one-line message."""

from __future__ import annotations

import argparse
import math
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


def run(main) -> None:
    """Runs a benchmark's `main`; Ctrl-C ends it with one line (no partial table) and exit code 130."""
    try:
        main()
    except KeyboardInterrupt:
        print("interrupted: no table printed", file=sys.stderr)
        sys.exit(130)
