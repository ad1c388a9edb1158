"""Exact evaluation of a plan (SPEC section 2), computed by the engine."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from . import _engine
from .errors import SolutionError, UvrpError
from .model import Problem, Solution, check_problem, check_solution
from .limits import finite, named_fields, number_field, shown

DEFAULT_MU = 0.2


def check_mu(mu: float) -> float:
    number = finite(mu)  # not a bool, numpy's included (not a Real)
    if number is None or not 0.0 <= number <= 1.0:
        raise UvrpError(f"mu: must be a number in [0, 1], got {shown(mu)}")
    return number + 0.0  # -0.0 becomes 0.0


@named_fields
@dataclass(frozen=True)
class Objective:
    """`distance` is J_dist (m), `time` is J_time (s), `cost` is J = mu J_dist + (1 - mu) J_time."""

    distance: float
    time: float
    mu: float = DEFAULT_MU

    def __post_init__(self) -> None:
        number_field(self, "distance")
        number_field(self, "time")
        number_field(self, "mu", 0.0, 1.0)

    @property
    def cost(self) -> float:
        return self.mu * self.distance + (1.0 - self.mu) * self.time

    def with_mu(self, mu: float) -> Objective:
        return Objective(self.distance, self.time, check_mu(mu))

    def to_dict(self) -> dict[str, float]:
        return {"mu": self.mu, "distance": self.distance, "time": self.time, "cost": self.cost}


@dataclass(frozen=True)
class DroneReport:
    distance_m: float
    waiting_s: float
    finish_s: float
    """Back at the depot; 0 for a drone that flies no mission."""
    missions: int


@dataclass(frozen=True)
class MissionReport:
    start_s: float
    """The whole group is at the pickup: lift-off."""
    end_s: float
    """The payload is dropped and the group splits."""
    arrivals_s: tuple[float, ...]
    """When each group member reaches the pickup, in the order of `Solution.drones[i]`."""


@dataclass(frozen=True)
class Evaluation:
    objective: Objective
    drones: tuple[DroneReport, ...]
    missions: tuple[MissionReport, ...]

    def summary(self) -> str:
        o = self.objective
        lines = [
            f"J_dist {o.distance:.2f} m, J_time {o.time:.2f} s, J {o.cost:.2f} (mu {o.mu:g})",
            " drone  missions  distance_m  waiting_s  finish_s",
        ]
        for k, d in enumerate(self.drones):
            lines.append(f" {k:5d}  {d.missions:8d}  {d.distance_m:10.2f}  {d.waiting_s:9.2f}  {d.finish_s:8.2f}")
        return "\n".join(lines)


def evaluate(problem: Problem, solution: Solution, mu: float = DEFAULT_MU) -> Evaluation:
    """Objective values and per-drone / per-mission detail; raises `SolutionError` if invalid."""
    mu = _checked(problem, solution, mu)
    raw = _in_engine(_engine.evaluate_solution, problem, solution)
    drones = tuple(
        DroneReport(*values)
        for values in zip(raw["drone_distance"], raw["drone_waiting"], raw["drone_finish"], raw["drone_missions"])
    )
    missions = tuple(
        MissionReport(s, e, tuple(a)) for s, e, a in zip(raw["mission_start"], raw["mission_end"], raw["arrival"])
    )
    return Evaluation(Objective(raw["distance"], raw["time"], mu), drones, missions)


def objective(problem: Problem, solution: Solution, mu: float = DEFAULT_MU) -> Objective:
    """`evaluate(problem, solution, mu).objective`, without the detail (a plan of 200,000
    missions spent most of its evaluation building that); raises `SolutionError` if invalid."""
    mu = _checked(problem, solution, mu)
    distance, time = _in_engine(_engine.evaluate_objective, problem, solution)
    return Objective(distance, time, mu)


def _checked(problem: Problem, solution: Solution, mu: float) -> float:
    check_problem(problem)
    check_solution(solution)
    return check_mu(mu)


def _in_engine(function: Callable[..., Any], problem: Problem, solution: Solution) -> Any:
    try:
        return function(problem.engine, list(solution.order), [list(g) for g in solution.drones])
    except (ValueError, OverflowError, TypeError) as e:
        raise SolutionError(str(e)) from None
