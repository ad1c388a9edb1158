"""Checks a simulation log (`uvrp-simlog/1`, as `uvrp.sim` and `predicted_log` write it) and
turns it into the scene the replay page draws.

A log comes from a file anyone can edit, so every value the page uses is checked here and the
scene is rebuilt from the checked values only: a damaged log gives one `UvrpError` naming the
field (`frames[3].positions[1]: must be a list [x, y, z] of finite numbers`), never a traceback
and never a page that breaks in the browser.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import UvrpError
from ..io import problem_from_dict

LOG_FORMAT = "uvrp-simlog/1"

#: Sizes beyond which a log is refused: a page that big would not load in a browser anyway.
MAX_POSITIONS = 2_000_000
"""Drone positions over all frames (drones x frames)."""
MAX_EVENTS = 1_000_000
MAX_PATH_POINTS = 2_000_000
MAX_COORDINATE_M = 1e15
"""Positions beyond this are not a flight; it also keeps the page's extent finite."""
MAX_DEPTH = 4
"""Nesting of the free-form fields of an event (the simulator writes flat ones)."""
SUMMARY_KEYS = ("predicted_time_s", "actual_time_s", "collisions", "delivered", "missions")
"""The summary figures the page shows."""


def _clip(text: str, limit: int) -> str:
    """One line of at most `limit` characters."""
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _key(key: Any) -> str:
    """A free-form key as it appears in a message (quoted unless it is a plain name)."""
    return key if type(key) is str and key.isidentifier() and len(key) <= 40 else _show(key)


def _show(value: Any) -> str:
    """A short rendering of a bad value for a one-line message."""
    return _clip(repr(value), 40)


def _fail(where: str, what: str, value: Any) -> UvrpError:
    return UvrpError(f"{where}: {what}, got {_show(value)}")


def _finite(value: Any, where: str) -> float:
    if type(value) is float and math.isfinite(value):  # the common case first: logs are large
        return value
    if type(value) is int and abs(value) <= 2**53:  # beyond, not exact as a float (or not one at all)
        return float(value)
    raise _fail(where, "must be a finite number", value)


def _coordinate(value: Any, where: str) -> float:
    x = _finite(value, where)
    if abs(x) > MAX_COORDINATE_M:
        raise _fail(where, f"must be at most {MAX_COORDINATE_M:g} m from the origin", value)
    return x


def _time(value: Any, where: str) -> float:
    t = _finite(value, where)
    if t < 0:
        raise _fail(where, "must be a time of at least 0 s", value)
    return t


def _list(value: Any, where: str, what: str = "must be a list") -> list:
    if type(value) is not list:
        raise _fail(where, what, value)
    return value


def _object(value: Any, where: str) -> dict:
    if type(value) is not dict:
        raise _fail(where, "must be an object", value)
    return value


def _field(obj: dict, key: str, where: str) -> Any:
    if key not in obj:
        raise UvrpError(f"{where}.{key}: missing" if where else f"{key}: missing")
    return obj[key]


def _at_most(items: list, limit: int, where: str, what: str) -> None:
    if len(items) > limit:
        raise UvrpError(f"{where}: {len(items):,} {what}, more than a replay can show ({limit:,})")


def _point(value: Any, where: str, dims: int) -> list[float]:
    """A list of `dims` coordinates (a path's points may carry more; the page uses the first two)."""
    if type(value) is not list or len(value) < dims or (dims == 3 and len(value) != 3):
        shape = "[x, y, z]" if dims == 3 else "[x, y]"
        raise _fail(where, f"must be a list {shape} of finite numbers", value)
    return [_coordinate(value[c], f"{where}[{c}]") for c in range(dims)]


# -- the parts of a log ----------------------------------------------------------------------------

def _problem(log: dict) -> Any:
    data = _field(log, "problem", "")
    try:
        return problem_from_dict(data)
    except UvrpError as e:  # clipped: the message may quote the whole bad value
        raise UvrpError(_clip(f"problem: {e}", 200)) from None
    except (ValueError, TypeError, OverflowError) as e:  # numbers a float cannot hold, and the like
        raise UvrpError(_clip(f"problem: not a valid problem ({e})", 200)) from None


def _frames(value: Any, n: int, m: int) -> list[dict[str, Any]]:
    frames = _list(value, "frames")
    if not frames:
        raise UvrpError("frames: the log has no frames to replay")
    _at_most(frames, MAX_POSITIONS // max(1, n), "frames", f"frames of {n} drones")
    out, last = [], 0.0
    for j, frame in enumerate(frames):
        where = f"frames[{j}]"
        frame = _object(frame, where)
        t = _time(_field(frame, "t", where), f"{where}.t")
        if t < last:
            raise UvrpError(f"{where}.t: times must not decrease, got {t:g} after {last:g}")
        last = t
        out.append({"t": t, "positions": _positions(_field(frame, "positions", where), n, f"{where}.positions"),
                    "groups": _groups(_field(frame, "groups", where), n, m, f"{where}.groups")})
    return out


def _positions(value: Any, n: int, where: str) -> list[list[float]]:
    positions = _list(value, where, f"must be a list of [x, y, z], one per drone ({n})")
    if len(positions) != n:
        raise UvrpError(f"{where}: must give all {n} drones, got {len(positions)}")
    return [_point(p, f"{where}[{k}]", 3) for k, p in enumerate(positions)]


def _groups(value: Any, n: int, m: int, where: str) -> list[int | None]:
    groups = _list(value, where, f"must be a list of mission numbers or null, one per drone ({n})")
    if len(groups) != n:
        raise UvrpError(f"{where}: must give all {n} drones, got {len(groups)}")
    for k, g in enumerate(groups):
        if g is not None and (type(g) is not int or not 0 <= g < m):
            raise _fail(f"{where}[{k}]", f"must be null or a mission number in [0, {m})", g)
    return groups


def _events(value: Any) -> list[dict[str, Any]]:
    events = _list(value, "events")
    _at_most(events, MAX_EVENTS, "events", "events")
    out = []
    for j, event in enumerate(events):
        where = f"events[{j}]"
        event = _object(event, where)
        kind = _field(event, "kind", where)
        if type(kind) is not str:
            raise _fail(f"{where}.kind", "must be a string", kind)
        clean = {"t": _time(_field(event, "t", where), f"{where}.t"), "kind": kind}
        for key, v in event.items():
            if key not in clean:
                clean[str(key)] = _plain(v, f"{where}.{_key(key)}", 1)
        out.append(clean)
    return sorted(out, key=lambda e: e["t"])


def _plain(value: Any, where: str, depth: int) -> Any:
    """A free-form JSON value, shown as text in the page: finite numbers, little nesting."""
    if value is None or type(value) in (str, bool):
        return value
    if type(value) in (int, float):
        return _finite(value, where)
    if depth >= MAX_DEPTH:
        raise _fail(where, f"nests deeper than {MAX_DEPTH} levels", value)
    if type(value) is list:
        return [_plain(v, f"{where}[{j}]", depth + 1) for j, v in enumerate(value)]
    if type(value) is dict:
        return {str(k): _plain(v, f"{where}.{_key(k)}", depth + 1) for k, v in value.items()}
    raise _fail(where, "must be a JSON value", value)


def _paths(value: Any) -> list[dict[str, Any]]:
    paths = _list(value, "paths")
    _at_most(paths, MAX_EVENTS, "paths", "paths")
    total, out = 0, []
    for j, path in enumerate(paths):
        where = f"paths[{j}]"
        path = _object(path, where)
        agent = _field(path, "agent", where)
        if type(agent) not in (str, int):
            raise _fail(f"{where}.agent", "must be a string or a number", agent)
        points = _list(_field(path, "points", where), f"{where}.points", "must be a list of [x, y]")
        total += len(points)
        if total > MAX_PATH_POINTS:
            raise UvrpError(f"paths: more than {MAX_PATH_POINTS:,} points, more than a replay can show")
        out.append({"t": _time(_field(path, "t", where), f"{where}.t"), "agent": str(agent),
                    "points": [_point(p, f"{where}.points[{i}]", 2) for i, p in enumerate(points)]})
    return out


def _summary(value: Any) -> dict[str, float]:
    summary = _object(value, "summary")
    return {key: _finite(summary[key], f"summary.{key}") for key in SUMMARY_KEYS
            if summary.get(key) is not None}


def _source(value: Any) -> str:
    if type(value) is not str:
        raise _fail("source", "must be a string", value)
    return value


def _bounds(*point_lists: list[list[float]]) -> list[float]:
    """[x0, y0, x1, y1] of every point the page draws (computed here: the page would need a
    call per point, and a spread of a million arguments overflows a browser's stack)."""
    xs = [p[0] for pts in point_lists for p in pts] or [0.0]
    ys = [p[1] for pts in point_lists for p in pts] or [0.0]
    return [min(xs), min(ys), max(xs), max(ys)]


def scene(log: Any) -> dict[str, Any]:
    """What the replay page needs, from a checked log."""
    log = _object(log, "log")
    if log.get("format") != LOG_FORMAT:
        raise UvrpError(f"log: not a uvrp simulation log (format {_show(log.get('format'))})")
    problem = _problem(log)
    frames = _frames(_field(log, "frames", ""), problem.num_drones, problem.num_missions)
    paths = _paths(log.get("paths", []))
    depots = [list(d.depot) for d in problem.drones]
    pickups = [list(ms.pickup) for ms in problem.missions]
    deliveries = [list(ms.delivery) for ms in problem.missions]
    flown = [p for f in frames for p in f["positions"]]
    return {
        "depots": depots,
        "pickups": pickups,
        "deliveries": deliveries,
        "required": list(problem.required),
        "speed": problem.speed,
        "bounds": _bounds(depots, pickups, deliveries, flown, [p for pl in paths for p in pl["points"]]),
        "frames": frames,
        "events": _events(log.get("events", [])),
        "paths": paths,
        "source": _source(log.get("source", "simulation")),
        "summary": _summary(log.get("summary", {})),
    }
