import itertools
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uvrp import evaluate, generate, solve
import uvrp.schedule
from uvrp.errors import UvrpError
from uvrp.schedule import IdealBackend, Scheduler, execute, predict, queues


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


class _Broken(IdealBackend):
    """The ideal backend with one fault switched on."""

    def __init__(self, problem, fault):
        super().__init__(problem.speed, [d.depot for d in problem.drones])
        self.fault = fault
        self.calls = 0

    def now(self):
        t = super().now()
        if self.fault == "nan" and self.calls > 2:
            return float("nan")
        if self.fault == "back" and self.calls > 2:
            return t - 1.0
        return t

    def advance(self):
        self.calls += 1
        done = super().advance()
        if self.fault == "stuck" and self.calls > 3:
            self._due.clear()  # the flights never finish and the clock stands still
            return []
        if self.fault == "unknown":
            return done + [10**6]
        if self.fault == "twice":
            return done + done
        if self.fault == "not a list":
            return 7
        return done


@pytest.mark.parametrize("fault, message", [
    ("stuck", "calls of advance() finished no flight"),
    ("unknown", "reported flight 1000000, which is not a flight under way"),
    ("twice", "(reported twice)"),
    ("not a list", "advance() must return a list"),
    ("nan", "now() must give a finite time"),
    ("back", "never goes back"),
])
def test_a_faulty_backend_is_an_error_not_a_hang(tiny, fault, message, monkeypatch):
    monkeypatch.setattr(uvrp.schedule, "STALL_CALLS", 50)
    plan = solve(tiny, solver="random", seed=0).solution
    with pytest.raises(UvrpError, match=re.escape(message)):
        execute(tiny, plan, _Broken(tiny, fault))
    # the same backend without its fault runs the plan to the engine's makespan
    timeline = execute(tiny, plan, _Broken(tiny, None)).timeline()
    assert timeline.makespan == pytest.approx(evaluate(tiny, plan).objective.time)


def test_execute_checks_its_plan_backend_and_limit(tiny):
    plan = solve(tiny, solver="random", seed=0).solution
    for not_a_backend in (object(), IdealBackend, np.eye(2)):
        with pytest.raises(UvrpError, match=r"backend: must be an object with a method now\(\)") as e:
            execute(tiny, plan, not_a_backend)
        assert "\n" not in str(e.value)
    with pytest.raises(UvrpError, match="solution"):
        execute(tiny, "not a plan", _Broken(tiny, None))
    calls = _Broken(tiny, None)
    execute(tiny, plan, calls)
    execute(tiny, plan, _Broken(tiny, None), max_events=calls.calls)  # exactly enough
    with pytest.raises(UvrpError, match=f"did not finish within {calls.calls - 1} events"):
        execute(tiny, plan, _Broken(tiny, None), max_events=calls.calls - 1)


class _Clock(IdealBackend):
    """The ideal backend read through another clock: shifted, or of another number type."""

    def __init__(self, problem, shift=0.0, kind=float):
        super().__init__(problem.speed, [d.depot for d in problem.drones])
        self.shift, self.kind = shift, kind

    def now(self):
        return self.kind(super().now() + self.shift)


def test_the_timeline_is_in_the_backend_s_checked_clock(tiny):
    plan = solve(tiny, solver="random", seed=0).solution
    ideal = predict(tiny, plan)
    for shift, message in ((-math.inf, "finite time of at least 0"), (-100.0, "at least 0")):
        with pytest.raises(UvrpError, match=message):
            execute(tiny, plan, _Clock(tiny, shift))
    later = execute(tiny, plan, _Clock(tiny, 100.0)).timeline()  # a clock started before the plan
    assert later.makespan == pytest.approx(ideal.makespan + 100.0)
    assert all(leg.t1 >= leg.t0 >= 100.0 for leg in later.legs)
    single = execute(tiny, plan, _Clock(tiny, kind=np.float32)).timeline()
    assert all(type(t) is float for leg in single.legs for t in (leg.t0, leg.t1))
    assert single.makespan == pytest.approx(ideal.makespan, rel=1e-6)


def test_an_endless_report_of_one_flight_is_an_error(tiny):
    class Endless(IdealBackend):
        def advance(self):
            done = super().advance()
            return itertools.chain(done, itertools.repeat(done[0])) if done else done

    with pytest.raises(UvrpError, match="reported twice"):
        execute(tiny, solve(tiny, solver="random", seed=0).solution,
                Endless(tiny.speed, [d.depot for d in tiny.drones]))


def test_only_predict_s_own_backend_goes_unchecked(tiny):
    plan = solve(tiny, solver="random", seed=0).solution
    depots = [d.depot for d in tiny.drones]
    for speed in (-1.0, 0.0, float("nan"), "fast"):
        with pytest.raises(UvrpError, match="IdealBackend: speed must be a number above 0"):
            IdealBackend(speed, depots)
    with pytest.raises(UvrpError, match="IdealBackend: no position for drone"):
        execute(tiny, plan, IdealBackend(tiny.speed, []))
    patched = IdealBackend(tiny.speed, depots)
    readings = iter([0.0, 5.0, 1.0])
    patched.now = lambda: next(readings)
    with pytest.raises(UvrpError, match="never goes back"):
        execute(tiny, plan, patched)
    s = Scheduler(tiny, plan, IdealBackend(tiny.speed, depots))
    s.start()
    for report, message in (([12345], "not a flight under way"), (None, "must return a list")):
        with pytest.raises(UvrpError, match=message):
            s.finished(report)
    with pytest.raises(UvrpError, match="backend: must be an object"):
        Scheduler(tiny, plan, object())
    zero = IdealBackend(tiny.speed, depots)
    zero.now = lambda: -0.0 if zero.clock == 0.0 else zero.clock
    assert all(math.copysign(1.0, leg.t0) == 1.0 for leg in execute(tiny, plan, zero).timeline().legs)
