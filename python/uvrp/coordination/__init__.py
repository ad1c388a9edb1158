"""Flight coordination in space-time (issue 11), being built: trajectories in time with exact
separation checks (`trajectory`) and the scheduling of a spatial path around others'
trajectories by safe intervals (`safe_intervals`). The simulator does not use them yet."""

from .safe_intervals import safe_intervals, time_path, waypoints
from .trajectory import Trajectory, closest_approach, first_within, times_within

__all__ = ["Trajectory", "closest_approach", "first_within", "safe_intervals", "time_path", "times_within",
           "waypoints"]
