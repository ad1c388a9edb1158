import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uvrp import ProblemError, SolutionError, UvrpError, generate
from uvrp.io import (
    JSON_LINE,
    json_text,
    problem_from_dict,
    problem_to_dict,
    read_problem,
    read_solution,
    write_problem,
    write_solution,
)
from uvrp.model import Solution

GOOD = {"format": "uvrp-problem/1", "capacity": 1.0, "speed": 0.5, "pickup_time": 0.0, "dropoff_time": 0.0,
        "drones": [{"depot": [0.5, 1.0]}, {"depot": [3.0, 2.5]}],
        "missions": [{"pickup": [1.0, 1.0], "delivery": [2.0, 3.5], "weight": 2.0}]}


def test_round_trip_keeps_extra_keys(tmp_path):
    data = json.loads(json.dumps(GOOD))
    data["name"] = "spec example"
    data["missions"][0]["label"] = "crate"
    data["drones"][1]["uri"] = "radio://0/80/2M/E7E7E7E702"
    p = problem_from_dict(data)
    write_problem(tmp_path / "p.json", p)
    again = read_problem(tmp_path / "p.json")
    assert again == p
    assert problem_to_dict(again) == data


def test_generated_problem_round_trips(tmp_path):
    p = generate(drones=4, missions=20, seed=3)
    write_problem(tmp_path / "p.json", p)
    assert read_problem(tmp_path / "p.json") == p


def _bad(mutate):
    data = json.loads(json.dumps(GOOD))
    mutate(data)
    return data


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["missions"][0].pop("weight"), r"missions\[0\]\.weight: missing"),
    (lambda d: d["missions"][0].update(weight=-1), r"missions\[0\]\.weight: must be a number in \[1e-9, 1e12\]"),
    (lambda d: d["missions"][0].update(weight=3), r"missions\[0\]: weight 3 needs 3 drones but only 2"),
    (lambda d: d["drones"][1].update(depot=[1.0]), r"drones\[1\]\.depot: must be a list"),
    (lambda d: d["drones"][0].update(depot=[float("nan"), 1.0]), r"drones\[0\]\.depot\[0\]: must be finite"),
    (lambda d: d["missions"][0].update(pickup=["a", 1]), r"missions\[0\]\.pickup\[0\]: must be a number"),
    (lambda d: d.pop("speed"), r"speed: missing"),
    (lambda d: d.update(format="other/2"), r"format"),
    (lambda d: d.update(drones={}), r"drones: must be a list"),
])
def test_bad_problems_name_the_field(mutate, message):
    with pytest.raises(ProblemError, match=message):
        problem_from_dict(_bad(mutate))


def test_nan_in_a_file_is_rejected(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(GOOD).replace("3.5", "NaN"))
    with pytest.raises(ProblemError, match=r"missions\[0\]\.delivery\[1\]: must be finite"):
        read_problem(path)


def test_solution_files(tmp_path):
    p = problem_from_dict(GOOD)
    write_solution(tmp_path / "s.json", Solution([0], [[1, 0]]))
    assert read_solution(tmp_path / "s.json", p) == Solution([0], [[1, 0]])
    (tmp_path / "bad.json").write_text(json.dumps({"order": [0], "drones": [[1]]}))
    with pytest.raises(SolutionError, match="mission 0: needs 2 drones, got 1"):
        read_solution(tmp_path / "bad.json", p)
    (tmp_path / "neg.json").write_text(json.dumps({"order": [-1], "drones": [[1, 0]]}))
    with pytest.raises(SolutionError, match=r"order\[0\]: -1 is not an index"):
        read_solution(tmp_path / "neg.json", p)


def test_a_failed_write_leaves_the_old_file(tmp_path):
    path = tmp_path / "s.json"
    path.write_text("precious")
    with pytest.raises(ValueError):
        from uvrp.io import write_json
        write_json(path, {"x": float("nan")})
    assert path.read_text() == "precious"
    assert list(tmp_path.iterdir()) == [path]


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=30),
    lambda inner: st.lists(inner, max_size=12) | st.dictionaries(st.text(max_size=12), inner, max_size=8),
    max_leaves=60,
)


@settings(max_examples=200, deadline=None)
@given(json_values)
def test_json_text_reads_back_as_what_was_written(value):
    text = json_text(value)
    assert json.loads(text) == value
    one_line = len(json.dumps(value)) <= JSON_LINE or not isinstance(value, (dict, list)) or not value
    wide_scalars = isinstance(value, list) and not any(isinstance(x, (dict, list)) for x in value)
    assert text.count("\n") == 1 if one_line or wide_scalars else text.count("\n") > len(value)


def test_json_text_refuses_nan_and_keeps_keys_json_would_convert():
    with pytest.raises(ValueError):
        json_text({"a": [float("nan")] * 50})
    wide = {1: "x" * 200, None: "y"}
    assert json.loads(json_text(wide)) == {"1": "x" * 200, "null": "y"}


def test_a_solution_file_has_its_order_on_one_line_and_one_group_per_line(tmp_path):
    p = generate(drones=3, missions=40, seed=3)
    s = Solution(order=tuple(range(40)), drones=tuple((i % 3,) * 1 if m.weight <= 1 else tuple(range(int(m.weight)))
                                                     for i, m in enumerate(p.missions)))
    write_solution(tmp_path / "s.json", s)
    lines = (tmp_path / "s.json").read_text().splitlines()
    assert [line for line in lines if line.startswith('  "order": [0, 1, 2,')]
    assert sum(line.strip().startswith("[") for line in lines) == 40  # a line per mission's group
    assert read_solution(tmp_path / "s.json", p) == s
    write_problem(tmp_path / "p.json", p)
    missions = [line for line in (tmp_path / "p.json").read_text().splitlines() if '"pickup"' in line]
    assert len(missions) == 40


def test_numbers_read_the_same_whichever_way_they_are_written():
    as_floats = json.loads(json.dumps(GOOD))
    as_ints = json.loads(json.dumps(GOOD))
    for m in as_floats["missions"]:
        m["pickup"], m["delivery"], m["weight"] = [float(v) for v in m["pickup"]], [float(v) for v in m["delivery"]], float(m["weight"])
    for m in as_ints["missions"]:
        m["pickup"] = [int(v) if v == int(v) else v for v in m["pickup"]]
        m["weight"] = int(m["weight"]) if m["weight"] == int(m["weight"]) else m["weight"]
    a, b = problem_from_dict(as_floats), problem_from_dict(as_ints)
    assert a == b and a.missions == b.missions
    as_floats["missions"][0]["weight"] = 1e999  # inf: refused whichever path reads it
    with pytest.raises(ProblemError, match=r"missions\[0\].weight: must be finite"):
        problem_from_dict(as_floats)
    del as_floats["missions"][0]["weight"]
    as_floats["missions"][0]["label"] = "three keys, one of them not the weight"
    with pytest.raises(ProblemError, match=r"missions\[0\]"):
        problem_from_dict(as_floats)


def test_a_name_ending_in_a_separator_is_a_folder_not_a_file(tmp_path):
    with pytest.raises(UvrpError, match="names a folder"):
        write_problem(str(tmp_path / "new") + "/", generate(drones=2, missions=2, seed=1))
    assert not (tmp_path / "new").exists()
