"""Instance generator. The `paper` preset follows SPEC section 3: calibrated so that the
paper's random-assignment baseline lands on the RA rows of its SAGA-vs-RA table."""

from __future__ import annotations

import numpy as np

from .errors import UvrpError
from .model import Drone, Mission, Problem

PRESETS = ("paper",)

#: The paper preset's constants.
PAPER_WORKSPACE_M = 4.0
PAPER_DISTANCE_MEAN_M = 2.0
PAPER_DISTANCE_STD_M = 4.0
PAPER_SPEED_M_S = 0.5
PAPER_MAX_WEIGHT = 3
COORDINATE_DECIMALS = 6


def generate(preset: str = "paper", drones: int = 4, missions: int = 60, seed: int = 0) -> Problem:
    """A random instance; the same arguments give the same instance on every machine."""
    if preset not in PRESETS:
        raise UvrpError(f"preset: unknown preset {preset!r} (known: {', '.join(PRESETS)})")
    if drones < 1:
        raise UvrpError(f"drones: must be at least 1, got {drones}")
    if missions < 0:
        raise UvrpError(f"missions: must be non-negative, got {missions}")
    if seed < 0:
        raise UvrpError(f"seed: must be non-negative, got {seed}")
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
    return Problem(
        drones=tuple(Drone(tuple(p)) for p in depots.tolist()),
        missions=tuple(
            Mission(tuple(x), tuple(y), float(w))
            for x, y, w in zip(pickups.tolist(), deliveries.tolist(), weights.tolist())
        ),
        capacity=1.0,
        speed=PAPER_SPEED_M_S,
        extra={"generator": {"preset": preset, "seed": seed}},
    )
