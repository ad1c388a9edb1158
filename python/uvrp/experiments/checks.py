"""Arguments of the experiment API, checked before any work starts: each refusal is a
`UvrpError` naming the argument, so a bad value never reaches a worker process."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from ..errors import UvrpError
from ..generate import MAX_DRONES, MAX_MISSIONS
from ..limits import MAX_SEED, finite, shown, whole
from ..limits import flag as flag_of
from ..solve import SOLVERS



#: Most worker processes (the command line's own limit).
MAX_WORKERS = 1024
#: Most instances, runs or trials one experiment call takes (the command line's own limit): the
#: task list is built before any work, so a count of 10^9 would fill memory before starting.
MAX_JOBS = 1_000_000


def count(value: Any, name: str, most: int = MAX_JOBS) -> int:
    """A whole number in [1, most] (instances, runs, trials, drones, missions, workers)."""
    number = whole(value)
    if number is None or not 1 <= number <= most:
        raise UvrpError(f"{name}: must be a whole number in [1, {most:,}], got {shown(value)}")
    return number


def flag(value: Any, name: str) -> bool:
    """True or False (numpy's too; a string such as "no" is not False)."""
    switch = flag_of(value)
    if switch is None:
        raise UvrpError(f"{name}: must be True or False, got {shown(value)}")
    return switch


def seed(value: Any, name: str = "seed") -> int:
    number = whole(value)
    if number is None or not 0 <= number <= MAX_SEED:
        raise UvrpError(f"{name}: must be a whole number in [0, 2**64), got {shown(value)}")
    return number


def fraction(value: Any, name: str) -> float:
    """A weight such as mu: a finite number in [0, 1]."""
    number = finite(value)
    if number is None or not 0.0 <= number <= 1.0:
        raise UvrpError(f"{name}: must be a number in [0, 1], got {shown(value)}")
    return number + 0.0


def fractions(values: Any, name: str) -> tuple[float, ...]:
    items = _non_empty(values, name)
    return tuple(fraction(v, f"{name}[{j}]") for j, v in enumerate(items))


def sizes(values: Any, name: str = "sizes") -> tuple[tuple[int, int], ...]:
    """Sizes `(n, m)` with n >= 1 drones and m >= 1 missions. The paper preset draws weights of
    at most min(3, n), so every such size gives a feasible instance."""
    out = []
    for j, size in enumerate(_non_empty(values, name)):
        pair = _items(size)
        if pair is None or len(pair) != 2:
            raise UvrpError(f"{name}[{j}]: must be a pair (drones, missions), got {shown(size)}")
        out.append((count(pair[0], f"{name}[{j}] drones", MAX_DRONES), count(pair[1], f"{name}[{j}] missions", MAX_MISSIONS)))
    return tuple(out)


def solvers(values: Any, name: str = "solvers") -> tuple[str, ...]:
    items = _non_empty(values, name)
    for j, s in enumerate(items):
        solver(s, f"{name}[{j}]")
    return tuple(items)


def solver(value: Any, name: str = "solver") -> str:
    if not isinstance(value, str) or value not in SOLVERS:
        raise UvrpError(f"{name}: unknown solver {shown(value)} (known: {', '.join(SOLVERS)})")
    return value


def time_limit(value: Any, name: str = "time_limit") -> float | None:
    if value is None:
        return None
    seconds = finite(value)
    if seconds is None or not seconds > 0:
        raise UvrpError(f"{name}: must be a positive number of seconds, got {shown(value)}")
    return seconds


def _items(values: Any) -> list[Any] | None:
    """The items of a list-like argument (a string or a mapping is not one)."""
    if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
        return None
    return list(values)


def _non_empty(values: Any, name: str) -> list[Any]:
    items = _items(values)
    if not items:
        raise UvrpError(f"{name}: must be a non-empty list, got {shown(values)}")
    return items
