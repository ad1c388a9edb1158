"""The fleet file: which Crazyflie (radio URI) flies which drone of the problem.

The format is Crazyswarm2's `crazyflies.yaml`, so one file serves both:

    robots:
      cf1:
        enabled: true
        uri: radio://0/80/2M/E7E7E7E701
        initial_position: [0.5, 0.5, 0.0]

Every enabled robot must stand on a depot of the problem (within `DEPOT_TOLERANCE_M` in the
plane): that is how a robot is given its drone, and a robot standing elsewhere would take off
where the plan does not expect it. Other keys (`type`, `robot_types`, `all`, ...) are ignored.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import UvrpError
from ..model import Problem
from ..limits import shown

#: How far (in the plane) a robot's initial position may be from its drone's depot.
DEPOT_TOLERANCE_M = 0.1
URI_SCHEMES = ("radio://", "usb://", "udp://")
#: radio://DONGLE/CHANNEL/RATE[/ADDRESS], usb://N, udp://HOST:PORT (ASCII digits only).
URI = re.compile(r"radio://([0-9]{1,2})/([0-9]{1,3})/(250K|1M|2M)(?:/([0-9A-Fa-f]{1,10}))?|usb://([0-9]{1,2})"
                 r"|udp://([A-Za-z0-9.\-]{1,253}):([0-9]{1,5})")
#: The radio's channels (Crazyradio: 2400 + channel MHz) and cflib's address when none is given.
MAX_CHANNEL = 125
DEFAULT_ADDRESS = 0xE7E7E7E7E7
#: Where a robot may stand before take-off, in height (it is on or near the floor).
Z_RANGE_M = (-1.0, 10.0)


@dataclass(frozen=True)
class Robot:
    name: str
    uri: str
    initial_position: tuple[float, float, float]


@dataclass(frozen=True)
class Fleet:
    robots: tuple[Robot, ...]
    """Indexed by drone: `robots[k]` flies drone k."""

    def uri(self, drone: int) -> str:
        return self.robots[drone].uri

    def check(self, problem: Problem, where: str = "fleet") -> None:
        """This fleet flies `problem`: one robot per drone, robot k on drone k's depot (what
        `fleet_from_dict` gives; another problem's fleet would fly from other places)."""
        if len(self.robots) != problem.num_drones:
            raise UvrpError(f"{where}: {len(self.robots)} robots for {problem.num_drones} drones; "
                            "this fleet was read for another problem")
        for k, (r, d) in enumerate(zip(self.robots, problem.drones)):
            if math.dist(d.depot, r.initial_position[:2]) > DEPOT_TOLERANCE_M:
                raise UvrpError(f"{where}: robots.{r.name} does not stand on drones[{k}]'s depot (within "
                                f"{DEPOT_TOLERANCE_M} m); this fleet was read for another problem")


def read_fleet(path: str | Path, problem: Problem) -> Fleet:
    """Reads a fleet file and gives each drone of `problem` the robot on its depot; one-line
    errors name the robot or drone at fault."""
    import yaml

    from ..io import read_text

    path = Path(path)
    text = read_text(path)
    try:
        data = yaml.load(text, Loader=_loader())  # noqa: S506 - a safe loader, see _loader
    except _RepeatedKey as e:
        raise UvrpError(f"{path}: {e.args[0]} appears twice in one mapping") from None
    except yaml.YAMLError as e:
        raise UvrpError(f"{path}: not a YAML file ({str(e).splitlines()[0]})") from None
    except RecursionError:
        raise UvrpError(f"{path}: not a fleet file (nested too deeply)") from None
    return fleet_from_dict(data, problem, str(path))


def fleet_from_dict(data: object, problem: Problem, where: str = "fleet") -> Fleet:
    if not isinstance(data, dict) or not isinstance(data.get("robots"), dict):
        raise UvrpError(f"{where}: needs a 'robots' mapping (Crazyswarm2's crazyflies.yaml format)")
    robots = [_robot(name, entry, where) for name, entry in data["robots"].items()]
    robots = [r for r in robots if r is not None]
    # The same link written two ways is one link: two robots on it would fly one Crazyflie.
    links: dict[tuple, Robot] = {}
    for r in robots:
        other = links.setdefault(link(r.uri), r)
        if other is not r:
            raise UvrpError(f"{where}: robots.{r.name}.uri: {r.uri} is used by more than one robot (the same "
                            f"link as robots.{other.name}'s {other.uri})")
    if len(robots) != problem.num_drones:
        raise UvrpError(f"{where}: {len(robots)} enabled robots for {problem.num_drones} drones; "
                        "enable exactly one robot per drone")
    by_drone: list[Robot | None] = [None] * problem.num_drones
    for r in robots:
        near = [k for k, d in enumerate(problem.drones)
                if math.dist(d.depot, r.initial_position[:2]) <= DEPOT_TOLERANCE_M]
        if len(near) != 1:
            what = "no depot" if not near else f"{len(near)} depots"
            raise UvrpError(f"{where}: robots.{r.name}.initial_position {[round(c, 3) for c in r.initial_position]}: "
                            f"{what} within "
                            f"{DEPOT_TOLERANCE_M} m (each robot must stand on its drone's depot)")
        k = near[0]
        if by_drone[k] is not None:
            raise UvrpError(f"{where}: robots.{r.name} and robots.{by_drone[k].name} both stand on drones[{k}]'s "
                            "depot")
        by_drone[k] = r
    return Fleet(tuple(r for r in by_drone if r is not None))


def _robot(name: object, entry: object, where: str) -> Robot | None:
    if not isinstance(name, (str, int)) or not str(name).isprintable() or len(str(name)) > 100:
        raise UvrpError(f"{where}: robots: a robot's name must be printable text, got {shown(str(name))}")
    field = f"{where}: robots.{name}"
    if not isinstance(entry, dict):
        raise UvrpError(f"{field}: must be a mapping with uri and initial_position")
    enabled = entry.get("enabled", True)
    if not isinstance(enabled, bool):
        raise UvrpError(f"{field}.enabled: must be true or false")
    if not enabled:
        return None
    uri = entry.get("uri")
    if not isinstance(uri, str) or len(uri) > 300 or link(uri) is None:
        raise UvrpError(f"{field}.uri: must be a Crazyflie URI (radio://0/80/2M/E7E7E7E701 with a channel of "
                        f"0 ... {MAX_CHANNEL}, usb://0 or udp://HOST:PORT with a port of 1 ... 65535), got {shown(uri)}")
    position = entry.get("initial_position")
    if not isinstance(position, list) or len(position) != 3 or not all(_finite(c) for c in position):
        raise UvrpError(f"{field}.initial_position: must be [x, y, z] in metres, got {shown(position)}")
    if not Z_RANGE_M[0] <= position[2] <= Z_RANGE_M[1]:
        raise UvrpError(f"{field}.initial_position: z must be in [{Z_RANGE_M[0]:g}, {Z_RANGE_M[1]:g}] m (the robot "
                        f"stands on or near the floor), got {shown(position[2])}")
    return Robot(str(name), uri, (float(position[0]), float(position[1]), float(position[2])))


def link(uri: str) -> tuple | None:
    """What a URI reaches, written one way (None: not a Crazyflie URI): a radio's channel, rate
    and address (any dongle reaches the same Crazyflie), a USB index, a UDP host and port."""
    m = URI.fullmatch(uri)
    if m is None:
        return None
    _, channel, rate, address, usb, host, port = m.groups()
    if channel is not None:
        if int(channel) > MAX_CHANNEL:
            return None
        return ("radio", int(channel), rate, DEFAULT_ADDRESS if address is None else int(address, 16))
    if usb is not None:
        return ("usb", int(usb))
    if not 1 <= int(port) <= 65535:
        return None
    return ("udp", host.lower(), int(port))


class _RepeatedKey(Exception):
    pass


def _loader():
    """PyYAML's safe loader (libyaml's when installed: a 4 MB file in seconds, not half a
    minute), refusing a key twice in one mapping, which it would take silently (the last wins)."""
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

    class Loader(base):  # type: ignore[misc, valid-type]
        def construct_mapping(self, node, deep=False):  # noqa: ANN001
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *base`, flattened by the base class
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    repeated = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: the base class says so
                    break
                if repeated:
                    raise _RepeatedKey(shown(key))
            return super().construct_mapping(node, deep)

    return Loader


def _finite(c: object) -> bool:
    if isinstance(c, bool) or not isinstance(c, (int, float)):
        return False
    try:
        return math.isfinite(float(c))
    except OverflowError:  # an integer too large for a float
        return False
