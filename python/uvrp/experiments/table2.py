"""The paper's "Comparison of SAGA against Random Assignment" table, reproduced.

For each size `(n, m)`, K paper-preset instances; every solver runs on every instance; the
table gives mean and 95% confidence interval of J_time, J_dist and J, beside the paper's values.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..evaluation import DEFAULT_MU
from ..generate import generate
from ..io import write_json
from ..solve import solve
from ..stats import mean_ci
from .runners import Runner, default_runner

SIZES: tuple[tuple[int, int], ...] = ((4, 60), (5, 60), (4, 100), (5, 100), (4, 300), (8, 300), (20, 300))
METRICS = ("time", "distance", "cost")
LABELS = {"random": "RA", "saga": "SAGA"}

#: The paper's table: (n, m) -> algorithm -> metric -> (mean, 95% half-width).
PAPER: dict[tuple[int, int], dict[str, dict[str, tuple[float, float]]]] = {
    (4, 60): {"RA": {"time": (378.48, 24.14), "distance": (506.31, 30.37), "cost": (403.6, 25.4)},
              "SAGA": {"time": (310.08, 9.0), "distance": (495.46, 11.28), "cost": (347.0, 9.5)}},
    (5, 60): {"RA": {"time": (334.98, 25.39), "distance": (509.19, 31.06), "cost": (369.8, 26.5)},
              "SAGA": {"time": (242.49, 6.59), "distance": (491.08, 10.60), "cost": (292.6, 7.4)}},
    (4, 100): {"RA": {"time": (644.58, 9.21), "distance": (854.42, 10.27), "cost": (686.0, 9.4)},
               "SAGA": {"time": (520.03, 9.55), "distance": (828.08, 9.34), "cost": (581.6, 9.5)}},
    (5, 100): {"RA": {"time": (573.60, 9.84), "distance": (850.42, 13.52), "cost": (628.4, 10.8)},
               "SAGA": {"time": (411.63, 9.047), "distance": (829.00, 14.16), "cost": (494.8, 10.1)}},
    (4, 300): {"RA": {"time": (2044.24, 22.58), "distance": (2641.69, 27.75), "cost": (2163.4, 23.6)},
               "SAGA": {"time": (1716.57, 29.35), "distance": (2613.04, 32.59), "cost": (1895.4, 29.9)}},
    (8, 300): {"RA": {"time": (1378.08, 17.98), "distance": (2651.36, 29.711), "cost": (1632.6, 20.3)},
               "SAGA": {"time": (911.13, 18.12), "distance": (2551.94, 30.14), "cost": (1422.0, 20.524)}},
    (20, 300): {"RA": {"time": (699.15, 11.84), "distance": (2650.66, 34.11), "cost": (1089.2, 16.3)},
                "SAGA": {"time": (515.20, 14.97), "distance": (2487.90, 39.05), "cost": (909.7, 19.8)}},
}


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


@dataclass(frozen=True)
class Table2:
    rows: tuple[dict[str, Any], ...]
    """One per instance: the instance and each solver's objectives and runtime."""
    sizes: tuple[tuple[int, int], ...]
    solvers: tuple[str, ...]
    mu: float
    seed: int

    def summary(self) -> list[dict[str, Any]]:
        """Mean and 95% half-width per size, solver and metric, with the paper's value."""
        out = []
        for n, m in self.sizes:
            rows = [r for r in self.rows if (r["n"], r["m"]) == (n, m)]
            for solver in self.solvers:
                entry: dict[str, Any] = {"n": n, "m": m, "solver": solver, "instances": len(rows)}
                for metric in (*METRICS, "runtime_s"):
                    entry[metric] = mean_ci([r[solver][metric] for r in rows])
                paper = PAPER.get((n, m), {}).get(LABELS.get(solver, ""))
                entry["paper"] = paper
                out.append(entry)
        return out

    def markdown(self) -> str:
        k = len(self.rows) // max(1, len(self.sizes))
        lines = [
            f"SAGA against random assignment (RA): mean ± 95% CI over {k} paper-preset instances per size, "
            f"mu {self.mu:g}, seed {self.seed}. `paper` is the paper's value, `ratio` ours / paper; "
            "`match` says whether our mean lies in the paper's 95% CI or within 5% of its mean.",
            "",
            "| n, m | Alg | J_time (s) | paper | ratio | J_dist (m) | paper | ratio | J | paper | ratio | match | runtime (s) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for e in self.summary():
            cells = [f"{e['n']}, {e['m']}", LABELS.get(e["solver"], e["solver"])]
            verdicts = []
            for metric in METRICS:
                mean, half = e[metric]
                cells.append(f"{mean:.2f} ± {half:.2f}")
                if e["paper"]:
                    pm, ph = e["paper"][metric]
                    cells += [f"{pm:.2f} ± {ph:.2f}", f"{mean / pm:.3f}"]
                    verdicts.append(_match(mean, pm, ph))
                else:
                    cells += ["", ""]
            cells.append(_worst(verdicts) if verdicts else "")
            cells.append(f"{e['runtime_s'][0]:.3f}")
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def summary_csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["n", "m", "solver", "instances"]
                   + [f"{m}_{s}" for m in (*METRICS, "runtime_s") for s in ("mean", "ci95")]
                   + [f"paper_{m}_{s}" for m in METRICS for s in ("mean", "ci95")])
        for e in self.summary():
            row = [e["n"], e["m"], e["solver"], e["instances"]]
            row += [f"{v:.6g}" for metric in (*METRICS, "runtime_s") for v in e[metric]]
            row += [v for metric in METRICS for v in (e["paper"][metric] if e["paper"] else ("", ""))]
            w.writerow(row)
        return buf.getvalue()

    def instances_csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["n", "m", "instance", "instance_seed"]
                   + [f"{s}_{m}" for s in self.solvers for m in (*METRICS, "runtime_s")])
        for r in self.rows:
            w.writerow([r["n"], r["m"], r["instance"], r["instance_seed"]]
                       + [f"{r[s][m]:.6g}" for s in self.solvers for m in (*METRICS, "runtime_s")])
        return buf.getvalue()

    def write(self, directory: str | Path) -> list[Path]:
        """Writes table2.md, table2.csv, instances.csv, table2.json and the figure table2.png."""
        from ..io import write_text

        d = Path(directory)
        paths = [
            write_text(d / "table2.md", self.markdown()),
            write_text(d / "table2.csv", self.summary_csv()),
            write_text(d / "instances.csv", self.instances_csv()),
            write_json(d / "table2.json", {"mu": self.mu, "seed": self.seed, "solvers": list(self.solvers),
                                           "sizes": [list(s) for s in self.sizes], "rows": list(self.rows)}),
        ]
        from ..plotting.table2 import table2_figure

        paths.append(table2_figure(self, d / "table2.png"))
        return paths


def _match(mean: float, paper_mean: float, paper_half: float) -> str:
    if abs(mean - paper_mean) <= paper_half:
        return "in CI"
    if abs(mean / paper_mean - 1) <= 0.05:
        return "within 5%"
    return f"off {100 * (mean / paper_mean - 1):+.0f}%"


def _worst(verdicts: list[str]) -> str:
    off = [v for v in verdicts if v.startswith("off")]
    if off:
        return ", ".join(off)
    return "within 5%" if "within 5%" in verdicts else "in CI"


def run(
    instances: int = 100,
    sizes: Sequence[tuple[int, int]] = SIZES,
    *,
    seed: int = 0,
    mu: float = DEFAULT_MU,
    solvers: Sequence[str] = ("random", "saga"),
    runner: Runner | None = None,
    on_done: Callable[[], None] | None = None,
) -> Table2:
    todo = tasks(instances, sizes, seed, mu, solvers)
    rows = (runner or default_runner()).map(run_task, todo, on_done)
    return Table2(tuple(rows), tuple(tuple(s) for s in sizes), tuple(solvers), mu, seed)
