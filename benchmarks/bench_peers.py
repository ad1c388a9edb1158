"""Peers on the one-drone special case (issue 14): PyVRP (HGS) and OR-Tools routing (guided local
search) beside `lns`, at equal time, one thread each, every plan scored by uvrp's own evaluation.

With every weight set to the capacity, each payload needs one drone and the problem is a
multi-depot asymmetric routing problem that both peers express exactly: a mission is a node
whose visit costs its pickup-to-delivery leg (added to every arc into it), each drone starts and
ends at its own depot. For mu = 1 the objective is the total distance (PyVRP and OR-Tools); for
mu = 0.2 it has the makespan, which OR-Tools expresses with a time dimension's global span cost
(PyVRP has no min-max objective).

Install the peers first: `.venv/bin/pip install -e '.[peers]'` (PyVRP; OR-Tools is a dependency).

    .venv/bin/python benchmarks/bench_peers.py [--instances 3] [--sizes 4,60 8,100 20,300] [--budgets 2 10]
        [--mus 1 0.2]

OR-Tools may find no first plan within a short time on a busy machine; the table says so.
"""

from __future__ import annotations

import argparse
import math
import statistics

import args as argtypes

#: Held-out instance seeds start here.
FIRST_SEED = 2000
#: Integer distances for the peers: millimetres.
SCALE = 1000


def one_drone(n: int, m: int, seed: int):
    import uvrp

    p = uvrp.generate("paper", n, m, seed)
    return p.replace(missions=tuple(ms.__class__(ms.pickup, ms.delivery, p.capacity) for ms in p.missions))


def _ends(p):
    """Where each node starts and ends: depots, then missions (pickup in, delivery out)."""
    starts = [d.depot for d in p.drones] + [ms.pickup for ms in p.missions]
    ends = [d.depot for d in p.drones] + [ms.delivery for ms in p.missions]
    carry = [0.0] * p.num_drones + [math.dist(ms.pickup, ms.delivery) for ms in p.missions]
    return starts, ends, carry


def _arc(p):
    starts, ends, carry = _ends(p)
    size = len(starts)
    return [[0 if a == b else round(SCALE * (math.dist(ends[a], starts[b]) + carry[b])) for b in range(size)]
            for a in range(size)]


def _solution(p, routes: list[list[int]]):
    """A uvrp solution from per-drone mission lists (one drone each: any interleaving of the
    routes is the same plan)."""
    import uvrp

    order = [i for route in routes for i in route]
    drones = [None] * p.num_missions
    for k, route in enumerate(routes):
        for i in route:
            drones[i] = (k,)
    return uvrp.Solution(tuple(order), tuple(drones))


def pyvrp_plan(p, seconds: float, seed: int):
    from pyvrp import Model
    from pyvrp.stop import MaxRuntime

    arc = _arc(p)
    model = Model()
    starts, _, _ = _ends(p)
    locations = [model.add_location(x=round(SCALE * x), y=round(SCALE * y)) for x, y in starts]
    depots = [model.add_depot(locations[k]) for k in range(p.num_drones)]
    for k in range(p.num_drones):
        model.add_vehicle_type(num_available=1, start_depot=depots[k], end_depot=depots[k])
    for i in range(p.num_missions):
        model.add_client(locations[p.num_drones + i])
    for a, la in enumerate(locations):
        for b, lb in enumerate(locations):
            model.add_edge(la, lb, distance=arc[a][b])
    result = model.solve(stop=MaxRuntime(seconds), seed=seed, display=False)
    routes = [[] for _ in range(p.num_drones)]
    for route in result.best.routes():
        routes[route.vehicle_type()] = [a.idx for a in route if a.is_client()]
    return _solution(p, routes)


def ortools_plan(p, seconds: float, mu: float):
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    arc = _arc(p)
    n = p.num_drones
    manager = pywrapcp.RoutingIndexManager(len(arc), n, list(range(n)), list(range(n)))
    routing = pywrapcp.RoutingModel(manager)
    # J * 10 * SCALE in integers: 10 mu per millimetre flown, 10 (1 - mu) per millisecond of makespan.
    dist_w, time_w = round(10 * mu), round(10 * (1 - mu))
    cost = routing.RegisterTransitCallback(lambda i, j: dist_w * arc[manager.IndexToNode(i)][manager.IndexToNode(j)])
    routing.SetArcCostEvaluatorOfAllVehicles(cost)
    if time_w:
        travel = routing.RegisterTransitCallback(
            lambda i, j: round(arc[manager.IndexToNode(i)][manager.IndexToNode(j)] / p.speed))  # ms
        routing.AddDimension(travel, 0, 10**12, True, "time")
        routing.GetDimensionOrDie("time").SetGlobalSpanCostCoefficient(time_w)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.GLOBAL_CHEAPEST_ARC
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(round(1000 * seconds))
    found = routing.SolveWithParameters(params)
    if found is None:
        return None  # no first plan within the time
    routes = []
    for k in range(n):
        route, index = [], found.Value(routing.NextVar(routing.Start(k)))
        while not routing.IsEnd(index):
            route.append(manager.IndexToNode(index) - n)
            index = found.Value(routing.NextVar(index))
        routes.append(route)
    return _solution(p, routes)


def lns_plan(p, seconds: float, mu: float, seed: int):
    import uvrp

    return uvrp.solve(p, "lns", mu=mu, seed=seed, time_limit=seconds, params={"threads": 1}).solution


def job(args: tuple[int, int, int, float, float]) -> dict:
    import uvrp

    n, m, seed, mu, seconds = args
    p = one_drone(n, m, seed)
    plans = {"lns": lns_plan(p, seconds, mu, seed), "ortools": ortools_plan(p, seconds, mu)}
    if mu == 1.0:
        plans["pyvrp"] = pyvrp_plan(p, seconds, seed)
    return {"size": f"{n},{m}", "seed": seed, "mu": mu, "seconds": seconds,
            **{name: None if s is None else uvrp.evaluate(p, s, mu).objective.cost for name, s in plans.items()}}


def main() -> None:
    from uvrp.experiments.runners import ProcessRunner

    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=argtypes.count, default=3)
    ap.add_argument("--sizes", nargs="+", type=argtypes.size, default=[(4, 60), (8, 100), (20, 300)])
    ap.add_argument("--budgets", nargs="+", type=argtypes.seconds, default=[2.0, 10.0])
    ap.add_argument("--workers", type=argtypes.count, default=2)
    ap.add_argument("--mus", nargs="+", type=float, default=[1.0, 0.2], choices=[1.0, 0.2])
    a = ap.parse_args()
    sizes = a.sizes
    jobs = [(n, m, FIRST_SEED + k, 1.0, t) for n, m in sizes for k in range(a.instances) for t in a.budgets
            if 1.0 in a.mus]
    jobs += [(n, m, FIRST_SEED + k, 0.2, max(a.budgets)) for n, m in sizes for k in range(a.instances)
             if 0.2 in a.mus]
    rows = ProcessRunner(a.workers).map(job, jobs)
    print(f"{a.instances} one-drone paper-preset instances per size (seeds {FIRST_SEED}...), one thread per "
          "solver, equal wall time; J from uvrp's evaluation; ratios per instance, mean [min, max]")
    print("| mu | size | time (s) | lns / PyVRP | lns / OR-Tools | PyVRP best of 3 |")
    print("|---|---|---|---|---|---|")
    for mu in a.mus:
        for n, m in sizes:
            for t in (a.budgets if mu == 1.0 else [max(a.budgets)]):
                rs = [r for r in rows if r["mu"] == mu and r["size"] == f"{n},{m}" and r["seconds"] == t]
                vs_or = [r["lns"] / r["ortools"] for r in rs if r["ortools"] is not None]
                missing = len(rs) - len(vs_or)

                def cell(xs, missing=0):
                    text = f"{statistics.mean(xs):.4f} [{min(xs):.4f}, {max(xs):.4f}]" if xs else "-"
                    return text + (f" ({missing} without a plan)" if missing else "")

                if mu == 1.0:
                    vs_pv = [r["lns"] / r["pyvrp"] for r in rs]
                    best = sum(r["pyvrp"] <= min(r["lns"], r["ortools"] or math.inf) + 1e-9 for r in rs)
                    print(f"| {mu:g} | ({n},{m}) | {t:g} | {cell(vs_pv)} | {cell(vs_or, missing)} | {best}/{len(rs)} |")
                else:
                    print(f"| {mu:g} | ({n},{m}) | {t:g} | - | {cell(vs_or, missing)} | - |")
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
