"""The engine's solvers (`random`, `saga`, `lns`) behind one call, the clock of a `solve` call
that every stage (search, bound, checks) draws its time from, and the argument checks both
`solve` and `exact` apply at the edge.

Used by `solve` and by `exact` (for its warm start), so it imports neither.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from . import _engine
from .callbacks import says_stop
from .errors import UvrpError
from .limits import MAX_COUNT, check_seconds, finite, shown, whole  # noqa: F401 - check_seconds is imported from here too
from .model import Problem, Solution
from .result import Progress, ProgressCallback

ENGINE_SOLVERS = ("random", "saga", "lns")

# Seconds reading the plan back (the binding's lists, then `Solution`), its check and its
# evaluation take after the search, per mission, per drone slot and in all (measured on two
# busy cores: 0.9-1.1 s for 200,000 missions of 200,000 or 400,000 slots, 0.02-0.03 s for
# 10,000 missions of 20,000 slots), with a margin.
FINISH_S_PER_MISSION = 6e-6
FINISH_S_PER_SLOT = 5e-7
FINISH_S = 0.02



def check_count(name: str, value: Any, smallest: int = 0) -> int:
    """An integer in [smallest, 2**64): seeds, iteration limits, integer parameters."""
    number = whole(value)
    if number is None or not smallest <= number <= MAX_COUNT:
        at_least = f" (at least {smallest})" if smallest else ""  # the range itself is the solver's to say
        raise UvrpError(f"{name}: must be a whole number{at_least}, got {shown(value)}")
    return number


def check_number(name: str, value: Any) -> float:
    """A finite real number."""
    number = finite(value)
    if number is None:
        raise UvrpError(f"{name}: must be a finite number, got {shown(value)}")
    return number


class Clock:
    """The wall clock of one `solve` call and its time limit (None: no limit)."""

    def __init__(self, limit: float | None, started: float | None = None) -> None:
        self.started = time.perf_counter() if started is None else started
        self.limit = limit

    def with_limit(self, limit: float | None) -> Clock:
        """The same call's clock under another limit."""
        return Clock(limit, self.started)

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def remaining(self, keep: float = 0.0) -> float | None:
        """Seconds left before the limit, less `keep` for what must still follow."""
        return None if self.limit is None else max(0.0, self.limit - self.elapsed() - keep)

    def share(self, fraction: float) -> float | None:
        """At most `fraction` of the whole limit, and no more than what is left of it."""
        if self.limit is None:
            return None
        return min(fraction * self.limit, self.remaining())

    def expired(self) -> bool:
        return self.limit is not None and self.elapsed() >= self.limit


def finishing_time(problem: Problem) -> float:
    """Seconds to keep for checking and evaluating the plan once the search ends."""
    return FINISH_S + FINISH_S_PER_MISSION * problem.num_missions + FINISH_S_PER_SLOT * sum(problem.required)


def check_engine_params(solver: str, given: dict[str, Any]) -> dict[str, Any]:
    """Types of the parameters the engine knows, judged by their defaults (integer parameters
    are counts, the others finite numbers); ranges and unknown names are the engine's to judge."""
    defaults = _engine.default_params(solver)
    checked = {}
    for name, value in given.items():
        default = defaults.get(name)
        label = f"{solver}: parameter {name!r}"
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise UvrpError(f"{label}: must be true or false, got {shown(value)}")
            checked[name] = value
        elif isinstance(default, int):
            checked[name] = check_count(label, value)
        elif isinstance(default, float):
            checked[name] = check_number(label, value)
        else:
            checked[name] = value
    return checked


@dataclass(frozen=True)
class EngineRun:
    solution: Solution
    iterations: int
    stopped_early: bool
    stopped_by_callback: bool
    history: tuple[tuple[int, float, float], ...]


class _Forward:
    """The engine's callback: wraps `progress`, puts times on the call's clock, and keeps what
    the callback raised so that it reaches the caller unchanged (not as an engine error)."""

    def __init__(self, progress: ProgressCallback | None, offset: float) -> None:
        self.progress = progress
        self.offset = offset
        self.stopped = False
        self.raised: BaseException | None = None

    def __call__(self, iteration: int, planned: int | None, elapsed: float, best: float) -> bool:
        if self.progress is None:
            return True
        try:
            go_on = not says_stop(self.progress(Progress(iteration, planned, self.offset + elapsed, best)))
        except BaseException as e:  # re-raised by run_engine once the engine has stopped
            self.raised = e
            return False
        self.stopped = self.stopped or not go_on
        return go_on


def run_engine(
    problem: Problem,
    solver: str,
    mu: float,
    seed: int,
    params: dict[str, Any],
    time_limit: float | None,
    max_iterations: int | None,
    progress: ProgressCallback | None,
    clock: Clock,
) -> EngineRun:
    """Runs an engine solver and checks its plan; what the engine refuses becomes a `UvrpError`
    naming the solver. Times in the progress and the history are on the call's clock."""
    offset = clock.elapsed()
    forward = _Forward(progress, offset)
    try:
        raw = _engine.solve(problem.engine, solver, mu, seed, dict(params), time_limit, max_iterations, forward)
    except (ValueError, OverflowError, TypeError, KeyError) as e:
        if forward.raised is None:
            raise UvrpError(f"{solver}: {e}") from None
    if forward.raised is not None:
        raise forward.raised
    solution = Solution(raw["order"], raw["drones"])
    solution.check(problem)  # the independent check: no solver output goes unchecked
    history = tuple((int(i), offset + float(t), float(j)) for i, t, j in raw["history"])
    return EngineRun(solution, raw["iterations"], raw["stopped_early"], forward.stopped, history)
