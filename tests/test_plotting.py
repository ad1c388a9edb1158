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
