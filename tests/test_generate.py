import hashlib
import json

import numpy as np
import pytest

from uvrp import UvrpError, generate
from uvrp.io import problem_to_dict


def test_same_seed_same_instance():
    assert generate(drones=5, missions=40, seed=9) == generate(drones=5, missions=40, seed=9)
    assert generate(drones=5, missions=40, seed=9) != generate(drones=5, missions=40, seed=10)


def test_paper_preset_ranges():
    p = generate("paper", drones=4, missions=2000, seed=1)
    pts = np.array([m.pickup for m in p.missions] + [m.delivery for m in p.missions] + [d.depot for d in p.drones])
    assert pts.min() >= 0.0 and pts.max() <= 4.0
    weights = {m.weight for m in p.missions}
    assert weights == {1.0, 2.0, 3.0}
    assert (p.capacity, p.speed, p.pickup_time, p.dropoff_time) == (1.0, 0.5, 0.0, 0.0)
    # Unclipped leg length |N(2, 4)| has mean about 3.6 m; clipping to the box shortens it.
    legs = np.array([np.hypot(*np.subtract(m.delivery, m.pickup)) for m in p.missions])
    assert 1.0 < legs.mean() < 3.6


def test_weights_never_exceed_the_fleet():
    assert {m.weight for m in generate(drones=2, missions=200, seed=0).missions} == {1.0, 2.0}


def test_instance_is_pinned():
    """Same seed, same file, on every machine: pin the bytes of one instance."""
    text = json.dumps(problem_to_dict(generate(drones=3, missions=5, seed=42)), sort_keys=True)
    digest = hashlib.sha256(text.encode()).hexdigest()
    assert digest == PINNED


PINNED = "d1fd458b86081f4209535277b0cdcac022661da160f02bf201019a076dc0ca95"


@pytest.mark.parametrize("kwargs, field", [({"drones": 0}, "drones"), ({"missions": -1}, "missions"),
                                           ({"preset": "nope"}, "preset"), ({"seed": -3}, "seed")])
def test_bad_arguments(kwargs, field):
    with pytest.raises(UvrpError, match=field):
        generate(**kwargs)


def test_min_depot_separation_moves_only_the_depots():
    import itertools
    import math

    plain = generate("paper", drones=8, missions=10, seed=3)
    spread = generate("paper", drones=8, missions=10, seed=3, min_depot_separation=0.8)
    assert spread.missions == plain.missions
    depots = [d.depot for d in spread.drones]
    assert min(math.dist(a, b) for a, b in itertools.combinations(depots, 2)) >= 0.8
    assert spread == generate("paper", drones=8, missions=10, seed=3, min_depot_separation=0.8)


def test_impossible_depot_separation_is_refused():
    import pytest

    from uvrp import UvrpError

    with pytest.raises(UvrpError, match="min_depot_separation"):
        generate("paper", drones=30, missions=1, seed=0, min_depot_separation=3.0)
