"""`uvrp demo`: the main job on an embedded default instance.

Generates a paper-preset instance, solves it with every solver, prints a comparison and writes
the problem, the solutions and the comparison to an output folder.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .evaluation import DEFAULT_MU
from .generate import generate
from .io import write_problem, write_solution, write_text
from .model import Problem
from .progress import SolverBar, bar
from .solve import Result, solve

DEFAULT_DRONES = 5
DEFAULT_MISSIONS = 25
DEMO_SOLVERS = ("random", "saga")


@dataclass(frozen=True)
class DemoResult:
    problem: Problem
    results: dict[str, Result]
    files: tuple[Path, ...]
    table: str


def comparison_table(results: dict[str, Result]) -> str:
    baseline = results.get("random")
    lines = [
        "| solver | J | J_time (s) | J_dist (m) | J vs random | runtime (s) |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        rel = f"{100 * (r.cost / baseline.cost - 1):+.1f}%" if baseline else ""
        lines.append(f"| {name} | {r.cost:.2f} | {r.objective.time:.2f} | {r.objective.distance:.2f} "
                     f"| {rel} | {r.runtime_s:.3f} |")
    return "\n".join(lines) + "\n"


def run(
    output_dir: str | Path = "uvrp-demo",
    *,
    seed: int = 0,
    drones: int = DEFAULT_DRONES,
    missions: int = DEFAULT_MISSIONS,
    mu: float = DEFAULT_MU,
    quiet: bool = False,
    echo: Callable[[str], None] = print,
) -> DemoResult:
    out = Path(output_dir)
    problem = generate("paper", drones, missions, seed)
    say = (lambda s: None) if quiet else echo
    say(f"Instance: paper preset, {drones} drones, {missions} missions "
        f"({sum(c > 1 for c in problem.required)} need a group), seed {seed}")
    results: dict[str, Result] = {}
    for name in DEMO_SOLVERS:
        with bar(f"solving with {name}", None, quiet) as b:
            results[name] = solve(problem, name, mu=mu, seed=seed, progress=SolverBar(b))
    table = comparison_table(results)
    files = [write_problem(out / "problem.json", problem)]
    for name, r in results.items():
        files.append(write_solution(out / f"solution-{name}.json", r.solution, r.objective, solver=name, seed=seed))
    files.append(write_text(out / "comparison.md", table))
    say("")
    say(table)
    say("Files:")
    for f in files:
        say(f"  {f}")
    return DemoResult(problem, results, tuple(files), table)
