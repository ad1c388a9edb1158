"""Can cuts tighten the distance bound? The LP of the engine's assignment, with cuts (issue 14).

The bound on `J_dist` is the assignment of leg starts (each depot, each slot's delivery) to leg
ends (each slot's pickup, each depot), which allows cycles: a "drone" flying round missions that
never leaves a depot. This measures the LP of that assignment and how much it rises with:
- cycle inequalities: with `y_ji` = "j flies before i", an arc j -> i carries at most
  `min(c_i, c_j)` drones and only if `y_ji`, and no cycle of missions can all precede each other,
  so `sum over a cycle of x / min(c) <= length - 1`; separated by shortest paths on
  `1 - x / min(c)`, as many rounds as asked;
- `--commodities`: one flow per depot, so each drone comes home to its own depot (small sizes:
  `n * m^2` variables).

The LP is solved by SciPy's HiGHS (SciPy comes with PyFlyt and cflib). The paper's loaded legs
are added back, so every figure is a bound on `J_dist` itself, in metres.

    .venv/bin/python benchmarks/bench_lp_bound.py [--size 8,100] [--seed 10] [--rounds 60] [--commodities]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import args as argtypes


def _model(p):
    """Arcs (start row, end column), their metres, the equality system and the loaded metres."""
    from scipy.sparse import csr_matrix

    n, m = p.num_drones, p.num_missions
    depots = np.array([d.depot for d in p.drones])
    x = np.array([q.pickup for q in p.missions])
    y = np.array([q.delivery for q in p.missions])
    c = np.array(p.required)
    arcs, cost = [], []
    for k in range(n):  # rows 0..n-1: depots; columns 0..m-1: pickups, m..m+n-1: depots
        arcs += [(k, i) for i in range(m)] + [(k, m + k)]
        cost += list(np.hypot(*(depots[k] - x).T)) + [0.0]
    for j in range(m):  # rows n..n+m-1: deliveries
        arcs += [(n + j, i) for i in range(m) if i != j] + [(n + j, m + k) for k in range(n)]
        legs = np.hypot(*(y[j] - x).T)
        cost += [legs[i] for i in range(m) if i != j] + list(np.hypot(*(y[j] - depots).T))
    arcs, cost = np.array(arcs), np.array(cost)
    a = len(arcs)
    equal = csr_matrix((np.ones(2 * a), (np.concatenate([arcs[:, 0], n + m + arcs[:, 1]]), np.tile(np.arange(a), 2))),
                       shape=(2 * (n + m), a))
    supply = np.concatenate([np.ones(n), c, c, np.ones(n)])
    loaded = float(sum(c * np.hypot(*(x - y).T)))
    return arcs, cost, equal, supply, loaded, c


def with_cycle_cuts(p, rounds: int) -> list[tuple[int, float, int]]:
    """(round, LP bound on J_dist, cuts so far) after each round of cycle cuts."""
    from scipy.optimize import linprog
    from scipy.sparse import csr_matrix, vstack
    from scipy.sparse.csgraph import shortest_path

    n, m = p.num_drones, p.num_missions
    arcs, cost, equal, supply, loaded, c = _model(p)
    between = -np.ones((m, m), int)  # the arc from delivery j to pickup i
    inner = (arcs[:, 0] >= n) & (arcs[:, 1] < m)
    between[arcs[inner, 0] - n, arcs[inner, 1]] = np.where(inner)[0]
    cap = np.minimum.outer(c, c).astype(float)
    cuts, limits, seen, out = [], [], set(), []
    for r in range(rounds + 1):
        lp = linprog(cost, A_ub=vstack(cuts).tocsr() if cuts else None, b_ub=limits or None, A_eq=equal,
                     b_eq=supply, bounds=(0, None), method="highs")
        if lp.status != 0:
            raise SystemExit(f"error: HiGHS did not solve the LP ({lp.message})")
        out.append((r, lp.fun + loaded, len(cuts)))
        w = np.zeros((m, m))
        w[between >= 0] = lp.x[between[between >= 0]] / cap[between >= 0]
        dist, pred = shortest_path(csr_matrix(np.where(w > 1e-7, np.maximum(1 - w, 1e-12), 0.0)), return_predecessors=True)
        added = 0
        for i in range(m):
            back = np.where(w[:, i] > 1e-7)[0]  # arcs j -> i closing a cycle through i
            if r == rounds or len(back) == 0:
                continue
            length = dist[i, back] + np.maximum(1 - w[back, i], 0)
            j = back[int(np.argmin(length))]
            if length.min() >= 1 - 1e-6:
                continue
            path = [j]
            while path[-1] != i:
                path.append(pred[i, path[-1]])
            cycle = frozenset(zip(path[::-1], path[-2::-1])) | {(j, i)}
            if cycle in seen:
                continue
            seen.add(cycle)
            row = np.zeros(len(cost))
            for u, v in cycle:
                row[between[u, v]] = 1 / cap[u, v]
            cuts.append(csr_matrix(row))
            limits.append(len(cycle) - 1.0)
            added += 1
        if added == 0:
            break
    return out


def with_commodities(p) -> float:
    """The LP bound on J_dist with one flow per depot (each drone home to its own)."""
    from scipy.optimize import linprog
    from scipy.sparse import coo_matrix

    n, m = p.num_drones, p.num_missions
    depots = np.array([d.depot for d in p.drones])
    x = np.array([q.pickup for q in p.missions])
    y = np.array([q.delivery for q in p.missions])
    c = np.array(p.required)
    legs = np.hypot(*(y[:, None, :] - x[None, :, :]).transpose(2, 0, 1))
    jj, ii = np.where(~np.eye(m, dtype=bool))
    rows, cols, costs = [], [], []  # rows: cover i (m), conserve k at i (n m), leave depot k (n)
    var = 0
    for k in range(n):
        conserve = m + k * m
        for i in range(m):  # depot k -> pickup i
            rows += [i, conserve + i, m + n * m + k]
            cols += [var] * 3
            costs.append(np.hypot(*(depots[k] - x[i])))
            var += 1
        rows.append(m + n * m + k)  # depot k stays home
        cols.append(var)
        costs.append(0.0)
        var += 1
        block = np.arange(var, var + len(jj))  # delivery j -> pickup i
        rows += list(ii) + list(conserve + ii) + list(conserve + jj)
        cols += list(block) * 3
        costs += list(legs[jj, ii])
        var += len(jj)
        home = np.arange(var, var + m)  # delivery j -> depot k
        rows += list(conserve + np.arange(m))
        cols += list(home)
        costs += list(np.hypot(*(y - depots[k]).T))
        var += m
    values = []
    for k in range(n):  # +1 into a mission, -1 out of it, in the conservation rows
        values += [1, 1, 1] * m + [1] + [1] * len(jj) + [1] * len(jj) + [-1] * len(jj) + [-1] * m
    system = coo_matrix((values, (rows, cols)), shape=(m + n * m + n, var)).tocsr()
    lp = linprog(np.array(costs), A_eq=system, b_eq=np.concatenate([c, np.zeros(n * m), np.ones(n)]),
                 bounds=(0, None), method="highs")
    if lp.status != 0:
        raise SystemExit(f"error: HiGHS did not solve the LP ({lp.message})")
    return lp.fun + float(sum(c * np.hypot(*(x - y).T)))


def main() -> None:
    import uvrp
    from uvrp.bounds import lower_bound

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=argtypes.size, default=(8, 100))
    ap.add_argument("--seed", type=argtypes.seed, default=10)
    ap.add_argument("--rounds", type=argtypes.count_or_none, default=60, help="rounds of cycle cuts (0: none)")
    ap.add_argument("--commodities", action="store_true", help="also the LP with one flow per depot (small sizes)")
    a = ap.parse_args()
    n, m = a.size
    if m > 400 or (a.commodities and n * m * m > 2_000_000):
        ap.error("argument --size: the LP is dense (m^2 arcs, n m^2 with --commodities): at most m = 400, "
                 "and n m^2 <= 2,000,000 with --commodities")
    p = uvrp.generate("paper", n, m, a.seed)
    print(f"paper ({n}, {m}), seed {a.seed}: bounds on J_dist (m)")
    print("| what | bound | cuts |\n|---|---|---|")
    print(f"| the engine's assignment bound | {lower_bound(p, 1.0).distance:.3f} | - |")
    start = time.monotonic()
    rounds = with_cycle_cuts(p, a.rounds)
    for r, bound, cuts in rounds:
        if r % 10 == 0 or (r, bound, cuts) == rounds[-1]:
            print(f"| LP after {r} rounds of cycle cuts | {bound:.3f} | {cuts} |")
    print(f"\n(the LP and its cuts: {time.monotonic() - start:.1f} s)")
    if a.commodities:
        start = time.monotonic()
        print(f"LP with one flow per depot: {with_commodities(p):.3f} ({time.monotonic() - start:.1f} s)")
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
