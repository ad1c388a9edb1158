"""SAGA wall time with the paper's parameters, one core, for each size of the paper's table.

Target (issue 2): at most 1 second at (n=20, m=300).
Run: .venv/bin/python benchmarks/bench_saga.py [--instances K]
"""

from __future__ import annotations

import argparse
from statistics import fmean

import args as argtypes
from uvrp import generate, solve
from uvrp.experiments.table2 import SIZES


def run(instances: int = 5) -> dict[tuple[int, int], float]:
    times = {}
    print("| n, m | SAGA wall time (s), mean of %d | evaluations/s implied |" % instances)
    print("|---|---|---|")
    for n, m in SIZES:
        runs = [solve(generate("paper", n, m, seed=k), "saga", seed=k) for k in range(instances)]
        t = fmean(r.runtime_s for r in runs)
        # GA: 3 x 200 generations x 60 children; SA: 3 x 500 steps x 50 members; plus the first 50.
        evals = 3 * 200 * 60 + 3 * 500 * 50 + 50
        times[(n, m)] = t
        print(f"| {n}, {m} | {t:.3f} | {evals / t:,.0f} |")
    print(argtypes.command())
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", type=argtypes.count, default=5)
    run(ap.parse_args().instances)


if __name__ == "__main__":
    argtypes.run(main)
