"""Trajectories in time and safe-interval timing, against hand-computed cases and sampling."""

import math
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uvrp import UvrpError
from uvrp.coordination import (Trajectory, closest_approach, first_within, safe_intervals, time_path, times_within,
                               waypoints)
from uvrp.coordination.protocol import Bus
from uvrp.coordination.safety import Airspace


def sampled_min_distance(a, b, t0, t1, samples=4000):
    return min(math.dist(a.at(t0 + (t1 - t0) * k / samples), b.at(t0 + (t1 - t0) * k / samples))
               for k in range(samples + 1))


def test_a_trajectory_holds_before_and_after_its_moves():
    tr = Trajectory((1.0, 3.0), ((0.0, 0.0), (2.0, 0.0)))
    assert tr.at(0.0) == (0.0, 0.0) and tr.at(2.0) == (1.0, 0.0) and tr.at(9.0) == (2.0, 0.0)
    assert tr.velocity(1.5) == (1.0, 0.0) and tr.velocity(5.0) == (0.0, 0.0)
    with pytest.raises(ValueError):
        Trajectory((1.0, 0.5), ((0, 0), (1, 1)))
    with pytest.raises(ValueError, match="jumps"):
        Trajectory((1.0, 1.0), ((0, 0), (1, 1)))


_T = Trajectory((0.0, 1.0), ((0.0, 0.0), (1.0, 0.0)))
_U = Trajectory((0.0, 1.0), ((0.0, 1.0), (1.0, 1.0)))
_SPACE = Trajectory((0.0,), ((0.0, 0.0, 0.0),))

HOSTILE = {
    # Each of these once hung, crashed with a raw error, or answered wrongly (the 3-d one).
    "step": lambda: waypoints([(0, 0), (1, 0)], 1e-300),
    "step ": lambda: time_path([(0, 0), (1e5, 0)], 1.0, 0.0, [], step=0.1),
    "step  ": lambda: waypoints([(0, 0), (1, 0)], 0),
    "path": lambda: time_path([], 1.0, 0.0, [], step=0.1),
    "path[1][0]": lambda: waypoints([(0, 0), (math.nan, 0)], 1.0),
    "path[1]": lambda: waypoints([(0, 0), (1, 0, 0)], 1.0),
    "path ": lambda: waypoints("ab", 1.0),
    "speed": lambda: time_path([(0, 0), (1, 0)], math.inf, 0.0, [], step=0.1),
    "speed ": lambda: time_path([(0, 0), (1, 0)], 1e11, 0.0, [], step=0.1),
    "obstacles[0]": lambda: time_path([(0, 0), (1, 0)], 1.0, 0.0, [3], step=0.1),
    "obstacles[0][1]": lambda: time_path([(0, 0), (1, 0)], 1.0, 0.0, [(_U, math.nan)], step=0.1),
    "obstacles[0][0]": lambda: time_path([(0, 0, 0), (1, 0, 0)], 1.0, 0.0, [(_U, 0.1)], step=0.1),
    "dwell": lambda: time_path([(0, 0), (1, 0)], 1.0, 0.0, [], step=0.1, dwell=-1),
    "first_move": lambda: time_path([(0, 0), (1, 0)], 1.0, 0.0, [], step=0.1, first_move=math.nan),
    "depart": lambda: time_path([(0, 0), (1, 0)], 1.0, math.inf, [], step=0.1),
    "t0": lambda: safe_intervals((0, 0), [(_U, 0.5)], math.nan),
    "obstacles[0][0] ": lambda: safe_intervals((0, 0), [(1, 2)], 0.0),
    "point": lambda: safe_intervals(None, [], 0.0),
    "t1": lambda: closest_approach(_T, _U, 0.0, math.nan),
    "t1 ": lambda: times_within(_T, _U, 2.0, 1.0, 0.0),
    "b": lambda: closest_approach(_T, "x", 0.0, 1.0),
    "b ": lambda: closest_approach(_T, _SPACE, 0.0, 1.0),
    "a": lambda: first_within(None, _U, 1.0, 0.0, 1.0),
    "clearance": lambda: first_within(_T, _U, -1.0, 0.0, 1.0),
    "clearance ": lambda: times_within(_T, _U, math.nan, 0.0, 1.0),
    "Trajectory.times": lambda: Trajectory(None, None),
    "Trajectory.times ": lambda: Trajectory("ab", "cd"),
    "Trajectory.times[1]": lambda: Trajectory((0, 1e308), ((0, 0), (1e308, 0))),
    "Trajectory.times[0]": lambda: Trajectory((True,), ((0, 0),)),
    "Trajectory.points[1]": lambda: Trajectory((0, 1), ((0, 0), (1, 0, 0))),
    "Trajectory": lambda: Trajectory((0, 1), ((0, 0),)),
    "points": lambda: _T.then((2.0,), ((1.0, 0.0, 0.0),)),
    # A second round: overflow, a speed too slow to end, infinities as strings, keys as times.
    "step   ": lambda: waypoints([(0, 0), (1, 0)], 5e-324),
    "speed  ": lambda: time_path([(0, 0), (1, 0)], 1e-13, 0.0, [], step=1.0),
    "dwell ": lambda: time_path([(0, 0), (1, 0)], 1.0, 0.0, [], step=0.1, dwell="inf"),
    "t1  ": lambda: closest_approach(_T, _U, 0.0, np.array([math.inf])),
    "Trajectory.times  ": lambda: Trajectory({5: 0}, ((0, 0),)),
    "path[0]": lambda: waypoints([np.array(1.0)], 0.5),
    "Trajectory ": lambda: Trajectory((0,), ((0, 0),), bogus=1),
    "agents": lambda: Bus(10**30, 0.01),
    "drop_rate": lambda: Bus(2, 0.01, drop_rate=1.0),
    "airspace.step_m": lambda: Airspace(1.0, 0.05, 0.2, step_m=0.0),
    "t": lambda: _T.at(math.nan),
    "t ": lambda: _T.velocity("x"),
    "offset": lambda: _T.shifted((1.0,)),
    "offset[0]": lambda: _T.shifted((math.nan, 0.0)),
    "t0": lambda: _T.chord_error("x", 1.0),
    "t1   ": lambda: _T.chord_error(0.0, math.inf),
    "points[0] ": lambda: Trajectory((0, 1, 2), ((0, 0), (1, 0), (1, 1))).then((0.5,), ((9, 9),)),
    "depart ": lambda: time_path([(0, 0), (2, 0)], 1e5, 1e11, [], step=2.0),
    "t  ": lambda: Bus(3, 0.01).due("x"),
    "message": lambda: Bus(3, 0.01).publish(0.0, "hello"),
    "Bus": lambda: Bus(3, 0.0, foo=1),
    # A hot path once left these to its comparisons: an array's truth value, True as 1 s.
    "t   ": lambda: _T.at(np.array([0.5, 0.7])),
    "t    ": lambda: _T.at(True),
    "t     ": lambda: _T.velocity(np.array([0.5])),
    "t      ": lambda: _T.at(Decimal("0.5")),
}


def test_a_trajectory_takes_any_plain_number_as_a_time():
    assert _T.at(np.float32(0.5)) == _T.at(0.5) == (0.5, 0.0)
    assert _T.at(np.int64(0)) == (0.0, 0.0) and _T.at(1) == (1.0, 0.0) and _T.velocity(np.float64(0.5)) == (1.0, 0.0)
    assert _T.at(-math.inf) == (0.0, 0.0) and _T.at(math.inf) == (1.0, 0.0)
    assert _T.at(Fraction(1, 4)) == (0.25, 0.0) and _T.at(10**400) == (1.0, 0.0) and _T.at(-10**400) == (0.0, 0.0)


@pytest.mark.parametrize("name", HOSTILE)
def test_the_public_building_blocks_refuse_what_they_cannot_use_naming_the_argument(name):
    with pytest.raises(UvrpError) as caught:
        HOSTILE[name]()
    assert str(caught.value).startswith(name.strip() + ":"), str(caught.value)


def test_an_endless_window_is_for_ever():
    # t1 = inf is allowed: both hold their last points for ever, 1 m apart.
    assert closest_approach(_T, _U, 0.0, math.inf) == (1.0, 0.0)
    assert times_within(_T, _U, 2.0, 0.0, math.inf) == [(0.0, math.inf)]


def test_head_on_pair_closest_approach_and_clearance_crossings():
    # Two agents 4 m apart fly towards each other at 1 m/s each, offset 0.3 m sideways:
    # closest 0.3 m at t = 2; closer than 0.5 m while the along-track gap is under 0.4 m.
    a = Trajectory((0.0, 4.0), ((0.0, 0.0), (4.0, 0.0)))
    b = Trajectory((0.0, 4.0), ((4.0, 0.3), (0.0, 0.3)))
    d, t = closest_approach(a, b, 0.0, 4.0)
    assert d == pytest.approx(0.3) and t == pytest.approx(2.0)
    assert first_within(a, b, 0.5, 0.0, 4.0) == pytest.approx(1.8)
    (s, e), = times_within(a, b, 0.5, 0.0, 4.0)
    assert (s, e) == (pytest.approx(1.8), pytest.approx(2.2))
    assert first_within(a, b, 0.3, 0.0, 4.0) is None


points = st.tuples(st.floats(-3, 3), st.floats(-3, 3))


@st.composite
def trajectories(draw):
    k = draw(st.integers(1, 4))
    gaps = draw(st.lists(st.floats(0.01, 2.0), min_size=k, max_size=k))
    times = [draw(st.floats(0.0, 1.0))]
    for g in gaps[1:]:
        times.append(times[-1] + g)
    return Trajectory(times, draw(st.lists(points, min_size=k, max_size=k)))


@settings(max_examples=200, deadline=None)
@given(a=trajectories(), b=trajectories(), clearance=st.floats(0.05, 2.0))
def test_exact_separation_agrees_with_sampling(a, b, clearance):
    t0, t1 = 0.0, 8.0
    d, when = closest_approach(a, b, t0, t1)
    sampled = sampled_min_distance(a, b, t0, t1)
    assert d <= sampled + 1e-6
    assert math.dist(a.at(when), b.at(when)) == pytest.approx(d, abs=1e-6)  # moments under TIME_EPS merge
    first = first_within(a, b, clearance, t0, t1)
    assert (first is not None) == (d < clearance) or abs(d - clearance) < 1e-9
    if first is not None and first > t0:
        # Not closer before it (sampled), and within clearance just after it.
        before = [t0 + (first - t0) * k / 200 for k in range(200)]
        assert all(math.dist(a.at(t), b.at(t)) >= clearance - 1e-6 for t in before)


def test_an_empty_sky_gives_the_straight_schedule():
    tr = time_path([(0.0, 0.0), (3.0, 4.0)], speed=0.5, depart=2.0, obstacles=[], step=0.1)
    assert tr.start == 2.0 and tr.end == pytest.approx(2.0 + 5.0 / 0.5)
    assert tr.at(tr.end) == (3.0, 4.0)


def test_waits_for_a_crossing_agent_to_pass():
    # The path runs along x from (0,0) to (4,0) at 1 m/s; another agent crosses x = 2 along y
    # from (2,-3) at t = 0 to (2,3) at t = 6 (1 m/s) and then holds far away. Keeping 0.5 m,
    # (2, 0) is unsafe while |t - 3| < 0.5, so flying straight (at (2,0) at t = 2) is fine, but
    # departing 1 s later would meet it: a departure of 1 s must wait.
    crossing = Trajectory((0.0, 6.0), ((2.0, -3.0), (2.0, 3.0)))
    early = time_path([(0.0, 0.0), (4.0, 0.0)], 1.0, 0.0, [(crossing, 0.5)], step=0.05)
    assert early.end == pytest.approx(4.0)
    late = time_path([(0.0, 0.0), (4.0, 0.0)], 1.0, 1.0, [(crossing, 0.5)], step=0.05)
    assert late is not None and late.end > 5.0
    assert closest_approach(late, crossing, 1.0, 20.0)[0] >= 0.5 - 1e-9


def test_a_goal_held_for_ever_cannot_be_reached_and_one_held_for_a_while_can():
    squatter = Trajectory.hold((4.0, 0.0))
    assert time_path([(0.0, 0.0), (4.0, 0.0)], 1.0, 0.0, [(squatter, 0.3)], step=0.1) is None
    leaves = Trajectory((0.0, 10.0, 12.0), ((4.0, 0.0), (4.0, 0.0), (4.0, 2.0)))
    tr = time_path([(0.0, 0.0), (4.0, 0.0)], 1.0, 0.0, [(leaves, 0.3)], step=0.1)
    assert tr is not None and tr.at(tr.end) == (4.0, 0.0)
    # The other leaves along +y at 1 m/s from t = 10. Arriving at T at full speed along +x, the
    # distance at t is sqrt((T - t)^2 + (t - 10)^2), smallest at the midpoint: (T - 10) / sqrt 2
    # >= 0.3, so no schedule arrives before 10 + 0.3 sqrt 2 = 10.424; the waypoints and retries
    # of the search cost a little more.
    assert 10.0 + 0.3 * math.sqrt(2) - 1e-9 <= tr.end <= 10.6
    # Holding the goal for only 5 s is not possible either: the squatter is there then.
    assert time_path([(0.0, 0.0), (4.0, 0.0)], 1.0, 0.0, [(squatter, 0.3)], step=0.1, dwell=5.0) is None


@settings(max_examples=60, deadline=None)
@given(others=st.lists(trajectories(), max_size=5), clearance=st.floats(0.1, 0.6))
def test_a_schedule_is_always_found_when_the_start_is_safe_and_the_path_clear_of_where_all_end(others, clearance):
    # The completeness the coordination's liveness rests on: the obstacles move through the
    # path as they like, but end away from it; the start is kept clear by all of them.
    path = [(0.0, 10.0), (3.0, 10.0), (3.0, 14.0)]
    start = path[0]
    moved = [Trajectory((*o.times, o.end + 1.0, o.end + 30.0),
                        (*[(x + 1.5, y + 12.0) for x, y in o.points], (o.points[-1][0] + 1.5, o.points[-1][1] + 12.0),
                         (o.points[-1][0], -20.0))) for o in others]
    if any(first_within(Trajectory.hold(start), o, clearance, 0.0, o.end + 2) is not None for o in moved):
        return
    tr = time_path(path, 1.0, 0.0, [(o, clearance) for o in moved], step=0.1)
    assert tr is not None and tr.at(tr.end) == path[-1]


def test_safe_intervals_of_a_point():
    passer = Trajectory((0.0, 4.0), ((-2.0, 0.0), (2.0, 0.0)))
    free = safe_intervals((0.0, 0.0), [(passer, 1.0)], 0.0)
    assert free == [(0.0, pytest.approx(1.0)), (pytest.approx(3.0), math.inf)]


@settings(max_examples=60, deadline=None)
@given(others=st.lists(trajectories(), max_size=4), goal=points, clearance=st.floats(0.1, 0.6))
def test_every_schedule_found_keeps_every_clearance(others, goal, clearance):
    obstacles = [(o, clearance) for o in others]
    start = (-4.0, -4.0)  # outside every obstacle's reach at the start
    if any(math.dist(o.at(0.0), start) < clearance for o in others):
        return
    tr = time_path([start, goal], 1.0, 0.0, obstacles, step=0.1)
    if tr is None:
        return
    assert tr.max_speed() <= 1.0 + 1e-9
    horizon = max([tr.end, *(o.end for o in others)]) + 1.0
    for o, c in obstacles:
        assert closest_approach(tr, o, 0.0, horizon)[0] >= c - 1e-9


# ---- formations


from uvrp.coordination.formation import assign_places, formation_places, formation_radius  # noqa: E402


@pytest.mark.parametrize("c", range(2, 16))
def test_formation_places_keep_the_spacing_for_every_group_size(c):
    r = formation_radius(c, spacing=0.21, minimum=0.15)
    places = formation_places((1.0, 2.0), c, r, turn=0.3)
    gaps = [math.dist(p, q) for j, p in enumerate(places) for q in places[j + 1:]]
    assert min(gaps) >= 0.21 - 1e-12
    assert all(math.dist(p, (1.0, 2.0)) == pytest.approx(r) for p in places)
    # Five on the old fixed 0.15 m circle were too close for 0.2 m spacing; now they spread out.
    if c == 5:
        assert r > 0.15


@settings(max_examples=100, deadline=None)
@given(positions=st.lists(points, min_size=2, max_size=7), turn=st.floats(0, 6.3))
def test_the_hungarian_method_assigns_places_as_cheaply_as_trying_every_order(positions, turn):
    import itertools

    import uvrp.coordination.formation as f

    c = len(positions)
    places = formation_places((0.0, 0.0), c, 0.5, turn)
    brute = min(sum(math.dist(positions[j], places[o[j]]) for j in range(c)) for o in itertools.permutations(range(c)))
    order = f._hungarian([[math.dist(p, q) for q in places] for p in positions])
    assert sorted(order) == list(range(c))
    assert sum(math.dist(positions[j], places[order[j]]) for j in range(c)) == pytest.approx(brute)
    assert assign_places(positions, places)[0] == pytest.approx(brute)


@settings(max_examples=60, deadline=None)
@given(members=st.lists(st.tuples(st.floats(-0.4, 0.4), st.floats(-0.4, 0.4)), min_size=2, max_size=4))
def test_a_members_place_is_clear_of_where_every_later_member_stands(members):
    # The liveness argument (coordination.safety): approaches are planned in member order, so
    # member m's place must keep the clearance from the stands of members m+1, m+2, ... only.
    from uvrp.coordination.formation import formation_candidates

    clearance = 0.17
    first = next(formation_candidates((0.0, 0.0), (2.0, 0.0), members, [], [], spacing=clearance, clearance=clearance))
    for offsets in first:
        for m, place in enumerate(offsets):
            assert all(math.dist(place, later) >= clearance - 1e-12 for later in members[m + 1:])
        gaps = [math.dist(p, q) for j, p in enumerate(offsets) for q in offsets[j + 1:]]
        assert min(gaps) >= clearance - 1e-9


def test_a_group_next_to_its_last_delivery_keeps_its_smallest_formation():
    # Three members stand around their last delivery, 0.2 m from the next pickup: under "every
    # place clear of every member" the formation had to grow to 0.3 m; the last member's place
    # may now lie near the others' stands, and the smallest radius has candidates.
    from uvrp.coordination.formation import formation_candidates

    clearance = 0.17
    r = formation_radius(3, clearance)
    members = formation_places((0.0, 0.0), 3, r, 0.4)
    radius = lambda offsets: math.dist(offsets[0], (0.0, 0.0))  # noqa: E731
    first = next(formation_candidates((0.2, 0.0), (2.0, 0.0), members, [], [],
                                      spacing=clearance, clearance=clearance))
    assert radius(first[0]) == pytest.approx(r)
    old = next(formation_candidates((0.2, 0.0), (2.0, 0.0), members, members, [], spacing=clearance,
                                    clearance=clearance))
    assert radius(old[0]) == pytest.approx(r + 0.2)
# ---- legs and their priority


from uvrp.coordination.legs import APPROACH, CARRY, RETURN, legs, legs_of  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 5), m=st.integers(0, 12), seed=st.integers(0, 10_000))
def test_each_drone_flies_its_legs_in_priority_order_and_keys_follow_what_legs_wait_for(n, m, seed):
    import random

    from uvrp import Solution, generate

    p = generate("paper", drones=n, missions=m, seed=seed)
    rng = random.Random(seed)
    order = list(range(m))
    rng.shuffle(order)
    groups = [tuple(rng.sample(range(n), c)) for c in p.required]
    s = Solution(order, groups)
    every = legs(p, s)
    assert [leg.key for leg in every] == sorted(leg.key for leg in every)
    for k in range(n):
        mine = legs_of(k, every)
        flown = [i for i in order if k in groups[i]]
        # Approach and carry of each of its missions in the plan's order, then home.
        expected = [(kind, i) for i in flown for kind in (APPROACH, CARRY)] + ([(RETURN, None)] if flown else [])
        assert [(leg.kind, leg.mission) for leg in mine] == expected
        assert all(a.key < b.key for a, b in zip(mine, mine[1:]))
    for leg in every:
        if leg.kind == CARRY:
            approaches = [a for a in every if a.kind == APPROACH and a.mission == leg.mission]
            assert len(approaches) == p.required[leg.mission] and all(a.key < leg.key for a in approaches)
    # Missions rank by predicted start.
    from uvrp.evaluation import evaluate

    starts = [ms.start_s for ms in evaluate(p, s).missions]
    carries = [leg.mission for leg in every if leg.kind == CARRY]
    assert [starts[i] for i in carries] == sorted(starts)


@settings(max_examples=200, deadline=None)
@given(a=trajectories(), b=trajectories(), clearance=st.floats(0.05, 2.0), lift=st.floats(-1.0, 1.0))
def test_the_fast_move_check_agrees_with_the_general_one_in_the_plane_and_in_space(a, b, clearance, lift):
    from uvrp.coordination.trajectory import move_within

    for j in range(len(a.times) - 1):
        t0, t1 = a.times[j], a.times[j + 1]
        if t1 - t0 <= 1e-6:
            continue
        p, q = a.points[j], a.points[j + 1]
        move = Trajectory((t0, t1), (p, q))
        general = first_within(move, b, clearance, t0, t1)
        fast = move_within(p, q, t0, t1, b, clearance)
        assert (general is None) == (fast is None) or abs(closest_approach(move, b, t0, t1)[0] - clearance) < 1e-9
        if general is not None and fast is not None:
            assert fast == pytest.approx(general, abs=1e-9)
        up = Trajectory(b.times, tuple((x, y, lift) for x, y in b.points))
        fast3 = move_within((*p, 0.0), (*q, 0.0), t0, t1, up, clearance)
        general3 = first_within(Trajectory((t0, t1), ((*p, 0.0), (*q, 0.0))), up, clearance, t0, t1)
        assert (general3 is None) == (fast3 is None) or abs(
            closest_approach(Trajectory((t0, t1), ((*p, 0.0), (*q, 0.0))), up, t0, t1)[0] - clearance) < 1e-9


def test_the_chord_error_is_the_largest_stray_from_a_straight_move_at_the_waypoints():
    corner = Trajectory((0.0, 1.0, 2.0), ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)))
    assert corner.chord_error(0.0, 2.0) == pytest.approx(math.sqrt(0.5))  # (1, 0) against (0.5, 0.5)
    assert corner.chord_error(0.0, 0.9) == 0.0 and corner.chord_error(1.0, 2.0) == 0.0  # straight pieces
    # A wait then a move along one line strays along it: at t = 1 it is at 0, the chord at 1.
    wait = Trajectory((0.0, 1.0, 2.0), ((0.0, 0.0), (0.0, 0.0), (2.0, 0.0)))
    assert wait.chord_error(0.0, 2.0) == pytest.approx(1.0)


def test_a_re_plan_keeps_the_past_and_starts_where_the_trajectory_is():
    tr = Trajectory((0.0, 1.0, 2.0), ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)))
    again = tr.then((0.5, 1.5), ((0.5, 0.0), (0.5, 1.0)))
    assert again.at(0.25) == tr.at(0.25) == (0.25, 0.0) and again.at(1.5) == (0.5, 1.0)
