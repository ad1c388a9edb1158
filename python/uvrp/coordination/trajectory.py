"""Trajectories in time: where an agent's centre is at every moment, as straight moves between
timed waypoints in the plane, holding still before the first and after the last.

This is what agents publish and plan around (issue 11), so the separation of two of them is
computed exactly: between breakpoints both move at constant velocity, so their distance is the
norm of a linear function of time, and its minimum and the moments it crosses a clearance are
roots of a quadratic.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

Point = tuple[float, float]

#: Times closer than this are one moment (keeps degenerate zero-length pieces out).
TIME_EPS = 1e-9


@dataclass(frozen=True)
class Trajectory:
    """`points[j]` at `times[j]`, straight at constant speed in between; at `points[0]` before
    `times[0]` and at `points[-1]` after `times[-1]` (for ever: an agent that stops holds)."""

    times: tuple[float, ...]
    points: tuple[Point, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", tuple(float(t) for t in self.times))
        object.__setattr__(self, "points", tuple((float(x), float(y)) for x, y in self.points))
        if not self.times or len(self.times) != len(self.points):
            raise ValueError("a trajectory needs as many times as points, at least one")
        if any(not math.isfinite(t) for t in self.times) or any(
                not (math.isfinite(x) and math.isfinite(y)) for x, y in self.points):
            raise ValueError("trajectory times and points must be finite")
        if any(b < a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("trajectory times must not decrease")
        for (t0, t1), (p, q) in zip(zip(self.times, self.times[1:]), zip(self.points, self.points[1:])):
            if t1 - t0 <= TIME_EPS and p != q:
                raise ValueError(f"trajectory jumps from {p} to {q} at t = {t0}: a move needs time")

    @staticmethod
    def hold(point: Point, since: float = 0.0) -> Trajectory:
        """Standing at `point` from `since` on (and, as every trajectory, before)."""
        return Trajectory((since,), (point,))

    @property
    def start(self) -> float:
        return self.times[0]

    @property
    def end(self) -> float:
        """When the last move ends; the agent holds `points[-1]` from then on."""
        return self.times[-1]

    def at(self, t: float) -> Point:
        ts, ps = self.times, self.points
        if t <= ts[0]:
            return ps[0]
        if t >= ts[-1]:
            return ps[-1]
        j = _segment_index(ts, t)
        return _lerp(ps[j], ps[j + 1], (t - ts[j]) / (ts[j + 1] - ts[j]))

    def velocity(self, t: float) -> Point:
        """Velocity just after `t` (zero while holding)."""
        ts, ps = self.times, self.points
        if t < ts[0] or t >= ts[-1]:
            return (0.0, 0.0)
        j = _segment_index(ts, t)
        dt = ts[j + 1] - ts[j]
        if dt <= TIME_EPS:
            return (0.0, 0.0)
        return ((ps[j + 1][0] - ps[j][0]) / dt, (ps[j + 1][1] - ps[j][1]) / dt)

    def breakpoints(self, a: float, b: float) -> list[float]:
        """The waypoint times inside (a, b)."""
        return [t for t in self.times if a < t < b]

    def then(self, times: Sequence[float], points: Sequence[Point]) -> Trajectory:
        """This trajectory up to `times[0]`, then the given moves (a re-plan from there)."""
        t0 = times[0]
        kept_t = [t for t in self.times if t < t0]
        kept_p = [p for t, p in zip(self.times, self.points) if t < t0]
        return Trajectory((*kept_t, *times), (*kept_p, *points))

    def max_speed(self) -> float:
        speeds = [math.dist(p, q) / (t1 - t0) for (t0, t1), (p, q) in
                  zip(zip(self.times, self.times[1:]), zip(self.points, self.points[1:])) if t1 - t0 > TIME_EPS]
        return max(speeds, default=0.0)


def _segment_index(ts: Sequence[float], t: float) -> int:
    """The `j` with `ts[j] <= t < ts[j + 1]` (binary search; `ts[0] < t < ts[-1]`)."""
    lo, hi = 0, len(ts) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo


def _lerp(p: Point, q: Point, f: float) -> Point:
    return (p[0] + (q[0] - p[0]) * f, p[1] + (q[1] - p[1]) * f)


def _pieces(a: Trajectory, b: Trajectory, t0: float, t1: float) -> Iterator[tuple[float, float, Point, Point]]:
    """Intervals of [t0, t1] on which both move at constant velocity: (start, end, relative
    position at start, relative velocity)."""
    cuts = [t0]
    for t in sorted({*a.breakpoints(t0, t1), *b.breakpoints(t0, t1), t1}):
        if t > cuts[-1] + TIME_EPS:
            cuts.append(t)
    cuts[-1] = max(cuts[-1], t1)
    for s, e in zip(cuts, cuts[1:]):
        mid = 0.5 * (s + e)
        pa, pb = a.at(s), b.at(s)
        va, vb = a.velocity(mid), b.velocity(mid)
        yield s, e, (pa[0] - pb[0], pa[1] - pb[1]), (va[0] - vb[0], va[1] - vb[1])
    if t1 - t0 <= TIME_EPS:
        pa, pb = a.at(t0), b.at(t0)
        yield t0, t0, (pa[0] - pb[0], pa[1] - pb[1]), (0.0, 0.0)


def closest_approach(a: Trajectory, b: Trajectory, t0: float, t1: float) -> tuple[float, float]:
    """The smallest distance between `a` and `b` over [t0, t1], and when it occurs (earliest)."""
    best = (math.inf, t0)
    for s, e, (dx, dy), (wx, wy) in _pieces(a, b, t0, t1):
        w2 = wx * wx + wy * wy
        tau = 0.0 if w2 == 0.0 else min(max(-(dx * wx + dy * wy) / w2, 0.0), e - s)
        d = math.hypot(dx + wx * tau, dy + wy * tau)
        if d < best[0]:
            best = (d, s + tau)
    return best


def first_within(a: Trajectory, b: Trajectory, clearance: float, t0: float, t1: float) -> float | None:
    """The first moment in [t0, t1] at which `a` and `b` are closer than `clearance`, if any."""
    c2 = clearance * clearance
    for s, e, (dx, dy), (wx, wy) in _pieces(a, b, t0, t1):
        if dx * dx + dy * dy < c2:
            return s
        # |d + w tau|^2 < c^2  <=>  w2 tau^2 + 2 (d.w) tau + (d2 - c2) < 0: the first root.
        w2 = wx * wx + wy * wy
        if w2 == 0.0:
            continue
        half_b = dx * wx + dy * wy
        disc = half_b * half_b - w2 * (dx * dx + dy * dy - c2)
        if disc <= 0.0 or half_b >= 0.0:
            continue  # never closer than c, or moving apart
        tau = (-half_b - math.sqrt(disc)) / w2
        if tau < e - s:
            return s + max(tau, 0.0)
    return None


def times_within(a: Trajectory, b: Trajectory, clearance: float, t0: float, t1: float) -> list[tuple[float, float]]:
    """The intervals of [t0, t1] during which `a` and `b` are closer than `clearance`, merged."""
    c2 = clearance * clearance
    found: list[tuple[float, float]] = []
    for s, e, (dx, dy), (wx, wy) in _pieces(a, b, t0, t1):
        w2 = wx * wx + wy * wy
        d2 = dx * dx + dy * dy
        if w2 == 0.0:
            if d2 < c2:
                found.append((s, e))
            continue
        half_b = dx * wx + dy * wy
        disc = half_b * half_b - w2 * (d2 - c2)
        if disc <= 0.0:
            continue
        root = math.sqrt(disc)
        lo, hi = (-half_b - root) / w2, (-half_b + root) / w2
        lo, hi = max(lo, 0.0), min(hi, e - s)
        if lo < hi:
            found.append((s + lo, s + hi))
    return _merge(found)


def _merge(intervals: list[tuple[float, float]]) -> list[tuple[float, float]]:
    merged: list[tuple[float, float]] = []
    for s, e in sorted(intervals):
        if merged and s <= merged[-1][1] + TIME_EPS:
            merged[-1] = (merged[-1][0], max(merged[-1][1], e))
        else:
            merged.append((s, e))
    return merged
