"""What agents say to each other, and the bus that carries it.

Two messages: a `PlanMessage` carries one planned leg (its trajectories in time, see
`leg_planner.Plan`); a `Progress` says how many legs, in priority order, the sender has applied
to its view. Every agent re-sends its own plans until every other agent's progress shows it has
them, so a dropped message delays planning but is never lost.

The bus delivers each message to every other agent after `latency_s`, or drops it with
probability `drop_rate` (per receiver, from its own seeded generator, so a run is reproducible).
Plans take effect `commit_s` after they are made: the protocol assumes a plan reaches every
agent within that time (with the default re-sending every control step and a 4 ms latency, a
plan would have to be dropped about ten times in a row to miss it). A plan that arrives after it
took effect is counted (`late`): the safety argument does not cover it.
"""

from __future__ import annotations

import heapq
import itertools
import random
from dataclasses import dataclass

from ..errors import UvrpError
from ..generate import MAX_DRONES
from ..limits import MAX_SEED, check_int, named_fields, shown, whole
from . import arguments
from .leg_planner import Plan


@dataclass(frozen=True)
class PlanMessage:
    sender: int
    plan: Plan


@dataclass(frozen=True)
class Progress:
    sender: int
    known: int
    """Legs the sender has applied, a prefix of the priority order."""


Message = PlanMessage | Progress


@named_fields
class Bus:
    """Broadcast with latency and random drops; the only link between agents."""

    def __init__(self, agents: int, latency_s: float, drop_rate: float = 0.0, seed: int = 0) -> None:
        count = whole(agents)
        if count is None or not 1 <= count <= MAX_DRONES:
            raise UvrpError(f"agents: must be a whole number in [1, {MAX_DRONES}], got {shown(agents)}")
        seed = check_int("seed", seed, 0, MAX_SEED)
        self.agents = count
        self.latency_s = arguments.number(latency_s, "latency_s", 0.0)
        self.drop_rate = arguments.number(drop_rate, "drop_rate", 0.0, 1.0)
        if self.drop_rate == 1.0:
            raise UvrpError("drop_rate: must be below 1 (a bus that drops every message carries none)")
        self._rng = random.Random(seed)
        self._queue: list[tuple[float, int, int, Message]] = []
        self._seq = itertools.count()
        self.sent = 0
        self.dropped = 0

    def publish(self, t: float, message: Message) -> None:
        t = arguments.number(t, "t")
        if not isinstance(message, (PlanMessage, Progress)):
            raise UvrpError(f"message: must be a PlanMessage or a Progress, got {type(message).__name__}")
        if whole(message.sender) is None or not 0 <= message.sender < self.agents:
            raise UvrpError(f"message.sender: must be an agent of the bus, 0 to {self.agents - 1}, got "
                            f"{shown(message.sender)}")
        for receiver in range(self.agents):
            if receiver == message.sender:
                continue
            self.sent += 1
            if self.drop_rate and self._rng.random() < self.drop_rate:
                self.dropped += 1
                continue
            heapq.heappush(self._queue, (t + self.latency_s, next(self._seq), receiver, message))

    def due(self, t: float) -> list[tuple[int, Message]]:
        """The messages that have arrived by `t`, as (receiver, message), in sending order."""
        t = arguments.number(t, "t")
        out = []
        while self._queue and self._queue[0][0] <= t + 1e-12:
            _, _, receiver, message = heapq.heappop(self._queue)
            out.append((receiver, message))
        return out
