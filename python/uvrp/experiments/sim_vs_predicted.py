"""The paper's table "Comparing SAGA and simulation with path planning", reproduced: for each size
`instances` instances (the paper: one); each trial plans one anew (the solver with the trial's
seed) and flies the plan in the simulator; mean and 95% interval of predicted and actual
distance and time. Errors (actual / predicted - 1) are averaged over the runs that finished, per
size and overall alike; runs the simulator cut short (a jam) are counted apart.

Instances use the paper preset with depots at least `DEPOT_SEPARATION_M` apart (so the swarm
can take off safely).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..errors import UvrpError
from ..generate import PAPER_SPEED_M_S, generate
from ..io import json_text
from ..limits import shown
from ..solve import solve
from ..stats import mean_ci
from ..tables import write_files
from . import checks
from .jobs import Journal, run_jobs
from .runners import Runner, default_runner
from .table2 import derived_seed

SIZES: tuple[tuple[int, int], ...] = ((3, 15), (4, 20), (5, 25), (5, 30))
DEPOT_SEPARATION_M = 0.6
PAPER_TRIALS = 50

#: The paper's table: (n, m) -> (predicted distance, predicted time, actual distance, actual time),
#: each (mean, 95% half-width). Its instances are not ours (its predicted values are about 2.5x
#: ours at equal size), so compare the errors actual / predicted, not the values.
PAPER = {
    (3, 15): ((302.0, 4.6), (245.7, 5.1), (377.0, 0.6), (256.2, 0.9)),
    (4, 20): ((419.6, 4.5), (295.2, 5.1), (509.3, 1.0), (336.8, 1.7)),
    (5, 25): ((378.4, 2.6), (202.8, 2.8), (495.3, 1.1), (208.1, 2.3)),
    (5, 30): ((465.0, 4.2), (259.3, 5.1), (665.5, 2.8), (298.2, 5.2)),
}


@dataclass(frozen=True)
class Trial:
    drones: int
    missions: int
    trial: int
    instance_seed: int
    seed: int
    solver: str
    sim: tuple[tuple[str, Any], ...] = ()
    instance: int = 0
    """`SimConfig` fields to change from their defaults (to compare variants of the simulator)."""


def run_trial(t: Trial) -> dict[str, Any]:
    from ..sim import SimConfig, simulate

    problem = generate("paper", t.drones, t.missions, t.instance_seed, min_depot_separation=DEPOT_SEPARATION_M)
    plan = solve(problem, t.solver, seed=t.seed, params={"threads": 1} if t.solver == "lns" else None)
    report = simulate(problem, plan.solution, SimConfig(**dict(t.sim)), seed=t.seed).report
    row = {"n": t.drones, "m": t.missions, "instance": t.instance, "trial": t.trial, "seed": t.seed, **asdict(report)}
    # One airborne drone has no separation to anyone (inf), which strict JSON cannot hold.
    if math.isinf(row["min_separation_m"]):
        row["min_separation_m"] = None
    return row


def _errors(rows: Sequence[dict[str, Any]], actual: str, predicted: str) -> list[float]:
    """actual / predicted - 1 of every run that finished and predicted something."""
    return [r[actual] / r[predicted] - 1 for r in rows if not r["deadlock"] and r[predicted] > 0]


def _mean_max(errors: Sequence[float]) -> str:
    if not errors:
        return "-"
    return f"{100 * sum(errors) / len(errors):+.1f}% (max {100 * max(errors):+.1f}%)"


def _min_separation(rows: Sequence[dict[str, Any]]) -> str:
    seps = [r["min_separation_m"] for r in rows if r["min_separation_m"] is not None]
    return f"{min(seps):.3f}" if seps else "-"


@dataclass(frozen=True)
class SimVsPredicted:
    rows: tuple[dict[str, Any], ...]
    sizes: tuple[tuple[int, int], ...]
    solver: str
    trials: int
    instances: int = 1

    def of(self, size: tuple[int, int]) -> list[dict[str, Any]]:
        return [r for r in self.rows if (r["n"], r["m"]) == size]

    def markdown(self) -> str:
        lines = [f"Predicted ({self.solver}) against simulated with path planning: {self.instances} instance(s) "
                 f"per size, {self.trials} trials each (the paper: one instance, {PAPER_TRIALS} trials), mean ± 95% CI. "
                 "Errors are actual / predicted - 1 averaged over the runs that finished (max: the worst run); "
                 "`paper err` is the paper's. Cut short: runs the simulator stopped (a planning failure or the time cap).", "",
                 "| n, m | predicted dist (m) | actual dist (m) | dist err | paper err | predicted time (s) "
                 "| actual time (s) | time err | paper err | delivered | collisions | cut short | min sep (m) "
                 "| vertical fallbacks | x real time |",
                 "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for size in self.sizes:
            rs = self.of(size)
            pd, ad = mean_ci([r["predicted_distance_m"] for r in rs]), mean_ci([r["actual_distance_m"] for r in rs])
            pt, at = mean_ci([r["predicted_time_s"] for r in rs]), mean_ci([r["actual_time_s"] for r in rs])
            paper = PAPER.get(size)
            perr_d = f"{100 * (paper[2][0] / paper[0][0] - 1):+.1f}%" if paper else ""
            perr_t = f"{100 * (paper[3][0] / paper[1][0] - 1):+.1f}%" if paper else ""
            delivered = sum(r["delivered"] for r in rs)
            total = sum(r["missions"] for r in rs)
            rt = sum(r["actual_time_s"] for r in rs) / max(1e-9, sum(r["wall_time_s"] for r in rs))
            lines.append(
                f"| {size[0]}, {size[1]} | {pd[0]:.1f} ± {pd[1]:.1f} | {ad[0]:.1f} ± {ad[1]:.1f} | "
                f"{_mean_max(_errors(rs, 'actual_distance_m', 'predicted_distance_m'))} | {perr_d} | "
                f"{pt[0]:.1f} ± {pt[1]:.1f} | {at[0]:.1f} ± {at[1]:.1f} | "
                f"{_mean_max(_errors(rs, 'actual_time_s', 'predicted_time_s'))} | {perr_t} | {delivered}/{total} | "
                f"{sum(r['collisions'] for r in rs)} | {sum(r['deadlock'] for r in rs)} | {_min_separation(rs)} | "
                f"{sum(r['fallbacks'] for r in rs) / len(rs):.0f} | {rt:.0f} |")
        errors = _errors(self.rows, "actual_time_s", "predicted_time_s")
        if errors:
            cut = sum(r["deadlock"] for r in self.rows)
            lines += ["", f"Time error over all {len(errors)} runs that finished: {_mean_max(errors)}; "
                          f"{cut} run(s) cut short."]
        return "\n".join(lines) + "\n"

    def csv(self) -> str:
        buf = io.StringIO()
        keys = list(self.rows[0].keys()) if self.rows else []
        w = csv.DictWriter(buf, keys)
        w.writeheader()
        for r in self.rows:
            w.writerow(r)
        return buf.getvalue()

    def write(self, directory: str | Path) -> list[Path]:
        """Writes sim-vs-predicted.md, .csv and .json, all rendered before the first is written."""
        return write_files(directory, {
            "sim-vs-predicted.md": self.markdown(),
            "sim-vs-predicted.csv": self.csv(),
            "sim-vs-predicted.json": json_text({"solver": self.solver, "trials": self.trials, "instances": self.instances,
                                                "sizes": [list(s) for s in self.sizes], "rows": list(self.rows)}),
        })


def instance_seed(seed: int, n: int, m: int, k: int) -> int:
    """Instance k of a size; k = 0 is the one instance of earlier runs (same seeds as before)."""
    return derived_seed(seed, n, m) if k == 0 else derived_seed(seed, n, m, k, 3)


def trial_seed(seed: int, n: int, m: int, k: int, t: int) -> int:
    return derived_seed(seed, n, m, t, 2) if k == 0 else derived_seed(seed, n, m, k, t, 2)


def run(
    trials: int = 5,
    sizes: Sequence[tuple[int, int]] = SIZES,
    *,
    instances: int = 1,
    solver: str = "saga",
    seed: int = 0,
    runner: Runner | None = None,
    on_done: Callable[[], None] | None = None,
    on_progress: Callable[[int, int, int], None] | None = None,
    journal: str | Path | None = None,
    resume: bool = False,
    sim: dict[str, Any] | None = None,
) -> SimVsPredicted:
    """`sim`: `SimConfig` fields to change for every trial (the defaults otherwise)."""
    trials, sizes = checks.count(trials, "trials"), checks.sizes(sizes)
    instances, resume = checks.count(instances, "instances"), checks.flag(resume, "resume")
    solver, seed = checks.solver(solver), checks.seed(seed)
    changes = sim_changes(sim)
    for n, m in sizes:  # refuse what cannot be flown before the workers start
        _check_flyable(generate("paper", n, m, derived_seed(seed, n, m), min_depot_separation=DEPOT_SEPARATION_M))
    tasks = [Trial(n, m, t, instance_seed(seed, n, m, k), trial_seed(seed, n, m, k, t), solver, changes, k)
             for n, m in sizes for k in range(instances) for t in range(trials)]
    book = None if journal is None else Journal(journal, "sim-vs-predicted", {
        "trials": trials, "sizes": sizes, "instances": instances, "solver": solver, "seed": seed,
        "sim": changes}, resume, row_type=dict)
    rows = run_jobs(runner or default_runner(), run_trial, tasks, book, on_done, on_progress)
    return SimVsPredicted(tuple(rows), sizes, solver, trials, instances)


def _check_flyable(problem) -> None:
    """Refuses a size the depots cannot be spread for (the generator says so) or whose plans
    surely take longer than the simulator flies (the lower bound on J_time says so)."""
    from ..bounds import lower_bound
    from ..sim.config import MAX_SIM_TIME_S

    limit = MAX_SIM_TIME_S / 3
    if lower_bound(problem, time_limit=0.5).time > limit:
        raise UvrpError(f"sizes: {problem.num_drones} drones, {problem.num_missions} missions: every plan takes "
                        f"longer than the {limit:.0f} s the simulator flies")


def sim_changes(sim: dict[str, Any] | None) -> tuple[tuple[str, Any], ...]:
    """`sim` as sorted pairs, refusing a field `SimConfig` does not have or a value it refuses
    (checked here, before any trial flies)."""
    if sim is None:
        return ()
    if not isinstance(sim, dict):
        raise UvrpError(f"sim: expected a mapping of SimConfig fields, got {type(sim).__name__}")
    if not sim:
        return ()
    from ..sim import SimConfig  # PyBullet: only when asked for

    named = next((k for k in sim if not isinstance(k, str)), None)
    if named is not None:
        raise UvrpError(f"sim: SimConfig's fields are named, got the key {shown(named)}")
    try:
        SimConfig(**sim).substeps(PAPER_SPEED_M_S)  # the experiment's problems fly at the paper's speed
    except UvrpError as e:
        raise UvrpError(f"sim: {e}") from None
    return tuple(sorted(sim.items()))


OUTPUT_FILES = ("sim-vs-predicted.md", "sim-vs-predicted.csv", "sim-vs-predicted.json", "jobs.jsonl")
"""What `uvrp experiment sim-vs-predicted` writes into its folder (checked before it starts)."""
