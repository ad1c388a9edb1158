"""The simulation backend: the scheduler's flights flown in PyBullet with per-agent planning (not yet strictly decentralised: see the README).

Agents are what flies as one: a drone alone ('d3') or a group carrying a payload ('m7', members
in formation around the payload). Each agent has its own planner (own thread) and publishes its
position, velocity and radius on the bus every step; it knows the others only from the bus.

Two layers keep the swarm safe and moving:

- **Safety** (every step): an agent takes its next step only if that keeps it at least the
  required distance from where every other agent was last heard to be, with a buffer for the
  others' own step and the bus latency; otherwise it hovers this step (a single integrator can
  stop at once). Moving away from a too-close agent is always allowed. So no two drones outside
  one group ever come closer than the safety distance, whatever the planner does.
- **Liveness**: plans avoid the others' circles and velocity shadows (OMPL's Informed RRT*
  behind a straight line and a one-point detour, both checked in time against where the
  others fly, so a plan may pass behind an agent that moves on). An agent held by the safety
  layer for `replan_after_s` re-plans around what holds it, unless what holds it is moving
  and has priority (then it waits for it to pass); every `lookahead_every_s` a flying agent
  also looks `horizon_s` ahead and re-plans if it would meet one that will not give way, and
  an agent on a detour looks for a shorter way (those it went around move on too). Priority: groups
  carrying a payload first, then lone drones flying to a pickup or home by how long the plan
  has them wait when they get there (the least first), then by the plan's order, ties by
  name; a strict order, so two agents never wait for each other. A goal is blocked only by an
  agent standing at its own goal, or hovering on its way because its own goal is taken,
  which then steps aside for a while ("make way"). A single drone held for `climb_after_s` by one with
  priority climbs into the lowest passing layer nobody else holds (`passing_layer_m` above
  the flight altitude, then `layer_gap_m` apart, so two agents passing above never meet),
  flies over, and comes down at its goal; a group does so only when two groups hold each
  other for twice that (their drones interleaved, so that no way along the ground frees them).
  Two groups lifting at almost the same place cannot both be in formation: the later one in
  the plan's order makes way for the earlier one's members.
  A watchdog stops the run if nothing has moved or finished for `watchdog_s`.

Drones take off at 45 degrees along their first path and glide the last stretch home at 45
degrees onto the depot (a Crazyflie climbs and flies at once); the speed limit holds for the
three-dimensional velocity.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from ..errors import UvrpError
from ..evaluation import evaluate
from ..model import Problem, Solution
from ..coordination.formation import assign_places, formation_places, formation_radius
from .jams import JamMonitor
from ..planning import GroupPlanner, GroupState, MessageBus, shadow
from ..planning.planner import path_length
from ..schedule import Flight
from . import crazyflie
from .world import World

Point = tuple[float, float]


class Deadlock(RuntimeError):
    pass


@dataclass(frozen=True)
class SimConfig:
    dt: float = 0.025
    """Control period (40 Hz)."""
    latency_s: float = 0.00394
    """Bus latency; the paper measured up to 3.94 ms."""
    horizon_s: float = 1.0
    """How far ahead a velocity shadow reaches."""
    margin_m: float = 0.1
    """Clearance kept beyond touching: drones keep at least radius + radius + margin apart."""
    check_every_s: float = 0.1
    stray_m: float = 0.1
    replan_after_s: float = 0.3
    yield_limit_s: float = 3.0
    """Longest wait for a moving agent with priority before re-planning around it anyway."""
    plan_budget_s: float = 0.05
    watchdog_s: float = 30.0
    log_rate_hz: float = 10.0
    altitude_m: float = crazyflie.ALTITUDE_M
    passing_layer_m: float = 0.35
    """How far above the flight altitude the lowest passing layer is (see `climb_after_s`)."""
    layer_gap_m: float = 0.2
    """Vertical distance between passing layers: an agent climbing takes the lowest one nobody
    else is using, so agents passing above the crowd never meet each other up there."""
    climb_after_s: float = 1.0
    escape_after_s: float = 6.0
    """After this long without progress any agent climbs into the passing layer."""
    lookahead_every_s: float = 0.25
    """How often a flying agent checks its path ahead for predicted collisions."""
    safety_m: float = crazyflie.SAFETY_DISTANCE_M
    formation_m: float = crazyflie.FORMATION_RADIUS_M
    max_time_s: float | None = None
    gui: bool = False
    shortcut_m: float | None = 0.03
    """Every look-ahead, an agent whose way is this much longer than the straight line looks
    for a shorter one (the others it went around have moved on); None: never."""
    plan_in_time: bool = True
    """Check straight lines and detours against where the others fly in time, not against
    their whole swept shadows (see `uvrp.planning.planner`)."""
    interaction: bool = True
    """False: every agent flies as if alone (no planning around or holding for the others), to
    measure what interaction costs against what take-off, landing and control cost."""

    def __post_init__(self) -> None:
        # Every duration and distance must be a finite number in a range a flight can use:
        # a NaN or an infinite latency would stall the bus, a zero step would never advance.
        ranges = {"dt": (1e-4, 1.0), "latency_s": (0.0, 10.0), "horizon_s": (0.0, 60.0),
                  "margin_m": (0.0, 1.0), "check_every_s": (1e-3, 60.0), "stray_m": (0.0, 10.0),
                  "replan_after_s": (0.0, 600.0), "yield_limit_s": (0.0, 600.0), "plan_budget_s": (1e-3, 10.0),
                  "watchdog_s": (1.0, 3600.0), "log_rate_hz": (0.1, 1000.0), "altitude_m": (0.05, 10.0),
                  "passing_layer_m": (0.0, 10.0), "layer_gap_m": (0.01, 10.0), "climb_after_s": (0.0, 600.0),
                  "escape_after_s": (0.0, 600.0), "lookahead_every_s": (1e-3, 60.0), "safety_m": (0.01, 10.0),
                  "formation_m": (0.01, 10.0), "max_time_s": (0.0, MAX_SIM_TIME_S), "shortcut_m": (0.0, 100.0)}
        for name, (lo, hi) in ranges.items():
            value = getattr(self, name)
            if value is None and name in ("max_time_s", "shortcut_m"):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise UvrpError(f"SimConfig.{name}: must be a number in [{lo:g}, {hi:g}], got {value!r:.40}")


#: Longest flight the simulator runs (simulated seconds): beyond it a run would take hours.
MAX_SIM_TIME_S = 4 * 3600.0


@dataclass
class Agent:
    key: str
    drones: tuple[int, ...]
    offsets: list[Point]
    radius: float
    centre: Point
    phase: str = "hover"
    """'takeoff', 'fly', 'hover', 'land' or 'landed'."""
    flight: Flight | None = None
    goal: Point | None = None
    path: list[Point] = field(default_factory=list)
    velocity: Point = (0.0, 0.0)
    needs_plan: bool = False
    blocked: bool = False
    held_since: float | None = None
    """Since when the safety layer has kept the agent from moving."""
    held_by: str | None = None
    stuck_since: float | None = None
    """Since when the agent has not moved along its way (held, re-planned, stepped aside...)."""
    blocked_since: float | None = None
    evading_for: str | None = None
    """The agent whose goal this one has stepped away from."""
    home: Point | None = None
    """Where an evading agent goes back to."""
    resume: Point | None = None
    """The goal a flying agent returns to after stepping aside."""
    layer: int = 0
    """0 at the flight altitude; 1 in the passing layer above it."""
    lookahead_at: float = -1e9
    segment_start: Point | None = None
    """Where the current path segment began (to tell when the agent strays from it)."""
    passing: int | None = None
    """The passing layer it holds while above the flight altitude (0 is the lowest)."""
    shortcut: bool = False
    """The pending plan looks for a shorter way only: the path it has is kept otherwise."""
    made_way_at: float = -1e9
    """When a stranded agent last made way (it does not do so again for a while)."""
    siblings: tuple[str, ...] = ()
    """Agents that split from the same group at the same moment: they know each other's
    position without the bus."""


class SimBackend:
    def __init__(self, problem: Problem, solution: Solution, config: SimConfig = SimConfig()) -> None:
        self.p, self.s, self.cfg = problem, solution, config
        n = problem.num_drones
        self.world = World([d.depot for d in problem.drones], [ms.pickup for ms in problem.missions], config.dt,
                           config.gui, solid=config.interaction)
        self.bus = MessageBus(config.latency_s)
        xs = [d.depot[0] for d in problem.drones] + [c for ms in problem.missions for c in (ms.pickup[0], ms.delivery[0])]
        ys = [d.depot[1] for d in problem.drones] + [c for ms in problem.missions for c in (ms.pickup[1], ms.delivery[1])]
        pad = 0.6
        self.bounds = (min(xs) - pad, min(ys) - pad, max(xs) + pad, max(ys) + pad)
        self.clock = 0.0
        self.agents: dict[str, Agent] = {}
        self.member_of: list[str | None] = [None] * n
        self.z = [crazyflie.RADIUS_M] * n
        self.planners: dict[str, GroupPlanner] = {}
        self.holds: list[tuple[float, int, Flight]] = []
        self.position_in_order = {i: j for j, i in enumerate(solution.order)}
        predicted = evaluate(problem, solution)
        self.slack: dict[tuple[int | None, int], float] = {}
        """(mission, drone) -> how long the plan has the drone wait at that pickup, rounded to
        0.5 s; (None, drone) -> how long before the makespan it is home."""
        for i, ms in enumerate(predicted.missions):
            for k, t in zip(solution.drones[i], ms.arrivals_s):
                self.slack[(i, k)] = round(2 * (ms.start_s - t)) / 2
        for k, d in enumerate(predicted.drones):
            self.slack[(None, k)] = round(2 * (predicted.objective.time - d.finish_s)) / 2
        self.slots: dict[int, dict[int, int]] = {}
        self.pending_carry: dict[int, Flight] = {}
        self.bound_for: list[int | None] = [None] * n
        """The mission each drone flies to or waits at (also while it makes way), until it lifts."""
        self.slot_angle: dict[int, float] = {}
        # measurements
        self.flown = [0.0] * n
        self.last_xyz = [self.world.position(k) for k in range(n)]
        self.collisions = 0
        self.colliding: set[tuple[int, int]] = set()
        self.min_separation = math.inf
        self.replans = 0
        self.plans = 0
        self.ompl_plans = 0
        self.planning_time = 0.0
        self.delivered = 0
        self.frames: list[dict] = []
        self.events: list[dict] = []
        self.paths: list[dict] = []
        self._next_log = 0.0
        self._next_check = 0.0
        self._last_progress = 0.0
        self.jam_monitor = JamMonitor()
        self._step = 0
        self.on_second: Callable[[float], None] | None = None

    # -- the Backend interface -----------------------------------------------------------------

    def now(self) -> float:
        return self.clock

    def fly(self, f: Flight) -> None:
        if f.kind == "carry":
            # Members that stepped away while waiting come back first; the group forms when
            # every member is in its place (see `_form_ready_groups`).
            self.pending_carry[f.mission] = f
            self._form_ready_groups()
        else:
            (k,) = f.drones
            a = self._single(k)
            a.flight, a.goal = f, self._slot(f) if f.kind == "empty" else f.target
            self.bound_for[k] = f.mission if f.kind == "empty" else None
            if a.phase in ("hover", "landed"):
                a.phase = "takeoff" if self.z[k] < self.cfg.altitude_m - 1e-9 else "fly"
            a.needs_plan = a.phase in ("fly", "takeoff")

    def hold(self, f: Flight) -> None:
        self.holds.append((self.clock + f.duration, f.id, f))

    def land(self, drone: int) -> None:
        a = self._single(drone)
        a.phase, a.flight, a.path = "land", None, []

    def advance(self) -> list[int]:
        # Holds that are already over (zero service time) end now, without a control step.
        now = self._due_holds()
        if now:
            return now
        while True:
            done = self._tick()
            if done:
                return done

    def _due_holds(self) -> list[int]:
        finished = []
        for h in sorted((h for h in self.holds if h[0] <= self.clock + 1e-9), key=lambda h: h[1]):
            self.holds.remove(h)
            if h[2].kind == "drop":
                self.delivered += 1
                self.events.append({"t": round(self.clock, 3), "kind": "drop", "mission": h[2].mission})
                self._split(f"m{h[2].mission}")
            finished.append(h[1])
        return finished

    def close(self) -> None:
        for pl in self.planners.values():
            pl.close()
        self.world.close()

    # -- agents --------------------------------------------------------------------------------

    def _xy(self, k: int) -> Point:
        x, y, _ = self.last_xyz[k]
        return (x, y)

    def _single(self, k: int) -> Agent:
        key = self.member_of[k]
        if key is not None and key.startswith("m"):
            self._split(key)
            key = self.member_of[k]
        if key is None:
            key = f"d{k}"
            self.agents[key] = Agent(key, (k,), [(0.0, 0.0)], crazyflie.RADIUS_M, self._xy(k),
                                     phase="landed" if self.z[k] <= crazyflie.RADIUS_M + 1e-9 else "hover")
            self.member_of[k] = key
        return self.agents[key]

    def _slot(self, f: Flight) -> Point:
        """The drone's place around the pickup. When the first member sets off, every member
        gets its place: the formation's turn and the order of places that make the members'
        way there shortest from where they are, so members rarely cross each other's way in
        (a group that flies on together keeps its shape)."""
        i, k = f.mission, f.drones[0]
        group = self.s.drones[i]
        c = len(group)
        x, y = self.p.missions[i].pickup
        if c == 1:
            return (x, y)
        r = self._formation_radius(c)
        if i not in self.slots:
            where = [self._xy(m) for m in group]
            best = None
            for turn in range(72):
                base = 2 * math.pi * turn / 72
                cost, order = assign_places(where, formation_places((x, y), c, r, base))
                if best is None or cost < best[0] - 1e-12:
                    best = (cost, base, order)
            _, self.slot_angle[i], order = best
            self.slots[i] = dict(zip(group, order))
        return formation_places((x, y), c, r, self.slot_angle[i])[self.slots[i][k]]

    def _formation_radius(self, c: int) -> float:
        """Places far enough apart for members that keep their approach separation from each
        other (see `_separation`), with a centimetre to spare."""
        return formation_radius(c, self.cfg.safety_m + 1.5 * self._buffer() + 0.01, self.cfg.formation_m)

    def _in_place(self, k: int) -> bool:
        a = self.agents.get(f"d{k}")
        return (a is not None and a.phase == "hover" and a.home is None and a.evading_for is None and a.layer == 0
                and abs(self.z[k] - self.cfg.altitude_m) < 1e-6)

    def _form_ready_groups(self) -> None:
        for i in sorted(self.pending_carry):
            f = self.pending_carry[i]
            for k in f.drones:  # whoever stepped aside goes back to its place now...
                a = self.agents.get(f"d{k}")
                if a is not None and a.home is not None and a.evading_for is not None:
                    if self._comes_first(self.agents.get(a.evading_for), i):
                        continue  # ...unless it made way for a group before this one
                    a.goal, a.evading_for, a.resume, a.needs_plan, a.path = a.home, None, None, True, []
                    if a.phase == "hover":
                        a.phase = "fly"
            if all(self._in_place(k) for k in f.drones):
                del self.pending_carry[i]
                self._form_group(f)

    def _form_group(self, f: Flight) -> None:
        i = f.mission
        for k in f.drones:
            self.agents.pop(f"d{k}", None)
            self.bus.leave(f"d{k}")
        key = f"m{i}"
        centre = self.p.missions[i].pickup
        offs = [(self._xy(k)[0] - centre[0], self._xy(k)[1] - centre[1]) for k in f.drones]
        spread = max(math.hypot(*o) for o in offs)
        assert max(self.z[k] for k in f.drones) - min(self.z[k] for k in f.drones) < 1e-6, "members at different heights"
        a = Agent(key, f.drones, offs, spread + crazyflie.RADIUS_M, centre,
                  phase="fly", flight=f, goal=f.target, needs_plan=True)
        self.agents[key] = a
        for k in f.drones:
            self.member_of[k] = key
            self.bound_for[k] = None
        self._announce(a)
        self.events.append({"t": round(self.clock, 3), "kind": "lift", "mission": i, "drones": list(f.drones)})

    def _split(self, key: str) -> None:
        a = self.agents.pop(key)
        self.bus.leave(key)
        planner = self.planners.pop(key, None)
        if planner is not None:
            planner.close()  # the group is gone, and so is its planner's thread
        i = int(key[1:])
        x, y = a.centre
        self.world.place_payload(i, (x, y, 0.02))
        keys = tuple(f"d{k}" for k in a.drones)
        for k, key in zip(a.drones, keys):
            self.member_of[k] = key
            self.agents[key] = Agent(key, (k,), [(0.0, 0.0)], crazyflie.RADIUS_M, self._xy(k),
                                     siblings=tuple(x for x in keys if x != key))
            self._announce(self.agents[key])

    def _announce(self, a: Agent) -> None:
        """A new agent tells the bus where it is straight away (it reaches the others after
        the bus latency, and the agent plans only after that)."""
        self.bus.publish(self._state(a))

    def _state(self, a: Agent) -> GroupState:
        members = tuple((a.centre[0] + ox, a.centre[1] + oy) for ox, oy in a.offsets)
        return GroupState(a.key, a.centre, a.velocity, a.radius, self.clock, members, self.z[a.drones[0]],
                          self._path_left(a))

    @staticmethod
    def _path_left(a: Agent) -> float:
        """How far the agent still flies along its path."""
        return path_length([a.centre, *a.path])

    def _separation(self, a: Agent, o: GroupState) -> float:
        """Centre distance a plan keeps from `o`: the safety requirement plus the margin; drones
        about to lift the same payload only add a little, or they could never meet in formation."""
        extra = max(self.cfg.margin_m, 2 * self._buffer())
        if len(a.drones) == 1 and o.key.startswith("d"):
            i = self.bound_for[a.drones[0]]
            if i is not None and i == self.bound_for[int(o.key[1:])]:
                extra = 1.5 * self._buffer()
        return self._required(a, o) + extra

    def _buffer(self) -> float:
        """What the safety layer adds to the required distance: how far another agent can stray
        from its predicted position by turning or stopping since its last message (a control
        period plus the bus latency, both ways). Plans keep more, so the safety layer rarely
        stops a planned path."""
        return 2 * self.p.speed * (self.cfg.dt + self.cfg.latency_s) + 0.005

    def _priority(self, a: Agent) -> tuple:
        """Groups carrying a payload first, by the plan's order; then lone drones by how long
        the plan has them wait at the end of their flight (a drone that waits anyway loses
        nothing by giving way; one the others wait for loses it all), then by the order."""
        if a.key.startswith("m"):
            return (0, 0.0, self.position_in_order[int(a.key[1:])], a.key)
        if a.flight is not None and a.flight.kind == "empty":
            i = a.flight.mission
            return (1, self.slack[(i, a.drones[0])], self.position_in_order[i], a.key)
        if a.flight is not None and a.flight.kind == "return":
            return (1, self.slack[(None, a.drones[0])], len(self.position_in_order), a.key)
        return (2, 0.0, 0, a.key)

    # -- one step ------------------------------------------------------------------------------

    def _tick(self) -> list[int]:
        cfg = self.cfg
        for a in self.agents.values():
            if a.phase not in ("landed",):
                self.bus.publish(self._state(a))
        self._form_ready_groups()
        if self.clock + 1e-9 >= self._next_check:
            self._next_check += cfg.check_every_s
            self._check_progress()
        self._plan_pending()
        self._move()
        self.world.step()
        self._step += 1
        self.clock = self._step * cfg.dt
        moved = self._measure()
        self.jam_monitor.update(self.clock, {key: (a.centre, self._flight_goal(a)) for key, a in self.agents.items()})
        finished = self._arrivals() + self._due_holds()
        if self.on_second is not None and int(self.clock) != int(self.clock - cfg.dt):
            self.on_second(self.clock)
        if self.clock + 1e-9 >= self._next_log:
            self._next_log += 1.0 / cfg.log_rate_hz
            self._log_frame()
        if finished or moved:
            self._last_progress = self.clock
        if self.clock - self._last_progress > cfg.watchdog_s:
            raise Deadlock(f"nothing moved or finished for {cfg.watchdog_s:g} s at t = {self.clock:.1f} s")
        if cfg.max_time_s is not None and self.clock > cfg.max_time_s:
            raise Deadlock(f"the run passed its time cap of {cfg.max_time_s:g} s")
        return finished

    def _flight_goal(self, a: Agent) -> Point | None:
        """Where the agent's flight ends (its place at the pickup, the delivery, home), whatever
        way it is taking there; None when it has no flight (waiting, holding, landed)."""
        f = a.flight
        if f is None:
            return None
        return self._slot(f) if f.kind == "empty" else f.target

    def _check_progress(self) -> None:
        """Re-plan agents that strayed, that are blocked, or that the safety layer has held."""
        cfg = self.cfg
        self._make_way()
        for a in sorted(self.agents.values(), key=lambda a: a.key):
            if a.phase != "fly":
                continue
            stalled = [t for t in (a.stuck_since, a.blocked_since if a.blocked else None) if t is not None]
            if a.layer == 0 and stalled and self.clock - min(stalled) >= cfg.escape_after_s - 1e-9:
                # Whatever holds it has not cleared for a long while: leave the crowd upwards.
                a.phase, a.path, a.blocked, a.stuck_since, a.blocked_since = "climb", [], False, None, None
                self.events.append({"t": round(self.clock, 3), "kind": "climb", "agent": a.key, "over": "stall"})
                continue
            if a.blocked or (a.path and self._off_path(a) > cfg.stray_m) or (not a.path and a.goal is not None):
                a.needs_plan = True
                continue
            if a.held_since is None:
                # Look ahead: a collision predicted within the horizon with an agent that will
                # not give way (it stands still, or has priority) calls for a new plan now,
                # before the safety layer has to stop this one.
                if a.path and self.clock - a.lookahead_at >= cfg.lookahead_every_s - 1e-9:
                    a.lookahead_at = self.clock
                    o = self._predicted_conflict(a)
                    if o is not None:
                        a.needs_plan = True
                        self.events.append({"t": round(self.clock, 3), "kind": "predicted", "agent": a.key, "with": o})
                    elif cfg.shortcut_m is not None and a.goal is not None and \
                            self._path_left(a) > math.dist(a.centre, a.goal) + cfg.shortcut_m:
                        # A detour planned around others who have moved on since: look for a
                        # shorter way.
                        a.needs_plan = a.shortcut = True
                continue
            if self.clock - a.held_since < cfg.replan_after_s - 1e-9:
                continue
            other = self.agents.get(a.held_by)
            mutual = other is not None and other.held_by == a.key and other.held_since is not None
            outranked = other is not None and self._priority(other) < self._priority(a)
            stuck = self.clock - (a.stuck_since if a.stuck_since is not None else a.held_since)
            # Single drones climb when held by one with priority; groups (heavier, slower to
            # climb in reality) only when two hold each other and backing away has not helped.
            single = len(a.drones) == 1
            if a.layer == 0 and outranked and ((single and stuck >= cfg.climb_after_s - 1e-9)
                                               or (mutual and stuck >= 2 * cfg.climb_after_s - 1e-9)):
                a.phase, a.path = "climb", []
                self.events.append({"t": round(self.clock, 3), "kind": "climb", "agent": a.key, "over": other.key})
                continue
            if mutual and outranked:
                self._step_aside(a, other)
                continue
            moving_with_priority = (other is not None and other.phase in ("fly", "takeoff", "land")
                                    and (other.velocity != (0.0, 0.0)) and self._priority(other) < self._priority(a))
            if not moving_with_priority or self.clock - a.held_since >= cfg.yield_limit_s:
                a.needs_plan = True
                a.held_since = self.clock  # give the new plan its own time

    def _known(self, a: Agent) -> list[GroupState]:
        """What `a` knows of the others: the bus, plus its siblings from a split."""
        if not self.cfg.interaction:
            return []
        heard = self.bus.read(self.clock, exclude=a.key)
        keys = {o.key for o in heard}
        for key in a.siblings:
            b = self.agents.get(key)
            if key not in keys and b is not None:
                heard.append(self._state(b))
        return heard

    def _predicted_conflict(self, a: Agent) -> str | None:
        """The first agent that, flying on at its velocity, comes closer than the safety
        requirement to `a` flying on along its path within the horizon, if it is one that will
        not give way (standing still, or with priority over `a`)."""
        cfg, v = self.cfg, self.p.speed
        others = [o for o in self._airborne_others(a) if self._same_layer(o.altitude, self.z[a.drones[0]])]
        steps = int(cfg.horizon_s / 0.1)
        for j in range(1, steps + 1):
            tau = 0.1 * j
            q = self._along(a, v * tau)
            for o in others:
                age = max(0.0, self.clock - o.stamp)
                ahead = min(age + tau, o.reach / o.speed) if o.speed > 0 else 0.0  # it stops at its goal
                ox, oy = o.position[0] + o.velocity[0] * ahead, o.position[1] + o.velocity[1] * ahead
                if math.hypot(q[0] - ox, q[1] - oy) < self._required(a, o) + self._buffer():
                    b = self.agents.get(o.key)
                    if b is None or o.speed < 1e-6 or self._priority(b) < self._priority(a):
                        return o.key
        return None

    def _step_aside(self, a: Agent, other: Agent) -> None:
        """Two agents hold each other (each wants to pass where the other is): the one with
        lower priority, `a`, moves off the other's way (sideways to the other's path, to the
        side it already leans to), then goes on to its own goal."""
        clearance = self._separation(a, self._state(other))
        x0, y0, x1, y1 = self.bounds
        if len(a.drones) > 1:
            # A group backs away along the line between the two closest drones, which then get
            # further apart first.
            mine = [(a.centre[0] + ox, a.centre[1] + oy) for ox, oy in a.offsets]
            theirs = [(other.centre[0] + ox, other.centre[1] + oy) for ox, oy in other.offsets]
            p, q0 = min(((p, q) for p in mine for q in theirs), key=lambda pq: math.dist(*pq))
            dx, dy = p[0] - q0[0], p[1] - q0[1]
            d = math.hypot(dx, dy) or 1.0
            q = (a.centre[0] + dx / d * 0.3, a.centre[1] + dy / d * 0.3)
            if not (x0 <= q[0] <= x1 and y0 <= q[1] <= y1):
                return
        else:
            ahead = other.path[0] if other.path else a.centre
            ux, uy = ahead[0] - other.centre[0], ahead[1] - other.centre[1]
            norm = math.hypot(ux, uy)
            if norm < 1e-9:
                ux, uy = a.centre[0] - other.centre[0], a.centre[1] - other.centre[1]
                norm = math.hypot(ux, uy) or 1.0
            ux, uy = ux / norm, uy / norm
            side = (a.centre[0] - other.centre[0]) * -uy + (a.centre[1] - other.centre[1]) * ux
            for sign in ((1.0, -1.0) if side >= 0 else (-1.0, 1.0)):
                q = (a.centre[0] - sign * uy * (clearance + 0.1), a.centre[1] + sign * ux * (clearance + 0.1))
                if x0 <= q[0] <= x1 and y0 <= q[1] <= y1:
                    break
            else:
                return
        a.resume = a.resume if a.resume is not None else a.goal
        a.goal, a.needs_plan, a.path = q, True, []
        a.held_since = self.clock
        self.events.append({"t": round(self.clock, 3), "kind": "step-aside", "agent": a.key, "for": other.key})

    def _make_way(self) -> None:
        """An agent standing still in another's way (a drone waiting at a pickup right on a
        delivery point, or on the only way there) steps aside after `replan_after_s`, and goes
        back once the other has passed."""
        cfg = self.cfg
        for a in sorted(self.agents.values(), key=lambda a: a.key):
            if a.phase not in ("fly", "descend") or a.goal is None:
                continue
            if a.blocked and a.blocked_since is not None and self.clock - a.blocked_since >= cfg.replan_after_s:
                stuck = [(b, a.goal) for b in self._settled_near(a, a.goal)]
            elif a.held_since is not None and self.clock - a.held_since >= cfg.replan_after_s and a.held_by:
                b = self.agents.get(a.held_by)
                stuck = [(b, self._nearest_on_path(a, b.centre))] if b is not None and (
                    self._is_settled(b, a) or self._is_stranded(b)) else []
            else:
                continue
            for b, spot in stuck:
                need = self._separation(a, self._state(b))
                d = math.dist(b.centre, spot)
                ux, uy = ((b.centre[0] - spot[0]) / d, (b.centre[1] - spot[1]) / d) if d > 1e-9 else (0.0, 1.0)
                if self._is_stranded(b):
                    # It waits for its own goal to clear: meanwhile it waits out of this one's
                    # way, at the first free spot turning from straight away (not again soon).
                    if self.clock - b.made_way_at < cfg.yield_limit_s:
                        continue
                    q = self._free_spot(b, spot, (ux, uy), need + 0.1)
                    if q is None:
                        continue
                    b.resume, b.goal, b.made_way_at = b.goal, q, self.clock
                    b.blocked, b.blocked_since, b.needs_plan, b.path = False, None, True, []
                    self.events.append({"t": round(self.clock, 3), "kind": "make-way", "agent": b.key, "for": a.key})
                    continue
                b.home = b.home if b.evading_for is not None else b.centre  # already aside: keep its real place
                b.evading_for = a.key
                b.goal = (spot[0] + ux * (need + 0.1), spot[1] + uy * (need + 0.1))
                b.phase, b.needs_plan, b.path = "fly", True, []
                self.events.append({"t": round(self.clock, 3), "kind": "make-way", "agent": b.key, "for": a.key})
        for b in sorted(self.agents.values(), key=lambda b: b.key):
            if b.evading_for is None or b.phase != "hover" or b.goal is not None:
                continue
            other = self.agents.get(b.evading_for)
            if other is None or other.phase == "landed" or self._clear_of_way(other, b.home, self._separation(other, self._state(b))):
                b.goal, b.evading_for, b.phase, b.needs_plan = b.home, None, "fly", True

    def _is_settled(self, b: Agent, for_agent: Agent | None = None) -> bool:
        """Standing still with nothing to do until others come (it may already be stepping
        aside); never while lifting or dropping a payload, and while its group is ready to
        lift only for a drone of a group that comes before it in the plan's order (two
        groups lifting at almost the same place cannot both be in formation at once)."""
        busy = {k for _, _, f in self.holds for k in f.drones}
        busy |= {k for i, f in self.pending_carry.items() if not self._comes_first(for_agent, i) for k in f.drones}
        return b.phase == "hover" and b.flight is None and b.layer == 0 and not busy & set(b.drones)

    def _comes_first(self, a: Agent | None, mission: int) -> bool:
        """Whether `a` is a drone bound for a mission before `mission` in the plan's order."""
        if a is None or len(a.drones) != 1 or self.bound_for[a.drones[0]] is None:
            return False
        return self.position_in_order[self.bound_for[a.drones[0]]] < self.position_in_order[mission]

    def _free_spot(self, b: Agent, spot: Point, away: Point, reach: float) -> Point | None:
        x0, y0, x1, y1 = self.bounds
        others = [o for o in self._known(b) if self._same_layer(o.altitude, self.cfg.altitude_m)]
        for turn in (0, 1, -1, 2, -2, 3, -3, 4):
            c, s_ = math.cos(turn * math.pi / 4), math.sin(turn * math.pi / 4)
            ux, uy = away[0] * c - away[1] * s_, away[0] * s_ + away[1] * c
            q = (spot[0] + ux * reach, spot[1] + uy * reach)
            if x0 <= q[0] <= x1 and y0 <= q[1] <= y1 and all(
                    math.dist(q, o.position) >= self._separation(b, o) for o in others):
                return q
        return None

    def _is_stranded(self, b: Agent) -> bool:
        """Hovering on its way because its goal is taken (a plan found no way in)."""
        return b.phase == "fly" and b.blocked and b.layer == 0 and b.held_since is None

    def _settled_near(self, a: Agent, spot: Point) -> list[Agent]:
        return [b for b in sorted(self.agents.values(), key=lambda b: b.key)
                if b is not a and self._is_settled(b, a) and math.dist(b.centre, spot) < self._separation(a, self._state(b))]

    def _nearest_on_path(self, a: Agent, q: Point) -> Point:
        best, pos = a.centre, a.centre
        for wp in a.path:
            (px, py), (dx, dy) = pos, (wp[0] - pos[0], wp[1] - pos[1])
            l2 = dx * dx + dy * dy
            t = 0.0 if l2 == 0 else max(0.0, min(1.0, ((q[0] - px) * dx + (q[1] - py) * dy) / l2))
            c = (px + t * dx, py + t * dy)
            if math.dist(c, q) < math.dist(best, q):
                best = c
            pos = wp
        return best

    def _clear_of_way(self, a: Agent, q: Point, need: float) -> bool:
        """`a` and what is left of its path stay at least `need` from `q`."""
        return math.dist(a.centre, q) >= need and math.dist(self._nearest_on_path(a, q), q) >= need

    def _along(self, a: Agent, distance: float) -> Point:
        pos = a.centre
        for wp in a.path:
            d = math.dist(pos, wp)
            if d >= distance:
                t = distance / d if d > 0 else 0.0
                return (pos[0] + (wp[0] - pos[0]) * t, pos[1] + (wp[1] - pos[1]) * t)
            distance -= d
            pos = wp
        return pos

    def _consume(self, a: Agent, distance: float) -> Point:
        """Where the agent gets by flying `distance` along its path; drops the waypoints it passes."""
        pos = a.centre
        while a.path:
            wp = a.path[0]
            d = math.dist(pos, wp)
            if d > distance:
                t = distance / d
                return (pos[0] + (wp[0] - pos[0]) * t, pos[1] + (wp[1] - pos[1]) * t)
            distance -= d
            pos = a.segment_start = a.path.pop(0)
        return pos

    def _off_path(self, a: Agent) -> float:
        """Distance from the agent to the segment it is flying (a push in a collision shows here)."""
        if a.segment_start is None or not a.path:
            return 0.0
        (ax, ay), (bx, by), (qx, qy) = a.segment_start, a.path[0], a.centre
        dx, dy = bx - ax, by - ay
        l2 = dx * dx + dy * dy
        t = 0.0 if l2 == 0 else max(0.0, min(1.0, ((qx - ax) * dx + (qy - ay) * dy) / l2))
        return math.hypot(qx - ax - t * dx, qy - ay - t * dy)

    def _planner(self, key: str) -> GroupPlanner:
        if key not in self.planners:
            self.planners[key] = GroupPlanner(key, self.bounds, self.cfg.plan_budget_s,
                                              speed=self.p.speed if self.cfg.plan_in_time else None)
        return self.planners[key]

    def _plan_pending(self) -> None:
        todo = sorted((a for a in self.agents.values() if a.needs_plan and a.phase in ("fly", "takeoff")),
                      key=lambda a: a.key)
        if not todo:
            return
        # Agents standing at their goal (waiting at a pickup, holding, or done) block goals;
        # agents that are only passing, yielding or themselves blocked do not.
        settled = frozenset(a.key for a in self.agents.values() if a.phase == "hover" and a.flight is None)
        futures = []
        for a in todo:
            clearance = a.radius + self.cfg.margin_m
            shadows = []
            z = self.cfg.altitude_m if a.layer == 0 else self.z[a.drones[0]]  # also while taking off or landing
            for o in self._known(a):
                if not self._same_layer(o.altitude, z):
                    # Another layer is no obstacle, except a drone standing on our goal below:
                    # we must come down there.
                    if not (o.key in settled and a.goal is not None
                            and math.dist(o.position, a.goal) < self._separation(a, o)):
                        continue
                sh = shadow(o, self.cfg.horizon_s)
                # keep `separation` between centres: shadow radius + clearance
                shadows.append(replace(sh, radius=self._separation(a, o) - clearance))
            # Each plan runs on its group's own thread, one after another in a fixed order, so
            # OMPL draws its random numbers in the same order every run.
            job = self._planner(a.key).submit(a.centre, a.goal, shadows, clearance, settled, quick=a.shortcut)
            job.result()
            futures.append((a, job.result))
        for a, fut in futures:
            r = fut()
            self.plans += 1
            self.ompl_plans += r.used_ompl
            self.planning_time += r.planning_time_s
            if a.shortcut:
                a.shortcut = a.needs_plan = False
                if r.path is None or path_length(r.path) > self._path_left(a) - 0.01:
                    continue  # no shorter way: keep the path
            if a.path or a.blocked:
                self.replans += 1
                self.events.append({"t": round(self.clock, 3), "kind": "replan", "agent": a.key})
            a.needs_plan = False
            if r.path is None and a.resume is not None:
                # The place it meant to step aside to is taken: head for its real goal instead.
                a.goal, a.resume, a.needs_plan = a.resume, None, True
            elif r.path is None:
                if not a.blocked:
                    a.blocked_since = self.clock
                a.blocked, a.path = True, []
            else:
                a.blocked, a.blocked_since, a.path, a.segment_start = False, None, list(r.path[1:]), a.centre
                self.paths.append({"t": round(self.clock, 3), "agent": a.key,
                                   "points": [[round(x, 3), round(y, 3)] for x, y in r.path]})

    def _required(self, a: Agent, o: GroupState) -> float:
        """Centre distance that keeps every member of `a` and `o` the safety distance apart."""
        r = crazyflie.RADIUS_M
        return (a.radius - r) + (o.radius - r) + self.cfg.safety_m

    def _altitude_hold(self, a: Agent) -> float:
        """The height step that brings a lone drone at the flight altitude back to it when
        anything left it a little off (a climb or descent cut short, a nudge in the physics)."""
        if len(a.drones) > 1 or a.layer != 0:
            return 0.0
        v_dt = self.p.speed * self.cfg.dt
        return max(-v_dt, min(v_dt, self.cfg.altitude_m - self.z[a.drones[0]]))

    def _passing_altitude(self, a: Agent) -> float:
        if a.passing is None:
            taken = {b.passing for b in self.agents.values() if b is not a}
            a.passing = next(j for j in itertools.count() if j not in taken)
        cfg = self.cfg
        return cfg.altitude_m + cfg.passing_layer_m + cfg.layer_gap_m * a.passing

    def _same_layer(self, z: float, other_z: float) -> bool:
        """Whether two heights are in one layer (plans and look-ahead ignore other layers; the
        safety layer does not)."""
        return abs(z - other_z) < min(self.cfg.layer_gap_m, self.cfg.passing_layer_m) / 2

    def _airborne_others(self, a: Agent) -> list[GroupState]:
        return [o for o in self._known(a) if self.agents.get(o.key) is None or self.agents[o.key].phase != "landed"]

    def _safe(self, a: Agent, target: Point, others: list[GroupState], dz: float = 0.0) -> str | None:
        """None if stepping to `target` is safe, else the key of the agent in the way. Drone by
        drone: each member of `a` against each member of another agent, the latter where its
        last message, carried forward at its velocity, puts it now and after this step; the
        buffer covers its turning or stopping meanwhile. Moving the closest pair apart is
        always allowed."""
        need = self.cfg.safety_m + self._buffer()
        dt = self.cfg.dt
        mine_now = [(a.centre[0] + ox, a.centre[1] + oy) for ox, oy in a.offsets]
        mine_next = [(target[0] + ox, target[1] + oy) for ox, oy in a.offsets]
        z = self.z[a.drones[0]]
        for o in others:
            age = max(0.0, self.clock - o.stamp)
            (vx, vy), theirs = o.velocity, (o.members or (o.position,))
            h_now, h_next = z - o.altitude, z + dz - o.altitude
            now = min(math.sqrt((p[0] - q[0] - vx * age) ** 2 + (p[1] - q[1] - vy * age) ** 2 + h_now ** 2)
                      for p in mine_now for q in theirs)
            if now > need + 2 * self.p.speed * dt + abs(dz) + 1e-9:
                continue  # too far to matter this step
            after = min(math.sqrt((p[0] - q[0] - vx * (age + dt)) ** 2 + (p[1] - q[1] - vy * (age + dt)) ** 2
                                  + h_next ** 2) for p in mine_next for q in theirs)
            if after < need and after < now + 1e-4:
                # Inside the required distance a step must take it clearly away: one that only
                # keeps the distance (two drones flying side by side) lets errors in what the
                # other was heard to do add up.
                return o.key
        return None

    def _move(self) -> None:
        cfg, v = self.cfg, self.p.speed
        for a in sorted(self.agents.values(), key=lambda a: a.key):
            vx = vy = vz = 0.0
            if a.phase == "takeoff":
                # Climbs at 45 degrees along its planned path (straight up until it has one),
                # at the speed limit overall.
                k = a.drones[0]
                if cfg.altitude_m - self.z[k] < 1e-3:
                    # Up (the altitude hold trims the rest): a last sliver of climb beside a
                    # drone level with it takes them no further apart, so it might never be allowed.
                    a.phase, a.needs_plan = "fly", not a.path and not a.blocked
                else:
                    along = v * cfg.dt * math.sqrt(0.5) if a.path and not a.blocked else 0.0
                    up = math.sqrt(max(0.0, (v * cfg.dt) ** 2 - along * along))
                    dz = min(up, cfg.altitude_m - self.z[k])
                    target = self._along(a, along)
                    others = self._airborne_others(a)
                    if along and self._safe(a, target, others, dz) is not None:
                        # Straight up instead (never closer to anyone level with it).
                        along, dz, target = 0.0, min(v * cfg.dt, cfg.altitude_m - self.z[k]), a.centre
                    if self._safe(a, target, others, dz) is None:
                        if along:
                            self._consume(a, along)
                        vx, vy, vz = (target[0] - a.centre[0]) / cfg.dt, (target[1] - a.centre[1]) / cfg.dt, dz / cfg.dt
                        if self.z[k] + dz >= cfg.altitude_m - 1e-9:
                            a.phase, a.needs_plan = "fly", not a.path and not a.blocked
            elif a.phase == "land":
                k = a.drones[0]
                vz = -min(v, (self.z[k] - crazyflie.RADIUS_M) / cfg.dt)
                if self.z[k] + vz * cfg.dt <= crazyflie.RADIUS_M + 1e-9:
                    a.phase = "landed"
                    self.bus.leave(a.key)
                    self.events.append({"t": round(self.clock + cfg.dt, 3), "kind": "landed", "drone": k})
            elif a.phase in ("climb", "descend"):
                k = a.drones[0]
                up = a.phase == "climb"
                level = self._passing_altitude(a) if up else cfg.altitude_m
                dz = max(-v * cfg.dt, min(v * cfg.dt, level - self.z[k]))
                blocker = self._safe(a, a.centre, self._airborne_others(a), dz)
                if blocker is None:
                    vz = dz / cfg.dt
                    a.held_since = a.held_by = None
                    if abs(self.z[k] + dz - level) < 1e-9:
                        a.phase, a.layer = "fly", 1 if up else 0
                        if not up:
                            a.passing = None
                        a.needs_plan = up  # a descent ends at the goal: `_arrivals` takes over
                else:
                    if a.held_since is None:
                        a.held_since = self.clock
                    a.held_by = blocker
                    if self.clock - a.held_since >= cfg.yield_limit_s:
                        if up:
                            # cannot climb here: back down to the flight altitude, then re-plan
                            a.phase = "descend"
                            a.held_since = None
                        elif a.resume is not None:
                            # cannot come down at the place it stepped aside to: back up, go on
                            # above the crowd to its real goal and come down there
                            a.phase, a.goal, a.resume, a.path = "climb", a.resume, None, []
                            a.held_since = None
                        elif blocker in self.agents:
                            # cannot come down onto its goal: back up, shift away from what is
                            # below, come down there, and fly the last bit at the flight altitude
                            b = self.agents[blocker]
                            dx, dy = a.centre[0] - b.centre[0], a.centre[1] - b.centre[1]
                            d = math.hypot(dx, dy) or 1.0
                            shift = self._required(a, self._state(b)) + 2 * self._buffer()
                            q = (a.centre[0] + dx / d * shift, a.centre[1] + dy / d * shift)
                            if a.layer == 1:
                                a.phase, a.resume, a.goal, a.path = "climb", a.goal, q, []
                            else:
                                # Caught between layers (its climb was cut short): shift at
                                # this height, where climbing back may be as blocked as before.
                                a.phase, a.layer, a.resume, a.goal, a.path = "fly", 1, a.goal, q, []
                                a.needs_plan = True
                            a.held_since = None
            elif a.phase == "fly" and a.path and not a.blocked:
                step, dz = v * cfg.dt, self._altitude_hold(a)
                if a.flight is not None and a.flight.kind == "return" and a.layer == 0:
                    # The last stretch home glides down at 45 degrees to land on the depot.
                    k = a.drones[0]
                    left = self._path_left(a)
                    height = self.z[k] - crazyflie.RADIUS_M
                    if 0 < left <= height + 1e-9:
                        fall = math.hypot(left, height)
                        step, dz = left * min(1.0, v * cfg.dt / fall), -height * min(1.0, v * cfg.dt / fall)
                target = self._along(a, step)
                blocker = self._safe(a, target, self._airborne_others(a), dz)
                if blocker is None:
                    self._consume(a, step)
                    vx, vy, vz = (target[0] - a.centre[0]) / cfg.dt, (target[1] - a.centre[1]) / cfg.dt, dz / cfg.dt
                    a.held_since = a.held_by = a.stuck_since = None
                    if a.layer == 1 and not a.path and a.goal is not None:
                        a.phase = "descend"
                else:
                    if a.held_since is None:
                        a.held_since = self.clock
                        self.events.append({"t": round(self.clock, 3), "kind": "hold", "agent": a.key, "by": blocker})
                    if a.stuck_since is None:
                        a.stuck_since = self.clock
                    a.held_by = blocker
            if a.phase == "hover":
                vz = self._altitude_hold(a) / cfg.dt
            a.velocity = (vx, vy)
            for k in a.drones:
                self.world.command(k, (vx, vy, vz))

    def _measure(self) -> bool:
        """Reads the world; returns whether any drone moved."""
        n = len(self.last_xyz)
        xyz = [self.world.position(k) for k in range(n)]
        moved = False
        for k in range(n):
            step = math.dist(xyz[k], self.last_xyz[k])
            self.flown[k] += step
            moved = moved or step > 1e-6
            self.z[k] = xyz[k][2]
        self.last_xyz = xyz
        for a in self.agents.values():
            xs = [xyz[k] for k in a.drones]
            cx = sum(p[0] - o[0] for p, o in zip(xs, a.offsets)) / len(xs)
            cy = sum(p[1] - o[1] for p, o in zip(xs, a.offsets)) / len(xs)
            a.centre = (cx, cy)
            if a.key.startswith("m"):
                self.world.place_payload(int(a.key[1:]), (cx, cy, xs[0][2] - 0.08))
        airborne = [k for k in range(n) if self.z[k] > crazyflie.RADIUS_M + 0.02]
        for ai, k in enumerate(airborne):
            for l in airborne[ai + 1:]:
                if self.member_of[k] is not None and self.member_of[k] == self.member_of[l]:
                    continue
                d = math.dist(xyz[k], xyz[l])
                self.min_separation = min(self.min_separation, d)
                pair = (k, l)
                if d < self.cfg.safety_m:
                    if pair not in self.colliding:
                        self.colliding.add(pair)
                        self.collisions += 1
                        self.events.append({"t": round(self.clock, 3), "kind": "collision", "drones": [k, l],
                                            "distance_m": round(d, 4)})
                else:
                    self.colliding.discard(pair)
        return moved

    def _arrivals(self) -> list[int]:
        done = []
        for a in sorted(self.agents.values(), key=lambda a: a.key):
            if a.phase == "fly" and a.layer == 0 and not a.path and not a.needs_plan and not a.blocked \
                    and a.goal is not None and math.dist(a.centre, a.goal) < 1e-5:
                if a.resume is not None:  # stepped aside: now on to the real goal
                    a.goal, a.resume, a.needs_plan = a.resume, None, True
                    continue
                if a.flight is not None:
                    done.append(a.flight.id)
                elif a.evading_for is None:
                    a.home = None  # back from making way
                a.phase, a.flight, a.goal = "hover", None, None
        return done

    def settle(self) -> None:
        """After the last flight: let every drone that is still landing touch down."""
        while any(a.phase == "land" for a in self.agents.values()):
            self._tick()

    def final_frame(self) -> None:
        """Logs the last state (the regular frames may stop just short of it)."""
        if not self.frames or self.frames[-1]["t"] < round(self.clock, 3):
            self._log_frame()

    def _log_frame(self) -> None:
        self.frames.append({
            "t": round(self.clock, 3),
            "positions": [[round(c, 4) for c in p] for p in self.last_xyz],
            "groups": [int(key[1:]) if key and key.startswith("m") else None for key in self.member_of],
        })

