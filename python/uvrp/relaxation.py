"""The routes relaxation: a lower bound on `J` from every drone's own route, solved by CP-SAT on
small instances.

Every plan gives each drone `k` a route, depot -> its missions -> depot, and every mission `i` is
flown by `c_i` distinct drones. `J_dist` is the sum of the routes' lengths, and `J_time` is at
least every drone's own flying and service time (it also waits). Keeping exactly that and
dropping when missions fly (so groups need not meet, and cyclic waits are not excluded) leaves
a problem whose optimum is at most the plan optimum:

    minimise  mu * sum_k length_k + (1 - mu) * T   with   T >= (length_k / v + service_k) for every k

Where the engine's bound is weak on small instances it is because it forgets which drone flies
what: its `J_dist` bound lets empty legs run in cycles that no drone flies from a depot, or from
one depot to another, and its `J_time` bound spreads all the work evenly over all drones. Here
each drone flies from and to its own depot, and the makespan is at least the busiest drone's own
time, so few drones, far depots and uneven loads count. On the paper preset with 3-4 drones and
8-10 missions it takes a fifth to a half off the bound's distance below the optimum (17% to 9%
at 3 drones and 8 missions; see `benchmarks/RESULTS.md`); at hundreds of missions the engine's
bound is as good and the model too large, so it is only tried below `MAX_LITERALS`.

The model is the exact solver's without the times (see `cpsat`): floored legs and durations, so
CP-SAT's bound, whenever it stops, is a valid bound on `J`. The engine's bounds are cuts in it.
`lower_bound` runs it after the engine's bounds; `exact` only when its own model ends unproven.
Without a time limit CP-SAT runs on one worker for `WORK` deterministic seconds, so the bound is
the same on every run.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace

from .cpsat import FLOAT_SLACK, Geometry, Scales, add_objective, add_route, new_listener, new_solver, solve_in_thread
from .callbacks import check_callback, says_stop
from .errors import UvrpError
from .evaluation import check_mu
from .limits import check_seconds, finite, shown
from .model import Problem, check_problem

MAX_LITERALS = 600
"""Largest model tried, in per-drone arc literals `n (m + 1)^2` (4 drones and 11 missions, 3 and
13): beyond it CP-SAT's bound within seconds is hardly above the engine's (measured in
`benchmarks/RESULTS.md`)."""
WORK = 1.0
"""CP-SAT's deterministic time without a time limit (its own unit: 1-4 s here at the cap)."""
IMPORT_S = 1.0
"""Time to import OR-Tools the first time (0.5 s measured): with less left, it is not tried."""


def literals(problem: Problem) -> int:
    return problem.num_drones * (problem.num_missions + 1) ** 2


def applies(problem: Problem) -> bool:
    """Whether the instance is small enough to try (and has a mission)."""
    return problem.num_missions > 0 and literals(problem) <= MAX_LITERALS


FAINT_WEIGHT = 1024
"""Objective weights below this many model units are dropped (see `without_faint_terms`)."""


def without_faint_terms(s: Scales) -> Scales:
    """`s` with a weight of fewer than `FAINT_WEIGHT` units set to 0. Such a weight (on the
    paper preset, mu or 1 - mu below about 1e-6; at other scales of distance and time other
    values) asks CP-SAT to close a 2^60-wide objective a unit at a time: with
    mu = 1e-9, three missions took the whole budget and gave no bound. Dropping a term of the
    objective only lowers its optimum, so the bound stays valid; it loses that term, at most
    about 2^-20 of the largest J."""
    return replace(s, w_dist=0 if s.w_dist < FAINT_WEIGHT else s.w_dist,
                   w_time=0 if s.w_time < FAINT_WEIGHT else s.w_time)


def routes_bound(problem: Problem, mu: float, distance: float, time_bound: float,
                 time_limit: float | None = None, proceed: Callable[[], bool] | None = None) -> float | None:
    """A lower bound on `J` from the routes relaxation, at least `mu * distance + (1 - mu) *
    time_bound` up to rounding (the engine's bounds are cuts), or None if the instance is empty
    or too large, or the time or `proceed()` ran out before CP-SAT gave a bound."""
    check_problem(problem)
    mu = check_mu(mu)
    for name, value in (("distance", distance), ("time_bound", time_bound)):
        if finite(value) is None or value < 0.0:
            raise UvrpError(f"{name}: must be a finite number at least 0, got {shown(value)}")
    if time_limit is not None:
        time_limit = check_seconds("time_limit", time_limit)
    check_callback(proceed, "proceed")
    n, m = problem.num_drones, problem.num_missions
    if not applies(problem) or (time_limit is not None and time_limit <= 0.0):
        return None
    if time_limit is not None and "ortools.sat.python.cp_model" not in sys.modules and time_limit < IMPORT_S:
        return None
    from ortools.sat.python import cp_model
    deadline = None if time_limit is None else time.monotonic() + time_limit
    g = Geometry(problem)
    s = without_faint_terms(Scales.choose(mu, g.horizon_s, g.max_distance_m))
    model = cp_model.CpModel()
    flies = [[model.NewBoolVar(f"x{k}_{i}") for i in range(m)] for k in range(n)]
    for i in range(m):
        model.Add(sum(flies[k][i] for k in range(n)) == problem.required[i])
    makespan = model.NewIntVar(0, s.seconds(g.horizon_s) + 1, "makespan")
    legs = []
    for k in range(n):
        _, busy, terms = add_route(model, k, flies[k], g, s)
        model.Add(makespan >= sum(t * lit for lit, t in busy))
        legs += terms
        if deadline is not None and time.monotonic() >= deadline:
            return None
    add_objective(model, problem, g, s, legs, makespan, distance, time_bound)

    solver = new_solver(0, 1)
    if deadline is None:
        solver.parameters.max_deterministic_time = WORK
    else:
        solver.parameters.max_time_in_seconds = max(0.0, deadline - time.monotonic())

    def go_on() -> bool:
        return (deadline is None or time.monotonic() < deadline) and (proceed is None or not says_stop(proceed()))

    status = solve_in_thread(solver, model, new_listener(), go_on, "uvrp-relaxation-cpsat")
    # A bound needs no plan: CP-SAT's best bound holds whenever the search stopped without
    # finding one too (UNKNOWN), as long as the model is sound.
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE, cp_model.UNKNOWN):
        return None
    bound = s.cost(solver.BestObjectiveBound()) * (1.0 - FLOAT_SLACK)
    if not math.isfinite(bound) or (status == cp_model.UNKNOWN and bound <= mu * distance + (1.0 - mu) * time_bound):
        return None  # nothing learnt beyond the cuts (CP-SAT stopped before any work reports 0)
    return max(0.0, bound)
