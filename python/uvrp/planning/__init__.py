"""Per-agent path planning: one OMPL planner per drone group, each in its own thread; groups
share position, velocity and radius over a message bus with latency, and see each other as
circles with velocity shadows (read in time for straight lines and detours)."""

from .bus import GroupState, MessageBus
from .geometry import Shadow, clear_of, path_clear_in_time, segment_clear_of, shadow
from .planner import GroupPlanner, PlanResult

__all__ = ["GroupPlanner", "GroupState", "MessageBus", "PlanResult", "Shadow", "clear_of", "path_clear_in_time",
           "segment_clear_of", "shadow"]
