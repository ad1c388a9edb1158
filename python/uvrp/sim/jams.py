"""Jams measured per agent, by the world (which knows every position), not by the agents.

An agent on its way (it has a flight and has not arrived) makes *progress* when it gets
closer to its flight's goal than it has ever been, by at least `PROGRESS_M`. An agent without
progress for `jam_after_s` is *jammed* from its last progress on; the jam *clears* when it makes
progress again, and the time it lost is the jam's length. A jam during which the agent still
flew more than `LIVELOCK_M` (climbs, detours, loops) is a *livelock*. Jams still open when the
run ends are *fatal*. Waiting at the pickup for the rest of the group, service times and
holding at home are not flights, so they are never jams; nor is holding above the goal (within
`PROGRESS_M` in the plane), where no progress in the plane is possible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

Point = tuple[float, float]

PROGRESS_M = 0.01
LIVELOCK_M = 1.0


@dataclass
class _Way:
    goal: Point
    best: float
    since: float
    """When the agent last made progress."""
    flown: float = 0.0
    """Distance flown since then."""
    last: Point | None = None


@dataclass(frozen=True)
class Jam:
    agent: str
    start_s: float
    end_s: float | None
    """None: still jammed when the run ended (fatal)."""
    flown_m: float

    @property
    def livelock(self) -> bool:
        return self.flown_m > LIVELOCK_M


@dataclass
class JamMonitor:
    jam_after_s: float = 5.0
    jams: list[Jam] = field(default_factory=list)
    _ways: dict[str, _Way] = field(default_factory=dict)
    _open: dict[str, float] = field(default_factory=dict)

    def update(self, t: float, agents: dict[str, tuple[Point, Point | None]]) -> None:
        """`agents[key] = (where it is, its flight's goal or None when it has none)`."""
        for key in list(self._ways):
            if key not in agents or agents[key][1] is None or agents[key][1] != self._ways[key].goal:
                self._end_way(key, t)
        for key, (where, goal) in agents.items():
            if goal is None:
                continue
            way = self._ways.get(key)
            if way is None:
                self._ways[key] = _Way(goal, math.dist(where, goal), t, 0.0, where)
                continue
            way.flown += math.dist(where, way.last) if way.last is not None else 0.0
            way.last = where
            d = math.dist(where, goal)
            # Above its goal an agent cannot get closer in the plane: it descends, or holds for
            # the drop's service, which is not a jam (measured as one, every long drop was).
            if d <= way.best - PROGRESS_M or d <= PROGRESS_M:
                if key in self._open:
                    self.jams.append(Jam(key, self._open.pop(key), t, way.flown))
                way.best, way.since, way.flown = d, t, 0.0
            elif key not in self._open and t - way.since >= self.jam_after_s:
                self._open[key] = way.since

    def _end_way(self, key: str, t: float) -> None:
        """The flight ended (arrived, or the agent became part of a group): a jam ends with it."""
        way = self._ways.pop(key)
        if key in self._open:
            self.jams.append(Jam(key, self._open.pop(key), t, way.flown))

    def finish(self, t: float) -> list[Jam]:
        """All jams, the still open ones (fatal) with no end."""
        for key, start in sorted(self._open.items()):
            self.jams.append(Jam(key, start, None, self._ways[key].flown))
        self._open.clear()
        return sorted(self.jams, key=lambda j: (j.start_s, j.agent))


def summary(jams: list[Jam]) -> dict[str, float | int]:
    cleared = [j for j in jams if j.end_s is not None]
    return {"jams_cleared": len(cleared), "jam_time_lost_s": sum(j.end_s - j.start_s for j in cleared),
            "jams_fatal": sum(j.end_s is None for j in jams), "livelocks": sum(j.livelock for j in jams)}
