"""Flight coordination in space-time (issue 11), being built. Here so far: trajectories in time
with exact separation checks (`trajectory`), the scheduling of a spatial path around others'
trajectories by safe intervals (`safe_intervals`), the plan's legs in priority order (`legs`),
and formations for any group size (`formation`, which the simulator uses). The simulator's
agents do not plan with the others yet."""

from .safe_intervals import safe_intervals, time_path, waypoints
from .trajectory import Trajectory, closest_approach, first_within, times_within

__all__ = ["Trajectory", "closest_approach", "first_within", "safe_intervals", "time_path", "times_within",
           "waypoints"]
