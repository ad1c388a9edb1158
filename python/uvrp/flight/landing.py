"""Landing every drone from wherever it is: the end of a flight that did not end as planned.

Each drone holds where it is for `HOLD_S`, then descends straight down. Two drones never meet
doing so unless one is above the other (closer than the clearance in the plane): then the lower
one lands first, and the upper one, once it is down, moves aside at its own height to a spot a
clearance from every landing spot, and descends there.
"""

from __future__ import annotations

import math

from ..coordination.trajectory import Trajectory

Point = tuple[float, float, float]

HOLD_S = 1.0
#: Speed of the moves of a landing (m/s).
SPEED_M_S = 0.3


def landing_trajectories(positions: dict[int, Point], ground_m: float, clearance_m: float,
                         speed: float = SPEED_M_S) -> dict[int, Trajectory]:
    out: dict[int, Trajectory] = {}
    spots: dict[int, tuple[float, float]] = {}
    for k in sorted(positions, key=lambda k: (positions[k][2], k)):  # the lowest first
        x, y, z = positions[k]
        below = [j for j, s in spots.items() if math.dist(s, (x, y)) < clearance_m]
        times, points = [0.0, HOLD_S], [(x, y, z), (x, y, z)]
        if below:
            # Wait for those below to be down, then move aside at this height.
            t = max(HOLD_S, *(out[j].end for j in below))
            spot = _free_spot((x, y), list(spots.values()), clearance_m)
            times += [t, t + math.dist((x, y), spot) / speed]
            points += [(x, y, z), (*spot, z)]
            x, y = spot
        times.append(times[-1] + max(0.0, z - ground_m) / speed)
        points.append((x, y, ground_m))
        spots[k] = (x, y)
        out[k] = Trajectory(tuple(times), tuple(points))
    return out


def _free_spot(near: tuple[float, float], taken: list[tuple[float, float]], clearance: float) -> tuple[float, float]:
    """The nearest point to `near`, on growing rings, at least `clearance` (+1 cm) from every
    taken spot."""
    gap = clearance + 0.01
    for ring in range(1, 100):
        r = gap * ring
        for j in range(12 * ring):
            a = 2 * math.pi * j / (12 * ring)
            p = (near[0] + r * math.cos(a), near[1] + r * math.sin(a))
            if all(math.dist(p, s) >= gap for s in taken):
                return p
    return near  # not reached: finitely many spots block a vanishing share of a growing ring
