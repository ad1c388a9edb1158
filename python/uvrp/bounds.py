"""Lower bounds that hold for every plan of an instance, and the gap of a plan to them.

The engine computes bounds on `J_dist` and `J_time` separately (see `crates/engine/src/bounds.rs`
for the arguments); a bound on `J` follows for any `mu`. On small instances the routes
relaxation (`relaxation`) proves a stronger bound on `J` with CP-SAT, and the exact solver can
prove one too; the better is carried in `proven`.

Every bound here is valid whatever time it was given: a time limit only makes it weaker.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from . import _engine, relaxation
from .callbacks import check_callback, says_stop
from .errors import UvrpError
from .evaluation import DEFAULT_MU, check_mu
from .limits import check_seconds, finite, flag, named_fields, number_field, shown
from .model import Problem, check_problem


@named_fields
@dataclass(frozen=True)
class LowerBound:
    distance: float
    """Bound on J_dist (m)."""
    time: float
    """Bound on J_time (s)."""
    mu: float = DEFAULT_MU
    proven: float | None = None
    """A bound on J proven by CP-SAT (the routes relaxation or the exact solver), if one ran."""

    def __post_init__(self) -> None:
        number_field(self, "distance")
        number_field(self, "time")
        number_field(self, "mu", 0.0, 1.0)
        number_field(self, "proven", none=True)

    @property
    def cost(self) -> float:
        """Bound on J = mu J_dist + (1 - mu) J_time."""
        combined = self.mu * self.distance + (1.0 - self.mu) * self.time
        return combined if self.proven is None else max(combined, self.proven)

    def gap(self, cost: float) -> float:
        """Relative gap `(J - bound) / J` of a plan costing `cost` (0 means proven optimal)."""
        number = finite(cost)
        if number is None or number < 0.0:
            raise UvrpError(f"cost: must be a finite number at least 0, got {shown(cost)}")
        cost = number
        if cost <= 0.0:
            return 0.0
        return max(0.0, (cost - self.cost) / cost)

    def with_proven(self, proven: float) -> LowerBound:
        """This bound with one more proven bound on J (the better of the two is kept)."""
        checked = finite(proven)
        if checked is None or checked < 0:
            raise UvrpError(f"proven: must be a number of at least 0, got {shown(proven)}")
        best = checked if self.proven is None else max(checked, self.proven)
        return LowerBound(self.distance, self.time, self.mu, best)


def lower_bound(problem: Problem, mu: float = DEFAULT_MU, time_limit: float | None = None,
                proceed: Callable[[], bool] | None = None, relax: bool = True) -> LowerBound:
    """Bounds on `J_dist`, `J_time` and `J`. With `time_limit` (s) the engine, then the routes
    relaxation on small instances, stop their work by then and return the best bound so far;
    without, both cap their own work deterministically. `proceed()` is asked about every 0.1 s;
    False stops the work early (still a valid bound). `relax=False`: the engine's bounds only."""
    check_problem(problem)
    check_callback(proceed, "proceed")
    mu = check_mu(mu)
    if time_limit is not None:
        time_limit = check_seconds("time_limit", time_limit)
    switch = flag(relax)
    if switch is None:
        raise UvrpError(f"relax: must be True or False, got {shown(relax)}")
    relax = switch
    started = time.monotonic()
    distance, time_bound = _engine_bounds(problem, time_limit, proceed)
    bound = LowerBound(distance, time_bound, mu)
    if relax and relaxation.applies(problem) and (proceed is None or not says_stop(proceed())):
        left = None if time_limit is None else max(0.0, time_limit - (time.monotonic() - started))
        routes = relaxation.routes_bound(problem, mu, distance, time_bound, left, proceed)
        if routes is not None:
            bound = bound.with_proven(routes)
    return bound


def _engine_bounds(problem: Problem, time_limit: float | None, proceed: Callable[[], bool] | None = None) -> tuple[float, float]:
    return _engine.lower_bounds(problem.engine, time_limit, proceed)
