"""The legs of a plan and their priority, which every drone can compute from the shared plan.

A drone's flight is a sequence of legs: an *approach* to its place at a mission's pickup (it
then waits for the rest of the group), the group's *carry* to the delivery, and finally the
*return* home. Priority follows the missions' predicted start times (the engine's evaluation
of the shared plan; ties by the plan's order): a leg of the mission at rank `p` comes before
every leg of later missions; within a mission the approaches (by member) come before the carry;
a drone's return comes after its last mission's carry and before the missions that start
later. (The plan's order itself is not time order: a mission late in it may start first, when
its drones are free early, and would then yield to missions that fly long after it.)

Two facts the coordination relies on (tested):
- each drone's legs have increasing priority keys, so a drone never has to serve a leg of
  higher priority after one of lower (along a drone's queue, predicted starts never decrease,
  and ties keep the plan's order, which is the order every drone serves);
- the keys order legs after everything they wait for: a carry after all its approaches, an
  approach after the same drone's previous carry.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..evaluation import evaluate
from ..model import Problem, Solution

APPROACH, CARRY, RETURN = "approach", "carry", "return"


@dataclass(frozen=True, order=True)
class Key:
    """Smaller is first (higher priority)."""

    position: float
    """Rank of the leg's mission by predicted start (a return: just after its drone's last mission)."""
    stage: int
    """0: an approach, 1: the carry, 2: a return."""
    member: int
    """The drone (approaches and returns) or the group's first drone (carries)."""


@dataclass(frozen=True)
class Leg:
    key: Key
    kind: str
    mission: int | None
    drones: tuple[int, ...]


def priority(problem: Problem, solution: Solution) -> list[int]:
    """The missions by predicted start time, ties in the plan's order."""
    starts = [ms.start_s for ms in evaluate(problem, solution).missions]
    in_plan = {i: p for p, i in enumerate(solution.order)}
    return sorted(solution.order, key=lambda i: (starts[i], in_plan[i]))


def legs(problem: Problem, solution: Solution) -> list[Leg]:
    """Every leg of the plan, in priority order."""
    ranked = priority(problem, solution)
    position = {i: p for p, i in enumerate(ranked)}
    out: list[Leg] = []
    last: dict[int, int] = {}
    for i in ranked:
        group = tuple(sorted(solution.drones[i]))
        for k in group:
            out.append(Leg(Key(position[i], 0, k), APPROACH, i, (k,)))
            last[k] = i
        out.append(Leg(Key(position[i], 1, group[0]), CARRY, i, group))
    for k, i in last.items():
        out.append(Leg(Key(position[i], 2, k), RETURN, None, (k,)))
    return sorted(out, key=lambda leg: leg.key)


def legs_of(drone: int, all_legs: list[Leg]) -> list[Leg]:
    """A drone's own legs, in the order it flies them."""
    return [leg for leg in all_legs if drone in leg.drones]
