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


# -- arguments are checked at the edge, before any work starts ----------------------------------------

class NoRunner:
    """A runner that must not be reached: the arguments should have been refused before."""

    def map(self, fn, tasks, on_done=None):
        raise AssertionError("work started with a bad argument")


def _table2(**kw):
    return table2.run(**{"instances": 1, "sizes": [(2, 3)], **kw, "runner": NoRunner()})


def _pareto(**kw):
    from uvrp.experiments import pareto

    return pareto.run(**{"runs": 1, "mus": (0.5,), "drones": 2, "missions": 3, **kw, "runner": NoRunner()})


def _svp(**kw):
    from uvrp.experiments import sim_vs_predicted

    return sim_vs_predicted.run(**{"trials": 1, "sizes": [(1, 1)], **kw, "runner": NoRunner()})


BAD_ARGUMENTS = [
    (_table2, {"instances": 0}, "instances"),
    (_table2, {"instances": -3}, "instances"),
    (_table2, {"instances": 2.5}, "instances"),
    (_table2, {"instances": True}, "instances"),
    (_table2, {"sizes": [(2, -3)]}, "sizes[0] missions"),
    (_table2, {"sizes": [(0, 5)]}, "sizes[0] drones"),
    (_table2, {"sizes": [(2, 0)]}, "sizes[0] missions"),
    (_table2, {"sizes": [(2, 3), (2,)]}, "sizes[1]"),
    (_table2, {"sizes": []}, "sizes"),
    (_table2, {"sizes": "4,60"}, "sizes"),
    (_table2, {"sizes": [(2.0, 3)]}, "sizes[0] drones"),
    (_table2, {"seed": -1}, "seed"),
    (_table2, {"seed": 2**64}, "seed"),
    (_table2, {"seed": 2**70}, "seed"),
    (_table2, {"mu": 1.5}, "mu"),
    (_table2, {"mu": float("nan")}, "mu"),
    (_table2, {"solvers": ["nope"]}, "solvers[0]"),
    (_table2, {"solvers": []}, "solvers"),
    (_pareto, {"runs": 0}, "runs"),
    (_pareto, {"mus": (0.2, 1.5)}, "mus[1]"),
    (_pareto, {"mus": (-0.1,)}, "mus[0]"),
    (_pareto, {"mus": ()}, "mus"),
    (_pareto, {"drones": 0}, "drones"),
    (_pareto, {"missions": 0}, "missions"),
    (_pareto, {"seed": -1}, "seed"),
    (_pareto, {"instance_seed": 2**64}, "instance_seed"),
    (_pareto, {"solvers": ("saga", "bogus")}, "solvers[1]"),
    (_svp, {"trials": 0}, "trials"),
    (_svp, {"sizes": [(1, 0)]}, "sizes[0] missions"),
    (_svp, {"sizes": [(-1, 1)]}, "sizes[0] drones"),
    (_svp, {"seed": -1}, "seed"),
    (_svp, {"solver": "bogus"}, "solver"),
    (_svp, {"sim": {"no_such_field": 1}}, "sim"),
]


@pytest.mark.parametrize("run, kwargs, name", BAD_ARGUMENTS,
                         ids=[f"{r.__name__[1:]}-{next(iter(k))}={next(iter(k.values()))!r}"[:60] for r, k, _ in BAD_ARGUMENTS])
def test_a_bad_argument_is_refused_naming_it(run, kwargs, name):
    from uvrp import UvrpError

    with pytest.raises(UvrpError) as e:
        run(**kwargs)
    assert str(e.value).startswith(f"{name}: ") and "\n" not in str(e.value)


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "4"])
def test_a_runner_needs_at_least_one_worker(workers):
    from uvrp import UvrpError
    from uvrp.experiments import default_runner

    with pytest.raises(UvrpError, match="^workers: "):
        ProcessRunner(workers)
    with pytest.raises(UvrpError, match="^workers: "):
        default_runner(workers)


def test_a_runner_uses_no_more_processes_than_tasks():
    assert ProcessRunner(64).map(abs, [-1, -2]) == [1, 2]
    assert ProcessRunner(None).workers >= 1


def test_the_largest_seed_and_smallest_sizes_are_accepted():
    result = table2.run(instances=1, sizes=[(1, 1)], seed=2**64 - 1, mu=1, solvers=("random",), runner=SerialRunner())
    assert len(result.rows) == 1 and result.mu == 1.0 and result.sizes == ((1, 1),)


def test_sim_vs_predicted_of_one_drone_and_one_mission_writes_strict_json(tmp_path):
    import json

    from uvrp.experiments import sim_vs_predicted

    result = sim_vs_predicted.run(1, [(1, 1)], solver="lns", runner=SerialRunner())
    row = result.rows[0]
    assert row["delivered"] == 1 and row["min_separation_m"] is None  # no second drone to be near
    paths = result.write(tmp_path)
    assert [p.name for p in paths] == ["sim-vs-predicted.md", "sim-vs-predicted.csv", "sim-vs-predicted.json"]
    json.loads((tmp_path / "sim-vs-predicted.json").read_text(),
               parse_constant=lambda c: pytest.fail(f"{c} in the JSON"))
    assert "| 1, 1 |" in (tmp_path / "sim-vs-predicted.md").read_text()


def test_sim_vs_predicted_table_of_a_zero_length_plan():
    from uvrp.experiments.sim_vs_predicted import SimVsPredicted

    row = {"n": 1, "m": 1, "trial": 0, "seed": 0, "missions": 1, "delivered": 1, "predicted_distance_m": 0.0,
           "actual_distance_m": 0.2, "predicted_time_s": 0.0, "actual_time_s": 1.0, "collisions": 0,
           "min_separation_m": None, "fallbacks": 0, "plans": 1, "planning_time_s": 0.0,
           "deadlock": False, "deadlock_reason": "", "wall_time_s": 0.1}
    md = SimVsPredicted((row,), ((1, 1),), "lns", 1).markdown()
    assert "| 1, 1 |" in md and "inf" not in md.lower()


def test_result_types_are_shared_not_duplicated():
    from uvrp import tables
    from uvrp.experiments import pareto

    assert issubclass(table2.Table2, tables.Table2Data) and issubclass(pareto.Pareto, tables.ParetoData)
    assert table2.PAPER is tables.TABLE2_PAPER and pareto.front is tables.front


def test_sim_vs_predicted_over_several_instances_keeps_the_first_as_before():
    from uvrp.experiments import sim_vs_predicted

    one = sim_vs_predicted.run(1, [(2, 3)], solver="lns", runner=SerialRunner())
    two = sim_vs_predicted.run(1, [(2, 3)], instances=2, solver="lns", runner=SerialRunner())
    assert [r["instance"] for r in two.rows] == [0, 1]
    first, second = two.rows
    assert first["seed"] == one.rows[0]["seed"] and first["predicted_time_s"] == one.rows[0]["predicted_time_s"]
    assert second["predicted_time_s"] != first["predicted_time_s"]  # another instance
    assert "2 instance(s) per size" in two.markdown()


def test_per_size_and_overall_errors_are_the_same_mean_and_cut_short_runs_stand_apart():
    from uvrp.experiments.sim_vs_predicted import SimVsPredicted

    def row(actual, predicted, deadlock=False):
        return {"n": 2, "m": 2, "instance": 0, "trial": 0, "seed": 0, "missions": 2, "delivered": 2 - deadlock,
                "predicted_distance_m": 10.0, "actual_distance_m": 11.0, "predicted_time_s": predicted,
                "actual_time_s": actual, "collisions": 0, "min_separation_m": 0.3, "fallbacks": 0, "plans": 1,
                "planning_time_s": 0.0, "deadlock": deadlock, "deadlock_reason": "",
                "wall_time_s": 1.0}

    # Errors +10% and +30% (mean +20%, max +30%); the cut-short run (+900%) is left out.
    table = SimVsPredicted((row(11.0, 10.0), row(13.0, 10.0), row(100.0, 10.0, True)), ((2, 2),), "lns", 3)
    text = table.markdown()
    assert "+20.0% (max +30.0%)" in text.split("\n")[4]
    assert "over all 2 runs that finished: +20.0% (max +30.0%); 1 run(s) cut short" in text
