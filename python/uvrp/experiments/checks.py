"""Arguments of the experiment API, checked before any work starts: each refusal is a
`UvrpError` naming the argument, so a bad value never reaches a worker process."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from numbers import Integral, Real
from typing import Any

from ..errors import UvrpError
from ..limits import MAX_SEED
from ..solve import SOLVERS



def _is_int(value: Any) -> bool:
    return isinstance(value, Integral) and not isinstance(value, bool)


def _is_real(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def count(value: Any, name: str) -> int:
    """A whole number of at least 1 (instances, runs, trials, drones, missions, workers)."""
    if not _is_int(value) or value < 1:
        raise UvrpError(f"{name}: must be a whole number of at least 1, got {value!r}")
    return int(value)


def seed(value: Any, name: str = "seed") -> int:
    if not _is_int(value) or not 0 <= value <= MAX_SEED:
        raise UvrpError(f"{name}: must be a whole number in [0, 2**64), got {value!r}")
    return int(value)


def fraction(value: Any, name: str) -> float:
    """A weight such as mu: a finite number in [0, 1]."""
    if not _is_real(value) or not 0.0 <= value <= 1.0:
        raise UvrpError(f"{name}: must be a number in [0, 1], got {value!r}")
    return float(value)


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
            raise UvrpError(f"{name}[{j}]: must be a pair (drones, missions), got {size!r}")
        out.append((count(pair[0], f"{name}[{j}] drones"), count(pair[1], f"{name}[{j}] missions")))
    return tuple(out)


def solvers(values: Any, name: str = "solvers") -> tuple[str, ...]:
    items = _non_empty(values, name)
    for j, s in enumerate(items):
        solver(s, f"{name}[{j}]")
    return tuple(items)


def solver(value: Any, name: str = "solver") -> str:
    if value not in SOLVERS:
        raise UvrpError(f"{name}: unknown solver {value!r} (known: {', '.join(SOLVERS)})")
    return value


def time_limit(value: Any, name: str = "time_limit") -> float | None:
    if value is None:
        return None
    if not _is_real(value) or not 0 < value < math.inf:
        raise UvrpError(f"{name}: must be a positive number of seconds, got {value!r}")
    return float(value)


def _items(values: Any) -> list[Any] | None:
    """The items of a list-like argument (a string or a mapping is not one)."""
    if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
        return None
    return list(values)


def _non_empty(values: Any, name: str) -> list[Any]:
    items = _items(values)
    if not items:
        raise UvrpError(f"{name}: must be a non-empty list, got {values!r}")
    return items
