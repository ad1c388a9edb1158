"""Flight coordination: prioritised planning in space-time, decentralised over a bus.

`trajectory` (exact separation of timed piecewise-linear paths), `safe_intervals` (SIPP timing
of a path around others), `legs` (the plan's legs in priority order), `formation` (places for
any group size) and `placement` (choosing them), `ways` and `detour` (the ways a leg may take,
OMPL for the detours), `view` (what an agent knows), `leg_planner` (one leg against it),
`protocol` (messages and the bus), `agent` (one drone's agent), `safety` (the safety and
liveness argument, the airspace and the conditions checked before flying).
"""

from .safe_intervals import safe_intervals, time_path, waypoints
from .trajectory import Trajectory, closest_approach, first_within, times_within

__all__ = ["Trajectory", "closest_approach", "first_within", "safe_intervals", "time_path", "times_within",
           "waypoints"]
