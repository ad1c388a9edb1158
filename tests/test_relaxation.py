from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from uvrp import Drone, Mission, Problem, generate, solve
from uvrp.bounds import lower_bound
from uvrp.relaxation import MAX_LITERALS, literals, routes_bound

coord = st.floats(0.0, 4.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord)


@st.composite
def small_problems(draw, max_weight=None):
    n = draw(st.integers(1, 3))
    m = draw(st.integers(1, 4))
    top = n if max_weight is None else max_weight
    drones = [Drone(draw(point)) for _ in range(n)]
    missions = [Mission(draw(point), draw(point), float(draw(st.integers(1, top)))) for _ in range(m)]
    service = draw(st.sampled_from([0.0, 0.5]))
    return Problem(drones, missions, capacity=1.0, speed=0.5, pickup_time=service, dropoff_time=service / 2)


def alone(problem: Problem, mu: float) -> float:
    """The relaxation on its own: no engine bounds as cuts."""
    return routes_bound(problem, mu, 0.0, 0.0)


def test_everything_in_one_place_still_gives_a_bound():
    # Found by hypothesis: with no distance anywhere the distance weight passed 2^63 and CP-SAT
    # refused the model (no bound at all). The plan's J is its service time alone.
    p = Problem([Drone((0.0, 0.0))], [Mission((0.0, 0.0), (0.0, 0.0), 1.0)], capacity=1.0, speed=0.5,
                pickup_time=0.5, dropoff_time=0.25)
    for mu in (0.0, 0.9921875, 1.0):
        best = reference.brute_force_optimum(p, mu)
        assert best * (1 - 1e-9) - 1e-12 <= routes_bound(p, mu, 0.0, 0.0) <= best + 1e-12


@settings(max_examples=30, deadline=None)
@given(small_problems(), st.floats(0.0, 1.0))
def test_never_above_the_brute_force_optimum(problem, mu):
    best = reference.brute_force_optimum(problem, mu)
    assert alone(problem, mu) <= best + 1e-9 * (1.0 + best)


@settings(max_examples=30, deadline=None)
@given(small_problems(max_weight=1), st.floats(0.0, 1.0))
def test_exact_when_every_mission_needs_one_drone(problem, mu):
    # With one drone per mission nobody waits for anybody: a plan is its drones' routes, so the
    # relaxation drops nothing and its optimum is the plan optimum (less the integer rounding).
    best = reference.brute_force_optimum(problem, mu)
    assert abs(alone(problem, mu) - best) <= 1e-6 * (1.0 + best)


def test_every_drone_flies_from_and_to_its_own_depot():
    # Depots 10 m apart, one mission out and one back between them. The engine's assignment
    # closes the two missions into a cycle that no drone flies from a depot (22 m); its time
    # bound is the longer mission alone (14 s). The optimum flies both with drone A (24 m, 24 s at 1 m/s): J = 24 for mu = 0.5.
    p = Problem(drones=(Drone((0.0, 0.0)), Drone((10.0, 0.0))),
                missions=(Mission((0.0, 1.0), (10.0, 1.0), 1.0), Mission((10.0, 2.0), (0.0, 2.0), 1.0)),
                capacity=1.0, speed=1.0)
    assert reference.brute_force_optimum(p, 0.5) == 24.0
    b = lower_bound(p, 0.5)
    assert abs(b.distance - 22.0) < 1e-9 and abs(b.time - 14.0) < 1e-9
    assert abs(b.cost - 24.0) < 1e-6


def test_tighter_than_the_engine_on_few_drones_and_never_looser():
    p = generate("paper", drones=3, missions=8, seed=5)  # seeds 3000... are the benchmarks'
    b = lower_bound(p, 0.2)
    engine = 0.2 * b.distance + 0.8 * b.time
    assert b.proven is not None and b.cost == b.proven > 1.03 * engine
    # The engine's bounds are cuts in the model: it never ends below them (up to rounding).
    for seed in range(3):
        q = generate("paper", drones=3, missions=6, seed=seed)
        c = lower_bound(q, 0.7)
        assert c.proven is None or c.proven >= (0.7 * c.distance + 0.3 * c.time) * (1 - 1e-6)


def test_the_same_bound_on_every_run_without_a_time_limit(monkeypatch):
    # A deterministic budget too small to close the model: CP-SAT stops on it, the same way.
    import uvrp.relaxation

    monkeypatch.setattr(uvrp.relaxation, "WORK", 0.05)
    p = generate("paper", drones=4, missions=10, seed=5)
    assert alone(p, 0.2) == alone(p, 0.2) == alone(p, 0.2)


def test_no_time_no_stop_and_too_large_give_none():
    p = generate("paper", drones=3, missions=8, seed=1)
    assert routes_bound(p, 0.2, 0.0, 0.0, time_limit=0.0) is None
    stopped = routes_bound(p, 0.2, 0.0, 0.0, proceed=lambda: False)
    assert stopped is None or stopped <= solve(p, "lns", seed=0, mu=0.2).cost
    big = generate("paper", drones=4, missions=20, seed=0)
    assert literals(big) > MAX_LITERALS and routes_bound(big, 0.2, 0.0, 0.0) is None
    assert lower_bound(big, 0.2).proven is None


def test_a_second_proven_bound_keeps_the_better_one():
    b = lower_bound(generate("paper", drones=3, missions=8, seed=5), 0.2)
    assert b.with_proven(1.0).cost == b.cost
    assert b.with_proven(2 * b.cost).cost == 2 * b.cost


def test_bounds_and_exact_agree_with_brute_force_on_a_group_instance():
    # Groups of 2 and 3 out of 3 drones: the relaxation drops waits, so it may be below; never above.
    p = Problem(drones=(Drone((0.0, 0.0)), Drone((3.0, 1.0)), Drone((1.0, 3.0))),
                missions=(Mission((1.0, 1.0), (2.0, 2.0), 2.0), Mission((2.0, 0.5), (0.5, 2.0), 1.0),
                          Mission((3.0, 3.0), (1.0, 0.0), 3.0)),
                capacity=1.0, speed=0.5)
    for mu in (0.0, 0.2, 1.0):
        best = reference.brute_force_optimum(p, mu)
        b = lower_bound(p, mu)
        assert b.proven is not None and b.cost <= best + 1e-9
        r = solve(p, "exact", mu=mu, seed=0, time_limit=20.0)
        assert r.optimal and abs(r.cost - best) <= 1e-6 * best


def test_exact_runs_the_relaxation_only_when_its_own_model_ends_unproven(monkeypatch):
    import uvrp.relaxation

    calls = []
    original = uvrp.relaxation.routes_bound

    def recorded(*args, **kwargs):
        calls.append(args[4] if len(args) > 4 else kwargs.get("time_limit"))
        return original(*args, **kwargs)

    monkeypatch.setattr(uvrp.relaxation, "routes_bound", recorded)
    easy = Problem(drones=(Drone((0.0, 0.0)), Drone((3.0, 1.0))),
                   missions=(Mission((1.0, 1.0), (2.0, 2.0), 2.0), Mission((2.0, 0.5), (0.5, 2.0), 1.0)),
                   capacity=1.0, speed=0.5)
    assert solve(easy, "exact", seed=0, time_limit=20.0).optimal and calls == []
    hard = generate("paper", drones=4, missions=10, seed=6)  # CP-SAT proves nothing in 20 s
    r = solve(hard, "exact", mu=0.2, seed=0, time_limit=3.0)
    assert not r.optimal and len(calls) == 1 and calls[0] > 0.0
    assert 0.2 * r.bound.distance + 0.8 * r.bound.time <= r.bound.cost <= r.cost


def test_a_faint_objective_term_still_gives_a_bound():
    # mu = 1e-9 gave the distance a weight of one model unit against 2^30 for the time: CP-SAT
    # spent its whole budget on three missions and found nothing, and the bound was None. (A
    # case hypothesis found.) The faint term is dropped, which keeps the bound valid.
    p = Problem(drones=(Drone((0.0, 1.884473738169445)), Drone((0.0, 3.746450873122937)),
                        Drone((0.0, 3.9772914617882877))),
                missions=(Mission((0.0, 0.0), (0.0, 1.414602250569166), 1.0),
                          Mission((1.9024652261150679, 0.0), (0.0, 0.0), 1.0),
                          Mission((1.0, 1.3729400572825983), (0.0, 0.0), 3.0)),
                capacity=1.0, speed=0.5)
    for mu in (1e-9, 1e-12, 1.0 - 1e-9):
        best = reference.brute_force_optimum(p, mu)
        bound = alone(p, mu)
        assert bound is not None and bound <= best + 1e-9 * (1.0 + best)
        # What it drops is below a millionth of J: the bound is the one of mu at 0 or 1.
        assert abs(bound - alone(p, round(mu))) <= 1e-6 * best
