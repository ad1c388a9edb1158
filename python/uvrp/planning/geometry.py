"""Other groups as obstacles: a circle where the group is, swept along its velocity for a short
horizon (its "shadow"), so a plan keeps clear of where the group is about to be."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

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
    t = horizon_s if speed == 0.0 else min(horizon_s, state.reach / speed)
    return Shadow(state.key, (x, y), (x + vx * t, y + vy * t), state.radius)


def clear_of(q: Point, shadows: Iterable[Shadow], radius: float) -> bool:
    """A group of `radius` centred at `q` touches none of the shadows."""
    return all(s.distance(q) >= radius for s in shadows)


def segment_clear_of(p: Point, q: Point, shadows: Iterable[Shadow], radius: float, step: float = 0.02) -> bool:
    shadows = list(shadows)
    n = max(1, math.ceil(math.dist(p, q) / step))
    return all(clear_of((p[0] + (q[0] - p[0]) * j / n, p[1] + (q[1] - p[1]) * j / n), shadows, radius)
               for j in range(n + 1))
