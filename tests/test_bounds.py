import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from uvrp import Drone, Mission, Problem, UvrpError, generate, solve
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
@given(small_problems(), st.floats(0.0, 1.0), st.sampled_from([None, 0.0, 1e-4, 1.0]))
def test_bounds_never_exceed_the_brute_force_optimum(problem, mu, time_limit):
    # Whatever time the bound is given (none at all included), it stays valid.
    values = [reference.evaluate(problem, s) for s in reference.all_solutions(problem)]
    b = lower_bound(problem, mu, time_limit=time_limit)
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


def test_a_time_limit_only_weakens_the_bound():
    p = generate("paper", drones=20, missions=300, seed=1)
    full = lower_bound(p)
    for limit in (0.0, 0.01, 10.0):
        b = lower_bound(p, time_limit=limit)
        assert 0.0 <= b.distance <= full.distance and 0.0 <= b.time <= full.time


@pytest.mark.parametrize("relax", [1, "yes", None])
def test_bound_relax_flag_is_checked(relax):
    with pytest.raises(UvrpError, match="relax"):
        lower_bound(generate("paper", drones=2, missions=3, seed=0), relax=relax)


@pytest.mark.parametrize("limit", [-1.0, float("nan"), float("inf"), True, "1"])
def test_bound_time_limit_is_checked(limit):
    with pytest.raises(UvrpError, match="time_limit"):
        lower_bound(generate("paper", drones=2, missions=3, seed=0), time_limit=limit)


def test_modules_below_solve_do_not_import_it():
    # `solve` imports `exact`, one way; `exact` and the shared modules import neither.
    import ast
    from pathlib import Path

    import uvrp

    package = Path(uvrp.__file__).parent
    for name, forbidden in [("exact", {"solve"}), ("engine_solvers", {"solve", "exact"}),
                            ("result", {"solve", "exact", "engine_solvers"}), ("bounds", {"solve", "exact", "result"})]:
        tree = ast.parse((package / f"{name}.py").read_text())
        imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.level == 1}
        assert not imported & forbidden, name
