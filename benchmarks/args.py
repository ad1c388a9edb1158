"""Argument types for the benchmarks' command lines: a bad value is a one-line argparse error."""

from __future__ import annotations

import argparse
import math


def size(text: str) -> tuple[int, int]:
    """`n,m`: at least one drone and one mission."""
    try:
        n, m = (int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected n,m (two integers), got {text!r}") from None
    if not (1 <= n <= 1000 and 1 <= m <= 100_000):
        raise argparse.ArgumentTypeError(f"expected 1 <= n <= 1000 and 1 <= m <= 100000, got {text!r}")
    return n, m


def fraction(text: str) -> float:
    """A number in [0, 1] (mu)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}") from None
    if not 0.0 <= x <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}")
    return x


def seconds(text: str) -> float:
    """A positive, finite number of seconds, at most a day."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not (math.isfinite(x) and 0.0 < x <= 86_400.0):
        raise argparse.ArgumentTypeError(f"expected seconds in (0, 86400], got {text!r}")
    return x


def count(text: str) -> int:
    """A positive integer, at most 10,000."""
    try:
        x = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if not 1 <= x <= 10_000:
        raise argparse.ArgumentTypeError(f"expected an integer in [1, 10000], got {text!r}")
    return x
