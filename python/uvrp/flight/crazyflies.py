"""Worlds for `uvrp.sim.flight.fly` made of real Crazyflies (through cflib), or of nothing at
all for a dry run: the same agents, the same setpoints, the same flight loop as in simulation.

Why streamed setpoints and not the high-level commander's `go_to`: the coordination checks each
drone's trajectory against everyone's at every moment (`uvrp.coordination.safety`), so the drone
must fly that trajectory on time. `go_to` would fly its own smooth timing between waypoints,
which nobody checked. So each control step (40 Hz) sends a full-state setpoint: the position
on the trajectory and its velocity (taken `LEAD_S` ahead, as the quadrotor simulation does);
the Crazyflie's own controller tracks it. Positions come back from each Crazyflie's state
estimate in a log block at 20 Hz and go to the agents as in simulation.

Safety: before take-off every drone's battery is checked; every setpoint and every estimate is
checked against the geofence; a drone whose estimates stop for `LINK_TIMEOUT_S` (or whose link
cflib reports lost) ends the flight. However the flight ends (done, a fence crossed, a link
lost, Ctrl-C, any error), `close()` lands every drone it can still reach (`landing`) and cuts
its motors; a Crazyflie that hears nothing cuts its own motors after its commander timeout.
Ctrl-C is taken at the start of a control step, never inside cflib (`_catch_ctrl_c`).
"""

from __future__ import annotations

import contextlib
import logging
import math
import signal
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import UvrpError
from ..model import Problem
from .fleet import Fleet
from .landing import landing_trajectories

#: Velocity feed-forward lead (horizontal, vertical), as in `uvrp.sim.quadrotor`.
LEAD_S = (0.2, 0.05)
#: State estimate log period (ms): 20 Hz.
LOG_PERIOD_MS = 50
#: A drone whose estimates stop this long has lost its link.
LINK_TIMEOUT_S = 0.5
#: Below this battery voltage (V) a drone does not take off (a Crazyflie 2.x is full at 4.2 V).
MIN_BATTERY_V = 3.8
#: How long connecting the whole fleet may take.
CONNECT_TIMEOUT_S = 30.0
#: How long to wait for every drone's first estimate after connecting.
FIRST_ESTIMATE_S = 5.0


class FlightAbort(UvrpError):
    """The flight was ended for safety; every reachable drone was landed."""


@dataclass(frozen=True)
class Fence:
    """The box every setpoint and every estimate must stay in."""

    low: tuple[float, float, float]
    high: tuple[float, float, float]

    @staticmethod
    def around(problem: Problem, altitude_m: float, margin_m: float = 1.0) -> Fence:
        """The box around every depot, pickup and delivery, `margin_m` wider on each side (the
        planner's formations, sidesteps and detours go beyond the points themselves) and up to
        `margin_m` above `altitude_m`."""
        points = [d.depot for d in problem.drones] + [p for m in problem.missions for p in (m.pickup, m.delivery)]
        xs, ys = [p[0] for p in points], [p[1] for p in points]
        return Fence((min(xs) - margin_m, min(ys) - margin_m, -0.1),
                     (max(xs) + margin_m, max(ys) + margin_m, altitude_m + margin_m))

    def outside(self, p: Sequence[float]) -> bool:
        return any(not lo <= c <= hi for c, lo, hi in zip(p, self.low, self.high))


class Commands:
    """What a world sent to each drone, in order: (time since the flight began, kind, values)."""

    def __init__(self, n: int) -> None:
        self.sent: list[list[tuple[float, str, tuple]]] = [[] for _ in range(n)]

    def add(self, drone: int, t: float, kind: str, values: tuple = ()) -> None:
        self.sent[drone].append((round(t, 3), kind, values))

    def describe(self, drone: int) -> list[str]:
        """The drone's commands as lines; each run of setpoints along one straight move (one
        velocity) is one line, the stream's rate said once."""
        lines: list[str] = []
        run: list[tuple[float, str, tuple]] = []

        def flush() -> None:
            if run:
                (t0, _, (p0, v)), (t1, _, (p1, _)) = run[0], run[-1]
                lines.append(f"{t0:9.3f}-{t1:.3f} s  full_state x {_fmt(p0)} -> {_fmt(p1)}, v {_fmt(v)} "
                             f"({len(run)} setpoints)")
                run.clear()

        for t, kind, values in self.sent[drone]:
            if kind == "full_state":
                if run and not np.allclose(run[-1][2][1], values[1], atol=1e-3):
                    flush()
                run.append((t, kind, values))
                continue
            flush()
            lines.append(f"{t:9.3f} s        {kind} {' '.join(str(v) for v in values)}".rstrip())
        flush()
        return lines


def _fmt(v: Sequence[float]) -> str:
    return "(" + ", ".join(f"{c:.3f}" for c in v) + ")"


class _Streaming:
    """The part of a world that paces the flight loop in real time and records commands."""

    lead_s = LEAD_S

    def __init__(self, n: int, dt: float, fence: Fence, realtime: bool) -> None:
        self.dt, self.fence, self.realtime = dt, fence, realtime
        self.commands = Commands(n)
        self._t0: float | None = None
        self._steps = 0

    def now(self) -> float:
        return 0.0 if self._t0 is None else time.monotonic() - self._t0

    def _pace(self) -> None:
        """Waits for the next control step's moment (a dry run does not wait)."""
        if self._t0 is None:
            self._t0 = time.monotonic()
        self._steps += 1
        if self.realtime:
            delay = self._t0 + self._steps * self.dt - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def _check_fence(self, setpoints: np.ndarray, what: str) -> None:
        for k, p in enumerate(setpoints):
            if self.fence.outside(p):
                raise FlightAbort(f"drones[{k}]: {what} {_fmt(p)} is outside the geofence "
                                  f"{_fmt(self.fence.low)}-{_fmt(self.fence.high)}")

    def place_payload(self, mission: int, p: tuple[float, float, float]) -> None:
        pass  # payloads are real (or imagined): nothing to draw

    def note(self, kind: str, mission: int | None, drones: tuple[int, ...]) -> None:
        """A lift, drop or landing of the plan, recorded among the drones' commands (the group's
        members lift and drop together because they fly one trajectory, shifted)."""
        t = self._steps * self.dt if not self.realtime else self.now()
        for k in drones:
            self.commands.add(k, t, kind, () if mission is None else (f"mission {mission}",))


class DryRunWorld(_Streaming):
    """No radio: records what would be sent and moves each drone exactly to its setpoint."""

    def __init__(self, fleet: Fleet, problem: Problem, dt: float, fence: Fence, ground_m: float) -> None:
        super().__init__(problem.num_drones, dt, fence, realtime=False)
        self._pos = np.array([(*d.depot, ground_m) for d in problem.drones], dtype=float)
        for k, robot in enumerate(fleet.robots):
            for kind, values in _PREFLIGHT(robot.uri):
                self.commands.add(k, 0.0, kind, values)

    def follow(self, setpoints: np.ndarray, velocities: np.ndarray) -> None:
        self._check_fence(setpoints, "setpoint")
        t = self._steps * self.dt
        for k in range(len(setpoints)):
            self.commands.add(k, t, "full_state", (tuple(setpoints[k]), tuple(velocities[k])))
        self._pace()
        self._pos = setpoints.copy()

    def positions(self) -> np.ndarray:
        return self._pos.copy()

    def close(self) -> None:
        if getattr(self, "_closed", False):
            return
        self._closed = True
        t = self._steps * self.dt
        for k in range(len(self._pos)):
            self.commands.add(k, t, "stop")
            self.commands.add(k, t, "close_link")


def _PREFLIGHT(uri: str) -> list[tuple[str, tuple]]:  # noqa: N802 (a table, spelled as one)
    return [("connect", (uri,)), ("log_start", ("stateEstimate.x,y,z pm.vbat", f"{LOG_PERIOD_MS} ms")),
            ("check", (f"pm.vbat >= {MIN_BATTERY_V} V",)), ("param", ("stabilizer.estimator", 2)),
            ("param", ("kalman.resetEstimation", 1)), ("param", ("kalman.resetEstimation", 0))]


def _keep_cflib_quiet() -> None:
    """cflib logs a failed link as an error with its traceback, which with no logging set up
    goes to stderr (logging's last resort): three tracebacks before the command's one line.
    The flight says what failed itself. A NullHandler on cflib's logger is what a library
    does about that: the last resort is no longer used, and a program that sets up logging,
    before or after, still gets cflib's records."""
    log = logging.getLogger("cflib")
    if not any(isinstance(h, logging.NullHandler) for h in log.handlers):
        log.addHandler(logging.NullHandler())


def _first_cause(error: BaseException) -> str:
    """The first line of the error at the bottom of `error`'s chain: cflib's Swarm wraps each
    link's own error ("Cannot find a Crazyradio Dongle") in one that says only that a thread
    failed."""
    seen = set()
    while error.__cause__ is not None and id(error) not in seen:
        seen.add(id(error))
        error = error.__cause__
    lines = str(error).strip().splitlines()
    return lines[0] if lines else type(error).__name__


class CrazyflieWorld(_Streaming):
    """The fleet's Crazyflies, connected in parallel through cflib's `Swarm`."""

    def __init__(self, fleet: Fleet, problem: Problem, dt: float, fence: Fence, ground_m: float,
                 clearance_m: float, cache_dir: str | None = None) -> None:
        super().__init__(problem.num_drones, dt, fence, realtime=True)
        import cflib.crtp
        from cflib.crazyflie.swarm import CachedCfFactory, Swarm

        from . import udplink

        _keep_cflib_quiet()
        cflib.crtp.init_drivers()
        udplink.install()
        self._catch_ctrl_c()
        self.fleet, self.ground_m, self.clearance_m = fleet, ground_m, clearance_m
        self._index = {r.uri: k for k, r in enumerate(fleet.robots)}
        self._lock = threading.Lock()
        self._pos = np.array([(*d.depot, ground_m) for d in problem.drones], dtype=float)
        self._seen = [math.nan] * len(fleet.robots)
        self._vbat = [math.nan] * len(fleet.robots)
        self._lost: dict[int, str] = {}
        self._links: dict[int, object] = {}
        self._logs: list[object] = []
        self._swarm = Swarm([r.uri for r in fleet.robots], factory=CachedCfFactory(rw_cache=cache_dir))
        try:
            self._connect()
        except BaseException:
            self._release_ctrl_c()
            raise
        try:
            self._swarm.parallel_safe(self._prepare)
            self._wait_for_estimates()
            low = [(k, v) for k, v in enumerate(self._vbat) if not v >= MIN_BATTERY_V]
            if low:
                raise UvrpError("; ".join(f"drones[{k}] ({fleet.uri(k)}): battery {v:.2f} V, below {MIN_BATTERY_V} V"
                                          for k, v in low) + ": not taking off")
            self._check_interrupt()
        except BaseException:
            self._disconnect()
            self._release_ctrl_c()
            raise

    # -- Ctrl-C, taken at the start of a control step --------------------------------------

    def _catch_ctrl_c(self) -> None:
        """Ctrl-C becomes a flag that the next control step turns into KeyboardInterrupt. Raised
        at whatever point the main thread happens to be, it could leave one of cflib's locks
        held (a send interrupted half-way), and the landing that follows would wait on it."""
        self._interrupted = False
        self._previous_handler = None
        if threading.current_thread() is threading.main_thread():
            self._previous_handler = signal.signal(signal.SIGINT, self._on_ctrl_c)

    def _on_ctrl_c(self, signum, frame) -> None:
        self._interrupted = True

    def _check_interrupt(self) -> None:
        if self._interrupted:
            self._interrupted = False
            raise KeyboardInterrupt

    def _release_ctrl_c(self) -> None:
        if self._previous_handler is not None:
            signal.signal(signal.SIGINT, self._previous_handler)
            self._previous_handler = None

    # -- setting up (in parallel, one thread per Crazyflie) ----------------------------------

    def _connect(self) -> None:
        """Opens every link in parallel. cflib waits for ever for a Crazyflie that stops answering
        half-way through connecting (a lost reply is not asked again over UDP), so the wait is
        bounded here."""
        failure: list[BaseException] = []

        def run() -> None:
            try:
                self._swarm.open_links()
            except Exception as e:  # cflib raises bare Exceptions on connection failures
                failure.append(e)

        opener = threading.Thread(target=run, daemon=True)
        opener.start()
        opener.join(CONNECT_TIMEOUT_S)
        if opener.is_alive() or failure:
            why = f"({_first_cause(failure[0])})" if failure else f"(not connected within {CONNECT_TIMEOUT_S:g} s)"
            with contextlib.suppress(Exception):
                self._swarm.close_links()
            raise UvrpError(f"fleet: could not connect every Crazyflie {why}")

    def _prepare(self, scf) -> None:
        from cflib.crazyflie.log import LogConfig

        k = self._index[scf.cf.link_uri]
        self._links[k] = scf
        self.commands.add(k, 0.0, "connect", (scf.cf.link_uri,))
        scf.cf.connection_lost.add_callback(lambda uri, msg, k=k: self._lose(k, f"cflib: {msg}"))
        log = LogConfig(name="uvrp", period_in_ms=LOG_PERIOD_MS)
        for name in ("stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "pm.vbat"):
            log.add_variable(name, "float")
        log.data_received_cb.add_callback(lambda ts, data, conf, k=k: self._estimate(k, data))
        scf.cf.log.add_config(log)
        log.start()
        self._logs.append(log)
        self.commands.add(k, 0.0, "log_start", ("stateEstimate.x,y,z pm.vbat", f"{LOG_PERIOD_MS} ms"))
        for name, value in (("stabilizer.estimator", 2), ("kalman.resetEstimation", 1),
                            ("kalman.resetEstimation", 0)):
            scf.cf.param.set_value(name, value)
            self.commands.add(k, 0.0, "param", (name, value))

    def _estimate(self, k: int, data: dict) -> None:
        with self._lock:
            self._pos[k] = (data["stateEstimate.x"], data["stateEstimate.y"], data["stateEstimate.z"])
            self._vbat[k] = data["pm.vbat"]
            self._seen[k] = time.monotonic()

    def _lose(self, k: int, why: str) -> None:
        with self._lock:
            self._lost.setdefault(k, why)

    def _wait_for_estimates(self) -> None:
        deadline = time.monotonic() + FIRST_ESTIMATE_S
        while time.monotonic() < deadline:
            with self._lock:
                if not any(math.isnan(s) for s in self._seen):
                    return
            time.sleep(0.01)
        missing = [k for k, s in enumerate(self._seen) if math.isnan(s)]
        raise UvrpError("; ".join(f"drones[{k}] ({self.fleet.uri(k)})" for k in missing)
                        + f": no state estimate within {FIRST_ESTIMATE_S:g} s of connecting")

    # -- the flight loop's world interface ---------------------------------------------------

    def follow(self, setpoints: np.ndarray, velocities: np.ndarray) -> None:
        self._check_interrupt()
        self._check_links()
        self._check_fence(setpoints, "setpoint")
        self._check_fence(self.positions(), "estimate")
        t = self.now()
        for k, scf in sorted(self._links.items()):
            self._send(scf, setpoints[k], velocities[k])
            self.commands.add(k, t, "full_state", (tuple(setpoints[k]), tuple(velocities[k])))
        self._pace()

    def positions(self) -> np.ndarray:
        with self._lock:
            return self._pos.copy()

    def _check_links(self) -> None:
        now = time.monotonic()
        with self._lock:
            for k, seen in enumerate(self._seen):
                if now - seen > LINK_TIMEOUT_S:
                    self._lost.setdefault(k, f"no state estimate for {LINK_TIMEOUT_S:g} s")
            lost = dict(self._lost)
        if lost:
            raise FlightAbort("; ".join(f"drones[{k}] ({self.fleet.uri(k)}): link lost ({why})"
                                        for k, why in sorted(lost.items()))
                              + ": landing the others")

    @staticmethod
    def _send(scf, p: Sequence[float], v: Sequence[float]) -> None:
        scf.cf.commander.send_full_state_setpoint(list(map(float, p)), list(map(float, v)), [0.0, 0.0, 0.0],
                                                  [0.0, 0.0, 0.0, 1.0], 0.0, 0.0, 0.0)

    # -- the end, however it comes -----------------------------------------------------------

    def close(self) -> None:
        """Lands every drone still reachable and cuts its motors, then disconnects. Ctrl-C is
        only noted meanwhile (an interrupted landing would leave drones in the air). Closing
        twice does nothing the second time."""
        if getattr(self, "_closed", False):
            return
        self._closed = True
        try:
            with self._lock:
                reachable = {k: scf for k, scf in self._links.items() if k not in self._lost}
            self._land(reachable)
        finally:
            self._disconnect()
            self._release_ctrl_c()

    def _land(self, links: dict[int, object]) -> None:
        if not links:
            return
        here = self.positions()
        ways = landing_trajectories({k: tuple(here[k]) for k in links}, self.ground_m, self.clearance_m)
        end = max(tr.end for tr in ways.values())
        start = time.monotonic()
        t = 0.0
        while t <= end + self.dt:
            for k, tr in ways.items():
                with contextlib.suppress(Exception):
                    p = tr.at(t)
                    v = np.subtract(tr.at(t + self.dt), p) / self.dt
                    self._send(links[k], p, v)
                    self.commands.add(k, self.now(), "land", (tuple(round(c, 3) for c in p),))
            t += self.dt
            time.sleep(max(0.0, start + t - time.monotonic()))
        for k, scf in links.items():
            with contextlib.suppress(Exception):
                scf.cf.commander.send_stop_setpoint()
                self.commands.add(k, self.now(), "stop")

    def _disconnect(self) -> None:
        for log in self._logs:
            with contextlib.suppress(Exception):
                log.stop()
        with contextlib.suppress(Exception):
            self._swarm.close_links()
        for k in range(len(self.fleet.robots)):
            self.commands.add(k, self.now(), "close_link")
