import math
import os
import signal
import threading

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from uvrp import Drone, Mission, Problem, UvrpError, generate, solve
from uvrp import exact
from uvrp.result import OPTIMALITY_TOLERANCE


def assert_honest(r, problem, mu):
    """The bound never exceeds the brute-force optimum; a plan called optimal is optimal within
    the stated tolerance (and is a real plan, so never below the optimum)."""
    best = reference.brute_force_optimum(problem, mu)
    slop = 1e-12 * (1 + best)  # float rounding between the engine and the reference evaluation
    assert r.bound.cost <= best + slop
    assert r.cost >= best - slop
    if r.optimal:
        assert r.cost - best <= OPTIMALITY_TOLERANCE * r.cost + slop
    return best


@pytest.mark.parametrize("n, m, seed", [(3, 5, 0), (2, 5, 1), (3, 4, 2), (3, 5, 3)])
def test_exact_matches_brute_force(n, m, seed):
    p = generate("paper", drones=n, missions=m, seed=seed)
    r = solve(p, "exact", seed=0, params={"hint_time": 0.0})  # CP-SAT alone, no warm start
    best = assert_honest(r, p, 0.2)
    assert r.optimal and not r.stopped_early
    assert r.cost == pytest.approx(best, rel=OPTIMALITY_TOLERANCE)
    assert r.gap <= OPTIMALITY_TOLERANCE


@settings(max_examples=25, deadline=None)
@given(n=st.integers(2, 3), m=st.integers(3, 4), seed=st.integers(0, 10**6),
       mu=st.floats(0.0, 1.0, exclude_min=True, exclude_max=True))
def test_exact_is_honest_for_any_mu(n, m, seed, mu):
    # Any mu, not only multiples of 0.001: the weights are no longer thousandths, and "optimal"
    # is decided by the exact J against the proven bound, so a claim is always true; and on
    # instances this small the model is fine enough that the claim is always made.
    p = generate("paper", drones=n, missions=m, seed=seed)
    r = solve(p, "exact", mu=mu, seed=0, params={"hint_time": 0.0})
    assert_honest(r, p, mu)
    assert r.optimal


@pytest.mark.parametrize("seed", [1, 10, 14, 16, 20, 0, 5])
def test_exact_is_honest_at_mu_0_0004(seed):
    # With weights in thousandths the distance weight was 0 here, and these seeds were
    # reported "proven optimal" above the brute-force optimum.
    p = generate("paper", drones=3, missions=4, seed=seed)
    r = solve(p, "exact", mu=0.0004, seed=0, params={"hint_time": 0.0})
    assert_honest(r, p, 0.0004)
    assert r.optimal


def test_exact_with_other_mu_and_service_times():
    p = generate("paper", drones=3, missions=4, seed=5).replace(pickup_time=1.0, dropoff_time=0.5)
    for mu in (0.0, 0.7, 1.0):
        r = solve(p, "exact", mu=mu, seed=0)
        assert_honest(r, p, mu)
        assert r.optimal


def test_exact_is_scale_free():
    # The same instance in millimetres and in kilometres: the units adapt, so both are proven.
    base = generate("paper", drones=2, missions=3, seed=4)
    for factor in (1e-3, 1e3):
        p = Problem([Drone((x * factor, y * factor)) for x, y in (d.depot for d in base.drones)],
                    [Mission(tuple(c * factor for c in ms.pickup), tuple(c * factor for c in ms.delivery), ms.weight)
                     for ms in base.missions],
                    capacity=base.capacity, speed=base.speed * factor)
        r = solve(p, "exact", seed=0, params={"hint_time": 0.0})
        assert_honest(r, p, 0.2)
        assert r.optimal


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


@pytest.mark.parametrize("name, value", [
    ("time_limit", "abc"), ("time_limit", -1.0), ("time_limit", math.inf), ("time_limit", math.nan),
    ("time_limit", 1e20), ("hint_time", "0.2"), ("hint_time", -0.1), ("hint_time", math.nan),
    ("workers", 0), ("workers", 1.5), ("workers", True), ("workers", "2"), ("workers", 2**70),
])
def test_exact_parameters_are_checked_by_name(line_pair, name, value):
    with pytest.raises(UvrpError, match=f"exact: parameter '{name}'") as e:
        solve(line_pair, "exact", params={name: value})
    assert "\n" not in str(e.value)


def test_exact_refuses_instances_too_big_to_model():
    p = generate("paper", drones=20, missions=1000, seed=0)
    with pytest.raises(UvrpError, match="literals") as e:
        solve(p, "exact", time_limit=5.0)
    assert "\n" not in str(e.value)
    small = generate("paper", drones=20, missions=40, seed=0)
    with pytest.raises(UvrpError, match="literals"):
        solve(small, "exact", time_limit=5.0, params={"workers": 8})  # a copy of the model each


def test_exact_without_time_for_its_model_returns_the_warm_start():
    p = generate("paper", drones=20, missions=40, seed=0)
    r = solve(p, "exact", seed=0, time_limit=0.5)
    r.solution.check(p)
    assert r.stopped_early and r.iterations == 0 and r.bound.cost <= r.cost


def test_model_literals_counts_the_models_booleans():
    # The size estimate that decides the refusal against the model actually built.
    p = generate("paper", drones=3, missions=5, seed=1)
    built = exact._Model.build(p, 0.2, solve(p, "lns", seed=0).bound, None, lambda: True)
    booleans = [v for v in built.model.Proto().variables if list(v.domain) == [0, 1]]
    assert len(booleans) == exact.model_literals(3, 5)


def test_largest_accepted_instances_are_within_the_limit():
    # The limit admits sizes people use exact for, and the refusal is what decides.
    assert 2 * exact.model_literals(4, 12) < exact.MAX_LITERALS
    for n, m in [(1, 157), (1, 158), (20, 48), (20, 49), (100, 21), (100, 22)]:
        literals = n * (m + 1) ** 2 + m * (m - 1)  # by hand: memberships, arcs, idle; pairs
        p = generate("paper", drones=n, missions=m, seed=0)
        for workers in (1, 2, 4):
            if literals * workers > exact.MAX_LITERALS:
                with pytest.raises(UvrpError, match="literals"):
                    exact.check_size(p, workers)
            else:
                exact.check_size(p, workers)


def _running_cp_sat_threads():
    return [t for t in threading.enumerate() if t.name == "uvrp-exact-cpsat" and t.is_alive()]


def test_exact_polls_the_callback_and_stops_when_it_says_so():
    # Hard enough that CP-SAT does not finish; the callback is called every 0.1 s (not only on
    # new solutions) and its False is obeyed at once: no call after it.
    p = generate("paper", drones=4, missions=12, seed=0)
    calls = []

    def stop_at_the_sixth(pr):
        calls.append(pr)
        return len(calls) < 6

    r = solve(p, "exact", seed=0, time_limit=120.0, params={"hint_time": 0.0}, progress=stop_at_the_sixth)
    assert len(calls) == 6
    assert r.stopped_early and not r.optimal
    r.solution.check(p)
    assert r.bound.cost <= r.cost
    assert [c.elapsed_s for c in calls] == sorted(c.elapsed_s for c in calls)
    assert not _running_cp_sat_threads()


def test_exact_stopped_at_once_still_returns_a_plan():
    p = generate("paper", drones=4, missions=12, seed=1)
    for hint_time in (0.0, 0.2):  # stopped while the model is built, or in the warm start
        r = solve(p, "exact", seed=0, params={"hint_time": hint_time}, progress=lambda pr: False)
        r.solution.check(p)
        assert r.stopped_early and r.bound.cost <= r.cost


def test_exact_callback_errors_propagate_and_stop_cp_sat():
    p = generate("paper", drones=4, missions=12, seed=0)
    seen = []

    def boom(pr):
        seen.append(pr)
        if len(seen) == 3:
            raise RuntimeError("from callback")

    with pytest.raises(RuntimeError, match="from callback"):
        solve(p, "exact", seed=0, time_limit=120.0, params={"hint_time": 0.0}, progress=boom)
    assert not _running_cp_sat_threads()


_CTRL_C_SCRIPT = """
import os, signal, sys, threading, time
from uvrp import generate, solve

# A process started in the background by a non-interactive shell ignores SIGINT, and Python
# then installs no KeyboardInterrupt handler: install it, as an interactive start would have.
signal.signal(signal.SIGINT, signal.default_int_handler)

def cp_sat_running():
    return [t for t in threading.enumerate() if t.name == "uvrp-exact-cpsat" and t.is_alive()]

def watch():
    end = time.monotonic() + 60
    while time.monotonic() < end:
        if cp_sat_running():
            time.sleep(0.2)
            os.kill(os.getpid(), signal.SIGINT)
            return
        time.sleep(0.01)

p = generate("paper", drones=4, missions=12, seed=0)
threading.Thread(target=watch, daemon=True).start()
try:
    solve(p, "exact", seed=0, time_limit=120.0)
    print("returned")
except KeyboardInterrupt:
    print("interrupted", "cp-sat still running" if cp_sat_running() else "cp-sat stopped")
"""


def test_ctrl_c_without_callback_propagates_and_stops_cp_sat():
    # In a fresh process with Python's own SIGINT handler, interrupted once CP-SAT's thread runs
    # (not on a timer: a loaded machine may still be importing OR-Tools after a fixed delay).
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _CTRL_C_SCRIPT], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip().splitlines()[-1] == "interrupted cp-sat stopped", out.stdout + out.stderr
    # ... and the process ends cleanly (it aborted at exit while CP-SAT's thread still ran).
    assert out.returncode == 0 and "terminate called" not in out.stderr, out.stderr


def test_ctrl_c_handled_by_the_callback_returns_the_best_plan():
    # What the CLI does: its SIGINT handler sets a flag, the callback then returns False.
    p = generate("paper", drones=4, missions=12, seed=0)
    interrupted = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *_: interrupted.set())
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        r = solve(p, "exact", seed=0, time_limit=120.0, progress=lambda pr: not interrupted.is_set())
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert interrupted.is_set() and r.stopped_early
    r.solution.check(p)
    assert not _running_cp_sat_threads()


def test_exact_computes_the_bound_once(monkeypatch):
    import uvrp.bounds

    calls = []
    real = uvrp.bounds._engine_bounds
    monkeypatch.setattr(uvrp.bounds, "_engine_bounds", lambda p, t, *rest: calls.append(t) or real(p, t, *rest))
    solve(generate("paper", drones=3, missions=4, seed=0), "exact", seed=0, time_limit=10.0)
    assert len(calls) == 1 and 0.0 < calls[0] <= 1.0  # at most 10% of the limit


@pytest.mark.parametrize("n, m, seed", [(1, 1, 0), (2, 1, 5), (1, 2, 3), (2, 2, 7)])
def test_exact_bound_holds_when_the_engine_bound_is_tight(n, m, seed):
    # The engine's bounds enter the model as cuts; floored legs must not make them cut off the
    # optimum (found by a review: 1 drone, 1 mission was "infeasible").
    p = generate("paper", drones=n, missions=m, seed=seed)
    r = solve(p, "exact", seed=0, params={"hint_time": 0.0})
    assert_honest(r, p, 0.2)
    assert r.optimal


def test_a_subnormal_leg_does_not_overflow_the_integer_units():
    # 5e-324 m: the power of two that scales it to 2**30 units is beyond floats (it raised
    # OverflowError); the largest one is used instead, and the plan is proven optimal.
    p = Problem(drones=(Drone((0.0, 0.0)),), missions=(Mission((0.0, 0.0), (5e-324, 0.0), 1.0),),
                capacity=1.0, speed=0.5)
    r = solve(p, "exact", seed=0, time_limit=10.0)
    assert r.optimal and r.cost < 1e-300


def test_cp_sat_runs_without_the_subsolvers_that_ignore_stop_requests():
    # One call of `routing_random_lns` once ran 16 s past a 2 s limit (see cpsat.py).
    from uvrp.cpsat import UNSTOPPABLE_SUBSOLVERS, new_solver

    solver = new_solver(7, 2)
    assert set(UNSTOPPABLE_SUBSOLVERS) <= set(solver.parameters.ignore_subsolvers)
    assert "routing_random_lns" in UNSTOPPABLE_SUBSOLVERS
    assert (solver.parameters.num_workers, solver.parameters.random_seed) == (2, 7)
    assert not solver.parameters.catch_sigint_signal
