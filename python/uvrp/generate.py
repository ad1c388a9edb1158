"""Instance generator. The `paper` preset follows SPEC section 3: calibrated so that the
paper's random-assignment baseline lands on the RA rows of its SAGA-vs-RA table."""

from __future__ import annotations

import math

import numpy as np

from .errors import UvrpError
from .limits import MAX_SEED, check_int, finite, shown
from .model import Drone, Mission, Problem

PRESETS = ("paper",)

#: What the generator makes at most (memory, not the model, sets these).
MAX_DRONES = 10_000  # the engine's limit
MAX_MISSIONS = 200_000  # the engine's limit

#: The paper preset's constants.
PAPER_WORKSPACE_M = 4.0
PAPER_DISTANCE_MEAN_M = 2.0
PAPER_DISTANCE_STD_M = 4.0
PAPER_SPEED_M_S = 0.5
PAPER_MAX_WEIGHT = 3
COORDINATE_DECIMALS = 6


def generate(preset: str = "paper", drones: int = 4, missions: int = 60, seed: int = 0,
             min_depot_separation: float = 0.0) -> Problem:
    """A random instance; the same arguments give the same instance on every machine.

    `min_depot_separation` (m) moves depots that are closer than that to an earlier one, so a
    swarm can take off safely; the rest of the instance stays as without it.
    """
    if not isinstance(preset, str) or preset not in PRESETS:
        raise UvrpError(f"preset: unknown preset {shown(preset)} (known: {', '.join(PRESETS)})")
    drones = check_int("drones", drones, 1, MAX_DRONES)
    missions = check_int("missions", missions, 0, MAX_MISSIONS)
    seed = check_int("seed", seed, 0, MAX_SEED)
    separation = finite(min_depot_separation)
    if separation is None or not 0.0 <= separation <= PAPER_WORKSPACE_M * 2:
        raise UvrpError(f"min_depot_separation: must be a distance in [0, {PAPER_WORKSPACE_M * 2:g}] m, "
                        f"got {shown(min_depot_separation)}")
    if type(min_depot_separation) not in (int, float):
        min_depot_separation = separation  # as the file writes it (a numpy float would not be)
    rng = np.random.Generator(np.random.PCG64(seed))
    side = PAPER_WORKSPACE_M
    depots = rng.uniform(0.0, side, size=(drones, 2))
    pickups = rng.uniform(0.0, side, size=(missions, 2))
    radius = np.abs(rng.normal(PAPER_DISTANCE_MEAN_M, PAPER_DISTANCE_STD_M, size=missions))
    angle = rng.uniform(0.0, 2.0 * np.pi, size=missions)
    offset = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    deliveries = np.clip(pickups + offset, 0.0, side)
    # Micrometre rounding hides last-bit differences between maths libraries, so a seed
    # gives the same file on every machine.
    depots, pickups, deliveries = (np.round(a, COORDINATE_DECIMALS) for a in (depots, pickups, deliveries))
    weights = rng.integers(1, min(PAPER_MAX_WEIGHT, drones) + 1, size=missions)
    extra = {"preset": preset, "seed": seed}
    if min_depot_separation > 0.0:
        depots = _spread(depots, min_depot_separation, side, seed)
        extra["min_depot_separation"] = min_depot_separation
    return Problem(
        drones=tuple(Drone(tuple(p)) for p in depots.tolist()),
        missions=tuple(
            Mission(tuple(x), tuple(y), float(w))
            for x, y, w in zip(pickups.tolist(), deliveries.tolist(), weights.tolist())
        ),
        capacity=1.0,
        speed=PAPER_SPEED_M_S,
        extra={"generator": extra},
    )


#: Draws per depot before `_spread` gives up.
SPREAD_TRIES = 2000


def _spread(depots: np.ndarray, separation: float, side: float, seed: int) -> np.ndarray:
    """Redraws (from a second stream of the seed) each depot too close to an earlier one."""
    # Discs of diameter `separation` around the depots cannot overlap and lie in the square
    # grown by half a separation: past that area no placement exists, so say so at once.
    if len(depots) * np.pi * (separation / 2) ** 2 > (side + separation) ** 2:
        raise _cannot_spread(len(depots), separation, side)
    rng = np.random.Generator(np.random.PCG64([seed, 1]))
    # Placed depots by grid cell: only the 3 x 3 cells around a point can hold one closer than
    # a separation (comparing with all of them took 36 s at 10,000 depots). A cell is at least
    # a separation wide, and no narrower than a millimetre, so a tiny separation cannot make
    # the cell numbers overflow. The test itself is the one before, on the nearby depots only.
    cell = max(separation, 1e-3)
    cells: dict[tuple[int, int], list[np.ndarray]] = {}

    def key(p: np.ndarray) -> tuple[int, int]:
        return math.floor(p[0] / cell), math.floor(p[1] / cell)

    def clear(p: np.ndarray) -> bool:
        cx, cy = key(p)
        near = [q for dx in (-1, 0, 1) for dy in (-1, 0, 1) for q in cells.get((cx + dx, cy + dy), ())]
        return not near or bool(np.hypot(*(np.array(near) - p).T).min() >= separation)

    placed = []
    for p in depots:
        for _ in range(SPREAD_TRIES):
            if clear(p):
                break
            p = np.round(rng.uniform(0.0, side, size=2), COORDINATE_DECIMALS)
        else:
            raise _cannot_spread(len(depots), separation, side)
        placed.append(p)
        cells.setdefault(key(p), []).append(p)
    return np.array(placed, dtype=float).reshape(-1, 2)


def _cannot_spread(n: int, separation: float, side: float) -> UvrpError:
    return UvrpError(f"min_depot_separation: cannot place {n} depots {separation:g} m apart in a {side:g} m square")
