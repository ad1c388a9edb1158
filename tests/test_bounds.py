import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from uvrp import Drone, Mission, Problem, generate, solve
from uvrp.bounds import lower_bound

coord = st.floats(0.0, 4.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord)


@st.composite
def small_problems(draw):
    n = draw(st.integers(1, 3))
    m = draw(st.integers(1, 4))
    drones = [Drone(draw(point)) for _ in range(n)]
    missions = [Mission(draw(point), draw(point), float(draw(st.integers(1, n)))) for _ in range(m)]
    service = draw(st.sampled_from([0.0, 0.5]))
    return Problem(drones, missions, capacity=1.0, speed=0.5, pickup_time=service, dropoff_time=service / 2)


@settings(max_examples=40, deadline=None)
@given(small_problems(), st.sampled_from([0.0, 0.2, 0.9]))
def test_bounds_never_exceed_the_brute_force_optimum(problem, mu):
    values = [reference.evaluate(problem, s) for s in reference.all_solutions(problem)]
    b = lower_bound(problem, mu)
    tol = 1e-9 * (1 + max(d + t for d, t in values))
    assert b.distance <= min(d for d, _ in values) + tol
    assert b.time <= min(t for _, t in values) + tol
    assert b.cost <= min(mu * d + (1 - mu) * t for d, t in values) + tol


def test_one_drone_one_mission_bound_is_the_plan(line_pair):
    # Both drones must fly the one mission: the bound on J_dist is exact.
    r = solve(line_pair, "lns", seed=0)
    assert r.bound.distance == pytest.approx(r.objective.distance)
    assert r.bound.time == pytest.approx(r.objective.time)
    assert r.gap == pytest.approx(0.0, abs=1e-12)


def test_every_result_carries_a_bound_below_it():
    p = generate("paper", drones=5, missions=40, seed=2)
    for solver in ("random", "saga", "lns"):
        r = solve(p, solver, seed=1)
        assert 0.0 < r.bound.cost <= r.cost
        assert 0.0 <= r.gap < 1.0
        assert "gap" in r.summary()


def test_gap_of_a_free_plan_is_zero():
    b = lower_bound(generate("paper", drones=2, missions=3, seed=0))
    assert b.gap(0.0) == 0.0
    assert math.isclose(b.gap(2 * b.cost), 0.5)
