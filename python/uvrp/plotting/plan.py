"""Figures of one plan: the routes on the map and the timeline (Gantt) of every drone.

Any valid plan draws, however degenerate: no missions, every point in one place (zero extent,
zero makespan), one drone or hundreds, coordinates of a million metres, thousands of missions
(labels and arrows are left out where they would only be clutter).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import UvrpError
from ..model import Problem, Solution, check_plan
from ..schedule import Timeline, predict
from ..tables import write_files
from ._io import checked_format, image_format, pyplot, render, save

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

#: Beyond these, per-item labels and arrows are clutter (and slow to draw): left out.
MAX_LABELLED_MISSIONS = 200
MAX_LABELLED_DRONES = 40
MAX_LEGEND_DRONES = 10
#: The smallest side of the map (m), so that a plan whose points coincide still has axes.
MIN_MAP_SPAN_M = 1.0
#: The timeline's height grows with the drones up to this (inches); beyond, bars get thinner.
MAX_TIMELINE_HEIGHT_IN = 24.0


def drone_colours(n: int) -> list:
    cmap = pyplot().get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(k % cmap.N) for k in range(n)]


@dataclass(frozen=True)
class Bar:
    drone: int
    kind: str
    mission: int | None
    start_s: float
    end_s: float


def _timeline_of(problem: Problem, solution: Solution, timeline: Timeline | None) -> Timeline:
    """`timeline` if it is this plan's (its missions, drones and groups), else an error; its
    prediction if None. A timeline of another plan would be drawn as this one's."""
    check_plan(problem, solution)
    if timeline is None:
        return predict(problem, solution)
    if not isinstance(timeline, Timeline):
        raise UvrpError(f"timeline: must be a uvrp.schedule.Timeline or None, got {type(timeline).__name__}")
    n, m = problem.num_drones, problem.num_missions
    fits = len(timeline.mission_start) == m and len(timeline.drone_finish) == n and all(
        0 <= leg.drone < n and (leg.mission is None or (0 <= leg.mission < m and leg.drone in solution.drones[leg.mission]))
        for leg in timeline.legs)
    if not fits:
        raise UvrpError("timeline: is not this plan's (its missions, drones or groups differ); leave it out to predict it")
    return timeline


def timeline_bars(timeline: Timeline) -> list[Bar]:
    """The bars the timeline figure draws, straight from the scheduler's legs."""
    if not isinstance(timeline, Timeline):
        raise UvrpError(f"timeline: must be a uvrp.schedule.Timeline, got {type(timeline).__name__}")
    return [Bar(leg.drone, leg.kind, leg.mission, leg.t0, leg.t1) for leg in timeline.legs if leg.t1 > leg.t0]


# -- timeline ------------------------------------------------------------------------------------

def timeline_image(problem: Problem, solution: Solution, timeline: Timeline | None = None,
                   fmt: str = "png") -> bytes:
    """The timeline figure, rendered."""
    tl = _timeline_of(problem, solution, timeline)
    fmt = checked_format(fmt)
    plt = pyplot()
    n = problem.num_drones
    bars = timeline_bars(tl)
    fig, ax = plt.subplots(figsize=(11, min(MAX_TIMELINE_HEIGHT_IN, 1.2 + 0.55 * n)), dpi=110)
    _draw_bars(ax, bars, n)
    _label_carries(ax, bars, tl.makespan, problem.num_missions)
    _mark_makespan(ax, tl.makespan, n)
    _drone_axis(ax, n)
    ax.set_xlim(0, max(tl.makespan, 1.0) * 1.08)  # a zero makespan still gets a time axis
    ax.set_xlabel("time (s)")
    ax.set_title(f"Timeline: {problem.num_missions} missions, {n} drones (numbers: missions carried)")
    _kinds_legend(ax, bars)
    ax.grid(axis="x", alpha=0.3)
    return render(fig, fmt)


def _draw_bars(ax, bars: list[Bar], n: int) -> None:
    """One artist per drone and kind (not per bar), so thousands of legs draw quickly."""
    spans: dict[tuple[int, str], list[tuple[float, float]]] = {}
    for b in bars:
        spans.setdefault((b.drone, b.kind), []).append((b.start_s, b.end_s - b.start_s))
    edge = 0.4 if len(bars) <= 2000 else 0.0  # white separators would swamp thin bars
    for (drone, kind), xranges in spans.items():
        ax.broken_barh(xranges, (drone - 0.31, 0.62), facecolors=KIND_COLOURS[kind], edgecolor="white",
                       linewidth=edge)


def _label_carries(ax, bars: list[Bar], makespan: float, missions: int) -> None:
    if missions > MAX_LABELLED_MISSIONS:
        return
    for b in bars:
        if b.kind == "carry" and b.end_s - b.start_s > 0.035 * makespan:
            ax.text((b.start_s + b.end_s) / 2, b.drone, str(b.mission), ha="center", va="center", fontsize=7,
                    color="white")


def _mark_makespan(ax, makespan: float, n: int) -> None:
    ax.axvline(makespan, color="#c62828", lw=1.5, ls="--")
    ax.text(makespan, n - 0.45, f" makespan {makespan:.1f} s", color="#c62828", va="bottom", fontsize=9)


def _drone_axis(ax, n: int) -> None:
    from matplotlib.ticker import MaxNLocator

    if n <= MAX_LABELLED_DRONES:
        ax.set_yticks(range(n), [f"drone {k}" for k in range(n)])
    else:
        ax.yaxis.set_major_locator(MaxNLocator(nbins=20, integer=True))
        ax.set_ylabel("drone")
    ax.set_ylim(n - 0.4, -0.6)


def _kinds_legend(ax, bars: list[Bar]) -> None:
    from matplotlib.patches import Patch
    from matplotlib.transforms import offset_copy

    used = [k for k in KIND_LABELS if any(b.kind == k for b in bars)]
    if not used:  # nothing flies: say so instead of an empty legend
        ax.text(0.5, 0.5, "no flights: every drone stays at its depot", transform=ax.transAxes, ha="center",
                va="center", color="#555")
        return
    below_the_label = offset_copy(ax.transAxes, fig=ax.figure, y=-0.5, units="inches")  # at any height
    ax.legend(handles=[Patch(color=KIND_COLOURS[k], label=KIND_LABELS[k]) for k in used], loc="upper center",
              bbox_to_anchor=(0.5, 0.0), bbox_transform=below_the_label, ncol=len(used), frameon=False)


def timeline_figure(problem: Problem, solution: Solution, path: str | Path, timeline: Timeline | None = None) -> Path:
    return save(timeline_image(problem, solution, timeline, image_format(path)), path)


# -- routes --------------------------------------------------------------------------------------

def routes_image(problem: Problem, solution: Solution, timeline: Timeline | None = None,
                 fmt: str = "png") -> bytes:
    """The routes figure, rendered."""
    tl = _timeline_of(problem, solution, timeline)
    fmt = checked_format(fmt)
    plt = pyplot()
    colours = drone_colours(problem.num_drones)
    fig, ax = plt.subplots(figsize=(8, 7.5), dpi=110)
    bounds = _map_bounds(problem)
    span = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    _draw_missions(ax, problem, solution)
    _draw_routes(ax, tl, problem.num_drones, colours, span)
    _draw_points(ax, problem, colours)
    _routes_legend(ax, problem.num_drones, colours)
    ax.set_xlim(bounds[0], bounds[2])
    ax.set_ylim(bounds[1], bounds[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Routes: {problem.num_missions} missions, {problem.num_drones} drones")
    ax.grid(alpha=0.25)
    return render(fig, fmt)


def _map_bounds(problem: Problem) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1): every depot, pickup and delivery with a margin, a square of at least
    MIN_MAP_SPAN_M when the points coincide."""
    pts = [d.depot for d in problem.drones] + [p for ms in problem.missions for p in (ms.pickup, ms.delivery)]
    pts = pts or [(0.0, 0.0)]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    half = max(max(xs) - min(xs), max(ys) - min(ys), MIN_MAP_SPAN_M) / 2 * 1.08
    return cx - half, cy - half, cx + half, cy + half


def _draw_missions(ax, problem: Problem, solution: Solution) -> None:
    """Pickup -> delivery of every mission; a wide band under the lines shows a group."""
    from matplotlib.collections import LineCollection

    segments = [(ms.pickup, ms.delivery) for ms in problem.missions]
    widths = [3 + 3.5 * len(solution.drones[i]) for i in range(problem.num_missions)]
    grouped = [(s, w) for s, w, g in zip(segments, widths, solution.drones) if len(g) > 1]
    if grouped:
        ax.add_collection(LineCollection([s for s, _ in grouped], linewidths=[w for _, w in grouped],
                                         colors="#ffcc80", capstyle="round", zorder=1, alpha=0.8))
    if problem.num_missions > MAX_LABELLED_MISSIONS:
        ax.add_collection(LineCollection(segments, colors="#555", linewidths=0.5, zorder=3))
        return
    for i, ((x0, y0), (x1, y1)) in enumerate(segments):
        ax.annotate("", xy=(x1, y1), xytext=(x0, y0), zorder=3,
                    arrowprops={"arrowstyle": "-|>", "color": "#555", "lw": 0.8, "shrinkA": 4, "shrinkB": 4})
        ax.text(x0, y0, f" {i}", fontsize=7, color="#333", zorder=5, va="bottom")


def _draw_routes(ax, tl: Timeline, n: int, colours: list, span: float) -> None:
    """Each drone's route, offset by a small share of the map so that the members of one group
    stay visible side by side at any scale."""
    step = 0.006 * max(span, MIN_MAP_SPAN_M)
    for k in range(n):
        legs = [leg for leg in tl.of_drone(k) if leg.kind in ("empty", "carry", "return")]
        if not legs:
            continue
        d = step * (k - (n - 1) / 2) / max(1, n / 4)
        xs = [legs[0].start[0] + d] + [leg.end[0] + d for leg in legs]
        ys = [legs[0].start[1] + d] + [leg.end[1] + d for leg in legs]
        ax.plot(xs, ys, color=colours[k], lw=1.3, alpha=0.9, zorder=2)


def _draw_points(ax, problem: Problem, colours: list) -> None:
    ms = problem.missions
    ax.scatter([x.pickup[0] for x in ms], [x.pickup[1] for x in ms], s=28, facecolors="white",
               edgecolors="black", zorder=4)
    ax.scatter([x.delivery[0] for x in ms], [x.delivery[1] for x in ms], s=30, marker="v", color="black",
               zorder=4)
    depots = [d.depot for d in problem.drones]
    ax.scatter([p[0] for p in depots], [p[1] for p in depots], s=90, marker="s", c=colours, edgecolors="black",
               zorder=6)
    if len(depots) <= MAX_LABELLED_DRONES:
        for k, (x, y) in enumerate(depots):
            ax.text(x, y, f"  D{k}", fontsize=8, va="center", zorder=6)


def _routes_legend(ax, n: int, colours: list) -> None:
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], marker="s", ls="", color="grey", markeredgecolor="black", label="depot"),
               Line2D([], [], marker="o", ls="", markerfacecolor="white", color="black", label="pickup (mission no.)"),
               Line2D([], [], marker="v", ls="", color="black", label="delivery"),
               Line2D([], [], color="#ffcc80", lw=8, label="carried by a group")]
    handles += [Line2D([], [], color=colours[k], lw=2, label=f"drone {k}") for k in range(min(n, MAX_LEGEND_DRONES))]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)


def routes_figure(problem: Problem, solution: Solution, path: str | Path, timeline: Timeline | None = None) -> Path:
    return save(routes_image(problem, solution, timeline, image_format(path)), path)


# -- both ----------------------------------------------------------------------------------------

PLAN_FILES = ("routes.png", "timeline.png")
"""What `plot_plan` writes into its folder."""


def plan_images(problem: Problem, solution: Solution) -> dict[str, bytes]:
    """routes.png and timeline.png, rendered."""
    tl = predict(problem, solution)
    return dict(zip(PLAN_FILES, (routes_image(problem, solution, tl), timeline_image(problem, solution, tl))))


def plot_plan(problem: Problem, solution: Solution, directory: str | Path) -> list[Path]:
    """Writes routes.png and timeline.png into `directory`: both are rendered before either is
    written, so a figure that fails leaves neither file."""
    return write_files(directory, plan_images(problem, solution))
