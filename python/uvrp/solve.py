"""One front door over every solver: `solve(problem, solver=...) -> Result`.

Every argument is checked here, at the edge, with a one-line `UvrpError` naming it.
`time_limit` bounds the whole call: an engine solver searches for all of it but the lower
bound's share (`BOUND_SHARE`) and the time to check and evaluate its plan; the bound is
computed once, after the search, in what is left (at least its share). Without a time limit
the engine caps the bound's work deterministically. `Result.runtime_s` is the call's wall time.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from . import _engine
from .bounds import lower_bound
from .engine_solvers import (
    ENGINE_SOLVERS, Clock, check_count, check_engine_params, check_seconds, finishing_time, run_engine,
)
from .callbacks import check_callback, says_stop
from .errors import UvrpError
from .evaluation import DEFAULT_MU, check_mu, objective as objective_of
from .limits import shown
from .exact import DEFAULT_PARAMS as EXACT_DEFAULTS, solve_exact
from .model import Problem, check_problem
from .result import Progress, ProgressCallback, Result, proves_optimal

__all__ = ["DEFAULT_SOLVER", "ENGINE_SOLVERS", "SOLVERS", "Progress", "ProgressCallback", "Result",
           "default_params", "solve"]

SOLVERS = (*ENGINE_SOLVERS, "exact")
DEFAULT_SOLVER = "lns"

BOUND_SHARE = 0.1
"""The lower bound's share of the time limit."""
BOUND_AFTER_STOP_S = 0.2
"""The bound's time when the callback stopped the search (Ctrl-C): the answer is wanted now."""


def default_params(solver: str) -> dict[str, Any]:
    """The solver's parameters and their defaults (for `saga`, the paper's table)."""
    _check_solver(solver)
    if solver == "exact":
        return dict(EXACT_DEFAULTS)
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

    `time_limit` is in seconds of wall time for the whole call; `max_iterations` counts the
    solver's own iterations (see `default_params`); `params` overrides solver parameters by
    name; `progress(Progress)` is called about every 0.1 s, and returning False stops the
    search with the best plan so far (`stopped_early`).
    """
    clock = Clock(None)
    check_problem(problem)
    check_callback(progress, "progress")
    mu = check_mu(mu)
    _check_solver(solver)
    seed = check_count("seed", seed)
    clock = clock.with_limit(None if time_limit is None else check_seconds("time_limit", time_limit))
    max_iterations = None if max_iterations is None else check_count("max_iterations", max_iterations, smallest=1)
    given = _check_params(params)
    if solver == "exact":
        if max_iterations is not None:
            raise UvrpError("max_iterations: the exact solver takes a time limit only (--time-limit)")
        return solve_exact(problem, mu, seed, given, progress, clock)
    return _solve_with_engine(problem, solver, mu, seed, max_iterations, given, progress, clock)


def _solve_with_engine(
    problem: Problem,
    solver: str,
    mu: float,
    seed: int,
    max_iterations: int | None,
    given: dict[str, Any],
    progress: ProgressCallback | None,
    clock: Clock,
) -> Result:
    given = check_engine_params(solver, given)
    finish = finishing_time(problem)
    search_time = clock.remaining(keep=(clock.share(BOUND_SHARE) or 0.0) + finish)
    run = run_engine(problem, solver, mu, seed, given, search_time, max_iterations, progress, clock)
    # At least its share; all that is left if the search ended sooner (more time, a better bound).
    bound_time = clock.remaining(keep=finish)
    if run.stopped_by_callback:
        bound_time = min(bound_time if bound_time is not None else BOUND_AFTER_STOP_S, BOUND_AFTER_STOP_S)
    objective = objective_of(problem, run.solution, mu)
    bound = lower_bound(problem, mu, time_limit=bound_time, proceed=_still_wanted(progress, run, objective, clock))
    return Result(
        solver=solver,
        solution=run.solution,
        objective=objective,
        seed=seed,
        runtime_s=clock.elapsed(),
        iterations=run.iterations,
        stopped_early=run.stopped_early,
        history=run.history,
        params={**_engine.default_params(solver), **given},
        bound=bound,
        optimal=proves_optimal(objective.cost, bound),
    )


def _still_wanted(progress: ProgressCallback | None, run: Any, objective: Any, clock: Clock) -> Any:
    """While the bound is computed the callback keeps being called (with the final plan's J);
    returning False stops the bound too, so a Ctrl-C is answered at once."""
    if progress is None:
        return None

    def proceed() -> bool:
        return not says_stop(progress(Progress(run.iterations, None, clock.elapsed(), objective.cost)))
    return proceed


def _check_solver(solver: Any) -> None:
    if not isinstance(solver, str) or solver not in SOLVERS:
        raise UvrpError(f"solver: unknown solver {shown(solver)} (known: {', '.join(SOLVERS)})")


def _check_params(params: Any) -> dict[str, Any]:
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise UvrpError(f"params: must be a mapping of parameter names to values, got {type(params).__name__}")
    for name in params:
        if not isinstance(name, str):
            raise UvrpError(f"params: parameter names must be strings, got {shown(name)}")
    return dict(params)
