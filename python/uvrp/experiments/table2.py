"""The paper's "Comparison of SAGA against Random Assignment" table, reproduced.

For each size `(n, m)`, K paper-preset instances; every solver runs on every instance; the
table gives mean and 95% confidence interval of J_time, J_dist and J, beside the paper's values.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..evaluation import DEFAULT_MU
from ..generate import generate
from ..plotting.table2 import table2_image
from ..solve import solve
from ..tables import LABELS, METRICS, TABLE2_PAPER as PAPER, Table2Data, write_files
from . import checks
from .jobs import Journal, run_jobs
from .runners import Runner, default_runner

__all__ = ["LABELS", "METRICS", "PAPER", "SIZES", "Table2", "Task", "derived_seed", "run", "run_task", "tasks"]

SIZES: tuple[tuple[int, int], ...] = ((4, 60), (5, 60), (4, 100), (5, 100), (4, 300), (8, 300), (20, 300))


def derived_seed(*parts: int) -> int:
    """A 63-bit seed from integer parts, the same on every machine."""
    return int(np.random.SeedSequence(list(parts)).generate_state(1, np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class Task:
    drones: int
    missions: int
    instance: int
    instance_seed: int
    solver_seed: int
    mu: float
    solvers: tuple[str, ...]
    time_limit: float | None = None


def run_task(task: Task) -> dict[str, Any]:
    """Generates one instance and runs every solver on it (one worker, one core)."""
    problem = generate("paper", task.drones, task.missions, task.instance_seed)
    row: dict[str, Any] = {"n": task.drones, "m": task.missions, "instance": task.instance,
                           "instance_seed": task.instance_seed}
    for solver in task.solvers:
        r = solve(problem, solver, mu=task.mu, seed=task.solver_seed, time_limit=task.time_limit)
        row[solver] = {"time": r.objective.time, "distance": r.objective.distance,
                       "cost": r.objective.cost, "runtime_s": r.runtime_s}
    return row


def tasks(instances: int, sizes: Sequence[tuple[int, int]], seed: int, mu: float,
          solvers: Sequence[str]) -> list[Task]:
    return [
        Task(n, m, k, derived_seed(seed, n, m, k), derived_seed(seed, n, m, k, 1), mu, tuple(solvers))
        for n, m in sizes
        for k in range(instances)
    ]


class Table2(Table2Data):
    def write(self, directory: str | Path) -> list[Path]:
        """Writes table2.md, table2.csv, instances.csv, table2.json and the figure table2.png,
        all rendered before the first is written."""
        return write_files(directory, {**self.text_files(), "table2.png": table2_image(self)})


OUTPUT_FILES = ("table2.md", "table2.csv", "instances.csv", "table2.json", "table2.png", "jobs.jsonl")
"""What `uvrp experiment table2` writes into its folder (checked before it starts)."""


def run(
    instances: int = 100,
    sizes: Sequence[tuple[int, int]] = SIZES,
    *,
    seed: int = 0,
    mu: float = DEFAULT_MU,
    solvers: Sequence[str] = ("random", "saga"),
    runner: Runner | None = None,
    on_done: Callable[[], None] | None = None,
    on_progress: Callable[[int, int, int], None] | None = None,
    journal: str | Path | None = None,
    resume: bool = False,
) -> Table2:
    instances, resume = checks.count(instances, "instances"), checks.flag(resume, "resume")
    sizes = checks.sizes(sizes)
    seed, mu = checks.seed(seed), checks.fraction(mu, "mu")
    solvers = checks.solvers(solvers)
    todo = tasks(instances, sizes, seed, mu, solvers)
    book = None if journal is None else Journal(journal, "table2", {
        "instances": instances, "sizes": sizes, "seed": seed, "mu": mu, "solvers": solvers}, resume,
        row_type=dict)
    rows = run_jobs(runner or default_runner(), run_task, todo, book, on_done, on_progress)
    return Table2(tuple(rows), sizes, solvers, mu, seed)
