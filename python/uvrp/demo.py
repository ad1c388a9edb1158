"""`uvrp demo`: the main job on an embedded default instance.

Generates a paper-preset instance, solves it with random, saga and the default solver, prints a
comparison with the lower bound, flies the default solver's plan in the simulator, and writes the
problem, the solutions, the comparison, the simulation log, the routes and timeline figures and a
browser replay to an output folder.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .callbacks import check_callback
from .errors import UvrpError
from .evaluation import DEFAULT_MU
from .generate import generate
from .io import as_path, check_writable, write_problem, write_solution, write_text
from .limits import flag, shown
from .model import Problem
from .progress import SimBar, SolverBar, bar
from .solve import DEFAULT_SOLVER, Result, solve

DEFAULT_DRONES = 5
DEFAULT_MISSIONS = 25
DEPOT_SEPARATION_M = 0.6
DEMO_SOLVERS = ("random", "saga", DEFAULT_SOLVER)
OUTPUT_FILES = ("problem.json", *(f"solution-{name}.json" for name in DEMO_SOLVERS), "comparison.md",
                f"simulation-{DEFAULT_SOLVER}.json", "routes.png", "timeline.png", "replay.html")
"""What `run` writes into its folder (checked by the command before it starts)."""


@dataclass(frozen=True)
class DemoResult:
    problem: Problem
    results: dict[str, Result]
    files: tuple[Path, ...]
    table: str


def comparison_table(results: dict[str, Result]) -> str:
    baseline = results.get("random")
    lines = [
        "| solver | J | J_time (s) | J_dist (m) | J vs random | gap to bound | runtime (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        rel = f"{100 * (r.cost / baseline.cost - 1):+.1f}%" if baseline else ""
        lines.append(f"| {name} | {r.cost:.2f} | {r.objective.time:.2f} | {r.objective.distance:.2f} "
                     f"| {rel} | {100 * r.gap:.1f}% | {r.runtime_s:.3f} |")
    bound = next(iter(results.values())).bound if results else None
    if bound is not None:
        lines.append("")
        lines.append(f"Lower bound on J for this instance: {bound.cost:.2f} (J_dist >= {bound.distance:.2f} m, "
                     f"J_time >= {bound.time:.2f} s); no plan can beat it, so the gap is at most how far "
                     "a plan is from optimal.")
    return "\n".join(lines) + "\n"


def run(
    output_dir: str | Path = "uvrp-demo",
    *,
    seed: int = 0,
    drones: int = DEFAULT_DRONES,
    missions: int = DEFAULT_MISSIONS,
    mu: float = DEFAULT_MU,
    quiet: bool = False,
    simulate: bool = True,
    echo: Callable[[str], None] = print,
) -> DemoResult:
    out = as_path(output_dir)
    switches = [flag(quiet), flag(simulate)]
    for name, value, switch in (("quiet", quiet, switches[0]), ("simulate", simulate, switches[1])):
        if switch is None:
            raise UvrpError(f"{name}: must be True or False, got {shown(value)}")
    quiet, simulate = switches
    check_callback(echo, "echo")
    if echo is None and not quiet:
        raise UvrpError("echo: must be a function when not quiet")
    if out.exists() and not out.is_dir():
        raise UvrpError(f"{out}: exists and is not a folder")
    for name in OUTPUT_FILES:  # before the solves: a file that cannot be written stops them all
        if simulate or not name.startswith("simulation-"):
            check_writable(out / name, "output_dir")
    # Depots apart so that the swarm can take off safely in the simulation.
    problem = generate("paper", drones, missions, seed, min_depot_separation=DEPOT_SEPARATION_M)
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
    best = results[DEFAULT_SOLVER]
    say(f"{DEFAULT_SOLVER} (the default solver): J {best.cost:.2f}, at most {100 * best.gap:.1f}% above the optimum "
        f"(lower bound {best.bound.cost:.2f}).")
    if simulate:
        from .sim import simulate as fly

        with bar("simulating the plan", None, quiet, unit="s") as b:
            sim = fly(problem, best.solution, seed=seed, progress=SimBar(b))
        files.append(sim.write_log(out / f"simulation-{DEFAULT_SOLVER}.json"))
        say(f"Simulated in PyBullet, coordinated by prioritised planning in space-time ({DEFAULT_SOLVER} plan):")
        say(sim.report.summary())
        say("")
    from .plotting import plot_plan
    from .viewer import predicted_log, write_replay

    files += plot_plan(problem, best.solution, out)
    log = sim.log if simulate else predicted_log(problem, best.solution)
    files.append(write_replay(log, out / "replay.html", f"uvrp demo: {DEFAULT_SOLVER} plan, {drones} drones, "
                                                        f"{missions} missions"))
    say("Files (open replay.html in a browser):")
    for f in files:
        say(f"  {f}")
    return DemoResult(problem, results, tuple(files), table)
