"""Simulation: fly a plan in PyBullet with decentralised prioritised planning in space-time
(`uvrp.coordination`), and compare what happened with what the plan predicted."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from ..coordination import detour
from ..coordination.legs import legs as plan_legs
from ..coordination.safety import check_conditions
from ..errors import UvrpError
from ..evaluation import evaluate
from ..io import problem_to_dict, write_json
from ..limits import MAX_SEED, check_int
from ..callbacks import check_callback
from ..model import Problem, Solution, check_plan
from .config import MAX_PATH_SAMPLES, MAX_SIM_TIME_S, SimConfig
from .flight import fly
from .jams import summary as jam_summary
from .world import CheckedWorld

__all__ = ["MAX_SIM_TIME_S", "SimConfig", "SimReport", "SimResult", "simulate"]

LOG_FORMAT = "uvrp-simlog/1"


@dataclass(frozen=True)
class SimReport:
    missions: int
    delivered: int
    predicted_distance_m: float
    actual_distance_m: float
    predicted_time_s: float
    actual_time_s: float
    collisions: int
    min_separation_m: float
    """Smallest distance between two airborne drones not flying in one group (inf if never two)."""
    plans: int
    fallbacks: int
    """Legs that needed the vertical climbs and descents of the liveness argument."""
    late_plans: int
    """Plans that reached a drone after they took effect for it (the protocol's bound broken)."""
    messages_sent: int
    messages_dropped: int
    planning_time_s: float
    """Wall time the agents spent planning (the simulation charges `plan_budget_s` per plan)."""
    planning_max_s: float
    """The longest single plan (wall time), to set `plan_budget_s` against."""
    deadlock: bool
    deadlock_reason: str
    wall_time_s: float
    jams_cleared: int = 0
    """Agents that made no progress towards their flight's goal for 5 s and then did (`jams`)."""
    jam_time_lost_s: float = 0.0
    jams_fatal: int = 0
    """Agents still jammed when the run ended."""
    livelocks: int = 0
    """Jams during which the agent still flew more than a metre (climbs, loops, detours)."""
    dynamics: str = "integrator"
    tracking_error_mean_m: float = 0.0
    """Mean distance of an airborne drone from its setpoint (0 for the single integrator)."""
    tracking_error_max_m: float = 0.0
    margin_m: float = 0.0
    """The clearance's margin the run planned with (twice the largest tracking error it covers)."""
    settle_s: float = 0.0
    """Least hover at each pickup and drop (the prediction includes it)."""

    @property
    def time_error(self) -> float:
        return self.actual_time_s / self.predicted_time_s - 1 if self.predicted_time_s else 0.0

    @property
    def distance_error(self) -> float:
        return self.actual_distance_m / self.predicted_distance_m - 1 if self.predicted_distance_m else 0.0

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.actual_time_s / self.wall_time_s if self.wall_time_s else math.inf

    def summary(self) -> str:
        ok = "no deadlock" if not self.deadlock else f"DEADLOCK: {self.deadlock_reason}"
        ok += (f"; jams: {self.jams_cleared} cleared ({self.jam_time_lost_s:.1f} s lost), {self.jams_fatal} fatal, "
               f"{self.livelocks} livelocks")
        return "\n".join([
            f"payloads delivered: {self.delivered}/{self.missions}; collisions: {self.collisions}; "
            f"minimum separation {self.min_separation_m:.3f} m; {ok}",
            f"time:     predicted {self.predicted_time_s:8.2f} s, actual {self.actual_time_s:8.2f} s "
            f"({100 * self.time_error:+.1f}%)",
            f"distance: predicted {self.predicted_distance_m:8.2f} m, actual {self.actual_distance_m:8.2f} m "
            f"({100 * self.distance_error:+.1f}%, includes take-off and landing)",
            f"dynamics: {self.dynamics}; tracking error mean {1000 * self.tracking_error_mean_m:.0f} mm, "
            f"max {1000 * self.tracking_error_max_m:.0f} mm (margin {1000 * self.margin_m:.0f} mm covers "
            f"{500 * self.margin_m:.0f} mm); hover at each pickup and drop at least {self.settle_s:g} s",
            f"planning: {self.plans} legs ({self.fallbacks} with vertical climbs), {self.late_plans} late, "
            f"{self.planning_time_s:.2f} s (longest {1000 * self.planning_max_s:.0f} ms); messages "
            f"{self.messages_sent} sent, {self.messages_dropped} dropped; simulated {self.realtime_factor:.1f}x "
            f"faster than real time",
        ])


@dataclass(frozen=True)
class SimResult:
    report: SimReport
    log: dict

    def write_log(self, path: str | Path) -> Path:
        return write_json(path, self.log)


def simulate(problem: Problem, solution: Solution, config: SimConfig = SimConfig(), seed: int = 0,
             progress: Callable[[float, float], None] | None = None, world=None) -> SimResult:
    """Flies `solution` in a headless PyBullet world (config.gui for a window), with the drones'
    dynamics of `config.dynamics`. Refuses, before
    flying, a problem outside the conditions of `uvrp.coordination.safety`.
    `progress(simulated_s, predicted_s)` is called about once per simulated second; it only
    reports (what it returns is ignored: a flight is not left half-flown). `world`:
    fly in this world instead (`uvrp.flight`: real Crazyflies, or a dry run; what it must do:
    `uvrp.sim.world.CheckedWorld`). It is closed however the flight ends; refused before the
    flight began, it is left to the caller, as it was given."""
    seed = check_int("seed", seed, 0, MAX_SEED)
    check_plan(problem, solution)
    if not isinstance(config, SimConfig):
        raise UvrpError(f"config: must be a uvrp.sim.SimConfig, got {type(config).__name__}")
    check_callback(progress, "progress")
    dynamics = config.dynamics if world is None else type(world).__name__
    if world is not None:
        world = CheckedWorld(world, problem.num_drones)
    problem = config.flown(problem)
    check_conditions(problem, config.airspace())
    predicted = evaluate(problem, solution).objective
    if predicted.time > MAX_SIM_TIME_S / 3:
        raise UvrpError(f"simulate: the plan takes {predicted.time:.0f} s (predicted); the simulator flies plans "
                        f"of at most {MAX_SIM_TIME_S / 3:.0f} s")
    samples = predicted.distance / config.step_m
    if samples > MAX_PATH_SAMPLES:
        raise UvrpError(f"simulate: the plan flies {predicted.distance:.4g} m, {samples:.3g} path samples at step_m = "
                        f"{config.step_m:g} m; the simulator takes at most {MAX_PATH_SAMPLES:,} (a larger step_m "
                        "samples less)")
    if world is None:
        config.substeps(problem.speed)  # refuses a flight the margin cannot cover
    detour.seed(seed)
    cfg = config
    if cfg.max_time_s is None:  # each leg waits for the one before it to take effect, at least
        waits = len(plan_legs(problem, solution)) * cfg.commit_s
        cfg = SimConfig(**{**asdict(cfg), "max_time_s": min(3 * predicted.time + 120 + waits, MAX_SIM_TIME_S)})
    clock = time.perf_counter()
    rec, agents, bus, monitor = fly(problem, solution, cfg, seed,
                                    None if progress is None else (lambda t: progress(t, predicted.time)), world)
    jams = monitor.finish(rec.clock)
    wall = time.perf_counter() - clock
    report = SimReport(
        missions=problem.num_missions,
        delivered=rec.delivered,
        predicted_distance_m=predicted.distance,
        actual_distance_m=sum(rec.flown),
        predicted_time_s=predicted.time,
        actual_time_s=rec.clock,
        collisions=rec.collisions,
        min_separation_m=rec.min_separation,
        plans=sum(a.plans for a in agents),
        fallbacks=sum(a.fallbacks for a in agents),
        late_plans=sum(a.late for a in agents),
        messages_sent=bus.sent,
        messages_dropped=bus.dropped,
        planning_time_s=sum(a.compute_s for a in agents),
        planning_max_s=max((a.compute_max_s for a in agents), default=0.0),
        deadlock=bool(rec.stopped),
        deadlock_reason=rec.stopped,
        wall_time_s=wall,
        **jam_summary(jams),
        dynamics=dynamics,
        tracking_error_mean_m=sum(a.tracking_sum_m for a in agents) / max(1, sum(a.tracking_samples for a in agents)),
        tracking_error_max_m=max((a.tracking_max_m for a in agents), default=0.0),
        margin_m=cfg.margin,
        settle_s=cfg.settle,
    )
    paths = [{"t": 0.0, "agent": f"d{a.drone}",
              "points": [[round(p[0], 3), round(p[1], 3)] for p in a.view.tracks[a.drone].points]} for a in agents]
    log = {
        "format": LOG_FORMAT,
        "problem": problem_to_dict(problem),
        "solution": {"order": list(solution.order), "drones": [list(g) for g in solution.drones]},
        "config": asdict(cfg),
        "seed": seed,
        "frames": rec.frames,
        "events": sorted(rec.events, key=lambda e: e["t"]),
        "paths": paths,
        "jams": [asdict(j) for j in jams],
        "summary": {**asdict(report), "min_separation_m": None if math.isinf(report.min_separation_m)
                    else report.min_separation_m},
    }
    return SimResult(report, log)
