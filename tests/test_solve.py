import pytest

import reference
from uvrp import DEFAULT_SOLVER, UvrpError, default_params, evaluate, generate, solve


@pytest.mark.parametrize("solver", ["random", "saga", "lns"])
def test_seeded_valid_and_exactly_evaluated(paper_small, solver):
    a = solve(paper_small, solver, seed=3)
    b = solve(paper_small, solver, seed=3)
    assert a.solution == b.solution and a.objective == b.objective
    a.solution.check(paper_small)
    assert a.objective == evaluate(paper_small, a.solution).objective
    d, t = reference.evaluate(paper_small, a.solution)
    assert a.objective.distance == pytest.approx(d) and a.objective.time == pytest.approx(t)
    assert solve(paper_small, solver, seed=4).solution != a.solution


def test_paper_defaults_and_iteration_counts(paper_small):
    p = default_params("saga")
    assert (p["ga_iterations"], p["sa_iterations"], p["alternations"], p["population"]) == (200, 500, 3, 50)
    assert (p["selection_ratio"], p["mutation_rate"], p["reinsertion_ratio"]) == (0.8, 0.05, 0.7)
    assert (p["cooling"], p["start_temperature"], p["children_per_pair"]) == (0.97, 15000.0, 3)
    assert solve(paper_small, "saga").iterations == 3 * (200 + 500)
    assert solve(paper_small, "random").iterations == 50


def test_saga_improves_on_random_assignment(paper_small):
    ra = [solve(paper_small, "random", seed=s).cost for s in range(5)]
    sa = [solve(paper_small, "saga", seed=s).cost for s in range(5)]
    assert max(sa) < min(ra)


def test_saga_reaches_the_brute_force_optimum_on_a_tiny_instance(tiny):
    best = reference.brute_force_optimum(tiny, 0.2)
    r = solve(tiny, "saga", seed=0)
    assert r.cost >= best - 1e-9
    assert r.cost == pytest.approx(best)


def test_history_is_monotone(paper_small):
    r = solve(paper_small, "saga", seed=1)
    costs = [h[2] for h in r.history]
    assert costs == sorted(costs, reverse=True) and costs[-1] == pytest.approx(r.cost)


def test_limits_stop_early_with_a_valid_solution(paper_small):
    r = solve(paper_small, "saga", max_iterations=10)
    assert r.iterations == 10 and r.stopped_early
    r.solution.check(paper_small)
    r = solve(paper_small, "saga", time_limit=0.0)
    assert r.stopped_early and r.iterations == 1
    r.solution.check(paper_small)


def test_a_callback_sees_progress_and_can_stop(paper_small):
    seen = []

    def stop(p):
        seen.append(p)
        return False

    r = solve(generate(drones=20, missions=300, seed=0), "saga", progress=stop)
    assert r.stopped_early and seen and seen[0].planned == 2100
    assert r.iterations < 2100


def test_callback_errors_propagate(paper_small):
    def boom(p):
        raise RuntimeError("from callback")

    with pytest.raises(RuntimeError, match="from callback"):
        solve(generate(drones=20, missions=300, seed=0), "saga", progress=boom)


def test_params_are_settable_and_checked(paper_small):
    r = solve(paper_small, "saga", params={"ga_iterations": 5, "sa_iterations": 5, "alternations": 2})
    assert r.iterations == 20 and r.params["ga_iterations"] == 5
    with pytest.raises(UvrpError, match="unknown parameter 'bogus'"):
        solve(paper_small, "saga", params={"bogus": 1})
    with pytest.raises(UvrpError, match="mutation_rate"):
        solve(paper_small, "saga", params={"mutation_rate": 2.0})
    with pytest.raises(UvrpError, match="solver"):
        solve(paper_small, "magic")
    with pytest.raises(UvrpError, match="mu"):
        solve(paper_small, "random", mu=1.5)


def test_trivial_problems(line_pair):
    empty = line_pair.replace(missions=())
    for solver in ("random", "saga", "lns", "exact"):
        r = solve(empty, solver)
        assert r.cost == 0.0 and r.solution.order == ()
        one = solve(line_pair, solver)
        assert one.solution.order == (0,) and sorted(one.solution.drones[0]) == [0, 1]


def test_summary_mentions_the_numbers(paper_small):
    r = solve(paper_small, "random")
    assert f"{r.cost:.2f}" in r.summary() and "random" in r.summary()


def test_lns_is_the_default_and_reaches_the_brute_force_optimum(tiny):
    assert DEFAULT_SOLVER == "lns"
    best = reference.brute_force_optimum(tiny, 0.2)
    r = solve(tiny, seed=0)
    assert r.solver == "lns" and r.cost == pytest.approx(best)


def test_lns_same_seed_same_plan_on_one_or_two_threads(paper_small):
    runs = [solve(paper_small, "lns", seed=5, max_iterations=40_000, params={"threads": t}) for t in (1, 2, 2)]
    assert runs[0].solution == runs[1].solution == runs[2].solution
    assert all(r.iterations == 40_000 for r in runs)
    other = solve(paper_small, "lns", seed=6, max_iterations=40_000)
    assert other.history != runs[0].history


def test_lns_beats_saga_and_stops_when_told(paper_small):
    saga = solve(paper_small, "saga", seed=0)
    lns = solve(paper_small, "lns", seed=0)
    assert lns.cost < saga.cost
    seen = []

    def stop(p):
        seen.append(p)
        return False

    r = solve(generate(drones=20, missions=300, seed=0), "lns", progress=stop)
    assert seen and r.stopped_early
    r.solution.check(generate(drones=20, missions=300, seed=0))
