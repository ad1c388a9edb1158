"""Evaluation throughput: full evaluations per second of one (n=20, m=300) solution, one core.

Target (issue 2): one full evaluation in at most 2 microseconds.
Run: .venv/bin/python benchmarks/bench_evaluate.py
"""

from __future__ import annotations

import argparse
import platform
import random
import sys

import args as argtypes
from uvrp import _engine, generate


def run(drones: int = 20, missions: int = 300, repeats: int = 200_000, rounds: int = 5) -> float:
    problem = generate("paper", drones, missions, seed=0)
    rng = random.Random(0)
    order = list(range(missions))
    rng.shuffle(order)
    groups = [rng.sample(range(drones), c) for c in problem.required]
    _engine.time_evaluations(problem.engine, order, groups, repeats // 10)  # warm up
    best = min(_engine.time_evaluations(problem.engine, order, groups, repeats) for _ in range(rounds))
    per_eval_us = best / repeats * 1e6
    print(f"evaluate (n={drones}, m={missions}): {per_eval_us:.3f} us per evaluation, "
          f"{1e6 / per_eval_us:,.0f} evaluations/s on one core (best of {rounds} x {repeats:,})")
    print(f"machine: {platform.machine()} {platform.processor() or ''} python {sys.version.split()[0]}")
    print(argtypes.command())
    return per_eval_us


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    run()


if __name__ == "__main__":
    argtypes.run(main)
