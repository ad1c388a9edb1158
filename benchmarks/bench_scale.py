"""Scale: does `solve(time_limit=T)` keep its limit, and what does it cost, up to 10,000 missions?

For each size and solver, one fresh process (so peak memory is that solve's own) generates the
paper-preset instance, solves it with the time limit, and reports: the call's wall time against
T, peak resident memory, the first progress callback, iterations per second, J and the gap to
the bound. A second run per size sends the progress callback's stop (what Ctrl-C does in the
CLI) after 2 s and measures how long the solver takes to return.

    .venv/bin/python benchmarks/bench_scale.py [--time-limit 5] [--solvers lns saga random]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import args as argtypes
from uvrp.engine_solvers import ENGINE_SOLVERS
from uvrp.errors import UvrpError

HERE = Path(__file__).resolve().parent

SIZES = ((20, 300), (50, 1000), (100, 3000), (100, 10000))


def worker(n: int, m: int, solver: str, time_limit: float, stop_after: float | None) -> dict:
    import uvrp

    problem = uvrp.generate("paper", drones=n, missions=m, seed=1)
    clock = time.perf_counter()
    first: list[float] = []

    def progress(p: uvrp.Progress) -> bool:
        now = time.perf_counter() - clock
        if not first:
            first.append(now)
        return stop_after is None or now < stop_after

    result = uvrp.solve(problem, solver, seed=1, time_limit=time_limit, progress=progress)
    wall = time.perf_counter() - clock
    return {"n": n, "m": m, "solver": solver, "time_limit": time_limit, "stop_after": stop_after,
            "wall_s": wall, "runtime_s": result.runtime_s, "first_progress_s": first[0] if first else None,
            "iterations": result.iterations, "cost": result.cost, "gap": result.gap,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def run_one(n: int, m: int, solver: str, time_limit: float, stop_after: float | None) -> dict:
    code = (f"import json, sys; sys.path.insert(0, {str(HERE)!r}); import bench_scale as b; "
            f"print(json.dumps(b.worker({n}, {m}, {solver!r}, {time_limit}, {stop_after})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if out.returncode != 0:
        last = (out.stderr.strip().splitlines() or [f"exit code {out.returncode}"])[-1]
        raise UvrpError(f"({n}, {m}) {solver}: the solving process failed: {last}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--time-limit", type=argtypes.seconds, default=5.0)
    ap.add_argument("--solvers", nargs="+", default=["lns", "saga", "random"], choices=ENGINE_SOLVERS)
    ap.add_argument("--stop-after", type=argtypes.seconds, default=2.0, help="seconds before the stop request")
    a = ap.parse_args()
    if a.stop_after >= a.time_limit:
        ap.error("--stop-after must be shorter than --time-limit (the stop is sent during the solve)")
    print(f"time limit {a.time_limit:g} s; stop request after {a.stop_after:g} s")
    print("| n | m | solver | wall (s) | over T (s) | first progress (s) | peak MB | it/s | J | gap | stop answered after (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n, m in SIZES:
        for solver in a.solvers:
            r = run_one(n, m, solver, a.time_limit, None)
            s = run_one(n, m, solver, a.time_limit, a.stop_after)
            rate = r["iterations"] / max(r["runtime_s"], 1e-9)
            first = "-" if r["first_progress_s"] is None else f"{r['first_progress_s']:.2f}"
            print(f"| {n} | {m} | {solver} | {r['wall_s']:.2f} | {r['wall_s'] - a.time_limit:+.2f} | {first} "
                  f"| {r['peak_mb']:.0f} | {rate:.0f} | {r['cost']:.1f} | {100 * r['gap']:.1f}% "
                  f"| {s['wall_s'] - a.stop_after:.2f} |", flush=True)
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
