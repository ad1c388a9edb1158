"""Immutable problem and solution data (SPEC section 2).

A `Problem` validates itself on construction through the engine, so every `Problem` in
existence is feasible, and its engine twin is built once and shared by every call.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from . import _engine
from .errors import ProblemError, SolutionError

Point = tuple[float, float]


def _frozen(extra: Mapping[str, Any] | None) -> Mapping[str, Any]:
    return MappingProxyType(dict(extra or {}))


def _point(value: Sequence[float]) -> Point:
    x, y = value
    return (float(x), float(y))


@dataclass(frozen=True)
class Drone:
    depot: Point
    extra: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "depot", _point(self.depot))
        object.__setattr__(self, "extra", _frozen(self.extra))

    def __reduce__(self) -> tuple[Any, ...]:
        return (Drone, (self.depot, dict(self.extra)))


@dataclass(frozen=True)
class Mission:
    pickup: Point
    delivery: Point
    weight: float
    extra: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "pickup", _point(self.pickup))
        object.__setattr__(self, "delivery", _point(self.delivery))
        object.__setattr__(self, "weight", float(self.weight))
        object.__setattr__(self, "extra", _frozen(self.extra))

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
    engine: _engine.Problem = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "drones", tuple(self.drones))
        object.__setattr__(self, "missions", tuple(self.missions))
        for name in ("capacity", "speed", "pickup_time", "dropoff_time"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "extra", _frozen(self.extra))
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
        object.__setattr__(self, "engine", engine)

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
        object.__setattr__(self, "order", tuple(int(i) for i in self.order))
        object.__setattr__(self, "drones", tuple(tuple(int(k) for k in g) for g in self.drones))

    def check(self, problem: Problem) -> None:
        """Raises `SolutionError` naming the mission if this does not solve `problem`."""
        try:
            _engine.check_solution(problem.engine, list(self.order), [list(g) for g in self.drones])
        except (ValueError, OverflowError, TypeError) as e:
            raise SolutionError(str(e)) from None

    def replace(self, **changes: Any) -> Solution:
        return dataclasses.replace(self, **changes)

