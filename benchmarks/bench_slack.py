"""Where the reported gap lies at sizes no exact method can prove (issue 14).

With the paper's objective J = mu J_dist + (1 - mu) J_time, the bound at large sizes is
mu D_lb + (1 - mu) T_lb, where D_lb is the assignment bound on J_dist and T_lb, when the fleet's
work bound binds, is D_lb / (n v). So a plan's distance to the bound splits exactly into

    J - J_lb = w (D - D1) + w (D1 - D_lb) + (1 - mu) (T - D / (n v)),    w = mu + (1 - mu) / (n v)

where D1 is the shortest J_dist that `lns` finds with mu = 1 (a plan exists with it, so the
distance optimum is at most D1):
- `w (D1 - D_lb)`: the assignment bound below the shortest plan known; the bound's slack in
  distance is at most this;
- `w (D - D1)`: the plan flies farther than that shortest plan (it buys time with distance);
- `(1 - mu) (T - D / (n v))`: waits for group members and drones home before the last, which
  the work bound cannot see.

Paper preset, seeds 3000... (never tuned on), one thread per run, equal time per objective.

    .venv/bin/python benchmarks/bench_slack.py [--instances 4] [--size 20,300] [--seconds 10]
"""

from __future__ import annotations

import argparse
import statistics

import args as argtypes

FIRST_SEED = 3000


def job(args: tuple[int, int, int, float]) -> dict:
    import uvrp
    from uvrp.bounds import lower_bound

    n, m, seed, seconds = args
    p = uvrp.generate("paper", n, m, seed)
    mu = 0.2
    plan = uvrp.evaluate(p, uvrp.solve(p, "lns", mu=mu, seed=0, time_limit=seconds, params={"threads": 1}).solution, mu)
    shortest = uvrp.evaluate(p, uvrp.solve(p, "lns", mu=1.0, seed=0, time_limit=seconds, params={"threads": 1}).solution, 1.0)
    bound = lower_bound(p, mu)
    work = bound.distance / (n * p.speed)
    # The split is exact only when the bound on J is mu D_lb + (1 - mu) D_lb / (n v): not when
    # another J_time bound binds, nor when the routes relaxation (small instances) gives J_lb.
    split = mu * bound.distance + (1 - mu) * work
    return {"seed": seed, "mu": mu, "n": n, "v": p.speed, "J": plan.objective.cost, "D": plan.objective.distance,
            "T": plan.objective.time, "D1": shortest.objective.distance, "D_lb": bound.distance, "T_lb": bound.time,
            "J_lb": bound.cost, "adds_up": abs(bound.cost - split) <= 1e-9 * max(1.0, split)}


def main() -> None:
    from uvrp.experiments.runners import ProcessRunner

    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=argtypes.count, default=4)
    ap.add_argument("--size", type=argtypes.size, default=(20, 300))
    ap.add_argument("--seconds", type=argtypes.seconds, default=10.0)
    ap.add_argument("--workers", type=argtypes.count, default=2)
    a = ap.parse_args()
    n, m = a.size
    rows = ProcessRunner(a.workers).map(job, [(n, m, FIRST_SEED + k, a.seconds) for k in range(a.instances)])
    print(f"paper preset ({n},{m}), seeds {FIRST_SEED}..{FIRST_SEED + a.instances - 1}, lns {a.seconds:g} s per "
          "objective on one thread; shares are of J")
    print("| seed | J | J_lb | gap | D | D1 (mu 1) | D_lb | T | D/(nv) | bound below shortest plan | "
          "plan farther than shortest | waits and uneven ends |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    shares = []
    for r in rows:
        w = r["mu"] + (1 - r["mu"]) / (r["n"] * r["v"])
        parts = (w * (r["D1"] - r["D_lb"]), w * (r["D"] - r["D1"]), (1 - r["mu"]) * (r["T"] - r["D"] / (r["n"] * r["v"])))
        shares.append([x / r["J"] for x in parts])
        binds = "" if r["adds_up"] else " (J_lb is not the work bound's: the parts do not add up to the gap)"
        print(f"| {r['seed']} | {r['J']:.2f} | {r['J_lb']:.2f} | {100 * (r['J'] - r['J_lb']) / r['J']:.1f}% | "
              f"{r['D']:.1f} | {r['D1']:.1f} | {r['D_lb']:.1f} | {r['T']:.1f} | {r['D'] / (r['n'] * r['v']):.1f} | "
              + " | ".join(f"{100 * s:.2f}%" for s in shares[-1]) + f" |{binds}")
    print("| mean | | | | | | | | | " + " | ".join(f"{100 * statistics.mean(s[k] for s in shares):.2f}%" for k in range(3)) + " |")
    print("\n" + argtypes.command())


if __name__ == "__main__":
    argtypes.run(main)
