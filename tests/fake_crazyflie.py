"""A simulated Crazyflie that speaks CRTP over UDP, for tests of code that flies through cflib.

`FakeCrazyflie` listens on 127.0.0.1 and answers the packets cflib (0.1.28, through
`uvrp.flight.udplink.UdpLink`) sends as the firmware would, enough for `Crazyflie`,
`SyncCrazyflie` and `Swarm` to connect fully and fly:

- link service (port 15): echo (cflib's latency pings) and the "Bitcraze Crazyflie" source
  answer; platform (port 13): the CRTP protocol version; memory (port 4): no memories;
- log (port 5): a TOC (V2 commands), blocks created / appended (V2), started, stopped, deleted
  and reset, data streamed at each block's period;
- param (port 2): a TOC, reads and writes of a few uint8 parameters;
- generic commander (port 7): STOP, FULL_STATE and POSITION setpoints and NOTIFY_SETPOINT_STOP;
  legacy commander (port 3): thrust 0 (what cflib sends when it closes a link) stops the motors.

The body: while setpoints keep coming the drone follows the commanded position with a first-order
lag of `TAU_S` (plus FULL_STATE's velocity as feed-forward). A STOP, a thrust-0 setpoint or no
setpoint for `COMMANDER_TIMEOUT_S` turns the motors off and it falls to the ground. Time is wall
time: a firmware thread integrates the body and streams log data every `TICK_S`.

Everything the drone is told is recorded in `commands` as `(time, kind, values)`, `time` from
`time.monotonic()`; connection plumbing (echo pings, TOC downloads, version and memory queries) is
not recorded, packets the fake does not understand are (kind 'unhandled').
"""

from __future__ import annotations

import errno
import math
import socket
import struct
import threading
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Any

#: CRTP ports.
PARAM, COMMANDER, MEM, LOG, COMMANDER_GENERIC, PLATFORM, LINK = 2, 3, 4, 5, 7, 13, 15

#: The CRTP protocol version reported (>= 4: cflib uses the V2 TOC and log commands; > 8: it uses
#: the current, not the legacy, velocity/hover setpoint types).
PROTOCOL_VERSION = 9
#: The firmware thread's period: body integration and the log period's granularity (10 ms in CRTP).
TICK_S = 0.01
#: Time constant of the position lag while setpoints stream.
TAU_S = 0.1
#: With no new setpoint for this long the firmware's commander stops the motors.
COMMANDER_TIMEOUT_S = 0.5
#: Below this battery voltage pm.state reports low power (3), else battery (0).
LOW_BATTERY_V = 3.2
GRAVITY = 9.81

#: Log variable types (ids as in the CRTP log protocol) and how they are packed.
LOG_UINT8, LOG_FLOAT, LOG_FP16 = 0x01, 0x07, 0x08
LOG_FORMATS = {LOG_UINT8: "<B", 0x02: "<H", 0x03: "<I", 0x04: "<b", 0x05: "<h", 0x06: "<i", LOG_FLOAT: "<f",
               LOG_FP16: "<e"}
#: Payload bytes of a log data packet left for values (block id and timestamp take 4).
LOG_MAX_VALUES = 26
LOG_VARIABLES: tuple[tuple[str, int], ...] = (
    ("stateEstimate.x", LOG_FLOAT), ("stateEstimate.y", LOG_FLOAT), ("stateEstimate.z", LOG_FLOAT),
    ("pm.vbat", LOG_FLOAT), ("pm.state", LOG_UINT8),
    # cflib's Swarm.reset_estimators() waits for these to settle; this estimator is always settled.
    ("kalman.varPX", LOG_FLOAT), ("kalman.varPY", LOG_FLOAT), ("kalman.varPZ", LOG_FLOAT),
)
ESTIMATOR_VARIANCE = 1e-4

#: Parameter type id of uint8 in the CRTP param protocol; every parameter here is one.
PARAM_UINT8 = 0x08
PARAM_DEFAULTS: dict[str, int] = {
    "stabilizer.estimator": 2,  # Kalman
    "stabilizer.controller": 1,  # PID
    "commander.enHighLevel": 1,
    "kalman.resetEstimation": 0,
}

# Commands, by port and channel.
TOC_ITEM_V2, TOC_INFO_V2 = 2, 3
LOG_CREATE_V2, LOG_APPEND_V2 = 6, 7
LOG_DELETE, LOG_START, LOG_STOP, LOG_RESET = 2, 3, 4, 5
SETPOINT_STOP, SETPOINT_FULL_STATE, SETPOINT_POSITION = 0, 6, 7
META_NOTIFY_SETPOINT_STOP = 0
PLATFORM_VERSION_CHANNEL, VERSION_GET_PROTOCOL = 1, 0
MEM_INFO_NBR = 1
LINK_ECHO, LINK_SOURCE = 0, 1
LINK_MAGIC = b"Bitcraze Crazyflie"
CRTP_MAX_DATA = 30

Vec3 = tuple[float, float, float]


@dataclass
class _LogBlock:
    variables: list[tuple[int, int]]  # (log TOC index, type fetched as)
    period_s: float = 0.0
    next_due: float | None = None  # None while stopped


def _toc_entry(name: str, type_id: int) -> bytes:
    group, _, item = name.partition(".")
    return bytes((type_id,)) + group.encode() + b"\0" + item.encode() + b"\0"


def _toc_crc(entries: Sequence[bytes]) -> int:
    """A CRC over the TOC's contents: stable across runs, different for the log and param TOCs
    (cflib's TOC cache is keyed by CRC alone)."""
    return zlib.crc32(b"".join(entries))


def _pack(type_id: int, value: float) -> bytes:
    """`value` as a log variable fetched as `type_id`; integers are clamped to the type's range."""
    fmt = LOG_FORMATS[type_id]
    if type_id in (LOG_FLOAT, LOG_FP16):
        return struct.pack(fmt, value)
    bits = 8 * struct.calcsize(fmt)
    low, high = (-(1 << bits - 1), (1 << bits - 1) - 1) if fmt[1].islower() else (0, (1 << bits) - 1)
    return struct.pack(fmt, min(max(int(value), low), high))


class FakeCrazyflie:
    """A simulated Crazyflie on `uri` (`udp://127.0.0.1:PORT`); see the module docstring."""

    def __init__(self, initial_position: Vec3 = (0.0, 0.0, 0.0), vbat: float = 4.0, port: int = 0) -> None:
        #: Battery voltage reported as pm.vbat; tests may change it at any time.
        self.vbat = vbat
        self._lock = threading.Lock()
        x, y, z = initial_position
        self._position = [x, y, z]
        self._fall_speed = 0.0
        self._motors_on = False
        self._target: Vec3 = (x, y, z)
        self._feed_forward: Vec3 = (0.0, 0.0, 0.0)
        self._setpoint_deadline = 0.0
        self._params = dict(PARAM_DEFAULTS)
        self._param_names = list(PARAM_DEFAULTS)
        self._log_blocks: dict[int, _LogBlock] = {}
        self._commands: list[tuple[float, str, Any]] = []
        self._peer: tuple[str, int] | None = None
        self._dropped = False
        self._log_toc = [_toc_entry(name, type_id) for name, type_id in LOG_VARIABLES]
        self._param_toc = [_toc_entry(name, PARAM_UINT8) for name in self._param_names]
        self._t0 = time.monotonic()

        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind(("127.0.0.1", port))
        self._socket.settimeout(0.05)  # so the receive thread notices close()
        #: The URI to connect to.
        self.uri = f"udp://127.0.0.1:{self._socket.getsockname()[1]}"
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._receive_loop, name=f"fake cf rx {self.uri}", daemon=True),
                         threading.Thread(target=self._firmware_loop, name=f"fake cf fw {self.uri}", daemon=True)]
        for thread in self._threads:
            thread.start()

    # -- what tests look at ---------------------------------------------------------------------

    @property
    def position(self) -> Vec3:
        with self._lock:
            x, y, z = self._position
        return x, y, z

    @property
    def motors_on(self) -> bool:
        return self._motors_on

    @property
    def commands(self) -> list[tuple[float, str, Any]]:
        """A copy of everything received so far, as `(time.monotonic(), kind, values)`."""
        with self._lock:
            return list(self._commands)

    def commands_of(self, kind: str) -> list[tuple[float, Any]]:
        """`(time, values)` of the received commands of one kind."""
        return [(t, values) for t, k, values in self.commands if k == kind]

    @property
    def params(self) -> dict[str, int]:
        with self._lock:
            return dict(self._params)

    def drop_link(self) -> None:
        """Lose the link: from now on the drone ignores every packet and sends nothing (its body
        goes on: without setpoints the commander times out and it falls)."""
        self._dropped = True

    def close(self) -> None:
        """Stop the drone's threads and close its socket (again: nothing happens)."""
        self._stop.set()
        for thread in self._threads:
            thread.join()
        self._socket.close()

    def __enter__(self) -> FakeCrazyflie:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- the link -------------------------------------------------------------------------------

    def _receive_loop(self) -> None:
        while not self._stop.is_set():
            try:
                datagram, peer = self._socket.recvfrom(64)
            except TimeoutError:
                continue
            if self._dropped or not datagram:
                continue
            self._peer = peer
            header, data = datagram[0], datagram[1:]
            self._handle(header >> 4, header & 0x03, data)

    def _send(self, port: int, channel: int, data: bytes) -> None:
        peer = self._peer
        if peer is not None and not self._dropped:
            self._socket.sendto(bytes((port << 4 | channel,)) + data, peer)

    def _record(self, kind: str, values: Any = ()) -> None:
        with self._lock:
            self._commands.append((time.monotonic(), kind, values))

    def _handle(self, port: int, channel: int, data: bytes) -> None:
        handled = False
        if port == LINK:
            handled = self._link_service(channel, data)
        elif port == PLATFORM and channel == PLATFORM_VERSION_CHANNEL and data[:1] == bytes((VERSION_GET_PROTOCOL,)):
            self._send(PLATFORM, channel, bytes((VERSION_GET_PROTOCOL, PROTOCOL_VERSION)))
            handled = True
        elif port == MEM and channel == 0 and data[:1] == bytes((MEM_INFO_NBR,)):
            self._send(MEM, 0, bytes((MEM_INFO_NBR, 0)))
            handled = True
        elif port == LOG and channel == 0:
            handled = self._toc(LOG, self._log_toc, data)
        elif port == LOG and channel == 1:
            handled = self._log_control(data)
        elif port == PARAM and channel == 0:
            handled = self._toc(PARAM, self._param_toc, data)
        elif port == PARAM and channel in (1, 2):
            handled = self._param_access(channel, data)
        elif port == COMMANDER_GENERIC:
            handled = self._generic_commander(channel, data)
        elif port == COMMANDER and channel == 0 and len(data) == 14:
            roll, pitch, yawrate, thrust = struct.unpack("<fffH", data)
            self._record("rpyt", (roll, pitch, yawrate, thrust))
            if thrust == 0:  # attitude control is not simulated: only "motors off" acts
                self._motors_off()
            handled = True
        if not handled:
            self._record("unhandled", (port, channel, bytes(data)))

    def _link_service(self, channel: int, data: bytes) -> bool:
        if channel == LINK_ECHO:
            self._send(LINK, LINK_ECHO, data)
        elif channel == LINK_SOURCE:
            self._record("connect")
            self._send(LINK, LINK_SOURCE, LINK_MAGIC.ljust(CRTP_MAX_DATA, b"\0"))
        else:
            return False
        return True

    def _toc(self, port: int, entries: list[bytes], data: bytes) -> bool:
        if data[:1] == bytes((TOC_INFO_V2,)):
            # Item count, CRC; then (read by newer clients only) the log's max packet and ops.
            self._send(port, 0, struct.pack("<BHIBB", TOC_INFO_V2, len(entries), _toc_crc(entries), 16, 128))
        elif data[:1] == bytes((TOC_ITEM_V2,)) and len(data) >= 3:
            index = struct.unpack_from("<H", data, 1)[0]
            if index >= len(entries):
                return False
            self._send(port, 0, data[:3] + entries[index])
        else:
            return False
        return True

    # -- log ------------------------------------------------------------------------------------

    def _log_control(self, data: bytes) -> bool:
        command = data[0] if data else -1
        block_id = data[1] if len(data) > 1 else 0
        if command in (LOG_CREATE_V2, LOG_APPEND_V2):
            status = self._log_add(command == LOG_CREATE_V2, block_id, data[2:])
        elif command == LOG_START and len(data) >= 3:
            period_ms = 10 * data[2]
            self._record("log_start", (block_id, period_ms))
            with self._lock:
                block = self._log_blocks.get(block_id)
                if block is not None:
                    block.period_s = period_ms / 1000
                    block.next_due = time.monotonic()
            status = 0 if block is not None else errno.ENOENT
        elif command == LOG_STOP:
            self._record("log_stop", (block_id,))
            with self._lock:
                block = self._log_blocks.get(block_id)
                if block is not None:
                    block.next_due = None
            status = 0 if block is not None else errno.ENOENT
        elif command == LOG_DELETE:
            self._record("log_delete", (block_id,))
            with self._lock:
                block = self._log_blocks.pop(block_id, None)
            status = 0 if block is not None else errno.ENOENT
        elif command == LOG_RESET:
            self._record("log_reset")
            with self._lock:
                self._log_blocks.clear()
            status, block_id = 0, 0
        else:
            return False
        self._send(LOG, 1, bytes((command, block_id, status)))
        return True

    def _log_add(self, create: bool, block_id: int, items: bytes) -> int:
        """Create (or append to) a block from V2 items `(fetch | stored << 4, index lo, index hi)`;
        the CRTP status."""
        variables = []
        for k in range(0, len(items) - 2, 3):
            fetch_as, index = items[k] & 0x0F, struct.unpack_from("<H", items, k + 1)[0]
            if index >= len(LOG_VARIABLES) or fetch_as not in LOG_FORMATS:
                return errno.ENOENT
            variables.append((index, fetch_as))
        self._record("log_create" if create else "log_append",
                     (block_id, [LOG_VARIABLES[index][0] for index, _ in variables]))
        with self._lock:
            block = self._log_blocks.get(block_id)
            if create and block is not None:
                return errno.EEXIST
            if not create and block is None:
                return errno.ENOENT
            existing = block.variables if block is not None else []
            size = sum(struct.calcsize(LOG_FORMATS[t]) for _, t in existing + variables)
            if size > LOG_MAX_VALUES:
                return errno.E2BIG
            if block is None:
                self._log_blocks[block_id] = _LogBlock(variables)
            else:
                block.variables.extend(variables)
        return 0

    def _log_value(self, index: int) -> float:
        """The current value of log variable `index` (the lock is held)."""
        name = LOG_VARIABLES[index][0]
        if name.startswith("stateEstimate."):
            return self._position["xyz".index(name[-1])]
        if name == "pm.vbat":
            return self.vbat
        if name == "pm.state":
            return 3 if self.vbat < LOW_BATTERY_V else 0
        return ESTIMATOR_VARIANCE

    def _log_packets(self, now: float) -> list[bytes]:
        """Data packets of the blocks that are due (the lock is held)."""
        stamp = int((now - self._t0) * 1000) & 0xFFFFFF
        packets = []
        for block_id, block in self._log_blocks.items():
            if block.next_due is None or now < block.next_due:
                continue
            values = b"".join(_pack(t, self._log_value(index)) for index, t in block.variables)
            packets.append(bytes((block_id,)) + stamp.to_bytes(3, "little") + values)
            # Keep the period's phase; after a stall (a slow test machine) restart from now.
            block.next_due = max(block.next_due + block.period_s, now)
        return packets

    # -- param ----------------------------------------------------------------------------------

    def _param_access(self, channel: int, data: bytes) -> bool:
        if len(data) < 2:
            return False
        index = struct.unpack_from("<H", data)[0]
        if index >= len(self._param_names):
            return False
        name = self._param_names[index]
        if channel == 1:  # read: id, status 0, value
            with self._lock:
                value = self._params[name]
            self._send(PARAM, 1, data[:2] + bytes((0, value)))
            return True
        if len(data) != 3:
            return False
        # write: the firmware sets the value and echoes the packet
        with self._lock:
            self._params[name] = data[2]
        self._record("param_write", (name, data[2]))
        self._send(PARAM, 2, data)
        return True

    # -- commander and body ---------------------------------------------------------------------

    def _generic_commander(self, channel: int, data: bytes) -> bool:
        kind = data[0] if data else -1
        now = time.monotonic()
        if channel == 0 and kind == SETPOINT_STOP:
            self._record("stop")
            self._motors_off()
        elif channel == 0 and kind == SETPOINT_FULL_STATE and len(data) == 29:
            # Positions in mm, velocities in mm/s, accelerations in mm/s^2 as int16; then the
            # compressed quaternion and the body rates, which this body ignores.
            x, y, z, vx, vy, vz, ax, ay, az = (v / 1000 for v in struct.unpack_from("<9h", data, 1))
            self._record("full_state", ((x, y, z), (vx, vy, vz), (ax, ay, az)))
            self._follow((x, y, z), (vx, vy, vz), now)
        elif channel == 0 and kind == SETPOINT_POSITION and len(data) == 17:
            x, y, z, yaw = struct.unpack_from("<4f", data, 1)
            self._record("position", (x, y, z, yaw))
            self._follow((x, y, z), (0.0, 0.0, 0.0), now)
        elif channel == 1 and kind == META_NOTIFY_SETPOINT_STOP and len(data) == 5:
            remain_ms = struct.unpack_from("<I", data, 1)[0]
            self._record("notify_stop", (remain_ms,))
            # The current setpoint stays valid that much longer, then the commander times out.
            with self._lock:
                self._setpoint_deadline = min(self._setpoint_deadline, now + remain_ms / 1000)
        else:
            return False
        return True

    def _follow(self, target: Vec3, velocity: Vec3, now: float) -> None:
        with self._lock:
            self._target, self._feed_forward = target, velocity
            self._setpoint_deadline = now + COMMANDER_TIMEOUT_S
            self._motors_on = True

    def _motors_off(self) -> None:
        with self._lock:
            self._motors_on = False

    def _firmware_loop(self) -> None:
        last = next_tick = time.monotonic()
        while not self._stop.wait(max(0.0, next_tick - time.monotonic())):
            now = time.monotonic()
            with self._lock:
                self._step(now - last, now)
                packets = self._log_packets(now)
            for packet in packets:
                self._send(LOG, 2, packet)
            last, next_tick = now, max(next_tick + TICK_S, now)

    def _step(self, dt: float, now: float) -> None:
        """Advance the body by `dt` (the lock is held)."""
        if self._motors_on and now > self._setpoint_deadline:
            self._motors_on = False
        p = self._position
        if self._motors_on:
            # Exact solution over dt of p' = (target - p) / tau + v_ff with both held constant.
            pull = 1 - math.exp(-dt / TAU_S)
            for k in range(3):
                p[k] += (self._target[k] + TAU_S * self._feed_forward[k] - p[k]) * pull
            p[2] = max(p[2], 0.0)
            self._fall_speed = 0.0
        elif p[2] > 0:
            self._fall_speed += GRAVITY * dt
            p[2] = max(0.0, p[2] - self._fall_speed * dt)
        else:
            self._fall_speed = 0.0
