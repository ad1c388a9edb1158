"""Immutable problem and solution data (SPEC section 2).

A `Problem` validates itself on construction through the engine, so every `Problem` in
existence is feasible, and its engine twin is built once and shared by every call.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence, Set
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _engine
from .errors import ProblemError, SolutionError
from .limits import LARGEST_FLOAT, MAX_DEPTH, shown

Point = tuple[float, float]

# The keys of a problem file that are not extra keys (see `uvrp.io`).
PROBLEM_FIELDS = frozenset({"format", "capacity", "speed", "pickup_time", "dropoff_time", "drones", "missions"})
DRONE_FIELDS = frozenset({"depot"})
MISSION_FIELDS = frozenset({"pickup", "delivery", "weight"})


def check_problem(value: Any, where: str = "problem") -> Problem:
    if not isinstance(value, Problem):
        raise ProblemError(f"{where}: must be a uvrp.Problem, got {type(value).__name__}")
    return value


def check_solution(value: Any, where: str = "solution") -> Solution:
    if not isinstance(value, Solution):
        raise SolutionError(f"{where}: must be a uvrp.Solution, got {type(value).__name__}")
    return value


def check_plan(problem: Any, solution: Any) -> None:
    """`problem` a Problem, `solution` a Solution, and the one a plan for the other; else the
    error naming which (the entry check of everything that takes a plan)."""
    check_problem(problem)
    check_solution(solution)
    solution.check(problem)


def _known(item: Any, changes: Mapping[str, Any], error: type[Exception]) -> None:
    fields = [f.name for f in dataclasses.fields(item) if f.init]
    for name in changes:
        if name not in fields:
            raise error(f"replace: no field {name!r} (fields: {', '.join(fields)})")


#: How deep an extra value may nest: a mission's extras sit three levels into a problem file,
#: which `uvrp.io` reads at most `limits.MAX_DEPTH` deep, so what is accepted can be read back.
EXTRA_DEPTH = MAX_DEPTH - 3


def _refuse(self: Any, *args: Any, **kwargs: Any) -> None:
    raise TypeError(f"{type(self).__name__} is immutable (extra keys, a result's params): make a new object with replace(...)")


class FrozenDict(dict):
    """A read-only dict: a problem's extra keys (immutable all the way down) and a result's
    params. Made like a dict, `FrozenDict(items)`, so `copy`, `pickle` and
    `dataclasses.asdict` work on what holds one; after that it refuses every change. It is a
    dict, so json writes it and `==` compares it with dicts. `uvrp.io.problem_to_dict` gives
    plain dicts and lists back. (Being a dict, it can still be changed through `dict`'s own
    methods called on it, `dict.update(d, ...)`: that is not refused.)"""

    __slots__ = ()
    __setitem__ = __delitem__ = __ior__ = __setattr__ = __delattr__ = _refuse  # type: ignore[assignment]
    clear = pop = popitem = setdefault = update = _refuse  # type: ignore[assignment]

    def __new__(cls, *args: Any, **kwargs: Any) -> "FrozenDict":
        made = dict.__new__(cls)
        dict.__init__(made, *args, **kwargs)
        return made

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Does nothing: `__new__` put the items in, and a later call changes nothing."""

    def __reduce__(self) -> tuple[Any, ...]:  # pickle and copy would set the items one by one
        return (type(self), (dict(self),))


class FrozenList(list):
    """A JSON list inside an extra key: a list that refuses every change (see `FrozenDict`)."""

    __slots__ = ()
    __setitem__ = __delitem__ = __iadd__ = __imul__ = __setattr__ = __delattr__ = _refuse  # type: ignore[assignment]
    append = extend = insert = remove = pop = clear = sort = reverse = _refuse  # type: ignore[assignment]

    def __new__(cls, *args: Any) -> "FrozenList":
        made = list.__new__(cls)
        list.__init__(made, *args)
        return made

    def __init__(self, *args: Any) -> None:
        """Does nothing, as `FrozenDict.__init__`."""

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (list(self),))


def _frozen_dict(items: dict[str, Any]) -> FrozenDict:
    """`FrozenDict(items)` without its two calls in Python (a file can hold millions)."""
    made = dict.__new__(FrozenDict)
    dict.__init__(made, items)
    return made


def _frozen_list(items: list[Any]) -> FrozenList:
    made = list.__new__(FrozenList)
    list.__init__(made, items)
    return made


_NO_EXTRA: Mapping[str, Any] = FrozenDict()


class _NotJson(Exception):
    def __init__(self, reason: str) -> None:
        self.reason, self.where = reason, ""


def _frozen(extra: Mapping[str, Any] | None, fields: frozenset[str], where: str = "extra") -> Mapping[str, Any]:
    """Extra keys, which must be what a problem file can hold and give back (they are written
    with it) and must not be one of the object's own `fields` (written back, they would replace
    them). Frozen all the way down: objects as `FrozenDict`, lists (and tuples) as `FrozenList`.
    Keys are strings at every level (json would write a key 1 as "1", which reads back other than
    it was), and numbers finite floats or integers within a float's range, as the reader wants."""
    if extra is None or isinstance(extra, Mapping) and len(extra) == 0:
        return _NO_EXTRA  # shared: most missions have none
    if not isinstance(extra, Mapping):
        raise ProblemError(f"{where}: must be a mapping of extra keys, got {type(extra).__name__}")
    try:
        kept = _json_value(extra, 0)
    except _NotJson as e:
        path = e.where if len(e.where) <= 100 else e.where[:40] + "..." + e.where[-57:]
        raise ProblemError(f"{where}{path}: {e.reason}") from None
    for key in kept:  # the keys as they will be written (a str subclass may compare otherwise)
        if key in fields:
            raise ProblemError(f"{where}: {key!r} is a field of its own, not an extra key")
    return kept


def _json_value(value: Any, depth: int) -> Any:
    """`value` checked as a JSON value and frozen, with plain str, int and float for their
    subclasses and numpy's scalars; `_NotJson` naming where it is not."""
    kind = type(value)
    if kind is str or value is None or kind is bool:
        return value
    if kind is float or kind is int:
        if kind is float and value - value != 0.0:
            raise _NotJson(f"must be a finite number, got {value}")
        if kind is int and abs(value) > LARGEST_FLOAT:
            raise _NotJson(f"the number is too large for a float, got {shown(value)}")
        return value
    if depth > EXTRA_DEPTH:
        raise _NotJson(f"nested more than {EXTRA_DEPTH} levels deep (a circular value is)")
    if kind is list:  # before the slower test for a Mapping: a file can hold millions of lists
        return _json_list(value, depth)
    if isinstance(value, Mapping):
        out, count = {}, 0
        for key, item in value.items():
            if not isinstance(key, str):
                raise _NotJson(f"keys must be strings, got {shown(key)}")
            key, count = str.__str__(key), count + 1
            try:
                out[key] = _json_value(item, depth + 1)
            except _NotJson as e:
                e.where = f"[{shown(key)}]{e.where}"
                raise
        if len(out) != count:
            raise _NotJson("two keys are one string once written")
        return _frozen_dict(out)
    if isinstance(value, (list, tuple)):
        return _json_list(value, depth)
    if isinstance(value, str):
        return str.__str__(value)
    if isinstance(value, np.generic) and isinstance(value.item(), (bool, int, float, str)):
        return _json_value(value.item(), depth)
    if isinstance(value, int):  # the int's own value, whatever a subclass's __int__ says
        return _json_value(int.__int__(value), depth)
    if isinstance(value, float):
        return _json_value(float.__float__(value), depth)
    raise _NotJson(f"must hold only JSON values (finite numbers, strings, true/false, null, lists, "
                   f"objects), got a {kind.__name__}")


def _json_list(value: list[Any] | tuple[Any, ...], depth: int) -> FrozenList:
    items = []
    for j, item in enumerate(value):
        kind = type(item)  # plain strings and numbers inline, without a call each
        if kind is str or kind is int and -LARGEST_FLOAT <= item <= LARGEST_FLOAT or kind is float and item - item == 0.0:
            items.append(item)
            continue
        try:
            items.append(_json_value(item, depth + 1))
        except _NotJson as e:
            e.where = f"[{j}]{e.where}"
            raise
    return _frozen_list(items)


def plain(value: Any) -> Any:
    """An extra value as plain dicts and lists, to be changed freely (a copy)."""
    if isinstance(value, Mapping):
        return {key: plain(item) for key, item in value.items()}
    if isinstance(value, list):
        return [plain(item) for item in value]
    return value


def _float(value: Any, where: str) -> float:
    """`float(value)` for a real number (not a bool or a string), else `ProblemError`."""
    if type(value) is float:  # what a file gives: the common case without a call
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise ProblemError(f"{where}: must be a number, got {shown(value)}")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise ProblemError(f"{where}: must be a number that fits a float, got {shown(value)}") from None


def _point(value: Sequence[float], where: str) -> Point:
    if type(value) is tuple and len(value) == 2 and type(value[0]) is float and type(value[1]) is float:
        return value  # type: ignore[return-value]  # what `uvrp.io` gives: already a point
    if isinstance(value, (Set, Mapping)):  # unordered: which number is x would be chance
        raise ProblemError(f"{where}: must be a pair (x, y) of numbers, got a {type(value).__name__}")
    try:
        x, y = value
    except (TypeError, ValueError):
        raise ProblemError(f"{where}: must be a pair (x, y) of numbers, got {shown(value)}") from None
    return (_float(x, f"{where}[0]"), _float(y, f"{where}[1]"))


#: Indices are below this: what the engine's indices hold (a real index is far smaller).
INDEX_LIMIT = 2**32


def _index(value: Any, where: str) -> int:
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise SolutionError(f"{where}: must be an integer index, got {shown(value)}")
    index = int(value)
    if not 0 <= index < INDEX_LIMIT:
        raise SolutionError(f"{where}: must be an index from 0 to 2^32 - 1, got {shown(index)}")
    return index


def _indices(values: Any, *where: Any) -> tuple[int, ...]:
    """`values` as a tuple of indices; the message, naming the first bad one (`where[0][1]...`),
    is only written for a bad one (writing one for each took longer than the plan's check)."""
    if isinstance(values, (Set, Mapping)) and where == ("order",):  # an order must be in order
        raise SolutionError(f"order: must be a sequence of indices, got a {type(values).__name__}")
    out = tuple(values)
    if all(type(i) is int and 0 <= i < INDEX_LIMIT for i in out):
        return out
    label = where[0] + "".join(f"[{w}]" for w in where[1:])
    return tuple(_index(i, f"{label}[{j}]") for j, i in enumerate(out))


@dataclass(frozen=True)
class Drone:
    depot: Point
    extra: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "depot", _point(self.depot, "depot"))
        object.__setattr__(self, "extra", _frozen(self.extra, DRONE_FIELDS))

    def __reduce__(self) -> tuple[Any, ...]:
        return (Drone, (self.depot, dict(self.extra)))


@dataclass(frozen=True)
class Mission:
    pickup: Point
    delivery: Point
    weight: float
    extra: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "pickup", _point(self.pickup, "pickup"))
        object.__setattr__(self, "delivery", _point(self.delivery, "delivery"))
        object.__setattr__(self, "weight", _float(self.weight, "weight"))
        object.__setattr__(self, "extra", _frozen(self.extra, MISSION_FIELDS))

    def __reduce__(self) -> tuple[Any, ...]:
        return (Mission, (self.pickup, self.delivery, self.weight, dict(self.extra)))


@dataclass(frozen=True)
class Problem:
    """`n` homogeneous drones and `m` pickup-and-delivery missions, in metres and seconds."""

    drones: tuple[Drone, ...]
    missions: tuple[Mission, ...]
    capacity: float = 1.0
    speed: float = 0.5
    pickup_time: float = 0.0
    dropoff_time: float = 0.0
    extra: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("drones", "missions"):
            items = getattr(self, name)
            if isinstance(items, (str, bytes, Mapping)) or not isinstance(items, Iterable):
                raise ProblemError(f"{name}: must be a sequence, got {type(items).__name__}")
            object.__setattr__(self, name, tuple(items))
        for name, kind in (("drones", Drone), ("missions", Mission)):
            for j, item in enumerate(getattr(self, name)):
                if not isinstance(item, kind):
                    raise ProblemError(f"{name}[{j}]: must be a {kind.__name__}, got {type(item).__name__}")
        for name in ("capacity", "speed", "pickup_time", "dropoff_time"):
            object.__setattr__(self, name, _float(getattr(self, name), name))
        object.__setattr__(self, "extra", _frozen(self.extra, PROBLEM_FIELDS))
        try:
            engine = _engine.Problem(
                [d.depot for d in self.drones],
                [m.pickup for m in self.missions],
                [m.delivery for m in self.missions],
                [m.weight for m in self.missions],
                self.capacity,
                self.speed,
                self.pickup_time,
                self.dropoff_time,
            )
        except ValueError as e:
            raise ProblemError(str(e)) from None
        # Not a field: the twin is not data of the problem, and `dataclasses.asdict` would copy it.
        object.__setattr__(self, "_twin", engine)

    @property
    def engine(self) -> _engine.Problem:
        """The engine's copy of this problem, which every solver and evaluation reads."""
        return self._twin  # type: ignore[attr-defined]

    @property
    def num_drones(self) -> int:
        return len(self.drones)

    @property
    def num_missions(self) -> int:
        return len(self.missions)

    @property
    def required(self) -> tuple[int, ...]:
        """`c_i = ceil(w_i / C)` for every mission."""
        return tuple(self.engine.required)

    def replace(self, **changes: Any) -> Problem:
        """A copy with some fields changed (validated like any new problem)."""
        _known(self, changes, ProblemError)
        return dataclasses.replace(self, **changes)

    def __reduce__(self) -> tuple[Any, ...]:
        # The engine twin is not picklable; it is rebuilt on unpickling.
        return (Problem, (self.drones, self.missions, self.capacity, self.speed,
                          self.pickup_time, self.dropoff_time, dict(self.extra)))


@dataclass(frozen=True)
class Solution:
    """`order` is the mission order (the paper's pi); `drones[i]` the group of mission `i` (Psi)."""

    order: tuple[int, ...]
    drones: tuple[tuple[int, ...], ...]

    def __post_init__(self) -> None:
        try:
            order = _indices(self.order, "order")
            drones = tuple(_indices(g, "drones", i) for i, g in enumerate(self.drones))
        except TypeError:
            raise SolutionError("order and drones: must be a list of indices and a list of lists of indices") from None
        object.__setattr__(self, "order", order)
        object.__setattr__(self, "drones", drones)

    def check(self, problem: Problem) -> None:
        """Raises `SolutionError` naming the mission if this does not solve `problem`."""
        check_problem(problem)
        try:
            _engine.check_solution(problem.engine, list(self.order), [list(g) for g in self.drones])
        except (ValueError, OverflowError, TypeError) as e:
            raise SolutionError(str(e)) from None

    def replace(self, **changes: Any) -> Solution:
        _known(self, changes, SolutionError)
        return dataclasses.replace(self, **changes)

