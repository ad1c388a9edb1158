"""Jams per agent: progress towards the flight's goal, cleared and fatal jams, livelocks."""

import pytest

from uvrp.sim.jams import JamMonitor, summary


def fly(monitor, key, goal, track, dt=0.5, t0=0.0):
    for j, where in enumerate(track):
        monitor.update(t0 + j * dt, {key: (where, goal)})
    return t0 + len(track) * dt


def test_steady_progress_is_no_jam():
    m = JamMonitor(jam_after_s=2.0)
    fly(m, "d0", (10.0, 0.0), [(0.1 * j, 0.0) for j in range(60)])
    assert m.finish(30.0) == []


def test_a_stop_that_resumes_is_a_cleared_jam_with_its_time_lost():
    m = JamMonitor(jam_after_s=2.0)
    # Progress until t = 1.0 (at x = 0.2), stuck there until t = 6.0, then on again.
    track = [(0.1 * j, 0.0) for j in range(3)] + [(0.2, 0.0)] * 10 + [(0.2 + 0.1 * j, 0.0) for j in range(1, 5)]
    end = fly(m, "d0", (10.0, 0.0), track)
    jams = m.finish(end)
    assert len(jams) == 1 and jams[0].start_s == pytest.approx(1.0) and jams[0].end_s == pytest.approx(6.5)
    assert summary(jams) == {"jams_cleared": 1, "jam_time_lost_s": pytest.approx(5.5), "jams_fatal": 0, "livelocks": 0}


def test_circling_without_getting_closer_is_a_fatal_livelock():
    import math

    m = JamMonitor(jam_after_s=2.0)
    circle = [(math.cos(j / 3), math.sin(j / 3)) for j in range(40)]  # 1 m from the origin, never closer
    end = fly(m, "m3", (5.0, 0.0), [(1.0, 0.0)] + circle)
    (jam,) = m.finish(end)
    assert jam.end_s is None and jam.livelock
    assert summary([jam])["jams_fatal"] == 1


def test_waiting_without_a_flight_and_a_new_goal_are_not_jams():
    m = JamMonitor(jam_after_s=1.0)
    for t in range(10):
        m.update(float(t), {"d0": ((0.0, 0.0), None)})  # waiting for its group
    # Each new goal starts a fresh way: a drone that arrives and sets off again is not jammed.
    m.update(10.0, {"d0": ((0.0, 0.0), (1.0, 0.0))})
    m.update(10.5, {"d0": ((0.5, 0.0), (1.0, 0.0))})
    m.update(11.0, {"d0": ((0.5, 0.0), (0.5, 3.0))})
    m.update(11.5, {"d0": ((0.5, 1.0), (0.5, 3.0))})
    assert m.finish(12.0) == []


def test_holding_above_the_goal_is_no_jam():
    # Arrived in the plane: holding there (the drop's service, a descent) cannot get closer.
    m = JamMonitor(jam_after_s=2.0)
    end = fly(m, "d0", (1.0, 0.0), [(0.1 * j, 0.0) for j in range(11)] + [(1.0, 0.0)] * 40)
    assert m.finish(end) == []


def test_long_service_times_are_not_jams_in_a_simulation():
    # Found by a hostile review: 100 s at each pickup and 1000 s at each drop were 11 jams.
    from uvrp import generate, solve
    from uvrp.sim import simulate

    p = generate("paper", 2, 3, 4, min_depot_separation=0.6).replace(pickup_time=20.0, dropoff_time=30.0)
    s = solve(p, "lns", seed=0, max_iterations=2000, params={"threads": 1}).solution
    report = simulate(p, s, seed=0).report
    assert report.delivered == 3 and report.jams_cleared == 0 and report.jams_fatal == 0
