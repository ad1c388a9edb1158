import json

import pytest

from uvrp import ProblemError, SolutionError, generate
from uvrp.io import (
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
