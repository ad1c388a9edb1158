import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from uvrp import Drone, Mission, Problem, Solution, SolutionError, evaluate, generate
from uvrp.evaluation import objective


def test_group_waits_for_its_late_member(line_pair):
    ev = evaluate(line_pair, Solution([0], [[0, 1]]), mu=0.2)
    # drone 0 arrives at 2 s, drone 1 at 6 s; carry 3 m at 0.5 m/s: end at 12 s.
    assert ev.missions[0].arrivals_s == (2.0, 6.0)
    assert (ev.missions[0].start_s, ev.missions[0].end_s) == (6.0, 12.0)
    assert [d.waiting_s for d in ev.drones] == [4.0, 0.0]
    back0, back1 = math.sqrt(10), math.sqrt(18)
    assert ev.objective.distance == pytest.approx(1 + 3 + back0 + 3 + 3 + back1)
    assert ev.objective.time == pytest.approx(12 + back1 / 0.5)
    assert ev.objective.cost == pytest.approx(0.2 * ev.objective.distance + 0.8 * ev.objective.time)
    assert ev.drones[1].finish_s == pytest.approx(ev.objective.time)


def test_parallel_missions_and_an_unused_drone():
    p = Problem(
        drones=(Drone((0, 0)), Drone((10, 0)), Drone((5, 5))),
        missions=(Mission((0, 1), (0, 2), 1), Mission((10, 1), (10, 2), 1)),
        speed=1.0,
    )
    ev = evaluate(p, Solution([0, 1], [[0], [1]]))
    # disjoint drones fly at the same time: both start at 1 s and end at 2 s.
    assert [m.start_s for m in ev.missions] == [1.0, 1.0]
    assert (ev.objective.distance, ev.objective.time) == (8.0, 4.0)
    assert ev.drones[2] == type(ev.drones[2])(0.0, 0.0, 0.0, 0)


def test_a_shared_drone_serialises_missions():
    p = Problem(
        drones=(Drone((0, 0)),),
        missions=(Mission((0, 1), (0, 2), 1), Mission((0, 3), (0, 4), 1)),
        speed=1.0,
    )
    ev = evaluate(p, Solution([0, 1], [[0], [0]]))
    assert [(m.start_s, m.end_s) for m in ev.missions] == [(1.0, 2.0), (3.0, 4.0)]
    assert (ev.objective.distance, ev.objective.time) == (8.0, 8.0)
    reverse = evaluate(p, Solution([1, 0], [[0], [0]]))
    assert (reverse.objective.distance, reverse.objective.time) == (3 + 1 + 3 + 1 + 2, 10.0)


def test_service_times_delay_the_group():
    p = Problem(drones=(Drone((0, 0)),), missions=(Mission((0, 1), (0, 0), 1),),
                speed=1.0, pickup_time=2.0, dropoff_time=3.0)
    ev = evaluate(p, Solution([0], [[0]]))
    assert ev.missions[0].end_s == 1 + 2 + 1 + 3
    assert (ev.objective.distance, ev.objective.time) == (2.0, 7.0)


def test_mu_weights_the_two_objectives(line_pair):
    s = Solution([0], [[0, 1]])
    d, t = reference.evaluate(line_pair, s)
    assert evaluate(line_pair, s, mu=1.0).objective.cost == pytest.approx(d)
    assert evaluate(line_pair, s, mu=0.0).objective.cost == pytest.approx(t)


@pytest.mark.parametrize(
    "solution, message",
    [
        (Solution([0, 0], [[0], [1]]), "mission 0 appears twice"),
        (Solution([0], [[0], [1]]), "order"),
        (Solution([0, 1], [[0, 1], [1]]), "mission 0: needs 1"),
        (Solution([0, 1], [[0], [3]]), "mission 1: drone 3 does not exist"),
        (Solution([0, 1], [[0], [1], [2]]), "drones"),
    ],
)
def test_invalid_solutions_name_the_mission(solution, message):
    p = Problem(drones=(Drone((0, 0)), Drone((1, 1))),
                missions=(Mission((0, 1), (0, 2), 1), Mission((1, 0), (2, 0), 1)))
    for check in (evaluate, objective):
        with pytest.raises(SolutionError, match=message):
            check(p, solution)


@pytest.mark.parametrize(
    "order, drones, message",
    [
        ([0, 1, -1], [[0], [1]], r"order\[2\]: must be an index"),
        ([0, 1], [[0], [1, True]], r"drones\[1\]\[1\]: must be an integer index"),
        ([0, 1], [[0], [0, 2**40]], r"drones\[1\]\[1\]: must be an index from 0"),
        ([0, 1], [[0], None], "must be a list of indices"),
    ],
)
def test_a_bad_index_is_named_where_it_is(order, drones, message):
    with pytest.raises(SolutionError, match=message):
        Solution(order, drones)


@st.composite
def problems_and_solutions(draw):
    n = draw(st.integers(1, 5))
    m = draw(st.integers(0, 7))
    coord = st.floats(-10, 10, allow_nan=False)
    point = st.tuples(coord, coord)
    drones = [Drone(draw(point)) for _ in range(n)]
    missions = [Mission(draw(point), draw(point), draw(st.integers(1, n))) for _ in range(m)]
    p = Problem(drones, missions, capacity=1.0, speed=draw(st.floats(0.1, 3)),
                pickup_time=draw(st.floats(0, 5)), dropoff_time=draw(st.floats(0, 5)))
    order = draw(st.permutations(range(m)))
    groups = [draw(st.permutations(range(n)))[: int(mi.weight)] for mi in missions]
    return p, Solution(order, groups)


@settings(max_examples=300, deadline=None)
@given(problems_and_solutions(), st.floats(0, 1))
def test_engine_matches_the_pure_python_reference(case, mu):
    problem, solution = case
    ev = evaluate(problem, solution, mu)
    d, t = reference.evaluate(problem, solution)
    assert objective(problem, solution, mu) == ev.objective
    assert ev.objective.distance == pytest.approx(d, rel=1e-12, abs=1e-9)
    assert ev.objective.time == pytest.approx(t, rel=1e-12, abs=1e-9)
    assert sum(r.distance_m for r in ev.drones) == pytest.approx(d, rel=1e-12, abs=1e-9)
    assert max((r.finish_s for r in ev.drones), default=0.0) == pytest.approx(t, rel=1e-12, abs=1e-9)
    for i, rep in enumerate(ev.missions):
        assert rep.start_s == max(rep.arrivals_s)
        assert len(rep.arrivals_s) == len(solution.drones[i])


def test_large_instance_matches_reference():
    p = generate("paper", drones=20, missions=300, seed=2)
    import random

    rng = random.Random(0)
    order = list(range(300))
    rng.shuffle(order)
    s = Solution(order, [rng.sample(range(20), c) for c in p.required])
    d, t = reference.evaluate(p, s)
    ev = evaluate(p, s)
    assert ev.objective.distance == pytest.approx(d, rel=1e-12)
    assert ev.objective.time == pytest.approx(t, rel=1e-12)
