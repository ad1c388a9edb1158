"""Other groups as obstacles: a circle where the group is, swept along its velocity for a short
horizon (its "shadow"), so a plan keeps clear of where the group is about to be.

A shadow can also be read in time: where the group is `t` seconds from now, flying on at its
velocity. A path checked that way may pass behind a group that has moved on, or follow one
flying the same way, where the swept circle would call for a detour."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

from .bus import GroupState

Point = tuple[float, float]


@dataclass(frozen=True)
class Shadow:
    key: str
    a: Point
    """Where the group is."""
    b: Point
    """Where it will be after the horizon at its current velocity."""
    radius: float
    velocity: Point = (0.0, 0.0)
    """How fast the group moves from `a` towards `b` (zero: it stands at `a`)."""
    stops: bool = True
    """Whether the group stops at `b` (its path ends there) rather than flying on out of sight."""

    def present(self) -> Shadow:
        """Just the circle where the group is now, standing there."""
        return replace(self, b=self.a, velocity=(0.0, 0.0), stops=True)

    def at(self, t: float) -> Point | None:
        """Where the group is `t` seconds from now; None once it has flown past `b` and on."""
        vx, vy = self.velocity
        if vx == 0.0 and vy == 0.0:
            return self.a
        ax, ay = self.a
        if (vx * t) ** 2 + (vy * t) ** 2 <= (self.b[0] - ax) ** 2 + (self.b[1] - ay) ** 2:
            return (ax + vx * t, ay + vy * t)
        return self.b if self.stops else None

    def distance(self, q: Point) -> float:
        """Distance from `q` to the shadow's edge (negative inside)."""
        ax, ay = self.a
        dx, dy = self.b[0] - ax, self.b[1] - ay
        length2 = dx * dx + dy * dy
        t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((q[0] - ax) * dx + (q[1] - ay) * dy) / length2))
        return math.hypot(q[0] - ax - t * dx, q[1] - ay - t * dy) - self.radius


def shadow(state: GroupState, horizon_s: float) -> Shadow:
    """The circle swept for `horizon_s` at the group's velocity, or until the end of its path."""
    (x, y), (vx, vy) = state.position, state.velocity
    speed = state.speed
    if speed == 0.0:
        return Shadow(state.key, (x, y), (x, y), state.radius)
    t = min(horizon_s, state.reach / speed)
    return Shadow(state.key, (x, y), (x + vx * t, y + vy * t), state.radius, (vx, vy), state.reach / speed <= horizon_s)


def clear_of(q: Point, shadows: Iterable[Shadow], radius: float) -> bool:
    """A group of `radius` centred at `q` touches none of the shadows."""
    return all(s.distance(q) >= radius for s in shadows)


def segment_clear_of(p: Point, q: Point, shadows: Iterable[Shadow], radius: float, step: float = 0.02) -> bool:
    shadows = list(shadows)
    n = max(1, math.ceil(math.dist(p, q) / step))
    return all(clear_of((p[0] + (q[0] - p[0]) * j / n, p[1] + (q[1] - p[1]) * j / n), shadows, radius)
               for j in range(n + 1))


def path_clear_in_time(path: list[Point], shadows: Iterable[Shadow], radius: float, speed: float,
                       step: float = 0.02) -> bool:
    """A group of `radius` flying `path` at `speed` from now on meets none of the shadows where
    they are by then (each flying on at its velocity, see `Shadow.at`)."""
    shadows = list(shadows)
    if not shadows:
        return True
    travelled = 0.0
    for p, q in zip(path, path[1:]):
        length = math.dist(p, q)
        n = max(1, math.ceil(length / step))
        for j in range(n + 1):
            f = j / n
            t = (travelled + length * f) / speed
            x, y = p[0] + (q[0] - p[0]) * f, p[1] + (q[1] - p[1]) * f
            for sh in shadows:
                o = sh.at(t)
                if o is not None and math.hypot(x - o[0], y - o[1]) < sh.radius + radius:
                    return False
        travelled += length
    return True
