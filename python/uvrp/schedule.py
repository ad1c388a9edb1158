"""The mission scheduler: turns a plan into per-drone mission queues and executes them event by
event against a backend (`IdealBackend` here: the timeline a simulation is compared with; the
simulator itself flies the plan's legs through `uvrp.coordination`).

A drone flies to its next pickup; the group waits until all members are there, lifts together
(`pickup_time`), flies as one to the delivery, drops together (`dropoff_time`) and splits; a drone
whose queue is empty flies home and lands. Because every drone takes its missions in the plan's
order, no drone ever waits for a mission that waits for it.

A backend needs four things (see `Backend`): start a flight of one drone or a lifted group to a
point, hold drones in place for a while, land a drone, and advance its clock, reporting which
flights have finished. `predict` runs the scheduler on `IdealBackend`, whose flights take exactly
distance / speed: its timeline is the engine's evaluation, event by event (to rounding).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from .errors import UvrpError
from .limits import finite, shown, whole
from .model import Problem, Solution, check_plan

Point = tuple[float, float]

#: What a drone is doing during a leg of its timeline.
LEG_KINDS = ("empty", "wait", "lift", "carry", "drop", "return")


@dataclass(frozen=True)
class Flight:
    """One command: move `drones` (one drone, or a lifted group) to `target`, or hold them."""

    id: int
    drones: tuple[int, ...]
    kind: str
    """'empty' (to a pickup), 'carry' (a group to the delivery), 'return' (home), or the holds
    'lift' and 'drop' (service times, in place)."""
    mission: int | None
    target: Point
    duration: float = 0.0
    """For holds: how long."""


class Backend(Protocol):
    def now(self) -> float: ...

    def fly(self, flight: Flight) -> None:
        """Start moving `flight.drones` to `flight.target` (a group keeps its formation)."""

    def hold(self, flight: Flight) -> None:
        """Keep `flight.drones` where they are for `flight.duration` seconds."""

    def land(self, drone: int) -> None:
        """The drone is above its depot with nothing left to do: land it."""

    def advance(self) -> list[int]:
        """Move the clock on; return the ids of flights and holds that have finished."""


@dataclass(frozen=True)
class Leg:
    drone: int
    kind: str
    mission: int | None
    t0: float
    t1: float
    start: Point
    end: Point

    @property
    def length_m(self) -> float:
        return math.dist(self.start, self.end)


@dataclass(frozen=True)
class Timeline:
    """What the scheduler did: every drone's legs, and every mission's start and end."""

    legs: tuple[Leg, ...]
    mission_start: tuple[float, ...]
    mission_end: tuple[float, ...]
    drone_finish: tuple[float, ...]
    """When each drone landed (0 for a drone that never flew)."""

    @property
    def makespan(self) -> float:
        return max(self.drone_finish, default=0.0)

    @property
    def distance(self) -> float:
        return sum(leg.length_m for leg in self.legs if leg.kind in ("empty", "carry", "return"))

    def of_drone(self, drone: int) -> list[Leg]:
        return [leg for leg in self.legs if leg.drone == drone]


def queues(problem: Problem, solution: Solution) -> list[list[int]]:
    """Each drone's missions, in the order of `solution.order`."""
    check_plan(problem, solution)
    q: list[list[int]] = [[] for _ in range(problem.num_drones)]
    for i in solution.order:
        for k in solution.drones[i]:
            q[k].append(i)
    return q


@dataclass
class _Drone:
    queue: list[int]
    position: Point
    since: float = 0.0
    flew: bool = False
    landed: bool = False


class Scheduler:
    """The event-driven executor. `start()` issues the first flights; `finished(ids)` reacts to
    flights the backend reports done and issues the next ones. `done` once every drone landed.
    What the backend reports is checked (see `execute`)."""

    def __init__(self, problem: Problem, solution: Solution, backend: Backend, *, _trusted: bool = False) -> None:
        if not _trusted:  # `predict`, with the backend it made itself, has nothing to check
            _checked_backend(backend)
        self.problem = problem
        self.solution = solution
        self.backend = backend
        self._trusted = _trusted
        self.drones = [_Drone(q, d.depot) for q, d in zip(queues(problem, solution), problem.drones)]
        m = problem.num_missions
        self.arrived: list[set[int]] = [set() for _ in range(m)]
        self.start_time = [math.nan] * m
        self.end_time = [math.nan] * m
        self.finish = [0.0] * problem.num_drones
        self.legs: list[Leg] = []
        self.events: list[tuple[float, str, dict]] = []
        self._flights: dict[int, Flight] = {}
        self._next_id = 0
        self.clock = -math.inf
        """The backend's time as last read and checked: finite, never going back, at least 0."""

    @property
    def done(self) -> bool:
        return all(d.landed for d in self.drones)

    def start(self) -> None:
        self._read_clock()
        for d in self.drones:
            d.since = self.clock
        for k in range(len(self.drones)):
            self._next(k)

    def finished(self, ids: Iterable[int]) -> int:
        """Reacts to the flights `ids` (what the backend's `advance()` returned: flights under
        way, each once) having finished at the backend's time now; returns how many there were."""
        done = ids if self._trusted else self._checked_ids(ids)
        if self._trusted:
            self.clock = self.backend.now()
        else:
            self._read_clock()
        for fid in sorted(done):  # a fixed order keeps runs reproducible
            self._finished(self._flights.pop(fid))
        return len(done)

    @property
    def pending(self) -> frozenset[int]:
        """The ids of the flights and holds under way."""
        return frozenset(self._flights)

    def _read_clock(self) -> None:
        raw = self.backend.now()
        t = raw if type(raw) is float else finite(raw)  # the common case without a call
        if t is None or not max(self.clock, 0.0) <= t < math.inf:
            raise UvrpError(f"backend: now() must give a finite time of at least 0 that never goes back, "
                            f"got {shown(raw)}" + (f" after {shown(self.clock)}" if self.clock > -math.inf else ""))
        self.clock = t + 0.0  # -0.0 as 0.0

    def _checked_ids(self, ids: Iterable[int]) -> list[int]:
        try:
            listed = iter(ids)
        except TypeError:
            raise UvrpError(f"backend: advance() must return a list of flight ids, got {shown(ids)}") from None
        under_way = self._flights
        out: list[int] = []
        for fid in listed:  # one at a time: a repeat ends an endless iterator
            number = fid if type(fid) is int else whole(fid)
            if number is None or number not in under_way or number in out:
                raise UvrpError(f"backend: advance() reported flight {shown(fid)}, which is not a flight under way"
                                + (" (reported twice)" if number in out else ""))
            out.append(number)
        return out

    def timeline(self) -> Timeline:
        return Timeline(tuple(self.legs), tuple(self.start_time), tuple(self.end_time), tuple(self.finish))

    # -- internals ---------------------------------------------------------------------------

    def _issue(self, drones: tuple[int, ...], kind: str, mission: int | None, target: Point,
               duration: float = 0.0) -> None:
        f = Flight(self._next_id, drones, kind, mission, target, duration)
        self._next_id += 1
        self._flights[f.id] = f
        if kind in ("lift", "drop"):
            self.backend.hold(f)
        else:
            self.backend.fly(f)

    def _event(self, kind: str, **data) -> None:
        self.events.append((self.clock, kind, data))

    def _leg(self, k: int, kind: str, mission: int | None, end: Point) -> None:
        d = self.drones[k]
        t = self.clock
        if t > d.since or kind not in ("wait", "lift", "drop"):  # no empty waits and holds
            self.legs.append(Leg(k, kind, mission, d.since, t, d.position, end))
        d.since, d.position = t, end

    def _next(self, k: int) -> None:
        d = self.drones[k]
        if d.queue:
            i = d.queue[0]
            d.flew = True
            self._issue((k,), "empty", i, self.problem.missions[i].pickup)
        elif d.flew:
            self._issue((k,), "return", None, self.problem.drones[k].depot)
        else:
            d.landed = True  # never took off

    def _finished(self, f: Flight) -> None:
        p = self.problem
        now = self.clock
        if f.kind == "empty":
            (k,) = f.drones
            i = f.mission
            self._leg(k, "empty", i, f.target)
            self._event("arrive", drone=k, mission=i)
            self.arrived[i].add(k)
            group = self.solution.drones[i]
            if len(self.arrived[i]) == len(group):
                self.start_time[i] = now
                for member in group:
                    self._leg(member, "wait", i, self.drones[member].position)
                self._event("pickup", mission=i, drones=list(group))
                self._issue(group, "lift", i, f.target, p.pickup_time)
        elif f.kind == "lift":
            for member in f.drones:
                self._leg(member, "lift", f.mission, self.drones[member].position)
            self._issue(f.drones, "carry", f.mission, p.missions[f.mission].delivery)
        elif f.kind == "carry":
            for member in f.drones:
                self._leg(member, "carry", f.mission, f.target)
            self._issue(f.drones, "drop", f.mission, f.target, p.dropoff_time)
        elif f.kind == "drop":
            i = f.mission
            self.end_time[i] = now
            self._event("drop", mission=i, drones=list(f.drones))
            for member in f.drones:
                self._leg(member, "drop", i, self.drones[member].position)
                self.drones[member].queue.pop(0)
            for member in f.drones:
                self._next(member)
        elif f.kind == "return":
            (k,) = f.drones
            self._leg(k, "return", None, f.target)
            self.finish[k] = now
            self.drones[k].landed = True
            self._event("land", drone=k)
            self.backend.land(k)


@dataclass
class IdealBackend:
    """Flights take exactly distance / speed along straight lines; groups fly as points. The
    clock jumps from one finish to the next, so nothing is rounded."""

    speed: float
    positions: list[Point]
    clock: float = 0.0
    _due: list[tuple[float, int]] = field(default_factory=list)

    def __post_init__(self) -> None:
        speed = finite(self.speed)
        if speed is None or speed <= 0.0:
            raise UvrpError(f"IdealBackend: speed must be a number above 0, got {shown(self.speed)}")
        self.speed = speed
        try:
            self.positions = [(float(x), float(y)) for x, y in self.positions]
        except Exception:  # noqa: BLE001 - anything that is not a list of pairs of numbers
            raise UvrpError(f"IdealBackend: positions must be (x, y) points, one per drone, got "
                            f"{shown(self.positions)}") from None

    def now(self) -> float:
        return self.clock

    def fly(self, flight: Flight) -> None:
        k = flight.drones[0]
        if k >= len(self.positions):
            raise UvrpError(f"IdealBackend: no position for drone {k} ({len(self.positions)} positions)")
        t = self.clock + math.dist(self.positions[k], flight.target) / self.speed
        for member in flight.drones:
            self.positions[member] = flight.target
        heapq.heappush(self._due, (t, flight.id))

    def hold(self, flight: Flight) -> None:
        heapq.heappush(self._due, (self.clock + flight.duration, flight.id))

    def land(self, drone: int) -> None:
        pass

    def advance(self) -> list[int]:
        if not self._due:
            return []
        t, fid = heapq.heappop(self._due)
        self.clock = t
        done = [fid]
        while self._due and self._due[0][0] == t:
            done.append(heapq.heappop(self._due)[1])
        return done


#: How many calls of `advance()` in a row may finish nothing while the backend's clock stands
#: still before `execute` calls the backend stuck. A simulated or real clock moves while flights
#: are under way, and `IdealBackend` jumps to the next finish, so only a broken backend gets here.
STALL_CALLS = 100_000


def execute(problem: Problem, solution: Solution, backend: Backend, max_events: int | None = None) -> Scheduler:
    """Runs the plan on `backend` until every drone has landed; returns the scheduler (its
    `timeline()` and `events`), whose times are the backend's clock.

    What the backend reports is checked: `advance()` must return ids of flights under way, each
    once, and `now()` a finite time of at least 0 that never goes back. A backend whose clock
    stands still for `STALL_CALLS` calls that finish nothing is stuck, and `max_events` (None: no
    limit) caps the calls of `advance()`; each ends the run with a UvrpError, not a loop for ever.
    What the backend's own methods raise reaches the caller as it is."""
    if max_events is not None:
        limit = whole(max_events)
        if limit is None or limit < 1:
            raise UvrpError(f"max_events: must be a whole number of at least 1 or None, got {shown(max_events)}")
        max_events = limit
    return _run(Scheduler(problem, solution, backend), max_events)


def _checked_backend(backend: Any) -> Backend:
    for method in ("now", "fly", "hold", "land", "advance"):
        try:
            usable = not isinstance(backend, type) and callable(getattr(backend, method))
        except Exception:  # noqa: BLE001 - a __getattr__ may raise anything for a missing name
            usable = False
        if not usable:
            raise UvrpError(f"backend: must be an object with a method {method}() (see uvrp.schedule.Backend), "
                            f"got {shown(backend)}")
    return backend


def _run(s: Scheduler, max_events: int | None) -> Scheduler:
    s.start()
    steps = still = 0
    while not s.done:
        if max_events is not None and steps == max_events:
            raise UvrpError(f"the schedule did not finish within {max_events:,} events")
        before = s.clock
        finished = s.finished(s.backend.advance())
        steps += 1
        still = still + 1 if not finished and s.clock == before else 0
        if still == STALL_CALLS:
            raise UvrpError(f"backend: {STALL_CALLS:,} calls of advance() finished no flight while its clock "
                            f"stood at {shown(s.clock)} s, with flights {sorted(s.pending)[:8]} under way")
    return s


def predict(problem: Problem, solution: Solution) -> Timeline:
    """The ideal timeline of a plan: what a perfect swarm would do."""
    check_plan(problem, solution)
    backend = IdealBackend(problem.speed, [d.depot for d in problem.drones])
    bound = 10 * (problem.num_missions * (problem.num_drones + 3) + problem.num_drones) + 10
    return _run(Scheduler(problem, solution, backend, _trusted=True), bound).timeline()
