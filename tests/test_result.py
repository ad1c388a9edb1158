"""What solvers return and report (`Result`, `Progress`) and the numbers in them (`Objective`,
`LowerBound`): built by every solver, refused with the field named when built wrongly."""

import copy
import dataclasses
import json
import math
import pickle

import numpy as np
import pytest

from uvrp import Progress, Result, UvrpError, generate, solve
from uvrp.bounds import LowerBound
from uvrp.evaluation import Objective
from uvrp.model import FrozenDict, FrozenList


@pytest.fixture(scope="module")
def result():
    return solve(generate("paper", 2, 4, 1), seed=1, max_iterations=50)


@pytest.mark.parametrize("change, field", [
    ({"seed": -1}, "Result.seed"), ({"seed": 2**64}, "Result.seed"), ({"runtime_s": math.nan}, "Result.runtime_s"),
    ({"history": [(1, 2)]}, "Result.history"), ({"history": [(1, 2.0, None)]}, "Result.history"),
    ({"history": [(-1, 0.1, 5.0)]}, "Result.history"), ({"history": 5}, "Result.history"),
    ({"solution": None}, "Result.solution"), ({"stopped_early": "no"}, "Result.stopped_early"),
    ({"bound": 3}, "Result.bound"), ({"params": None}, "Result.params"), ({"solver": 3}, "Result.solver"),
    ({"bogus": 1}, "Result: has no field 'bogus'"), ({"optimal": True, "bound": None}, "Result.optimal"),
    ({"history": [(2**70, 0.1, 5.0)]}, "Result.history"),
])
def test_a_result_built_wrongly_names_the_field(result, change, field):
    with pytest.raises(UvrpError, match=field.replace("(", r"\(")):
        dataclasses.replace(result, **change)


def test_a_result_pickles_and_copies_with_its_read_only_params(result):
    again = pickle.loads(pickle.dumps(result))
    assert again == result and again.summary() == result.summary()
    assert copy.deepcopy(result) == result
    with pytest.raises(TypeError):
        again.params["seed"] = 3  # read-only, as the solver gave it


def test_a_result_and_its_problem_turn_into_plain_data(result):
    # dataclasses.asdict deep-copies every value: the read-only params and extras, and the
    # problem's engine twin, once made it fail.
    p = generate("paper", 3, 6, 7).replace(extra={"a": {"b": [1, {"c": 2}]}})
    as_data = dataclasses.asdict(p)
    assert as_data["extra"] == {"a": {"b": [1, {"c": 2}]}} and "engine" not in as_data
    assert json.loads(json.dumps(as_data["extra"])) == as_data["extra"]
    assert dataclasses.asdict(result)["params"] == dict(result.params)
    assert copy.copy(p) == p and copy.deepcopy(p).engine.required == p.engine.required


class Tagged(FrozenDict):
    pass


def test_a_frozen_mapping_copies_as_its_own_kind():
    for made in (Tagged(a=1), FrozenList([1, [2]])):
        for again in (copy.copy(made), copy.deepcopy(made), pickle.loads(pickle.dumps(made))):
            assert type(again) is type(made) and again == made


@pytest.mark.parametrize("values, field", [
    ((-1, None, 0.0, 1.0), "Progress.iteration"), ((1, 1.5, 0.0, 1.0), "Progress.planned"),
    ((1, None, math.nan, 1.0), "Progress.elapsed_s"), ((1, None, 0.0, "x"), "Progress.best_cost"),
    ((1, None, 0.0, "inf"), "Progress.best_cost"), ((1, None, 0.0, 1.0, 5), "Progress: too many"),
])
def test_progress_built_wrongly_names_the_field(values, field):
    with pytest.raises(UvrpError, match=field):
        Progress(*values)


def test_progress_before_any_plan_may_report_an_endless_cost_and_numpy_numbers_are_numbers():
    assert Progress(0, None, 0.0, math.inf).best_cost == math.inf
    p = Progress(np.int64(3), np.int64(10), np.float32(0.5), np.float64(2.0))
    assert (type(p.iteration), type(p.planned), type(p.elapsed_s)) == (int, int, float)


@pytest.mark.parametrize("make, field", [
    (lambda: Objective(1.0, 2.0, 2.0), "Objective.mu: must be a number in \\[0, 1\\]"),
    (lambda: Objective(-1.0, 2.0), "Objective.distance"), (lambda: Objective(1.0), "Objective: missing"),
    (lambda: LowerBound(1.0, 2.0, proven=1.5).with_proven("x"), "proven"),
    (lambda: LowerBound(1.0, math.inf), "LowerBound.time"), (lambda: LowerBound(1.0, 1.0, proven="1"),
                                                             "LowerBound.proven"),
])
def test_objectives_and_bounds_hold_numbers(make, field):
    with pytest.raises(UvrpError, match=field):
        make()
