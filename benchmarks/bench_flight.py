"""Flight benchmark (issue 11): the simulator over families of instances, never one per size.

Each family is a kind of instance (the paper table's four sizes, denser swarms in the same
4 x 4 m, payloads that need the whole fleet, close depots, a larger area, plans from another
solver) and draws `--instances` instances from seeds 1000, 1001, ... that no rule of the
simulator was tuned on. Each instance is planned once (the family's solver, seed = instance
seed) and flown once. Per family: payloads delivered, collisions, smallest separation, runs cut
short (fatal jams), time error mean and worst, distance error, x real time.

    .venv/bin/python benchmarks/bench_flight.py [--instances 25] [--families table-5x25 fleet-5x25 ...]
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import args as argtypes

#: Seeds of the held-out instances start here.
FIRST_SEED = 1000


@dataclass(frozen=True)
class Family:
    drones: int
    missions: int
    solver: str = "lns"
    depot_separation_m: float = 0.6
    scale: float = 1.0
    """Coordinates times this (a larger area than the paper's 4 x 4 m)."""
    whole_fleet: bool = False
    """Every payload needs every drone."""


FAMILIES = {
    "table-3x15": Family(3, 15),
    "table-4x20": Family(4, 20),
    "table-5x25": Family(5, 25),
    "table-5x30": Family(5, 30),
    "saga-5x25": Family(5, 25, solver="saga"),
    "dense-8x30": Family(8, 30),
    "dense-10x40": Family(10, 40),
    "dense-15x60": Family(15, 60),
    "fleet-5x25": Family(5, 25, whole_fleet=True),
    "close-depots-5x25": Family(5, 25, depot_separation_m=0.22),
    "large-10x40": Family(10, 40, scale=2.0),
}


def instance(f: Family, seed: int):
    import uvrp

    p = uvrp.generate("paper", f.drones, f.missions, seed, min_depot_separation=f.depot_separation_m)
    if f.scale != 1.0:
        s = f.scale
        p = p.replace(drones=tuple(d.__class__((d.depot[0] * s, d.depot[1] * s)) for d in p.drones),
                      missions=tuple(m.__class__((m.pickup[0] * s, m.pickup[1] * s),
                                                 (m.delivery[0] * s, m.delivery[1] * s), m.weight)
                                     for m in p.missions))
    if f.whole_fleet:
        p = p.replace(missions=tuple(m.__class__(m.pickup, m.delivery, float(f.drones)) for m in p.missions))
    return p


def fly(job: tuple[str, int]) -> dict:
    import uvrp
    from uvrp.sim import simulate

    name, seed = job
    f = FAMILIES[name]
    problem = instance(f, seed)
    plan = uvrp.solve(problem, f.solver, seed=seed, params={"threads": 1} if f.solver == "lns" else None)
    try:
        r = simulate(problem, plan.solution, seed=seed).report
    except uvrp.UvrpError as e:  # refused before flying: outside the coordination's conditions
        return {"family": name, "seed": seed, "refused": str(e)}
    return {"family": name, "seed": seed, "refused": "", "missions": r.missions, "delivered": r.delivered,
            "collisions": r.collisions, "min_sep": r.min_separation_m, "cut_short": r.deadlock,
            "time_err": r.time_error, "dist_err": r.distance_error, "sim_s": r.actual_time_s,
            "wall_s": r.wall_time_s, "jams_cleared": r.jams_cleared, "jam_lost_s": r.jam_time_lost_s,
            "jams_fatal": r.jams_fatal, "livelocks": r.livelocks, "fallbacks": r.fallbacks, "late": r.late_plans}


def summary(name: str, rows: list[dict]) -> str:
    refused = sum(bool(r["refused"]) for r in rows)
    rows = [r for r in rows if not r["refused"]]
    done = [r for r in rows if not r["cut_short"]]
    seps = [r["min_sep"] for r in rows if math.isfinite(r["min_sep"])]
    te = [r["time_err"] for r in done]
    de = [r["dist_err"] for r in done]
    rt = sum(r["sim_s"] for r in rows) / max(1e-9, sum(r["wall_s"] for r in rows))
    pct = lambda xs, f: f"{100 * f(xs):+.1f}%" if xs else "-"  # noqa: E731
    return (f"| {name} | {len(rows)} | {refused} | {sum(r['delivered'] for r in rows)}/{sum(r['missions'] for r in rows)} "
            f"| {sum(r['collisions'] for r in rows)} | {min(seps):.3f} | {sum(r['cut_short'] for r in rows)} "
            f"| {sum(r['jams_fatal'] for r in rows)} | {sum(r['jams_cleared'] for r in rows)} "
            f"({sum(r['jam_lost_s'] for r in rows):.0f} s) | {sum(r['livelocks'] for r in rows)} "
            f"| {pct(te, lambda x: sum(x) / len(x))} | {pct(te, max)} | {pct(de, lambda x: sum(x) / len(x))} "
            f"| {sum(r['fallbacks'] for r in rows) / max(1, len(rows)):.1f} | {sum(r['late'] for r in rows)} "
            f"| {rt:.0f} |" if seps else f"| {name} | {len(rows)} | {refused} | - |")


def main() -> None:
    from uvrp.experiments.dask_runner import runner_for

    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=argtypes.count, default=25)
    ap.add_argument("--families", nargs="+", default=list(FAMILIES), choices=list(FAMILIES))
    ap.add_argument("--workers", type=argtypes.count, default=2)
    ap.add_argument("--first-seed", type=argtypes.seed, default=FIRST_SEED,
                    help="tune on other seeds (500...), report on the held-out default")
    ap.add_argument("--scheduler", help="run the flights on this Dask cluster (tcp://HOST:PORT)")
    ap.add_argument("--cluster", choices=("local",), help="start a Dask LocalCluster of --workers processes")
    a = ap.parse_args()
    jobs = [(name, a.first_seed + k) for name in a.families for k in range(a.instances)]
    rows = runner_for(a.workers, a.scheduler, a.cluster).map(fly, jobs, None)
    print(f"{a.instances} instances per family (seeds {a.first_seed}...), one plan and one flight each; time and "
          "distance errors over the runs that finished. Jams per agent (`uvrp.sim.jams`): fatal (open at the end), "
          "cleared (count and time lost), livelocks (jams flown through). x real time over "
          f"{'the cluster' if a.scheduler else f'{a.workers} worker processes'} (see bench_sim.py for one idle core).")
    print("| family | runs | refused | delivered | collisions | min sep (m) | cut short | fatal jams "
          "| cleared jams (lost) | livelocks | time err mean | time err max | dist err mean "
          "| vertical fallbacks per run | late plans | x real time |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in a.families:
        print(summary(name, [r for r in rows if r["family"] == name]))
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
