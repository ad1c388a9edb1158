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
    assert {p.name for p in paths} == {"table2.md", "table2.csv", "instances.csv", "table2.json"}
    assert (tmp_path / "instances.csv").read_text().count("\n") == 1 + 6


def test_paper_table_is_complete():
    for size in table2.SIZES:
        for alg in ("RA", "SAGA"):
            assert set(table2.PAPER[size][alg]) == {"time", "distance", "cost"}
