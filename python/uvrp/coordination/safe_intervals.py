"""Timing a spatial path around others' trajectories: safe-interval path planning (SIPP,
Phillips and Likhachev 2011) along one fixed path.

OMPL plans in space only (its Python bindings have no space-time planner), so a path is given a
schedule here: the path is cut into waypoints at most `step` apart; each waypoint's *safe
intervals* are the times when no obstacle trajectory comes within its clearance of it; a search
over (waypoint, safe interval) pairs finds the earliest arrival at the goal, waiting at waypoints
where that helps, and keeps the goal for `dwell` seconds after (for ever by default). Earliest
arrival in each safe interval is all that needs keeping: any later arrival in the same interval
is reached from it by waiting.

Safety does not rest on the discretisation: every move is checked exactly against every
obstacle (`trajectory.move_within`), and so is the whole result before it is returned.

Completeness used by the coordination (`safety`): once every obstacle has made its last move
(`settled`), each move is tried at that moment too; so if the start is safe from `depart` for
ever and the whole path is clear of where the obstacles finally stand, a schedule is found.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import UvrpError
from ..limits import shown
from . import arguments
from .trajectory import (SAME_POINT_M, TIME_EPS, Point, Trajectory, as_trajectory, move_within, near_box,
                         points_within)

#: Obstacles: another agent's trajectory and the distance to keep from its centre.
Obstacle = tuple[Trajectory, float]

#: Departure retries per move when the straight move itself meets an obstacle.
MAX_RETRIES = 48
#: Safe intervals keep the full clearance, moves this much less and the final check twice this
#: much less, so that rounding at a touching moment never rejects what the search built.
SLACK_M = 1e-9


@dataclass(frozen=True)
class _State:
    waypoint: int
    interval: int
    arrival: float
    parent: _State | None
    departed: float
    """When the agent left the previous waypoint (equal to `arrival` at the start)."""


def as_obstacles(value: Any, where: str, dims: int) -> list[Obstacle]:
    """`value` as a list of (trajectory, clearance) pairs in `dims` dimensions."""
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
        raise UvrpError(f"{where}: must be a sequence of (trajectory, clearance) pairs, got {shown(value)}")
    out = []
    for i, pair in enumerate(value):
        if not isinstance(pair, (tuple, list)) or len(pair) != 2:
            raise UvrpError(f"{where}[{i}]: must be a (trajectory, clearance) pair, got {shown(pair)}")
        out.append((as_trajectory(pair[0], f"{where}[{i}][0]", dims),
                    arguments.number(pair[1], f"{where}[{i}][1]", 0.0)))
    return out


def waypoints(path: Sequence[Point], step: float) -> list[Point]:
    """The path's corners and enough points between them that none are more than `step` apart."""
    path = arguments.points(path, "path")
    step = arguments.number(step, "step", 0.0, above=True)
    ratios = [math.dist(p, q) / step for p, q in zip(path, path[1:])]  # inf for a step of 5e-324
    if sum(ratios) + len(ratios) + 1 > arguments.MAX_WAYPOINTS:
        raise UvrpError(f"step: cuts the path ({sum(map(math.dist, path, path[1:])):.4g} long) into more than "
                        f"{arguments.MAX_WAYPOINTS:,} waypoints; a larger step cuts it into fewer")
    pieces = [max(1, math.ceil(r)) for r in ratios]
    out = [path[0]]
    for (p, q), n in zip(zip(path, path[1:]), pieces):
        out.extend(tuple(a + (b - a) * k / n for a, b in zip(p, q)) for k in range(1, n + 1))
    return out


def safe_intervals(point: Point, obstacles: Sequence[Obstacle], t0: float) -> list[tuple[float, float]]:
    """The times from `t0` on when standing at `point` keeps every obstacle's clearance; the last
    interval ends at infinity if the point stays clear once every obstacle has stopped."""
    point = arguments.point(point, "point")
    obstacles = as_obstacles(obstacles, "obstacles", len(point))
    return all_safe_intervals([point], obstacles, arguments.number(t0, "t0"))[0]


def all_safe_intervals(points: Sequence[Point], obstacles: Sequence[Obstacle],
                       t0: float) -> list[list[tuple[float, float]]]:
    """`safe_intervals` of every point, computed together (the same result)."""
    settled = max([t0, *(o.end for o, _ in obstacles)]) + 1.0
    unsafe: list[list[tuple[float, float]]] = [[] for _ in points]
    for other, clearance in obstacles:
        for i, found in enumerate(points_within(points, other, clearance, t0, settled)):
            unsafe[i].extend(found)
    out = []
    for spans in unsafe:
        spans.sort()
        free, at = [], t0
        for s, e in spans:
            if s > at + TIME_EPS:
                free.append((at, s))
            at = max(at, e)
        if at < settled - TIME_EPS:
            free.append((at, math.inf))
        out.append(free)
    return out


def relevant(obstacles: Sequence[Obstacle], path: Sequence[Point], t0: float) -> list[Obstacle]:
    """The obstacles that can come near the path at or after `t0` (the others cannot matter)."""
    dims = len(path[0])
    low = tuple(min(p[d] for p in path) for d in range(dims))
    high = tuple(max(p[d] for p in path) for d in range(dims))
    return [(o, c) for o, c in obstacles if near_box(o, low, high, c, t0)]


def time_path(path: Sequence[Point], speed: float, depart: float, obstacles: Sequence[Obstacle], *,
              step: float, dwell: float = math.inf, first_move: float | None = None) -> Trajectory | None:
    """The earliest schedule along `path` at `speed` from `depart` (not moving before
    `first_move`) that keeps every obstacle's clearance and then holds the goal for `dwell`
    seconds; None if there is none along this path."""
    path = arguments.points(path, "path")
    speed = arguments.number(speed, "speed", 0.0, above=True)
    depart = arguments.number(depart, "depart")
    obstacles = relevant(as_obstacles(obstacles, "obstacles", len(path[0])), path, depart)
    dwell = arguments.number(dwell, "dwell", 0.0, infinite=True)
    if first_move is not None:
        first_move = arguments.number(first_move, "first_move")
    points = waypoints(path, step)
    length = sum(map(math.dist, path, path[1:]))
    if not depart + length / speed <= arguments.MAX_MAGNITUDE:
        raise UvrpError(f"speed: {speed:g} flies the path ({length:.4g} long) from {depart:g} s to beyond "
                        f"{arguments.MAX_MAGNITUDE:g} s")
    for i, d in enumerate(map(math.dist, points, points[1:])):
        if d > SAME_POINT_M and d / speed <= TIME_EPS:
            raise UvrpError(f"speed: {speed:g} covers waypoint {i} to {i + 1} ({d:.3g} apart) in less than "
                            f"{TIME_EPS:g} s, which counts as no time; a move needs time")
    free = all_safe_intervals(points, obstacles, depart)
    start = next((j for j, (s, e) in enumerate(free[0]) if s <= depart + TIME_EPS and depart < e), None)
    if start is None:
        return None
    settled = max([depart, *(o.end for o, _ in obstacles)]) + TIME_EPS
    earliest = depart if first_move is None else max(depart, first_move)
    frontier = {start: _State(0, start, depart, None, depart)}
    for i in range(len(points) - 1):
        frontier = _advance(points, free, i, frontier, speed, obstacles, earliest if i == 0 else -math.inf, settled)
        if not frontier:
            return None
    goal = [s for s in frontier.values() if free[-1][s.interval][1] >= s.arrival + dwell]
    if not goal:
        return None
    best = min(goal, key=lambda s: s.arrival)
    trajectory = _unwind(best, points)
    if len(points) == 1 and first_move is not None and first_move > depart:
        trajectory = Trajectory((depart,), (points[0],))
    if not clear_of(trajectory, obstacles, depart, best.arrival + dwell):
        return None  # cannot happen if every move was checked; kept as the last line
    return trajectory


def _advance(points, free, i, frontier, speed, obstacles, earliest, settled) -> dict[int, _State]:
    """Earliest arrival in each safe interval of waypoint i + 1 from the states at waypoint i."""
    duration = math.dist(points[i], points[i + 1]) / speed
    reached: dict[int, _State] = {}
    for state in frontier.values():
        leave_by = free[i][state.interval][1]
        for j, (s, e) in enumerate(free[i + 1]):
            if e <= max(state.arrival, earliest) + duration:
                continue
            depart = max(state.arrival, earliest, s - duration)
            arrival = _first_clear_move(points[i], points[i + 1], depart, duration, min(leave_by, e - duration),
                                        obstacles, settled)
            if arrival is not None and (j not in reached or arrival < reached[j].arrival):
                reached[j] = _State(i + 1, j, arrival, state, arrival - duration)
    return reached


def _first_clear_move(p: Point, q: Point, depart: float, duration: float, latest: float,
                      obstacles: Sequence[Obstacle], settled: float) -> float | None:
    """The arrival of the first move p -> q departing in [depart, latest] that keeps every
    clearance, trying later departures past each conflict, and last the moment everything
    has stopped (`settled`)."""
    tries = [depart]
    for k in range(MAX_RETRIES + 1):
        if k == MAX_RETRIES:
            if settled <= depart:
                return None
            depart = settled  # the last try: everything holds still from here on
        if depart > latest + TIME_EPS:
            return None
        conflict = next((t for other, c in obstacles
                         if (t := move_within(p, q, depart, depart + duration, other, c - SLACK_M)) is not None), None)
        if conflict is None:
            return depart + duration
        if k == MAX_RETRIES:
            return None
        # Leave later: at least past the moment of conflict measured from the start of the move.
        depart += max(conflict - depart, duration / 8, 1e-3)
        tries.append(depart)
    return None


def _unwind(state: _State, points: Sequence[Point]) -> Trajectory:
    steps: list[_State] = []
    node: _State | None = state
    while node is not None:
        steps.append(node)
        node = node.parent
    steps.reverse()
    times, where = [steps[0].arrival], [points[0]]
    for s in steps[1:]:
        if s.departed > times[-1] + TIME_EPS:  # a wait at the previous waypoint
            times.append(s.departed)
            where.append(where[-1])
        times.append(s.arrival)
        where.append(points[s.waypoint])
    return Trajectory.trusted(tuple(times), tuple(where))


def clear_of(trajectory: Trajectory, obstacles: Sequence[Obstacle], t0: float, hold_until: float = math.inf) -> bool:
    """Whether `trajectory` (starting at `t0`) keeps every obstacle's clearance until `hold_until`."""
    t1 = max(hold_until, trajectory.end)
    if math.isinf(t1):
        t1 = max([trajectory.end, *(o.end for o, _ in obstacles)]) + 1.0
    ts, ps = trajectory.times, trajectory.points
    pieces = [(ps[0], ps[0], t0, ts[0])] if ts[0] > t0 else []
    pieces += [(ps[j], ps[j + 1], ts[j], ts[j + 1]) for j in range(len(ts) - 1) if ts[j + 1] > t0]
    pieces.append((ps[-1], ps[-1], max(ts[-1], t0), t1))
    # (The trajectory starts at t0: no piece reaches before it.)
    return all(move_within(p, q, a, b, other, c - 2 * SLACK_M) is None
               for other, c in obstacles for p, q, a, b in pieces if b > a)
