"""Detours at the cruise altitude, from OMPL, for legs the straight way would delay.

The straight way always works in the end (`safety`), but a drone may have to wait long for
others to pass. OMPL plans in space only, so it is asked for a way in the plane around where
the drones that are in the way will be while the leg is flown (their positions at the cruise
altitude over that time, sampled); `safe_intervals` then times that way around their real
trajectories, and the leg keeps whichever arrives first. RRT-Connect and OMPL's path
simplifier, bounded by a number of state checks rather than by time, and OMPL's generator
seeded for each run, so a run is reproducible.
"""

from __future__ import annotations

import atexit
import os
import sys
from collections.abc import Sequence

import numpy as np

from .trajectory import Trajectory

Point2 = tuple[float, float]

#: State checks one detour may spend (planning and simplifying).
CHECKS = 3000
#: Sampling step (s) of the others' positions while the leg is flown.
SAMPLE_S = 0.1
#: How far (m) beyond the straight way's box the planner may go.
ROOM_M = 1.0

_ompl = None


def _silence_exit_noise() -> None:
    # nanobind reports OMPL's Python wrappers still alive at interpreter exit: harmless noise.
    sys.stderr.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)


def _load():
    global _ompl
    if _ompl is None:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        ou.setLogLevel(ou.LogLevel.LOG_NONE)
        atexit.register(_silence_exit_noise)
        _ompl = (ob, og, ou)
    return _ompl


def seed(value: int) -> None:
    """Seeds OMPL's process-wide generator: planners made afterwards draw from it in order."""
    _, _, ou = _load()
    ou.RNG.setSeed(int(value) % (2**31 - 1) + 1)


def blockers(obstacles: Sequence[tuple[Trajectory, float]], t0: float, t1: float, low_z: float) -> np.ndarray:
    """Where the obstacles are at or above `low_z` between t0 and t1, every `SAMPLE_S` (x, y)."""
    times = np.arange(t0, t1 + SAMPLE_S, SAMPLE_S)
    out = []
    for tr, _ in obstacles:
        ts, ps = tr.arrays()
        xyz = np.stack([np.interp(times, ts, ps[:, d]) for d in range(3)], axis=1)
        out.append(xyz[xyz[:, 2] >= low_z][:, :2])
    return np.concatenate(out) if out else np.zeros((0, 2))


def detour(start: Point2, goal: Point2, around: np.ndarray, clearance: float) -> list[Point2] | None:
    """A way in the plane from `start` to `goal` keeping `clearance` from every point of
    `around` (except near both ends, which the caller times exactly), or None."""
    ob, og, _ = _load()
    keep = around[(np.hypot(*(around - np.asarray(start)).T) > clearance)
                  & (np.hypot(*(around - np.asarray(goal)).T) > clearance)] if len(around) else around
    if not len(keep):
        return None
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for d in range(2):
        lo, hi = min(start[d], goal[d]) - ROOM_M, max(start[d], goal[d]) + ROOM_M
        bounds.setLow(d, lo)
        bounds.setHigh(d, hi)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    c2 = clearance * clearance
    checks = [0]

    def valid(state) -> bool:
        checks[0] += 1
        d = keep - (state[0], state[1])
        return bool(((d * d).sum(axis=1) >= c2).all())

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.02 / max(space.getMaximumExtent(), 1e-9))
    s, g = space.allocState(), space.allocState()
    s[0], s[1] = start
    g[0], g[1] = goal
    ss.setStartAndGoalStates(s, g)
    ss.setPlanner(og.RRTConnect(si))
    if not ss.solve(ob.PlannerTerminationCondition(lambda: checks[0] >= CHECKS)) or not ss.haveExactSolutionPath():
        return None
    limit = checks[0] + CHECKS // 2
    ss.simplifySolution(ob.PlannerTerminationCondition(lambda: checks[0] >= limit))
    path = ss.getSolutionPath()
    points = [(path.getState(j)[0], path.getState(j)[1]) for j in range(path.getStateCount())]
    points[0], points[-1] = start, goal
    return points
