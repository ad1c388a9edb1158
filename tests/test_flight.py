"""The flight backend (`uvrp.flight`): fleet files, the dry run, and whole flights through cflib's
UDP link against simulated Crazyflies (`fake_crazyflie`) that decode the real CRTP packets:
a (3, 6) plan to the end, Ctrl-C and a lost link landing everyone, a low battery refused."""

from __future__ import annotations

import itertools
import math
import signal
import subprocess
import sys
import threading
from contextlib import ExitStack

import numpy as np
import pytest
import yaml

pytest.importorskip("cflib")

from fake_crazyflie import FakeCrazyflie  # noqa: E402
from uvrp import UvrpError, generate, solve  # noqa: E402
from uvrp.cli import main  # noqa: E402
from uvrp.flight import FlightAbort, fleet_from_dict, fly, read_fleet  # noqa: E402
from uvrp.flight.landing import landing_trajectories  # noqa: E402
from uvrp.io import write_problem, write_solution  # noqa: E402


@pytest.fixture(scope="module")
def plan():
    p = generate("paper", 3, 6, 1, min_depot_separation=0.6)
    return p, solve(p, "lns", seed=1, params={"threads": 1}).solution


def fleet_dict(problem, uris):
    return {"robots": {f"cf{k + 1}": {"enabled": True, "uri": uri, "initial_position": [*d.depot, 0.0]}
                       for k, (d, uri) in enumerate(zip(problem.drones, uris))}}


# ---- fleet files


def test_each_robot_flies_the_drone_whose_depot_it_stands_on(plan):
    p, _ = plan
    data = fleet_dict(p, ["radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E702", "udp://127.0.0.1:1"])
    robots = data["robots"]
    robots["spare"] = {"enabled": False, "uri": "radio://0/80/2M/E7E7E7E7FF", "initial_position": [9, 9, 0]}
    # Listed in another order than the drones: the positions decide.
    data["robots"] = dict(reversed(list(robots.items())))
    fleet = fleet_from_dict(data, p)
    assert [r.name for r in fleet.robots] == ["cf1", "cf2", "cf3"]
    assert fleet.uri(2) == "udp://127.0.0.1:1"


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d.pop("robots"), "needs a 'robots' mapping"),
    (lambda d: d["robots"]["cf1"].update(uri="tcp://x"), "robots.cf1.uri: must be a Crazyflie URI"),
    (lambda d: d["robots"]["cf2"].update(uri=d["robots"]["cf1"]["uri"]), "used by more than one robot"),
    (lambda d: d["robots"]["cf1"].update(initial_position=[0, "a", 0]), "robots.cf1.initial_position: must be"),
    (lambda d: d["robots"]["cf1"].update(initial_position=[9.0, 9.0, 0.0]), "robots.cf1.initial_position"),
    (lambda d: d["robots"]["cf2"].update(initial_position=d["robots"]["cf1"]["initial_position"]),
     "both stand on drones[0]'s depot"),
    (lambda d: d["robots"]["cf3"].update(enabled=False), "2 enabled robots for 3 drones"),
    (lambda d: d["robots"]["cf3"].update(enabled="yes"), "robots.cf3.enabled: must be true or false"),
    # One link written two ways (found by a hostile review): two robots would fly one Crazyflie.
    (lambda d: d["robots"]["cf2"].update(uri="radio://1/80/2M/e7e7e7e700"), "used by more than one robot"),
    (lambda d: (d["robots"]["cf1"].update(uri="radio://0/80/2M/E7E7E701"), d["robots"]["cf2"].update(uri="radio://0/80/2M/00E7E7E701")),
     "used by more than one robot"),
    (lambda d: (d["robots"]["cf1"].update(uri="radio://0/80/2M"), d["robots"]["cf2"].update(uri="radio://0/80/2M/E7E7E7E7E7")),
     "used by more than one robot"),
    (lambda d: (d["robots"]["cf1"].update(uri="usb://0"), d["robots"]["cf2"].update(uri="usb://00")), "used by more than one robot"),
    (lambda d: (d["robots"]["cf1"].update(uri="udp://localhost:1000"), d["robots"]["cf2"].update(uri="udp://LOCALHOST:1000")),
     "used by more than one robot"),
    (lambda d: d["robots"]["cf1"].update(uri="radio://0/999/2M/E7E7E7E701"), "robots.cf1.uri: must be"),
    (lambda d: d["robots"]["cf1"].update(uri="udp://localhost:0"), "robots.cf1.uri: must be"),
    (lambda d: d["robots"]["cf1"].update(uri="udp://localhost:99999"), "robots.cf1.uri: must be"),
    (lambda d: d["robots"]["cf1"].update(uri="usb://\u0663"), "robots.cf1.uri: must be"),
    (lambda d: d["robots"]["cf1"].update(uri="usb://0\n"), "robots.cf1.uri: must be"),
    (lambda d: d["robots"]["cf1"]["initial_position"].__setitem__(2, 1e300), "z must be in"),
])
def test_a_bad_fleet_file_is_refused_with_the_robot_named(plan, change, message):
    p, _ = plan
    data = fleet_dict(p, [f"radio://0/80/2M/E7E7E7E70{k}" for k in range(3)])
    change(data)
    with pytest.raises(UvrpError, match=message.replace("[", r"\[").replace("'", "'")):
        fleet_from_dict(data, p)


def test_a_robot_named_twice_is_refused(tmp_path, plan):
    p, _ = plan
    text = yaml.safe_dump(fleet_dict(p, [f"radio://0/80/2M/E7E7E7E70{k}" for k in range(3)]))
    (tmp_path / "f.yaml").write_text(text.replace("  cf2:", "  cf1:"))
    with pytest.raises(UvrpError, match="'cf1' appears twice"):
        read_fleet(tmp_path / "f.yaml", p)


def test_an_alias_bomb_is_refused_in_one_short_line(tmp_path, plan):
    # 381 bytes that stand for 9^9 strings: the message must not write them out.
    p, _ = plan
    lines = ["a: &a [" + ", ".join(["x"] * 9) + "]"]
    for prev, name in zip("abcdefgh", "bcdefghi"):
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    lines.append("robots: {cf1: {uri: *i, initial_position: [0, 0, 0]}}")
    (tmp_path / "f.yaml").write_text("\n".join(lines) + "\n")
    with pytest.raises(UvrpError, match="robots.cf1.uri: must be") as e:
        read_fleet(tmp_path / "f.yaml", p)
    assert len(str(e.value)) < 400


def test_a_fleet_file_that_is_not_yaml_is_one_line_error(tmp_path, plan, capsys):
    p, s = plan
    write_problem(tmp_path / "p.json", p)
    write_solution(tmp_path / "s.json", s)
    (tmp_path / "f.yaml").write_text("robots: [unclosed\n")
    assert main(["fly", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "--fleet", str(tmp_path / "f.yaml"),
                 "--dry-run", "-q"]) == 2
    err = capsys.readouterr().err
    assert "not a YAML file" in err and len(err.strip().splitlines()) == 1


# ---- the dry run


def test_the_dry_run_prints_every_drones_commands_in_order(tmp_path, plan, capsys):
    p, s = plan
    write_problem(tmp_path / "p.json", p)
    write_solution(tmp_path / "s.json", s)
    import yaml

    (tmp_path / "f.yaml").write_text(yaml.safe_dump(fleet_dict(p, [f"radio://0/80/2M/E7E7E7E70{k}" for k in range(3)])))
    assert main(["fly", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "--fleet", str(tmp_path / "f.yaml"),
                 "--dry-run", "-q"]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "s.flightlog.json").exists()
    sections = out.split("drones[")[1:]
    assert len(sections) == 3
    for k, text in enumerate(sections):
        kinds = [line.split()[2] if line.split()[1] == "s" else line.split()[2] for line in text.splitlines()[1:]
                 if line.startswith("  ") and len(line.split()) > 2]
        assert kinds[:3] == ["connect", "log_start", "check"]
        assert kinds[-2:] == ["stop", "close_link"]
        assert "full_state" in kinds and "land" in kinds
        missions = [m for m in range(p.num_missions) if k in s.drones[m]]
        for m in missions:  # every lift and drop of the drone's missions, lift first
            assert text.index(f"pickup mission {m}\n") < text.index(f"drop mission {m}\n")
    assert "payloads delivered: 6/6; collisions: 0" in out


# ---- landing


@pytest.mark.parametrize("stacked", [False, True])
def test_an_emergency_landing_keeps_drones_apart_even_when_one_is_above_another(stacked):
    clearance = 0.27
    positions = {0: (1.0, 1.0, 0.43), 1: (1.0 if stacked else 1.5, 1.0, 0.7), 2: (2.0, 1.0, 0.7)}
    ways = landing_trajectories(positions, 0.05, clearance)
    end = max(tr.end for tr in ways.values())
    for t in [end * j / 400 for j in range(401)]:
        for a, b in itertools.combinations(ways, 2):
            pa, pb = ways[a].at(t), ways[b].at(t)
            assert math.dist(pa, pb) >= clearance - 1e-9 or min(pa[2], pb[2]) <= 0.05 + 1e-9 and \
                math.dist(pa[:2], pb[:2]) >= clearance
    assert all(tr.points[-1][2] == pytest.approx(0.05) for tr in ways.values())


# ---- whole flights through cflib's UDP link


@pytest.fixture
def fakes(plan):
    p, _ = plan
    with ExitStack() as stack:
        yield [stack.enter_context(FakeCrazyflie(initial_position=(*d.depot, 0.0))) for d in p.drones]


def _fleet(plan, fakes):
    p, _ = plan
    return fleet_from_dict(fleet_dict(p, [f.uri for f in fakes]), p)


def _landed(fake) -> bool:
    return not fake.motors_on and fake.position[2] < 0.06


def test_a_3x6_plan_flies_to_the_end_on_simulated_crazyflies(plan, fakes, tmp_path):
    p, s = plan
    result = fly(p, s, _fleet(plan, fakes), cache_dir=tmp_path)
    r = result.report
    assert r.delivered == 6 and r.collisions == 0 and not r.deadlock
    # The estimates came back and fed the agents (a dry run's drones track exactly: 0 there).
    assert 0 < r.tracking_error_mean_m < 0.05
    for k, fake in enumerate(fakes):
        kinds = [kind for _, kind, _ in fake.commands]
        # Set up before the first setpoint; a stream of full-state setpoints; motors off at the end.
        first = kinds.index("full_state")
        assert "log_start" in kinds[:first] and "param_write" in kinds[:first]
        assert kinds.count("full_state") > 100 and "stop" in kinds[first:]
        assert math.dist(fake.position[:2], p.drones[k].depot) < 0.05 and _landed(fake)


def test_a_low_battery_is_refused_before_anything_takes_off(plan, tmp_path):
    p, s = plan
    with ExitStack() as stack:
        fakes = [stack.enter_context(FakeCrazyflie(initial_position=(*d.depot, 0.0), vbat=3.5 if k == 1 else 4.0))
                 for k, d in enumerate(p.drones)]
        with pytest.raises(UvrpError, match=r"drones\[1\] .*battery 3\.50 V"):
            fly(p, s, _fleet(plan, fakes), cache_dir=tmp_path)
        assert all(not f.commands_of("full_state") for f in fakes)


def _interrupt_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, signal.raise_signal, (signal.SIGINT,))
    timer.start()
    return timer


def test_ctrl_c_lands_every_drone(plan, fakes, tmp_path):
    p, s = plan
    # A process started in the background by a non-interactive shell ignores SIGINT; Python's
    # own handler makes Ctrl-C a KeyboardInterrupt, as in a terminal.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _interrupt_after(4.0)
        with pytest.raises(KeyboardInterrupt):
            fly(p, s, _fleet(plan, fakes), cache_dir=tmp_path)
    finally:
        signal.signal(signal.SIGINT, previous)
    for fake in fakes:
        assert fake.commands_of("full_state") and _landed(fake)
        assert fake.commands[-1][1] in ("stop", "rpyt")  # nothing after the motors went off but the link's close


def test_a_lost_link_ends_the_flight_and_the_others_land(plan, fakes, tmp_path):
    p, s = plan
    threading.Timer(4.0, fakes[0].drop_link).start()
    with pytest.raises(FlightAbort, match=r"drones\[0\] .*link lost"):
        fly(p, s, _fleet(plan, fakes), cache_dir=tmp_path)
    for fake in fakes[1:]:
        assert _landed(fake)
    # The silent one stopped hearing setpoints: its commander timeout cut its motors.
    assert not fakes[0].motors_on


def test_a_crazyflie_that_does_not_answer_is_a_one_line_error_not_a_hang(plan, fakes, tmp_path):
    p, s = plan
    fakes[2].drop_link()  # silent from the start
    import uvrp.flight.crazyflies as cfs

    saved, cfs.CONNECT_TIMEOUT_S = cfs.CONNECT_TIMEOUT_S, 3.0
    try:
        with pytest.raises(UvrpError, match="could not connect every Crazyflie"):
            fly(p, s, _fleet(plan, fakes), cache_dir=tmp_path)
    finally:
        cfs.CONNECT_TIMEOUT_S = saved
    assert all(not f.commands_of("full_state") for f in fakes)


@pytest.mark.parametrize("uri", ["udp://127.0.0.1:{port}", "radio://0/80/2M/E7E7E7E7{k:02d}"])
def test_no_crazyflie_to_connect_to_is_one_line_with_its_cause(plan, tmp_path, uri):
    # A closed UDP port, or no Crazyradio dongle: cflib logs each failure with a traceback.
    p, s = plan
    write_problem(tmp_path / "p.json", p)
    write_solution(tmp_path / "s.json", s)
    fleet = fleet_dict(p, [uri.format(port=k + 19870, k=k) for k in range(p.num_drones)])
    (tmp_path / "fleet.yaml").write_text(yaml.safe_dump(fleet))
    out = subprocess.run([sys.executable, "-m", "uvrp.cli", "fly", str(tmp_path / "p.json"), str(tmp_path / "s.json"),
                          "--fleet", str(tmp_path / "fleet.yaml")], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "could not connect every Crazyflie (" in out.stderr, out.stderr
    assert "thread" not in out.stderr  # the cause, not cflib's "one or more threads raised"


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d["robots"]["cf1"].update(initial_position=[10**400, 1, 0]), "robots.cf1.initial_position: must be"),
    (lambda d: d["robots"]["cf1"].update(uri="radio://0/80/2M/E7\nE7\x1b[31m"), "robots.cf1.uri: must be"),
    (lambda d: d["robots"]["cf1"].update(uri="radio://"), "robots.cf1.uri: must be"),
    (lambda d: d["robots"].update({"a\nb": d["robots"].pop("cf1")}), "name must be printable"),
])
def test_hostile_fleet_entries_are_one_line_errors(plan, change, message):
    p, _ = plan
    data = fleet_dict(p, [f"radio://0/80/2M/E7E7E7E70{k}" for k in range(3)])
    change(data)
    with pytest.raises(UvrpError, match=message):
        fleet_from_dict(data, p)


def test_a_fleet_file_nested_too_deeply_is_one_line_error(tmp_path, plan):
    from uvrp.flight import read_fleet

    (tmp_path / "deep.yaml").write_text("robots: " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(UvrpError, match="not a (YAML|fleet) file"):
        read_fleet(tmp_path / "deep.yaml", plan[0])


def test_fly_refuses_another_problem_s_fleet_and_unclear_switches(plan):
    p, s = plan
    uris = ["radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E702", "radio://0/80/2M/E7E7E7E703"]
    other = generate("paper", 3, 6, 7, min_depot_separation=0.6)
    smaller = generate("paper", 2, 6, 5, min_depot_separation=0.6)
    own = fleet_from_dict(fleet_dict(p, uris), p)
    refused = [(dict(fleet=fleet_from_dict(fleet_dict(other, uris), other)), "does not stand on drones"),
               (dict(fleet=fleet_from_dict(fleet_dict(smaller, uris[:2]), smaller)), "2 robots for 3 drones"),
               (dict(fleet=None), "fleet: must be a uvrp.flight.Fleet"),
               (dict(fleet=own, dry_run=None), "dry_run: must be true or false"),
               (dict(fleet=own, config={}), "config: must be a uvrp.sim.SimConfig")]
    for args, message in refused:
        with pytest.raises(UvrpError, match=message):
            fly(p, s, **{"dry_run": True, **args})
    assert fly(p, s, own, dry_run=np.bool_(True), seed=np.int64(1)).report.delivered == p.num_missions


def test_a_flight_faster_than_the_margin_was_measured_at_is_refused_before_anything_flies(plan):
    p, s = plan
    fleet = fleet_from_dict(fleet_dict(p, [f"radio://0/80/2M/E7E7E7E70{k}" for k in range(p.num_drones)]), p)
    with pytest.raises(UvrpError, match="speed: a flight of Crazyflies at most 0.5 m/s"):
        fly(p.replace(speed=0.6), s, fleet, dry_run=True)


def test_a_flight_with_less_than_the_quadrotors_margin_is_refused(plan):
    from uvrp.sim import SimConfig
    p, s = plan
    fleet = fleet_from_dict(fleet_dict(p, [f"radio://0/80/2M/E7E7E7E70{k}" for k in range(p.num_drones)]), p)
    with pytest.raises(UvrpError, match="config: a flight of Crazyflies needs at least the quadrotor's margin"):
        fly(p, s, fleet, dry_run=True, config=SimConfig())
