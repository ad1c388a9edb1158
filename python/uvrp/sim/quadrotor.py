"""The world with quadrotor dynamics: each drone is PyFlyt's `QuadX` with its Crazyflie 2.x model
(`cf2x`: motor lag and noise, drag, PyBullet rigid-body physics at 240 Hz) under PyFlyt's own
cascaded PID controllers (the velocity loop's gains and tilt limit, the attitude gain and the
climb's integral gain raised, see below), in its ground-frame velocity mode (vx, vy, yaw rate,
vz) at 120 Hz.

What the agents send is a position setpoint per control step, as they would to a Crazyflie. The
tracking law on top of PyFlyt's velocity loop is the usual one for following a trajectory:
the setpoint's velocity taken `LEAD_S` ahead (it makes up for the velocity loop's lag, so
corners and stops begin in time) plus `GAIN_PER_S` times the position error. What is modelled:
the drones' flight dynamics and their tracking error. What is not: the payload's mass and
the forces between it and its carriers (a payload follows its group kinematically, as in the
single-integrator world), downwash between drones, wind, and standing on the floor (drones
start and end hovering at the plan's ground level, 5 cm).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence

import numpy as np

from ..errors import UvrpError
from . import crazyflie
from .world import quiet

#: PyFlyt's QuadX control rate (Hz); the world steps it this often per control step of the agents.
CONTROL_HZ = 120
#: Position error feedback of the tracking law (1/s).
GAIN_PER_S = 4.0
#: How far ahead on the setpoint's trajectory its velocity is taken (s), horizontally and
#: vertically (PyFlyt's height loop answers faster than its tilt does).
LEAD_S = (0.2, 0.05)
#: PyFlyt's flight mode: ground-frame linear velocities and yaw rate.
VELOCITY_MODE = 6
#: Gains of PyFlyt's velocity loop (velocity error -> attitude, tilt limit in rad) and attitude
#: loop, raised from the `cf2x` defaults (0.8 / 0.5 / 0.4 rad and 2.0): the plans turn sharply
#: (a carry often leaves back the way its approach came), and with the defaults a U-turn at
#: 0.5 m/s strays 0.23 m from its setpoint, with these 0.06 m.
VELOCITY_KP, VELOCITY_KD, TILT_LIMIT_RAD, ATTITUDE_KP = 3.0, 0.5, 0.6, 4.0
#: Integral gain of PyFlyt's vertical velocity loop, raised from 0.5: with it a drone sags
#: centimetres below its height while it climbs, and sinks to the floor from 5 cm.
CLIMB_KI = 3.0
#: Simulated time the drones hover over their depots before the plan starts (not counted).
WARM_UP_S = 3.0


class QuadrotorWorld:
    lead_s = LEAD_S

    def __init__(self, depots: list[tuple[float, float]], payloads: list[tuple[float, float]], dt: float,
                 gui: bool = False, solid: bool = True, seed: int = 0) -> None:
        substeps = dt * CONTROL_HZ
        if abs(substeps - round(substeps)) > 1e-9 or round(substeps) < 1:
            raise UvrpError(f"SimConfig.dt: with quadrotor dynamics it must be a multiple of 1/{CONTROL_HZ} s, "
                            f"got {dt:g}")
        self.substeps = round(substeps)
        with quiet(1, 2):
            from PyFlyt.core import Aviary

            # Each drone starts hovering at the plan's ground level over its depot: resting on
            # PyFlyt's floor, a drone taking off along a shallow climb first drags along it
            # (floor friction and ground effect are not what this model is for).
            start = np.array([[x, y, crazyflie.RADIUS_M] for x, y in depots], dtype=float)
            self.av = Aviary(start_pos=start, start_orn=np.zeros_like(start), drone_type="quadx", render=gui,
                             np_random=np.random.default_rng(seed))
        self.av.set_mode(VELOCITY_MODE)
        for drone in self.av.drones:  # PIDs in this mode: angular rate, attitude, velocity
            attitude, velocity = drone.PIDs[1], drone.PIDs[2]
            velocity.kp = np.full_like(velocity.kp, VELOCITY_KP)
            velocity.kd = np.full_like(velocity.kd, VELOCITY_KD)
            velocity.limits = np.full_like(velocity.limits, TILT_LIMIT_RAD)
            attitude.kp = np.full_like(attitude.kp, ATTITUDE_KP)
            climb = drone.z_PIDs[0]  # vertical velocity -> thrust
            climb.ki = np.full_like(climb.ki, CLIMB_KI)
        if not solid:
            ids = [d.Id for d in self.av.drones]
            for i, a in enumerate(ids):
                for b in ids[i + 1:]:
                    self.av.setCollisionFilterPair(a, b, -1, -1, 0)
        box = self.av.createVisualShape(self.av.GEOM_BOX, halfExtents=[0.04, 0.04, 0.02],
                                        rgbaColor=[0.9, 0.5, 0.1, 1])
        self.payloads = [self.av.createMultiBody(0, -1, box, [x, y, 0.02]) for x, y in payloads]
        # Before the plan's clock starts, each drone settles into its hover over the depot (its
        # height loop's integrator needs a while to carry the weight).
        self._last = start
        for _ in range(round(WARM_UP_S / dt)):
            self.follow(start, np.zeros_like(start))

    def follow(self, setpoints: np.ndarray, velocities: np.ndarray) -> None:
        """One control step towards `setpoints` (where each drone should be at its end), with the
        setpoints' velocities `velocities` (both (n, 3))."""
        start = self._last
        for j in range(1, self.substeps + 1):
            # The setpoint moves along the step; each of PyFlyt's control periods chases its share.
            target = start + (setpoints - start) * (j / self.substeps)
            v = velocities + GAIN_PER_S * (target - self.positions())
            self.av.set_all_setpoints(np.column_stack([v[:, 0], v[:, 1], np.zeros(len(v)), v[:, 2]]))
            self.av.step()
        self._last = setpoints.copy()

    def positions(self) -> np.ndarray:
        return np.array([d.state[3] for d in self.av.drones], dtype=float)

    def place_payload(self, mission: int, p: tuple[float, float, float]) -> None:
        self.av.resetBasePositionAndOrientation(self.payloads[mission], list(p), [0, 0, 0, 1])

    def close(self) -> None:
        with contextlib.suppress(Exception), quiet(1, 2):
            self.av.disconnect()


def lead_velocity(at: Callable[[float], Sequence[float]], t: float, dt: float, lead: tuple[float, float]) -> np.ndarray:
    """The velocity of the setpoint `at(t)` over the step `lead` (horizontal, vertical) seconds
    ahead of `t`: what a world with dynamics is given beside the setpoint itself."""
    out = np.zeros(3)
    if lead == (0.0, 0.0):
        return out
    for axes, ahead in ((slice(0, 2), lead[0]), (slice(2, 3), lead[1])):
        out[axes] = (np.subtract(at(t + ahead + dt), at(t + ahead)) / dt)[axes]
    return out


def tracking_error(trajectory, dt: float = 0.025, seed: int = 0) -> float:
    """The largest distance of one quadrotor from its setpoint, airborne, flying `trajectory`
    (a `coordination.trajectory.Trajectory` that starts on the ground, at the plan's ground
    level) under the flight loop's tracking law (`sim.flight`)."""
    x, y, _ = trajectory.at(trajectory.start)
    world = QuadrotorWorld([(x, y)], [], dt, seed=seed)
    worst, t = 0.0, trajectory.start
    try:
        while t < trajectory.end:
            goal = np.array(trajectory.at(t + dt))
            world.follow(goal[None], lead_velocity(trajectory.at, t, dt, LEAD_S)[None])
            t += dt
            if goal[2] > crazyflie.RADIUS_M + 0.02:
                worst = max(worst, float(np.linalg.norm(world.positions()[0] - goal)))
    finally:
        world.close()
    return worst
