"""The simulator's settings, each checked into the range a flight can use."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..coordination.agent import AgentConfig
from ..coordination.safety import Airspace
from ..errors import UvrpError
from . import crazyflie
from .quadrotor import CONTROL_HZ
from ..limits import finite, flag, named_fields, shown

#: The margin for each kind of dynamics, beyond the safety distance. The single integrator is
#: exactly on its plan at every control step, but flies straight from one step's setpoint to the
#: next: where the plan turns, starts or stops inside a step, a drone strays up to speed * dt / 2
#: from it, and a pair comes up to speed * dt closer than planned (12.5 mm at the paper's
#: 0.5 m/s and 40 Hz). It flies as many substeps as bring that within its centimetre
#: (`MAX_SUBSTEPS`; two at the paper's speed), which also covers rounding. The
#: quadrotor's covers twice its worst tracking error and a control step (see `SETTLE_S` and
#: `benchmarks/bench_tracking.py`).
MARGIN_M = {"integrator": 0.01, "quadrotor": 0.15}
#: How long a drone hovers at each pickup and each drop at least (added to the problem's service
#: times while flying). A point needs none. A quadrotor's tracking errors from two turns add up
#: when the turns come less than its settling time apart, and a plan reverses direction at every
#: pickup and drop whose carry leaves back the way the approach came: a chain of short missions
#: makes a zig-zag whose error grows with every turn (0.25 m at six turns 0.5 s apart, `benchmarks/bench_tracking.py`). A
#: hover at every stop splits each reversal into a stop and a start, settled apart.
SETTLE_S = {"integrator": 0.0, "quadrotor": 0.5}
#: The cruise altitude for each kind of dynamics: the quadrotor's larger clearance needs room for
#: the three levels, each a clearance apart (`coordination.safety.Airspace`).
ALTITUDE_M = {"integrator": crazyflie.ALTITUDE_M, "quadrotor": 0.7}

#: The quadrotor's margin covers its tracking error as measured (`benchmarks/bench_tracking.py`,
#: the flight benchmarks): with setpoints at 40 Hz, at the paper's 0.5 m/s. Beyond either the
#: margin is not known to cover it, so the simulator refuses to fly there.
QUADROTOR_MAX_DT_S = 0.025
QUADROTOR_MAX_SPEED_M_S = 0.5
#: Most integrator steps per control step. A single integrator flies straight from setpoint to
#: setpoint: where the plan turns inside a step, the chord cuts the corner by up to half the
#: step's length. Cut into k substeps, a drone strays at most speed * dt / (2 k) from its plan,
#: and a pair at most speed * dt / k, which the margin must cover (`SimConfig.substeps`).
MAX_SUBSTEPS = 64

#: Longest flight the simulator runs (simulated seconds): beyond it a run would take hours.
MAX_SIM_TIME_S = 4 * 3600.0
#: Most points the planner may sample along a plan's paths (its length over `step_m`). Memory
#: grows with them (a review measured 1.7 GB for a plan of 7e5 m at 0.1 m, flown in 10 s at a
#: speed no drone has). 20 drones at the paper's 0.5 m/s for the longest plan simulated, 4,800 s,
#: fly at most 48 km: 480,000 samples at the default step.
MAX_PATH_SAMPLES = 500_000


@named_fields
@dataclass(frozen=True)
class SimConfig:
    dt: float = 0.025
    """Control period (40 Hz)."""
    latency_s: float = 0.00394
    """Bus latency; the paper measured up to 3.94 ms."""
    drop_rate: float = 0.0
    """Share of messages the bus loses (each receiver draws its own)."""
    plan_budget_s: float = 0.02
    """Simulated time one plan takes to make (runs stay reproducible: the wall time is reported apart)."""
    commit_s: float = 0.1
    """A plan takes effect this long after it is made (the protocol's delivery bound). At least
    `latency_s + 2 dt`: it is published at the first step after `plan_budget_s`, and read at
    the first step after the bus brings it."""
    resend_s: float = 0.025
    """How often agents re-send plans another agent has not confirmed."""
    dynamics: str = "integrator"
    """'integrator': each drone reaches its setpoint every step (the paper's model); 'quadrotor':
    Crazyflie dynamics from PyFlyt (`uvrp.sim.quadrotor`)."""
    settle_s: float | None = None
    """Least hover at each pickup and each drop; None: `SETTLE_S` of the dynamics. The flight's
    problem takes the larger of it and its own service times, and so does its prediction."""
    margin_m: float | None = None
    """Clearance planned beyond the safety distance; None: `MARGIN_M` of the dynamics. Two drones
    that each stray e from their setpoints come 2e closer than planned, so the margin must be
    at least twice the largest tracking error (see `uvrp.coordination.safety`)."""
    safety_m: float = crazyflie.SAFETY_DISTANCE_M
    formation_m: float = 0.0
    """Smallest radius of a group's formation; 0: as small as one clearance between places allows."""
    altitude_m: float | None = None
    """Cruise altitude; None: `ALTITUDE_M` of the dynamics."""
    glide_m: float = 1.0
    """Horizontal length of a shallow climb or descent."""
    step_m: float = 0.1
    """Waypoint spacing of the safe-interval search."""
    watchdog_s: float = 30.0
    """A run in which planning makes no progress for this long is stopped."""
    log_rate_hz: float = 10.0
    max_time_s: float | None = None
    gui: bool = False
    interaction: bool = True
    """False: every agent flies as if alone (no planning around the others, drones pass through
    each other), to measure what interaction costs against what climbs and descents cost."""

    def __post_init__(self) -> None:
        ranges = {"dt": (1e-3, 1.0), "latency_s": (0.0, 10.0), "drop_rate": (0.0, 0.9),
                  "plan_budget_s": (1e-3, 10.0), "commit_s": (0.0, 60.0), "resend_s": (1e-3, 60.0),
                  "margin_m": (0.0, 1.0), "safety_m": (0.01, 10.0), "formation_m": (0.0, 10.0),
                  "altitude_m": (0.05, 10.0), "glide_m": (0.0, 100.0), "step_m": (0.01, 10.0),
                  "watchdog_s": (1.0, 3600.0), "log_rate_hz": (0.1, 1000.0), "max_time_s": (0.0, MAX_SIM_TIME_S),
                  "settle_s": (0.0, 60.0)}
        if not isinstance(self.dynamics, str) or self.dynamics not in MARGIN_M:
            raise UvrpError(f"SimConfig.dynamics: must be one of {', '.join(MARGIN_M)}, got {shown(self.dynamics)}")
        for name, (lo, hi) in ranges.items():
            value = getattr(self, name)
            if value is None and name in ("max_time_s", "margin_m", "altitude_m", "settle_s"):
                continue
            number = finite(value)
            if number is None or not lo <= number <= hi:
                raise UvrpError(f"SimConfig.{name}: must be a number in [{lo:g}, {hi:g}], got {shown(value)}")
            object.__setattr__(self, name, number)  # numpy's numbers as floats (the log is JSON)
        for name in ("gui", "interaction"):
            switch = flag(getattr(self, name))
            if switch is None:
                raise UvrpError(f"SimConfig.{name}: must be true or false, got {shown(getattr(self, name))}")
            object.__setattr__(self, name, switch)
        if self.dynamics == "quadrotor" and self.dt > QUADROTOR_MAX_DT_S:
            raise UvrpError(f"SimConfig.dt: with quadrotor dynamics at most {QUADROTOR_MAX_DT_S:g} s (the control "
                            f"period its margin was measured at), got {shown(self.dt)}")
        substeps = self.dt * CONTROL_HZ
        if self.dynamics == "quadrotor" and abs(substeps - round(substeps)) > 1e-9:
            raise UvrpError(f"SimConfig.dt: with quadrotor dynamics a multiple of 1/{CONTROL_HZ} s, got "
                            f"{shown(self.dt)}")
        if self.commit_s < self.least_commit_s(self.latency_s, self.dt) - 1e-9:  # 0.1 + 0.2 is 0.30000000000000004
            raise UvrpError(f"SimConfig.commit_s: a plan must reach every agent before it takes effect: at least "
                            f"latency_s + 2 dt = {self.least_commit_s(self.latency_s, self.dt):.4g} s, got "
                            f"{shown(self.commit_s)}")
        self.airspace()  # the levels must fit

    @staticmethod
    def least_commit_s(latency_s: float, dt: float) -> float:
        """The shortest `commit_s` the bus allows with this latency and control period."""
        return latency_s + 2 * dt

    @property
    def margin(self) -> float:
        return MARGIN_M[self.dynamics] if self.margin_m is None else self.margin_m

    def substeps(self, speed: float) -> int:
        """Integrator steps per control step so that the margin covers the corners a straight
        step cuts at `speed` (see `MAX_SUBSTEPS`); 1 for a quadrotor, whose physics steps at
        240 Hz and whose margin covers what it does between setpoints as measured. Refuses a
        flight the margin cannot cover: a quadrotor faster than it was measured at, or an
        integrator step longer than `MAX_SUBSTEPS` margins."""
        v = finite(speed)
        if v is None or v <= 0:
            raise UvrpError(f"speed: must be a positive number, got {shown(speed)}")
        if self.dynamics == "quadrotor":
            if v > QUADROTOR_MAX_SPEED_M_S:
                raise UvrpError(f"speed: with quadrotor dynamics at most {QUADROTOR_MAX_SPEED_M_S:g} m/s (the speed "
                                f"its margin was measured at), got {v:g}")
            return 1
        step = v * self.dt
        pieces = step / self.margin if self.margin > 0 else math.inf
        if pieces > MAX_SUBSTEPS * (1 + 1e-9):
            raise UvrpError(f"speed: {v:g} m/s flies {step:.3g} m per control step (SimConfig.dt {self.dt:g} s), more "
                            f"than {MAX_SUBSTEPS} substeps of the margin ({self.margin:g} m) can cover; fly slower "
                            "(or, from Python, raise SimConfig.margin_m or lower SimConfig.dt)")
        return max(1, math.ceil(pieces - 1e-9))

    @property
    def settle(self) -> float:
        return SETTLE_S[self.dynamics] if self.settle_s is None else self.settle_s

    def flown(self, problem):
        """The problem as flown: its service times at least `settle`."""
        s = self.settle
        if problem.pickup_time >= s and problem.dropoff_time >= s:
            return problem
        return problem.replace(pickup_time=max(problem.pickup_time, s), dropoff_time=max(problem.dropoff_time, s))

    @property
    def altitude(self) -> float:
        return ALTITUDE_M[self.dynamics] if self.altitude_m is None else self.altitude_m

    def airspace(self) -> Airspace:
        return Airspace(cruise_m=self.altitude, ground_m=crazyflie.RADIUS_M, clearance_m=self.safety_m + self.margin,
                        glide_m=self.glide_m, step_m=self.step_m, formation_m=self.formation_m)

    def agent(self) -> AgentConfig:
        return AgentConfig(plan_budget_s=self.plan_budget_s, commit_s=self.commit_s, resend_s=self.resend_s,
                           interaction=self.interaction)
