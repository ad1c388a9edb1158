"""The real cflib stack (Crazyflie, SyncCrazyflie, Swarm) against `FakeCrazyflie` over UDP through
`uvrp.flight.udplink`: connecting, log, params, setpoints, swarms and lost links, no hardware."""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Iterator
from itertools import pairwise
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("cflib")

import cflib.crtp  # noqa: E402
from cflib.crazyflie import Crazyflie  # noqa: E402
from cflib.crazyflie.log import LogConfig  # noqa: E402
from cflib.crazyflie.swarm import CachedCfFactory, Swarm  # noqa: E402
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie  # noqa: E402
from cflib.crtp.udpdriver import UdpDriver  # noqa: E402
from fake_crazyflie import COMMANDER_TIMEOUT_S, FakeCrazyflie  # noqa: E402
from uvrp.flight import udplink  # noqa: E402

START = (0.5, -0.5, 0.0)
RATE_HZ = 40


@pytest.fixture(scope="module", autouse=True)
def drivers() -> None:
    cflib.crtp.init_drivers()
    udplink.install()


@pytest.fixture
def fake() -> Iterator[FakeCrazyflie]:
    with FakeCrazyflie(initial_position=START) as f:
        yield f
    assert not f.commands_of("unhandled"), "cflib sent packets the fake does not understand"


def wait_until(condition: Callable[[], bool], timeout: float = 2.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def open_sync(uri: str, cache: Path) -> SyncCrazyflie:
    """A SyncCrazyflie connected to `uri` with all parameters read. SyncCrazyflie itself waits
    forever for a Crazyflie that does not answer; this fails the test after a few seconds."""
    scf = SyncCrazyflie(uri, cf=Crazyflie(rw_cache=str(cache)))
    opener = threading.Thread(target=scf.open_link, daemon=True)
    opener.start()
    opener.join(timeout=5)
    assert scf.is_link_open(), f"no connection to {uri}"
    assert wait_until(scf.is_params_updated, 5), "parameters not read"
    return scf


@pytest.fixture
def scf(fake: FakeCrazyflie, tmp_path: Path) -> Iterator[SyncCrazyflie]:
    link = open_sync(fake.uri, tmp_path)
    yield link
    link.close_link()


def log_queue(cf: Crazyflie, names: list[str], period_ms: int = 100) -> queue.Queue[tuple[int, dict[str, Any]]]:
    """Start a log block of `names`; its samples arrive in the returned queue as (timestamp, values)."""
    samples: queue.Queue[tuple[int, dict[str, Any]]] = queue.Queue()
    config = LogConfig(name="test", period_in_ms=period_ms)
    for name in names:
        config.add_variable(name)  # fetched as stored, the type comes from the fake's TOC
    cf.log.add_config(config)
    config.data_received_cb.add_callback(lambda stamp, values, _: samples.put((stamp, values)))
    config.start()
    return samples


def stream(send: Callable[[float], None], duration: float) -> None:
    """Call `send(t)` at RATE_HZ for `duration` seconds, t the time since the first call."""
    start = time.monotonic()
    while (t := time.monotonic() - start) < duration:
        send(t)
        time.sleep(1 / RATE_HZ)


def test_install_makes_cflib_open_udp_uris_with_udplink():
    cflib.crtp.init_drivers()  # a second initialisation brings cflib's UdpDriver back
    udplink.install()
    udplink.install()
    assert UdpDriver not in cflib.crtp.CLASSES and udplink.UdpLink in cflib.crtp.CLASSES
    link = cflib.crtp.get_link_driver("udp://127.0.0.1:9")
    assert isinstance(link, udplink.UdpLink) and link.get_name() == "udp"
    assert link.receive_packet(0) is None and link.receive_packet(0.01) is None
    link.close()


def test_connects_fully_and_caches_the_tocs(fake, tmp_path, caplog):
    first = open_sync(fake.uri, tmp_path)
    assert first.cf.param.values["stabilizer"]["estimator"] == "2"
    assert first.cf.log.toc.get_element_by_complete_name("pm.state").ctype == "uint8_t"
    first.close_link()
    assert len(list(tmp_path.glob("*.json"))) == 2  # the log and the param TOC, by CRC
    with caplog.at_level(logging.INFO, logger="cflib.crazyflie.toc"):
        second = open_sync(fake.uri, tmp_path)
    second.close_link()
    assert "TOC for port [5] found in cache" in caplog.text
    assert "TOC for port [2] found in cache" in caplog.text
    assert [values for _, values in fake.commands_of("rpyt")] == [(0.0, 0.0, 0.0, 0)] * 2  # on each close


def test_log_block_streams_position_and_battery(fake, scf):
    samples = log_queue(scf.cf, ["stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "pm.vbat", "pm.state"])
    stamps = []
    for _ in range(3):
        stamp, values = samples.get(timeout=1)
        stamps.append(stamp)
        assert values["stateEstimate.x"] == pytest.approx(START[0])
        assert values["stateEstimate.y"] == pytest.approx(START[1])
        assert values["stateEstimate.z"] == 0.0
        assert values["pm.vbat"] == pytest.approx(4.0) and values["pm.state"] == 0
    assert [b - a for a, b in pairwise(stamps)] == pytest.approx([100, 100], abs=30)  # 10 Hz, in ms
    assert fake.commands_of("log_start")[0][1] == (1, 100)
    fake.vbat = 3.0
    latest = [samples.get(timeout=1)[1] for _ in range(2)][-1]  # one may have been on its way
    assert latest["pm.vbat"] == pytest.approx(3.0) and latest["pm.state"] == 3  # low power


def test_param_write_reaches_the_drone(fake, scf):
    scf.cf.param.set_value("stabilizer.estimator", 3)
    assert wait_until(lambda: scf.cf.param.values["stabilizer"]["estimator"] == "3")  # the echo came back
    assert fake.params["stabilizer.estimator"] == 3
    assert [values for _, values in fake.commands_of("param_write")] == [("stabilizer.estimator", 3)]


def test_full_state_setpoints_fly_the_drone_and_stop_turns_the_motors_off(fake, scf):
    target, duration = (1.0, 0.0, 0.8), 0.6
    velocity = tuple((b - a) / duration for a, b in zip(START, target, strict=True))

    def send(t: float) -> None:
        s = min(t / duration, 1.0)  # a straight ramp to the target, then hold it
        pos = [a + s * (b - a) for a, b in zip(START, target, strict=True)]
        vel = velocity if s < 1 else (0.0, 0.0, 0.0)
        scf.cf.commander.send_full_state_setpoint(pos, vel, [0, 0, 0], [0, 0, 0, 1], 0, 0, 0)

    stream(send, duration + 0.4)
    assert fake.motors_on
    assert fake.position == pytest.approx(target, abs=0.03)
    received = fake.commands_of("full_state")
    assert len(received) > 25
    assert received[-1][1] == (target, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # mm resolution: exact here
    scf.cf.commander.send_stop_setpoint()
    assert wait_until(lambda: not fake.motors_on, 0.2)
    assert wait_until(lambda: fake.position[2] == 0.0, 1.0)  # fell down
    assert fake.commands[-1][1] == "stop"


def test_position_setpoints_until_the_commander_times_out(fake, scf):
    target = (0.0, 0.5, 1.0)
    stream(lambda t: scf.cf.commander.send_position_setpoint(*target, 0), 0.8)
    assert fake.motors_on and fake.position == pytest.approx(target, abs=0.03)
    last, values = fake.commands_of("position")[-1]
    assert values == (*target, 0.0)
    # No more setpoints: the motors stay on until the commander's timeout, then the drone falls.
    assert wait_until(lambda: not fake.motors_on, COMMANDER_TIMEOUT_S + 0.2)
    assert time.monotonic() - last >= COMMANDER_TIMEOUT_S  # the fake records on the same clock
    assert wait_until(lambda: fake.position[2] == 0.0, 1.0)


def test_notify_setpoint_stop_ends_the_setpoint_stream(fake, scf):
    stream(lambda t: scf.cf.commander.send_position_setpoint(0.5, -0.5, 0.5, 0), 0.2)
    scf.cf.commander.send_notify_setpoint_stop(100)
    assert wait_until(lambda: [values for _, values in fake.commands_of("notify_stop")] == [(100,)])
    assert wait_until(lambda: not fake.motors_on, 0.3)


def test_a_swarm_of_two_fakes(tmp_path):
    with FakeCrazyflie((0.0, 0.0, 0.0)) as one, FakeCrazyflie((1.0, 0.0, 0.0)) as two:
        targets = {one.uri: (0.0, 0.5, 0.6), two.uri: (1.0, 0.5, 0.9)}
        with Swarm(list(targets), factory=CachedCfFactory(rw_cache=str(tmp_path))) as swarm:
            positions = swarm.get_estimated_positions()
            assert positions[one.uri] == pytest.approx((0.0, 0.0, 0.0))
            assert positions[two.uri] == pytest.approx((1.0, 0.0, 0.0))

            def fly(scf: SyncCrazyflie, target: tuple[float, float, float]) -> None:
                stream(lambda t: scf.cf.commander.send_position_setpoint(*target, 0), 0.8)

            swarm.parallel_safe(fly, args_dict={uri: [target] for uri, target in targets.items()})
            assert one.position == pytest.approx(targets[one.uri], abs=0.03)
            assert two.position == pytest.approx(targets[two.uri], abs=0.03)
        for fake in (one, two):  # closing the links sent thrust 0: motors off
            assert fake.commands[-1][1] == "rpyt" and not fake.motors_on


def test_a_silent_drone_is_not_noticed_but_its_log_stops(fake, scf):
    """cflib 0.1.28 has no link watchdog for UDP: only the radio driver counts missing acks. A
    peer that goes silent keeps the connection "up"; the log stream just stops."""
    lost = threading.Event()
    scf.cf.connection_lost.add_callback(lambda uri, message: lost.set())
    samples = log_queue(scf.cf, ["stateEstimate.z"])
    samples.get(timeout=1)
    stream(lambda t: scf.cf.commander.send_position_setpoint(0.5, -0.5, 0.5, 0), 0.2)
    fake.drop_link()
    time.sleep(0.15)  # what was already on its way
    while not samples.empty():
        samples.get()
    assert wait_until(lambda: not fake.motors_on, COMMANDER_TIMEOUT_S + 0.2)  # the drone's own timeout
    assert samples.empty() and not lost.is_set()
    assert scf.is_link_open() and scf.cf.is_connected()


def test_connecting_to_a_port_nobody_listens_on_fails():
    with FakeCrazyflie() as fake:
        uri = fake.uri
    scf = SyncCrazyflie(uri, cf=Crazyflie())
    with pytest.raises(Exception, match="UdpLink"):
        scf.open_link()  # refused at once: the ICMP error surfaces on UdpLink's socket


def test_a_closed_drone_socket_is_reported_as_connection_lost(fake, scf):
    """When the peer's socket is gone, the ICMP "port unreachable" the next ping (cflib pings every
    100 ms) provokes makes the socket fail: UdpLink reports it and cflib calls connection_lost."""
    lost: queue.Queue[str] = queue.Queue()
    scf.cf.connection_lost.add_callback(lambda uri, message: lost.put(message))
    fake.close()
    assert "UdpLink" in lost.get(timeout=1)
    assert not scf.is_link_open() and scf.cf.link is None
