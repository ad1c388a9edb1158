"""What every solver returns (`Result`), what it reports while it runs (`Progress`), and
when a plan counts as proven optimal.

This module sits below `solve` and `exact` so that both can use these types without
importing each other.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from .bounds import LowerBound
from .errors import UvrpError
from .evaluation import Objective
from .limits import MAX_COUNT, MAX_SEED, count_field, finite, flag_field, named_fields, number_field, shown, whole
from .model import FrozenDict, Solution

OPTIMALITY_TOLERANCE = 1e-6
"""A plan is called optimal when its exact `J` is within this fraction of `J` above a lower
bound valid for the problem as given: `J - bound <= 1e-6 * J`, so `J <= J_opt / (1 - 1e-6)`."""


def proves_optimal(cost: float, bound: LowerBound | None) -> bool:
    """Whether `bound` shows that a plan costing `cost` is optimal within the tolerance."""
    return bound is not None and cost - bound.cost <= OPTIMALITY_TOLERANCE * cost


@named_fields
@dataclass(frozen=True)
class Progress:
    iteration: int
    planned: int | None
    """Iterations this run does unless its time limit or the callback ends it first: the
    iteration limit, or without one the solver's own budget. None when only a time limit ends
    an `lns` run, and while the lower bound is computed."""
    elapsed_s: float
    """Seconds since the `solve` call began."""
    best_cost: float

    def __post_init__(self) -> None:
        count_field(self, "iteration")
        count_field(self, "planned", none=True)
        number_field(self, "elapsed_s")
        number_field(self, "best_cost", infinite=True)


ProgressCallback = Callable[[Progress], "bool | None"]
"""Called about every 0.1 s; returning False stops the solver early."""


@named_fields
@dataclass(frozen=True)
class Result:
    solver: str
    solution: Solution
    objective: Objective
    seed: int
    runtime_s: float
    """Wall time of the whole `solve` call: search, lower bound, checks and evaluation."""
    iterations: int
    """The solver's own iterations (for `exact`: CP-SAT's improving solutions)."""
    stopped_early: bool
    """A time or iteration limit, or the callback, ended the run before its natural end."""
    history: tuple[tuple[int, float, float], ...] = ()
    """`(iteration, elapsed s, J)` each time the best solution improved."""
    params: Mapping[str, Any] = field(default_factory=dict)
    bound: LowerBound | None = None
    """A lower bound on J for this instance and mu; the optimum lies in [bound, cost]."""
    optimal: bool = False
    """The bound proves this plan optimal within `OPTIMALITY_TOLERANCE` (see `proves_optimal`)."""

    def __post_init__(self) -> None:
        for name, kind in (("solution", Solution), ("objective", Objective), ("params", Mapping)):
            if not isinstance(getattr(self, name), kind):
                raise UvrpError(f"Result.{name}: must be a {kind.__name__}, got {type(getattr(self, name)).__name__}")
        if not isinstance(self.solver, str):
            raise UvrpError(f"Result.solver: must be a name, got {shown(self.solver)}")
        object.__setattr__(self, "params", FrozenDict(self.params))  # read-only, the caller's copied
        if self.bound is not None and not isinstance(self.bound, LowerBound):
            raise UvrpError(f"Result.bound: must be a LowerBound or None, got {type(self.bound).__name__}")
        count_field(self, "seed", high=MAX_SEED)
        count_field(self, "iterations")
        number_field(self, "runtime_s")
        flag_field(self, "stopped_early")
        flag_field(self, "optimal")
        try:
            history = tuple((int(whole(i)), float(finite(t)), float(finite(j))) for i, t, j in self.history)
        except Exception:  # noqa: BLE001 - not triples of numbers, or an iterator that raises
            history = None
        if history is None or any(not 0 <= i <= MAX_COUNT or t < 0 or j < 0 for i, t, j in history):
            raise UvrpError("Result.history: must hold (iteration, elapsed s, J) triples of numbers of at least 0, "
                            f"got {shown(self.history)}")
        object.__setattr__(self, "history", history)
        if self.optimal and self.bound is None:
            raise UvrpError("Result.optimal: a plan is proven optimal only by a bound, and bound is None")

    def __reduce__(self):  # through the constructor, so what is unpickled is checked
        return (Result, tuple(getattr(self, f.name) for f in fields(self)))

    @property
    def cost(self) -> float:
        return self.objective.cost

    @property
    def gap(self) -> float | None:
        """`(J - bound) / J`: how far above the optimum this plan may be, at most."""
        return None if self.bound is None else self.bound.gap(self.cost)

    def summary(self) -> str:
        o = self.objective
        stop = ", proven optimal" if self.optimal else (", stopped early" if self.stopped_early else "")
        bound = "" if self.bound is None else f", bound {self.bound.cost:.2f}, gap {100 * self.gap:.1f}%"
        return (
            f"{self.solver}: J {o.cost:.2f} (mu {o.mu:g}){bound}, J_time {o.time:.2f} s, J_dist {o.distance:.2f} m"
            f" | {self.iterations} iterations in {self.runtime_s:.2f} s{stop}, seed {self.seed}"
        )
