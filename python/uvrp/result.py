"""What every solver returns (`Result`), what it reports while it runs (`Progress`), and
when a plan counts as proven optimal.

This module sits below `solve` and `exact` so that both can use these types without
importing each other.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from .bounds import LowerBound
from .evaluation import Objective
from .model import Solution

OPTIMALITY_TOLERANCE = 1e-6
"""A plan is called optimal when its exact `J` is within this fraction of `J` above a lower
bound valid for the problem as given: `J - bound <= 1e-6 * J`, so `J <= J_opt / (1 - 1e-6)`."""


def proves_optimal(cost: float, bound: LowerBound | None) -> bool:
    """Whether `bound` shows that a plan costing `cost` is optimal within the tolerance."""
    return bound is not None and cost - bound.cost <= OPTIMALITY_TOLERANCE * cost


@dataclass(frozen=True)
class Progress:
    iteration: int
    planned: int | None
    """Iterations the solver runs without limits, if it knows."""
    elapsed_s: float
    """Seconds since the `solve` call began."""
    best_cost: float


ProgressCallback = Callable[[Progress], "bool | None"]
"""Called about every 0.1 s; returning False stops the solver early."""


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
