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
import time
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
#: Wall-clock guard of one detour (s).
WALL_CAP_S = 1.0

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


#: Cell of the occupancy grid OMPL's states are checked against (the discs are grown by one
#: cell, so the grid never calls a state free that is not).
CELL_M = 0.025


def _occupancy(points: np.ndarray, clearance: float, low: list[float], high: list[float]):
    """A boolean grid over [low, high]: True where a cell's centre may be within `clearance`
    of one of `points`."""
    x0, y0 = low
    nx, ny = int((high[0] - x0) / CELL_M) + 1, int((high[1] - y0) / CELL_M) + 1
    grid = np.zeros((nx, ny), dtype=bool)
    k = int(np.ceil(clearance / CELL_M)) + 1
    di, dj = np.mgrid[-k:k + 1, -k:k + 1]
    disc = (np.hypot(di, dj) * CELL_M) <= clearance + CELL_M
    for x, y in points:
        ci, cj = int((x - x0) / CELL_M), int((y - y0) / CELL_M)
        a0, b0, a1, b1 = max(ci - k, 0), max(cj - k, 0), min(ci + k + 1, nx), min(cj + k + 1, ny)
        if a0 < a1 and b0 < b1:
            grid[a0:a1, b0:b1] |= disc[a0 - ci + k:a1 - ci + k, b0 - cj + k:b1 - cj + k]
    return grid, x0, y0


def detour(start: Point2, goal: Point2, around: np.ndarray, clearance: float) -> list[Point2] | None:
    """A way in the plane from `start` to `goal` keeping `clearance` from every point of
    `around` (except near both ends, which the caller times exactly), or None."""
    ob, og, _ = _load()
    near = clearance + 3 * CELL_M  # the grid grows discs by a cell: keep both ends free in it
    keep = around[(np.hypot(*(around - np.asarray(start)).T) > near)
                  & (np.hypot(*(around - np.asarray(goal)).T) > near)] if len(around) else around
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
    blocked, x0, y0 = _occupancy(keep, clearance, [bounds.low[d] for d in range(2)],
                                 [bounds.high[d] for d in range(2)])
    nx, ny = blocked.shape
    checks = [0]

    def valid(state) -> bool:
        checks[0] += 1
        i, j = int((state[0] - x0) / CELL_M), int((state[1] - y0) / CELL_M)
        return not (0 <= i < nx and 0 <= j < ny and blocked[i, j])

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.02 / max(space.getMaximumExtent(), 1e-9))
    s, g = space.allocState(), space.allocState()
    s[0], s[1] = start
    g[0], g[1] = goal
    ss.setStartAndGoalStates(s, g)
    ss.setPlanner(og.RRTConnect(si))
    # Bounded by state checks (reproducible); the wall-clock cap only guards against a planner
    # that stops checking states (it never has been reached in the benchmarks).
    cap = time.perf_counter() + WALL_CAP_S
    if not ss.solve(ob.PlannerTerminationCondition(lambda: checks[0] >= CHECKS or time.perf_counter() > cap)) \
            or not ss.haveExactSolutionPath():
        return None
    limit = checks[0] + CHECKS // 2
    ss.simplifySolution(ob.PlannerTerminationCondition(lambda: checks[0] >= limit or time.perf_counter() > cap))
    path = ss.getSolutionPath()
    points = [(path.getState(j)[0], path.getState(j)[1]) for j in range(path.getStateCount())]
    points[0], points[-1] = start, goal
    return points
