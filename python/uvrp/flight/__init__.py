"""Flying a plan on real Crazyflies through cflib, or dry-running it without a radio.

The agents, the bus and the flight loop are the simulator's (`uvrp.sim.flight.fly`), unchanged;
only the world differs (`crazyflies`): setpoints go to the Crazyflies over their radios and the
drones' state estimates come back to the agents. Planning uses the quadrotor simulation's
margin, altitude and hover at each stop (`uvrp.sim.config`): the clearance's margin must cover
twice the drones' tracking error, which for real Crazyflies depends on their positioning system
(measure it first: the report gives the tracking error of every flight).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import UvrpError
from ..limits import flag, shown
from ..model import Problem, Solution, check_plan
from ..sim import SimConfig, SimReport, simulate
from ..sim import crazyflie as cf_params
from ..sim.config import ALTITUDE_M, MARGIN_M, QUADROTOR_MAX_SPEED_M_S, SETTLE_S
from .crazyflies import Commands, CrazyflieWorld, DryRunWorld, FlightAbort, Fence
from .fleet import Fleet, fleet_from_dict, read_fleet

__all__ = ["Fleet", "FlightAbort", "FlightResult", "fleet_from_dict", "fly", "flight_config", "read_fleet"]


@dataclass(frozen=True)
class FlightResult:
    report: SimReport
    commands: Commands
    log: dict

    def describe(self, fleet: Fleet) -> str:
        """The whole command sequence, drone by drone."""
        out = []
        for k, robot in enumerate(fleet.robots):
            out.append(f"drones[{k}]: {robot.name} {robot.uri}")
            out.extend("  " + line for line in self.commands.describe(k))
        return "\n".join(out)


def flight_config(**changes) -> SimConfig:
    """The simulator's settings for a real flight: the quadrotor's margin, altitude and hover at
    each pickup and drop."""
    return replace(SimConfig(margin_m=MARGIN_M["quadrotor"], altitude_m=ALTITUDE_M["quadrotor"],
                             settle_s=SETTLE_S["quadrotor"]), **changes)


def fly(problem: Problem, solution: Solution, fleet: Fleet, *, dry_run: bool = False,
        config: SimConfig | None = None, seed: int = 0, cache_dir: str | Path | None = None,
        progress: Callable[[float, float], None] | None = None) -> FlightResult:
    """Flies `solution` with `fleet` (or only records what it would send, `dry_run`).

    Raises `UvrpError` before take-off (a battery too low, a Crazyflie that does not answer,
    conditions of the coordination not met) and `FlightAbort` when the flight was ended for
    safety (after landing every drone it could reach); Ctrl-C lands every drone, then raises
    KeyboardInterrupt."""
    check_plan(problem, solution)
    if not isinstance(fleet, Fleet):
        raise UvrpError(f"fleet: must be a uvrp.flight.Fleet (see read_fleet), got {type(fleet).__name__}")
    fleet.check(problem)
    if problem.speed > QUADROTOR_MAX_SPEED_M_S:
        raise UvrpError(f"speed: a flight of Crazyflies at most {QUADROTOR_MAX_SPEED_M_S:g} m/s (its margin covers "
                        f"the tracking error measured up to that speed), got {problem.speed:g}")
    dry = flag(dry_run)
    if dry is None:
        raise UvrpError(f"dry_run: must be true or false, got {shown(dry_run)}")
    cfg = flight_config() if config is None else config
    if not isinstance(cfg, SimConfig):
        raise UvrpError(f"config: must be a uvrp.sim.SimConfig (see flight_config) or None, got {type(cfg).__name__}")
    if cfg.margin < MARGIN_M["quadrotor"]:
        raise UvrpError(f"config: a flight of Crazyflies needs at least the quadrotor's margin, "
                        f"{MARGIN_M['quadrotor']:g} m (its tracking error as measured), got {cfg.margin:g} m")
    air = cfg.airspace()
    fence = Fence.around(problem, air.cruise_m + air.clearance_m)
    if dry:
        world = DryRunWorld(fleet, problem, cfg.dt, fence, cf_params.RADIUS_M)
    else:
        from ..coordination.safety import check_conditions

        check_conditions(problem, air)  # refuse before connecting to anything
        world = CrazyflieWorld(fleet, problem, cfg.dt, fence, cf_params.RADIUS_M, air.clearance_m,
                               None if cache_dir is None else str(cache_dir))
    try:
        result = simulate(problem, solution, cfg, seed=seed, progress=progress, world=world)
    except BaseException:
        world.close()  # refused before the flight loop began: links still open (closing again is a no-op)
        raise
    return FlightResult(result.report, world.commands, result.log)
