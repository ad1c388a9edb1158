"""One drone's agent: it knows the shared plan, its own position and what reaches it over the
bus, nothing else (it holds no reference to other agents or to the world).

Legs are planned one at a time in the priority order of `legs` (the plan's own order). When
every leg before the next one is known and the next one is this agent's to plan (its approach or
return, or the carry of a group it leads), it plans it against its view (`leg_planner`) and
publishes the plan after `plan_budget_s` of simulated time, the time planning is allowed to take;
the plan takes effect `commit_s` later (`protocol`). Then it flies its own trajectory: each
control step it asks for the point its trajectory reaches one step later.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

from ..model import Problem, Solution
from . import leg_planner as lp
from .legs import APPROACH, CARRY, Leg
from .protocol import Message, PlanMessage, Progress
from .safety import Airspace
from .trajectory import Point


#: How often an agent says how far it has got even when nothing changed (a lost one is repeated).
HEARTBEAT_S = 0.5


@dataclass(frozen=True)
class AgentConfig:
    plan_budget_s: float = 0.02
    commit_s: float = 0.1
    resend_s: float = 0.025
    interaction: bool = True


class Agent:
    def __init__(self, drone: int, problem: Problem, solution: Solution, legs: list[Leg], airspace: Airspace,
                 config: AgentConfig = AgentConfig()) -> None:
        self.drone = drone
        self._p, self._s, self._legs, self._air, self._cfg = problem, solution, legs, airspace, config
        self.view = lp.View.start(problem, airspace)
        self.known = 0
        self._received: dict[int, lp.Plan] = {}
        self._mine: dict[int, lp.Plan] = {}
        self._peers = {k: 0 for k in range(problem.num_drones) if k != drone}
        self._pending: tuple[lp.Plan, float] | None = None
        self._events: list[tuple[float, str, int | None, tuple[int, ...]]] = []
        self._next_resend = 0.0
        self._said = -1
        self._next_heartbeat = 0.0
        self._last_leg = max((i for i, leg in enumerate(legs) if drone in leg.drones), default=-1)
        self._ways: list[tuple[float, float, tuple[float, float]]] = []
        """(from, until, goal): this drone's legs as flown, for the jam monitor."""
        self.failure: str | None = None
        self.late = 0
        """Plans that reached this agent after they took effect for its own drone."""
        self.plans = 0
        self.fallbacks = 0
        self.compute_s = 0.0
        """Wall time spent planning (the simulation charges `plan_budget_s` per plan instead)."""
        self.compute_max_s = 0.0
        self.tracking_sum_m = 0.0
        self.tracking_samples = 0
        self.tracking_max_m = 0.0
        """Distance of its drone from its setpoint (`observe`), while the setpoint is off the ground."""

    # -- the bus ---------------------------------------------------------------------------

    def receive(self, t: float, message: Message) -> None:
        if isinstance(message, Progress):
            self._peers[message.sender] = max(self._peers[message.sender], message.known)
        elif message.plan.index >= self.known:
            self._received.setdefault(message.plan.index, message.plan)
        self._apply_received(t)

    def _apply_received(self, t: float) -> None:
        while self.known in self._received:
            plan = self._received.pop(self.known)
            if any(k == self.drone and tr.start < t - 1e-9 for k, tr in plan.moves):
                self.late += 1
            self._apply(plan)

    def _apply(self, plan: lp.Plan) -> None:
        plan.apply(self.view)
        leg = self._legs[self.known]
        self.known += 1
        # A carry's trajectory first holds the pickup's service: not a flight, so not a jam
        # (measured as one, every long service time was). Waits for traffic after it count.
        service = self._p.pickup_time if leg.kind == CARRY else 0.0
        for k, tr in plan.moves:
            if k == self.drone:
                until = plan.arrival[2] if plan.arrival is not None else tr.end  # an approach ends on arrival
                start = min(tr.start + service, until)
                self._ways.append((start, until, (tr.points[-1][0], tr.points[-1][1])))

    # -- each control step -------------------------------------------------------------------

    def step(self, t: float) -> tuple[list[Message], list[tuple[float, str, int | None, tuple[int, ...]]]]:
        """Plans and publishes what is due at `t`; returns (messages to send, events that happened)."""
        out: list[Message] = []
        self._apply_received(t)
        if self._pending is not None and t >= self._pending[1] - 1e-12:
            plan = self._pending[0]
            self._pending = None
            self._mine[plan.index] = plan
            self._events.extend(plan.events)
            self._apply(plan)
            out.append(PlanMessage(self.drone, plan))
        if self._pending is None and self.failure is None and self.known < len(self._legs) \
                and self._owner(self._legs[self.known]) == self.drone:
            self._plan(t)
        if self.known != self._said or t >= self._next_heartbeat:  # news, or a heartbeat
            self._said, self._next_heartbeat = self.known, t + HEARTBEAT_S
            out.append(Progress(self.drone, self.known))
        if self._mine and t >= self._next_resend:
            self._next_resend = t + self._cfg.resend_s
            behind = min(self._peers.values(), default=self.known)
            out.extend(PlanMessage(self.drone, plan) for i, plan in sorted(self._mine.items()) if i >= behind)
            for i in [i for i in self._mine if i < behind]:
                del self._mine[i]
        due = [e for e in self._events if e[0] <= t + 1e-12]
        self._events = [e for e in self._events if e[0] > t + 1e-12]
        return out, due

    def setpoint(self, t: float) -> Point:
        return self.view.tracks[self.drone].at(t)

    def chord_error(self, t0: float, t1: float) -> float:
        """How far its setpoints on [t0, t1] stray from a straight move between the two ends."""
        return self.view.tracks[self.drone].chord_error(t0, t1)

    def observe(self, t: float, position: Sequence[float]) -> None:
        """Where its drone is at `t` (its state estimate): the tracking error against its own
        setpoint, which the safety argument needs within half the clearance's margin."""
        goal = self.setpoint(t)
        if goal[2] > self._air.ground_m + 0.02:
            error = math.dist(position, goal)
            self.tracking_sum_m += error
            self.tracking_samples += 1
            self.tracking_max_m = max(self.tracking_max_m, error)

    def finished(self, t: float) -> bool:
        """Its last leg is planned and flown (or it never had one)."""
        return self.known > self._last_leg and t >= self.view.tracks[self.drone].end

    def goal(self, t: float) -> tuple[float, float] | None:
        """Where the leg it is on takes it (in the plane), from the moment the leg could start
        (waits for traffic count) to its arrival; None between legs (waiting for its group or
        for its next leg's plan): what the jam monitor measures progress against."""
        while self._ways and self._ways[0][1] <= t:
            self._ways.pop(0)
        if self._ways and self._ways[0][0] <= t:
            return self._ways[0][2]
        return None

    # -- planning ------------------------------------------------------------------------------

    def _owner(self, leg: Leg) -> int:
        return leg.drones[0]  # approaches and returns: the drone; carries: the group's first

    def _plan(self, t: float) -> None:
        leg = self._legs[self.known]
        not_before = t + self._cfg.plan_budget_s + self._cfg.commit_s
        clock = time.perf_counter()
        try:
            if leg.kind == APPROACH:
                plan = lp.plan_approach(self._p, self._s, self.view, self.known, leg.mission, self.drone, not_before,
                                        self._air, self._cfg.interaction)
            elif leg.kind == CARRY:
                plan = lp.plan_carry(self._p, self._s, self.view, self.known, leg.mission, not_before, self._air,
                                     self._cfg.interaction)
            else:
                plan = lp.plan_return(self._p, self.view, self.known, self.drone, not_before, self._air,
                                      self._cfg.interaction)
        except lp.PlanningError as e:
            self.failure = f"leg {self.known} ({leg.kind}, drone {self.drone}): {e}"
            return
        except (ValueError, ArithmeticError) as e:  # a bug: end the run with it named, not a crash
            self.failure = f"leg {self.known} ({leg.kind}, drone {self.drone}): internal error: {e}"
            return
        finally:
            spent = time.perf_counter() - clock
            self.compute_s += spent
            self.compute_max_s = max(self.compute_max_s, spent)
        self.plans += 1
        self.fallbacks += plan.vertical
        self._pending = (plan, t + self._cfg.plan_budget_s)
