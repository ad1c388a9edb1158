//! RA, the paper's random-assignment baseline: one random mission order and a population of
//! random drone assignments; the best by `J` wins.

use super::sampling::{random_order, seeded, GroupSampler};
use super::{Limits, Observer, Run, SolveOutput};
use crate::evaluate::Evaluator;
use crate::problem::Problem;
use crate::solution::Solution;

#[derive(Debug, Clone, PartialEq)]
pub struct RandomParams {
    /// Random assignments drawn for the one random order (the paper's population, 50).
    pub population: usize,
}

impl RandomParams {
    pub fn validate(&self) -> Result<(), String> {
        super::within("population", self.population, 1, usize::MAX)
    }
}

impl Default for RandomParams {
    fn default() -> Self {
        RandomParams { population: 50 }
    }
}

/// One iteration is one assignment drawn and evaluated.
pub fn solve(
    problem: &Problem,
    params: &RandomParams,
    mu: f64,
    seed: u64,
    limits: Limits,
    observer: Option<&mut Observer<'_>>,
) -> SolveOutput {
    let mut rng = seeded(seed);
    let mut sampler = GroupSampler::new(problem.num_drones());
    let mut ev = Evaluator::new(problem);
    let order = random_order(problem.num_missions(), &mut rng);
    let mut run = Run::new(mu, limits, Some(params.population.max(1) as u64), observer);
    for _ in 0..params.population.max(1) {
        let groups = sampler.assignment(problem, &mut rng);
        let cost = ev.cost(problem, &order, &groups);
        run.offer(cost, || Solution { order: order.clone(), groups });
        if !run.tick() {
            break;
        }
    }
    run.finish()
}
