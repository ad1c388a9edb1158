"""The quadrotor's worst tracking error over a class of references, not a set of plans (issue 12).

A plan reverses direction wherever a carry leaves back the way its approach came, and a chain of
short missions makes a zig-zag: the hardest reference a plan at speed v can ask for. Each row
flies one PyFlyt Crazyflie (`sim.quadrotor`, the flight loop's tracking law) along zig-zags at the
paper's 0.5 m/s: take off, climb to 0.4 m, fly 1 m, then `--turns` reversals `T` seconds apart,
for every T in 0.10, 0.15, ... 1.00 s, along x, along the diagonal xy, climbing diagonally (xz)
and vertically (z); with no hover at a turn, and with the hover `SimConfig` gives a quadrotor at
each pickup and drop (`SETTLE_S`). Printed: the worst error per direction, and overall, against
the half margin the safety argument needs (e <= margin / 2).

    .venv/bin/python benchmarks/bench_tracking.py [--turns 6] [--hovers 0 0.5] [--dts 0.025]
"""

from __future__ import annotations

import argparse

import args as argtypes

SPEED = 0.5
DIRECTIONS = {"x": (1, 0, 0), "xy": (1, 1, 0), "xz": (1, 0, 1), "z": (0, 0, 1)}
PERIODS = tuple(round(0.1 + 0.05 * k, 2) for k in range(19))


def zigzag(direction: tuple[float, float, float], period: float, turns: int, hover: float):
    import numpy as np

    from uvrp.coordination.trajectory import Trajectory
    from uvrp.sim import crazyflie

    d = np.array(direction, float) / np.linalg.norm(direction)
    p = np.array([1.5, 1.5, crazyflie.RADIUS_M])
    times, points = [0.0, 1.0], [p, p]
    up = p + (0, 0, 0.4 - crazyflie.RADIUS_M)
    times += [3.0, 4.0]
    points += [up, up]
    times.append(times[-1] + 1.0 / SPEED)
    points.append(points[-1] + d * 1.0)
    sign = -1
    for _ in range(turns):
        if hover > 0:
            times.append(times[-1] + hover)
            points.append(points[-1])
        times.append(times[-1] + period)
        points.append(points[-1] + sign * d * SPEED * period)
        sign = -sign
    times.append(times[-1] + 2.0)
    points.append(points[-1])
    return Trajectory(tuple(times), tuple(tuple(q) for q in points))


def worst(job: tuple[str, float, int, float, float]) -> tuple[str, float, float, float, float]:
    from uvrp.sim.quadrotor import tracking_error

    name, period, turns, hover, dt = job
    return name, period, hover, dt, tracking_error(zigzag(DIRECTIONS[name], period, turns, hover), dt=dt)


def main() -> None:
    from uvrp.experiments.runners import ProcessRunner
    from uvrp.sim.config import MARGIN_M, SETTLE_S, SimConfig

    ap = argparse.ArgumentParser()
    ap.add_argument("--turns", type=argtypes.count, default=6)
    ap.add_argument("--hovers", type=argtypes.pause, nargs="+", default=[0.0, SETTLE_S["quadrotor"]])
    ap.add_argument("--dts", type=argtypes.pause, nargs="+", default=[SimConfig.dt],
                    help="control periods (s), multiples of 1/120 s")
    ap.add_argument("--workers", type=argtypes.count, default=2)
    a = ap.parse_args()
    jobs = [(name, period, a.turns, hover, dt) for dt in a.dts for hover in a.hovers for name in DIRECTIONS
            for period in PERIODS]
    rows = ProcessRunner(a.workers).map(worst, jobs)
    half = MARGIN_M["quadrotor"] / 2
    print(f"worst tracking error (mm) of zig-zags at {SPEED} m/s, {a.turns} reversals T = {PERIODS[0]}..."
          f"{PERIODS[-1]} s apart; the quadrotor's margin covers {1000 * half:.0f} mm")
    print("| control period (s) | hover at each turn (s) | " + " | ".join(DIRECTIONS)
          + " | worst (at T) | within margin/2 |")
    print("|---|---|" + "---|" * len(DIRECTIONS) + "---|---|")
    for dt in a.dts:
        for hover in a.hovers:
            mine = [r for r in rows if r[2] == hover and r[3] == dt]
            per = [max(r[4] for r in mine if r[0] == name) for name in DIRECTIONS]
            top = max(mine, key=lambda r: r[4])
            print(f"| {dt:g} | {hover:g} | " + " | ".join(f"{1000 * e:.0f}" for e in per)
                  + f" | {1000 * top[4]:.0f} ({top[0]}, {top[1]:g} s) | {'yes' if top[4] <= half else 'no'} |")
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
