"""What the CP-SAT models (`exact`, and the routes relaxation of `relaxation`) share: their
integer units, the instance's legs, each drone's route as a circuit, and running CP-SAT in a
worker thread that the calling thread can stop.

Integers. CP-SAT works in 64-bit integers. Times are counted in units of `1 / time_unit` s and
distances in units of `1 / distance_unit` m, both powers of two chosen so that the longest
possible makespan and total distance are about 2**30 units; every leg and duration is floored
to its unit. An objective `w_dist * distance + w_time * makespan` has the integer weights
`w_dist = floor(mu * K / distance_unit)`, `w_time = floor((1 - mu) * K / time_unit)`, where the
power of two `K` makes the largest objective about 2**60 (below CP-SAT's int64 limit of 2**63).
Flooring only takes off, so a model never overestimates a plan: CP-SAT's bound divided by `K` is
a lower bound on `J` for the problem as given (less `FLOAT_SLACK` of it for float rounding).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any

from .model import Problem

UNIT_BITS = 30
OBJECTIVE_BITS = 60
FLOAT_SLACK = 1e-12
"""Relative allowance for float rounding in the scaled-back bound."""
POLL_S = 0.1


@dataclass(frozen=True)
class Scales:
    """Units of the integer model (see the module docstring)."""

    time_unit: float
    """Model time units per second (a power of two)."""
    distance_unit: float
    """Model distance units per metre (a power of two)."""
    objective_unit: float
    """Model objective units per unit of J, `K` (a power of two)."""
    w_dist: int
    w_time: int

    @staticmethod
    def choose(mu: float, horizon_s: float, max_distance_m: float) -> Scales:
        time_unit = _power_of_two_below(2.0**UNIT_BITS, horizon_s)
        distance_unit = _power_of_two_below(2.0**UNIT_BITS, max_distance_m)
        largest_cost = mu * max_distance_m + (1.0 - mu) * horizon_s
        k = _power_of_two_below(2.0**OBJECTIVE_BITS, largest_cost)
        # Exact: products and quotients of powers of two and one float; floored, so never above.
        # A quantity that is 0 in every plan (all points in one place, no service time) weighs
        # 0: its unit is 1, not 2^UNIT_BITS over it, and its weight would pass 2^63.
        w_dist = math.floor(mu * k / distance_unit) if max_distance_m > 0.0 else 0
        w_time = math.floor((1.0 - mu) * k / time_unit) if horizon_s > 0.0 else 0
        return Scales(time_unit, distance_unit, k, w_dist, w_time)

    def seconds(self, s: float) -> int:
        return math.floor(s * self.time_unit)

    def metres(self, d: float) -> int:
        return math.floor(d * self.distance_unit)

    def cost(self, objective: float) -> float:
        """A model objective value (or bound) in units of J."""
        return objective / self.objective_unit


def _power_of_two_below(limit: float, value: float) -> float:
    """The largest power of two `u` with `u * value <= limit` (1 for a zero value), within the
    range of floats."""
    if value <= 0.0:
        return 1.0
    ratio = limit / value  # inf for a subnormal value
    return math.ldexp(1.0, 1000 if math.isinf(ratio) else max(-1000, min(1000, math.floor(math.log2(ratio)))))


class Geometry:
    """The instance's legs in metres and seconds (floats), and the longest possible makespan
    and total distance of any plan."""

    def __init__(self, p: Problem) -> None:
        self.p = p
        self.depots = [d.depot for d in p.drones]
        self.pick = [ms.pickup for ms in p.missions]
        self.drop = [ms.delivery for ms in p.missions]
        self.loaded_m = [math.dist(a, b) for a, b in zip(self.pick, self.drop)]
        self.duration_s = [p.pickup_time + p.dropoff_time + d / p.speed for d in self.loaded_m]
        self.span_m = max([math.dist(a, b) for a in self.depots + self.drop for b in self.pick + self.depots] or [0.0])
        # Every plan's mission in position j ends by the sum of the first j durations and j
        # longest empty legs (start times are earliest starts); add the flight home.
        m = p.num_missions
        self.horizon_s = sum(self.duration_s) + (m + 1) * self.span_m / p.speed
        slots = sum(p.required)
        self.max_distance_m = sum(c * d for c, d in zip(p.required, self.loaded_m)) + (slots + p.num_drones) * self.span_m

    def leg_m(self, k: int, a: int, b: int) -> float:
        """Drone k's empty leg from node a to node b (0 its depot, i + 1 mission i)."""
        here = self.depots[k] if a == 0 else self.drop[a - 1]
        there = self.depots[k] if b == 0 else self.pick[b - 1]
        return math.dist(here, there)

    def between_s(self, i: int, j: int) -> float:
        """Seconds from mission i's delivery to mission j's pickup."""
        return math.dist(self.drop[i], self.pick[j]) / self.p.speed


def add_route(model, k: int, flies: list, g: Geometry, s: Scales, on_arc=None) -> tuple[dict, list, list]:
    """Drone `k`'s route as a circuit (`AddCircuit`) over its depot (node 0) and the missions
    it flies (node `i + 1` when `flies[i]`; a mission it skips takes its self-loop).
    `on_arc(a, b, literal, leg_units)` is called for every arc as it is made. Returns the arc
    literals, the (literal, time units) terms whose sum is the drone's own flying and service
    time, and the (literal, distance units) terms of its empty legs."""
    m = len(flies)
    idle = model.NewBoolVar(f"idle{k}")
    model.AddBoolOr(list(flies) + [idle])
    circuit = [(0, 0, idle)]
    lits: dict[tuple[int, int], Any] = {}
    busy = []
    terms = []
    for i in range(m):
        model.AddImplication(flies[i], idle.Not())
        circuit.append((i + 1, i + 1, flies[i].Not()))
        busy.append((flies[i], s.seconds(g.duration_s[i])))
        for a, b in [(0, i + 1), (i + 1, 0)] + [(i + 1, j + 1) for j in range(m) if j != i]:
            lit = model.NewBoolVar(f"arc{k}_{a}_{b}")
            lits[a, b] = lit
            circuit.append((a, b, lit))
            metres = g.leg_m(k, a, b)
            terms.append((lit, s.metres(metres)))
            leg = s.seconds(metres / g.p.speed)
            busy.append((lit, leg))
            if on_arc is not None:
                on_arc(a, b, lit, leg)
    model.AddCircuit(circuit)
    return lits, busy, terms


def add_objective(model, p: Problem, g: Geometry, s: Scales, terms: list, makespan, distance: float,
                  time_bound: float) -> None:
    """The objective `w_dist * distance + w_time * makespan` over the loaded legs and the empty
    legs' `terms`, with bounds `distance` (m) and `time_bound` (s) on `J_dist` and `J_time` as
    cuts."""
    slots = sum(p.required)
    loaded = sum(c * s.metres(d) for c, d in zip(p.required, g.loaded_m))
    most = loaded + (slots + p.num_drones) * s.metres(g.span_m)
    # A variable, not an expression, so that the objective's integers stay within its domain.
    total = model.NewIntVar(0, most, "distance")
    model.Add(total == loaded + sum(d * lit for lit, d in terms))
    # The cuts, loosened by what flooring can take off a plan in the model: under one unit per
    # floored term (loaded legs, empty legs, returns; on a chain of missions, one leg and one
    # duration each), so the optimum's image still satisfies them.
    # (A cut beyond every plan, which no valid bound is, is kept within the integers CP-SAT
    # takes: the model is then infeasible and gives no bound.)
    model.Add(total >= min(s.metres(distance), most + 1) - (2 * slots + p.num_drones + 1))
    model.Add(makespan >= min(s.seconds(time_bound), s.seconds(g.horizon_s) + 2 * p.num_missions + 4) - (2 * p.num_missions + 2))
    model.Minimize(s.w_dist * total + s.w_time * makespan)


def new_listener():
    from ortools.sat.python import cp_model  # imported when needed: it takes a while

    class Listener(cp_model.CpSolverSolutionCallback):
        """Counts CP-SAT's improving solutions (in CP-SAT's threads: keep it short)."""

        def __init__(self) -> None:
            super().__init__()
            self.count = 0
            self.best = math.inf

        def on_solution_callback(self) -> None:
            self.count += 1
            self.best = self.ObjectiveValue()

    return Listener()


UNSTOPPABLE_SUBSOLVERS = ("routing_random_lns", "routing_path_lns", "routing_full_path_lns")
"""CP-SAT's routing neighbourhoods, left out: on a loaded machine one call of
`routing_random_lns` ran for 16 s of wall time (1.7 s of its deterministic time) and answered
neither the time limit nor `StopSearch` until it returned, so `exact --time-limit 2` took 17 s
and Ctrl-C waited for it. Without them, 12 proofs at (3, 8) and (4, 8) took 70 s against 63 s
(within CP-SAT's run-to-run spread there)."""


def new_solver(seed: int, workers: int):
    """A CP-SAT solver as both models use it: seeded, `workers` workers, Ctrl-C left to the
    calling thread, and only subsolvers that stop when asked."""
    from ortools.sat.python import cp_model

    solver = cp_model.CpSolver()
    solver.parameters.random_seed = seed % 2**31
    solver.parameters.num_workers = workers
    solver.parameters.catch_sigint_signal = False
    solver.parameters.ignore_subsolvers.extend(UNSTOPPABLE_SUBSOLVERS)
    return solver


def solve_in_thread(solver, model, listener, go_on, name: str) -> int:
    """`solver.Solve` in a worker thread named `name`; the calling thread polls `go_on()` every `POLL_S`
    and stops the search when it says so. Whatever the calling thread raises meanwhile (a
    KeyboardInterrupt, an error in the callback) stops CP-SAT and its thread before going on."""
    outcome: dict[str, Any] = {}
    # Waited on instead of `Thread.join`: a KeyboardInterrupt inside `join` can leave the thread
    # looking finished while CP-SAT still runs (CPython gh-90882), and the process then aborts
    # at exit ("terminate called without an active exception").
    done = threading.Event()

    def work() -> None:
        try:
            outcome["status"] = solver.Solve(model, listener)
        except BaseException as e:  # handed to the calling thread
            outcome["error"] = e
        finally:
            done.set()

    thread = threading.Thread(target=work, name=name, daemon=True)
    thread.start()
    try:
        stopped = False
        while not done.wait(POLL_S):
            if not stopped and not go_on():
                solver.StopSearch()
                stopped = True
    except BaseException:
        solver.StopSearch()
        done.wait()
        raise
    thread.join()
    if "error" in outcome:
        raise outcome["error"]
    return outcome["status"]
