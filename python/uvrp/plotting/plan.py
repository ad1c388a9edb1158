"""Figures of one plan: the routes on the map and the timeline (Gantt) of every drone."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..model import Problem, Solution
from ..schedule import Timeline, predict
from ._io import save

#: Colours of the timeline's bars, by what the drone is doing.
KIND_COLOURS = {
    "empty": "#8fb8de",   # flying empty to a pickup
    "wait": "#f2c14e",    # waiting at the pickup for the rest of the group
    "lift": "#b07aa1",    # pickup service time
    "carry": "#2e7d32",   # carrying the payload
    "drop": "#b07aa1",    # drop-off service time
    "return": "#9e9e9e",  # flying home
}
KIND_LABELS = {"empty": "flying empty", "wait": "waiting for the group", "lift": "pickup / drop-off",
               "carry": "carrying", "return": "returning home"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def drone_colours(n: int) -> list:
    plt = _pyplot()
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(k % cmap.N) for k in range(n)]


@dataclass(frozen=True)
class Bar:
    drone: int
    kind: str
    mission: int | None
    start_s: float
    end_s: float


def timeline_bars(timeline: Timeline) -> list[Bar]:
    """The bars the timeline figure draws, straight from the scheduler's legs."""
    return [Bar(leg.drone, leg.kind, leg.mission, leg.t0, leg.t1) for leg in timeline.legs if leg.t1 > leg.t0]


def timeline_figure(problem: Problem, solution: Solution, path: str | Path, timeline: Timeline | None = None) -> Path:
    plt = _pyplot()
    from matplotlib.patches import Patch

    tl = timeline or predict(problem, solution)
    n = problem.num_drones
    bars = timeline_bars(tl)
    fig, ax = plt.subplots(figsize=(11, 1.2 + 0.55 * n), dpi=110)
    for b in bars:
        ax.barh(b.drone, b.end_s - b.start_s, left=b.start_s, height=0.62, color=KIND_COLOURS[b.kind],
                edgecolor="white", linewidth=0.4)
        if b.kind == "carry" and b.end_s - b.start_s > 0.035 * max(tl.makespan, 1e-9):
            ax.text((b.start_s + b.end_s) / 2, b.drone, str(b.mission), ha="center", va="center", fontsize=7,
                    color="white")
    ax.axvline(tl.makespan, color="#c62828", lw=1.5, ls="--")
    ax.text(tl.makespan, n - 0.45, f" makespan {tl.makespan:.1f} s", color="#c62828", va="bottom", fontsize=9)
    ax.set_yticks(range(n), [f"drone {k}" for k in range(n)])
    ax.set_ylim(n - 0.4, -0.6)
    ax.set_xlim(0, tl.makespan * 1.08 + 1e-9)
    ax.set_xlabel("time (s)")
    ax.set_title(f"Timeline: {problem.num_missions} missions, {n} drones (numbers: missions carried)")
    used = [k for k in KIND_LABELS if any(b.kind == k for b in bars)]
    ax.legend(handles=[Patch(color=KIND_COLOURS[k], label=KIND_LABELS[k]) for k in used],
              loc="upper center", bbox_to_anchor=(0.5, -0.18 - 0.05 / max(n, 1)), ncol=len(used), frameon=False)
    ax.grid(axis="x", alpha=0.3)
    return save(fig, path)


def routes_figure(problem: Problem, solution: Solution, path: str | Path, timeline: Timeline | None = None) -> Path:
    plt = _pyplot()
    from matplotlib.lines import Line2D

    tl = timeline or predict(problem, solution)
    n = problem.num_drones
    colours = drone_colours(n)
    fig, ax = plt.subplots(figsize=(8, 7.5), dpi=110)
    # Missions flown by a group: a wide band under the drones' own lines shows the group.
    for i, ms in enumerate(problem.missions):
        c = len(solution.drones[i])
        (x0, y0), (x1, y1) = ms.pickup, ms.delivery
        if c > 1:
            ax.plot([x0, x1], [y0, y1], color="#ffcc80", lw=3 + 3.5 * c, solid_capstyle="round", zorder=1, alpha=0.8)
        ax.annotate("", xy=(x1, y1), xytext=(x0, y0), zorder=3,
                    arrowprops={"arrowstyle": "-|>", "color": "#555", "lw": 0.8, "shrinkA": 4, "shrinkB": 4})
        ax.text(x0, y0, f" {i}", fontsize=7, color="#333", zorder=5, va="bottom")
    # Each drone's route, slightly offset so that members of one group stay visible side by side.
    for k in range(n):
        legs = [leg for leg in tl.of_drone(k) if leg.kind in ("empty", "carry", "return")]
        if not legs:
            continue
        dx = dy = 0.025 * (k - (n - 1) / 2) / max(1, n / 4)
        xs = [legs[0].start[0] + dx] + [leg.end[0] + dx for leg in legs]
        ys = [legs[0].start[1] + dy] + [leg.end[1] + dy for leg in legs]
        ax.plot(xs, ys, color=colours[k], lw=1.3, alpha=0.9, zorder=2)
    ax.scatter([ms.pickup[0] for ms in problem.missions], [ms.pickup[1] for ms in problem.missions], s=28,
               facecolors="white", edgecolors="black", zorder=4)
    ax.scatter([ms.delivery[0] for ms in problem.missions], [ms.delivery[1] for ms in problem.missions], s=30,
               marker="v", color="black", zorder=4)
    for k, d in enumerate(problem.drones):
        ax.scatter([d.depot[0]], [d.depot[1]], s=90, marker="s", color=colours[k], edgecolors="black", zorder=6)
        ax.text(d.depot[0], d.depot[1], f"  D{k}", fontsize=8, va="center", zorder=6)
    handles = [Line2D([], [], marker="s", ls="", color="grey", markeredgecolor="black", label="depot"),
               Line2D([], [], marker="o", ls="", markerfacecolor="white", color="black", label="pickup (mission no.)"),
               Line2D([], [], marker="v", ls="", color="black", label="delivery"),
               Line2D([], [], color="#ffcc80", lw=8, label="carried by a group")]
    handles += [Line2D([], [], color=colours[k], lw=2, label=f"drone {k}") for k in range(min(n, 10))]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Routes: {problem.num_missions} missions, {n} drones")
    ax.grid(alpha=0.25)
    return save(fig, path)


def plot_plan(problem: Problem, solution: Solution, directory: str | Path) -> list[Path]:
    """Writes routes.png and timeline.png into `directory`."""
    d = Path(directory)
    tl = predict(problem, solution)
    return [routes_figure(problem, solution, d / "routes.png", tl), timeline_figure(problem, solution, d / "timeline.png", tl)]
