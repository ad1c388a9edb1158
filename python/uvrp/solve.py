"""One front door over every solver: `solve(problem, solver=...) -> Result`."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from . import _engine
from .errors import UvrpError
from .bounds import LowerBound, lower_bound
from .evaluation import DEFAULT_MU, Objective, check_mu, evaluate
from .model import Problem, Solution

#: Solvers implemented by the engine.
ENGINE_SOLVERS = ("random", "saga", "lns")
SOLVERS = (*ENGINE_SOLVERS, "exact")
DEFAULT_SOLVER = "lns"


@dataclass(frozen=True)
class Progress:
    iteration: int
    planned: int | None
    """Iterations the solver runs without limits, if it knows."""
    elapsed_s: float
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
    iterations: int
    stopped_early: bool
    """A time or iteration limit, or the callback, ended the run before its natural end."""
    history: tuple[tuple[int, float, float], ...] = ()
    """`(iteration, elapsed s, J)` each time the best solution improved."""
    params: Mapping[str, Any] = field(default_factory=dict)
    bound: LowerBound | None = None
    """A lower bound on J for this instance and mu; the optimum lies in [bound, cost]."""
    optimal: bool = False
    """The exact solver proved this plan optimal (up to its millimetre rounding)."""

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


def default_params(solver: str) -> dict[str, Any]:
    """The solver's parameters and their defaults (for `saga`, the paper's table)."""
    if solver not in SOLVERS:
        raise UvrpError(f"solver: unknown solver {solver!r} (known: {', '.join(SOLVERS)})")
    if solver == "exact":
        from .exact import DEFAULT_PARAMS

        return dict(DEFAULT_PARAMS)
    return dict(_engine.default_params(solver))


def solve(
    problem: Problem,
    solver: str = DEFAULT_SOLVER,
    *,
    mu: float = DEFAULT_MU,
    seed: int = 0,
    time_limit: float | None = None,
    max_iterations: int | None = None,
    params: Mapping[str, Any] | None = None,
    progress: ProgressCallback | None = None,
) -> Result:
    """Solves `problem` and returns the best plan found, checked and evaluated exactly.

    `time_limit` is in seconds of wall time; `max_iterations` counts the solver's own
    iterations (see `default_params`); `params` overrides solver parameters by name.
    """
    mu = check_mu(mu)
    full = {**default_params(solver), **(params or {})}
    if not isinstance(seed, int) or seed < 0:
        raise UvrpError(f"seed: must be a non-negative integer, got {seed}")
    if time_limit is not None and not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit >= 0):
        raise UvrpError(f"time_limit: must be a non-negative number of seconds, got {time_limit}")
    if max_iterations is not None and (not isinstance(max_iterations, int) or max_iterations < 1):
        raise UvrpError(f"max_iterations: must be a positive integer, got {max_iterations}")

    if solver == "exact":
        return _solve_exact(problem, mu, seed, time_limit, max_iterations, full, progress)

    callback = None
    if progress is not None:
        def callback(iteration: int, planned: int | None, elapsed: float, best: float) -> bool:
            return progress(Progress(iteration, planned, elapsed, best)) is not False

    try:
        raw = _engine.solve(problem.engine, solver, mu, seed, dict(params or {}), time_limit, max_iterations, callback)
    except ValueError as e:
        raise UvrpError(f"{solver}: {e}") from None
    solution = Solution(raw["order"], raw["drones"])
    solution.check(problem)  # the independent check: no solver output goes unchecked
    return Result(
        solver=solver,
        solution=solution,
        objective=evaluate(problem, solution, mu).objective,
        seed=seed,
        runtime_s=raw["elapsed"],
        iterations=raw["iterations"],
        stopped_early=raw["stopped_early"],
        history=tuple(tuple(h) for h in raw["history"]),
        params=MappingProxyType(full),
        bound=lower_bound(problem, mu),
    )


def _solve_exact(
    problem: Problem,
    mu: float,
    seed: int,
    time_limit: float | None,
    max_iterations: int | None,
    params: dict[str, Any],
    progress: ProgressCallback | None,
) -> Result:
    """CP-SAT, warm-started from a short `lns` run; the result carries CP-SAT's proven bound."""
    import time

    from .exact import DEFAULT_PARAMS, solve_exact

    unknown = sorted(set(params) - set(DEFAULT_PARAMS))
    if unknown:
        raise UvrpError(f"exact: unknown parameter {unknown[0]!r}")
    if max_iterations is not None:
        raise UvrpError("max_iterations: the exact solver takes a time limit only (--time-limit)")
    clock = time.perf_counter()
    budget = float(params["time_limit"] if time_limit is None else time_limit)
    hint = None
    hint_time = min(float(params["hint_time"]), budget / 2)
    if hint_time > 0 and problem.num_missions > 0:
        hint = solve(problem, "lns", mu=mu, seed=seed, time_limit=hint_time).solution

    def on_solution(count: int, elapsed: float, best: float) -> bool:
        if progress is None:
            return True
        return progress(Progress(count, None, time.perf_counter() - clock, best)) is not False

    remaining = max(0.0, budget - (time.perf_counter() - clock))
    out = solve_exact(problem, mu, seed, remaining, params, hint=hint, progress=on_solution)
    solution = out.solution if out.solution is not None else hint
    if solution is None:
        raise UvrpError(f"exact: no plan found within {budget:g} s ({out.status}); allow more time or a warm start")
    solution.check(problem)
    objective = evaluate(problem, solution, mu).objective
    if hint is not None:
        hinted = evaluate(problem, hint, mu).objective
        if hinted.cost < objective.cost:  # CP-SAT's rounding can prefer a plan that is not better
            solution, objective = hint, hinted
    return Result(
        solver="exact",
        solution=solution,
        objective=objective,
        seed=seed,
        runtime_s=time.perf_counter() - clock,
        iterations=out.solutions,
        stopped_early=not out.optimal,
        params=MappingProxyType(dict(params)),
        bound=lower_bound(problem, mu).with_proven(out.bound),
        optimal=out.optimal,
    )
