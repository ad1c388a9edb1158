import pickle

import pytest

from uvrp import Drone, Mission, Problem, ProblemError, Solution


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
               lambda: ids.__delitem__(0), lambda: ids.reverse()]
    for change in changes:
        with pytest.raises(TypeError, match="immutable"):
            change()
    assert p.extra == {"meta": {"tags": ["a", {"b": [1, 2]}], "n": 1}, "ids": [3, 4]}
    assert pickle.loads(pickle.dumps(p)).extra == p.extra


def test_extra_keys_are_kept_as_a_file_gives_them_back(line_pair):
    assert line_pair.replace(extra={"m": {1: "one"}, "t": (1, 2)}).extra == {"m": {"1": "one"}, "t": [1, 2]}
    with pytest.raises(ProblemError, match="the key '1' appears twice"):
        line_pair.replace(extra={"m": {1: "one", "1": "also one"}})
    deep = current = []
    for _ in range(100_000):
        current.append([])
        current = current[0]
    with pytest.raises(ProblemError, match="must hold only JSON values"):
        line_pair.replace(extra={"deep": deep})
