//! Solvers share limits, progress reporting and the output type defined here.

pub mod lns;
mod plan;
pub mod random;
pub mod saga;
pub(crate) mod sampling;

use crate::evaluate::Cost;
use crate::solution::Solution;
use std::time::{Duration, Instant};

/// When to stop: whichever limit is reached first. Neither set means "run to completion".
#[derive(Debug, Clone, Copy, Default)]
pub struct Limits {
    pub time_limit: Option<Duration>,
    pub max_iterations: Option<u64>,
}

/// What a solver reports to its observer.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub iteration: u64,
    /// The iterations this run does unless its time limit or the observer ends it first: the
    /// iteration limit, or without one the solver's own budget (`None` when only a time limit
    /// ends an `lns` run).
    pub planned: Option<u64>,
    pub elapsed: f64,
    pub best_cost: f64,
}

/// Called with progress about every 0.1 s; returning `false` stops the solver (it then returns
/// the best solution found so far).
pub type Observer<'a> = dyn FnMut(&Progress) -> bool + 'a;

/// A parameter check: `value` in `lo..=hi`, or a message naming `name`.
pub(crate) fn within(name: &str, value: usize, lo: usize, hi: usize) -> Result<(), String> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!("{name}: must be an integer in [{lo}, {hi}], got {value}"))
    }
}

pub(crate) const REPORT_INTERVAL: Duration = Duration::from_millis(100);

/// The best solution a solver found and how it got there.
#[derive(Debug, Clone)]
pub struct SolveOutput {
    pub solution: Solution,
    pub cost: Cost,
    pub iterations: u64,
    pub elapsed: f64,
    /// `(iteration, elapsed s, J)` each time the best improved. (For `lns` the iteration is the
    /// run's count at that point estimated as epoch start + chain's own count x chains.)
    pub history: Vec<(u64, f64, f64)>,
    /// True if a limit or the observer ended the run early.
    pub stopped_early: bool,
}

/// Counts iterations, enforces limits, keeps the incumbent and talks to the observer.
pub(crate) struct Run<'o, 'a> {
    limits: Limits,
    planned: Option<u64>,
    observer: Option<&'o mut Observer<'a>>,
    start: Instant,
    last_report: Instant,
    iterations: u64,
    stopped: bool,
    mu: f64,
    best: Option<(Solution, Cost, f64)>,
    history: Vec<(u64, f64, f64)>,
}

impl<'o, 'a> Run<'o, 'a> {
    pub fn new(mu: f64, limits: Limits, planned: Option<u64>, observer: Option<&'o mut Observer<'a>>) -> Self {
        let now = Instant::now();
        Run {
            limits,
            planned,
            observer,
            start: now,
            last_report: now,
            iterations: 0,
            stopped: false,
            mu,
            best: None,
            history: Vec::new(),
        }
    }

    pub fn best_cost(&self) -> f64 {
        self.best.as_ref().map_or(f64::INFINITY, |b| b.2)
    }

    /// Offers a candidate; keeps it if it beats the incumbent. `make` builds it only then.
    pub fn offer(&mut self, cost: Cost, make: impl FnOnce() -> Solution) {
        let j = cost.scalar(self.mu);
        if j < self.best_cost() {
            self.best = Some((make(), cost, j));
            self.history.push((self.iterations, self.start.elapsed().as_secs_f64(), j));
        }
    }

    /// The time limit has passed (checked inside long iterations; `tick` checks it too).
    pub fn out_of_time(&self) -> bool {
        self.limits.time_limit.is_some_and(|t| self.start.elapsed() >= t)
    }

    /// Counts one iteration; returns false once the run must stop.
    pub fn tick(&mut self) -> bool {
        if self.stopped {
            return false;
        }
        self.iterations += 1;
        if self.limits.max_iterations.is_some_and(|n| self.iterations >= n) {
            self.stopped = true;
        }
        // Reading the clock costs ~20 ns; solvers tick per population sweep, not per evaluation.
        let now = Instant::now();
        if self.limits.time_limit.is_some_and(|t| now - self.start >= t) {
            self.stopped = true;
        }
        if now - self.last_report >= REPORT_INTERVAL {
            self.last_report = now;
            self.report();
        }
        !self.stopped
    }

    fn report(&mut self) {
        let p = Progress {
            iteration: self.iterations,
            planned: self.planned.map(|p| self.limits.max_iterations.map_or(p, |n| n.min(p))),
            elapsed: self.start.elapsed().as_secs_f64(),
            best_cost: self.best_cost(),
        };
        if let Some(obs) = self.observer.as_mut() {
            if !obs(&p) {
                self.stopped = true;
            }
        }
    }

    pub fn finish(mut self) -> SolveOutput {
        let early = self.stopped && self.planned.is_none_or(|p| self.iterations < p);
        self.report();
        let (solution, cost, _) = self.best.take().expect("a solver always evaluates at least one solution");
        SolveOutput {
            solution,
            cost,
            iterations: self.iterations,
            elapsed: self.start.elapsed().as_secs_f64(),
            history: self.history,
            stopped_early: early,
        }
    }
}
