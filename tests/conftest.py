import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from uvrp import Drone, Mission, Problem, generate  # noqa: E402


@pytest.fixture
def line_pair() -> Problem:
    """Two drones on a line; one weight-2 mission needs both; drone 1 is 2 m further away."""
    return Problem(
        drones=(Drone((0.0, 0.0)), Drone((4.0, 0.0))),
        missions=(Mission((1.0, 0.0), (1.0, 3.0), 2.0),),
        capacity=1.0,
        speed=0.5,
    )


@pytest.fixture
def tiny() -> Problem:
    """Paper preset, 3 drones, 4 missions: small enough for brute force."""
    return generate("paper", drones=3, missions=4, seed=11)


@pytest.fixture
def paper_small() -> Problem:
    return generate("paper", drones=4, missions=30, seed=5)
