import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uvrp import evaluate, generate, solve
from uvrp.schedule import predict, queues


def _assert_matches_engine(problem, solution):
    ev = evaluate(problem, solution)
    tl = predict(problem, solution)
    for i, mr in enumerate(ev.missions):
        assert tl.mission_start[i] == pytest.approx(mr.start_s, abs=1e-9)
        assert tl.mission_end[i] == pytest.approx(mr.end_s, abs=1e-9)
    for k, dr in enumerate(ev.drones):
        assert tl.drone_finish[k] == pytest.approx(dr.finish_s, abs=1e-9)
        flown = sum(leg.length_m for leg in tl.of_drone(k) if leg.kind in ("empty", "carry", "return"))
        assert flown == pytest.approx(dr.distance_m, abs=1e-9)
        waited = sum(leg.t1 - leg.t0 for leg in tl.of_drone(k) if leg.kind == "wait")
        assert waited == pytest.approx(dr.waiting_s, abs=1e-9)
    assert tl.makespan == pytest.approx(ev.objective.time, abs=1e-9)
    assert tl.distance == pytest.approx(ev.objective.distance, abs=1e-9)
    return tl


def test_group_waits_for_its_last_member(line_pair):
    sol = solve(line_pair, "lns").solution
    tl = _assert_matches_engine(line_pair, sol)
    # Drone 0 arrives after 2 s and waits 4 s for drone 1 (3 m at 0.5 m/s).
    waits = [leg for leg in tl.of_drone(0) if leg.kind == "wait"]
    assert [(w.t0, w.t1) for w in waits] == [(2.0, 6.0)]
    assert tl.mission_start == (6.0,) and tl.mission_end == (12.0,)


def test_queues_follow_the_order(tiny):
    sol = solve(tiny, "lns").solution
    q = queues(tiny, sol)
    pos = {i: j for j, i in enumerate(sol.order)}
    for k, missions in enumerate(q):
        assert [pos[i] for i in missions] == sorted(pos[i] for i in missions)
        assert all(k in sol.drones[i] for i in missions)


def test_service_times_and_unused_drones():
    p = generate("paper", drones=6, missions=3, seed=4).replace(pickup_time=1.5, dropoff_time=0.5)
    sol = solve(p, "lns").solution
    tl = _assert_matches_engine(p, sol)
    lifts = [leg for leg in tl.legs if leg.kind == "lift"]
    assert lifts and all(leg.t1 - leg.t0 == pytest.approx(1.5) for leg in lifts)


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 5), st.integers(0, 12), st.integers(0, 10_000))
def test_predicted_timeline_is_the_engine_evaluation(n, m, seed):
    p = generate("paper", drones=n, missions=m, seed=seed)
    sol = solve(p, "random", seed=seed).solution
    _assert_matches_engine(p, sol)
