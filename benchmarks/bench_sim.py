"""Simulation speed: how much faster than real time the headless PyBullet simulation with its
coordination flies plans of one size (default n=5, m=25), on one core (issue 4 target: at least 5x;
issue 11: 50x at (5, 25), 20x at (10, 40); issue 12, quadrotor dynamics: 2x at (5, 25)).

With `--dynamics quadrotor` the first run of the process also pays PyFlyt's one-time compilation
of its controllers (numba, about 10 s): that run is reported, and left out of the mean and worst.

Run: .venv/bin/python benchmarks/bench_sim.py [--trials T] [--size N,M] [--dynamics quadrotor]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from statistics import fmean

import args as argtypes
from uvrp import generate, solve
from uvrp.experiments.sim_vs_predicted import DEPOT_SEPARATION_M
from uvrp.sim import SimConfig, simulate


def run(trials: int = 3, size: tuple[int, int] = (5, 25), dynamics: str = "integrator") -> float:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core
    factors, walls = [], []
    for solver in ("saga", "lns"):
        for t in range(trials):
            p = generate("paper", *size, seed=t, min_depot_separation=DEPOT_SEPARATION_M)
            plan = solve(p, solver, seed=t, params={"threads": 1} if solver == "lns" else None)
            r = simulate(p, plan.solution, SimConfig(dynamics=dynamics), seed=t).report
            first = dynamics == "quadrotor" and not walls
            if not first:
                factors.append(r.realtime_factor)
            walls.append(r.wall_time_s)
            print(f"{solver} instance {t}: simulated {r.actual_time_s:.1f} s in {r.wall_time_s:.2f} s wall "
                  f"= {r.realtime_factor:.1f}x real time ({r.plans} legs planned, {r.fallbacks} with vertical "
                  f"climbs, {r.planning_time_s:.2f} s planning)" + (" (with the one-time compilation)" if first else ""))
    print(f"{size}, {dynamics}: mean {fmean(factors):.1f}x, worst {min(factors):.1f}x faster than real time on one core")
    print(f"machine: {platform.machine()} python {sys.version.split()[0]}")
    print(argtypes.command())
    return min(factors)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=argtypes.count, default=3)
    ap.add_argument("--size", type=argtypes.size, default=(5, 25), help="N,M")
    ap.add_argument("--dynamics", choices=("integrator", "quadrotor"), default="integrator")
    a = ap.parse_args()
    run(a.trials, a.size, a.dynamics)


if __name__ == "__main__":
    argtypes.run(main)
