import json
import math
import subprocess
import sys

import numpy as np
import pytest

from uvrp import Drone, Mission, Problem, UvrpError, generate, solve
from uvrp.cli import main
from uvrp.io import write_problem, write_solution
from uvrp.sim import SimConfig, simulate


@pytest.fixture(scope="module")
def flown():
    p = generate("paper", drones=3, missions=6, seed=2, min_depot_separation=0.6)
    plan = solve(p, "lns", seed=0)
    return p, plan, simulate(p, plan.solution, seed=0)


def test_short_simulation_delivers_everything_safely(flown):
    p, plan, result = flown
    r = result.report
    assert r.delivered == p.num_missions and not r.deadlock
    assert r.collisions == 0 and r.min_separation_m >= SimConfig().safety_m
    # Take-off, landing and formations only add: the swarm cannot beat the ideal timeline by
    # more than its formation shortcuts (slots 0.15 m nearer than the pickup).
    assert r.actual_time_s >= r.predicted_time_s - 0.3 * 2 * p.num_missions
    assert r.actual_distance_m > 0.9 * r.predicted_distance_m


def test_log_has_frames_groups_events_and_paths(flown):
    p, plan, result = flown
    log = json.loads(json.dumps(result.log))  # plain JSON
    assert log["format"] == "uvrp-simlog/1"
    frames = log["frames"]
    assert len(frames) > 10 and all(len(f["positions"]) == p.num_drones for f in frames)
    kinds = [e["kind"] for e in log["events"]]
    assert kinds.count("pickup") == p.num_missions and kinds.count("drop") == p.num_missions  # one per drop
    carried = {g for f in frames for g in f["groups"] if g is not None}
    assert carried <= set(range(p.num_missions)) and carried
    assert log["paths"] and all(len(x["points"]) >= 2 for x in log["paths"])
    # Drones end at their depots, on the ground.
    for k, d in enumerate(p.drones):
        x, y, z = frames[-1]["positions"][k]
        assert (x, y) == pytest.approx(d.depot, abs=1e-3) and z < 0.1


def test_two_drones_crossing_head_on_keep_their_distance():
    # Each drone's payload lies at the other's depot: their paths cross in the middle.
    p = Problem(drones=(Drone((0.5, 2.0)), Drone((3.5, 2.0))),
                missions=(Mission((3.2, 2.0), (3.2, 3.0), 1.0), Mission((0.8, 2.0), (0.8, 1.0), 1.0)),
                speed=0.5)
    from uvrp import Solution

    r = simulate(p, Solution((0, 1), ((0,), (1,))), seed=0).report
    assert r.collisions == 0 and r.min_separation_m >= SimConfig().safety_m and r.delivered == 2
    assert not r.deadlock
    # Flown as if each were alone (the interaction benchmark's baseline) they fly through each other.
    alone = simulate(p, Solution((0, 1), ((0,), (1,))), SimConfig(interaction=False), seed=0).report
    assert alone.collisions >= 1 and alone.min_separation_m < 0.05
    assert alone.delivered == 2 and not alone.deadlock


def test_cli_simulate_writes_the_log(tmp_path, capsys):
    p = generate("paper", drones=2, missions=3, seed=5, min_depot_separation=0.6)
    plan = solve(p, "lns", seed=0)
    write_problem(tmp_path / "p.json", p)
    write_solution(tmp_path / "s.json", plan.solution, plan.objective)
    assert main(["simulate", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "-q"]) == 0
    assert "payloads delivered: 3/3" in capsys.readouterr().out
    assert main(["simulate", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "-q", "--drop-rate", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "payloads delivered: 3/3" in out and " 0 dropped" not in out
    assert json.loads((tmp_path / "s.simlog.json").read_text())["format"] == "uvrp-simlog/1"
    assert main(["simulate", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "--log", str(tmp_path / "p.json")]) == 2


def test_sim_vs_predicted_small_run(tmp_path):
    from uvrp.experiments import sim_vs_predicted
    from uvrp.experiments.runners import SerialRunner

    result = sim_vs_predicted.run(2, [(2, 3)], solver="lns", runner=SerialRunner())
    assert len(result.rows) == 2 and all(r["delivered"] == 3 for r in result.rows)
    paths = result.write(tmp_path)
    assert "| 2, 3 |" in (tmp_path / "sim-vs-predicted.md").read_text() and len(paths) == 3


def test_service_times_are_flown_and_every_payload_arrives():
    p = generate("paper", drones=3, missions=5, seed=4, min_depot_separation=0.6).replace(pickup_time=1.0,
                                                                                          dropoff_time=0.5)
    plan = solve(p, "lns", seed=0)
    r = simulate(p, plan.solution, seed=0)
    assert r.report.delivered == 5 and r.report.collisions == 0 and not r.report.deadlock
    picked = {e["mission"]: e["t"] for e in r.log["events"] if e["kind"] == "pickup"}
    dropped = {e["mission"]: e["t"] for e in r.log["events"] if e["kind"] == "drop"}
    # A drop comes at least the two service times and the straight carry after the pickup.
    for i, ms in enumerate(p.missions):
        carry = math.dist(ms.pickup, ms.delivery) / p.speed
        assert dropped[i] - picked[i] >= 1.0 + carry + 0.5 - 1e-3


def test_a_lone_drone_flies_the_straight_way_with_shallow_climbs():
    # Depot -> pickup -> delivery -> depot along a line. Legs no longer than two glides (2 m)
    # fly the straight line between their ends: off the ground straight up to the parking
    # altitude at the pickup, where the drone would wait, and the 1 m carry level at it, dropping
    # there. The 3 m way home climbs to the cruise altitude and descends onto the depot in
    # straight slopes of one clearance of height per metre, at most half the leg each. The first
    # leg starts once it is planned and committed.
    from uvrp import Solution

    p = Problem(drones=(Drone((0.5, 1.0)),), missions=(Mission((2.5, 1.0), (3.5, 1.0), 1.0),), speed=0.5)
    cfg = SimConfig()
    r = simulate(p, Solution((0,), ((0,),)), cfg, seed=0).report
    up, park = 0.45, cfg.safety_m + cfg.margin
    out = math.hypot(2.0, up - park)  # depot to pickup, 2 m
    carry = 1.0
    home = math.hypot(1.0, park) + (3.0 - 1.0 - 1.5) + math.hypot(1.5, up)  # 3 m
    # The world moves each drone to its trajectory's point one control step ahead, cutting
    # corners: at most one step (12.5 mm at 0.5 m/s) each way at the turn-about over the delivery.
    assert r.actual_distance_m == pytest.approx(out + carry + home, abs=2 * 0.5 * cfg.dt)
    start = cfg.plan_budget_s + cfg.commit_s
    assert r.actual_time_s == pytest.approx(start + (out + carry + home) / 0.5, abs=cfg.dt + 1e-6)
    assert r.fallbacks == 0 and r.jams_cleared == 0


def _whole_fleet(p):
    return p.replace(missions=tuple(Mission(m.pickup, m.delivery, float(p.num_drones)) for m in p.missions))


@pytest.mark.parametrize(("name", "make"), [
    ("table 5x25", lambda: generate("paper", 5, 25, 1, min_depot_separation=0.6)),
    ("dense 8x16", lambda: generate("paper", 8, 16, 2, min_depot_separation=0.3)),
    ("whole fleet 5x8", lambda: _whole_fleet(generate("paper", 5, 8, 3, min_depot_separation=0.6))),
    ("close depots 4x10", lambda: generate("paper", 4, 10, 4, min_depot_separation=0.22)),
    ("pickups on depots", lambda: (lambda p: p.replace(missions=tuple(
        Mission(p.drones[i % p.num_drones].depot, m.delivery, m.weight) for i, m in enumerate(p.missions))))(
        generate("paper", 4, 8, 5, min_depot_separation=0.6))),
])
def test_every_plan_flies_safely_to_the_end(name, make):
    # The scheme's guarantee (uvrp.coordination.safety) on instances of every kind: no
    # collision, every payload delivered, no jam, the clearance kept between drones.
    p = make()
    plan = solve(p, "lns", max_iterations=300, seed=0)
    cfg = SimConfig()
    r = simulate(p, plan.solution, cfg, seed=0).report
    assert not r.deadlock, r.deadlock_reason
    assert r.collisions == 0 and r.delivered == p.num_missions and r.jams_fatal == 0
    assert r.min_separation_m >= cfg.safety_m + cfg.margin - 1e-6
    assert r.late_plans == 0


def test_delayed_and_dropped_messages_slow_planning_but_never_make_it_unsafe():
    p = generate("paper", 4, 10, 7, min_depot_separation=0.6)
    plan = solve(p, "lns", max_iterations=300, seed=0)
    slow = SimConfig(latency_s=0.04, drop_rate=0.4, commit_s=0.5)
    r = simulate(p, plan.solution, slow, seed=3).report
    assert r.messages_dropped > 0.3 * r.messages_sent
    assert not r.deadlock and r.collisions == 0 and r.delivered == p.num_missions and r.late_plans == 0
    assert r.min_separation_m >= slow.safety_m + slow.margin - 1e-6
    fast = simulate(p, plan.solution, seed=3).report
    assert r.actual_time_s >= fast.actual_time_s - 1e-9


def test_a_run_is_the_same_for_a_seed_whatever_the_planning_took():
    p = generate("paper", 3, 6, 8, min_depot_separation=0.6)
    plan = solve(p, "lns", max_iterations=200, seed=0)
    cfg = SimConfig(drop_rate=0.2)
    a, b = simulate(p, plan.solution, cfg, seed=5), simulate(p, plan.solution, cfg, seed=5)
    assert a.log["frames"] == b.log["frames"] and a.log["events"] == b.log["events"]


def test_depots_closer_than_the_clearance_are_refused_before_flying():
    from uvrp import Solution
    from uvrp.errors import UvrpError

    p = Problem(drones=(Drone((1.0, 1.0)), Drone((1.1, 1.0))), missions=(Mission((2.0, 2.0), (3.0, 3.0), 1.0),),
                speed=0.5)
    with pytest.raises(UvrpError, match=r"drones\[0\] and drones\[1\]: depots are 0.100 m apart"):
        simulate(p, Solution((0,), ((0,),)), seed=0)


def test_agents_hold_no_reference_to_each_other_or_to_the_world():
    # Decentralised by construction: walk everything an agent can reach from its attributes.
    from uvrp.coordination.agent import Agent
    from uvrp.coordination.legs import legs
    from uvrp.coordination.protocol import Bus
    from uvrp.sim.world import World

    p = generate("paper", 3, 5, 9, min_depot_separation=0.6)
    plan = solve(p, "lns", max_iterations=100, seed=0)
    cfg = SimConfig()
    all_legs = legs(p, plan.solution)
    agents = [Agent(k, p, plan.solution, all_legs, cfg.airspace(), cfg.agent()) for k in range(3)]
    bus = Bus(3, 0.01)
    for t in (0.0, 0.05, 0.1, 0.2):  # let them plan and talk a little
        for r, m in bus.due(t):
            agents[r].receive(t, m)
        for a in agents:
            for m in a.step(t)[0]:
                bus.publish(t, m)
    seen, stack = set(), [vars(agents[0])]
    while stack:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, (str, bytes, int, float)):
            continue
        seen.add(id(obj))
        assert not isinstance(obj, (Agent, World, Bus)) or obj is agents[0], type(obj)
        if isinstance(obj, dict):
            stack.extend(obj.keys())
            stack.extend(obj.values())
        elif isinstance(obj, (list, tuple, set, frozenset)):
            stack.extend(obj)
        elif hasattr(obj, "__dict__"):
            stack.append(vars(obj))
        elif hasattr(obj, "__slots__"):
            stack.extend(getattr(obj, n) for n in obj.__slots__ if hasattr(obj, n))


def test_quadrotors_fly_a_plan_safely_within_half_their_margin():
    # PyFlyt's Crazyflie model under the same agents: every payload delivered, the safety
    # distance kept, and the tracking error (real: above zero) within half the planned margin,
    # which is what the safety argument needs.
    p = generate("paper", 3, 5, 7, min_depot_separation=0.6)
    plan = solve(p, "lns", seed=7, params={"threads": 1})
    cfg = SimConfig(dynamics="quadrotor")
    r = simulate(p, plan.solution, cfg, seed=7).report
    assert r.delivered == 5 and r.collisions == 0 and not r.deadlock
    assert r.dynamics == "quadrotor" and r.margin_m == cfg.margin and r.settle_s == cfg.settle == 0.5
    assert 0 < r.tracking_error_mean_m < r.tracking_error_max_m <= cfg.margin / 2
    assert r.min_separation_m >= cfg.safety_m


def _zigzag(turns: int, period: float, hover: float):
    # Take off, climb to 0.4 m, fly 1 m along x at 0.5 m/s, then reverse every `period` s.
    from uvrp.coordination.trajectory import Trajectory

    times, xs, zs = [0.0, 1.0, 3.0, 4.0, 6.0], [1.0, 1.0, 1.0, 1.0, 2.0], [0.05, 0.05, 0.4, 0.4, 0.4]
    for k in range(turns):
        if hover:
            times.append(times[-1] + hover)
            xs.append(xs[-1])
            zs.append(0.4)
        times.append(times[-1] + period)
        xs.append(xs[-1] + (-1) ** (k + 1) * 0.5 * period)
        zs.append(0.4)
    times.append(times[-1] + 2.0)
    xs.append(xs[-1])
    zs.append(0.4)
    return Trajectory(tuple(times), tuple((x, 1.5, z) for x, z in zip(xs, zs)))


def test_a_quadrotor_hovering_at_each_turn_tracks_a_zig_zag_within_half_its_margin():
    # Reversals 0.45 s apart add up their errors far past half the margin; the hover a
    # quadrotor is given at each pickup and drop settles each one before the next.
    from uvrp.sim.config import MARGIN_M, SETTLE_S
    from uvrp.sim.quadrotor import tracking_error

    half = MARGIN_M["quadrotor"] / 2
    assert tracking_error(_zigzag(6, 0.45, 0.0)) > half
    assert 0 < tracking_error(_zigzag(6, 0.45, SETTLE_S["quadrotor"])) <= half


def test_the_flown_problem_hovers_at_least_the_settling_time_at_each_stop():
    p = generate("paper", 3, 5, 7, min_depot_separation=0.6)
    assert SimConfig().flown(p) is p  # a point needs no hover
    q = SimConfig(dynamics="quadrotor").flown(p)
    assert (q.pickup_time, q.dropoff_time) == (0.5, 0.5) and q.missions == p.missions
    slow = p.replace(pickup_time=2.0)
    q = SimConfig(dynamics="quadrotor", settle_s=1.0).flown(slow)
    assert (q.pickup_time, q.dropoff_time) == (2.0, 1.0)
    with pytest.raises(UvrpError, match="SimConfig.settle_s"):
        SimConfig(settle_s=-1)


def test_an_unknown_dynamics_is_refused():
    with pytest.raises(UvrpError, match="SimConfig.dynamics"):
        SimConfig(dynamics="rocket")


@pytest.mark.parametrize("field", ["gui", "interaction"])
def test_a_switch_must_be_true_or_false(field):
    # "no" is truthy: taken as given it would fly the drones as if alone, or open a window.
    with pytest.raises(UvrpError, match=f"SimConfig.{field}: must be true or false"):
        SimConfig(**{field: "no"})


def test_a_ctrl_c_while_the_simulators_load_still_says_so():
    # pybullet and PyFlyt load with stderr pointed at /dev/null; the abort's line must not go there.
    code = ("import os, signal, time\n"
            "from uvrp import interrupts\n"
            "from uvrp.sim.world import quiet\n"
            "interrupts.install()\n"
            "with quiet(1, 2):\n"
            "    os.kill(os.getpid(), signal.SIGINT)\n"
            "    time.sleep(30)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (out.returncode, out.stderr) == (130, "uvrp: interrupted\n")


def test_a_plan_too_long_to_sample_is_refused_before_flying():
    far = 1e6  # a 10 s plan at a speed no drone has: millions of path samples
    p = Problem(drones=(Drone((0.0, 0.0)), Drone((1.0, 0.0))), missions=(Mission((far, 0.0), (far, far), 1.0),),
                speed=far / 3)
    with pytest.raises(UvrpError, match="path samples at step_m = 0.1 m; the simulator takes at most 500,000"):
        simulate(p, solve(p, seed=1, max_iterations=10).solution)


def test_numpy_numbers_are_numbers_to_the_simulator():
    p = generate("paper", 2, 2, 4, min_depot_separation=0.6)
    s = solve(p, seed=1, max_iterations=100).solution
    config = SimConfig(dt=np.float32(0.025), commit_s=np.int64(1))
    assert type(config.dt) is float and config.dt == pytest.approx(0.025)
    assert simulate(p, s, config, seed=np.int64(3)).report.delivered == 2


class _IdealWorld:
    """A world of the caller's own: each drone is where it was sent (a single integrator)."""

    lead_s = (0.0, 0.0)

    def __init__(self, p, wrong_after=None, wrong=None):
        self.pos = np.array([[*d.depot, 0.05] for d in p.drones])
        self.steps, self.wrong_after, self.wrong, self.closed = 0, wrong_after, wrong, False

    def follow(self, setpoints, velocities):
        self.pos, self.steps = np.array(setpoints), self.steps + 1

    def positions(self):
        return self.wrong if self.wrong_after is not None and self.steps >= self.wrong_after else self.pos

    def place_payload(self, mission, p):
        pass

    def close(self):
        self.closed = True


@pytest.fixture(scope="module")
def small_plan():
    p = generate("paper", 2, 2, 4, min_depot_separation=0.6)
    return p, solve(p, seed=1, max_iterations=100).solution


def test_a_callers_own_world_flies_the_plan(small_plan):
    p, s = small_plan
    world = _IdealWorld(p)
    r = simulate(p, s, world=world).report
    assert (r.delivered, r.collisions, r.dynamics, world.closed) == (2, 0, "_IdealWorld", True)


@pytest.mark.parametrize("wrong", ["nonsense", np.zeros((2, 2)), np.full((2, 3), np.nan), None])
def test_a_world_answering_wrongly_ends_the_flight_naming_the_method_and_is_closed(small_plan, wrong):
    p, s = small_plan
    world = _IdealWorld(p, wrong_after=5, wrong=wrong)
    with pytest.raises(UvrpError, match=r"world.positions\(\): must return a \(2, 3\) array"):
        simulate(p, s, world=world)
    assert world.closed


@pytest.mark.parametrize("change, name", [({"follow": None}, "method follow"), ({"close": 3}, "method close"),
                                          ({"lead_s": (0.1,)}, "world.lead_s"),
                                          ({"lead_s": (0.1, math.nan)}, "world.lead_s"),
                                          ({"lead_s": "ab"}, "world.lead_s")])
def test_a_world_without_what_the_flight_needs_is_refused_before_flying(small_plan, change, name):
    p, s = small_plan
    world = _IdealWorld(p)
    for key, value in change.items():
        setattr(world, key, value)
    with pytest.raises(UvrpError, match=name):
        simulate(p, s, world=world)
    assert world.steps == 0


def test_a_quadrotor_flies_only_where_its_margin_was_measured(small_plan):
    with pytest.raises(UvrpError, match="SimConfig.dt: with quadrotor dynamics at most 0.025 s"):
        SimConfig(dynamics="quadrotor", dt=0.05)
    p, s = small_plan
    with pytest.raises(UvrpError, match="speed: with quadrotor dynamics at most 0.5 m/s"):
        simulate(p.replace(speed=1.0), s, SimConfig(dynamics="quadrotor"))


def test_integrator_substeps_keep_a_control_step_within_the_margin():
    # A pair strays at most speed * dt / k closer than planned; k is the fewest that the margin covers.
    assert SimConfig().substeps(0.5) == 2  # 12.5 mm per step, margin 10 mm
    assert SimConfig().substeps(2.0) == 5  # 50 mm: five substeps of 10 mm
    assert SimConfig(margin_m=0.015).substeps(0.5) == 1
    assert SimConfig(margin_m=0.01).substeps(0.5) == 2
    with pytest.raises(UvrpError, match="speed: 0.5 m/s flies 0.0125 m per control step .* margin \\(0 m\\)"):
        SimConfig(margin_m=0.0).substeps(0.5)


def test_two_drones_passing_through_each_other_between_steps_are_seen():
    # At both ends of the step they are a metre apart, but they swap places through one point.
    from uvrp.sim.flight import Record, _separation

    rec, colliding = Record(flown=[0.0, 0.0]), set()
    before = np.array([[0.0, 0.0, 0.5], [1.0, 0.0, 0.5]])
    track = np.array([before, before[::-1]])
    _separation(rec, track, np.zeros((2, 2), bool), np.triu(np.ones((2, 2), bool), 1), colliding, 0.15)
    assert rec.min_separation == pytest.approx(0.0) and rec.collisions == 1 and colliding == {(0, 1)}


def test_a_fast_plan_flies_in_substeps_and_keeps_the_safety_distance(small_plan):
    p, s = small_plan
    r = simulate(p.replace(speed=2.0), s, seed=0).report
    assert r.delivered == 2 and r.collisions == 0 and r.min_separation_m >= SimConfig().safety_m


@pytest.mark.parametrize("wrong", [np.ones((2, 3), bool), np.ones((2, 3), complex), np.full((2, 3), "1.0"),
                                   np.ma.masked_array(np.zeros((2, 3)), mask=True), np.full((2, 3), 1e200)])
def test_a_world_answering_what_is_not_a_position_is_refused(small_plan, wrong):
    p, s = small_plan
    with pytest.raises(UvrpError, match=r"world.positions\(\): must return a \(2, 3\) array of real coordinates"):
        simulate(p, s, world=_IdealWorld(p, wrong_after=3, wrong=wrong))


class _BrokenWorld(_IdealWorld):
    def follow(self, setpoints, velocities):
        if self.steps >= 3:
            raise RuntimeError("motor 2")
        super().follow(setpoints, velocities)

    def close(self):
        raise OSError("radio gone")


def test_a_world_that_raises_names_its_method_and_a_failing_close_does_not_hide_why_the_flight_ended(small_plan):
    p, s = small_plan
    with pytest.raises(UvrpError, match=r"world.follow\(\): raised RuntimeError: motor 2"):
        simulate(p, s, world=_BrokenWorld(p))


def test_substeps_want_a_positive_speed_and_a_quadrotor_a_period_its_physics_divides():
    for speed in (math.nan, -1.0, 0.0, "1"):
        with pytest.raises(UvrpError, match="speed: must be a positive number"):
            SimConfig().substeps(speed)
    with pytest.raises(UvrpError, match="more than 64 substeps"):
        SimConfig(margin_m=1e-320).substeps(0.5)
    with pytest.raises(UvrpError, match="SimConfig.dt: with quadrotor dynamics a multiple of 1/120 s"):
        SimConfig(dynamics="quadrotor", dt=0.02)
    assert SimConfig(gui=np.bool_(False)).gui is False


def test_a_plan_must_reach_every_agent_before_it_takes_effect(small_plan):
    # Published at the first step after planning, read at the first step after the bus brings it.
    with pytest.raises(UvrpError, match=r"SimConfig.commit_s: .* at least latency_s \+ 2 dt = 1.004 s"):
        SimConfig(dt=0.5)
    p, s = small_plan
    r = simulate(p, s, SimConfig(dt=0.5, commit_s=1.004), seed=4).report
    assert r.late_plans == 0 and r.collisions == 0 and r.min_separation_m >= SimConfig().safety_m


def test_a_problem_far_from_the_origin_flies_as_it_does_near_it(small_plan):
    # Coordinates up to the problem's 1e7 m: the flight does not depend on where it is.
    p, s = small_plan
    far = p.replace(drones=tuple(Drone((d.depot[0] + 5e6, d.depot[1] - 9.9e6)) for d in p.drones),
                    missions=tuple(Mission((m.pickup[0] + 5e6, m.pickup[1] - 9.9e6),
                                           (m.delivery[0] + 5e6, m.delivery[1] - 9.9e6), m.weight)
                                   for m in p.missions))
    near, away = simulate(p, s, seed=1).report, simulate(far, s, seed=1).report
    assert (away.delivered, away.collisions, away.deadlock) == (2, 0, False)
    assert away.actual_time_s == near.actual_time_s


def test_the_least_commit_allows_for_rounding_and_a_long_latency_is_not_a_deadlock(small_plan):
    assert SimConfig(dt=0.1, latency_s=0.1, commit_s=0.3).commit_s == 0.3  # 0.1 + 2 * 0.1 is 0.30000000000000004
    p, s = small_plan
    r = simulate(p, s, SimConfig(latency_s=10.0, commit_s=10.05), seed=1).report
    assert (r.delivered, r.deadlock, r.late_plans, r.collisions) == (2, False, 0, 0)
