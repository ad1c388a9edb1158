"""JSON files (SPEC section 5): reading with messages that name the bad field, and atomic
writing so that an interrupted run never leaves a half-written file."""

from __future__ import annotations

import functools
import json
import math
import os
import stat
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from . import interrupts
from .errors import ProblemError, SolutionError, UvrpError
from .limits import LARGEST_FLOAT, MAX_DEPTH, shown
from .model import DRONE_FIELDS, MISSION_FIELDS, PROBLEM_FIELDS, Drone, Mission, Problem, Solution, check_problem, check_solution, plain

PROBLEM_FORMAT = "uvrp-problem/1"
SOLUTION_FORMAT = "uvrp-solution/1"



#: Deepest nesting of arrays and objects a file may have (uvrp's own files need 4).
#: Largest file read: about 600,000 missions, more than the 200,000 a problem may have.
MAX_FILE_BYTES = 64_000_000


def read_text(path: str | os.PathLike[str]) -> str:
    """A UTF-8 text file's contents, at most `MAX_FILE_BYTES` (so /dev/zero or a huge file cannot
    fill memory); one-line errors for a missing file, a folder, or bytes that are not text."""
    path = as_path(path)
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise UvrpError(f"{path}: larger than {MAX_FILE_BYTES // 1_000_000} MB, more than uvrp reads")
        return raw.decode("utf-8")
    except FileNotFoundError:
        raise UvrpError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise UvrpError(f"{path}: is a directory, not a file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise UvrpError(f"{path}: cannot be read ({e})") from None


def load_json(path: str | os.PathLike[str], err: type[UvrpError] = UvrpError) -> Any:
    """Reads a JSON file that is strict JSON (no NaN or Infinity, which Python's parser would
    accept; no key twice in one object, where it would keep the last silently) and sane: nested
    at most `MAX_DEPTH` deep, every number a finite float."""
    path = as_path(path)
    text = read_text(path)
    try:
        # The C parser guards its own recursion (RecursionError), so depth is checked after it.
        data = json.loads(text, object_pairs_hook=_without_repeats)
    except _RepeatedKey as e:
        raise err(f"{path}: the key {_shown(e.args[0])} appears twice in one object") from None
    except json.JSONDecodeError as e:
        raise UvrpError(f"{path}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})") from None
    except RecursionError:
        raise UvrpError(f"{path}: nested more than {MAX_DEPTH} levels deep") from None
    except ValueError:  # an integer of thousands of digits
        raise UvrpError(f"{path}: not valid JSON (a number is too long)") from None
    if not _sane(data):
        _check_numbers(data, path, err)
        raise UvrpError(f"{path}: nested more than {MAX_DEPTH} levels deep")
    return data


def as_path(path: Any) -> Path:
    """A file name as a Path, or a one-line error for what no file can be called: not text (a
    `bytes` name too), a NUL character, or characters this system cannot encode."""
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise UvrpError(f"path: must be a file name, got {type(path).__name__}")
    try:
        name = os.fspath(path)
    except Exception:  # noqa: BLE001 - whatever a PathLike's __fspath__ raises
        raise UvrpError(f"path: must be a file name, got a {type(path).__name__} that gives none") from None
    if not isinstance(name, str):
        raise UvrpError(f"path: must be a file name in text, got {type(name).__name__}")
    if "\0" in name:
        raise UvrpError(f"path: a file name cannot hold a NUL character, got {shown(name)}")
    try:
        os.fsencode(name)
    except UnicodeError:
        raise UvrpError(f"path: {shown(name)} cannot be a file name here (characters this system cannot encode)") from None
    return Path(name)


def names_folder(name: str) -> bool:
    """Whether `name` ends in a path separator, as only a folder's name does."""
    return name.endswith(os.sep) or bool(os.altsep) and name.endswith(os.altsep)  # type: ignore[arg-type]


def as_file_path(path: Any) -> Path:
    """`as_path` for a file to be written: a name ending in a separator names a folder (Path
    would drop the separator and write a file of that name)."""
    name = as_path(path)
    raw = os.fspath(path)
    if names_folder(raw):
        raise UvrpError(f"{raw}: names a folder (it ends in {os.sep}), not a file to write")
    return name


class _RepeatedKey(Exception):
    pass


def _without_repeats(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) < len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise _RepeatedKey(key)
            seen.add(key)
    return out


def _sane(data: Any) -> bool:
    """One quick pass, level by level: nested at most `MAX_DEPTH` deep, every number finite and
    within a float. (Where it is not, `_check_numbers` says where.)"""
    largest = LARGEST_FLOAT
    level, depth = [data], 0
    while level:
        depth += 1
        below = []
        for value in level:
            kind = type(value)
            if kind is dict or kind is list:
                if depth > MAX_DEPTH:
                    return False
                below.extend(value.values() if kind is dict else value)
            elif kind is float:
                if value - value != 0.0:  # NaN or an infinity
                    return False
            elif kind is int and (value > largest or value < -largest):
                return False
        level = below
    return True


def _check_numbers(data: Any, path: Path, err: type[UvrpError]) -> None:
    """Every number in the document is finite (Python's parser accepts NaN and Infinity, which
    are not JSON) and fits a float (an integer of 400 digits does not); raises naming the first
    one that is not. Slower than `_sane`: only run once that found something."""
    stack = [(data, "")]
    while stack:
        value, where = stack.pop()
        if isinstance(value, dict):
            stack.extend((v, _member(where, k)) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((v, f"{where}[{j}]") for j, v in enumerate(value))
        elif isinstance(value, float) and not math.isfinite(value):
            raise err(f"{path}: {where or 'value'}: must be finite, got {value} (not valid JSON)")
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) > LARGEST_FLOAT:
            raise err(f"{path}: {where or 'value'}: the number is too large for a float")




def _member(where: str, key: str) -> str:
    """`where.key`, or `where["key"]` with JSON escapes for a key that is not a plain name."""
    if key.isidentifier() and key.isascii():
        return f"{where}.{key}" if where else key
    return f"{where}[{json.dumps(key)}]"


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Writes `data` so that a reader sees the old file or the whole new one, never a part.

    A regular file (or a new one) is written to a temporary name beside it and renamed into
    place, keeping an existing file's permission bits; a symbolic link is followed, so the link
    stays and its target is replaced that way. Anything else that exists (a device such as
    /dev/null or /dev/stdout, a FIFO) is written into directly, since it cannot be replaced.
    What it refuses is refused by `check_writable` too, before any work.
    """
    path = as_file_path(path)
    target, mode = writable_target(path)
    try:
        if mode is not None and not stat.S_ISREG(mode):
            # A stream, not held against Ctrl-C: a FIFO nobody reads would block it for ever.
            with open(target, "wb") as f:
                f.write(data)
        else:
            with interrupts.writing():  # the command's Ctrl-C waits for the file to be whole
                _replace(target, mode, data)
    except OSError as e:  # a full disk, a folder that cannot be made: name the file
        raise UvrpError(f"{path}: cannot be written ({e.strerror or e})") from None
    return path


def writable_target(path: Path) -> tuple[Path, int | None]:
    """Where a write to `path` lands (a link's target) and the mode of what is there (None:
    nothing yet); refuses a folder, a read-only file and a link into a missing folder."""
    try:
        mode = os.stat(path).st_mode  # through links as the kernel follows them (/dev/stdout to a pipe too)
    except FileNotFoundError:
        mode = None
    except OSError as e:
        raise UvrpError(f"{path}: cannot be written ({e.strerror or e})") from None
    if mode is not None and not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):
        return path, mode  # a device, FIFO or socket: written into through the path itself
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    if mode is not None and stat.S_ISDIR(mode):
        raise UvrpError(f"{path}: is a directory, not a file")
    # The bits too: root may write anything, but a file without write bits is meant to stay.
    if mode is not None and stat.S_ISREG(mode) and (not os.access(target, os.W_OK) or not mode & 0o222):
        raise UvrpError(f"{path}: the file is read-only; not replacing it")
    if mode is None and target is not path and not target.parent.is_dir():
        raise UvrpError(f"{path}: a link into a folder that does not exist ({target.parent})")
    return target, mode


def check_writable(path: str | os.PathLike[str], option: str) -> None:
    """Refuses now, before the work whose result goes there, what writing `path` would refuse
    at the end: a folder, a read-only file, a link into a missing folder, or a place under a
    file. The message starts with `option`."""
    path = as_file_path(path)
    try:
        if str(path) == "":
            raise UvrpError("an empty name")
        target, mode = writable_target(path)
        if mode is None:
            existing_folder(target.parent, path)
    except UvrpError as e:
        raise UvrpError(f"{option} {e}") from None


def existing_folder(folder: Path, named: Path) -> Path:
    """The nearest folder at or above `folder` that exists, under which missing folders can be
    made for `named`; refuses a file or a link to nothing on the way (where making them fails)."""
    while not os.path.lexists(folder) and folder != folder.parent:
        folder = folder.parent
    if folder.is_symlink() and not folder.exists():
        raise UvrpError(f"{named}: {folder} is a link to a folder that does not exist")
    if not folder.is_dir():
        raise UvrpError(f"{named}: {folder} is not a folder")
    return folder


def _replace(target: Path, mode: int | None, data: bytes) -> None:
    """A regular file's write: through a temporary renamed into place."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        # mkstemp makes the file private (0600): give it the old file's bits, or what a new
        # file would get under the umask.
        os.fchmod(fd, stat.S_IMODE(mode) if mode is not None else 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Writes `text` (UTF-8) atomically, like `write_bytes`."""
    return write_bytes(path, text.encode("utf-8"))


#: Widest value `json_text` writes on one line (unless it is a list of numbers or strings).
JSON_LINE = 100
#: A container of more members than this is wider than `JSON_LINE` whatever they are.
_SURELY_WIDE = JSON_LINE // 3 + 1


def json_text(data: Any) -> str:
    """`data` as strict JSON (no NaN or Infinity: `ValueError`), laid out for reading: a value
    whose compact form fits `JSON_LINE` characters stays on one line, a wider object or list of
    objects and lists puts each member on a line of its own, and a list of numbers or strings
    stays on one line however long (a plan's order is one line, each mission one line, where
    `indent=` would write each number on a line of its own)."""
    return _laid_out(data, "") + "\n"


def _compact_encoder() -> Callable[[Any], str]:
    """`json.dumps(value, allow_nan=False)`: json's C encoder made once, as `json.dumps` makes
    it anew for every call (that cost five times the encoding for the 200,000 missions of a
    large problem, one call each). It is json's internal interface, so it is checked against
    `json.dumps`, which is used wherever it is missing or differs."""
    from json import encoder

    dumps = functools.partial(json.dumps, allow_nan=False)
    markers: dict[int, Any] = {}  # as json.dumps's: a circular value is a ValueError
    try:
        encode = encoder.c_make_encoder(markers, encoder.JSONEncoder().default, encoder.encode_basestring_ascii, None,
                                        ": ", ", ", False, False, False)
        probe = {"a": [1, -0.0, 1e308, True, None, "\u00e9\n"], "b": {"c": []}}
        if "".join(encode(probe, 0)) != dumps(probe):
            return dumps
    except Exception:  # noqa: BLE001 - any failure of an internal interface means: do not use it
        return dumps

    def encoded(value: Any) -> str:
        try:
            return "".join(encode(value, 0))
        finally:
            markers.clear()  # what a failed call leaves would make the next one see a circle
    return encoded


_dumps = _compact_encoder()


def _laid_out(value: Any, pad: str) -> str:
    container = isinstance(value, (dict, list, tuple))  # tuples: extra keys' frozen lists
    if not container or len(value) < _SURELY_WIDE:
        compact = _dumps(value)
        if len(compact) <= JSON_LINE or not container or not value:
            return compact
    if not isinstance(value, dict) and not any(isinstance(item, (dict, list, tuple)) for item in value):
        return _dumps(value)
    if isinstance(value, dict) and not all(isinstance(key, str) for key in value):
        return _dumps(value)  # json writes other keys (1, None) as strings; keep that to it
    inner = pad + "  "
    if isinstance(value, dict):
        lines = [f"{inner}{_dumps(key)}: {_laid_out(item, inner)}" for key, item in value.items()]
        return "{\n" + ",\n".join(lines) + "\n" + pad + "}"
    lines = [inner + _laid_out(item, inner) for item in value]
    return "[\n" + ",\n".join(lines) + "\n" + pad + "]"


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Strict JSON (`json_text`): a value JSON cannot hold (NaN, an object) is refused before
    anything is written."""
    try:
        text = json_text(data)
    except (TypeError, ValueError, RecursionError) as e:
        raise UvrpError(f"{path}: cannot be written as JSON ({e})") from None
    return write_text(path, text)


def _number(value: Any, where: str, err: type[UvrpError]) -> float:
    if type(value) is float and math.isfinite(value):  # the common case without a call
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise err(f"{where}: must be a number, got {_shown(value)}")
    try:
        number = float(value)
    except OverflowError:
        raise err(f"{where}: the number is too large for a float") from None
    if not math.isfinite(number):
        raise err(f"{where}: must be finite, got {value}")
    return number


def _shown(value: Any) -> str:
    """A value read from a file, for an error message, spelled as JSON spells it."""
    return shown(value, json_words=True)


def _point(value: Any, where: str) -> tuple[float, float]:
    if _plain_point(value):
        return (value[0], value[1])
    if not isinstance(value, list) or len(value) != 2:
        raise ProblemError(f"{where}: must be a list [x, y] of two numbers")
    return (_number(value[0], f"{where}[0]", ProblemError), _number(value[1], f"{where}[1]", ProblemError))


def _field(obj: Mapping[str, Any], key: str, where: str) -> Any:
    if key not in obj:
        raise ProblemError(f"{where}.{key}: missing" if where else f"{key}: missing")
    return obj[key]


def _objects(data: Mapping[str, Any], key: str) -> list[Mapping[str, Any]]:
    items = _field(data, key, "")
    if not isinstance(items, list):
        raise ProblemError(f"{key}: must be a list")
    for j, item in enumerate(items):
        if not isinstance(item, dict):
            raise ProblemError(f"{key}[{j}]: must be an object")
    return items


def _mission(d: Mapping[str, Any], i: int) -> Mission:
    extra = {x: v for x, v in d.items() if x not in MISSION_FIELDS} if len(d) > 3 else None
    p, q, w = d.get("pickup"), d.get("delivery"), d.get("weight")
    if type(w) is float and math.isfinite(w) and _plain_point(p) and _plain_point(q):
        return Mission((p[0], p[1]), (q[0], q[1]), w, extra)  # what a written file holds, checked without a message
    where = f"missions[{i}]"
    return Mission(
        _point(_field(d, "pickup", where), f"{where}.pickup"),
        _point(_field(d, "delivery", where), f"{where}.delivery"),
        _number(_field(d, "weight", where), f"{where}.weight", ProblemError),
        extra,
    )


def _plain_point(value: Any) -> bool:
    return (type(value) is list and len(value) == 2 and type(value[0]) is float and type(value[1]) is float
            and math.isfinite(value[0]) and math.isfinite(value[1]))


def problem_from_dict(data: Any) -> Problem:
    if not isinstance(data, dict):
        raise ProblemError("problem: the file must hold a JSON object")
    fmt = data.get("format", PROBLEM_FORMAT)
    if not isinstance(fmt, str) or fmt != PROBLEM_FORMAT:
        raise ProblemError(f"format: expected {PROBLEM_FORMAT!r}, got {_shown(fmt)}")
    drones = [
        Drone(_point(_field(d, "depot", f"drones[{k}]"), f"drones[{k}].depot"),
              {x: v for x, v in d.items() if x not in DRONE_FIELDS})
        for k, d in enumerate(_objects(data, "drones"))
    ]
    missions = [_mission(d, i) for i, d in enumerate(_objects(data, "missions"))]
    scalars = {
        key: _number(data[key], key, ProblemError)
        for key in ("capacity", "speed", "pickup_time", "dropoff_time")
        if key in data
    }
    for key in ("capacity", "speed"):
        if key not in scalars:
            raise ProblemError(f"{key}: missing")
    extra = {k: v for k, v in data.items() if k not in PROBLEM_FIELDS}
    return Problem(drones, missions, extra=extra, **scalars)


def problem_to_dict(problem: Problem) -> dict[str, Any]:
    check_problem(problem)
    return {
        "format": PROBLEM_FORMAT,
        "capacity": problem.capacity,
        "speed": problem.speed,
        "pickup_time": problem.pickup_time,
        "dropoff_time": problem.dropoff_time,
        "drones": [{"depot": list(d.depot), **plain(d.extra)} for d in problem.drones],
        "missions": [
            {"pickup": list(m.pickup), "delivery": list(m.delivery), "weight": m.weight, **plain(m.extra)}
            for m in problem.missions
        ],
        **plain(problem.extra),
    }


def read_problem(path: str | os.PathLike[str]) -> Problem:
    data = load_json(path, ProblemError)
    try:
        return problem_from_dict(data)
    except UvrpError as e:
        raise ProblemError(f"{path}: {e}") from None


def write_problem(path: str | os.PathLike[str], problem: Problem) -> Path:
    return write_json(path, problem_to_dict(problem))


def _index_list(value: Any, where: str) -> list[int]:
    if not isinstance(value, list) or not all(isinstance(x, int) and not isinstance(x, bool) for x in value):
        raise SolutionError(f"{where}: must be a list of integer indices")
    for j, x in enumerate(value):
        if x < 0 or x >= 2**63:
            raise SolutionError(f"{where}[{j}]: {_shown(x)} is not an index (indices are 0, 1, 2, ...)")
    return value


def solution_from_dict(data: Any, problem: Problem | None = None) -> Solution:
    if not isinstance(data, dict):
        raise SolutionError("solution: the file must hold a JSON object")
    fmt = data.get("format", SOLUTION_FORMAT)
    if not isinstance(fmt, str) or fmt != SOLUTION_FORMAT:
        raise SolutionError(f"format: expected {SOLUTION_FORMAT!r}, got {_shown(fmt)}")
    for key in ("order", "drones"):
        if key not in data:
            raise SolutionError(f"{key}: missing")
    order = _index_list(data["order"], "order")
    if not isinstance(data["drones"], list):
        raise SolutionError("drones: must be a list of drone groups")
    drones = [_index_list(g, f"drones[{i}]") for i, g in enumerate(data["drones"])]
    solution = Solution(order, drones)
    if problem is not None:
        solution.check(problem)
    return solution


_SOLUTION_KEYS = {"format", "order", "drones", "objective"}


def solution_to_dict(solution: Solution, objective: Any = None, **extra: Any) -> dict[str, Any]:
    check_solution(solution)
    clash = sorted(_SOLUTION_KEYS & set(extra))
    if clash:
        raise SolutionError(f"{clash[0]}: is a field of the solution file itself, not an extra key")
    if objective is not None and not callable(getattr(objective, "to_dict", None)):
        raise SolutionError(f"objective: must be an Objective (from uvrp.evaluate), got {type(objective).__name__}")
    data: dict[str, Any] = {
        "format": SOLUTION_FORMAT,
        "order": list(solution.order),
        "drones": [list(g) for g in solution.drones],
    }
    if objective is not None:
        data["objective"] = objective.to_dict()
    data.update(extra)
    return data


def read_solution(path: str | os.PathLike[str], problem: Problem | None = None) -> Solution:
    if problem is not None:
        check_problem(problem)
    data = load_json(path, SolutionError)
    try:
        return solution_from_dict(data, problem)
    except UvrpError as e:
        raise SolutionError(f"{path}: {e}") from None


def write_solution(path: str | os.PathLike[str], solution: Solution, objective: Any = None, **extra: Any) -> Path:
    return write_json(path, solution_to_dict(solution, objective, **extra))
