import pytest

from uvrp.experiments import ProcessRunner, SerialRunner
from uvrp.experiments import table2


def _objectives(rows):
    return [{k: ({m: v for m, v in x.items() if m != "runtime_s"} if isinstance(x, dict) else x)
             for k, x in r.items()} for r in rows]


def test_table2_small_run_is_reproducible_across_runners(tmp_path):
    serial = table2.run(instances=3, sizes=[(3, 8), (4, 60)], seed=1, runner=SerialRunner())
    parallel = table2.run(instances=3, sizes=[(3, 8), (4, 60)], seed=1, runner=ProcessRunner(2))
    assert _objectives(serial.rows) == _objectives(parallel.rows)
    summary = serial.summary()
    assert [(e["n"], e["m"], e["solver"]) for e in summary] == [
        (3, 8, "random"), (3, 8, "saga"), (4, 60, "random"), (4, 60, "saga")]
    for e in summary:
        assert e["instances"] == 3
        assert e["cost"][0] == pytest.approx(sum(r[e["solver"]]["cost"] for r in serial.rows
                                                 if (r["n"], r["m"]) == (e["n"], e["m"])) / 3)
    md = serial.markdown()
    assert "| 4, 60 | RA |" in md and "403.60 ± 25.40" in md
    paths = serial.write(tmp_path)
    assert {p.name for p in paths} == {"table2.md", "table2.csv", "instances.csv", "table2.json", "table2.png"}
    assert (tmp_path / "instances.csv").read_text().count("\n") == 1 + 6


def test_paper_table_is_complete():
    for size in table2.SIZES:
        for alg in ("RA", "SAGA"):
            assert set(table2.PAPER[size][alg]) == {"time", "distance", "cost"}


def test_front_keeps_only_non_dominated_points():
    from uvrp.experiments.pareto import front

    pts = [(3, 1), (1, 3), (2, 2), (2, 3), (3, 3), (1, 4), (4, 0.5)]
    assert front(pts) == [(1, 3), (2, 2), (3, 1), (4, 0.5)]


def test_pareto_sweep_writes_csv_and_figure(tmp_path):
    from uvrp.experiments import pareto
    from uvrp.experiments.runners import SerialRunner

    result = pareto.run(2, mus=(0.2, 0.8), solvers=("saga", "lns"), drones=3, missions=8, runner=SerialRunner())
    assert len(result.rows) == 2 * 2 * 2
    for solver in ("saga", "lns"):
        f = result.front(solver)
        pts = result.points(solver)
        assert all(not (q[0] <= p[0] and q[1] <= p[1] and q != p) for p in f for q in pts)
    # A larger weight on distance should not give a longer best distance.
    by_mu = {mu: min(r["distance"] for r in result.rows if r["solver"] == "lns" and r["mu"] == mu) for mu in (0.2, 0.8)}
    assert by_mu[0.8] <= by_mu[0.2] + 1e-9
    paths = result.write(tmp_path)
    png = tmp_path / "pareto.png"
    assert png in paths and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = (tmp_path / "pareto.csv").read_text().splitlines()
    assert len(rows) == 1 + 8 and rows[0].startswith("solver,mu,run,seed")
