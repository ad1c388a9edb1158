"""Simulator variants side by side on the trials of the predicted-vs-simulated table: the same
plans (both solvers, same seeds) flown with `SimConfig` changed, one variant after another with
all cores. Prints, per variant and solver, the mean time error (per size and overall), jams,
collisions and the smallest separation. This is how each change to the swarm's rules was kept
or dropped (see benchmarks/RESULTS.md).

Run: .venv/bin/python benchmarks/bench_sim_variants.py [--trials T] [NAME='{"field": value}' ...]
(the variant `default` always runs first)
"""

from __future__ import annotations

import argparse
import platform
from statistics import fmean

import args as argtypes
from uvrp.errors import UvrpError
from uvrp.experiments import sim_vs_predicted


def summary(name: str, solver: str, rows: list[dict]) -> str:
    done = [r for r in rows if not r["deadlock"]]
    per = []
    for size in sim_vs_predicted.SIZES:
        errs = [r["actual_time_s"] / r["predicted_time_s"] - 1 for r in done if (r["n"], r["m"]) == size]
        per.append(f"{100 * fmean(errs):+.1f}" if errs else "n/a")
    mean = fmean(r["actual_time_s"] / r["predicted_time_s"] - 1 for r in done) if done else float("nan")
    jams = [(r["n"], r["m"], r["seed"]) for r in rows if r["deadlock"]]
    return (f"{name:>12} {solver:>5}: time error {100 * mean:+.2f}% ({' / '.join(per)}), jams {len(jams)}, "
            f"collisions {sum(r['collisions'] for r in rows)}, min sep {min(r['min_separation_m'] for r in rows):.3f} m"
            + (f", jammed: {jams}" if jams else ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=argtypes.count, default=10)
    ap.add_argument("variants", nargs="*", type=variant, metavar="NAME=JSON")
    args = ap.parse_args()
    variants = {"default": {}}
    for name, changes in args.variants:
        if name in variants:
            ap.error(f"variant {name!r} given twice")
        variants[name] = changes
    for name, changes in variants.items():
        for solver in ("saga", "lns"):
            result = sim_vs_predicted.run(args.trials, solver=solver, sim=changes)
            print(summary(name, solver, list(result.rows)), flush=True)
    print(f"machine: {platform.machine()} python {platform.python_version()}")
    print(argtypes.command())


def variant(text: str) -> tuple[str, dict]:
    """`NAME={"field": value, ...}`: a name and `SimConfig` changes, all checked before any flight."""
    name, eq, changes = text.partition("=")
    if not name or not eq:
        raise argparse.ArgumentTypeError(f"expected NAME=JSON, got {text!r}")
    sim = argtypes.json_object(changes)
    try:
        sim_vs_predicted.sim_changes(sim)
    except UvrpError as e:
        raise argparse.ArgumentTypeError(f"{name}: {e}") from None
    return name, sim


if __name__ == "__main__":
    argtypes.run(main)
