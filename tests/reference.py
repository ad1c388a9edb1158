"""Slow, obvious re-implementations used as independent oracles in the tests."""

from __future__ import annotations

import itertools
import math

from uvrp import Problem, Solution


def required(problem: Problem) -> list[int]:
    return [max(1, math.ceil(m.weight / problem.capacity - 1e-9)) for m in problem.missions]


def evaluate(problem: Problem, solution: Solution) -> tuple[float, float]:
    """SPEC section 2, line by line."""
    v = problem.speed
    pos = [d.depot for d in problem.drones]
    free = [0.0] * problem.num_drones
    dist = [0.0] * problem.num_drones
    flew = [False] * problem.num_drones
    for i in solution.order:
        m = problem.missions[i]
        group = solution.drones[i]
        arrive = {k: free[k] + math.dist(pos[k], m.pickup) / v for k in group}
        start = max(arrive.values())
        end = start + problem.pickup_time + math.dist(m.pickup, m.delivery) / v + problem.dropoff_time
        for k in group:
            dist[k] += math.dist(pos[k], m.pickup) + math.dist(m.pickup, m.delivery)
            pos[k] = m.delivery
            free[k] = end
            flew[k] = True
    finish = []
    for k, d in enumerate(problem.drones):
        if flew[k]:
            back = math.dist(pos[k], d.depot)
            dist[k] += back
            finish.append(free[k] + back / v)
    return sum(dist), max(finish, default=0.0)


def all_solutions(problem: Problem):
    """Every (order, groups) of a tiny problem."""
    n = problem.num_drones
    groups = [list(itertools.combinations(range(n), c)) for c in required(problem)]
    for order in itertools.permutations(range(problem.num_missions)):
        for choice in itertools.product(*groups):
            yield Solution(order, choice)


def brute_force_optimum(problem: Problem, mu: float) -> float:
    return min(mu * d + (1 - mu) * t for d, t in map(lambda s: evaluate(problem, s), all_solutions(problem)))
