import math

import pytest

from uvrp.planning import (GroupPlanner, GroupState, MessageBus, Shadow, clear_of, path_clear_in_time,
                           segment_clear_of, shadow)

BOUNDS = (-0.5, -0.5, 4.5, 4.5)


def test_shadow_is_the_circle_swept_along_the_velocity():
    sh = shadow(GroupState("d0", (1.0, 1.0), (0.5, 0.0), 0.1, 0.0), horizon_s=2.0)
    assert sh.a == (1.0, 1.0) and sh.b == (2.0, 1.0)
    assert sh.distance((1.5, 1.3)) == pytest.approx(0.2)  # beside the middle of the sweep
    assert sh.distance((2.3, 1.0)) == pytest.approx(0.2)  # beyond its end
    assert sh.distance((1.0, 1.0)) == pytest.approx(-0.1)  # inside
    assert not clear_of((1.5, 1.15), [sh], 0.1) and clear_of((1.5, 1.25), [sh], 0.1)


def test_shadow_ends_where_the_path_ends():
    sh = shadow(GroupState("d0", (1.0, 1.0), (0.5, 0.0), 0.1, 0.0, reach=0.2), horizon_s=2.0)
    assert sh.b == pytest.approx((1.2, 1.0))
    assert shadow(GroupState("d0", (1.0, 1.0), (0.0, 0.0), 0.1, 0.0, reach=0.0), 2.0).b == (1.0, 1.0)


def test_shadow_in_time_flies_on_and_stops_only_where_its_path_ends():
    flying_on = shadow(GroupState("d0", (1.0, 1.0), (0.5, 0.0), 0.1, 0.0), horizon_s=1.0)
    assert flying_on.at(0.0) == (1.0, 1.0) and flying_on.at(0.6) == pytest.approx((1.3, 1.0))
    assert flying_on.at(1.5) is None  # past the horizon it has flown on: unknown, not in the way
    stopping = shadow(GroupState("d0", (1.0, 1.0), (0.5, 0.0), 0.1, 0.0, reach=0.2), horizon_s=1.0)
    assert stopping.at(0.2) == pytest.approx((1.1, 1.0)) and stopping.at(5.0) == pytest.approx((1.2, 1.0))
    standing = shadow(GroupState("d0", (1.0, 1.0), (0.0, 0.0), 0.1, 0.0), horizon_s=1.0)
    assert standing.at(100.0) == (1.0, 1.0)


def test_a_path_in_time_passes_behind_a_group_that_crosses_it():
    # A group at (2, 1) flies up at 0.5 m/s; a drone from (0, 0) to (4, 0) at 0.5 m/s gets to
    # x = 2 after 4 s: the group left the line 2.6 s earlier. In space the sweep is in the way.
    crossing = shadow(GroupState("m1", (2.0, -0.5), (0.0, 0.5), 0.2, 0.0), horizon_s=2.0)
    assert not segment_clear_of((0.0, 0.0), (4.0, 0.0), [crossing], 0.05)
    assert path_clear_in_time([(0.0, 0.0), (4.0, 0.0)], [crossing], 0.05, speed=0.5)
    # A faster drone (2 m/s) gets there after 1 s, as the group crosses.
    assert not path_clear_in_time([(0.0, 0.0), (4.0, 0.0)], [crossing], 0.05, speed=2.0)
    # Planners given their speed take the straight line; without it they go around the sweep.
    timed = GroupPlanner("t", BOUNDS, speed=0.5).plan((0.0, 0.0), (4.0, 0.0), [crossing], 0.05)
    assert timed.path == [(0.0, 0.0), (4.0, 0.0)]
    spatial = GroupPlanner("t", BOUNDS).plan((0.0, 0.0), (4.0, 0.0), [crossing], 0.05)
    assert len(spatial.path) > 2 and _valid(spatial.path, [crossing], 0.05)


def test_a_quick_plan_never_calls_ompl():
    wall = [Shadow(f"w{y}", (2.0, y / 10), (2.0, y / 10), 0.1) for y in range(-5, 46) if not 28 <= y <= 32]
    r = GroupPlanner("t", BOUNDS).plan((0.5, 1.0), (3.5, 1.0), wall, 0.05, quick=True)
    assert r.path is None and not r.used_ompl


def test_segment_check_finds_an_obstacle_in_the_middle():
    sh = Shadow("x", (2.0, 2.0), (2.0, 2.0), 0.2)
    assert not segment_clear_of((0.0, 2.0), (4.0, 2.0), [sh], 0.05)
    assert segment_clear_of((0.0, 2.5), (4.0, 2.5), [sh], 0.05)


def test_bus_delivers_messages_after_the_latency():
    bus = MessageBus(latency_s=0.01)
    bus.publish(GroupState("d1", (0.0, 0.0), (0.0, 0.0), 0.05, stamp=0.0))
    bus.publish(GroupState("d1", (1.0, 0.0), (0.0, 0.0), 0.05, stamp=0.005))
    assert bus.read(0.009) == []  # nothing has arrived yet
    assert [m.position for m in bus.read(0.012)] == [(0.0, 0.0)]  # the second is still under way
    assert [m.position for m in bus.read(0.016)] == [(1.0, 0.0)]
    assert bus.read(0.02, exclude="d1") == []
    bus.leave("d1")
    assert bus.read(1.0) == []


def _valid(path, shadows, radius):
    return all(segment_clear_of(a, b, shadows, radius, 0.01) for a, b in zip(path, path[1:]))


def test_planner_goes_straight_when_free_and_around_when_not():
    pl = GroupPlanner("t", BOUNDS)
    free = pl.plan((0.5, 0.5), (3.5, 0.5), [], 0.15)
    assert free.path == [(0.5, 0.5), (3.5, 0.5)] and not free.used_ompl
    wall = [Shadow("x", (2.0, 0.5), (2.0, 0.5), 0.3)]
    around = pl.plan((0.5, 0.5), (3.5, 0.5), wall, 0.15)
    assert around.path[0] == (0.5, 0.5) and around.path[-1] == (3.5, 0.5)
    assert _valid(around.path, wall, 0.15)
    pl.close()


def test_ompl_finds_the_way_through_a_gap():
    # A wall of discs with one gap: no single detour point works, Informed RRT* must.
    wall = [Shadow(f"w{y}", (2.0, y / 10), (2.0, y / 10), 0.1) for y in range(-5, 46) if not 28 <= y <= 32]
    pl = GroupPlanner("t", BOUNDS, time_budget_s=1.0)
    r = pl.plan((0.5, 1.0), (3.5, 1.0), wall, 0.05)
    assert r.used_ompl and r.path is not None
    assert _valid(r.path, wall, 0.05)
    assert any(2.6 < y < 3.4 for x, y in r.path if 1.5 < x < 2.5)  # it went through the gap
    pl.close()


def test_a_goal_taken_by_a_settled_group_is_blocked_but_not_by_a_passing_one():
    pl = GroupPlanner("t", BOUNDS)
    there = [Shadow("d1", (3.5, 0.5), (3.5, 0.5), 0.05)]
    assert pl.plan((0.5, 0.5), (3.5, 0.55), there, 0.1).path is None
    passing = pl.plan((0.5, 0.5), (3.5, 0.55), there, 0.1, settled=frozenset())
    assert passing.path is not None
    pl.close()


def test_a_start_inside_an_obstacle_may_only_move_away():
    pl = GroupPlanner("t", BOUNDS)
    near = [Shadow("d1", (1.0, 1.0), (1.0, 1.0), 0.05)]
    r = pl.plan((1.1, 1.0), (3.0, 1.0), near, 0.15)  # 0.1 apart, 0.2 wanted
    assert r.path is not None
    dist = [math.dist(p, (1.0, 1.0)) for p in r.path]
    assert min(dist) >= 0.1 - 1e-9
    pl.close()
