"""Best-known plans (issue 14): a fixed set of paper-preset instances in `benchmarks/instances/`,
each with the best plan found by long runs so far, so that every change to a solver is measured
against them (as PyVRP tracks its benchmark instances).

    .venv/bin/python benchmarks/bench_known.py [--solver lns] [--seconds 5] [--params JSON]  # J / best-known
    .venv/bin/python benchmarks/bench_known.py --make --seconds 120 --runs 2     # (re)build the set
    .venv/bin/python benchmarks/bench_known.py --seconds 60 --update             # keep what beats it

`--make` writes the instances and their best plans from `--runs` runs of `lns` (seeds 0, 1, ...)
of `--seconds` each. `--update` replaces a best-known plan only by a better one (checked by
uvrp's evaluation, which also validates it).
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import args as argtypes

HERE = Path(__file__).resolve().parent / "instances"
#: (drones, missions, instance seed) of the set; the paper preset, mu = 0.2.
SET = [(4, 60, 0), (4, 60, 1), (8, 100, 0), (8, 100, 1), (20, 300, 0), (20, 300, 1)]


def name(n: int, m: int, seed: int) -> str:
    return f"paper-{n}x{m}-s{seed}"


def run(job: tuple[int, int, int, str, float, int, dict]) -> dict:
    import uvrp
    from uvrp.io import read_problem

    n, m, seed, solver, seconds, run_seed, extra = job
    p = read_problem(HERE / f"{name(n, m, seed)}.json") if (HERE / f"{name(n, m, seed)}.json").exists() \
        else uvrp.generate("paper", n, m, seed)
    params = {**({"threads": 1} if solver == "lns" else {}), **extra} or None
    r = uvrp.solve(p, solver, seed=run_seed, time_limit=seconds, params=params)
    return {"name": name(n, m, seed), "cost": uvrp.evaluate(p, r.solution).objective.cost, "gap": r.gap,
            "order": list(r.solution.order), "drones": [list(g) for g in r.solution.drones]}


def _best(key: str):
    import json

    path = HERE / f"{key}.best.json"
    return json.loads(path.read_text()) if path.exists() else None


def _keep(key: str, row: dict) -> None:
    import uvrp
    from uvrp.io import read_problem, write_json

    p = read_problem(HERE / f"{key}.json")
    s = uvrp.Solution(tuple(row["order"]), tuple(tuple(g) for g in row["drones"]))
    cost = uvrp.evaluate(p, s).objective.cost  # validates the plan too
    write_json(HERE / f"{key}.best.json", {"cost": cost, "order": row["order"], "drones": row["drones"]})


def main() -> None:
    import uvrp
    from uvrp.experiments.runners import ProcessRunner
    from uvrp.io import write_problem

    ap = argparse.ArgumentParser()
    ap.add_argument("--solver", default="lns", choices=uvrp.SOLVERS)
    ap.add_argument("--seconds", type=argtypes.seconds, default=5.0)
    ap.add_argument("--runs", type=argtypes.count, default=1)
    ap.add_argument("--workers", type=argtypes.count, default=2)
    ap.add_argument("--make", action="store_true")
    ap.add_argument("--update", action="store_true")
    ap.add_argument("--only", nargs="+", choices=[name(*x) for x in SET], metavar="NAME",
                    help="instance names to run (default: the whole set)")
    ap.add_argument("--params", type=argtypes.json_object, default={},
                    help='solver parameters as JSON, e.g. \'{"strings": false}\'')
    a = ap.parse_args()
    unknown = sorted(set(a.params) - set(uvrp.default_params(a.solver)))
    if unknown:
        ap.error(f"--params: {a.solver} has no parameter {unknown[0]!r}")
    if a.make:
        HERE.mkdir(exist_ok=True)
        for n, m, seed in SET:
            write_problem(HERE / f"{name(n, m, seed)}.json", uvrp.generate("paper", n, m, seed))
    chosen = [(n, m, seed) for n, m, seed in SET if not a.only or name(n, m, seed) in a.only]
    jobs = [(n, m, seed, a.solver, a.seconds, r, a.params) for n, m, seed in chosen for r in range(a.runs)]
    rows = ProcessRunner(a.workers).map(run, jobs)
    print(f"{' '.join([a.solver, *([json.dumps(a.params)] if a.params else [])])}, {a.seconds:g} s, one thread, {a.runs} run(s) "
          f"per instance; J / best-known J (mu 0.2)")
    print("| instance | best-known J | J (best of runs) | ratio | gap to bound |")
    print("|---|---|---|---|---|")
    ratios = []
    for n, m, seed in chosen:
        key = name(n, m, seed)
        mine = min((r for r in rows if r["name"] == key), key=lambda r: r["cost"])
        known = _best(key)
        if known is None or ((a.make or a.update) and mine["cost"] < known["cost"] - 1e-9):
            _keep(key, mine)
            known = _best(key)
        ratios.append(mine["cost"] / known["cost"])
        print(f"| {key} | {known['cost']:.2f} | {mine['cost']:.2f} | {ratios[-1]:.4f} | {100 * mine['gap']:.1f}% |")
    print(f"mean ratio {statistics.mean(ratios):.4f}, worst {max(ratios):.4f}")
    print(argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
