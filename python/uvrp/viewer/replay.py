"""Builds the replay page: the data goes into the page as JSON, the drawing is plain canvas 2D."""

from __future__ import annotations

import json
import re
from bisect import bisect_right
from importlib import resources
from pathlib import Path
from typing import Any

from ..io import problem_to_dict, write_text
from ..errors import UvrpError
from ..limits import finite, shown
from ..model import Problem, Solution, check_plan
from ..schedule import Leg, Timeline, predict
from .log import LOG_FORMAT, scene

FRAME_RATE_HZ = 10.0
"""Only used when a plan has too many leg ends to give each its own frame."""
ALTITUDE_M = 0.5
GROUND_M = 0.05
LANDING_S = 0.5
"""How long the page shows a drone coming down after its last leg (the prediction has no landing)."""
MAX_PREDICTED_POSITIONS = 250_000
"""Drone positions (drones x frames) in a predicted replay: a page of a few MB at any size."""


def predicted_log(problem: Problem, solution: Solution, rate_hz: float = FRAME_RATE_HZ) -> dict[str, Any]:
    """A log in the simulator's format for the ideal timeline of a plan (no simulation).

    Drones fly straight at constant speed, and the page interpolates linearly between frames,
    so a frame at every leg's start and end replays the plan exactly. A plan with more leg ends
    than `MAX_PREDICTED_POSITIONS` allows is sampled evenly instead (at most `rate_hz`)."""
    check_plan(problem, solution)
    rate = finite(rate_hz)
    if rate is None or not rate > 0.0:
        raise UvrpError(f"rate_hz: must be a positive number of frames per second, got {shown(rate_hz)}")
    rate_hz = rate
    tl = predict(problem, solution)
    tracks = [_Track(legs, problem.drones[k].depot) for k, legs in enumerate(_legs_by_drone(tl, problem.num_drones))]
    frames = [_frame(t, tracks) for t in _frame_times(tl, tracks, rate_hz)]
    events = [{"t": round(tl.mission_start[i], 3), "kind": "pickup", "mission": i} for i in range(problem.num_missions)]
    events += [{"t": round(tl.mission_end[i], 3), "kind": "drop", "mission": i} for i in range(problem.num_missions)]
    return {"format": LOG_FORMAT, "source": "predicted", "problem": problem_to_dict(problem),
            "solution": {"order": list(solution.order), "drones": [list(g) for g in solution.drones]},
            "frames": frames, "events": sorted(events, key=lambda e: e["t"]), "paths": [],
            "summary": {"predicted_time_s": tl.makespan, "predicted_distance_m": tl.distance}}


def _legs_by_drone(tl: Timeline, n: int) -> list[list[Leg]]:
    """Each drone's legs with a duration, in time order (one pass, not one per drone)."""
    out: list[list[Leg]] = [[] for _ in range(n)]
    for leg in tl.legs:
        if leg.t1 > leg.t0:
            out[leg.drone].append(leg)
    return out


class _Track:
    """Where one drone is at a time: legs back to back, then landed at its depot."""

    def __init__(self, legs: list[Leg], depot: tuple[float, float]) -> None:
        self.legs = legs
        self.starts = [leg.t0 for leg in legs]
        self.end = legs[-1].t1 if legs else 0.0
        self.home = legs[-1].end if legs else depot
        self.flies = bool(legs)

    def at(self, t: float) -> tuple[list[float], int | None]:
        """[x, y, z] and the mission whose group the drone is in (None outside one). A leg owns
        its start, not its end, so a frame at a lift's start already shows the group."""
        j = bisect_right(self.starts, t) - 1
        if j < 0 or t > self.end:
            landed = t > self.end or not self.flies
            return [round(self.home[0], 4), round(self.home[1], 4), GROUND_M if landed else ALTITUDE_M], None
        leg = self.legs[j]
        f = min(1.0, (t - leg.t0) / (leg.t1 - leg.t0))
        x = leg.start[0] + (leg.end[0] - leg.start[0]) * f
        y = leg.start[1] + (leg.end[1] - leg.start[1]) * f
        group = leg.mission if leg.kind in ("lift", "carry", "drop") and t < leg.t1 else None
        return [round(x, 4), round(y, 4), ALTITUDE_M], group


def _frame_times(tl: Timeline, tracks: list[_Track], rate_hz: float) -> list[float]:
    """Every leg's start and end (and each landing), or an even sampling if they are too many.
    Frames are taken at the exact times (a frame a hair before a lift would miss the group)
    and logged to the millisecond, one per millisecond at most."""
    ends = [0.0, tl.makespan]
    for track in tracks:
        ends += [leg.t0 for leg in track.legs]
        if track.legs:
            ends += [track.end, track.end + LANDING_S]
    exact = {round(t, 3): t for t in sorted(ends)}  # the latest time of each millisecond
    budget = max(2, MAX_PREDICTED_POSITIONS // max(1, len(tracks)))
    if len(exact) <= budget:
        return sorted(exact.values())
    end = max(ends)
    steps = max(1, min(budget - 1, int(end * rate_hz)))
    return [end * j / steps for j in range(steps + 1)]


def _frame(t: float, tracks: list[_Track]) -> dict[str, Any]:
    states = [track.at(t) for track in tracks]
    return {"t": round(t, 3), "positions": [p for p, _ in states], "groups": [g for _, g in states]}


def replay_html(log: dict[str, Any], title: str = "uvrp replay") -> str:
    """The page for a log; a damaged log raises `UvrpError` naming the field."""
    if not isinstance(title, str):
        raise UvrpError(f"title: must be text, got {type(title).__name__}")
    data = json.dumps(scene(log), separators=(",", ":"), allow_nan=False)
    data = data.replace("<", "\\u003c")  # "<" occurs only inside strings: no "</script>" or "<!--" in the page
    template = resources.files(__package__).joinpath("replay.html").read_text(encoding="utf-8")
    fills = {"__TITLE__": _html_text(title), "__DATA__": data}
    return re.sub("__TITLE__|__DATA__", lambda match: fills[match.group()], template)  # one pass: no fill is re-read


def _html_text(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def write_replay(log: dict[str, Any], path: str | Path, title: str = "uvrp replay") -> Path:
    """Checks the log, builds the page, then writes it (nothing is written for a damaged log)."""
    return write_text(path, replay_html(log, title))
