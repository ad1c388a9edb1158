"""A message bus with latency: what a group reads of another is that group's newest message that
is at least `latency_s` old (simulated time), as over a real radio link."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

Point = tuple[float, float]


@dataclass(frozen=True)
class GroupState:
    key: str
    """'d3' for drone 3 flying alone, 'm7' for the group carrying mission 7."""
    position: Point
    velocity: Point
    radius: float
    stamp: float
    members: tuple[Point, ...] = ()
    """Where each drone of the group is (empty: just `position`)."""
    altitude: float = 0.0
    reach: float = float("inf")
    """How far the group still flies on its current path: its shadow ends there."""

    @property
    def speed(self) -> float:
        return (self.velocity[0] ** 2 + self.velocity[1] ** 2) ** 0.5


class MessageBus:
    def __init__(self, latency_s: float = 0.0) -> None:
        if not latency_s >= 0.0:
            raise ValueError(f"latency_s: must be non-negative, got {latency_s}")
        self.latency_s = latency_s
        self._messages: dict[str, deque[GroupState]] = {}

    def publish(self, state: GroupState) -> None:
        q = self._messages.setdefault(state.key, deque())
        q.append(state)

    def leave(self, key: str) -> None:
        """The group no longer exists (it split, or landed)."""
        self._messages.pop(key, None)

    def read(self, now: float, exclude: str | None = None) -> list[GroupState]:
        """Every other group's newest message old enough to have arrived, in key order."""
        out = []
        for key in sorted(self._messages):
            if key == exclude:
                continue
            q = self._messages[key]
            while len(q) > 1 and q[1].stamp <= now - self.latency_s:
                q.popleft()  # older than the newest delivered one: never needed again
            if q and q[0].stamp <= now - self.latency_s + 1e-12:
                out.append(q[0])
        return out
