"""Results of the paper's experiments as plain data: their summaries, tables and text files.

Both `experiments/` (which produces them) and `plotting/` (which draws them) use these types, so
they live below both and import neither. Writing goes through `write_files`: every file is
rendered in memory first, so a failure while rendering leaves no file behind.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .io import as_path, check_writable, json_text, write_bytes
from .stats import mean_ci

METRICS = ("time", "distance", "cost")
LABELS = {"random": "RA", "saga": "SAGA"}

#: The paper's SAGA-vs-RA table: (n, m) -> algorithm -> metric -> (mean, 95% half-width).
TABLE2_PAPER: dict[tuple[int, int], dict[str, dict[str, tuple[float, float]]]] = {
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

PARETO_PAPER_RUNS = 800


def write_files(directory: str | Path, files: Mapping[str, bytes | str]) -> list[Path]:
    """Writes already rendered files into `directory`, each atomically, in the given order; all
    are checked first, so one that cannot be written (a folder or a read-only file in its place)
    stops them all before any is."""
    d = as_path(directory)
    for name in files:
        check_writable(d / name, "-o")
    return [write_bytes(d / name, data.encode("utf-8") if isinstance(data, str) else data)
            for name, data in files.items()]


@dataclass(frozen=True)
class Table2Data:
    """The SAGA-vs-RA table: every solver on K paper-preset instances per size `(n, m)`."""

    rows: tuple[dict[str, Any], ...]
    """One per instance: the instance and each solver's objectives and runtime."""
    sizes: tuple[tuple[int, int], ...]
    solvers: tuple[str, ...]
    mu: float
    seed: int

    @property
    def instances_per_size(self) -> int:
        return len(self.rows) // max(1, len(self.sizes))

    def summary(self) -> list[dict[str, Any]]:
        """Mean and 95% half-width per size, solver and metric, with the paper's value."""
        out = []
        for n, m in self.sizes:
            rows = [r for r in self.rows if (r["n"], r["m"]) == (n, m)]
            for solver in self.solvers:
                entry: dict[str, Any] = {"n": n, "m": m, "solver": solver, "instances": len(rows)}
                for metric in (*METRICS, "runtime_s"):
                    entry[metric] = mean_ci([r[solver][metric] for r in rows])
                entry["paper"] = TABLE2_PAPER.get((n, m), {}).get(LABELS.get(solver, ""))
                out.append(entry)
        return out

    def markdown(self) -> str:
        lines = [
            f"SAGA against random assignment (RA): mean ± 95% CI over {self.instances_per_size} paper-preset "
            f"instances per size, mu {self.mu:g}, seed {self.seed}. `paper` is the paper's value, `ratio` ours / "
            "paper; `match` says whether our mean lies in the paper's 95% CI or within 5% of its mean.",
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

    def text_files(self) -> dict[str, str]:
        """table2.md, table2.csv, instances.csv and table2.json, rendered."""
        return {
            "table2.md": self.markdown(),
            "table2.csv": self.summary_csv(),
            "instances.csv": self.instances_csv(),
            "table2.json": json_text({"mu": self.mu, "seed": self.seed, "solvers": list(self.solvers),
                                      "sizes": [list(s) for s in self.sizes], "rows": list(self.rows)}),
        }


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


def front(points: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """The non-dominated points (minimising both coordinates), by increasing first coordinate."""
    out: list[tuple[float, float]] = []
    for x, y in sorted(set(points)):
        if not out or y < out[-1][1]:
            out.append((x, y))
    return out


@dataclass(frozen=True)
class ParetoData:
    """A mu sweep: every solver R times per mu on one instance, as (J_dist, J_time) points."""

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
                 f"{self.runs} runs per mu (the paper: {PARETO_PAPER_RUNS}).", "",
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

    def text_files(self) -> dict[str, str]:
        """pareto.csv, pareto.md and pareto.json, rendered."""
        return {
            "pareto.csv": self.csv(),
            "pareto.md": self.markdown(),
            "pareto.json": json_text({"drones": self.drones, "missions": self.missions,
                                      "instance_seed": self.instance_seed, "runs": self.runs,
                                      "mus": list(self.mus), "solvers": list(self.solvers),
                                      "rows": list(self.rows)}),
        }
