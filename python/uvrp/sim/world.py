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
#: Largest coordinate a world may report: beyond it a float's spacing nears the margin's scale.
MAX_COORDINATE_M = 1e9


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
    `follow(setpoints, velocities)`, `positions()` (an (n, 3) array of real numbers within
    `MAX_COORDINATE_M`), `place_payload(mission, point)`, `close()`, and `lead_s` (horizontal and
    vertical lead, seconds); `note(kind, mission, drones)` if it has it. What it answers is
    checked as it answers: a faulty world ends the flight with a `UvrpError` naming the method
    (its own `UvrpError`s, such as a flight abort, pass as they are)."""

    def __init__(self, world, drones: int) -> None:
        for name in ("follow", "positions", "place_payload", "close"):
            if not callable(_attribute(world, name)):
                raise UvrpError(f"world: must have a method {name}() (see uvrp.sim.world.CheckedWorld), "
                                f"{type(world).__name__} has not")
        lead = _attribute(world, "lead_s")
        if not isinstance(lead, (tuple, list)) or len(lead) != 2 \
                or any(finite(x) is None or not 0.0 <= finite(x) <= MAX_LEAD_S for x in lead):
            raise UvrpError(f"world.lead_s: must be a pair of seconds in [0, {MAX_LEAD_S:g}] (horizontal, "
                            f"vertical), got {shown(lead)}")
        self.world, self.drones = world, drones
        self.lead_s = (finite(lead[0]), finite(lead[1]))
        if callable(_attribute(world, "note")):
            self.note = lambda *args: self._call("note", *args)

    def _call(self, name: str, *args):
        try:
            return getattr(self.world, name)(*args)
        except UvrpError:
            raise
        except Exception as e:  # noqa: BLE001 - the caller's world, whatever it raises
            raise UvrpError(f"world.{name}(): raised {type(e).__name__}: {e}") from e

    def follow(self, setpoints: np.ndarray, velocities: np.ndarray) -> None:
        self._call("follow", setpoints, velocities)

    def positions(self) -> np.ndarray:
        answer = self._call("positions")
        out = None
        if not np.ma.isMaskedArray(answer):
            try:
                raw = np.asarray(answer)
                if raw.dtype.kind in "iuf":  # real numbers: not bools, strings, complex or objects
                    out = raw.astype(float)
                elif raw.dtype.kind == "O" and all(type(c) in (int, float) for c in raw.ravel()):
                    out = raw.astype(float)  # ragged-free lists of Python numbers
            except Exception:  # noqa: BLE001 - whatever the answer's conversion raises
                out = None
        if out is None or out.shape != (self.drones, 3) or not (np.abs(out) <= MAX_COORDINATE_M).all():
            raise UvrpError(f"world.positions(): must return a ({self.drones}, 3) array of real coordinates within "
                            f"{MAX_COORDINATE_M:g} m, got {shown(answer)}")
        return out

    def place_payload(self, mission: int, p: Point3) -> None:
        self._call("place_payload", mission, p)

    def close(self) -> None:
        self._call("close")


def _attribute(world, name: str):
    """`world.name`, or None if it has none or reading it raises."""
    try:
        return getattr(world, name, None)
    except Exception:  # noqa: BLE001 - a property of the caller's world, whatever it raises
        return None
