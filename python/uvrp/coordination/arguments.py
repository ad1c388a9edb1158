"""What the coordination's public building blocks (`uvrp.coordination`) accept, checked where a
caller hands it over: each refusal is a `UvrpError` naming the argument.

Inside the coordination the same functions are called with values built from checked ones, so
the checks are few and linear (a path's points, an obstacle list), never per move of the
search. Magnitudes are bounded so that squares of differences stay far from overflow: beyond
`MAX_MAGNITUDE` (metres, seconds, metres per second) nothing here would be meaningful, and an
overflow would turn a distance into inf or NaN, which compares as "clear".
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Set
from typing import Any

from ..errors import UvrpError
from ..limits import finite, plus_infinity, shown

#: Largest time, speed or clearance accepted. Up to it a float's spacing (1.2e-10 at
#: 1e6) stays below `trajectory.TIME_EPS` and `SAME_POINT_M`, so a move that needs time has it
#: and two places apart stay apart; squares stay far from overflow.
MAX_MAGNITUDE = 1e6
#: Largest coordinate: a problem's (`uvrp.model`, 1e7 m) and room around it for formations and
#: detours. Positions need less resolution than times: a float's spacing at 2e7 is 3.7e-9 m.
MAX_COORDINATE_M = 2e7
#: Most waypoints a path may be cut into (memory and time grow with them; the simulator's plans
#: stay below it, see `uvrp.sim.config.MAX_PATH_SAMPLES`).
MAX_WAYPOINTS = 500_000


def number(value: Any, where: str, low: float = -MAX_MAGNITUDE, high: float = MAX_MAGNITUDE, *,
           above: bool = False, infinite: bool = False) -> float:
    """`value` as a float in [low, high] ((low, high] if `above`); +inf too if `infinite`."""
    if type(value) is float and (low < value if above else low <= value) and value <= high:
        return value  # the common case, without a call
    if infinite and plus_infinity(value):
        return math.inf
    x = finite(value)
    if x is None or not (low < x if above else low <= x) or x > high:
        left = "(" if above else "["
        right = ", inf]" if infinite else f", {high:g}]"
        raise UvrpError(f"{where}: must be a number in {left}{low:g}{right}, got {shown(value)}")
    return x


def sequence(value: Any, where: str, what: str) -> int:
    """The length of `value` if it is an ordered sequence (not a string, bytes, set or mapping)."""
    if not isinstance(value, (str, bytes, bytearray, memoryview, Set, Mapping)) and hasattr(value, "__getitem__"):
        try:
            n = len(value)
        except Exception:  # noqa: BLE001 - numpy's 0-d arrays have __len__ but no length, and worse
            n = -1
        if n >= 0:
            return n
    raise UvrpError(f"{where}: must be {what}, got {shown(value)}")


def point(value: Any, where: str, dims: int | None = None) -> tuple[float, ...]:
    """`value` as a point: a sequence of coordinates (`dims` of them, if given)."""
    n = sequence(value, where, "a point (a sequence of coordinates)")
    if n == 0 or dims is not None and n != dims:
        want = "at least one coordinate" if dims is None else f"{dims} coordinates"
        raise UvrpError(f"{where}: must have {want}, got {shown(value)}")
    return tuple(number(value[i], f"{where}[{i}]", -MAX_COORDINATE_M, MAX_COORDINATE_M)
                 for i in range(n))  # by index: `n` items, no more


def points(value: Any, where: str, dims: int | None = None) -> tuple[tuple[float, ...], ...]:
    """`value` as a non-empty sequence of points of one dimension (`dims`, if given)."""
    n = sequence(value, where, "a sequence of points")
    if n == 0:
        raise UvrpError(f"{where}: must hold at least one point")
    first = point(value[0], f"{where}[0]", dims)
    return (first, *(point(value[i], f"{where}[{i}]", len(first)) for i in range(1, n)))


def window(t0: Any, t1: Any) -> tuple[float, float]:
    """[t0, t1] as floats: t0 finite, t1 at least t0 (infinite: for ever)."""
    start = number(t0, "t0")
    return start, number(t1, "t1", start, infinite=True)
