"""The paper's SAGA-vs-RA table as a figure: J per size, ours beside the paper's, with 95% intervals."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ._io import save

if TYPE_CHECKING:
    from ..experiments.table2 import Table2


def table2_figure(result: Table2, path: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..experiments.table2 import LABELS

    summary = result.summary()
    sizes = list(result.sizes)
    series = []
    for solver in result.solvers:
        label = LABELS.get(solver, solver)
        ours = [next(e for e in summary if (e["n"], e["m"]) == s and e["solver"] == solver) for s in sizes]
        series.append((f"{label} (ours)", [e["cost"][0] for e in ours], [e["cost"][1] for e in ours], None))
        if all(e["paper"] for e in ours):
            series.append((f"{label} (paper)", [e["paper"]["cost"][0] for e in ours],
                           [e["paper"]["cost"][1] for e in ours], "//"))
    fig, ax = plt.subplots(figsize=(10, 4.8), dpi=110)
    width = 0.8 / max(1, len(series))
    x = np.arange(len(sizes))
    colours = plt.get_cmap("tab20").colors
    for j, (label, means, halves, hatch) in enumerate(series):
        ax.bar(x + (j - (len(series) - 1) / 2) * width, means, width, yerr=halves, capsize=2, label=label,
               color=colours[(j // 2) * 2 + (1 if hatch else 0)], hatch=hatch, edgecolor="black", linewidth=0.4)
    ax.set_xticks(x, [f"n={n}, m={m}" for n, m in sizes])
    ax.set_ylabel("J = 0.2 J_dist + 0.8 J_time (mean, 95% CI)")
    ax.set_title(f"SAGA against random assignment, {len(result.rows) // max(1, len(sizes))} instances per size")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return save(fig, path)
