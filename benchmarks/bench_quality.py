"""Solution quality, side by side on the same instances in one run (issue 3).

1. Equal wall time: on each size of the paper's table, SAGA runs its paper configuration; its
   wall time then becomes the time limit of `lns` (two threads, its default, and one thread)
   and of `random` (unbounded population). Mean J, J_time, J_dist and gap to the lower bound.
2. Fixed 10 s: the same solvers, each given 10 s (SAGA keeps alternating, RA keeps drawing).
3. Tiny instances (n=3, m=6): `exact` proves the optimum; does `lns` (1 s) find it?
4. `exact` on n=4, m=8: time to prove optimality (target: within 60 s).

Targets: lns mean J <= 0.7 x saga's on every size at equal time; lns finds the proven optimum
on >= 95% of the tiny instances.

Run: .venv/bin/python benchmarks/bench_quality.py [--instances K] [--long-instances L]
     [--long-seconds S] [--tiny T] [--exact8 E]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from statistics import fmean

import args as argtypes
from uvrp import generate, solve
from uvrp.experiments.table2 import SIZES, derived_seed

FOREVER = {"random": {"population": 10**12}, "saga": {"alternations": 10**9}}


def _row(r) -> tuple[float, float, float, float]:
    return (r.cost, r.objective.time, r.objective.distance, r.gap)


def _table(title: str, rows: dict, solvers: list[str], ratio_to: str = "saga") -> None:
    print(f"\n### {title}\n")
    print("| n, m | solver | J | J_time (s) | J_dist (m) | gap to bound | J / saga |")
    print("|---|---|---|---|---|---|---|")
    for size, per in rows.items():
        base = fmean(x[0] for x in per[ratio_to])
        for s in solvers:
            vals = per[s]
            j, t, d, g = (fmean(x[i] for x in vals) for i in range(4))
            print(f"| {size[0]}, {size[1]} | {s} | {j:.2f} | {t:.2f} | {d:.2f} | {100 * g:.1f}% | {j / base:.3f} |")


def equal_time(instances: int, seed: int) -> None:
    solvers = ["random", "saga", "lns", "lns-1thread"]
    rows = {}
    for n, m in SIZES:
        per = {s: [] for s in solvers}
        times = []
        for k in range(instances):
            p = generate("paper", n, m, derived_seed(seed, n, m, k))
            sseed = derived_seed(seed, n, m, k, 1)
            saga = solve(p, "saga", seed=sseed)
            t = saga.runtime_s
            times.append(t)
            per["saga"].append(_row(saga))
            per["random"].append(_row(solve(p, "random", seed=sseed, time_limit=t, params=FOREVER["random"])))
            per["lns"].append(_row(solve(p, "lns", seed=sseed, time_limit=t)))
            per["lns-1thread"].append(_row(solve(p, "lns", seed=sseed, time_limit=t, params={"threads": 1})))
        rows[(n, m)] = per
        print(f"  ({n},{m}) done, SAGA time {fmean(times):.3f} s", file=sys.stderr, flush=True)
    _table(f"Equal wall time (SAGA's paper-configuration time per instance), {instances} instances per size",
           rows, solvers)


def fixed_time(instances: int, seconds: float, seed: int) -> None:
    solvers = ["random", "saga", "lns"]
    rows = {}
    for n, m in SIZES:
        per = {s: [] for s in solvers}
        for k in range(instances):
            p = generate("paper", n, m, derived_seed(seed, n, m, k))
            sseed = derived_seed(seed, n, m, k, 1)
            for s in solvers:
                per[s].append(_row(solve(p, s, seed=sseed, time_limit=seconds, params=FOREVER.get(s))))
        rows[(n, m)] = per
        print(f"  ({n},{m}) done", file=sys.stderr, flush=True)
    _table(f"Fixed {seconds:g} s per solver, {instances} instances per size", rows, solvers)


def tiny(count: int, seed: int) -> None:
    found, lns_times, exact_times, unproven = 0, [], [], 0
    for k in range(count):
        p = generate("paper", 3, 6, derived_seed(seed, 3, 6, k))
        ex = solve(p, "exact", seed=k, params={"hint_time": 0.0})
        if not ex.optimal:
            unproven += 1
            continue
        exact_times.append(ex.runtime_s)
        r = solve(p, "lns", seed=k, time_limit=1.0)
        lns_times.append(r.runtime_s)
        # "Optimal" means within 1e-6 of J (the exact solver's tolerance), so "equal" allows that much.
        if r.cost <= ex.cost * (1 + 1e-6):
            found += 1
    proven = count - unproven
    print(f"\n### Tiny instances (n=3, m=6), {count} instances\n")
    print(f"- exact proved the optimum on {proven}/{count} (mean {fmean(exact_times):.2f} s, max {max(exact_times):.2f} s,"
          " CP-SAT alone, no warm start)")
    print(f"- lns (time limit 1 s) found it on {found}/{proven} = {100 * found / max(proven, 1):.0f}% (target >= 95%)")


def exact8(count: int, seed: int) -> None:
    times, proven = [], 0
    for k in range(count):
        p = generate("paper", 4, 8, derived_seed(seed, 4, 8, k))
        r = solve(p, "exact", seed=k, time_limit=60.0)
        times.append(r.runtime_s)
        proven += r.optimal
    print(f"\n### exact on n=4, m=8, {count} instances, 60 s limit\n")
    print(f"- proven optimal: {proven}/{count}; time mean {fmean(times):.1f} s, max {max(times):.1f} s (target: within 60 s)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=argtypes.count_or_none, default=10)
    ap.add_argument("--long-instances", type=argtypes.count_or_none, default=3)
    ap.add_argument("--long-seconds", type=argtypes.seconds, default=10.0)
    ap.add_argument("--tiny", type=argtypes.count_or_none, default=50)
    ap.add_argument("--exact8", type=argtypes.count_or_none, default=10)
    ap.add_argument("--seed", type=argtypes.seed, default=0)
    a = ap.parse_args()
    if not (a.instances or a.tiny or a.exact8 or a.long_instances):
        ap.error("nothing to run: --instances, --tiny, --exact8 and --long-instances are all 0")
    started = time.strftime("%Y-%m-%d")
    print(f"## Quality benchmark ({started}, {platform.machine()}, python {sys.version.split()[0]})")
    if a.instances:
        equal_time(a.instances, a.seed)
    if a.tiny:
        tiny(a.tiny, a.seed)
    if a.exact8:
        exact8(a.exact8, a.seed)
    if a.long_instances:
        fixed_time(a.long_instances, a.long_seconds, a.seed)
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
