"""Formations for any group size: where the members of a group wait around the payload.

`c` places on a circle around the pickup, `2 pi / c` apart. Members approach their places as
separate agents that keep `spacing` from each other, so neighbouring places must be at least
that far apart: the chord `2 r sin(pi / c)` sets the smallest radius. (Five places on the old
fixed 0.15 m circle were 0.176 m apart, closer than the 0.2 m members kept on approach, so five
drones never took formation.) Members are given places by a minimum-cost assignment from where
they are, so their ways in rarely cross.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence

Point = tuple[float, float]

#: Group sizes up to this are assigned by trying every order; larger ones by the Hungarian method.
BRUTE_FORCE_UP_TO = 5


def formation_radius(c: int, spacing: float, minimum: float = 0.0) -> float:
    """The smallest radius at which `c` places on a circle are `spacing` apart (and at least
    `minimum`); 0 for a lone drone, which waits on the pickup itself."""
    if c <= 1:
        return 0.0
    return max(minimum, spacing / (2.0 * math.sin(math.pi / c)))


def formation_places(centre: Point, c: int, radius: float, turn: float = 0.0) -> list[Point]:
    if c <= 1 and radius <= 0:
        return [centre]
    x, y = centre
    return [(x + radius * math.cos(turn + 2 * math.pi * j / c), y + radius * math.sin(turn + 2 * math.pi * j / c))
            for j in range(c)]


def assign_places(positions: Sequence[Point], places: Sequence[Point]) -> tuple[float, tuple[int, ...]]:
    """The assignment of members (at `positions`) to `places` with the least total distance:
    `(cost, order)` where member `j` gets `places[order[j]]`; ties to the first order found."""
    c = len(positions)
    cost = [[math.dist(p, q) for q in places] for p in positions]
    if c <= BRUTE_FORCE_UP_TO:
        best = min(itertools.permutations(range(c)), key=lambda order: sum(cost[j][order[j]] for j in range(c)))
        return sum(cost[j][best[j]] for j in range(c)), tuple(best)
    order = _hungarian(cost)
    return sum(cost[j][order[j]] for j in range(c)), order


def _hungarian(cost: list[list[float]]) -> tuple[int, ...]:
    """Minimum-cost perfect matching of a square matrix (shortest augmenting paths, O(c^3))."""
    n = len(cost)
    u, v = [0.0] * (n + 1), [0.0] * (n + 1)
    match, way = [0] * (n + 1), [0] * (n + 1)  # match[col] = row (1-based), 0: free
    for row in range(1, n + 1):
        match[0], col0 = row, 0
        minv, used = [math.inf] * (n + 1), [False] * (n + 1)
        while True:
            used[col0] = True
            r, delta, nxt = match[col0], math.inf, 0
            for col in range(1, n + 1):
                if not used[col]:
                    reduced = cost[r - 1][col - 1] - u[r] - v[col]
                    if reduced < minv[col]:
                        minv[col], way[col] = reduced, col0
                    if minv[col] < delta:
                        delta, nxt = minv[col], col
            for col in range(n + 1):
                if used[col]:
                    u[match[col]] += delta
                    v[col] -= delta
                else:
                    minv[col] -= delta
            col0 = nxt
            if match[col0] == 0:
                break
        while col0:
            prev = way[col0]
            match[col0] = match[prev]
            col0 = prev
    order = [0] * n
    for col in range(1, n + 1):
        order[match[col] - 1] = col - 1
    return tuple(order)


#: Formation search: rotations tried per radius, radius step, and how far beyond the smallest
#: radius the search goes before it gives up (it never needs to on instances that meet the
#: conditions of `safety`; the argument there says why a radius that works exists).
TURNS = 24
RADIUS_STEP_M = 0.05
MAX_EXTRA_RADIUS_M = 5.0


def formation_candidates(pickup: Point, delivery: Point, members: Sequence[Point], statics: Sequence[Point],
                         delivery_statics: Sequence[Point], spacing: float, clearance: float,
                         minimum: float = 0.0) -> Iterator[list[tuple[Point, ...]]]:
    """Formations by growing radius, each radius a list of candidates: offsets from the payload,
    one per member (in the order of `members`, where they stand now, which is the order their
    approaches are planned in), such that every place at the pickup is `clearance` from each of
    `statics` and every place at the delivery from each of `delivery_statics` (in the plane);
    places `spacing` apart; and each member's place `clearance` from where every later member
    stands (an earlier member has left its stand when a later one's approach is planned, so only
    later ones still stand there). Members get places by the cheapest assignment that allows.
    Radii with no candidate are skipped; the search ends `MAX_EXTRA_RADIUS_M` beyond the smallest
    radius."""
    c = len(members)
    shift = (delivery[0] - pickup[0], delivery[1] - pickup[1])
    r = formation_radius(c, spacing, minimum)
    limit = r + MAX_EXTRA_RADIUS_M
    while r <= limit + 1e-12:
        found = []
        for j in range(TURNS if r > 0 else 1):
            places = formation_places(pickup, c, r, 2 * math.pi * j / (TURNS * max(c, 1)))
            if not (_clear(places, statics, clearance)
                    and _clear([(x + shift[0], y + shift[1]) for x, y in places], delivery_statics, clearance)):
                continue
            order = _assignment(members, places, clearance)
            if order is not None:
                found.append(tuple((places[order[m]][0] - pickup[0], places[order[m]][1] - pickup[1])
                                   for m in range(c)))
        if found:
            yield found
        r = max(r + RADIUS_STEP_M, RADIUS_STEP_M)


def _assignment(members: Sequence[Point], places: Sequence[Point], clearance: float) -> tuple[int, ...] | None:
    """The cheapest assignment in which member `m`'s place is `clearance` from every later
    member's stand; None if there is none (groups above `BRUTE_FORCE_UP_TO`: only when the
    cheapest one allows it or every place is clear of every member)."""
    c = len(members)

    def allowed(order: Sequence[int]) -> bool:
        return all(math.dist(places[order[m]], members[later]) >= clearance
                   for m in range(c) for later in range(m + 1, c))

    _, order = assign_places(members, places)
    if allowed(order):
        return order
    if c <= BRUTE_FORCE_UP_TO:
        cost = [[math.dist(p, q) for q in places] for p in members]
        feasible = [o for o in itertools.permutations(range(c)) if allowed(o)]
        return min(feasible, key=lambda o: sum(cost[m][o[m]] for m in range(c))) if feasible else None
    return order if _clear(places, members, clearance) else None


def _clear(places: Sequence[Point], statics: Sequence[Point], clearance: float) -> bool:
    return all(math.dist(p, s) >= clearance for p in places for s in statics)
