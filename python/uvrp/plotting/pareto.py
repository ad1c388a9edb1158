"""The Pareto figure: every run as a point of J_time against J_dist, coloured by mu, and each
solver's front as a line."""

from __future__ import annotations

from pathlib import Path

from ..tables import ParetoData
from ._io import image_format, pyplot, render, save

MARKERS = ("o", "^", "s", "D", "v")
LINES = ("-", "--", ":", "-.")


def pareto_image(result: ParetoData, fmt: str = "png") -> bytes:
    """The figure, rendered."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=120)
    cmap = plt.get_cmap("viridis")
    lo, hi = min(result.mus), max(result.mus)
    if hi <= lo:  # one mu (or all equal): a colour scale still needs a width
        lo, hi = max(0.0, lo - 0.05), min(1.0, hi + 0.05)
    norm = plt.Normalize(lo, hi)
    for s_idx, solver in enumerate(result.solvers):
        marker = MARKERS[s_idx % len(MARKERS)]
        for mu in dict.fromkeys(result.mus):
            pts = result.points(solver, mu)
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=14, marker=marker, color=cmap(norm(mu)),
                       alpha=0.55, linewidths=0)
        f = result.front(solver)
        ax.plot([p[0] for p in f], [p[1] for p in f], LINES[s_idx % len(LINES)], color="black", lw=1.4,
                marker=marker, ms=4, label=f"{solver} front ({len(f)} plans)")
    fig.colorbar(plt.cm.ScalarMappable(cmap=cmap, norm=norm), ax=ax, label="mu (weight of J_dist)")
    ax.set_xlabel("J_dist: total distance flown (m)")
    ax.set_ylabel("J_time: makespan (s)")
    ax.set_title(f"Pareto fronts, n={result.drones} drones, m={result.missions} payloads, "
                 f"{result.runs} run{'s' if result.runs != 1 else ''} per mu")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    return render(fig, fmt)


def pareto_figure(result: ParetoData, path: str | Path) -> Path:
    return save(pareto_image(result, image_format(path)), path)
