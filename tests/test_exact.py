import pytest

import reference
from uvrp import UvrpError, generate, solve


@pytest.mark.parametrize("n, m, seed", [(3, 5, 0), (2, 5, 1), (3, 4, 2), (3, 5, 3)])
def test_exact_matches_brute_force(n, m, seed):
    p = generate("paper", drones=n, missions=m, seed=seed)
    best = reference.brute_force_optimum(p, 0.2)
    r = solve(p, "exact", seed=0, params={"hint_time": 0.0})  # CP-SAT alone, no warm start
    assert r.optimal
    assert r.cost == pytest.approx(best, rel=1e-9)
    assert r.bound.cost <= best + 1e-9
    assert r.gap < 1e-5  # the model rounds every leg down to 1e-5 m and 1e-5 s


def test_exact_with_other_mu_and_service_times():
    p = generate("paper", drones=3, missions=4, seed=5).replace(pickup_time=1.0, dropoff_time=0.5)
    for mu in (0.0, 0.7):
        best = reference.brute_force_optimum(p, mu)
        r = solve(p, "exact", mu=mu, seed=0)
        assert r.optimal and r.cost == pytest.approx(best, rel=1e-9)


def test_exact_stopped_early_keeps_a_valid_plan_and_a_bound():
    p = generate("paper", drones=4, missions=12, seed=0)
    r = solve(p, "exact", seed=0, time_limit=1.0)
    r.solution.check(p)
    assert r.bound.cost <= r.cost
    assert r.optimal or r.stopped_early


def test_exact_refuses_what_it_cannot_do(line_pair):
    with pytest.raises(UvrpError, match="max_iterations"):
        solve(line_pair, "exact", max_iterations=5)
    with pytest.raises(UvrpError, match="unknown parameter 'bogus'"):
        solve(line_pair, "exact", params={"bogus": 1})


@pytest.mark.parametrize("n, m, seed", [(1, 1, 0), (2, 1, 5), (1, 2, 3), (2, 2, 7)])
def test_exact_bound_holds_when_the_engine_bound_is_tight(n, m, seed):
    # The engine's bounds enter the model as cuts; floored legs must not make them cut off the
    # optimum (found by a review: 1 drone, 1 mission was "infeasible").
    p = generate("paper", drones=n, missions=m, seed=seed)
    best = reference.brute_force_optimum(p, 0.2)
    r = solve(p, "exact", seed=0, params={"hint_time": 0.0})
    assert r.optimal and r.cost == pytest.approx(best, rel=1e-9)
    assert r.bound.cost <= best + 1e-9
