"""The limits every edge of uvrp checks against, in one place (the engine has its own copies of
the numeric ranges of problem data: `crates/engine/src/problem.rs`)."""

import math
from numbers import Real
from typing import Any

from .errors import UvrpError

#: Seeds are unsigned 64-bit integers everywhere (numpy's SeedSequence and the engine).
MAX_SEED = 2**64 - 1
#: Iteration limits and integer solver parameters are 64-bit unsigned integers in the engine.
MAX_COUNT = 2**64 - 1
#: The longest time limit anywhere (s, about four months): beyond it, limits are typing mistakes.
MAX_TIME_LIMIT_S = 1e7


def check_seconds(name: str, value: Any) -> float:
    """A number of seconds in [0, MAX_TIME_LIMIT_S]."""
    seconds = finite(value)
    if seconds is None or not 0.0 <= seconds <= MAX_TIME_LIMIT_S:
        raise UvrpError(f"{name}: must be a number of seconds in [0, {MAX_TIME_LIMIT_S:g}], got {value!r}")
    return seconds


def finite(value: Any) -> float | None:
    """`value` as a finite float, or None if it is not a real number (bools are not) or too big."""
    if isinstance(value, bool) or not isinstance(value, Real):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None
