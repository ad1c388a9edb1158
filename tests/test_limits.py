"""The edge's converters (`uvrp.limits.finite`, `whole`) and the API arguments they guard:
a value is judged by what it converts to, so a subclass that lies cannot slip a NaN or an
out-of-range number past a check, and every refusal is a UvrpError."""

import numpy as np
import pytest

import uvrp
import uvrp.plotting
import uvrp.schedule
import uvrp.bounds
import uvrp.viewer
from uvrp import UvrpError, generate, solve
from uvrp.experiments import SerialRunner, pareto, table2
from uvrp.limits import cut, finite, shown, whole


class LyingFloat(float):
    def __float__(self):
        return float("nan")


class FarFloat(float):
    def __float__(self):
        return 5.0


class OddInt(int):
    def __int__(self):
        return 99


def test_converters_judge_what_a_value_converts_to():
    assert finite(LyingFloat(0.5)) is None and finite(FarFloat(0.5)) == 5.0
    assert finite(np.float32(0.5)) == 0.5 and finite(True) is None and finite(10**400) is None
    assert whole(np.int64(7)) == 7 and type(whole(np.int64(7))) is int
    assert whole(OddInt(0)) == 0 and type(whole(OddInt(0))) is int  # its value, not what __int__ says
    assert whole(True) is None and whole(1.0) is None and whole("1") is None


@pytest.fixture(scope="module")
def plan():
    p = generate("paper", drones=3, missions=4, seed=1)
    return p, solve(p, "random", seed=1).solution


@pytest.mark.parametrize("mu", [LyingFloat(0.5), FarFloat(0.5), np.bool_(True), 10**5000], ids=["nan-inside", "far-inside", "numpy-bool", "huge"])
def test_a_mu_that_converts_to_something_else_is_refused(plan, mu):
    with pytest.raises(UvrpError, match="mu: must be a number in"):
        uvrp.evaluate(*plan, mu=mu)


def test_numpy_numbers_are_taken_as_the_numbers_they_are():
    p = generate(seed=np.int64(1), drones=np.int64(2), missions=2, min_depot_separation=np.float32(0.5))
    assert p.extra["generator"] == {"preset": "paper", "seed": 1, "min_depot_separation": 0.5}
    assert type(p.extra["generator"]["seed"]) is int


@pytest.mark.parametrize("call, message", [
    (lambda: table2.run(10**9, [(2, 2)], runner=SerialRunner()), r"instances: must be a whole number in \[1, 1,000,000\]"),
    (lambda: pareto.run(10**9, drones=2, missions=2), "runs: must be a whole number"),
    (lambda: table2.run(1, [(10**6, 2)], runner=SerialRunner()), r"sizes\[0\] drones: must be a whole number in \[1, 10,000\]"),
    (lambda: uvrp.solve(generate(drones=2, missions=2), np.array(["a", "b"])), "solver: unknown solver"),
    (lambda: uvrp.default_params(np.array(["a", "b"])), "solver: unknown solver"),
    (lambda: generate(np.array(["a", "b"])), "preset: unknown preset"),
    (lambda: generate(10**5000), "preset: unknown preset an integer of about"),
    (lambda: uvrp.bounds.lower_bound(generate(drones=2, missions=2), relax=10**5000), "relax: must be True or False"),
])
def test_hostile_api_arguments_are_one_line_errors_before_any_work(call, message):
    with pytest.raises(UvrpError, match=message):
        call()


class BytesPath:
    def __fspath__(self):
        return b"/tmp/x"


@pytest.mark.parametrize("name, message", [
    ("a\0b", "cannot hold a NUL"),
    ("/tmp/\ud800.json", "cannot be a file name here"),
    (BytesPath(), "file name in text"),
    ("/tmp/" + "a" * 300, "File name too long"),
])
def test_names_no_file_can_have_are_one_line_errors(tmp_path, plan, name, message):
    with pytest.raises(UvrpError, match=message):
        uvrp.read_problem(name)
    with pytest.raises(UvrpError, match=message):
        uvrp.write_problem(name, plan[0])


def _other_timeline():
    p = generate("paper", drones=3, missions=4, seed=2)
    return uvrp.schedule.predict(p, solve(p, "random", seed=1).solution)


@pytest.mark.parametrize("call, message", [
    (lambda p, s: s.check(None), "problem: must be a uvrp.Problem"),
    (lambda p, s: uvrp.schedule.predict(s, p), "problem: must be a uvrp.Problem"),
    (lambda p, s: uvrp.schedule.queues(p, None), "solution: must be a uvrp.Solution"),
    (lambda p, s: uvrp.viewer.predicted_log(None, s), "problem: must be"),
    (lambda p, s: uvrp.viewer.predicted_log(p, s, rate_hz=float("nan")), "rate_hz: must be"),
    (lambda p, s: uvrp.plotting.timeline_image(p, None), "solution: must be"),
    (lambda p, s: uvrp.plotting.timeline_bars(None), "timeline: must be"),
    (lambda p, s: uvrp.plotting.routes_image(p, s, timeline=_other_timeline()), "timeline: is not this plan's"),
    (lambda p, s: uvrp.plotting.timeline_image(p, s, fmt="foo"), "fmt: an image format matplotlib writes"),
    (lambda p, s: uvrp.plotting.routes_figure(p, s, None), "path: must be a file name"),
    (lambda p, s: uvrp.plotting.plot_plan(p, s, None), "path: must be a file name"),
    (lambda p, s: uvrp.schedule.execute(p, s, None, max_events="x"), "max_events: must be"),
])
def test_everything_that_takes_a_plan_checks_it(plan, call, message):
    with pytest.raises(UvrpError, match=message):
        call(*plan)


def test_the_simulator_checks_its_plan_and_config(plan):
    from uvrp.sim import simulate

    for args, kwargs, message in [((None, plan[1]), {}, "problem: must be"), ((plan[0], None), {}, "solution: must be"),
                                  (plan, {"config": None}, "config: must be a uvrp.sim.SimConfig"),
                                  (plan, {"progress": 5}, "progress: must be a function")]:
        with pytest.raises(UvrpError, match=message):
            simulate(*args, **kwargs)


@pytest.mark.parametrize("call, message", [
    (lambda: uvrp.Drone({1: 2, 3: 4}), "depot: must be a pair"),
    (lambda: uvrp.Drone({1.0, 2.0}), "depot: must be a pair"),
    (lambda: uvrp.Solution({2, 0, 1}, [[0], [0], [0]]), "order: must be a sequence"),
    (lambda: uvrp.bounds.lower_bound(generate(drones=2, missions=2)).gap(float("nan")), "cost: must be a finite"),
    (lambda: uvrp.viewer.replay_html({}, title=None), "title: must be text"),
    (lambda: table2.run(1, [(2, 2)], runner=SerialRunner(), resume="no"), "resume: must be True or False"),
])
def test_unordered_or_odd_values_are_refused(call, message):
    with pytest.raises(UvrpError, match=message):
        call()


def test_the_demo_checks_its_folder_before_any_work(tmp_path):
    import uvrp.demo

    (tmp_path / "replay.html").mkdir()
    with pytest.raises(UvrpError, match="replay.html: is a directory"):
        uvrp.demo.run(tmp_path, drones=2, missions=2, simulate=False, quiet=True)
    assert [f.name for f in tmp_path.iterdir()] == ["replay.html"]
    with pytest.raises(UvrpError, match="simulate: must be True or False"):
        uvrp.demo.run(tmp_path / "x", drones=2, missions=2, simulate=1, quiet=True)


def test_a_tiny_depot_separation_is_a_separation_like_any_other():
    # The spreading grid's cells divided by it: 1e-310 overflowed to an infinite cell number.
    for separation in (1e-310, 5e-324):
        assert generate(drones=3, missions=4, seed=1, min_depot_separation=separation) == generate(drones=3, missions=4, seed=1)


def test_numpy_bools_are_switches():
    from uvrp.experiments import checks

    assert checks.flag(np.bool_(False), "resume") is False
    with pytest.raises(UvrpError, match="resume: must be True or False"):
        checks.flag(1, "resume")


def test_shown_is_one_short_line_whatever_the_value():
    class Named:
        pass

    class Raising:
        def __repr__(self):
            raise ValueError("no")

    for name in ("int", "str", "dict", "list", "bool"):
        Named.__name__ = name  # reprlib picks its method by this name
        assert shown(Named()).startswith("<test_limits.")  # not an error from the int method
    assert "Raising" in shown([Raising()])
    assert shown(np.eye(3)).count("\n") == 0 and len(shown(np.eye(3))) <= 60
    assert shown([True, None, "a"], json_words=True) == '[true, null, "a"]'
    assert cut(" " * 100_000 + "x") == " " * 57 + "..."
    assert len(cut("line\n" * 1000)) == 60
