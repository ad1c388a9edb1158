import pytest

from uvrp import evaluate, generate, solve
from uvrp.cli import main
from uvrp.io import write_problem, write_solution
from uvrp.plotting import plot_plan, timeline_bars
from uvrp.schedule import predict

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def plan():
    p = generate("paper", drones=4, missions=12, seed=7)
    return p, solve(p, "lns", seed=0).solution


def test_timeline_bars_are_the_evaluated_times(plan):
    p, s = plan
    ev = evaluate(p, s)
    bars = timeline_bars(predict(p, s))
    for i, mr in enumerate(ev.missions):
        carry = [b for b in bars if b.kind == "carry" and b.mission == i]
        assert sorted(b.drone for b in carry) == sorted(s.drones[i])
        assert all(b.start_s == pytest.approx(mr.start_s) and b.end_s == pytest.approx(mr.end_s) for b in carry)
    for k, dr in enumerate(ev.drones):
        mine = [b for b in bars if b.drone == k]
        assert max(b.end_s for b in mine) == pytest.approx(dr.finish_s)
        assert sum(b.end_s - b.start_s for b in mine if b.kind == "wait") == pytest.approx(dr.waiting_s)


def test_plan_figures_are_written(plan, tmp_path):
    p, s = plan
    paths = plot_plan(p, s, tmp_path)
    assert [x.name for x in paths] == ["routes.png", "timeline.png"]
    assert all(x.read_bytes().startswith(PNG) and x.stat().st_size > 20_000 for x in paths)


def test_table2_figure_comes_with_the_table(tmp_path):
    from uvrp.experiments import SerialRunner, table2

    result = table2.run(instances=2, sizes=[(3, 8), (4, 60)], seed=1, runner=SerialRunner())
    paths = result.write(tmp_path)
    assert tmp_path / "table2.png" in paths and (tmp_path / "table2.png").read_bytes().startswith(PNG)


def test_cli_plot_and_view(plan, tmp_path, capsys):
    p, s = plan
    write_problem(tmp_path / "p.json", p)
    write_solution(tmp_path / "s.json", s, evaluate(p, s).objective)
    assert main(["plot", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "-o", str(tmp_path / "fig")]) == 0
    assert (tmp_path / "fig" / "timeline.png").exists()
    assert main(["view", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "-o", str(tmp_path / "r.html")]) == 0
    html = (tmp_path / "r.html").read_text()
    assert "uvrpReady" in html and '"source":"predicted"' in html
    assert main(["view", str(tmp_path / "p.json"), "-o", str(tmp_path / "x.html")]) == 2  # not a log
    assert "not a uvrp simulation log" in capsys.readouterr().err


# -- degenerate plans: every figure draws, and all files are written or none -------------------------

def _problem(depots, missions):
    from uvrp.model import Drone, Mission, Problem

    return Problem([Drone(d) for d in depots], [Mission(p, q, w) for p, q, w in missions], capacity=1.0, speed=0.5)


def _degenerate_plans():
    from uvrp.model import Solution

    one_point = (2.0, 2.0)
    yield "no missions", _problem([(0.0, 0.0), (1.0, 1.0)], []), Solution([], [])
    yield "every point in one place", _problem([one_point] * 3, [(one_point, one_point, 2.0), (one_point, one_point, 1.0)]), \
        Solution([0, 1], [[0, 1], [2]])
    yield "one drone", _problem([(0.0, 0.0)], [((1.0, 0.0), (1.0, 3.0), 1.0)]), Solution([0], [[0]])
    yield "a million metres", _problem([(1e6, 1e6), (0.0, 0.0)], [((0.0, 1e6), (1e6, 0.0), 2.0)]), Solution([0], [[0, 1]])
    many = generate("paper", drones=60, missions=400, seed=3)
    yield "60 drones, 400 missions", many, solve(many, "random", seed=0).solution


DEGENERATE = list(_degenerate_plans())


@pytest.mark.parametrize("name, problem, solution", DEGENERATE, ids=[case[0] for case in DEGENERATE])
def test_degenerate_plans_plot_every_file(name, problem, solution, tmp_path):
    paths = plot_plan(problem, solution, tmp_path / "fig")
    assert [p.name for p in paths] == ["routes.png", "timeline.png"]
    for p in paths:
        assert p.read_bytes().startswith(PNG) and p.stat().st_size > 5_000
    assert sorted(x.name for x in (tmp_path / "fig").iterdir()) == ["routes.png", "timeline.png"]  # no temporary left


def test_a_figure_that_fails_leaves_no_file(plan, tmp_path, monkeypatch):
    import uvrp.plotting.plan as plan_module

    def broken(*args, **kwargs):
        raise RuntimeError("cannot draw")

    monkeypatch.setattr(plan_module, "timeline_image", broken)
    with pytest.raises(RuntimeError):
        plot_plan(*plan, tmp_path / "fig")
    assert not (tmp_path / "fig").exists() or list((tmp_path / "fig").iterdir()) == []


def test_cli_plot_of_a_plan_in_one_point(tmp_path):
    p, s = next((p, s) for name, p, s in DEGENERATE if name == "every point in one place")
    write_problem(tmp_path / "p.json", p)
    write_solution(tmp_path / "s.json", s)
    assert main(["plot", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "-o", str(tmp_path / "fig")]) == 0
    assert all((tmp_path / "fig" / f).read_bytes().startswith(PNG) for f in ("routes.png", "timeline.png"))


# -- the experiments' figures with degenerate data ----------------------------------------------------

def _table2(sizes, instances, cost=lambda n, m, k: 100.0):
    from uvrp.experiments.table2 import Table2

    rows = tuple({"n": n, "m": m, "instance": k, "instance_seed": k,
                  **{s: {"time": cost(n, m, k), "distance": cost(n, m, k), "cost": cost(n, m, k), "runtime_s": 0.0}
                     for s in ("random", "saga")}}
                 for n, m in sizes for k in range(instances))
    return Table2(rows, tuple(sizes), ("random", "saga"), 0.2, 0)


def _pareto(mus, runs, point=lambda s, mu, r: (5.0, 7.0)):
    from uvrp.experiments.pareto import Pareto

    rows = tuple({"solver": s, "mu": mu, "run": r, "seed": r, "distance": point(s, mu, r)[0],
                  "time": point(s, mu, r)[1], "cost": 6.0, "runtime_s": 0.0}
                 for s in ("saga", "lns") for mu in mus for r in range(runs))
    return Pareto(rows, ("saga", "lns"), tuple(mus), 3, 8, 0, runs)


@pytest.mark.parametrize("result", [
    _table2([(3, 8)], 1),                                   # one instance: zero-width intervals
    _table2([(4, 60), (3, 8)], 3),                           # identical values, paper and not
    _table2([(4, 60)], 2, cost=lambda n, m, k: 0.0),         # all zero
    _table2([(k, 10 * k) for k in range(1, 16)], 1),         # many sizes
], ids=["one instance", "identical values", "all zero", "many sizes"])
def test_table2_figure_of_degenerate_data(result, tmp_path):
    paths = result.write(tmp_path)
    assert {p.name for p in paths} == {"table2.md", "table2.csv", "instances.csv", "table2.json", "table2.png"}
    assert (tmp_path / "table2.png").read_bytes().startswith(PNG)


@pytest.mark.parametrize("result", [
    _pareto([0.5], 1),                                       # one mu, one run
    _pareto([0.0, 1.0], 3),                                  # every run the same point
    _pareto([0.2, 0.2], 2, point=lambda s, mu, r: (1e6 + r, 1e-6 * r)),  # a repeated mu, wild scales
], ids=["one mu", "identical points", "repeated mu"])
def test_pareto_figure_of_degenerate_data(result, tmp_path):
    paths = result.write(tmp_path)
    assert {p.name for p in paths} == {"pareto.csv", "pareto.md", "pareto.json", "pareto.png"}
    assert (tmp_path / "pareto.png").read_bytes().startswith(PNG)


@pytest.mark.parametrize("module, figure, result", [
    ("uvrp.experiments.table2", "table2_image", _table2([(3, 8)], 1)),
    ("uvrp.experiments.pareto", "pareto_image", _pareto([0.5], 1)),
])
def test_an_experiment_whose_figure_fails_writes_nothing(module, figure, result, tmp_path, monkeypatch):
    import importlib

    def broken(*args, **kwargs):
        raise RuntimeError("cannot draw")

    monkeypatch.setattr(importlib.import_module(module), figure, broken)
    with pytest.raises(RuntimeError):
        result.write(tmp_path / "out")
    assert not (tmp_path / "out").exists()
