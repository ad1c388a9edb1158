//! `uvrp._engine`: a thin PyO3 layer over `uvrp-engine`. Python owns validation messages and
//! I/O; this module converts data, releases the GIL while the engine works, and forwards
//! progress to a Python callback.

use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Duration;
use uvrp_engine::solvers::{lns::LnsParams, random::RandomParams, saga::SagaParams};
use uvrp_engine::{evaluate, Budget, Evaluator, Limits, Point, Problem, Progress, Solution, SolveOutput};

/// An engine-side problem: built once from plain arrays, shared read-only by every call.
#[pyclass(frozen, name = "Problem", module = "uvrp._engine")]
struct PyProblem {
    inner: Problem,
}

#[pymethods]
impl PyProblem {
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        depots: Vec<Point>,
        pickups: Vec<Point>,
        deliveries: Vec<Point>,
        weights: Vec<f64>,
        capacity: f64,
        speed: f64,
        pickup_time: f64,
        dropoff_time: f64,
    ) -> PyResult<Self> {
        Problem::new(depots, pickups, deliveries, weights, capacity, speed, pickup_time, dropoff_time)
            .map(|inner| PyProblem { inner })
            .map_err(|e| PyValueError::new_err(e.0))
    }

    #[getter]
    fn num_drones(&self) -> usize {
        self.inner.num_drones()
    }
    #[getter]
    fn num_missions(&self) -> usize {
        self.inner.num_missions()
    }
    /// `c_i` for every mission.
    #[getter]
    fn required(&self) -> Vec<usize> {
        self.inner.required_all().to_vec()
    }
}

fn to_solution(p: &Problem, order: Vec<usize>, drones: Vec<Vec<usize>>) -> PyResult<Solution> {
    Solution::from_lists(p, order, &drones).map_err(|e| PyValueError::new_err(e.0))
}

/// Raises ValueError naming the mission if the solution is invalid.
#[pyfunction]
fn check_solution(problem: &PyProblem, order: Vec<usize>, drones: Vec<Vec<usize>>) -> PyResult<()> {
    to_solution(&problem.inner, order, drones).map(|_| ())
}

/// `(J_dist, J_time)` of a solution, checked (see `uvrp.evaluation.objective`).
#[pyfunction]
fn evaluate_objective(py: Python<'_>, problem: &PyProblem, order: Vec<usize>, drones: Vec<Vec<usize>>) -> PyResult<(f64, f64)> {
    let p = &problem.inner;
    let s = to_solution(p, order, drones)?;
    let cost = py.detach(|| Evaluator::new(p).cost(p, &s.order, &s.groups));
    Ok((cost.distance, cost.time))
}

/// Detailed evaluation as a dict of plain lists (see `uvrp.evaluation`).
#[pyfunction]
fn evaluate_solution<'py>(
    py: Python<'py>,
    problem: &PyProblem,
    order: Vec<usize>,
    drones: Vec<Vec<usize>>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &problem.inner;
    let s = to_solution(p, order, drones)?;
    let e = evaluate(p, &s);
    let d = PyDict::new(py);
    d.set_item("distance", e.cost.distance)?;
    d.set_item("time", e.cost.time)?;
    d.set_item("drone_distance", e.drone_distance)?;
    d.set_item("drone_waiting", e.drone_waiting)?;
    d.set_item("drone_finish", e.drone_finish)?;
    d.set_item("drone_missions", e.drone_missions)?;
    d.set_item("mission_start", e.mission_start)?;
    d.set_item("mission_end", e.mission_end)?;
    let o = p.offsets();
    let arrivals: Vec<Vec<f64>> = (0..p.num_missions()).map(|i| e.arrival[o[i]..o[i + 1]].to_vec()).collect();
    d.set_item("arrival", arrivals)?;
    Ok(d)
}

/// Evaluates one solution `repeats` times without the GIL and returns the seconds taken
/// (for benchmarks: measures the engine, not the binding).
#[pyfunction]
fn time_evaluations(py: Python<'_>, problem: &PyProblem, order: Vec<usize>, drones: Vec<Vec<usize>>, repeats: u64) -> PyResult<f64> {
    let p = &problem.inner;
    let s = to_solution(p, order, drones)?;
    Ok(py.detach(|| {
        let mut ev = Evaluator::new(p);
        let start = std::time::Instant::now();
        let mut sink = 0.0;
        for _ in 0..repeats {
            let c = ev.cost(p, std::hint::black_box(&s.order), std::hint::black_box(&s.groups));
            sink += c.time;
        }
        std::hint::black_box(sink);
        start.elapsed().as_secs_f64()
    }))
}

fn set_from<T: for<'a, 'py> FromPyObject<'a, 'py>>(d: &Bound<'_, PyDict>, key: &str, slot: &mut T) -> PyResult<()> {
    if let Some(v) = d.get_item(key)? {
        *slot = v.extract().map_err(|_| PyValueError::new_err(format!("{key}: has the wrong type")))?;
        d.del_item(key)?;
    }
    Ok(())
}

/// Each solver's parameters, listed once: `$parse` reads them from a dict (removing the keys it
/// knows, so that leftovers can be reported), `$defaults` writes the defaults into one.
macro_rules! solver_params {
    ($ty:ty, $parse:ident, $defaults:ident, [$($field:ident),* $(,)?]) => {
        fn $parse(d: &Bound<'_, PyDict>) -> PyResult<$ty> {
            let mut p = <$ty>::default();
            $(set_from(d, stringify!($field), &mut p.$field)?;)*
            Ok(p)
        }
        fn $defaults(d: &Bound<'_, PyDict>) -> PyResult<()> {
            let p = <$ty>::default();
            $(d.set_item(stringify!($field), p.$field)?;)*
            Ok(())
        }
    };
}

solver_params!(RandomParams, random_params, random_defaults, [population]);
solver_params!(SagaParams, saga_fields, saga_defaults, [
    ga_iterations, sa_iterations, alternations, population, children_per_pair, selection_ratio,
    mutation_rate, reinsertion_ratio, cooling, start_temperature, sa_elite,
]);
solver_params!(LnsParams, lns_fields, lns_defaults, [
    iterations, chains, threads, sync_every, start_temperature, end_temperature, ruin_size,
    ruin_candidates, ruin_rate, regroup_window, string_length, predecessors, strings, critical,
]);

fn random_checked(d: &Bound<'_, PyDict>) -> PyResult<RandomParams> {
    let p = random_params(d)?;
    p.validate().map_err(PyValueError::new_err)?;
    Ok(p)
}

fn saga_params(d: &Bound<'_, PyDict>) -> PyResult<SagaParams> {
    let p = saga_fields(d)?;
    p.validate().map_err(PyValueError::new_err)?;
    Ok(p)
}

fn lns_params(d: &Bound<'_, PyDict>) -> PyResult<LnsParams> {
    let p = lns_fields(d)?;
    p.validate().map_err(PyValueError::new_err)?;
    Ok(p)
}

/// Lower bounds `(J_dist, J_time)` valid for every plan of `problem` (see the engine's `bounds`),
/// improved for at most `time_limit_s` seconds (default: a fixed, deterministic work budget).
/// `proceed()`, if given, is called about every 0.1 s; returning False (or a Ctrl-C without a
/// Python handler, which is then re-raised) stops the work with the bound so far.
#[pyfunction]
#[pyo3(signature = (problem, time_limit_s=None, proceed=None))]
fn lower_bounds(py: Python<'_>, problem: &PyProblem, time_limit_s: Option<f64>, proceed: Option<Py<PyAny>>) -> PyResult<(f64, f64)> {
    let deadline = match time_limit_s {
        None => None,
        Some(t) => Some(std::time::Instant::now() + duration("time_limit_s", t)?),
    };
    let mut raised: Option<PyErr> = None;
    let b = py.detach(|| {
        let mut ask = || {
            Python::attach(|py| {
                if let Err(e) = py.check_signals() {
                    raised = Some(e);
                    return false;
                }
                let Some(f) = proceed.as_ref() else { return true };
                match f.call0(py) {
                    Ok(r) => !matches!(r.bind(py).extract::<bool>(), Ok(false)),
                    Err(e) => {
                        raised = Some(e);
                        false
                    }
                }
            })
        };
        uvrp_engine::lower_bounds_with(&problem.inner, &mut Budget::new(deadline).asking(&mut ask))
    });
    if let Some(e) = raised {
        return Err(e);
    }
    Ok((b.distance, b.time))
}

/// Seconds as a `Duration`, refusing what it cannot hold (negative, NaN, over ~5e11 years).
fn duration(name: &str, seconds: f64) -> PyResult<Duration> {
    Duration::try_from_secs_f64(seconds)
        .map_err(|_| PyValueError::new_err(format!("{name}: must be a non-negative number of seconds that a clock can count, got {}", uvrp_engine::problem::shown(seconds))))
}

/// Default parameters of a solver, as a dict.
#[pyfunction]
fn default_params<'py>(py: Python<'py>, solver: &str) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match solver {
        "random" => random_defaults(&d)?,
        "saga" => saga_defaults(&d)?,
        "lns" => lns_defaults(&d)?,
        other => return Err(PyKeyError::new_err(format!("unknown solver '{other}'"))),
    }
    Ok(d)
}

enum Params {
    Random(RandomParams),
    Saga(SagaParams),
    Lns(LnsParams),
}

/// Runs a solver without the GIL. `callback(iteration, planned, elapsed_s, best_cost)` is called
/// about every 0.1 s; returning False stops the run. Ctrl-C also stops it (and is re-raised).
#[pyfunction]
#[pyo3(signature = (problem, solver, mu, seed, params=None, time_limit=None, max_iterations=None, callback=None))]
#[allow(clippy::too_many_arguments)]
fn solve<'py>(
    py: Python<'py>,
    problem: &PyProblem,
    solver: &str,
    mu: f64,
    seed: u64,
    params: Option<&Bound<'py, PyDict>>,
    time_limit: Option<f64>,
    max_iterations: Option<u64>,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    if !(0.0..=1.0).contains(&mu) {
        return Err(PyValueError::new_err(format!("mu: must be in [0, 1], got {}", uvrp_engine::problem::shown(mu))));
    }
    let given = match params {
        Some(d) => d.copy()?,
        None => PyDict::new(py),
    };
    let parsed = match solver {
        "random" => Params::Random(random_checked(&given)?),
        "saga" => Params::Saga(saga_params(&given)?),
        "lns" => Params::Lns(lns_params(&given)?),
        other => return Err(PyKeyError::new_err(format!("unknown solver '{other}'"))),
    };
    if let Some((k, _)) = given.iter().next() {
        return Err(PyValueError::new_err(format!("unknown parameter '{k}'")));
    }
    match &parsed {
        Params::Saga(sp) => sp.check_memory(&problem.inner).map_err(PyValueError::new_err)?,
        Params::Lns(lp) => lp.check_memory(&problem.inner).map_err(PyValueError::new_err)?,
        Params::Random(_) => {}
    }
    let time_limit = time_limit.map(|t| duration("time_limit", t)).transpose()?;
    let limits = Limits { time_limit, max_iterations };
    let p = &problem.inner;
    let mut raised: Option<PyErr> = None;
    let out: SolveOutput = py.detach(|| {
        let mut observe = |pr: &Progress| -> bool {
            Python::attach(|py| {
                if let Err(e) = py.check_signals() {
                    raised = Some(e);
                    return false;
                }
                let Some(cb) = callback.as_ref() else { return true };
                match cb.call1(py, (pr.iteration, pr.planned, pr.elapsed, pr.best_cost)) {
                    Ok(r) => !matches!(r.bind(py).extract::<bool>(), Ok(false)),
                    Err(e) => {
                        raised = Some(e);
                        false
                    }
                }
            })
        };
        match &parsed {
            Params::Random(rp) => uvrp_engine::solvers::random::solve(p, rp, mu, seed, limits, Some(&mut observe)),
            Params::Saga(sp) => uvrp_engine::solvers::saga::solve(p, sp, mu, seed, limits, Some(&mut observe)),
            Params::Lns(lp) => uvrp_engine::solvers::lns::solve(p, lp, mu, seed, limits, Some(&mut observe)),
        }
    });
    if let Some(e) = raised {
        return Err(e);
    }
    let d = PyDict::new(py);
    d.set_item("order", out.solution.order.clone())?;
    d.set_item("drones", out.solution.to_lists(p))?;
    d.set_item("distance", out.cost.distance)?;
    d.set_item("time", out.cost.time)?;
    d.set_item("iterations", out.iterations)?;
    d.set_item("elapsed", out.elapsed)?;
    d.set_item("history", out.history)?;
    d.set_item("stopped_early", out.stopped_early)?;
    Ok(d)
}

#[pymodule]
fn _engine(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyProblem>()?;
    m.add_function(wrap_pyfunction!(check_solution, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_solution, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_objective, m)?)?;
    m.add_function(wrap_pyfunction!(time_evaluations, m)?)?;
    m.add_function(wrap_pyfunction!(default_params, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(lower_bounds, m)?)?;
    Ok(())
}
