"""Quadrotor dynamics (issue 12): the paper table's four sizes flown by PyFlyt's Crazyflie model
beside the single integrator, on the same plans.

Each instance (held-out seeds 1000, 1001, ...) is planned once by `lns` and flown twice: as
single integrators and as quadrotors (`SimConfig(dynamics="quadrotor")`, whose margin covers
twice the largest tracking error). Per size: payloads delivered, collisions, smallest
separation, jams, time error of each against the prediction, the quadrotors' tracking error
(mean and worst distance from the setpoint), and x real time of the quadrotor runs.

    .venv/bin/python benchmarks/bench_quadrotor.py [--instances 10] [--sizes 3,15 5,25]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import args as argtypes  # noqa: E402
from bench_flight import FAMILIES, FIRST_SEED, instance  # noqa: E402

SIZES = ("3,15", "4,20", "5,25", "5,30")


def fly(job: tuple[str, int]) -> dict:
    import uvrp
    from uvrp.sim import SimConfig, simulate

    size, seed = job
    n, m = map(int, size.split(","))
    problem = instance(FAMILIES[f"table-{n}x{m}"], seed)
    plan = uvrp.solve(problem, "lns", seed=seed, params={"threads": 1})
    point = simulate(problem, plan.solution, seed=seed).report
    quad = simulate(problem, plan.solution, SimConfig(dynamics="quadrotor"), seed=seed).report
    return {"size": size, "seed": seed, "missions": quad.missions, "delivered": quad.delivered,
            "collisions": quad.collisions, "min_sep": quad.min_separation_m, "cut_short": quad.deadlock,
            "jams_fatal": quad.jams_fatal, "jams_cleared": quad.jams_cleared,
            "point_err": point.time_error, "quad_err": quad.time_error, "track_mean": quad.tracking_error_mean_m,
            "track_max": quad.tracking_error_max_m, "margin": quad.margin_m, "sim_s": quad.actual_time_s,
            "wall_s": quad.wall_time_s}


def main() -> None:
    from uvrp.experiments.runners import ProcessRunner

    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=argtypes.count, default=10)
    ap.add_argument("--sizes", nargs="+", default=list(SIZES), choices=list(SIZES))
    ap.add_argument("--workers", type=argtypes.count, default=2)
    ap.add_argument("--first-seed", type=argtypes.seed, default=FIRST_SEED)
    a = ap.parse_args()
    jobs = [(size, a.first_seed + k) for size in a.sizes for k in range(a.instances)]
    rows = ProcessRunner(a.workers).map(fly, jobs, None)
    print(f"{a.instances} instances per size (seeds {a.first_seed}...), one lns plan each, flown as single "
          f"integrators and as PyFlyt quadrotors (margin {1000 * rows[0]['margin']:.0f} mm); x real time of the "
          f"quadrotor runs over {a.workers} worker processes")
    print("| size | delivered | collisions | min sep (m) | cut short | jams fatal / cleared "
          "| time err integrator mean / max | time err quadrotor mean / max | tracking err mean / max (mm) "
          "| x real time |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for size in a.sizes:
        rs = [r for r in rows if r["size"] == size]
        pe, qe = [r["point_err"] for r in rs], [r["quad_err"] for r in rs]
        print(f"| ({size}) | {sum(r['delivered'] for r in rs)}/{sum(r['missions'] for r in rs)} "
              f"| {sum(r['collisions'] for r in rs)} | {min(r['min_sep'] for r in rs):.3f} "
              f"| {sum(r['cut_short'] for r in rs)} | {sum(r['jams_fatal'] for r in rs)} / "
              f"{sum(r['jams_cleared'] for r in rs)} "
              f"| {100 * statistics.mean(pe):+.1f}% / {100 * max(pe):+.1f}% "
              f"| {100 * statistics.mean(qe):+.1f}% / {100 * max(qe):+.1f}% "
              f"| {1000 * statistics.mean(r['track_mean'] for r in rs):.0f} / "
              f"{1000 * max(r['track_max'] for r in rs):.0f} "
              f"| {sum(r['sim_s'] for r in rs) / sum(r['wall_s'] for r in rs):.1f} |")
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
