"""What interaction costs in the simulation: the same SAGA plans flown with the drones aware of
each other (the real run) and as if each were alone (`SimConfig(interaction=False)`: only
take-off, landing, formations and the control period differ from the prediction), side by side.

Run: .venv/bin/python benchmarks/bench_interaction.py [--trials T]
"""

from __future__ import annotations

import argparse
import platform
from statistics import fmean

import args as argtypes
from uvrp.experiments import sim_vs_predicted


def run(trials: int = 5) -> tuple[float, float]:
    """The same trials (plans and seeds) as the predicted-vs-simulated table, flown both ways."""
    together = list(sim_vs_predicted.run(trials, solver="saga").rows)
    alone = list(sim_vs_predicted.run(trials, solver="saga", sim={"interaction": False}).rows)
    def error(rows: list[dict], size: tuple[int, int] | None = None) -> float:
        return fmean(r["actual_time_s"] / r["predicted_time_s"] - 1 for r in rows if size in (None, (r["n"], r["m"])))

    for size in sim_vs_predicted.SIZES:
        print(f"(n={size[0]}, m={size[1]}): time error together {100 * error(together, size):+.1f}%, "
              f"alone {100 * error(alone, size):+.1f}%", flush=True)
    return error(together), error(alone)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=argtypes.count, default=5)
    args = ap.parse_args()
    together, alone = run(args.trials)
    print(f"mean time error: together {100 * together:+.1f}%, alone {100 * alone:+.1f}% "
          f"(interaction {100 * (together - alone):+.1f} points)")
    print(f"machine: {platform.machine()} python {platform.python_version()}")
    print(argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
