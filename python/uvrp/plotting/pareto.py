"""The Pareto figure: every run as a point of J_time against J_dist, coloured by mu, and each
solver's front as a line."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ._io import save

if TYPE_CHECKING:
    from ..experiments.pareto import Pareto

MARKERS = ("o", "^", "s", "D", "v")
LINES = ("-", "--", ":", "-.")


def pareto_figure(result: Pareto, path: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=120)
    cmap = plt.get_cmap("viridis")
    lo, hi = min(result.mus), max(result.mus)
    for s_idx, solver in enumerate(result.solvers):
        for mu in result.mus:
            pts = result.points(solver, mu)
            colour = cmap((mu - lo) / (hi - lo) if hi > lo else 0.5)
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=14, marker=MARKERS[s_idx % len(MARKERS)],
                       color=colour, alpha=0.55, linewidths=0)
        f = result.front(solver)
        ax.plot([p[0] for p in f], [p[1] for p in f], LINES[s_idx % len(LINES)], color="black", lw=1.4,
                marker=MARKERS[s_idx % len(MARKERS)], ms=4, label=f"{solver} front ({len(f)} plans)")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(lo, hi))
    fig.colorbar(sm, ax=ax, label="mu (weight of J_dist)")
    ax.set_xlabel("J_dist: total distance flown (m)")
    ax.set_ylabel("J_time: makespan (s)")
    ax.set_title(f"Pareto fronts, n={result.drones} drones, m={result.missions} payloads, "
                 f"{result.runs} runs per mu")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    return save(fig, path)
