"""The paper's Pareto-frontier figure, reproduced: sweep `mu`, run each solver R times per `mu`
on one paper-preset instance (n = 4, m = 100 by default), and collect `(J_dist, J_time)`.

Each run has its own seed; the front of a solver is the set of its runs (over every `mu`) that
no other of its runs beats on both objectives.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..generate import generate
from ..plotting.pareto import pareto_image
from ..solve import DEFAULT_SOLVER, solve
from ..tables import PARETO_PAPER_RUNS as PAPER_RUNS, ParetoData, front, write_files
from . import checks
from .jobs import Journal, run_jobs
from .runners import Runner, default_runner
from .table2 import derived_seed

__all__ = ["MUS", "PAPER_RUNS", "Pareto", "Run", "front", "run", "run_one"]

MUS: tuple[float, ...] = (0.15, 0.30, 0.45, 0.60, 0.75, 0.90)


@dataclass(frozen=True)
class Run:
    solver: str
    mu: float
    run: int
    seed: int
    drones: int
    missions: int
    instance_seed: int


def run_one(task: Run) -> dict[str, Any]:
    problem = generate("paper", task.drones, task.missions, task.instance_seed)
    params = {"threads": 1} if task.solver == "lns" else None  # one core per worker process
    r = solve(problem, task.solver, mu=task.mu, seed=task.seed, params=params)
    return {"solver": task.solver, "mu": task.mu, "run": task.run, "seed": task.seed,
            "distance": r.objective.distance, "time": r.objective.time, "cost": r.objective.cost,
            "runtime_s": r.runtime_s}


class Pareto(ParetoData):
    def write(self, directory: str | Path) -> list[Path]:
        """Writes pareto.csv, pareto.md, pareto.json and the figure pareto.png, all rendered
        before the first is written."""
        return write_files(directory, {**self.text_files(), "pareto.png": pareto_image(self)})


OUTPUT_FILES = ("pareto.csv", "pareto.md", "pareto.json", "pareto.png", "jobs.jsonl")
"""What `uvrp experiment pareto` writes into its folder (checked before it starts)."""


def run(
    runs: int = 20,
    *,
    mus: Sequence[float] = MUS,
    solvers: Sequence[str] = ("saga", DEFAULT_SOLVER),
    drones: int = 4,
    missions: int = 100,
    instance_seed: int = 0,
    seed: int = 0,
    runner: Runner | None = None,
    on_done: Callable[[], None] | None = None,
    on_progress: Callable[[int, int, int], None] | None = None,
    journal: str | Path | None = None,
    resume: bool = False,
) -> Pareto:
    runs, mus, solvers = checks.count(runs, "runs"), checks.fractions(mus, "mus"), checks.solvers(solvers)
    resume = checks.flag(resume, "resume")
    drones, missions = checks.count(drones, "drones", checks.MAX_DRONES), checks.count(missions, "missions", checks.MAX_MISSIONS)
    instance_seed, seed = checks.seed(instance_seed, "instance_seed"), checks.seed(seed)
    generate("paper", drones, missions, instance_seed)  # refuse what the generator refuses before starting workers
    tasks = [Run(s, mu, r, derived_seed(seed, j, r), drones, missions, instance_seed)
             for s in solvers for j, mu in enumerate(mus) for r in range(runs)]
    book = None if journal is None else Journal(journal, "pareto", {
        "runs": runs, "mus": mus, "solvers": solvers, "drones": drones, "missions": missions,
        "instance_seed": instance_seed, "seed": seed}, resume, row_type=dict)
    rows = run_jobs(runner or default_runner(), run_one, tasks, book, on_done, on_progress)
    return Pareto(tuple(rows), solvers, mus, drones, missions, instance_seed, runs)
