"""The PyBullet world: Crazyflie-sized bodies driven as single integrators (a velocity command
per step, integrated by PyBullet with gravity off and no damping), and payload boxes that follow
their group while lifted. `uvrp.sim.quadrotor` is the same world with quadrotor dynamics."""

from __future__ import annotations

import contextlib
import os
import sys

import numpy as np

from .. import interrupts
from ..errors import UvrpError
from ..limits import finite, shown
from . import crazyflie

Point3 = tuple[float, float, float]
#: Longest lead a world may ask for (its setpoints' velocity this far ahead).
MAX_LEAD_S = 10.0


@contextlib.contextmanager
def quiet(*fds: int):
    """Silences file descriptors (from C too): pybullet writes its build time to stderr on
    import, and PyFlyt's Aviary writes escape codes to stdout."""
    fds = fds or (2,)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    devnull = os.open(os.devnull, os.O_WRONLY)
    real_stderr = saved[fds.index(2)] if 2 in fds else 2
    try:
        for fd in fds:
            os.dup2(devnull, fd)
        with interrupts.stderr_moved(real_stderr):
            yield
    finally:
        sys.stdout.flush()
        for fd, copy in zip(fds, saved):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


class World:
    def __init__(self, depots: list[tuple[float, float]], payloads: list[tuple[float, float]], dt: float,
                 gui: bool = False, solid: bool = True, substeps: int = 1) -> None:
        """`solid=False`: drones pass through each other (for runs that ignore each other).
        `substeps`: the most pieces a control step of `dt` may be flown in (`pieces`, and
        `sim.config.MAX_SUBSTEPS`)."""
        self.substeps, self.control_dt = substeps, dt
        with quiet():
            import pybullet as pb

            self.pb = pb
            self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        pb = self.pb
        pb.setGravity(0, 0, 0, physicsClientId=self.client)
        pb.setTimeStep(dt, physicsClientId=self.client)
        shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=crazyflie.RADIUS_M, physicsClientId=self.client)
        look = pb.createVisualShape(pb.GEOM_SPHERE, radius=crazyflie.RADIUS_M, rgbaColor=[0.2, 0.4, 0.9, 1],
                                    physicsClientId=self.client)
        self.drones = []
        for x, y in depots:
            body = pb.createMultiBody(crazyflie.MASS_KG, shape, look, [x, y, crazyflie.RADIUS_M],
                                      physicsClientId=self.client)
            # No damping, and never "asleep": a hovering drone must answer its next command.
            pb.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0,
                              activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=self.client)
            self.drones.append(body)
        if not solid:
            for i, a in enumerate(self.drones):
                for b in self.drones[i + 1:]:
                    pb.setCollisionFilterPair(a, b, -1, -1, 0, physicsClientId=self.client)
        box = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[0.04, 0.04, 0.02], rgbaColor=[0.9, 0.5, 0.1, 1],
                                   physicsClientId=self.client)
        # Payloads are visual only: they never collide, and follow their group kinematically.
        self.payloads = [pb.createMultiBody(0, -1, box, [x, y, 0.02], physicsClientId=self.client)
                         for x, y in payloads]

        self.dt = dt

    #: A single integrator needs no velocity ahead of its setpoint (horizontal, vertical lead).
    lead_s = (0.0, 0.0)

    def pieces(self, k: int) -> None:
        """The next control steps are flown in k calls of `follow`, each `dt / k` long."""
        if self.control_dt / k != self.dt:
            self.dt = self.control_dt / k
            self.pb.setTimeStep(self.dt, physicsClientId=self.client)

    def follow(self, setpoints: np.ndarray, velocities: np.ndarray) -> None:
        """One control step (or piece of one): each drone reaches its setpoint (an (n, 3) array)
        at its end (the velocity that gets it there; `velocities` is for worlds with dynamics)."""
        velocities = ((np.asarray(setpoints, dtype=float) - self.positions()) / self.dt).tolist()
        for body, v in zip(self.drones, velocities):
            self.pb.resetBaseVelocity(body, v, [0, 0, 0], physicsClientId=self.client)
        self.pb.stepSimulation(physicsClientId=self.client)

    def positions(self) -> np.ndarray:
        return np.array([self.position(k) for k in range(len(self.drones))])

    def position(self, drone: int) -> Point3:
        return tuple(self.pb.getBasePositionAndOrientation(self.drones[drone], physicsClientId=self.client)[0])

    def place(self, drone: int, p: Point3) -> None:
        self.pb.resetBasePositionAndOrientation(self.drones[drone], list(p), [0, 0, 0, 1],
                                                physicsClientId=self.client)

    def place_payload(self, mission: int, p: Point3) -> None:
        self.pb.resetBasePositionAndOrientation(self.payloads[mission], list(p), [0, 0, 0, 1],
                                                physicsClientId=self.client)

    def close(self) -> None:
        with contextlib.suppress(Exception), quiet():
            self.pb.disconnect(physicsClientId=self.client)


class CheckedWorld:
    """A world handed to `simulate` by its caller, held to what the flight loop needs of one:
    `follow(setpoints, velocities)`, `positions()` (an (n, 3) array), `place_payload(mission,
    point)`, `close()`, and `lead_s` (horizontal and vertical lead, seconds); `note(kind,
    mission, drones)` if it has it. What it answers is checked as it answers, so a faulty world
    ends the flight with a `UvrpError` naming the method instead of corrupting it."""

    def __init__(self, world, drones: int) -> None:
        for name in ("follow", "positions", "place_payload", "close"):
            if not callable(getattr(world, name, None)):
                raise UvrpError(f"world: must have a method {name}() (see uvrp.sim.world.CheckedWorld), "
                                f"{type(world).__name__} has not")
        lead = getattr(world, "lead_s", None)
        if not isinstance(lead, (tuple, list)) or len(lead) != 2 \
                or any(finite(x) is None or not 0.0 <= finite(x) <= MAX_LEAD_S for x in lead):
            raise UvrpError(f"world.lead_s: must be a pair of seconds in [0, {MAX_LEAD_S:g}] (horizontal, "
                            f"vertical), got {shown(lead)}")
        self.world, self.drones = world, drones
        self.lead_s = (finite(lead[0]), finite(lead[1]))
        if callable(getattr(world, "note", None)):
            self.note = world.note

    def follow(self, setpoints: np.ndarray, velocities: np.ndarray) -> None:
        self.world.follow(setpoints, velocities)

    def positions(self) -> np.ndarray:
        answer = self.world.positions()
        try:
            out = np.array(answer, dtype=float)
        except (TypeError, ValueError, OverflowError):
            out = None
        if out is None or out.shape != (self.drones, 3) or not np.isfinite(out).all():
            raise UvrpError(f"world.positions(): must return a ({self.drones}, 3) array of finite coordinates, got "
                            f"{shown(answer)}")
        return out

    def place_payload(self, mission: int, p: Point3) -> None:
        self.world.place_payload(mission, p)

    def close(self) -> None:
        self.world.close()
