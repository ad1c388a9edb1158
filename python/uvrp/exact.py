"""`exact`: an OR-Tools CP-SAT model that proves optimality on small instances and otherwise
returns its best plan with a proven lower bound.

Model, per drone `k`: a Boolean `x[k, i]` for "k flies mission i" (`sum_k x[k, i] = c_i`) and a
circuit (`AddCircuit`) over its depot and the missions it flies (a mission it skips takes its
self-loop), so every drone gets a sequence. Each mission has one start time shared by its
whole group; an arc `i -> j` of any drone forces `start_j >= end_i + |y_i - x_j| / v`. A
cyclic wait (a deadlock) would need a cycle of such precedences, which positive durations rule
out. The makespan is at least every drone's return and, a cut that tightens the bound a lot, at
least every drone's own flying and service time.

Integers: as in `cpsat` (floored legs and durations, power-of-two units), so CP-SAT's bound
is a lower bound on `J` for the problem as given.

The routes relaxation (`relaxation`, on small instances) is this model without the times: its
bound is often better than what CP-SAT proves here in the same time, but it costs seconds an
easy proof does not need, and as a cut on the objective it slowed proofs (measured in
`benchmarks/RESULTS.md`). So it runs only if CP-SAT ends without a proof, in the last
`BOUND_SHARE` of the time, kept for it.

Optimal means: the plan's exact `J` (evaluated by the engine) and the best lower bound
(CP-SAT's, or `lower_bound`'s if higher) satisfy `J - bound <= 1e-6 * J`
(`result.OPTIMALITY_TOLERANCE`), so the plan costs at most 1e-6 of `J` more than the true
optimum. CP-SAT's status is not trusted for this. The integer rounding can take off at most
one unit per floored leg or duration (units of about 2^-30 of the longest possible leg and
horizon) and about 2^-30 of the largest `J` through the weights, so on small instances of
comparable distances the claim can be met for any mu. The units follow the longest leg any
plan could fly, not the plan's: with one depot 1e6 m from missions 4 m apart, CP-SAT finishes
but its bound stays about 5e-4 below `J`, and the plan is not reported optimal.

Size. The model has `n (m + 1)^2` per-drone literals and `m (m - 1)` pair literals, and every
CP-SAT worker holds a copy: instances whose literals times workers exceed `MAX_LITERALS` are
refused before anything is built (1,000 missions once took 7.4 GB).

Time. The call's time limit (or the `time_limit` parameter) bounds everything: the engine's
bound (at most 10%), a short `lns` warm start, building the model, and CP-SAT, which runs in a
worker thread while the calling thread reports progress every 0.1 s and stops CP-SAT when the
callback returns False, the time is up, or Ctrl-C arrives. If building the model would not
leave CP-SAT any time, `lns` gets all of it instead.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Any

from . import relaxation
from .bounds import LowerBound, lower_bound
from .cpsat import FLOAT_SLACK, POLL_S, Geometry, Scales, add_objective, add_route, new_listener, new_solver, solve_in_thread
from .engine_solvers import Clock, EngineRun, check_count, check_seconds, finishing_time, run_engine
from .limits import shown
from .callbacks import says_stop
from .errors import UvrpError
from .evaluation import evaluate, objective as objective_of
from .model import Problem, Solution
from .result import OPTIMALITY_TOLERANCE, Progress, ProgressCallback, Result, proves_optimal

DEFAULT_PARAMS = {"workers": 2, "hint_time": 0.2, "time_limit": 60.0}
#: CP-SAT workers at most (each holds a copy of the model), as lns's chains.
MAX_WORKERS = 256

MAX_LITERALS = 100_000
"""Largest model accepted, in Boolean literals (`model_literals`) times CP-SAT workers (each
worker holds its own copy of the model). Measured at the default 2 workers (50,000 literals:
about 20 drones x 47 missions, 100 x 21): the model builds in 0.28 GB and the process peaks at
0.79-0.80 GB after a 60 s search (`benchmarks/RESULTS.md`); at 100,000 literals it reached 1.25 GB."""
BOUND_SHARE = 0.1
"""The engine bound's share of the time limit."""
BUILD_S_PER_LITERAL = 70e-6
"""Building the model in Python (measured 32-67 us per literal on a busy 2-core machine)."""
LOAD_S_PER_LITERAL = 5e-6
"""CP-SAT reading the model before it looks at its time limit (measured 1.2 s at 250,000)."""


def check_params(given: dict[str, Any]) -> dict[str, Any]:
    """The exact solver's parameters with defaults filled in; a bad one is a one-line error."""
    unknown = sorted(set(given) - set(DEFAULT_PARAMS))
    if unknown:
        raise UvrpError(f"exact: unknown parameter {unknown[0]!r}")
    params = {**DEFAULT_PARAMS, **given}
    workers = check_count("exact: parameter 'workers'", params["workers"], smallest=1)
    if workers > MAX_WORKERS:
        raise UvrpError(f"exact: parameter 'workers': must be at most {MAX_WORKERS}, got {shown(workers)}")
    return {
        "workers": workers,
        "hint_time": check_seconds("exact: parameter 'hint_time'", params["hint_time"]),
        "time_limit": check_seconds("exact: parameter 'time_limit'", params["time_limit"]),
    }


def model_literals(num_drones: int, num_missions: int) -> int:
    """Boolean literals of the model: per drone its memberships, arcs and idle flag, and the
    before/after literal of every pair of missions."""
    return num_drones * (num_missions + 1) ** 2 + num_missions * (num_missions - 1)


def check_size(problem: Problem, workers: int = DEFAULT_PARAMS["workers"]) -> None:
    literals = model_literals(problem.num_drones, problem.num_missions)
    if literals * workers > MAX_LITERALS:
        raise UvrpError(
            f"exact: {problem.num_drones} drones x {problem.num_missions} missions need {literals:,} literals"
            f" per worker, more than the {MAX_LITERALS // workers:,} that {workers} worker(s) can hold in memory;"
            f" use lns"
        )


def _model_time(problem: Problem) -> float:
    """Seconds to build the model and hand it to CP-SAT (an estimate)."""
    literals = model_literals(problem.num_drones, problem.num_missions)
    return (BUILD_S_PER_LITERAL + LOAD_S_PER_LITERAL) * literals


def solve_exact(
    problem: Problem,
    mu: float,
    seed: int,
    given: dict[str, Any],
    progress: ProgressCallback | None,
    clock: Clock,
) -> Result:
    """CP-SAT, warm-started from a short `lns` run; the result carries CP-SAT's proven bound.
    `clock` is the call's clock; without a limit, the `time_limit` parameter is the limit."""
    params = check_params(given)
    check_size(problem, params["workers"])
    if clock.limit is None:
        clock = clock.with_limit(params["time_limit"])
    bound = lower_bound(problem, mu, time_limit=clock.share(BOUND_SHARE), relax=False)
    relax = relaxation.applies(problem)
    reserve = (clock.share(BOUND_SHARE) or 0.0) if relax else 0.0
    # Too little time to build the model and search: the warm start gets all of it.
    cp_sat_fits = clock.remaining(keep=finishing_time(problem) + _model_time(problem)) > 0
    warm = _warm_start(problem, mu, seed, params, progress, clock, cp_sat_fits)
    if warm is not None and (warm.stopped_by_callback or not cp_sat_fits):
        return _result(problem, mu, seed, params, [warm.solution], bound, _NOT_RUN, clock)
    ticker = _Ticker(progress, clock, warm)
    search = _run_cp_sat(problem, mu, seed, params, bound, warm, ticker, clock, reserve)
    if relax and not search.finished and not ticker.stopped:
        left = clock.remaining(keep=finishing_time(problem))
        routes = relaxation.routes_bound(problem, mu, bound.distance, bound.time, left,
                                         lambda: ticker.go_on(search.solutions, math.inf))
        if routes is not None:
            bound = bound.with_proven(routes)
    plans = [s for s in (search.solution, warm.solution if warm else None) if s is not None]
    return _result(problem, mu, seed, params, plans or [_any_plan(problem, mu, seed, clock)], bound, search, clock)


def _warm_start(problem, mu, seed, params, progress, clock, cp_sat_fits: bool) -> EngineRun | None:
    """A short `lns` run (at most half the time CP-SAT would have) that CP-SAT starts from, or,
    if CP-SAT does not fit in the time, an `lns` run for all of it. It honours the callback
    like any engine run."""
    if problem.num_missions == 0:
        return None
    if not cp_sat_fits:
        return run_engine(problem, "lns", mu, seed, {}, clock.remaining(keep=finishing_time(problem)), None,
                          progress, clock)
    search_time = clock.remaining(keep=finishing_time(problem) + _model_time(problem))
    hint_time = min(params["hint_time"], search_time / 2)
    if hint_time <= 0:
        return None
    return run_engine(problem, "lns", mu, seed, {}, hint_time, None, progress, clock)


def _any_plan(problem: Problem, mu: float, seed: int, clock: Clock) -> Solution:
    """A plan when neither CP-SAT nor a warm start gave one (stopped or out of time at once):
    one draw of `random`, which takes milliseconds."""
    return run_engine(problem, "random", mu, seed, {}, None, 1, None, clock).solution


def _result(problem, mu, seed, params, plans, bound: LowerBound, search: _Search, clock: Clock) -> Result:
    """The cheaper plan by the exact evaluation (CP-SAT's rounding can prefer one that is not
    better), with the better bound, and "optimal" only if that bound proves it."""
    scored = [(objective_of(problem, s, mu), s) for s in plans]
    objective, solution = min(scored, key=lambda pair: pair[0].cost)
    if search.bound is not None:
        bound = bound.with_proven(search.bound)
    return Result(
        solver="exact",
        solution=solution,
        objective=objective,
        seed=seed,
        runtime_s=clock.elapsed(),
        iterations=search.solutions,
        stopped_early=not search.finished,
        params=params,
        bound=bound,
        optimal=proves_optimal(objective.cost, bound),
    )


@dataclass(frozen=True)
class _Search:
    solution: Solution | None
    bound: float | None
    """Proven lower bound on J, when CP-SAT ran to a status that gives one."""
    solutions: int
    finished: bool
    """CP-SAT proved its model optimal: the search ended by itself."""
    status: str


class _Ticker:
    """Reports progress from the calling thread at most every `POLL_S`, and remembers a stop."""

    def __init__(self, progress: ProgressCallback | None, clock: Clock, warm: EngineRun | None) -> None:
        self.progress = progress
        self.clock = clock
        self.base = warm.iterations if warm is not None else 0
        self.last = -math.inf
        self.stopped = False

    def go_on(self, solutions: int, best: float) -> bool:
        """False once the callback asked to stop or the time is up."""
        if self.stopped or self.clock.expired():
            return False
        now = self.clock.elapsed()
        if self.progress is not None and now - self.last >= POLL_S:
            self.last = now
            self.stopped = says_stop(self.progress(Progress(self.base + solutions, None, now, best)))
        return not self.stopped


_NOT_RUN = _Search(None, None, 0, False, "NOT_RUN")


def _run_cp_sat(problem, mu, seed, params, bound: LowerBound, warm: EngineRun | None, ticker: _Ticker,
                clock: Clock, reserve: float) -> _Search:
    """Builds the model, runs CP-SAT in a worker thread until the time left (less what reading
    and checking its plan take, and `reserve` s kept for the relaxation) and reads its plan and
    bound back."""
    hint = warm.solution if warm is not None else None
    best = objective_of(problem, hint, mu).cost if hint is not None else math.inf
    built = _Model.build(problem, mu, bound, hint, lambda: ticker.go_on(0, best))
    if built is None:
        return _NOT_RUN
    solver = new_solver(seed, params["workers"])
    solver.parameters.relative_gap_limit = OPTIMALITY_TOLERANCE / 10  # room for the rounding
    loading = LOAD_S_PER_LITERAL * model_literals(problem.num_drones, problem.num_missions)
    solver.parameters.max_time_in_seconds = clock.remaining(keep=finishing_time(problem) + loading + reserve)
    listener = new_listener()
    status = solve_in_thread(solver, built.model, listener,
                             lambda: ticker.go_on(listener.count, min(best, built.scales.cost(listener.best))),
                             "uvrp-exact-cpsat")
    return built.read(solver, status, listener.count)


class _Model:
    """The CP-SAT model of one instance (see the module docstring) and its variables."""

    def __init__(self, problem: Problem, scales: Scales) -> None:
        from ortools.sat.python import cp_model

        self.problem = problem
        self.scales = scales
        self.model = cp_model.CpModel()
        self.x: dict[tuple[int, int], Any] = {}
        self.arc: list[dict[tuple[int, int], Any]] = []
        self.start: list[Any] = []
        self.dur: list[int] = []
        self.makespan: Any = None

    @staticmethod
    def build(problem: Problem, mu: float, bound: LowerBound, hint: Solution | None, go_on) -> _Model | None:
        """The model, or None if `go_on()` said stop while it was being built."""
        geometry = Geometry(problem)
        built = _Model(problem, Scales.choose(mu, geometry.horizon_s, geometry.max_distance_m))
        built._add_missions(geometry)
        distance_terms = []
        for k in range(problem.num_drones):
            distance_terms += built._add_drone(k, geometry)
            if not go_on():
                return None
        if not built._add_pairs(geometry, go_on):
            return None
        add_objective(built.model, problem, geometry, built.scales, distance_terms, built.makespan,
                      bound.distance, bound.time)
        if hint is not None:
            built._add_hint(hint)
        return built

    def _add_missions(self, g: Geometry) -> None:
        p, s, m = self.problem, self.scales, self.problem.num_missions
        horizon = s.seconds(g.horizon_s) + 1
        self.start = [self.model.NewIntVar(0, horizon, f"start{i}") for i in range(m)]
        self.makespan = self.model.NewIntVar(0, horizon, "makespan")
        self.dur = [s.seconds(d) for d in g.duration_s]
        for i in range(m):
            for k in range(p.num_drones):
                self.x[k, i] = self.model.NewBoolVar(f"x{k}_{i}")
            self.model.Add(sum(self.x[k, i] for k in range(p.num_drones)) == p.required[i])
        # The missions in the air at once need at most n drones.
        self.model.AddCumulative(
            [self.model.NewFixedSizeIntervalVar(self.start[i], self.dur[i], f"mission{i}") for i in range(m)],
            list(p.required), p.num_drones,
        )

    def _add_drone(self, k: int, g: Geometry) -> list:
        """Drone `k`'s circuit and timing; returns its (literal, floored metres) terms."""
        model, m = self.model, self.problem.num_missions
        x = self.x

        def timing(a: int, b: int, lit, leg: int) -> None:
            if a == 0:
                model.Add(self.start[b - 1] >= leg).OnlyEnforceIf(lit)
            elif b == 0:
                model.Add(self.makespan >= self.start[a - 1] + self.dur[a - 1] + leg).OnlyEnforceIf(lit)
            else:
                model.Add(self.start[b - 1] >= self.start[a - 1] + self.dur[a - 1] + leg).OnlyEnforceIf(lit)

        lits, busy, terms = add_route(model, k, [x[k, i] for i in range(m)], g, self.scales, timing)
        # Redundant but strong: a drone flies one mission at a time.
        model.AddNoOverlap([
            model.NewOptionalFixedSizeIntervalVar(self.start[i], self.dur[i], x[k, i], f"fly{k}_{i}") for i in range(m)
        ])
        model.Add(self.makespan >= sum(t * lit for lit, t in busy))
        self.arc.append(lits)
        return terms

    def _add_pairs(self, g: Geometry, go_on) -> bool:
        """Two missions that share a drone (surely so if together they need more than n) run
        one after the other, with at least the straight flight between them in between.
        False if `go_on()` said stop."""
        model, p, m = self.model, self.problem, self.problem.num_missions
        c, n, start, dur = p.required, p.num_drones, self.start, self.dur
        for i in range(m):
            for j in range(i + 1, m):
                first = model.NewBoolVar(f"before{i}_{j}")
                second = model.NewBoolVar(f"after{i}_{j}")
                model.Add(start[j] >= start[i] + dur[i] + self.scales.seconds(g.between_s(i, j))).OnlyEnforceIf(first)
                model.Add(start[i] >= start[j] + dur[j] + self.scales.seconds(g.between_s(j, i))).OnlyEnforceIf(second)
                if c[i] + c[j] > n:
                    model.AddBoolOr([first, second])
                else:
                    for k in range(n):
                        model.AddBoolOr([self.x[k, i].Not(), self.x[k, j].Not(), first, second])
            if not go_on():
                return False
        return True

    def _add_hint(self, hint: Solution) -> None:
        """Hints a full plan (groups, each drone's arcs, floored start times), which is feasible
        in the floored model."""
        ev = evaluate(self.problem, hint)
        member = {(k, i) for i, g in enumerate(hint.drones) for k in g}
        for (k, i), lit in self.x.items():
            self.model.AddHint(lit, (k, i) in member)
        for k, lits in enumerate(self.arc):
            route = [0] + [i + 1 for i in hint.order if (k, i) in member] + [0]
            flown = set(zip(route, route[1:])) if len(route) > 2 else set()
            for key, lit in lits.items():
                self.model.AddHint(lit, key in flown)
        for i, start in enumerate(self.start):
            self.model.AddHint(start, self.scales.seconds(ev.missions[i].start_s))
        self.model.AddHint(self.makespan, self.scales.seconds(ev.objective.time))

    def read(self, solver, status: int, solutions: int) -> _Search:
        """The plan and the bound of a finished or stopped CP-SAT run."""
        from ortools.sat.python import cp_model

        name = solver.StatusName(status)
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            # No plan in time (or, which should not happen, a model with none): the caller keeps
            # its warm-start plan and the engine's bound.
            return _Search(None, None, solutions, False, name)
        n, m = self.problem.num_drones, self.problem.num_missions
        groups = [tuple(k for k in range(n) if solver.BooleanValue(self.x[k, i])) for i in range(m)]
        starts = [solver.Value(s) for s in self.start]
        sequences = [_follow(solver, lits) for lits in self.arc]
        bound = self.scales.cost(solver.BestObjectiveBound()) * (1.0 - FLOAT_SLACK)
        finished = status == cp_model.OPTIMAL
        try:
            order = _order(m, sequences, starts)
        except UvrpError:
            return _Search(None, bound, solutions, finished, "CYCLIC")
        return _Search(Solution(order, groups), bound, solutions, finished, name)


def _follow(solver, lits: dict[tuple[int, int], Any]) -> list[int]:
    """A drone's missions in the order its circuit flies them."""
    succ = {a: b for (a, b), lit in lits.items() if solver.BooleanValue(lit)}
    seq, node = [], succ.get(0, 0)
    while node != 0:
        seq.append(node - 1)
        node = succ[node]
    return seq


def _order(m: int, sequences: list[list[int]], starts: list[int]) -> list[int]:
    """A mission order that keeps every drone's sequence (a topological order of the drones'
    successions, earliest start first). Positive durations make those successions acyclic."""
    preds = [0] * m
    after: list[list[int]] = [[] for _ in range(m)]
    for seq in sequences:
        for a, b in zip(seq, seq[1:]):
            after[a].append(b)
            preds[b] += 1
    ready = [(starts[i], i) for i in range(m) if preds[i] == 0]
    heapq.heapify(ready)
    order = []
    while ready:
        _, i = heapq.heappop(ready)
        order.append(i)
        for j in after[i]:
            preds[j] -= 1
            if preds[j] == 0:
                heapq.heappush(ready, (starts[j], j))
    if len(order) != m:
        raise UvrpError("exact: the drones' sequences wait on each other in a cycle (zero-length missions)")
    return order
