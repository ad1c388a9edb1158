"""The PyBullet world: Crazyflie-sized bodies driven as single integrators (a velocity command
per step, integrated by PyBullet with gravity off and no damping), and payload boxes that follow
their group while lifted."""

from __future__ import annotations

import contextlib
import os
import sys

from . import crazyflie

Point3 = tuple[float, float, float]


@contextlib.contextmanager
def _quiet_import():
    # pybullet writes its build time to stderr (fd 2, from C) on import.
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


class World:
    def __init__(self, depots: list[tuple[float, float]], payloads: list[tuple[float, float]], dt: float,
                 gui: bool = False, solid: bool = True) -> None:
        """`solid=False`: drones pass through each other (for runs that ignore each other)."""
        with _quiet_import():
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

    def command(self, drone: int, velocity: Point3) -> None:
        self.pb.resetBaseVelocity(self.drones[drone], list(velocity), [0, 0, 0], physicsClientId=self.client)

    def step(self) -> None:
        self.pb.stepSimulation(physicsClientId=self.client)

    def position(self, drone: int) -> Point3:
        return tuple(self.pb.getBasePositionAndOrientation(self.drones[drone], physicsClientId=self.client)[0])

    def place(self, drone: int, p: Point3) -> None:
        self.pb.resetBasePositionAndOrientation(self.drones[drone], list(p), [0, 0, 0, 1],
                                                physicsClientId=self.client)

    def place_payload(self, mission: int, p: Point3) -> None:
        self.pb.resetBasePositionAndOrientation(self.payloads[mission], list(p), [0, 0, 0, 1],
                                                physicsClientId=self.client)

    def close(self) -> None:
        with contextlib.suppress(Exception), _quiet_import():
            self.pb.disconnect(physicsClientId=self.client)
