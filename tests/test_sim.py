import json
import math

import pytest

from uvrp import Drone, Mission, Problem, generate, solve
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
    lifts = [e["t"] for e in r.log["events"] if e["kind"] == "lift"]
    picks = [e["t"] for e in r.log["events"] if e["kind"] == "pickup"]
    # A group lifts off once its pickup service time is over.
    assert all(any(abs(lt - pt - 1.0) < 0.03 for pt in picks) for lt in lifts)


def test_a_lone_drone_climbs_and_glides_at_45_degrees():
    # Depot -> pickup -> delivery -> depot, 2 m each way along a line: take-off and landing
    # each replace 0.45 m of level flight and 0.45 m of climb by a 45-degree slope of
    # 0.45 * sqrt(2) m; the time follows at 0.5 m/s.
    from uvrp import Solution
    from uvrp.sim import crazyflie

    p = Problem(drones=(Drone((0.5, 1.0)),), missions=(Mission((2.5, 1.0), (3.5, 1.0), 1.0),), speed=0.5)
    r = simulate(p, Solution((0,), ((0,),)), seed=0).report
    h = crazyflie.ALTITUDE_M - crazyflie.RADIUS_M
    extra = 2 * h * (math.sqrt(2) - 1)
    assert r.predicted_distance_m == pytest.approx(6.0)
    assert r.actual_distance_m == pytest.approx(6.0 + extra, abs=0.02)
    assert r.actual_time_s == pytest.approx((6.0 + extra) / 0.5, abs=0.1)


@pytest.mark.parametrize(("solver", "size", "seed"), [
    ("lns", (5, 25), 2618010926612992928), ("lns", (5, 25), 3531884427578417659),
    ("lns", (5, 25), 1701966186587989252), ("lns", (5, 25), 2010163693048779419),
    ("saga", (4, 20), 4361710073044691863), ("saga", (5, 25), 3171741989166892342),
    ("saga", (5, 25), 7743407640538598701), ("lns", (5, 30), 6416908073060355490)])
def test_crowded_runs_that_once_collided_or_jammed(solver, size, seed):
    # Runs from the predicted-vs-simulated experiment: one had a drone join its group from the
    # passing layer (and collide); the others jammed: on a drone that had stepped aside from
    # its own pickup, under a drone coming down onto its place, on a drone nudged off the
    # flight altitude, on a step-aside spot that was taken, two drones taking off side by side,
    # two groups waiting to lift at almost the same place, each in the other's formation, a
    # drone caught between layers (one above it, one beside it below).
    from uvrp.experiments.sim_vs_predicted import DEPOT_SEPARATION_M
    from uvrp.experiments.table2 import derived_seed

    p = generate("paper", *size, derived_seed(0, *size), min_depot_separation=DEPOT_SEPARATION_M)
    plan = solve(p, solver, seed=seed, params={"threads": 1} if solver == "lns" else None)
    r = simulate(p, plan.solution, seed=seed).report
    assert r.collisions == 0 and not r.deadlock and r.delivered == size[1]


@pytest.mark.parametrize("shortcut_m", [0.03, None])
def test_a_drone_on_a_needless_detour_takes_the_straight_way_at_its_next_look_ahead(shortcut_m):
    from uvrp import Solution
    from uvrp.schedule import Scheduler
    from uvrp.sim.backend import SimBackend

    p = Problem(drones=(Drone((0.5, 1.0)),), missions=(Mission((3.5, 1.0), (3.5, 2.0), 1.0),), speed=0.5)
    b = SimBackend(p, Solution((0,), ((0,),)), SimConfig(shortcut_m=shortcut_m))
    Scheduler(p, Solution((0,), ((0,),)), b).start()
    a = b.agents["d0"]
    while a.phase != "fly":
        b._tick()
    goal = a.goal
    a.path, a.segment_start = [(2.0, 2.0), goal], a.centre  # as if planned round someone now gone
    for _ in range(int(0.5 / b.cfg.dt)):
        b._tick()
    if shortcut_m is None:
        assert a.path[0] == (2.0, 2.0)
    else:
        assert a.path == [goal]
    b.close()
