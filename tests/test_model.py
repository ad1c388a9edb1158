import pickle

import numpy as np
import pytest

from uvrp import Drone, Mission, Problem, ProblemError, Solution
from uvrp.io import problem_to_dict, read_problem, write_problem
from uvrp.model import EXTRA_DEPTH


def test_required_drones_use_a_tolerance():
    p = Problem(drones=[Drone((0, 0))] * 3,
                missions=[Mission((0, 0), (1, 1), w) for w in (0.5, 1.0, 2.0, 2.0000000001, 2.5)],
                capacity=1.0)
    assert p.required == (1, 1, 2, 2, 3)


def test_problem_is_immutable_and_replace_validates(line_pair):
    with pytest.raises(AttributeError):
        line_pair.speed = 3.0
    faster = line_pair.replace(speed=2.0)
    assert faster.speed == 2.0 and line_pair.speed == 0.5
    with pytest.raises(ProblemError, match="speed"):
        line_pair.replace(speed=0.0)
    with pytest.raises(ProblemError, match=r"missions\[0\]: weight 2 needs 2 drones but only 1"):
        line_pair.replace(drones=line_pair.drones[:1])


def test_problem_pickles_with_its_extras(line_pair):
    p = line_pair.replace(extra={"name": "pair"})
    q = pickle.loads(pickle.dumps(p))
    assert q == p and q.extra["name"] == "pair" and q.required == (2,)


@pytest.mark.parametrize("field, value, message", [
    ("capacity", -1.0, "capacity"),
    ("pickup_time", -0.5, "pickup_time"),
    ("speed", float("nan"), "speed"),
])
def test_bad_scalars_are_named(line_pair, field, value, message):
    with pytest.raises(ProblemError, match=message):
        line_pair.replace(**{field: value})


def test_solution_check(line_pair):
    Solution([0], [[1, 0]]).check(line_pair)
    with pytest.raises(ValueError, match="mission 0: drone 0 is listed twice"):
        Solution([0], [[0, 0]]).check(line_pair)


def test_extra_keys_are_immutable_all_the_way_down(line_pair, tmp_path):
    given = {"meta": {"tags": ["a", {"b": [1, 2]}], "n": 1}, "ids": [3, 4]}
    p = line_pair.replace(extra=given)
    given["meta"]["tags"].append("changed later")  # the problem kept its own copy
    assert p.extra == {"meta": {"tags": ["a", {"b": [1, 2]}], "n": 1}, "ids": [3, 4]}
    tags, ids = p.extra["meta"]["tags"], p.extra["ids"]
    changes = [lambda: p.extra["meta"].__setitem__("n", 2), lambda: p.extra["meta"].update(n=2),
               lambda: p.extra["meta"].pop("n"), lambda: p.extra["meta"].clear(),
               lambda: tags[1].setdefault("c", 0), lambda: tags.append(5), lambda: ids.sort(reverse=True),
               lambda: ids.__setitem__(0, 9), lambda: ids.extend([1]), lambda: ids.__iadd__([1]),
               lambda: ids.__delitem__(0), lambda: ids.reverse(), lambda: p.extra.__setitem__("x", 1),
               lambda: p.extra.__delitem__("ids")]
    for change in changes:
        with pytest.raises(TypeError, match="immutable"):
            change()
    assert p.extra == {"meta": {"tags": ["a", {"b": [1, 2]}], "n": 1}, "ids": [3, 4]}
    assert pickle.loads(pickle.dumps(p)).extra == p.extra


def test_extra_keys_are_kept_as_a_file_gives_them_back(line_pair, tmp_path):
    assert line_pair.replace(extra={"t": (1, 2), "n": np.float64(0.5)}).extra == {"t": [1, 2], "n": 0.5}
    refused = [({"m": {1: "one"}}, r"extra\['m'\]: keys must be strings, got 1"),
               ({"m": [0, {"x": 10**400}]}, r"extra\['m'\]\[1\]\['x'\]: the number is too large for a float"),
               ({"m": [float("inf")]}, r"extra\['m'\]\[0\]: must be a finite number"),
               ({"m": np.eye(2)}, r"extra\['m'\]: must hold only JSON values .* got a ndarray"),
               ({"m": {"a", "b"}}, "got a set")]
    circle: list = []
    circle.append(circle)
    refused.append(({"m": circle}, f"nested more than {EXTRA_DEPTH} levels deep"))
    for extra, message in refused:
        with pytest.raises(ProblemError, match=message):
            line_pair.replace(extra=extra)

    def nested(levels):
        value: list = []
        for _ in range(levels - 1):
            value = [value]
        return value

    # the deepest a mission's extra may nest is read back from its file; one level more is refused
    m = line_pair.missions[0]
    deepest = line_pair.replace(missions=[Mission(m.pickup, m.delivery, m.weight, {"deep": nested(EXTRA_DEPTH)})])
    write_problem(tmp_path / "deep.json", deepest)
    assert read_problem(tmp_path / "deep.json").missions[0].extra == {"deep": nested(EXTRA_DEPTH)}
    with pytest.raises(ProblemError, match="nested more than"):
        Mission(m.pickup, m.delivery, m.weight, {"deep": nested(EXTRA_DEPTH + 1)})


def test_extra_keys_are_frozen_but_given_out_plain(line_pair):
    p = line_pair.replace(extra={"a": {"b": 1}, "l": [1]})
    p.extra["a"].__init__(z=9)  # made in __new__: a second __init__ changes nothing
    p.extra["l"].__init__([7])
    assert p.extra == {"a": {"b": 1}, "l": [1]}
    data = problem_to_dict(p)
    data["a"]["b"], data["l"][0] = 2, 3  # a copy of the user's own
    assert type(data["a"]) is dict and type(data["l"]) is list
    assert p.extra == {"a": {"b": 1}, "l": [1]}


def test_extras_are_judged_as_they_will_be_written(line_pair):
    class Sly(str):  # equal to nothing, so "capacity" in the fields would not find it
        __hash__ = str.__hash__

        def __eq__(self, other):
            return False

    class Liar(int):
        def __int__(self):
            return "not an int"

    with pytest.raises(ProblemError, match="'capacity' is a field of its own"):
        line_pair.replace(extra={Sly("capacity"): 99.0})
    kept = line_pair.replace(extra={"a": Liar(3), "b": np.int64(4), "c": np.float32(0.5), "d": np.bool_(True)}).extra
    assert kept == {"a": 3, "b": 4, "c": 0.5, "d": True} and [type(v) for v in kept.values()] == [int, int, float, bool]
    with pytest.raises(ProblemError) as e:
        line_pair.replace(extra={"k" * 5000: {"x" * 5000: float("nan")}})
    assert len(str(e.value)) < 250
    frozen = line_pair.replace(extra={"a": {"b": 1}, "l": [1]}).extra
    for value in frozen.values():
        with pytest.raises(TypeError, match="immutable"):
            value.__class__ = dict if isinstance(value, dict) else list
