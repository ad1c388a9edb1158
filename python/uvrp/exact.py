"""`exact`: an OR-Tools CP-SAT model that proves optimality on small instances and otherwise
returns its best plan with a proven lower bound.

Model, per drone `k`: a Boolean `x[k, i]` for "k flies mission i" (`sum_k x[k, i] = c_i`) and a
circuit (`AddCircuit`) over its depot and the missions it flies (a mission it skips takes its
self-loop), so every drone gets a sequence. Each mission has one start time shared by its
whole group; an arc `i -> j` of any drone forces `start_j >= end_i + |y_i - x_j| / v`. A
cyclic wait (a deadlock) would need a cycle of such precedences, which positive durations rule
out. The makespan is at least every drone's return and, a cut that tightens the bound a lot, at
least every drone's own flying and service time.

All distances and durations are floored to integer hundredths of millimetres and milliseconds and the
objective weights floored to integers, so the model never overestimates a plan: CP-SAT's bound,
scaled back, is a valid lower bound on the true `J`. The plan it returns is evaluated exactly.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from .errors import UvrpError
from .bounds import lower_bound
from .evaluation import evaluate
from .model import Problem, Solution

SCALE = 100_000  # hundredths of millimetres and of milliseconds
WEIGHT_SCALE = 1000  # objective weights mu and 1 - mu in thousandths

DEFAULT_PARAMS = {"workers": 2, "hint_time": 0.2, "time_limit": 60.0}


@dataclass(frozen=True)
class ExactOutput:
    solution: Solution | None
    bound: float
    """Proven lower bound on J."""
    optimal: bool
    solutions: int
    runtime_s: float
    status: str


def _floor(x: float) -> int:
    return math.floor(x * SCALE)


def solve_exact(
    problem: Problem,
    mu: float,
    seed: int,
    time_limit: float | None,
    params: dict,
    hint: Solution | None = None,
    progress: Callable[[int, float, float], bool] | None = None,
) -> ExactOutput:
    """`progress(solutions, elapsed_s, best_J)` is called on each improving plan; False stops."""
    from ortools.sat.python import cp_model

    start_clock = time.perf_counter()
    n, m = problem.num_drones, problem.num_missions
    c = problem.required
    v = problem.speed
    depots = [d.depot for d in problem.drones]
    pick = [ms.pickup for ms in problem.missions]
    drop = [ms.delivery for ms in problem.missions]
    service = problem.pickup_time + problem.dropoff_time
    dist = math.dist

    loaded = [dist(pick[i], drop[i]) for i in range(m)]
    dur = [_floor(service + loaded[i] / v) for i in range(m)]
    loaded_int = sum(c[i] * _floor(loaded[i]) for i in range(m))
    # Exactly the float weights the evaluation uses, floored in exact arithmetic.
    # Objective weights: mu in thousandths when it is one (0.2, 0.15, ...: then the model
    # optimises exactly J), else floored, which keeps the model a relaxation.
    if abs(mu * WEIGHT_SCALE - round(mu * WEIGHT_SCALE)) < 1e-9:
        w_dist = round(mu * WEIGHT_SCALE)
        w_time = WEIGHT_SCALE - w_dist
        weight_slack = 1e-9
    else:
        w_dist = math.floor(Fraction(mu) * WEIGHT_SCALE)
        w_time = math.floor(Fraction(1.0 - mu) * WEIGHT_SCALE)
        weight_slack = 0.0

    # Horizon: all missions one after another, each reached by the longest possible empty leg.
    span = max([dist(a, b) for a in depots + drop for b in pick + depots] or [0.0])
    horizon = sum(dur) + (m + 1) * _floor(span / v) + 1

    model = cp_model.CpModel()
    start = [model.NewIntVar(0, horizon, f"start{i}") for i in range(m)]
    makespan = model.NewIntVar(0, horizon, "makespan")
    x = {(k, i): model.NewBoolVar(f"x{k}_{i}") for k in range(n) for i in range(m)}
    for i in range(m):
        model.Add(sum(x[k, i] for k in range(n)) == c[i])
    # arc[k][(a, b)]: drone k flies from node a to node b; node 0 is its depot, i + 1 mission i.
    arc: list[dict[tuple[int, int], object]] = []
    distance_terms = []
    for k in range(n):
        lits: dict[tuple[int, int], object] = {}
        idle = model.NewBoolVar(f"idle{k}")
        model.AddBoolOr([x[k, i] for i in range(m)] + [idle])
        for i in range(m):
            model.AddImplication(x[k, i], idle.Not())
        circuit = [(0, 0, idle)]
        busy = []  # (literal, seconds) whose sum is the drone's own flying and service time
        for i in range(m):
            circuit.append((i + 1, i + 1, x[k, i].Not()))
            busy.append((x[k, i], dur[i]))
            for a, b in [(0, i + 1), (i + 1, 0)] + [(i + 1, j + 1) for j in range(m) if j != i]:
                lit = model.NewBoolVar(f"arc{k}_{a}_{b}")
                lits[a, b] = lit
                circuit.append((a, b, lit))
                here = depots[k] if a == 0 else drop[a - 1]
                there = depots[k] if b == 0 else pick[b - 1]
                d = dist(here, there)
                distance_terms.append((lit, _floor(d)))
                busy.append((lit, _floor(d / v)))
                if a == 0:
                    model.Add(start[b - 1] >= _floor(d / v)).OnlyEnforceIf(lit)
                elif b == 0:
                    model.Add(makespan >= start[a - 1] + dur[a - 1] + _floor(d / v)).OnlyEnforceIf(lit)
                else:
                    model.Add(start[b - 1] >= start[a - 1] + dur[a - 1] + _floor(d / v)).OnlyEnforceIf(lit)
        model.AddCircuit(circuit)
        # Redundant but strong: a drone flies one mission at a time.
        model.AddNoOverlap([
            model.NewOptionalFixedSizeIntervalVar(start[i], dur[i], x[k, i], f"fly{k}_{i}") for i in range(m)
        ])
        model.Add(makespan >= sum(t * lit for lit, t in busy))
        arc.append(lits)
    # Redundant: the missions in the air at once need at most n drones, and every mission
    # ends before the makespan; with the engine's bounds as cuts this lifts CP-SAT's bound.
    model.AddCumulative([model.NewFixedSizeIntervalVar(start[i], dur[i], f"mission{i}") for i in range(m)], list(c), n)
    # Two missions that share a drone (surely so if together they need more than n) run one
    # after the other, with at least the straight flight from one's delivery to the other's
    # pickup in between.
    for i in range(m):
        for j in range(i + 1, m):
            first = model.NewBoolVar(f"before{i}_{j}")
            second = model.NewBoolVar(f"after{i}_{j}")
            model.Add(start[j] >= start[i] + dur[i] + _floor(dist(drop[i], pick[j]) / v)).OnlyEnforceIf(first)
            model.Add(start[i] >= start[j] + dur[j] + _floor(dist(drop[j], pick[i]) / v)).OnlyEnforceIf(second)
            if c[i] + c[j] > n:
                model.AddBoolOr([first, second])
            else:
                for k in range(n):
                    model.AddBoolOr([x[k, i].Not(), x[k, j].Not(), first, second])
    total_distance = loaded_int + sum(d * lit for lit, d in distance_terms)
    # The engine's bounds as cuts, loosened by what flooring can take off a plan in the model:
    # under one unit per floored term (loaded legs, empty legs, returns; on a chain of missions,
    # one leg and one duration each), so the optimum's image still satisfies them.
    bounds = lower_bound(problem, mu)
    slots = sum(c)
    model.Add(total_distance >= _floor(bounds.distance) - (2 * slots + n + 1))
    model.Add(makespan >= _floor(bounds.time) - (2 * m + 2))
    model.Minimize(w_dist * total_distance + w_time * makespan)

    if hint is not None:
        _add_hint(model, problem, hint, x, arc, start, makespan)

    solver = cp_model.CpSolver()
    solver.parameters.random_seed = int(seed) % (2**31)
    solver.parameters.num_workers = int(params["workers"])
    if time_limit is not None:
        solver.parameters.max_time_in_seconds = max(0.0, float(time_limit))
    scale = SCALE * WEIGHT_SCALE

    class Listener(cp_model.CpSolverSolutionCallback):
        def __init__(self) -> None:
            super().__init__()
            self.count = 0

        def on_solution_callback(self) -> None:
            self.count += 1
            if progress is not None and progress(self.count, time.perf_counter() - start_clock, self.ObjectiveValue() / scale) is False:
                self.StopSearch()

    listener = Listener()
    status = solver.Solve(model, listener)
    runtime = time.perf_counter() - start_clock
    name = solver.StatusName(status)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        # No plan in time (or, which should not happen, a model with none): the caller keeps
        # its warm-start plan and the engine's bound.
        return ExactOutput(None, 0.0, False, 0, runtime, name)
    groups = [tuple(k for k in range(n) if solver.BooleanValue(x[k, i])) for i in range(m)]
    starts = [solver.Value(start[i]) for i in range(m)]
    sequences = [_follow(solver, arc[k]) for k in range(n)]
    try:
        order = _order(m, sequences, starts)
    except UvrpError:
        return ExactOutput(None, 0.0, False, listener.count, runtime, "CYCLIC")
    # With mu in thousandths the weights are exact up to float rounding: give that back.
    bound = solver.BestObjectiveBound() / scale * (1 - weight_slack)
    return ExactOutput(Solution(order, groups), bound, status == cp_model.OPTIMAL, listener.count, runtime, name)


def _follow(solver, lits: dict[tuple[int, int], object]) -> list[int]:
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
    import heapq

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


def _add_hint(model, problem: Problem, hint: Solution, x, arc, start, makespan) -> None:
    """Hints a full plan (groups, each drone's arcs, floored start times), which is feasible
    in the floored model."""
    ev = evaluate(problem, hint)
    n, m = problem.num_drones, problem.num_missions
    member = {(k, i) for i, g in enumerate(hint.drones) for k in g}
    for k in range(n):
        for i in range(m):
            model.AddHint(x[k, i], (k, i) in member)
        route = [0] + [i + 1 for i in hint.order if (k, i) in member] + [0]
        flown = set(zip(route, route[1:])) if len(route) > 2 else set()
        for key, lit in arc[k].items():
            model.AddHint(lit, key in flown)
    for i in range(m):
        model.AddHint(start[i], _floor(ev.missions[i].start_s))
    model.AddHint(makespan, _floor(ev.objective.time))
