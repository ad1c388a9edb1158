"""One group's planner: OMPL's Informed RRT* in the plane (R^2) at the flight altitude, run on the group's
own thread. The straight line is tried first (most legs are free), then a detour around the one
or two groups in the way, then OMPL with a fixed planning-time budget and its path simplifier.
Given the group's speed, the straight line and the detours are checked in time against where
the others fly (they may pass behind a group that moves on); OMPL, which plans in space only,
keeps clear of the whole swept shadows."""

from __future__ import annotations

import atexit
import math
import os
import sys
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, replace

from .geometry import Shadow, clear_of, path_clear_in_time, segment_clear_of

Point = tuple[float, float]


def _silence_exit_noise() -> None:
    # nanobind reports OMPL's "leaked" Python wrappers at interpreter exit; they are harmless
    # noise, so stderr goes to /dev/null once everything else has been said.
    sys.stderr.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)


_ompl = None


def _load_ompl():
    global _ompl
    if _ompl is None:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        ou.setLogLevel(ou.LogLevel.LOG_NONE)
        atexit.register(_silence_exit_noise)
        _ompl = (ob, og, ou)
    return _ompl


def seed_ompl(seed: int) -> None:
    """Seeds OMPL's process-wide generator of random seeds. OMPL warns (silenced here) when
    that happens after its first use, but every planner made afterwards draws from the new seed,
    so runs that plan in the same order plan the same paths."""
    _, _, ou = _load_ompl()
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)


@dataclass(frozen=True)
class PlanResult:
    path: list[Point] | None
    """Waypoints from start to goal, or None if no path was found in time."""
    planning_time_s: float
    used_ompl: bool


class GroupPlanner:
    """Plans for one group; `submit` runs `plan` on the group's thread."""

    def __init__(self, key: str, bounds: tuple[float, float, float, float], time_budget_s: float = 0.05,
                 resolution_m: float = 0.02, check_budget: int = 20000, speed: float | None = None) -> None:
        self.key = key
        self.speed = speed
        """The group's speed: straight lines and detours are then checked in time (see module)."""
        self.bounds = bounds
        self.time_budget_s = time_budget_s
        self.check_budget = check_budget
        """OMPL stops after this many state checks (reproducible), or after 4 x the time budget."""
        self.resolution_m = resolution_m
        self._thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix=f"planner-{key}")

    def submit(self, start: Point, goal: Point, shadows: list[Shadow], radius: float,
               settled: frozenset[str] | None = None, quick: bool = False) -> Future:
        return self._thread.submit(self.plan, start, goal, shadows, radius, settled, quick)

    def close(self) -> None:
        self._thread.shutdown(wait=True)

    def plan(self, start: Point, goal: Point, shadows: list[Shadow], radius: float,
             settled: frozenset[str] | None = None, quick: bool = False) -> PlanResult:
        """A path from `start` to `goal` keeping `radius` clear of every shadow. Only groups in
        `settled` (standing at their own goal; default: all) can block the goal: the others are
        passing and will have moved on. `quick`: only the straight line and the detours (to
        look for a shortcut while a path is still good)."""
        clock = time.perf_counter()
        kept, timed = [], []
        for sh in shadows:
            # A shadow that covers the start shrinks to the group's present circle (keep out of
            # where it is, not where it is heading), in time too; a circle that still covers the
            # start shrinks to just below it, so the plan may move away but never closer.
            if sh.distance(start) < radius:
                sh = sh.present()
                gap = sh.distance(start)
                if gap < radius:
                    sh = replace(sh, radius=sh.radius - (radius - gap) - 1e-9)
            timed_sh = sh
            # Near the goal only where a group is now counts, and only if it stays there.
            if sh.distance(goal) < radius:
                sh = sh.present()
                if sh.distance(goal) < radius:
                    if settled is None or sh.key in settled:
                        return PlanResult(None, time.perf_counter() - clock, False)
                    continue
            kept.append(sh)
            timed.append(timed_sh)
        shadows = kept

        def clear(path: list[Point]) -> bool:
            if self.speed is None:
                return all(segment_clear_of(p, q, shadows, radius, self.resolution_m) for p, q in zip(path, path[1:]))
            return path_clear_in_time(path, timed, radius, self.speed, self.resolution_m)

        if clear([start, goal]):
            return PlanResult([start, goal], time.perf_counter() - clock, False)
        path = self._detour(start, goal, shadows, radius, clear)
        if path is not None:
            return PlanResult(path, time.perf_counter() - clock, False)
        if quick:
            return PlanResult(None, time.perf_counter() - clock, False)
        path = self._ompl(start, goal, shadows, radius)
        return PlanResult(path, time.perf_counter() - clock, True)

    def _detour(self, start: Point, goal: Point, shadows: list[Shadow], radius: float,
                clear: Callable[[list[Point]], bool]) -> list[Point] | None:
        """The shortest start -> via -> goal path with one via point just outside an obstacle
        that blocks the straight line: most conflicts are one group in the way, and this finds
        the way around it in a fraction of OMPL's time."""
        blocking = [sh for sh in shadows if not segment_clear_of(start, goal, [sh], radius, self.resolution_m)]
        if len(blocking) > 2:
            return None
        vias = []
        for sh in blocking:
            r = sh.radius + radius + 2 * self.resolution_m
            for end in {sh.a, sh.b}:
                for j in range(12):
                    angle = 2 * math.pi * j / 12
                    vias.append((end[0] + r * math.cos(angle), end[1] + r * math.sin(angle)))
        vias.sort(key=lambda q: math.dist(start, q) + math.dist(q, goal))
        for q in vias[:24]:
            x0, y0, x1, y1 = self.bounds
            if not (x0 <= q[0] <= x1 and y0 <= q[1] <= y1):
                continue
            if clear([start, q, goal]):
                return [start, q, goal]
        return None

    def _ompl(self, start: Point, goal: Point, shadows: list[Shadow], radius: float) -> list[Point] | None:
        ob, og, _ = _load_ompl()
        x0, y0, x1, y1 = self.bounds
        # The plane itself: a heading would serve nothing (the drones are holonomic) and SE(2)'s
        # distance would mix random headings into the path cost.
        space = ob.RealVectorStateSpace(2)
        b = ob.RealVectorBounds(2)
        b.setLow(0, x0)
        b.setLow(1, y0)
        b.setHigh(0, x1)
        b.setHigh(1, y1)
        space.setBounds(b)
        ss = og.SimpleSetup(space)

        checks = [0]

        def valid(state) -> bool:
            checks[0] += 1
            return clear_of((state[0], state[1]), shadows, radius)

        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(self.resolution_m / max(space.getMaximumExtent(), 1e-9))
        s, g = space.allocState(), space.allocState()
        for st, (x, y) in ((s, start), (g, goal)):
            st[0], st[1] = x, y
        ss.setStartAndGoalStates(s, g)
        planner = og.InformedRRTstar(si)
        planner.setRange(0.5)  # short extensions: fewer Python validity checks per motion
        ss.setPlanner(planner)
        deadline = time.perf_counter() + 4 * self.time_budget_s
        stop = ob.PlannerTerminationCondition(
            lambda: checks[0] >= self.check_budget or time.perf_counter() > deadline)
        solved = ss.solve(stop)
        if not solved or not ss.haveExactSolutionPath():
            return None
        limit = checks[0] + self.check_budget // 4
        ss.simplifySolution(ob.PlannerTerminationCondition(
            lambda: checks[0] >= limit or time.perf_counter() > deadline + self.time_budget_s))
        path = ss.getSolutionPath()
        points = [(path.getState(j)[0], path.getState(j)[1]) for j in range(path.getStateCount())]
        points[0], points[-1] = start, goal
        return points


def path_length(points: list[Point]) -> float:
    return sum(math.dist(a, b) for a, b in zip(points, points[1:]))
