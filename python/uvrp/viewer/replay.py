"""Builds the replay page: the data goes into the page as JSON, the drawing is plain canvas 2D."""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import UvrpError
from ..io import problem_from_dict, problem_to_dict, write_text
from ..model import Problem, Solution
from ..schedule import predict

FRAME_RATE_HZ = 10.0
ALTITUDE_M = 0.5


def predicted_log(problem: Problem, solution: Solution, rate_hz: float = FRAME_RATE_HZ) -> dict[str, Any]:
    """A log in the simulator's format for the ideal timeline of a plan (no simulation)."""
    tl = predict(problem, solution)
    n = problem.num_drones
    legs = [tl.of_drone(k) for k in range(n)]
    end = tl.makespan
    frames = []
    steps = max(1, math.ceil(end * rate_hz))
    for j in range(steps + 1):
        t = min(end, j / rate_hz)
        positions, groups = [], []
        for k in range(n):
            x, y = problem.drones[k].depot
            flying, group = False, None
            for leg in legs[k]:
                if leg.t0 <= t <= leg.t1:
                    f = 0.0 if leg.t1 == leg.t0 else (t - leg.t0) / (leg.t1 - leg.t0)
                    x = leg.start[0] + (leg.end[0] - leg.start[0]) * f
                    y = leg.start[1] + (leg.end[1] - leg.start[1]) * f
                    flying = True
                    if leg.kind in ("lift", "carry", "drop"):
                        group = leg.mission
                    break
                if leg.t1 < t:
                    x, y = leg.end
                    flying = leg is not legs[k][-1]
            positions.append([round(x, 4), round(y, 4), ALTITUDE_M if flying else 0.05])
            groups.append(group)
        frames.append({"t": round(t, 3), "positions": positions, "groups": groups})
    events = [{"t": round(tl.mission_start[i], 3), "kind": "pickup", "mission": i} for i in range(problem.num_missions)]
    events += [{"t": round(tl.mission_end[i], 3), "kind": "drop", "mission": i} for i in range(problem.num_missions)]
    return {"format": "uvrp-simlog/1", "source": "predicted", "problem": problem_to_dict(problem),
            "solution": {"order": list(solution.order), "drones": [list(g) for g in solution.drones]},
            "frames": frames, "events": sorted(events, key=lambda e: e["t"]), "paths": [],
            "summary": {"predicted_time_s": tl.makespan, "predicted_distance_m": tl.distance}}


def _scene(log: dict[str, Any]) -> dict[str, Any]:
    """What the page needs, checked: the problem's points and the log's frames, events, paths."""
    if log.get("format") != "uvrp-simlog/1":
        raise UvrpError(f"log: not a uvrp simulation log (format {log.get('format')!r})")
    try:
        problem = problem_from_dict(log.get("problem"))
    except UvrpError as e:
        raise UvrpError(f"log: problem: {e}") from None
    frames = log.get("frames") or []
    if not frames:
        raise UvrpError("log: has no frames to replay")
    n = problem.num_drones
    for j, f in enumerate(frames):
        if len(f.get("positions", [])) != n or len(f.get("groups", [])) != n:
            raise UvrpError(f"log: frames[{j}] does not give every one of the {n} drones")
    return {
        "depots": [list(d.depot) for d in problem.drones],
        "pickups": [list(ms.pickup) for ms in problem.missions],
        "deliveries": [list(ms.delivery) for ms in problem.missions],
        "required": list(problem.required),
        "speed": problem.speed,
        "frames": frames,
        "events": log.get("events", []),
        "paths": log.get("paths", []),
        "source": log.get("source", "simulation"),
        "summary": log.get("summary", {}),
    }


def replay_html(log: dict[str, Any], title: str = "uvrp replay") -> str:
    template = resources.files(__package__).joinpath("replay.html").read_text(encoding="utf-8")
    data = json.dumps(_scene(log), separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    return template.replace("__TITLE__", title).replace("__DATA__", data)


def write_replay(log: dict[str, Any], path: str | Path, title: str = "uvrp replay") -> Path:
    return write_text(path, replay_html(log, title))
