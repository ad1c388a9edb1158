"""Planning one leg against everything known about the others (`View`): an approach to a
formation place, a group's carry, a return home. Pure functions of the shared plan and the
view, so every agent that plans the same leg from the same view gets the same trajectory.

Each leg is tried along the straight line with shallow climbs and descents first, then with
vertical ones (the trajectory the liveness argument in `safety` relies on), each timed by safe
intervals around the others' trajectories.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from ..model import Problem, Solution
from .formation import formation_candidates
from . import detour
from .safe_intervals import Obstacle, all_safe_intervals, clear_of, relevant, time_path
from .safety import Airspace
from .trajectory import Point, Trajectory

Point2 = tuple[float, float]


class PlanningError(RuntimeError):
    """No trajectory found for a leg (the conditions of `safety` rule this out)."""


@dataclass
class View:
    """What one agent knows: every drone's trajectory as far as it has been planned, when each
    drone is free to start its next leg, the formations chosen and each member's arrival."""

    tracks: list[Trajectory]
    free_at: list[float]
    formations: dict[int, tuple[Point2, ...]] = field(default_factory=dict)
    arrivals: dict[tuple[int, int], tuple[float, float, float]] = field(default_factory=dict)
    """(mission, drone) -> (first arrival, leaves, back for good): the member is at its place
    from its first arrival until it leaves (to let another pass), and from when it is back."""

    @staticmethod
    def start(problem: Problem, airspace: Airspace) -> View:
        return View([Trajectory.hold((*d.depot, airspace.ground_m)) for d in problem.drones],
                    [0.0] * problem.num_drones)


@dataclass(frozen=True)
class Plan:
    """A planned leg: each drone's trajectory from `since` on (replacing what it had from then)."""

    index: int
    """The leg's position in the priority order."""
    moves: tuple[tuple[int, Trajectory], ...]
    free_at: tuple[tuple[int, float], ...]
    formation: tuple[int, tuple[Point2, ...]] | None = None
    arrival: tuple[int, int, float, float, float] | None = None
    """(mission, drone, first arrival, leaves, back for good) for an approach."""
    events: tuple[tuple[float, str, int | None, tuple[int, ...]], ...] = ()
    """(time, kind, mission, drones): 'arrive', 'pickup', 'drop', 'land'."""
    vertical: bool = False
    """The fallback with vertical climbs and descents was needed."""

    def apply(self, view: View) -> None:
        for k, tr in self.moves:
            view.tracks[k] = view.tracks[k].then(tr.times, tr.points)
        for k, t in self.free_at:
            view.free_at[k] = t
        if self.formation is not None:
            view.formations[self.formation[0]] = self.formation[1]
        if self.arrival is not None:
            view.arrivals[self.arrival[:2]] = self.arrival[2:]


def _xy(p: Sequence[float]) -> Point2:
    return (p[0], p[1])


def _toward(a: Point2, b: Point2, d: float) -> Point2:
    length = math.dist(a, b)
    if length <= 0:
        return a
    f = min(d / length, 1.0)
    return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f)


def paths(start: Point, goal: Point, air: Airspace, centre: Point2 | None = None) -> list[list[Point]]:
    """The straight way from `start` to `goal` through the cruise altitude: with a shallow climb
    and descent first (one slope: `glide_m` per clearance of height, at most half the way);
    then, for a place of a formation around `centre`, descending onto it from
    outside the formation (over none of the other places); then each end vertical in turn, last
    both vertical (the way the liveness argument uses)."""
    a, b = _xy(start), _xy(goal)
    z = air.cruise_m
    g = min(air.glide_m, 0.5 * math.dist(a, b))
    vertical = [start, (*a, z), (*b, z), goal]
    if g <= air.step_m:
        return [_dedupe(vertical)]
    # One slope for every climb and descent: `glide_m` per clearance of height.
    g_up = min(air.glide_m * abs(z - start[2]) / air.clearance_m, 0.5 * math.dist(a, b)) if start[2] < z else 0.0
    g_down = min(air.glide_m * abs(z - goal[2]) / air.clearance_m, 0.5 * math.dist(a, b))
    up, down = (*_toward(a, b, g_up), z), (*_toward(b, a, g_down), z)
    ways = [[start, up, down, goal]]
    if centre is not None and math.dist(b, centre) > 1e-6:
        r = math.dist(b, centre)
        outside = (b[0] + (b[0] - centre[0]) / r * g, b[1] + (b[1] - centre[1]) / r * g)
        ways.append([start, (*_toward(a, outside, min(g, 0.5 * math.dist(a, outside))), z), (*outside, z), goal])
    ways += [[start, (*a, z), down, goal], [start, up, (*b, z), goal], vertical]
    return [_dedupe(p) for p in ways]


def _dedupe(path: list[Point]) -> list[Point]:
    out = [path[0]]
    for p in path[1:]:
        if math.dist(p, out[-1]) > 1e-12:
            out.append(p)
    return out


#: A schedule this close to the unhindered flight along the first way is taken without trying the others.
GOOD_ENOUGH_S = 0.05
#: A leg held up this long along the straight way also tries a detour from OMPL (`detour`).
DETOUR_AFTER_S = 0.3


def _time(candidates: list[list[Point]], speed: float, depart: float, obstacles: list[Obstacle], air: Airspace,
          first_move: float | None = None, dwell: float = math.inf) -> tuple[Trajectory, bool]:
    """The earliest arrival among the candidate ways (the first one if it is hardly delayed);
    True if it is not the first."""
    start = depart if first_move is None else max(depart, first_move)
    best: tuple[Trajectory, bool] | None = None
    for j, path in enumerate(candidates):
        tr = time_path(path, speed, depart, obstacles, step=air.step_m, first_move=first_move, dwell=dwell)
        if tr is not None and (best is None or tr.end < best[0].end - 1e-9):
            best = (tr, j > 0)
        if j == 0 and tr is not None and tr.end <= start + _length(path) / speed + GOOD_ENOUGH_S:
            break
    if best is None:
        raise PlanningError("no trajectory along the straight way, even with vertical climbs")
    way = candidates[0]
    if obstacles and best[0].end > start + _length(way) / speed + DETOUR_AFTER_S:
        for path in _other_ways(way, obstacles, depart, best[0].end, air):
            tr = time_path(path, speed, depart, obstacles, step=air.step_m, first_move=first_move, dwell=dwell)
            if tr is not None and tr.end < best[0].end - 1e-9:
                best = (tr, best[1])
    return best


#: Sidesteps tried for a held-up leg: the middle of the way moved this far to either side (m).
SIDESTEPS_M = (0.3, -0.3, 0.6, -0.6)


def _other_ways(way: list[Point], obstacles: list[Obstacle], depart: float, until: float,
                air: Airspace) -> list[list[Point]]:
    """Ways around the drones that hold up the straight `way`: its middle moved to either side,
    the cruise one clearance higher, and OMPL's way around where those drones will be."""
    start, goal = way[0], way[-1]
    a, b = _xy(start), _xy(goal)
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
                out.append((*_toward(p, q, mark - run), z))
        run += step
        if run < total - 1e-12 and g < run < total - g:
            out.append((*q, z))
    out.append(goal)
    return _dedupe(out)


def _length(path: Sequence[Point]) -> float:
    return sum(math.dist(p, q) for p, q in zip(path, path[1:]))


def _others(view: View, drones: Sequence[int], air: Airspace, interaction: bool) -> list[Obstacle]:
    if not interaction:
        return []
    mine = set(drones)
    return [(tr, air.clearance_m) for k, tr in enumerate(view.tracks) if k not in mine]


def _solo(problem: Problem, view: View, drone: int, goal: Point, not_before: float, air: Airspace,
          interaction: bool, centre: Point2 | None = None) -> tuple[Trajectory, bool]:
    """One drone to `goal`: from where its track has it once it is free (up at the cruise
    altitude right after a drop, say), else from where its track ends, which every leg planned
    since has kept clear of for ever (the start the liveness argument uses)."""
    track = view.tracks[drone]
    obstacles = _others(view, (drone,), air, interaction)
    depart = max(view.free_at[drone], not_before)
    early = None
    if depart < track.end:
        try:
            early = _time(paths(track.at(depart), goal, air, centre), problem.speed, depart, obstacles, air)
        except PlanningError:
            pass
        else:
            way = paths(track.at(depart), goal, air)[0]
            if early[0].end <= depart + _length(way) / problem.speed + GOOD_ENOUGH_S:
                return early
        depart = track.end
    try:
        late = _time(paths(track.at(depart), goal, air, centre), problem.speed, depart, obstacles, air)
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
    dodging = _arrive_early_and_dodge(problem, tr, place, _others(view, (drone,), air, interaction), air)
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
    (nothing flies that low but depot climbs and descents, and places keep a clearance from
    depots): the group may well lift before. (trajectory, first arrival, when it leaves) or None."""
    start, depart = tr.points[0], tr.start
    ways = paths(start, place, air)
    if tr.end < depart + _length(ways[0]) / problem.speed + DODGE_GAIN_S:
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
    # One clearance below the place (or the ground): below every place, and only depot climbs and
    # descents pass there.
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


#: Places keep this much more than the clearance, so that rounding never makes a place that is
#: exactly one clearance away count as closer.
PLACE_SLACK_M = 0.01

#: Radii beyond the smallest that the formation choice also scores when every place at the
#: smallest would make a member wait for others to pass (each 0.05 m).
SOFT_RADII = 6


def choose_formation(problem: Problem, solution: Solution, view: View, mission: int, not_before: float,
                     air: Airspace, interaction: bool = True) -> tuple[Point2, ...]:
    """The group's places, as offsets from the payload, chosen by its first member.

    Hard (the liveness argument in `safety`): every place is a clearance from every depot and
    from where every drone stands now, and at the delivery from where every drone outside the
    group stands. Soft, among those: the earliest delivery, counting the members' ways to their
    places, the time until each place stays clear of the others' known trajectories for good
    (a place in the way of a higher leg must wait until it has passed), and what each member's
    offset adds to its next leg."""
    group = tuple(sorted(solution.drones[mission]))
    ms = problem.missions[mission]
    stands = [_xy(tr.points[-1]) for tr in view.tracks]
    depots = [d.depot for d in problem.drones]
    outside = [s for k, s in enumerate(stands) if k not in group]
    others = _others(view, group, air, interaction)
    v = problem.speed
    leave = [max(view.free_at[k], not_before) for k in group]
    nexts = [_next_target(problem, solution, mission, k) for k in group]
    carry_s = math.dist(ms.pickup, ms.delivery) / v

    best: tuple[float, tuple[Point2, ...]] | None = None
    for extra, candidates in enumerate(formation_candidates(
            ms.pickup, ms.delivery, [stands[k] for k in group], stands + depots, outside + depots,
            spacing=air.clearance_m + PLACE_SLACK_M, clearance=air.clearance_m + PLACE_SLACK_M,
            minimum=air.formation_m if len(group) > 1 else 0.0)):
        waits = False
        # When each candidate place stays clear of the others' known trajectories for good.
        places = [(centre[0] + ox, centre[1] + oy, air.park_m) for offsets in candidates for ox, oy in offsets
                  for centre in (ms.pickup, ms.delivery)]
        settle = iter(_clear_for_good(places, others, min(leave)))
        for offsets in candidates:
            ready, clear = 0.0, 0.0
            for m, (ox, oy) in enumerate(offsets):
                at_pickup, at_delivery = next(settle), next(settle)
                arrive = leave[m] + math.dist(stands[group[m]], (ms.pickup[0] + ox, ms.pickup[1] + oy)) / v
                ready = max(ready, arrive, at_pickup)
                clear = max(clear, at_delivery)
            delivered = ready + problem.pickup_time + carry_s
            waits |= clear > delivered + 1e-9 or ready > max(
                leave[m] + math.dist(stands[group[m]], (ms.pickup[0] + ox, ms.pickup[1] + oy)) / v
                for m, (ox, oy) in enumerate(offsets)) + 1e-9
            onward = sum(math.dist((ms.delivery[0] + ox, ms.delivery[1] + oy), nexts[m]) - math.dist(ms.delivery, nexts[m])
                         for m, (ox, oy) in enumerate(offsets)) / (v * len(group))
            # A glide into a place (or out of one towards the next target) that passes a mate's
            # place would meet the mate waiting there: that end must then be flown vertically.
            vertical = air.clearance_m / v
            crossings = sum(_glide_meets(stands[group[m]], off, offsets, ms.pickup, air)
                            + _glide_meets(nexts[m], off, offsets, ms.delivery, air) for m, off in enumerate(offsets))
            score = max(delivered, clear) + onward + vertical * crossings / len(group)
            if best is None or score < best[0] - 1e-12:
                best = (score, offsets)
        if not waits or extra >= SOFT_RADII:
            break
    if best is None:
        raise PlanningError(f"missions[{mission}]: no formation place clear of the others")
    return best[1]


def _clear_for_good(points: list[Point], others: list[Obstacle], t0: float) -> list[float]:
    """For each point, the moment from which it stays clear of every obstacle for ever (t0 if
    it always is; infinity if it never is)."""
    if not others:
        return [t0] * len(points)
    return [last[0] if math.isinf(last[1]) else math.inf
            for last in (free[-1] if free else (math.inf, 0.0) for free in all_safe_intervals(points, others, t0))]


def _glide_meets(far: Point2, offset: Point2, offsets: Sequence[Point2], centre: Point2, air: Airspace) -> bool:
    """Whether the shallow glide between the place `centre + offset` (at the parking altitude)
    and the cruise altitude, on the way to or from `far`, comes within the clearance of another
    place of the same formation."""
    px, py = centre[0] + offset[0], centre[1] + offset[1]
    length = math.dist((px, py), far)
    g = min(air.glide_m, 0.5 * length)
    if g <= air.step_m or len(offsets) < 2:
        return False
    ux, uy = (far[0] - px) / length, (far[1] - py) / length
    rise = air.cruise_m - air.park_m
    c2 = air.clearance_m ** 2
    for ox, oy in offsets:
        if (ox, oy) == offset:
            continue
        qx, qy = centre[0] + ox - px, centre[1] + oy - py
        # Along the glide, at s from the place: height rise * s / g above the parking altitude.
        for j in range(1, 9):
            s_ = g * j / 8
            if (qx - ux * s_) ** 2 + (qy - uy * s_) ** 2 + (rise * s_ / g) ** 2 < c2:
                return True
    return False


def _next_target(problem: Problem, solution: Solution, mission: int, drone: int) -> Point2:
    """Where `drone` goes after `mission`: its next pickup, or home."""
    later = solution.order[solution.order.index(mission) + 1:]
    nxt = next((i for i in later if drone in solution.drones[i]), None)
    return problem.missions[nxt].pickup if nxt is not None else problem.drones[drone].depot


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
    for tr, clearance in _others(view, group, air, interaction):
        obstacles.extend((tr.shifted((-ox, -oy, 0.0)), clearance) for ox, oy in offsets)
    tr, vertical = _carry_dropping_aloft(problem, ms, centre, depart, obstacles, air)
    if tr is None:  # the way the liveness argument uses: down to the parking altitude, drop there
        tr, vertical = _time(paths(centre, (*ms.delivery, air.park_m), air), problem.speed, depart, obstacles, air,
                             first_move=depart + problem.pickup_time)
        drop_end = tr.end + problem.dropoff_time
    else:
        tr, drop_end = tr
    moves = tuple((k, tr.shifted((ox, oy, 0.0))) for k, (ox, oy) in zip(group, offsets))
    return Plan(index, moves, tuple((k, drop_end) for k in group), None, None,
                ((depart, "pickup", mission, group), (drop_end, "drop", mission, group)), vertical)


def _carry_dropping_aloft(problem: Problem, ms, centre: Point, depart: float, obstacles: list[Obstacle],
                          air: Airspace) -> tuple[tuple[Trajectory, float] | None, bool]:
    """The carry that drops at the cruise altitude and then descends to park: the members'
    next legs, planned later, may leave from up there at once instead (`plan_approach` starts
    from where the drone is). ((trajectory, end of the drop) or None, fallback used)."""
    above = (*ms.delivery, air.cruise_m)
    a, b = _xy(centre), ms.delivery
    g = min(air.glide_m, 0.5 * math.dist(a, b))
    up = [centre, (*_toward(a, b, g), air.cruise_m), above] if g > air.step_m else [centre, (*a, air.cruise_m), above]
    ways = [_dedupe(up), _dedupe([centre, (*a, air.cruise_m), above])]
    try:
        there, fallback = _time(ways, problem.speed, depart, obstacles, air, first_move=depart + problem.pickup_time,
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
