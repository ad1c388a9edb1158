"""The ways a leg may take from one point to another, and their timing around the others: a short
leg straight from end to end first, then through the cruise altitude with shallow or vertical
climbs and descents;
for a leg that is held up, sidesteps, a higher cruise and OMPL's way round (`detour`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from . import detour
from .safe_intervals import Obstacle, relevant, time_path
from .safety import Airspace
from .trajectory import Point, Trajectory
from .view import PlanningError

Point2 = tuple[float, float]


def xy(p: Sequence[float]) -> Point2:
    return (p[0], p[1])


def toward(a: Point2, b: Point2, d: float) -> Point2:
    length = math.dist(a, b)
    if length <= 0:
        return a
    f = min(d / length, 1.0)
    return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f)


def paths(start: Point, goal: Point, air: Airspace, centre: Point2 | None = None) -> list[list[Point]]:
    """The ways from `start` to `goal`: for a short leg, the straight line between them
    (`_direct_first`); then through the cruise altitude, with a shallow climb and descent (one
    slope: `glide_m` per clearance of height, at most half the way);
    then, for a place of a formation around `centre`, descending onto it from
    outside the formation (over none of the other places); then each end vertical in turn, last
    both vertical (the way the liveness argument uses)."""
    a, b = xy(start), xy(goal)
    z = air.cruise_m
    g = min(air.glide_m, 0.5 * math.dist(a, b))
    vertical = [start, (*a, z), (*b, z), goal]
    if g <= air.step_m:
        return _direct_first(start, goal, [dedupe(vertical)], air)
    # One slope for every climb and descent: `glide_m` per clearance of height.
    g_up = min(air.glide_m * abs(z - start[2]) / air.clearance_m, 0.5 * math.dist(a, b)) if start[2] < z else 0.0
    g_down = min(air.glide_m * abs(z - goal[2]) / air.clearance_m, 0.5 * math.dist(a, b))
    up, down = (*toward(a, b, g_up), z), (*toward(b, a, g_down), z)
    ways = [[start, up, down, goal]]
    if centre is not None and math.dist(b, centre) > 1e-6:
        r = math.dist(b, centre)
        outside = (b[0] + (b[0] - centre[0]) / r * g, b[1] + (b[1] - centre[1]) / r * g)
        ways.append([start, (*toward(a, outside, min(g, 0.5 * math.dist(a, outside))), z), (*outside, z), goal])
    ways += [[start, (*a, z), down, goal], [start, up, (*b, z), goal], vertical]
    return _direct_first(start, goal, [dedupe(p) for p in ways], air)


#: A short leg (no longer than two glides) also tries the straight line from its start to its
#: goal, below the cruise altitude, first when that is at least this much shorter than its way
#: through the cruise.
DIRECT_GAIN_M = 0.01


def _direct_first(start: Point, goal: Point, ways: list[list[Point]], air: Airspace) -> list[list[Point]]:
    """`ways`, led by the straight line from `start` to `goal` when it saves `DIRECT_GAIN_M` on
    the first of them: a short leg (a carry to a nearby delivery, an approach to a nearby pickup,
    a first leg off the ground) then need not climb to the cruise altitude and come back."""
    short = math.dist(xy(start), xy(goal)) <= 2 * air.glide_m
    if short and math.dist(start, goal) > 1e-12 and length(ways[0]) - math.dist(start, goal) >= DIRECT_GAIN_M:
        return [[start, goal], *ways]
    return ways


def dedupe(path: list[Point]) -> list[Point]:
    out = [path[0]]
    for p in path[1:]:
        if math.dist(p, out[-1]) > 1e-12:
            out.append(p)
    return out


#: A schedule this close to the unhindered flight along the first way is taken without trying the others.
GOOD_ENOUGH_S = 0.05
#: A leg held up this long along the straight way also tries a detour from OMPL (`detour`).
DETOUR_AFTER_S = 0.3


def timed(candidates: list[list[Point]], speed: float, depart: float, obstacles: list[Obstacle], air: Airspace,
          first_move: float | None = None, dwell: float = math.inf) -> tuple[Trajectory, bool]:
    """The earliest arrival among the candidate ways (the first one if it is hardly delayed);
    True if it climbs or descends vertically at an end (the liveness argument's way, or half of it)."""
    start = depart if first_move is None else max(depart, first_move)
    best: tuple[Trajectory, bool] | None = None
    for j, path in enumerate(candidates):
        tr = time_path(path, speed, depart, obstacles, step=air.step_m, first_move=first_move, dwell=dwell)
        if tr is not None and (best is None or tr.end < best[0].end - 1e-9):
            best = (tr, vertical_end(path))
        if j == 0 and tr is not None and tr.end <= start + length(path) / speed + GOOD_ENOUGH_S:
            break
    if best is None:
        raise PlanningError("no trajectory along the straight way, even with vertical climbs")
    way = candidates[0]
    if obstacles and best[0].end > start + length(way) / speed + DETOUR_AFTER_S:
        for path in _other_ways(way, obstacles, depart, best[0].end, air):
            tr = time_path(path, speed, depart, obstacles, step=air.step_m, first_move=first_move, dwell=dwell)
            if tr is not None and tr.end < best[0].end - 1e-9:
                best = (tr, vertical_end(path))
    return best


#: Sidesteps tried for a held-up leg: the middle of the way moved this far to either side (m).
SIDESTEPS_M = (0.3, -0.3, 0.6, -0.6)


def _other_ways(way: list[Point], obstacles: list[Obstacle], depart: float, until: float,
                air: Airspace) -> list[list[Point]]:
    """Ways around the drones that hold up the straight `way`: its middle moved to either side,
    the cruise one clearance higher, and OMPL's way around where those drones will be."""
    start, goal = way[0], way[-1]
    a, b = xy(start), xy(goal)
    length = math.dist(a, b)
    out = []
    if length > 0:
        ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
        mid = (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]))
        out += [_glide_along(start, [a, (mid[0] - uy * side, mid[1] + ux * side), b], goal, air)
                for side in SIDESTEPS_M]
    higher = replace(air, cruise_m=air.cruise_m + air.clearance_m)
    out.append(_glide_along(start, [a, b], goal, higher))
    around = detour.blockers(relevant(obstacles, way, depart), depart, until, low_z=air.park_m + 0.5 * air.clearance_m)
    plane = detour.detour(a, b, around, air.clearance_m)
    if plane is not None and len(plane) > 2:
        out.append(_glide_along(start, plane, goal, air))
    return out


def _glide_along(start: Point, plane: list[Point2], goal: Point, air: Airspace) -> list[Point]:
    """A way in the plane flown at the cruise altitude, climbing from `start` over its first
    `glide_m` and descending to `goal` over its last."""
    total = sum(math.dist(p, q) for p, q in zip(plane, plane[1:]))
    g = min(air.glide_m, 0.5 * total)
    z = air.cruise_m
    out, run = [start], 0.0
    for p, q in zip(plane, plane[1:]):
        step = math.dist(p, q)
        for mark in (g, total - g):  # where the climb ends and the descent begins
            if run < mark < run + step:
                out.append((*toward(p, q, mark - run), z))
        run += step
        if run < total - 1e-12 and g < run < total - g:
            out.append((*q, z))
    out.append(goal)
    return dedupe(out)


def vertical_end(path: Sequence[Point]) -> bool:
    """Whether the way climbs straight up from its start or descends straight onto its goal."""
    if len(path) < 3:
        return False
    return (math.dist(xy(path[0]), xy(path[1])) < 1e-12 < abs(path[1][2] - path[0][2])
            or math.dist(xy(path[-1]), xy(path[-2])) < 1e-12 < abs(path[-1][2] - path[-2][2]))


def length(path: Sequence[Point]) -> float:
    return sum(math.dist(p, q) for p, q in zip(path, path[1:]))
