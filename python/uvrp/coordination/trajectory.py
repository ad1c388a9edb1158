"""Trajectories in time: where an agent's centre is at every moment, as straight moves between
timed waypoints (in the plane or in space, any fixed dimension), holding still before the first
and after the last.

This is what agents publish and plan around, so the separation of two of them is computed
exactly: between breakpoints both move at constant velocity, so their distance is the norm of a
linear function of time, and its minimum and the moments it crosses a clearance are roots of a
quadratic. `points_within` does the same for fixed points against every piece at once (numpy),
which is what safe intervals need.
"""

from __future__ import annotations

import bisect
import math
import numbers
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import UvrpError
from ..limits import named_fields, shown
from . import arguments

Point = tuple[float, ...]

#: Times closer than this are one moment (keeps degenerate zero-length pieces out).
TIME_EPS = 1e-9
#: Points closer than this are one place (rounding in sums of offsets).
SAME_POINT_M = 1e-9
#: A re-plan (`Trajectory.then`) starts within this of where the trajectory is at its start
#: (the planner computes that point again, from the same numbers, along another path).
REPLAN_M = 1e-6


def _time(t: Any) -> float:
    """A time given as other than a float: any real number (an int, a numpy number, a
    Fraction), not a bool or an array."""
    if isinstance(t, (bool, np.bool_)) or not isinstance(t, numbers.Real):
        raise UvrpError(f"t: must be a number, got {shown(t)}")
    try:
        return float(t)
    except OverflowError:  # an int beyond a float's range: past either end of every trajectory
        return math.inf if t > 0 else -math.inf


@named_fields
@dataclass(frozen=True)
class Trajectory:
    """`points[j]` at `times[j]`, straight at constant speed in between; at `points[0]` before
    `times[0]` and at `points[-1]` after `times[-1]` (for ever: an agent that stops holds)."""

    times: tuple[float, ...]
    points: tuple[Point, ...]
    _arrays: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = arguments.sequence(self.times, "Trajectory.times", "a sequence of times")
        times = tuple(arguments.number(self.times[j], f"Trajectory.times[{j}]") for j in range(n))
        points = arguments.points(self.points, "Trajectory.points")
        if not times or len(times) != len(points):
            raise UvrpError(f"Trajectory: needs as many times as points, at least one; got {len(times)} times "
                            f"and {len(points)} points")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "points", points)
        for j, (a, b) in enumerate(zip(times, times[1:])):
            if b < a:
                raise UvrpError(f"Trajectory.times[{j + 1}]: must not be before the time before it, got {b:g} "
                                f"after {a:g}")
        for (t0, t1), (p, q) in zip(zip(times, times[1:]), zip(points, points[1:])):
            if t1 - t0 <= TIME_EPS and math.dist(p, q) > SAME_POINT_M:
                raise UvrpError(f"Trajectory: jumps from {p} to {q} at t = {t0}: a move needs time")

    @classmethod
    def trusted(cls, times: tuple[float, ...], points: tuple[Point, ...]) -> Trajectory:
        """A trajectory from times and points already known to be valid (built here from valid
        ones), without checking them again: planning builds many."""
        tr = object.__new__(cls)
        object.__setattr__(tr, "times", times)
        object.__setattr__(tr, "points", points)
        object.__setattr__(tr, "_arrays", [])
        return tr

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
        if type(t) is not float:  # a hot path: one check for the common case
            t = _time(t)
        if t <= ts[0]:
            return ps[0]
        if t >= ts[-1]:
            return ps[-1]
        if t != t:
            raise UvrpError("t: must be a number, got nan")
        j = bisect.bisect_right(ts, t) - 1
        return _lerp(ps[j], ps[j + 1], (t - ts[j]) / (ts[j + 1] - ts[j]))

    def velocity(self, t: float) -> Point:
        """Velocity just after `t` (zero while holding)."""
        ts, ps = self.times, self.points
        if type(t) is not float:
            t = _time(t)
        if t < ts[0] or t >= ts[-1]:
            return (0.0,) * len(ps[0])
        if t != t:
            raise UvrpError("t: must be a number, got nan")
        j = bisect.bisect_right(ts, t) - 1
        dt = ts[j + 1] - ts[j]
        if dt <= TIME_EPS:
            return (0.0,) * len(ps[0])
        return tuple((b - a) / dt for a, b in zip(ps[j], ps[j + 1]))

    def breakpoints(self, a: float, b: float) -> list[float]:
        """The waypoint times inside (a, b)."""
        ts = self.times
        return list(ts[bisect.bisect_right(ts, a):bisect.bisect_left(ts, b)])

    def chord_error(self, t0: float, t1: float) -> float:
        """How far the trajectory strays on [t0, t1] from the straight move at constant speed
        from `at(t0)` to `at(t1)`: the largest distance at its waypoints inside (t0, t1), where
        the difference of two piecewise-linear motions peaks (0 if the move is straight)."""
        a, b = arguments.window(t0, t1)
        if math.isinf(b):
            raise UvrpError("t1: must be finite: a straight move for ever is no move")
        ts = self.times
        lo, hi = bisect.bisect_right(ts, a), bisect.bisect_left(ts, b)
        if lo >= hi:
            return 0.0
        p, q = self.at(a), self.at(b)
        return max(math.dist(self.points[j], _lerp(p, q, (ts[j] - a) / (b - a))) for j in range(lo, hi))

    def then(self, times: Sequence[float], points: Sequence[Point]) -> Trajectory:
        """This trajectory up to `times[0]`, then the given moves (a re-plan from there, which
        starts where this trajectory is then: the past is never rewritten)."""
        tail = Trajectory(times, points)  # checks the new part; the kept part was checked
        as_trajectory(tail, "points", len(self.points[0]))
        t0 = tail.times[0]
        here = self.at(t0)
        if math.dist(here, tail.points[0]) > REPLAN_M:
            raise UvrpError(f"points[0]: a re-plan at t = {t0:g} must start where the trajectory is then, {here}; "
                            f"got {tail.points[0]}")
        cut = bisect.bisect_left(self.times, t0 - TIME_EPS)
        return Trajectory.trusted((*self.times[:cut], *tail.times), (*self.points[:cut], *tail.points))

    def shifted(self, offset: Point) -> Trajectory:
        """The same motion displaced by `offset` (where a group member is, from its centre)."""
        offset = arguments.point(offset, "offset", len(self.points[0]))
        return Trajectory.trusted(self.times, tuple(tuple(c + o for c, o in zip(p, offset)) for p in self.points))

    def max_speed(self) -> float:
        speeds = [math.dist(p, q) / (t1 - t0) for (t0, t1), (p, q) in
                  zip(zip(self.times, self.times[1:]), zip(self.points, self.points[1:])) if t1 - t0 > TIME_EPS]
        return max(speeds, default=0.0)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(times, points) as numpy arrays, computed once."""
        if not self._arrays:
            self._arrays.append((np.asarray(self.times), np.asarray(self.points)))
        return self._arrays[0]


def as_trajectory(value: Any, where: str, dims: int | None = None) -> Trajectory:
    """`value` if it is a `Trajectory` (in `dims` dimensions, if given)."""
    if not isinstance(value, Trajectory):
        raise UvrpError(f"{where}: must be a uvrp.coordination.Trajectory, got {type(value).__name__}")
    if dims is not None and len(value.points[0]) != dims:
        raise UvrpError(f"{where}: moves in {len(value.points[0])} dimensions, not {dims} as the rest")
    return value


def _lerp(p: Point, q: Point, f: float) -> Point:
    return tuple(a + (b - a) * f for a, b in zip(p, q))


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
        yield s, e, tuple(x - y for x, y in zip(pa, pb)), tuple(x - y for x, y in zip(va, vb))
    if t1 - t0 <= TIME_EPS:
        pa, pb = a.at(t0), b.at(t0)
        yield t0, t0, tuple(x - y for x, y in zip(pa, pb)), (0.0,) * len(pa)


def _checked(a: Trajectory, b: Trajectory, t0: float, t1: float) -> tuple[float, float]:
    """The public functions' arguments checked: two trajectories of one dimension, a window."""
    as_trajectory(b, "b", len(as_trajectory(a, "a").points[0]))
    return arguments.window(t0, t1)


def _dot(u: Point, v: Point) -> float:
    return sum(x * y for x, y in zip(u, v))


def closest_approach(a: Trajectory, b: Trajectory, t0: float, t1: float) -> tuple[float, float]:
    """The smallest distance between `a` and `b` over [t0, t1], and when it occurs (earliest)."""
    t0, t1 = _checked(a, b, t0, t1)
    best = (math.inf, t0)
    for s, e, d, w in _pieces(a, b, t0, t1):
        w2 = _dot(w, w)
        tau = 0.0 if w2 == 0.0 else min(max(-_dot(d, w) / w2, 0.0), e - s)
        dist = math.sqrt(sum((x + y * tau) ** 2 for x, y in zip(d, w)))
        if dist < best[0]:
            best = (dist, s + tau)
    return best


def first_within(a: Trajectory, b: Trajectory, clearance: float, t0: float, t1: float) -> float | None:
    """The first moment in [t0, t1] at which `a` and `b` are closer than `clearance`, if any."""
    t0, t1 = _checked(a, b, t0, t1)
    clearance = arguments.number(clearance, "clearance", 0.0)
    c2 = clearance * clearance
    for s, e, d, w in _pieces(a, b, t0, t1):
        d2 = _dot(d, d)
        if d2 < c2:
            return s
        # |d + w tau|^2 < c^2  <=>  w2 tau^2 + 2 (d.w) tau + (d2 - c2) < 0: the first root.
        w2 = _dot(w, w)
        if w2 == 0.0:
            continue
        half_b = _dot(d, w)
        disc = half_b * half_b - w2 * (d2 - c2)
        if disc <= 0.0 or half_b >= 0.0:
            continue  # never closer than c, or moving apart
        tau = (-half_b - math.sqrt(disc)) / w2
        if tau < e - s:
            return s + max(tau, 0.0)
    return None


def move_within(p: Point, q: Point, t0: float, t1: float, b: Trajectory, clearance: float) -> float | None:
    """`first_within` for a single straight move from `p` at `t0` to `q` at `t1` (the search's
    inner loop: written out for speed)."""
    if len(p) == 3:
        return _move_within_3d(p, q, t0, t1, b, clearance)
    c2 = clearance * clearance
    dur = t1 - t0
    w = tuple((y - x) / dur for x, y in zip(p, q)) if dur > TIME_EPS else (0.0,) * len(p)
    ts, ps = b.times, b.points
    last = len(ts) - 1
    j = bisect.bisect_right(ts, t0) - 1  # b's piece at t0 (-1: before it starts)
    s = t0
    while True:
        if j < 0:
            e, bp, bv = min(t1, ts[0]), ps[0], None
        elif j >= last:
            e, bp, bv = t1, ps[last], None
        else:
            e = min(t1, ts[j + 1])
            span = ts[j + 1] - ts[j]
            f = (s - ts[j]) / span if span > TIME_EPS else 0.0
            bp = tuple(x + (y - x) * f for x, y in zip(ps[j], ps[j + 1]))
            bv = tuple((y - x) / span for x, y in zip(ps[j], ps[j + 1])) if span > TIME_EPS else None
        ap = tuple(x + v * (s - t0) for x, v in zip(p, w))
        d = tuple(x - y for x, y in zip(ap, bp))
        rv = w if bv is None else tuple(x - y for x, y in zip(w, bv))
        d2 = sum(x * x for x in d)
        if d2 < c2:
            return s
        w2 = sum(x * x for x in rv)
        if w2 > 0.0:
            half_b = sum(x * y for x, y in zip(d, rv))
            if half_b < 0.0:
                disc = half_b * half_b - w2 * (d2 - c2)
                if disc > 0.0:
                    tau = (-half_b - math.sqrt(disc)) / w2
                    if tau < e - s:
                        return s + max(tau, 0.0)
        if e >= t1 - TIME_EPS:
            return None
        s = e
        j += 1


def _move_within_3d(p: Point, q: Point, t0: float, t1: float, b: Trajectory, clearance: float) -> float | None:
    c2 = clearance * clearance
    dur = t1 - t0
    px, py, pz = p
    if dur > TIME_EPS:
        wx, wy, wz = (q[0] - px) / dur, (q[1] - py) / dur, (q[2] - pz) / dur
    else:
        wx = wy = wz = 0.0
    ts, ps = b.times, b.points
    last = len(ts) - 1
    j = bisect.bisect_right(ts, t0) - 1
    s = t0
    while True:
        if j < 0 or j >= last:
            e = min(t1, ts[0]) if j < 0 else t1
            bx, by, bz = ps[0] if j < 0 else ps[last]
            vx, vy, vz = wx, wy, wz
        else:
            t_a, t_b = ts[j], ts[j + 1]
            e = t1 if t_b > t1 else t_b
            span = t_b - t_a
            (ax, ay, az), (cx, cy, cz) = ps[j], ps[j + 1]
            if span > TIME_EPS:
                f = (s - t_a) / span
                bx, by, bz = ax + (cx - ax) * f, ay + (cy - ay) * f, az + (cz - az) * f
                vx, vy, vz = wx - (cx - ax) / span, wy - (cy - ay) / span, wz - (cz - az) / span
            else:
                bx, by, bz = ax, ay, az
                vx, vy, vz = wx, wy, wz
        k = s - t0
        dx, dy, dz = px + wx * k - bx, py + wy * k - by, pz + wz * k - bz
        d2 = dx * dx + dy * dy + dz * dz
        if d2 < c2:
            return s
        w2 = vx * vx + vy * vy + vz * vz
        if w2 > 0.0:
            half_b = dx * vx + dy * vy + dz * vz
            if half_b < 0.0:
                disc = half_b * half_b - w2 * (d2 - c2)
                if disc > 0.0:
                    tau = (-half_b - math.sqrt(disc)) / w2
                    if tau < e - s:
                        return s + (tau if tau > 0.0 else 0.0)
        if e >= t1 - TIME_EPS:
            return None
        s = e
        j += 1


def times_within(a: Trajectory, b: Trajectory, clearance: float, t0: float, t1: float) -> list[tuple[float, float]]:
    """The intervals of [t0, t1] during which `a` and `b` are closer than `clearance`, merged."""
    t0, t1 = _checked(a, b, t0, t1)
    clearance = arguments.number(clearance, "clearance", 0.0)
    c2 = clearance * clearance
    found: list[tuple[float, float]] = []
    for s, e, d, w in _pieces(a, b, t0, t1):
        w2 = _dot(w, w)
        d2 = _dot(d, d)
        if w2 == 0.0:
            if d2 < c2:
                found.append((s, e))
            continue
        half_b = _dot(d, w)
        disc = half_b * half_b - w2 * (d2 - c2)
        if disc <= 0.0:
            continue
        root = math.sqrt(disc)
        lo, hi = (-half_b - root) / w2, (-half_b + root) / w2
        lo, hi = max(lo, 0.0), min(hi, e - s)
        if lo < hi:
            found.append((s + lo, s + hi))
    return merge(found)


def points_within(points: Sequence[Point], b: Trajectory, clearance: float, t0: float,
                  t1: float) -> list[list[tuple[float, float]]]:
    """`times_within` for agents standing at each of `points`, against every piece of `b` at
    once (one numpy pass over points x pieces)."""
    ts, ps = b.arrays()
    q = np.asarray(points, dtype=float)  # (W, D)
    c2 = clearance * clearance
    found: list[list[tuple[float, float]]] = [[] for _ in range(len(q))]
    if ts[0] > t0:  # before b starts
        for i in np.nonzero(((ps[0] - q) ** 2).sum(axis=1) < c2)[0]:
            found[i].append((t0, min(float(ts[0]), t1)))
    if ts[-1] < t1:  # after b ends, for ever
        for i in np.nonzero(((ps[-1] - q) ** 2).sum(axis=1) < c2)[0]:
            found[i].append((max(float(ts[-1]), t0), t1))
    if len(ts) > 1:
        lo_i = max(int(np.searchsorted(ts, t0, side="right")) - 1, 0)
        hi_i = min(int(np.searchsorted(ts, t1, side="left")), len(ts) - 1)
        if hi_i > lo_i:
            s, e = ts[lo_i:hi_i], ts[lo_i + 1:hi_i + 1]
            p0, p1 = ps[lo_i:hi_i], ps[lo_i + 1:hi_i + 1]
            dur = e - s
            moving = dur > TIME_EPS
            w = np.where(moving[:, None], (p1 - p0) / np.where(moving, dur, 1.0)[:, None], 0.0)  # (P, D)
            # Cheap rejection first: pieces whose box (grown by the clearance) holds no point.
            lo_box, hi_box = np.minimum(p0, p1) - clearance, np.maximum(p0, p1) + clearance
            near = ((q[:, None, :] >= lo_box[None]) & (q[:, None, :] <= hi_box[None])).all(axis=2)  # (W, P)
            wi, pi = np.nonzero(near)
            if len(wi):
                d = p0[pi] - q[wi]
                ww = w[pi]
                w2 = (ww * ww).sum(axis=1)
                hb = (d * ww).sum(axis=1)
                d2 = (d * d).sum(axis=1)
                disc = hb * hb - w2 * (d2 - c2)
                safe_w2 = np.where(w2 > 0, w2, 1.0)
                root = np.sqrt(np.maximum(disc, 0.0))
                lo = np.where(w2 > 0, (-hb - root) / safe_w2, 0.0)
                hi = np.where(w2 > 0, (-hb + root) / safe_w2, dur[pi])
                hit = np.where(w2 > 0, disc > 0, d2 < c2)
                lo, hi = np.maximum(lo, 0.0), np.minimum(hi, dur[pi])
                keep = hit & (lo < hi)
                for i, a_, b_ in zip(wi[keep], (s[pi] + lo)[keep], (s[pi] + hi)[keep]):
                    a_, b_ = max(float(a_), t0), min(float(b_), t1)
                    if a_ < b_:
                        found[i].append((a_, b_))
    return [merge(f) for f in found]


def near_box(b: Trajectory, low: Point, high: Point, clearance: float, t0: float) -> bool:
    """Whether `b` can come within `clearance` of the box [low, high] at or after `t0` (a cheap,
    conservative test: the box around each of its pieces)."""
    ts, ps = b.arrays()
    i = max(int(np.searchsorted(ts, t0, side="right")) - 1, 0)
    seg = ps[i:]
    lo = np.asarray(low) - clearance
    hi = np.asarray(high) + clearance
    return bool(((seg >= lo) & (seg <= hi)).all(axis=1).any()) or _segments_cross_box(seg, lo, hi)


def _segments_cross_box(seg: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether a piece's own box overlaps the box (pieces whose ends are both outside)."""
    if len(seg) < 2:
        return False
    a, b = seg[:-1], seg[1:]
    plo, phi = np.minimum(a, b), np.maximum(a, b)
    return bool(((plo <= hi) & (phi >= lo)).all(axis=1).any())


def merge(intervals: list[tuple[float, float]]) -> list[tuple[float, float]]:
    merged: list[tuple[float, float]] = []
    for s, e in sorted(intervals):
        if merged and s <= merged[-1][1] + TIME_EPS:
            merged[-1] = (merged[-1][0], max(merged[-1][1], e))
        else:
            merged.append((s, e))
    return merged
