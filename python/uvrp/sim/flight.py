"""The flight loop: agents (`uvrp.coordination.agent`) fly a plan in the PyBullet world.

The world is the only place that knows every position. Each control step it hands the bus's
due messages to their receivers, lets every agent plan and publish, moves each drone towards the
setpoint its agent asks for (a single integrator: the velocity that reaches it in one step; or
a quadrotor, `quadrotor`), hands each agent its drone's position (its state estimate), and
measures what the agents cannot: separation, jams, distance flown. Payloads follow their
group from the pickup the group's leader reports to the drop.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..coordination.agent import Agent
from ..coordination.legs import legs as plan_legs
from ..coordination.protocol import Bus
from ..model import Problem, Solution
from . import crazyflie
from .config import SimConfig
from .jams import JamMonitor
from .quadrotor import QuadrotorWorld, lead_velocity
from .world import World

#: How often (simulated s) the jam monitor samples the agents.
JAM_SAMPLE_S = 0.1


@dataclass
class Record:
    """What the world saw."""

    clock: float = 0.0
    delivered: int = 0
    flown: list[float] = field(default_factory=list)
    collisions: int = 0
    min_separation: float = math.inf
    frames: list[dict] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    stopped: str = ""
    """Why the run ended before every drone was home ('' if it did not)."""


def fly(problem: Problem, solution: Solution, cfg: SimConfig, seed: int,
        on_second: Callable[[float], None] | None = None,
        world=None) -> tuple[Record, list[Agent], Bus, JamMonitor]:
    """`world`: where the drones are (default: the simulated world of `cfg.dynamics`); real
    Crazyflies are one (`uvrp.flight`). It is closed however the flight ends."""
    n = problem.num_drones
    air = cfg.airspace()
    legs = plan_legs(problem, solution)
    agents = [Agent(k, problem, solution, legs, air, cfg.agent()) for k in range(n)]
    bus = Bus(n, cfg.latency_s, cfg.drop_rate, seed)
    world = _world(problem, cfg, seed) if world is None else world
    substeps = world.substeps if isinstance(world, World) else 1
    rec = Record(flown=[0.0] * n)
    jams = JamMonitor()
    member_of: list[int | None] = [None] * n
    groups: dict[int, tuple[int, ...]] = {}
    same_group = np.zeros((n, n), dtype=bool)
    upper = np.triu(np.ones((n, n), dtype=bool), 1)
    colliding: set[tuple[int, int]] = set()
    log_every = max(1, round(1.0 / (cfg.log_rate_hz * cfg.dt)))
    jam_every = max(1, round(JAM_SAMPLE_S / cfg.dt))
    second_every = max(1, round(1.0 / cfg.dt))
    last_change, last_known = 0.0, -1
    step = 0
    try:
        pos = world.positions()
        while True:
            t = step * cfg.dt
            for receiver, message in bus.due(t):
                agents[receiver].receive(t, message)
            for a in agents:
                out, events = a.step(t)
                for m in out:
                    bus.publish(t, m)
                for when, kind, mission, drones in events:
                    _event(rec, world, pos, member_of, groups, when, kind, mission, drones, problem)
                    same_group = _groups_matrix(member_of)
            if step % log_every == 0:
                _frame(rec, t, pos, member_of)
            known = sum(a.known for a in agents)
            if known != last_known:
                last_known, last_change = known, t
            failed = next((a.failure for a in agents if a.failure), None)
            if failed:
                rec.stopped = f"planning failed: {failed}"
                break
            if all(a.finished(t) for a in agents):
                break
            if cfg.max_time_s is not None and t >= cfg.max_time_s:
                rec.stopped = f"time cap of {cfg.max_time_s:.0f} s reached"
                break
            if known < n * len(legs) and t - last_change > cfg.watchdog_s:
                rec.stopped = f"no leg was planned for {cfg.watchdog_s:.0f} s (the bus lost every re-sending?)"
                break
            # Every drone follows its agent's setpoint one step ahead (with the setpoint's
            # velocity, for a world with dynamics); a single integrator in `substeps` straight
            # pieces, so that they cut the plan's corners within the margin.
            velocity = _velocities(agents, t, cfg.dt, world.lead_s)
            step += 1
            rec.clock = step * cfg.dt
            # Substeps only where they are needed: a step whose setpoints all move straight (most
            # of them) is flown exactly in one.
            pieces = substeps if substeps > 1 and 2 * max(a.chord_error(t, t + cfg.dt) for a in agents) > cfg.margin \
                else 1
            if substeps > 1:
                world.pieces(pieces)
            track = [pos]
            for j in range(1, pieces + 1):
                world.follow(np.array([a.setpoint(t + cfg.dt * j / pieces) for a in agents]), velocity)
                track.append(world.positions())
            track = np.array(track)
            pos = track[-1]
            moved = np.linalg.norm(np.diff(track, axis=0), axis=2).sum(axis=0)
            for k in range(n):
                rec.flown[k] += float(moved[k])
            _separation(rec, track, same_group, upper, colliding, cfg.safety_m)
            for k, a in enumerate(agents):
                a.observe(t + cfg.dt, pos[k])
            for mission, group in groups.items():
                centre = pos[list(group)].mean(axis=0)
                world.place_payload(mission, (float(centre[0]), float(centre[1]), float(centre[2]) - 0.08))
            if step % jam_every == 0:
                jams.update(rec.clock, {f"d{k}": ((float(pos[k][0]), float(pos[k][1])), agents[k].goal(rec.clock))
                                        for k in range(n)})
            if on_second is not None and step % second_every == 0:
                on_second(rec.clock)
    except BaseException:
        with contextlib.suppress(Exception):  # what ended the flight is what to report
            world.close()
        raise
    world.close()
    _frame(rec, rec.clock, pos, member_of, final=True)
    return rec, agents, bus, jams


def _velocities(agents: list[Agent], t: float, dt: float, lead: tuple[float, float]) -> np.ndarray:
    """Each setpoint's velocity `lead` (horizontal, vertical) seconds ahead, an (n, 3) array."""
    if lead == (0.0, 0.0):  # a world without dynamics (every step of the default simulator)
        return np.zeros((len(agents), 3))
    return np.array([lead_velocity(a.setpoint, t, dt, lead) for a in agents]).reshape(len(agents), 3)


def _world(problem: Problem, cfg: SimConfig, seed: int):
    depots, payloads = [d.depot for d in problem.drones], [ms.pickup for ms in problem.missions]
    if cfg.dynamics == "quadrotor":
        return QuadrotorWorld(depots, payloads, cfg.dt, cfg.gui, solid=cfg.interaction, seed=seed)
    return World(depots, payloads, cfg.dt, cfg.gui, solid=cfg.interaction, substeps=cfg.substeps(problem.speed))


def _event(rec: Record, world: World, pos, member_of, groups, when: float, kind: str, mission: int | None,
           drones: tuple[int, ...], problem: Problem) -> None:
    if kind == "pickup":
        groups[mission] = drones
        for k in drones:
            member_of[k] = mission
    elif kind == "drop":
        groups.pop(mission, None)
        for k in drones:
            member_of[k] = None
        rec.delivered += 1
        x, y = problem.missions[mission].delivery
        world.place_payload(mission, (x, y, 0.02))
    note = getattr(world, "note", None)  # a real world records the lifts and drops with its commands
    if note is not None:
        note(kind, mission, drones)
    entry = {"t": round(when, 3), "kind": kind}
    if mission is not None:
        entry["mission"] = mission
    entry.update({"drones": list(drones)} if len(drones) > 1 or kind in ("pickup", "drop") else {"drone": drones[0]})
    rec.events.append(entry)


def _groups_matrix(member_of: list[int | None]) -> np.ndarray:
    m = np.array([-1 if g is None else g for g in member_of])
    return (m[:, None] == m[None, :]) & (m[:, None] >= 0)


def _separation(rec: Record, track: np.ndarray, same_group: np.ndarray, upper: np.ndarray, colliding: set,
                safety: float) -> None:
    """Smallest distance between two airborne drones outside one group over one control step,
    whose positions `track` ((k + 1, n, 3): its start and its k substeps' ends) each drone joins
    by straight moves (what a single integrator flies; for a quadrotor an approximation); a
    collision is counted once per pair each time it comes closer than the safety distance."""
    airborne = (track[:, :, 2] > crazyflie.RADIUS_M + 0.02).all(axis=0)
    i, j = np.nonzero(upper & airborne[:, None] & airborne[None, :] & ~same_group)
    if not len(i):
        return
    d0 = track[:-1, i] - track[:-1, j]  # (k, pairs, 3) at the start of each piece
    w = track[1:, i] - track[1:, j] - d0
    w2 = (w * w).sum(axis=2)
    tau = np.clip(-(d0 * w).sum(axis=2) / np.maximum(w2, 1e-300), 0.0, 1.0)
    d = np.sqrt(((d0 + tau[:, :, None] * w) ** 2).sum(axis=2)).min(axis=0)
    rec.min_separation = min(rec.min_separation, float(d.min()))
    close = np.nonzero(d < safety)[0]
    now = {(int(i[c]), int(j[c])): float(d[c]) for c in close}
    for pair in sorted(set(now) - colliding):
        rec.collisions += 1
        rec.events.append({"t": round(rec.clock, 3), "kind": "collision", "drones": list(pair),
                           "distance_m": round(now[pair], 4)})
    colliding.clear()
    colliding.update(now)


def _frame(rec: Record, t: float, pos: np.ndarray, member_of: list[int | None], final: bool = False) -> None:
    if final and rec.frames and rec.frames[-1]["t"] >= round(t, 3):
        return
    rec.frames.append({"t": round(t, 3), "positions": [[round(float(c), 4) for c in p] for p in pos],
                       "groups": list(member_of)})
