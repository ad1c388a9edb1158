"""Planning one leg against everything known about the others (`View`): an approach to a
formation place, a group's carry, a return home. Pure functions of the shared plan and the
view, so every agent that plans the same leg from the same view gets the same trajectory.

Each leg is tried along the straight way first (`ways`), with the trajectory the liveness
argument in `safety` relies on as the last resort, each timed by safe intervals around the
others' trajectories.
"""

from __future__ import annotations

import math

from ..model import Problem, Solution
from .placement import choose_formation
from .safe_intervals import Obstacle, all_safe_intervals, clear_of, time_path
from .safety import Airspace
from .trajectory import Point, Trajectory
from .view import Plan, PlanningError, View, others
from .ways import DIRECT_GAIN_M, GOOD_ENOUGH_S, dedupe, length, paths, timed, toward, xy

__all__ = ["Plan", "PlanningError", "View", "plan_approach", "plan_carry", "plan_return"]

Point2 = tuple[float, float]


def _solo(problem: Problem, view: View, drone: int, goal: Point, not_before: float, air: Airspace,
          interaction: bool, centre: Point2 | None = None) -> tuple[Trajectory, bool]:
    """One drone to `goal`: from where its track has it once it is free (up at the cruise
    altitude right after a drop, say), else from where its track ends, which every leg planned
    since has kept clear of for ever (the start the liveness argument uses)."""
    track = view.tracks[drone]
    obstacles = others(view, (drone,), air, interaction)
    depart = max(view.free_at[drone], not_before)
    early = None
    if depart < track.end:
        try:
            early = timed(paths(track.at(depart), goal, air, centre), problem.speed, depart, obstacles, air)
        except PlanningError:
            pass
        else:
            way = paths(track.at(depart), goal, air)[0]
            if early[0].end <= depart + length(way) / problem.speed + GOOD_ENOUGH_S:
                return early
        depart = track.end
    try:
        late = timed(paths(track.at(depart), goal, air, centre), problem.speed, depart, obstacles, air)
    except PlanningError:
        if early is None:
            raise
        return early
    return early if early is not None and early[0].end <= late[0].end else late


def plan_approach(problem: Problem, solution: Solution, view: View, index: int, mission: int, drone: int,
                  not_before: float, air: Airspace, interaction: bool = True) -> Plan:
    """Drone `drone` to its place around `mission`'s pickup, where it parks until the group lifts.
    The group's first member chooses the formation (`safety` says why it must be then)."""
    group = tuple(sorted(solution.drones[mission]))
    pickup, delivery = problem.missions[mission].pickup, problem.missions[mission].delivery
    formation = None
    if mission not in view.formations:
        offsets = choose_formation(problem, solution, view, mission, not_before, air, interaction)
        formation = (mission, offsets)
        view_offsets = offsets
    else:
        view_offsets = view.formations[mission]
    off = view_offsets[group.index(drone)]
    place = (pickup[0] + off[0], pickup[1] + off[1], air.park_m)
    tr, vertical = _solo(problem, view, drone, place, not_before, air, interaction, pickup)
    first = leave = tr.end
    dodging = _arrive_early_and_dodge(problem, tr, place, others(view, (drone,), air, interaction), air)
    if dodging is not None:
        tr, first, leave = dodging
    return Plan(index, ((drone, tr),), (), formation, (mission, drone, first, leave, tr.end),
                ((first, "arrive", mission, (drone,)),), vertical)


#: An early arrival is worth a dodge when it is at least this much earlier.
DODGE_GAIN_S = 0.25


def _arrive_early_and_dodge(problem: Problem, tr: Trajectory, place: Point, obstacles: list[Obstacle],
                            air: Airspace) -> tuple[Trajectory, float, float] | None:
    """`tr` arrives once `place` stays clear for good. If it could be there earlier but someone
    passes near it in between, arrive early and step one clearance down while they pass
    (checked like every move; only climbs, descents and short straight legs pass that low, and
    places keep a clearance from depots): the group may well lift before. (trajectory, first arrival, when it leaves) or None."""
    start, depart = tr.points[0], tr.start
    ways = paths(start, place, air)
    if tr.end < depart + length(ways[0]) / problem.speed + DODGE_GAIN_S:
        return None  # hardly held up: nothing to gain
    early = None
    for path in ways:
        e = time_path(path, problem.speed, depart, obstacles, step=air.step_m, dwell=0.0)
        if e is not None and (early is None or e.end < early.end):
            early = e
    if early is None or early.end > tr.end - DODGE_GAIN_S:
        return None
    first = early.end
    free = all_safe_intervals([place], obstacles, first)[0]
    if not free or free[0][0] > first + 1e-9 or not math.isinf(free[-1][1]):
        return None
    until, settled = free[0][1], free[-1][0]
    # One clearance below the place (or the ground): below every place.
    ground = (place[0], place[1], max(air.ground_m, place[2] - air.clearance_m))
    down = (place[2] - ground[2]) / problem.speed
    for shift in (0.05, 0.2, 0.5, 1.0):
        leave = max(first, until - down - shift)
        back = max(settled + shift, leave + 2 * down + 1e-6)  # (a margin for rounding)
        times = (*early.times, leave, leave + down, back - down, back)
        points = (*early.points, place, ground, ground, place)
        dodge = Trajectory(times, points)
        if clear_of(dodge, obstacles, depart):
            return dodge, first, leave
    return None


def plan_carry(problem: Problem, solution: Solution, view: View, index: int, mission: int, not_before: float,
               air: Airspace, interaction: bool = True) -> Plan:
    """The group lifts once every member is at its place (and the pickup time has passed), flies
    as a rigid formation to the delivery, and parks there around it (dropping the payload)."""
    group = tuple(sorted(solution.drones[mission]))
    ms = problem.missions[mission]
    offsets = view.formations[mission]
    arrivals = [view.arrivals[(mission, k)] for k in group]
    settled = max(not_before, *(back for _, _, back in arrivals))
    depart = max(not_before, *(first for first, _, _ in arrivals))
    if any(leave < depart < back for _, leave, back in arrivals):
        depart = settled  # someone is away then: wait until everyone is back for good
    if depart < settled:
        try:
            return _plan_carry_from(problem, group, ms, offsets, view, index, mission, depart, air, interaction)
        except PlanningError:
            pass  # the group cannot hold its places until it gets away: as the argument has it
    return _plan_carry_from(problem, group, ms, offsets, view, index, mission, settled, air, interaction)


def _plan_carry_from(problem: Problem, group: tuple[int, ...], ms, offsets, view: View, index: int, mission: int,
                     depart: float, air: Airspace, interaction: bool) -> Plan:
    centre = (*ms.pickup, air.park_m)
    obstacles: list[Obstacle] = []
    for tr, clearance in others(view, group, air, interaction):
        obstacles.extend((tr.shifted((-ox, -oy, 0.0)), clearance) for ox, oy in offsets)
    aloft, vertical = _carry_dropping_aloft(problem, ms, centre, depart, obstacles, air)
    low = None
    if aloft is None or _short(centre, ms.delivery, air):
        # Dropping at the parking altitude: the way the liveness argument uses, and, for a short
        # carry, the straight way low (`ways.paths`) that need not climb to the cruise at all.
        try:
            low = timed(paths(centre, (*ms.delivery, air.park_m), air), problem.speed, depart, obstacles, air,
                        first_move=depart + problem.pickup_time)
        except PlanningError:
            if aloft is None:
                raise
    if low is not None and (aloft is None or low[0].end + problem.dropoff_time < aloft[1] - 1e-9):
        (tr, vertical), drop_end = low, low[0].end + problem.dropoff_time
    else:
        tr, drop_end = aloft
    moves = tuple((k, tr.shifted((ox, oy, 0.0))) for k, (ox, oy) in zip(group, offsets))
    return Plan(index, moves, tuple((k, drop_end) for k in group), None, None,
                ((depart, "pickup", mission, group), (drop_end, "drop", mission, group)), vertical)


def _short(pickup: Point, delivery: Point2, air: Airspace) -> bool:
    """Whether a carry is short (no longer than two glides) and flying it low saves `DIRECT_GAIN_M`
    on its climb to the cruise altitude."""
    g = min(air.glide_m, 0.5 * math.dist(xy(pickup), delivery))
    return math.dist(xy(pickup), delivery) <= 2 * air.glide_m and math.hypot(g, air.cruise_m - pickup[2]) - g >= DIRECT_GAIN_M


def _carry_dropping_aloft(problem: Problem, ms, centre: Point, depart: float, obstacles: list[Obstacle],
                          air: Airspace) -> tuple[tuple[Trajectory, float] | None, bool]:
    """The carry that drops at the cruise altitude and then descends to park: the members'
    next legs, planned later, may leave from up there at once instead (`plan_approach` starts
    from where the drone is). ((trajectory, end of the drop) or None, fallback used)."""
    above = (*ms.delivery, air.cruise_m)
    a, b = xy(centre), ms.delivery
    g = min(air.glide_m, 0.5 * math.dist(a, b))
    up = [centre, (*toward(a, b, g), air.cruise_m), above] if g > air.step_m else [centre, (*a, air.cruise_m), above]
    ways = [dedupe(up), dedupe([centre, (*a, air.cruise_m), above])]
    try:
        there, fallback = timed(ways, problem.speed, depart, obstacles, air, first_move=depart + problem.pickup_time,
                                dwell=problem.dropoff_time)
    except PlanningError:
        return None, False
    drop_end = there.end + problem.dropoff_time
    down = time_path([above, (*ms.delivery, air.park_m)], problem.speed, drop_end, obstacles, step=air.step_m)
    if down is None:
        return None, False
    held = Trajectory((*there.times, drop_end), (*there.points, above)) if drop_end > there.end else there
    return (held.then(down.times, down.points), drop_end), fallback


def plan_return(problem: Problem, view: View, index: int, drone: int, not_before: float, air: Airspace,
                interaction: bool = True) -> Plan:
    """Home to the depot, landing on it."""
    goal = (*problem.drones[drone].depot, air.ground_m)
    tr, vertical = _solo(problem, view, drone, goal, not_before, air, interaction)
    return Plan(index, ((drone, tr),), ((drone, tr.end),), None, None, ((tr.end, "land", None, (drone,)),), vertical)
