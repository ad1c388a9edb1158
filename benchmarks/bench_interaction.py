"""What interaction costs in the simulation: the same SAGA plans flown with the drones aware of
each other (the real run) and as if each were alone (`SimConfig(interaction=False)`: only
take-off, landing, formations and the control period differ from the prediction), side by side.

Run: .venv/bin/python benchmarks/bench_interaction.py [--trials T]
"""

from __future__ import annotations

import argparse
import platform
import sys
from statistics import fmean

from uvrp import generate, solve
from uvrp.experiments.sim_vs_predicted import DEPOT_SEPARATION_M, SIZES
from uvrp.experiments.table2 import derived_seed
from uvrp.sim import SimConfig, simulate


def run(trials: int = 5) -> tuple[float, float]:
    alone, together = [], []
    for n, m in SIZES:
        p = generate("paper", n, m, derived_seed(0, n, m), min_depot_separation=DEPOT_SEPARATION_M)
        for t in range(trials):
            seed = derived_seed(0, n, m, t, 2)
            plan = solve(p, "saga", seed=seed)
            for errors, cfg in ((together, SimConfig()), (alone, SimConfig(interaction=False))):
                r = simulate(p, plan.solution, cfg, seed=seed).report
                errors.append(r.time_error)
        print(f"(n={n}, m={m}): time error together {100 * fmean(together[-trials:]):+.1f}%, "
              f"alone {100 * fmean(alone[-trials:]):+.1f}%", flush=True)
    return fmean(together), fmean(alone)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=5)
    args = ap.parse_args()
    together, alone = run(args.trials)
    print(f"mean time error: together {100 * together:+.1f}%, alone {100 * alone:+.1f}% "
          f"(interaction {100 * (together - alone):+.1f} points)")
    print(f"machine: {platform.machine()} python {platform.python_version()}")
    print(f"command: .venv/bin/python benchmarks/bench_interaction.py {' '.join(sys.argv[1:])}".rstrip())


if __name__ == "__main__":
    main()
