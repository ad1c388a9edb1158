"""Where the reported gap lies (issue 14): on instances small enough for the exact solver to prove
its optimum, how far `lns` is above the optimum and how far the lower bound is below it.

A result's gap is `(J - bound) / J`. With the optimum J* known, it splits into the plan's part
`(J - J*) / J` and the bound's part `(J* - bound) / J`; the bound's part is shown for
`lower_bound` (with the routes relaxation where the instance is small enough) and for the
engine's bounds alone (with mu = 1: the assignment bound on `J_dist`, which is where the slack
lies at large sizes). Both parts are shares of lns's `J`, so they add up to its gap; where lns
finds the optimum, the bound's part is also its distance below the optimum. Paper preset,
mu = 0.2 (or `--mu`), seeds 3000... (`--first-seed`; the tuning of the routes relaxation looked
at 3000-3005, not at 5000...); `lns` gets `--lns-seconds` on one thread, `exact` (CP-SAT)
`--exact-seconds`.

    .venv/bin/python benchmarks/bench_gap.py [--instances 6] [--sizes 3,8 4,8 4,10] [--mu 0.2]
"""

from __future__ import annotations

import argparse
import statistics

import args as argtypes

FIRST_SEED = 3000


def job(args: tuple[int, int, int, float, float, float]) -> dict:
    import uvrp
    from uvrp.bounds import lower_bound

    n, m, seed, lns_s, exact_s, mu = args
    p = uvrp.generate("paper", n, m, seed)
    lns = uvrp.solve(p, "lns", mu=mu, seed=seed, time_limit=lns_s, params={"threads": 1})
    exact = uvrp.solve(p, "exact", mu=mu, seed=seed, time_limit=exact_s)
    bound = lower_bound(p, mu)
    return {"size": f"{n},{m}", "seed": seed, "lns": lns.cost, "exact": exact.cost, "optimal": exact.optimal,
            "bound": bound.cost, "engine": mu * bound.distance + (1 - mu) * bound.time, "exact_s": exact.runtime_s}


def main() -> None:
    from uvrp.experiments.runners import ProcessRunner

    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=argtypes.count, default=6)
    ap.add_argument("--sizes", nargs="+", type=argtypes.size, default=[(3, 8), (4, 8), (4, 10)])
    ap.add_argument("--lns-seconds", type=argtypes.seconds, default=1.0)
    ap.add_argument("--exact-seconds", type=argtypes.seconds, default=60.0)
    ap.add_argument("--workers", type=argtypes.count, default=1)
    ap.add_argument("--mu", type=argtypes.fraction, default=0.2)
    ap.add_argument("--first-seed", type=argtypes.count, default=FIRST_SEED)
    a = ap.parse_args()
    sizes = a.sizes
    jobs = [(n, m, a.first_seed + k, a.lns_seconds, a.exact_seconds, a.mu) for n, m in sizes for k in range(a.instances)]
    rows = ProcessRunner(a.workers).map(job, jobs)
    print(f"{a.instances} paper-preset instances per size (seeds {a.first_seed}...), mu {a.mu:g}; lns {a.lns_seconds:g} s "
          f"one thread, exact {a.exact_seconds:g} s; over the instances proven optimal")
    print("| size | proven | exact time mean / max (s) | lns above optimum mean / max | "
          "bound's part (J* - bound) / J mean / max | the same, engine's bound alone | share of lns's gap that is the bound's |")
    print("|---|---|---|---|---|---|---|")
    for n, m in sizes:
        rs = [r for r in rows if r["size"] == f"{n},{m}"]
        ok = [r for r in rs if r["optimal"]]
        if not ok:
            print(f"| ({n},{m}) | 0/{len(rs)} | - | - | - | - | - |")
            continue
        plan = [(r["lns"] - r["exact"]) / r["lns"] for r in ok]
        slack = [(r["exact"] - r["bound"]) / r["lns"] for r in ok]
        engine = [(r["exact"] - r["engine"]) / r["lns"] for r in ok]
        share = sum(slack) / max(sum(slack) + sum(plan), 1e-12)
        print(f"| ({n},{m}) | {len(ok)}/{len(rs)} | {statistics.mean(r['exact_s'] for r in ok):.1f} / "
              f"{max(r['exact_s'] for r in ok):.1f} | {100 * statistics.mean(plan):.2f}% / {100 * max(plan):.2f}% "
              f"| {100 * statistics.mean(slack):.1f}% / {100 * max(slack):.1f}% "
              f"| {100 * statistics.mean(engine):.1f}% / {100 * max(engine):.1f}% | {100 * share:.0f}% |")
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
