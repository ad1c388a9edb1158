"""Simulation: fly a plan in PyBullet with per-agent path planning, and compare what
happened with what the plan predicted."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from ..evaluation import evaluate
from ..io import problem_to_dict, write_json
from ..model import Problem, Solution
from ..schedule import execute
from ..errors import UvrpError
from ..generate import check_int
from ..limits import MAX_SEED
from .backend import MAX_SIM_TIME_S, Deadlock, SimBackend, SimConfig
from .jams import summary as jam_summary

__all__ = ["SimConfig", "SimReport", "SimResult", "simulate"]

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
    replans: int
    plans: int
    ompl_plans: int
    """Plans that needed OMPL (the others were straight lines found free)."""
    planning_time_s: float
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
            f"planning: {self.plans} plans ({self.ompl_plans} with OMPL), {self.replans} re-plans, "
            f"{self.planning_time_s:.2f} s; simulated {self.realtime_factor:.1f}x faster than real time",
        ])


@dataclass(frozen=True)
class SimResult:
    report: SimReport
    log: dict

    def write_log(self, path: str | Path) -> Path:
        return write_json(path, self.log)


def simulate(problem: Problem, solution: Solution, config: SimConfig = SimConfig(), seed: int = 0,
             progress: Callable[[float, float], None] | None = None) -> SimResult:
    """Flies `solution` in a headless PyBullet world (config.gui for a window).
    `progress(simulated_s, predicted_s)` is called about once per simulated second."""
    from ..planning.planner import seed_ompl

    check_int("seed", seed, 0, MAX_SEED)
    solution.check(problem)
    predicted = evaluate(problem, solution).objective
    if predicted.time > MAX_SIM_TIME_S / 3:
        raise UvrpError(f"simulate: the plan takes {predicted.time:.0f} s (predicted); the simulator flies plans "
                        f"of at most {MAX_SIM_TIME_S / 3:.0f} s")
    seed_ompl(seed)
    cfg = config
    if cfg.max_time_s is None:
        cfg = SimConfig(**{**asdict(cfg), "max_time_s": min(3 * predicted.time + 120, MAX_SIM_TIME_S)})
    clock = time.perf_counter()
    backend = SimBackend(problem, solution, cfg)
    if progress is not None:
        backend.on_second = lambda t: progress(t, predicted.time)
    reason = ""
    try:
        bound = 100 * (problem.num_missions * (problem.num_drones + 3) + problem.num_drones) + 100
        scheduler = execute(problem, solution, backend, max_events=bound)
        backend.settle()
        events = scheduler.events
    except Deadlock as e:
        reason, events = str(e), []
    finally:
        backend.close()
    backend.final_frame()
    jams = backend.jam_monitor.finish(backend.clock)
    wall = time.perf_counter() - clock
    report = SimReport(
        missions=problem.num_missions,
        delivered=backend.delivered,
        predicted_distance_m=predicted.distance,
        actual_distance_m=sum(backend.flown),
        predicted_time_s=predicted.time,
        actual_time_s=backend.clock,
        collisions=backend.collisions,
        min_separation_m=backend.min_separation,
        replans=backend.replans,
        plans=backend.plans,
        ompl_plans=backend.ompl_plans,
        planning_time_s=backend.planning_time,
        deadlock=bool(reason),
        deadlock_reason=reason,
        wall_time_s=wall,
        **jam_summary(jams),
    )
    log = {
        "format": LOG_FORMAT,
        "problem": problem_to_dict(problem),
        "solution": {"order": list(solution.order), "drones": [list(g) for g in solution.drones]},
        "config": asdict(cfg),
        "seed": seed,
        "frames": backend.frames,
        # The world logs each drop as it happens (also in a run cut short); the scheduler's own
        # record of the same drop would log it twice.
        "events": sorted(backend.events + [{"t": round(t, 3), "kind": k, **d} for t, k, d in events if k != "drop"],
                         key=lambda e: e["t"]),
        "paths": backend.paths,
        "jams": [asdict(j) for j in jams],
        "summary": {**asdict(report), "min_separation_m": None if math.isinf(report.min_separation_m)
                    else report.min_separation_m},
    }
    return SimResult(report, log)
