"""Choosing a group's formation against what its first member knows (`View`): hard conditions
from the liveness argument in `safety`, and a score for the time it will take."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..model import Problem, Solution
from .formation import formation_candidates
from .safe_intervals import Obstacle, all_safe_intervals
from .safety import Airspace
from .trajectory import Point
from .view import PlanningError, View, others
from .ways import xy

Point2 = tuple[float, float]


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
    stands = [xy(tr.points[-1]) for tr in view.tracks]
    depots = [d.depot for d in problem.drones]
    outside = [s for k, s in enumerate(stands) if k not in group]
    known = others(view, group, air, interaction)
    v = problem.speed
    leave = [max(view.free_at[k], not_before) for k in group]
    nexts = [_next_target(problem, solution, mission, k) for k in group]
    carry_s = math.dist(ms.pickup, ms.delivery) / v

    best: tuple[float, tuple[Point2, ...]] | None = None
    for extra, candidates in enumerate(formation_candidates(
            ms.pickup, ms.delivery, [stands[k] for k in group], outside + depots, outside + depots,
            spacing=air.clearance_m + PLACE_SLACK_M, clearance=air.clearance_m + PLACE_SLACK_M,
            minimum=air.formation_m if len(group) > 1 else 0.0)):
        waits = False
        # When each candidate place stays clear of the others' known trajectories for good.
        places = [(centre[0] + ox, centre[1] + oy, air.park_m) for offsets in candidates for ox, oy in offsets
                  for centre in (ms.pickup, ms.delivery)]
        settle = iter(_clear_for_good(places, known, min(leave)))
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
