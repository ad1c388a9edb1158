"""The paper's SAGA-vs-RA table as a figure: J per size, ours beside the paper's, with 95% intervals."""

from __future__ import annotations

from pathlib import Path

from ..tables import LABELS, Table2Data
from ._io import image_format, pyplot, render, save


def table2_series(result: Table2Data) -> list[tuple[str, list[float], list[float], int, bool]]:
    """(label, means, half-widths, solver index, is the paper's) per bar series: each solver,
    and the paper's values beside it where the paper has every size."""
    summary = {(e["n"], e["m"], e["solver"]): e for e in result.summary()}
    series = []
    for s_idx, solver in enumerate(result.solvers):
        label = LABELS.get(solver, solver)
        ours = [summary[(n, m, solver)] for n, m in result.sizes]
        series.append((f"{label} (ours)", [e["cost"][0] for e in ours], [e["cost"][1] for e in ours], s_idx, False))
        if all(e["paper"] for e in ours):
            series.append((f"{label} (paper)", [e["paper"]["cost"][0] for e in ours],
                           [e["paper"]["cost"][1] for e in ours], s_idx, True))
    return series


def table2_image(result: Table2Data, fmt: str = "png") -> bytes:
    """The figure, rendered."""
    import numpy as np

    plt = pyplot()
    series = table2_series(result)
    sizes = list(result.sizes)
    fig, ax = plt.subplots(figsize=(max(10, 0.9 * len(sizes) * max(1, len(series)) / 2), 4.8), dpi=110)
    width = 0.8 / max(1, len(series))
    x = np.arange(len(sizes))
    colours = plt.get_cmap("tab20").colors
    for j, (label, means, halves, s_idx, paper) in enumerate(series):
        # tab20 comes in pairs: a solver's dark shade for ours, its light shade for the paper's
        ax.bar(x + (j - (len(series) - 1) / 2) * width, means, width, yerr=halves, capsize=2, label=label,
               color=colours[(2 * s_idx + paper) % len(colours)], hatch="//" if paper else None,
               edgecolor="black", linewidth=0.4)
    ax.set_xticks(x, [f"n={n}, m={m}" for n, m in sizes], rotation=30 if len(sizes) > 8 else 0)
    ax.set_ylim(bottom=0)  # costs are non-negative; also gives all-zero bars an axis
    ax.set_ylabel("J = 0.2 J_dist + 0.8 J_time (mean, 95% CI)")
    k = result.instances_per_size
    ax.set_title(f"SAGA against random assignment, {k} instance{'s' if k != 1 else ''} per size")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return render(fig, fmt)


def table2_figure(result: Table2Data, path: str | Path) -> Path:
    return save(table2_image(result, image_format(path)), path)
