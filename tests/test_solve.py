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


def test_more_lns_chains_than_memory_holds_are_refused_before_the_search():
    # Each chain keeps a walk of every drone per snapshot: 256 of them at 10,000 drones and
    # 4,000 missions would take about 5 GB.
    big = generate("paper", drones=10_000, missions=4_000, seed=1)
    with pytest.raises(UvrpError, match=r"chains: 256 chains .* use at most \d+$"):
        solve(big, "lns", params={"chains": 256}, time_limit=60)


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


@pytest.mark.parametrize("argument, value", [
    ("seed", 2**70), ("seed", 2**64), ("seed", -1), ("seed", True), ("seed", 1.0), ("seed", "3"),
    ("max_iterations", 2**70), ("max_iterations", 0), ("max_iterations", True), ("max_iterations", 2.5),
    ("time_limit", 1e20), ("time_limit", float("inf")), ("time_limit", float("nan")), ("time_limit", -1.0),
    ("time_limit", True), ("time_limit", "5"), ("time_limit", 10**400),
])
@pytest.mark.parametrize("solver", ["saga", "exact"])
def test_arguments_are_checked_at_the_edge(line_pair, solver, argument, value):
    if solver == "exact" and argument == "max_iterations":
        value = 5  # exact refuses any iteration limit, by name
    with pytest.raises(UvrpError, match=f"^{argument}: ") as e:
        solve(line_pair, solver, **{argument: value})
    assert "\n" not in str(e.value)


def test_largest_accepted_arguments_work(line_pair):
    r = solve(line_pair, "random", seed=2**64 - 1, max_iterations=2**64 - 1, time_limit=1e7)
    assert r.seed == 2**64 - 1 and r.solution.order == (0,)


@pytest.mark.parametrize("params, named", [
    ([("population", 5)], "params"), ({3: 1}, "params"),
    ({"population": True}, "population"), ({"population": 2**70}, "population"),
    ({"population": -1}, "population"), ({"population": "many"}, "population"),
    ({"population": 2.5}, "population"),
])
def test_params_are_a_mapping_of_checked_values(line_pair, params, named):
    with pytest.raises(UvrpError, match=named) as e:
        solve(line_pair, "random", params=params)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), True, "0.9", 10**400])
def test_float_params_must_be_finite_numbers(paper_small, value):
    with pytest.raises(UvrpError, match="saga: parameter 'cooling'"):
        solve(paper_small, "saga", params={"cooling": value})


def test_engine_refusals_name_the_solver(paper_small):
    with pytest.raises(UvrpError, match="^saga: .*mutation_rate"):
        solve(paper_small, "saga", params={"mutation_rate": 2.0})
    with pytest.raises(UvrpError, match="^lns: unknown parameter 'bogus'"):
        solve(paper_small, "lns", params={"bogus": 1})


@pytest.fixture
def slow_bound(monkeypatch):
    """The engine's bound made 0.3 s slower; every call recorded as (its time budget, when)."""
    import time

    import uvrp.bounds

    calls = []
    real = uvrp.bounds._engine_bounds

    def slow(problem, time_limit, *rest):
        calls.append((time_limit, time.perf_counter()))
        time.sleep(0.3)
        return real(problem, time_limit, *rest)

    monkeypatch.setattr(uvrp.bounds, "_engine_bounds", slow)
    return calls


@pytest.mark.parametrize("solver", ["random", "saga", "lns", "exact"])
def test_runtime_is_the_whole_call_and_the_bound_is_computed_once(paper_small, slow_bound, solver):
    limit = {"exact": 1.0}.get(solver)
    r = solve(paper_small, solver, seed=0, max_iterations=None if solver == "exact" else 20, time_limit=limit)
    assert len(slow_bound) == 1
    assert r.runtime_s >= 0.3  # the bound's time is part of the call's


@pytest.mark.parametrize("solver", ["random", "lns", "exact"])
def test_the_bound_is_given_no_more_than_what_is_left(paper_small, slow_bound, solver):
    import time

    before = time.perf_counter()
    solve(paper_small, solver, seed=0, time_limit=2.0)
    (budget, at), = slow_bound
    assert budget is not None and 0.0 <= budget and (at - before) + budget <= 2.0


def test_without_a_time_limit_the_bound_has_no_budget(paper_small, slow_bound):
    solve(paper_small, "lns", seed=0, max_iterations=10)
    assert slow_bound[0][0] is None


def test_progress_and_history_are_on_the_calls_clock(paper_small):
    seen = []
    r = solve(paper_small, "lns", seed=0, max_iterations=200_000, progress=seen.append)
    times = [p.elapsed_s for p in seen] + [t for _, t, _ in r.history]
    assert seen and all(0.0 <= t <= r.runtime_s for t in times)
    assert [p.elapsed_s for p in seen] == sorted(p.elapsed_s for p in seen)


def test_a_bound_that_proves_the_plan_makes_it_optimal(line_pair, paper_small):
    # One mission that needs both drones: the engine's bound is the plan itself.
    assert solve(line_pair, "lns", seed=0).optimal
    r = solve(paper_small, "random", seed=0)
    assert not r.optimal and r.gap > 0.0


def test_callback_errors_are_not_mistaken_for_engine_errors(paper_small):
    def bad_value(p):
        raise ValueError("mine")

    with pytest.raises(ValueError, match="^mine$") as e:
        solve(generate(drones=20, missions=300, seed=0), "saga", progress=bad_value)
    assert not isinstance(e.value, UvrpError)


def test_public_api_is_unchanged():
    import uvrp

    for name in ("solve", "Result", "Progress", "default_params", "SOLVERS", "DEFAULT_SOLVER"):
        assert hasattr(uvrp, name)
    assert uvrp.SOLVERS == ("random", "saga", "lns", "exact")
    assert uvrp.solve.__module__ == "uvrp.solve" and uvrp.Result.__module__ == "uvrp.result"


@pytest.mark.parametrize("solver", ["random", "saga", "lns"])
def test_stopped_early_means_before_the_solvers_own_budget(solver):
    # The same rule for every solver: a limit below the solver's own budget stops it early.
    p = generate(drones=3, missions=6, seed=41)
    assert solve(p, solver, seed=1, max_iterations=5).stopped_early
    assert not solve(p, solver, seed=1).stopped_early


def test_chains_that_never_meet_still_stop_on_their_budget():
    # sync_every * chains wrapped to 0 in 64 bits: epochs of no iterations, a loop that never
    # ended and never looked at the clock.
    p = generate(drones=4, missions=20, seed=42)
    for params in ({"sync_every": 2**63}, {"chains": 256, "threads": 1, "sync_every": 2**56}):
        r = solve(p, "lns", seed=0, max_iterations=3000, params=params)
        assert r.iterations == 3000
        r.solution.check(p)
    # Nor is a product that wraps to a small number a silent change of the meeting period.
    odd = solve(p, "lns", seed=0, max_iterations=3000, params={"chains": 3, "sync_every": 2**64 // 3 + 1})
    apart = solve(p, "lns", seed=0, max_iterations=3000, params={"chains": 3, "sync_every": 10**9})
    assert odd.solution == apart.solution


@pytest.mark.parametrize("params, message", [
    ({"start_temperature": 1e308}, r"start_temperature: must be a number in \(0, 1e6\]"),
    ({"end_temperature": 0.5}, "end_temperature: must be at most start_temperature"),
])
def test_temperatures_that_cannot_anneal_are_refused(params, message):
    # 1e308 times the J / m unit overflowed to a NaN schedule that refused every move.
    with pytest.raises(UvrpError, match=message):
        solve(generate(drones=4, missions=20, seed=43), "lns", max_iterations=100, params=params)


def test_a_huge_number_in_a_message_is_short():
    p = generate(drones=2, missions=3, seed=44)
    with pytest.raises(UvrpError, match=r"got an integer of about 401 digits$"):
        solve(p, "lns", time_limit=10**400)
    with pytest.raises(UvrpError, match=r"workers': must be at most 256, got 9.22337e\+18$"):
        solve(p, "exact", params={"workers": 2**63})


def test_an_integer_too_long_to_print_is_named_not_printed():
    # Beyond 4,300 digits Python refuses to turn an integer into text: the message itself
    # raised ValueError. Every message now writes values through `limits.shown`.
    from uvrp import Mission, Solution
    from uvrp.relaxation import routes_bound

    p = generate(drones=2, missions=3, seed=45)
    huge = 10**5000
    for attempt in (lambda: solve(p, mu=huge), lambda: generate(drones=huge, missions=3, seed=0),
                    lambda: Mission((0.0, 0.0), (1.0, 1.0), huge), lambda: routes_bound(p, 0.2, huge, 0.0),
                    lambda: Solution((0, 1, huge), ((0,), (0,), (0,))).check(p)):
        with pytest.raises(UvrpError, match="an integer of about 5,001 digits"):
            attempt()
