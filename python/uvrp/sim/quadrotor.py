"""The world with quadrotor dynamics: each drone is PyFlyt's `QuadX` with its Crazyflie 2.x model
(`cf2x`: motor lag and noise, drag, PyBullet rigid-body physics at 240 Hz) under PyFlyt's own
cascaded PID controllers, in its ground-frame velocity mode (vx, vy, yaw rate, vz) at 120 Hz.

What the agents send is a position setpoint per control step, as they would to a Crazyflie. The
tracking law on top of PyFlyt's velocity loop is the usual one for following a trajectory:
the setpoint's velocity taken `LEAD_S` ahead (it makes up for the velocity loop's lag, so
corners and stops begin in time) plus `GAIN_PER_S` times the position error. What is modelled:
the drones' flight dynamics and their tracking error. What is not: the payload's mass and
the forces between it and its carriers (a payload follows its group kinematically, as in the
single-integrator world), downwash between drones, and wind.
"""

from __future__ import annotations

import contextlib

import numpy as np

from ..errors import UvrpError
from .world import quiet

#: PyFlyt's QuadX control rate (Hz); the world steps it this often per control step of the agents.
CONTROL_HZ = 120
#: Position error feedback of the tracking law (1/s).
GAIN_PER_S = 4.0
#: How far ahead on the setpoint's trajectory its velocity is taken (s).
LEAD_S = 0.25
#: PyFlyt's flight mode: ground-frame linear velocities and yaw rate.
VELOCITY_MODE = 6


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

            # The ground is where the plan has a drone standing: its body on the floor.
            start = np.array([[x, y, 0.0] for x, y in depots], dtype=float)
            self.av = Aviary(start_pos=start, start_orn=np.zeros_like(start), drone_type="quadx", render=gui,
                             np_random=np.random.default_rng(seed))
        self.av.set_mode(VELOCITY_MODE)
        if not solid:
            ids = [d.Id for d in self.av.drones]
            for i, a in enumerate(ids):
                for b in ids[i + 1:]:
                    self.av.setCollisionFilterPair(a, b, -1, -1, 0)
        box = self.av.createVisualShape(self.av.GEOM_BOX, halfExtents=[0.04, 0.04, 0.02],
                                        rgbaColor=[0.9, 0.5, 0.1, 1])
        self.payloads = [self.av.createMultiBody(0, -1, box, [x, y, 0.02]) for x, y in payloads]
        self._last = self.positions()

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

