"""The paper's Pareto-frontier figure, reproduced: sweep `mu`, run each solver R times per `mu`
on one paper-preset instance (n = 4, m = 100 by default), and collect `(J_dist, J_time)`.

Each run has its own seed; the front of a solver is the set of its runs (over every `mu`) that
no other of its runs beats on both objectives.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import UvrpError
from ..evaluation import check_mu
from ..generate import generate
from ..io import write_json, write_text
from ..solve import DEFAULT_SOLVER, solve
from .runners import Runner, default_runner
from .table2 import derived_seed

MUS: tuple[float, ...] = (0.15, 0.30, 0.45, 0.60, 0.75, 0.90)
PAPER_RUNS = 800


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


def front(points: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """The non-dominated points (minimising both coordinates), by increasing first coordinate."""
    out: list[tuple[float, float]] = []
    for x, y in sorted(set(points)):
        if not out or y < out[-1][1]:
            out.append((x, y))
    return out


@dataclass(frozen=True)
class Pareto:
    rows: tuple[dict[str, Any], ...]
    solvers: tuple[str, ...]
    mus: tuple[float, ...]
    drones: int
    missions: int
    instance_seed: int
    runs: int

    def points(self, solver: str, mu: float | None = None) -> list[tuple[float, float]]:
        return [(r["distance"], r["time"]) for r in self.rows
                if r["solver"] == solver and (mu is None or r["mu"] == mu)]

    def front(self, solver: str) -> list[tuple[float, float]]:
        return front(self.points(solver))

    def markdown(self) -> str:
        lines = [f"Pareto sweep: n={self.drones}, m={self.missions}, instance seed {self.instance_seed}, "
                 f"{self.runs} runs per mu (the paper: {PAPER_RUNS}).", "",
                 "| solver | mu | mean J_dist (m) | mean J_time (s) | mean J | best J |", "|---|---|---|---|---|---|"]
        for s in self.solvers:
            for mu in self.mus:
                rs = [r for r in self.rows if r["solver"] == s and r["mu"] == mu]
                mean = lambda k: sum(r[k] for r in rs) / len(rs)  # noqa: E731
                lines.append(f"| {s} | {mu:g} | {mean('distance'):.2f} | {mean('time'):.2f} | {mean('cost'):.2f} "
                             f"| {min(r['cost'] for r in rs):.2f} |")
        lines.append("")
        for s in self.solvers:
            f = self.front(s)
            lines.append(f"- {s}: {len(f)} non-dominated plans, J_dist {f[0][0]:.1f}-{f[-1][0]:.1f} m, "
                         f"J_time {f[-1][1]:.1f}-{f[0][1]:.1f} s")
        return "\n".join(lines) + "\n"

    def csv(self) -> str:
        buf = io.StringIO()
        keys = ["solver", "mu", "run", "seed", "distance", "time", "cost", "runtime_s"]
        w = csv.DictWriter(buf, keys)
        w.writeheader()
        for r in self.rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in keys})
        return buf.getvalue()

    def write(self, directory: str | Path) -> list[Path]:
        """Writes pareto.csv, pareto.md, pareto.json and the figure pareto.png."""
        from ..plotting.pareto import pareto_figure

        d = Path(directory)
        paths = [write_text(d / "pareto.csv", self.csv()), write_text(d / "pareto.md", self.markdown()),
                 write_json(d / "pareto.json", {"drones": self.drones, "missions": self.missions,
                                                "instance_seed": self.instance_seed, "runs": self.runs,
                                                "mus": list(self.mus), "solvers": list(self.solvers),
                                                "rows": list(self.rows)})]
        paths.append(pareto_figure(self, d / "pareto.png"))
        return paths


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
) -> Pareto:
    if runs < 1:
        raise UvrpError(f"runs: must be at least 1, got {runs}")
    mus = [check_mu(mu) for mu in mus]
    generate("paper", drones, missions, instance_seed)  # refuse a bad size before starting workers
    tasks = [Run(s, float(mu), r, derived_seed(seed, j, r), drones, missions, instance_seed)
             for s in solvers for j, mu in enumerate(mus) for r in range(runs)]
    rows = (runner or default_runner()).map(run_one, tasks, on_done)
    return Pareto(tuple(rows), tuple(solvers), tuple(float(m) for m in mus), drones, missions, instance_seed, runs)
