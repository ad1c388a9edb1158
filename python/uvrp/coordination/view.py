"""What an agent knows of the others (`View`), and a planned leg (`Plan`) as it travels on the
bus and updates a view."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from .safe_intervals import Obstacle
from .safety import Airspace
from .trajectory import Trajectory

Point2 = tuple[float, float]


class PlanningError(RuntimeError):
    """No trajectory found for a leg (the conditions of `safety` rule this out)."""


@dataclass
class View:
    """What one agent knows: every drone's trajectory as far as it has been planned, when each
    drone is free to start its next leg, the formations chosen and each member's arrival."""

    tracks: list[Trajectory]
    free_at: list[float]
    formations: dict[int, tuple[Point2, ...]] = field(default_factory=dict)
    arrivals: dict[tuple[int, int], tuple[float, float, float]] = field(default_factory=dict)
    """(mission, drone) -> (first arrival, leaves, back for good): the member is at its place
    from its first arrival until it leaves (to let another pass), and from when it is back."""

    @staticmethod
    def start(problem: Problem, airspace: Airspace) -> View:
        return View([Trajectory.hold((*d.depot, airspace.ground_m)) for d in problem.drones],
                    [0.0] * problem.num_drones)


@dataclass(frozen=True)
class Plan:
    """A planned leg: each drone's trajectory from `since` on (replacing what it had from then)."""

    index: int
    """The leg's position in the priority order."""
    moves: tuple[tuple[int, Trajectory], ...]
    free_at: tuple[tuple[int, float], ...]
    formation: tuple[int, tuple[Point2, ...]] | None = None
    arrival: tuple[int, int, float, float, float] | None = None
    """(mission, drone, first arrival, leaves, back for good) for an approach."""
    events: tuple[tuple[float, str, int | None, tuple[int, ...]], ...] = ()
    """(time, kind, mission, drones): 'arrive', 'pickup', 'drop', 'land'."""
    vertical: bool = False
    """The fallback with vertical climbs and descents was needed."""

    def apply(self, view: View) -> None:
        for k, tr in self.moves:
            view.tracks[k] = view.tracks[k].then(tr.times, tr.points)
        for k, t in self.free_at:
            view.free_at[k] = t
        if self.formation is not None:
            view.formations[self.formation[0]] = self.formation[1]
        if self.arrival is not None:
            view.arrivals[self.arrival[:2]] = self.arrival[2:]


def others(view: View, drones: Sequence[int], air: Airspace, interaction: bool) -> list[Obstacle]:
    """Every other drone's known trajectory, with the clearance to keep from it."""
    if not interaction:
        return []
    mine = set(drones)
    return [(tr, air.clearance_m) for k, tr in enumerate(view.tracks) if k not in mine]
