"""Why the coordination never collides and never jams, and the conditions it needs.

The scheme (`agent`, `legs`, `leg_planner`): prioritised planning in space-time, one leg at a
time in the priority order of `legs` (by the missions' predicted start times), each leg planned by
the agent that flies it once it has received every higher leg's trajectory over the bus.

The airspace has three levels (`Airspace`): drones *fly* at the cruise altitude, *wait* (for the
rest of a group, or after a drop for their next leg) at the parking altitude one clearance below
it, and *stand* on the ground at their depots before their first leg and after their return.
Levels are at least one clearance apart, so a drone at one never conflicts with a drone at
another; climbs and descents are checked against everything, exactly.

**Safety.** A leg's trajectory is checked exactly (`trajectory`, piecewise-linear in 3-D)
against the trajectory every other drone is known to follow, over all time: the higher legs'
trajectories, and, for drones whose next leg is not planned yet, their last known one, which ends
standing still for ever. Lower legs are checked against it in turn when they are planned. Every
pair of drones outside one group is therefore kept `clearance_m` apart by whichever of their
legs was planned later. A group flies as one rigid formation, each member checked. Agents fly
their own published trajectory. A drone that strays from it by at most e keeps a pair planned
`clearance_m` apart at least `clearance_m - 2e` apart: the safety distance holds while
e <= margin / 2, with margin = `clearance_m` - safety distance. A single integrator is on its
trajectory at every control step and flies straight between steps, so e <= v dt / 2 where the
trajectory turns, starts or stops inside a step; the simulator flies substeps until v dt / k
is within the margin (`uvrp.sim.config.SimConfig.substeps`), so its integrator keeps the
safety distance at every moment, not only at the steps (measured so too: `sim.flight`
computes each pair's closest approach over every step). A quadrotor strays by its tracking
error; every run measures it and reports it beside the margin it planned with. What keeps a
quadrotor's error bounded: its reference never moves faster than the speed v, and it hovers
`uvrp.sim.config.SETTLE_S` at every pickup and drop, where plans reverse direction; so those
turns do not follow each other faster than the drone settles, and their errors do not add up
(`benchmarks/bench_tracking.py` measures the worst error over zig-zags of every period, with
and without the hover; the quadrotor's margin covers it with the hover, at the 40 Hz and
0.5 m/s it was measured at, beyond which the simulator refuses a quadrotor). Corners inside one leg (sidesteps, detours) get no hover: they are covered
as measured, not by construction.
A leg is planned only after every higher leg is known, whatever the bus delays or drops
(`protocol`); a missing message stops planning, never makes it unsafe.

**Liveness** (every leg finds a trajectory), by induction on the priority order. Every
trajectory ends standing still at the parking altitude or on the ground, so after the moment
T* at which every higher leg has made its last move, the cruise altitude is empty and every
other drone stands still. A leg then always has this trajectory: wait where it stands until T*
(its start is where its drone's previous leg ended, which every leg planned since has kept
clear of for ever), climb vertically, fly straight at the cruise altitude, descend vertically.
It is conflict-free because the columns at both ends are clear of where everyone stands:
- a drone stands on the ground only at its depot, and depots are `clearance_m` apart
  (condition 1);
- a drone parks only at a formation place, which `placement.choose_formation` picks at least
  `clearance_m` (in the plane) from every depot; at the pickup from where every drone outside
  the group stands when the group's first leg is planned, and each member's place from where
  every later member stands (the members' approaches are planned in member order: when one is
  planned, the earlier members' trajectories end at their places, the later ones still stand
  where they were); at the delivery from where every drone outside the group stands. Only the
  group's own approaches are planned between the choice and the carry, so those positions do
  not change in between; a radius large enough always leaves room, since finitely many discs
  block a vanishing share of a growing circle;
- the places of one group are `clearance_m` apart.
Safe-interval timing (`safe_intervals.time_path`) finds this trajectory when nothing better
exists: it tries each move at the moment everything has stopped.

Everything else the planner does to save time keeps that trajectory as its fallback, so the
argument stands: a short leg (no longer than two glides) flown along the straight line between
its ends, below the cruise altitude; shallow climbs and descents before vertical ones; sidesteps, a cruise one
clearance higher and OMPL's way around the drones in the way (`detour`) when the straight way is
held up; a carry that drops at the cruise altitude and parks as its tail (else it descends and
drops at the parking altitude); a drone's next leg leaving from where it is when it is free
(else from where its track ends); an early arrival that steps down to the ground below its
place while another passes (else arriving once the place stays clear for good); a group lifting
at its first chance (else once every member is back at its place for good).

**Assumption of the protocol.** Plans take effect `commit_s` after they are made, and the
argument assumes every agent has them by then (a group's members fly the carry their leader
planned). A plan is published at the first control step after its planning budget and read at
the first step after the bus brings it, so without drops it arrives in time exactly when
`commit_s >= latency_s + 2 dt`, which `SimConfig` requires. Re-sending makes a later delivery
after a drop unlikely, not impossible; the simulator counts plans that arrive late
(`late_plans`, 0 in every benchmark run).

**Conditions** (checked before flying, `check_conditions`): 1. depots at least `clearance_m`
apart; 2. the parking altitude at least `clearance_m` above the ground level and below the
cruise altitude (by construction of `Airspace`). Beyond them the argument needs nothing of the
instance: payloads may sit anywhere, on depots or on each other, and groups may be the whole
fleet. What it does not cover: obstacles in the workspace (there are none in the model), and a
drone's tracking error beyond half the margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import UvrpError
from ..limits import named_fields
from ..model import Problem
from . import arguments


@named_fields
@dataclass(frozen=True)
class Airspace:
    cruise_m: float
    """The flight altitude."""
    ground_m: float
    """Height of a drone's centre standing on the ground."""
    clearance_m: float
    """Distance kept between the centres of drones outside one group (safety distance + margin)."""
    glide_m: float = 1.0
    """Horizontal length of a shallow climb or descent (at most half the leg)."""
    step_m: float = 0.1
    """Waypoint spacing of the safe-interval search."""
    formation_m: float = 0.15
    """Smallest radius of a group's formation (larger when the places need it)."""

    def __post_init__(self) -> None:
        for name in ("cruise_m", "ground_m", "clearance_m", "glide_m", "step_m", "formation_m"):
            value = arguments.number(getattr(self, name), f"airspace.{name}", 0.0, above=name == "step_m")
            object.__setattr__(self, name, value)
        if not self.park_m - self.ground_m >= self.clearance_m - 1e-12:
            raise UvrpError(f"airspace: the parking altitude {self.park_m:g} m (cruise {self.cruise_m:g} m minus "
                            f"the clearance {self.clearance_m:g} m) must be at least the clearance above the "
                            f"ground level {self.ground_m:g} m; raise the altitude or lower the clearance")

    @property
    def park_m(self) -> float:
        """Where drones wait: one clearance below the cruise altitude."""
        return self.cruise_m - self.clearance_m


def check_conditions(problem: Problem, airspace: Airspace) -> None:
    """Refuses, with the pair named, a problem the liveness argument does not cover."""
    depots = [d.depot for d in problem.drones]
    order = sorted(range(len(depots)), key=lambda k: depots[k])
    c = airspace.clearance_m
    # Sweep along x: only depots within c in x can be within c.
    for a_i, a in enumerate(order):
        for b in order[a_i + 1:]:
            if depots[b][0] - depots[a][0] >= c:
                break
            if math.dist(depots[a], depots[b]) < c:
                raise UvrpError(f"drones[{min(a, b)}] and drones[{max(a, b)}]: depots are "
                                f"{math.dist(depots[a], depots[b]):.3f} m apart; the coordination needs at least "
                                f"{c:g} m (the clearance) between depots")
