//! SAGA, the paper's Algorithm 1: alternate a genetic algorithm over the drone assignments
//! (with the mission order fixed) and simulated annealing over the order (with the population
//! fixed).
//!
//! Where the paper is vague we take the plain reading, and say so here:
//! - GA fitness for roulette-wheel selection is `1 / J` (the paper minimises `J`).
//! - Each generation selects `round(selection_ratio * population)` parents (rounded down to an
//!   even number, at least 2) with replacement; consecutive pairs each breed
//!   `children_per_pair` ("individuals per parents") children by uniform crossover by mission
//!   row; each row of a child is then replaced by `c_i` random drones with probability
//!   `mutation_rate`.
//! - Elitist reinsertion: the best `round(reinsertion_ratio * population)` children replace the
//!   worst members, so the best `(1 - ratio)` of the population always survives.
//! - SA: one move per step, drawn uniformly from swap / reverse / insertion / insert-slice;
//!   "reverse" reverses a slice whose ends are `m / 2` apart. A candidate order is scored by the
//!   mean `J` of the `sa_elite` (3) best assignments of the population under it; Metropolis
//!   acceptance; the temperature starts at `start_temperature` in every alternation and is
//!   multiplied by `cooling` after every step. Each SA phase hands the best order it saw to
//!   the next GA phase.
//! - Missions keep their drones when the order changes, since `Psi` is indexed by mission (the
//!   paper applies every order move to the genomes for the same reason).
//! - The result is the best `(order, assignment)` evaluated during the whole run (the paper's
//!   final population always contains it unless SA moved away from it; returning the
//!   incumbent is never worse and is what a stopped run must do anyway).
//!
//! One iteration is one GA generation or one SA step; the paper's parameters give
//! `3 * (200 + 500) = 2100` iterations.

use super::sampling::{random_order, seeded, GroupSampler};
use super::{within, Limits, Observer, Run, SolveOutput};
use crate::evaluate::{Cost, Evaluator};
use crate::problem::{shown, Problem};
use crate::solution::Solution;
use rand::Rng;

/// Memory the population and one generation's children may take.
pub const MAX_POPULATION_BYTES: u128 = 400_000_000;

#[derive(Debug, Clone, PartialEq)]
pub struct SagaParams {
    pub ga_iterations: usize,
    pub sa_iterations: usize,
    pub alternations: usize,
    pub population: usize,
    pub children_per_pair: usize,
    pub selection_ratio: f64,
    pub mutation_rate: f64,
    pub reinsertion_ratio: f64,
    pub cooling: f64,
    pub start_temperature: f64,
    /// How many of the best assignments score an order in SA (the paper's "three").
    pub sa_elite: usize,
}

impl Default for SagaParams {
    /// The paper's parameter table.
    fn default() -> Self {
        SagaParams {
            ga_iterations: 200,
            sa_iterations: 500,
            alternations: 3,
            population: 50,
            children_per_pair: 3,
            selection_ratio: 0.8,
            mutation_rate: 0.05,
            reinsertion_ratio: 0.7,
            cooling: 0.97,
            start_temperature: 15000.0,
            sa_elite: 3,
        }
    }
}

impl SagaParams {
    pub fn validate(&self) -> Result<(), String> {
        let ratio = |name: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name}: must be in [0, 1], got {}", shown(v)))
            }
        };
        ratio("selection_ratio", self.selection_ratio)?;
        ratio("mutation_rate", self.mutation_rate)?;
        ratio("reinsertion_ratio", self.reinsertion_ratio)?;
        if !(self.cooling > 0.0 && self.cooling < 1.0) {
            return Err(format!("cooling: must be in (0, 1), got {}", shown(self.cooling)));
        }
        if !(self.start_temperature > 0.0 && self.start_temperature.is_finite()) {
            return Err(format!("start_temperature: must be positive, got {}", shown(self.start_temperature)));
        }
        // Upper ends keep the population's memory (population x slots drones) and the iteration
        // count within what a machine and a u64 hold.
        within("population", self.population, 2, 10_000)?;
        within("children_per_pair", self.children_per_pair, 1, 100)?;
        if !(1..=self.population).contains(&self.sa_elite) {
            let default = SagaParams::default().sa_elite;
            let hint = if self.sa_elite == default && self.population < default {
                format!(" (the default {default}: a population of {} needs sa_elite set too)", self.population)
            } else {
                String::new()
            };
            return Err(format!("sa_elite: must be an integer in [1, population = {}], got {}{hint}", self.population, self.sa_elite));
        }
        for (name, v) in [("ga_iterations", self.ga_iterations), ("sa_iterations", self.sa_iterations), ("alternations", self.alternations)] {
            within(name, v, 0, 1_000_000_000)?;
        }
        Ok(())
    }

    /// Refuses a population whose genomes would not fit in `MAX_POPULATION_BYTES` on this
    /// problem (population plus one generation's children, `group_slots` drones each).
    pub fn check_memory(&self, p: &Problem) -> Result<(), String> {
        let pairs = (self.selection_ratio * self.population as f64).round() as usize / 2 + 1;
        let genomes = self.population as u128 + (pairs as u128) * (self.children_per_pair as u128);
        let bytes = genomes * (p.group_slots() as u128) * 4;
        if bytes > MAX_POPULATION_BYTES {
            return Err(format!(
                "population and children_per_pair: {} genomes of {} drones need {} MB, more than the {} MB allowed; use a smaller population",
                genomes,
                p.group_slots(),
                bytes / 1_000_000,
                MAX_POPULATION_BYTES / 1_000_000
            ));
        }
        Ok(())
    }

    pub fn planned_iterations(&self) -> u64 {
        // Each factor is at most 1e9 (see `validate`), so this cannot overflow.
        (self.alternations as u64).saturating_mul(self.ga_iterations as u64 + self.sa_iterations as u64)
    }
}

struct Saga<'p, R: Rng> {
    problem: &'p Problem,
    params: &'p SagaParams,
    mu: f64,
    rng: R,
    sampler: GroupSampler,
    ev: Evaluator,
}

impl<R: Rng> Saga<'_, R> {
    fn cost(&mut self, order: &[usize], groups: &[u32]) -> Cost {
        self.ev.cost(self.problem, order, groups)
    }

    /// `J` of every member under `order`; offers the best member to the run.
    fn score_population(&mut self, order: &[usize], pop: &[Vec<u32>], run: &mut Run) -> Vec<f64> {
        let mut js = Vec::with_capacity(pop.len());
        let mut best = (f64::INFINITY, Cost::default(), 0);
        for (j, g) in pop.iter().enumerate() {
            let c = self.cost(order, g);
            let v = c.scalar(self.mu);
            if v < best.0 {
                best = (v, c, j);
            }
            js.push(v);
        }
        run.offer(best.1, || Solution { order: order.to_vec(), groups: pop[best.2].clone() });
        js
    }

    fn elite_mean(&self, js: &[f64]) -> f64 {
        let mut s = js.to_vec();
        let k = self.params.sa_elite.min(s.len());
        s.sort_unstable_by(f64::total_cmp);
        s[..k].iter().sum::<f64>() / k as f64
    }

    fn roulette(&mut self, js: &[f64], count: usize) -> Vec<usize> {
        let mut cumulative = Vec::with_capacity(js.len());
        let mut total = 0.0;
        for &j in js {
            total += 1.0 / j.max(1e-12);
            cumulative.push(total);
        }
        (0..count)
            .map(|_| {
                let u = self.rng.random::<f64>() * total;
                cumulative.partition_point(|&c| c <= u).min(js.len() - 1)
            })
            .collect()
    }

    /// One generation: select, breed, mutate, reinsert. Returns false if the run must stop.
    fn generation(&mut self, order: &[usize], pop: &mut Vec<Vec<u32>>, js: &mut Vec<f64>, run: &mut Run) -> bool {
        let p = self.params;
        let size = pop.len();
        let selected = ((p.selection_ratio * size as f64).round() as usize / 2 * 2).max(2);
        let parents = self.roulette(js, selected);
        let offsets = self.problem.offsets().to_vec();
        let m = self.problem.num_missions();
        let mut children: Vec<(f64, Cost, Vec<u32>)> = Vec::with_capacity(selected / 2 * p.children_per_pair);
        for (j, pair) in parents.chunks_exact(2).enumerate() {
            // A large population makes one generation long: the time limit is kept inside it
            // (the generation ends with the children bred so far; `tick` then stops the run).
            if j > 0 && run.out_of_time() {
                break;
            }
            for _ in 0..p.children_per_pair {
                let mut child = pop[pair[0]].clone();
                for i in 0..m {
                    let rows = offsets[i]..offsets[i + 1];
                    if self.rng.random_bool(0.5) {
                        child[rows.clone()].copy_from_slice(&pop[pair[1]][rows.clone()]);
                    }
                    if self.rng.random::<f64>() < p.mutation_rate {
                        self.sampler.draw(&mut self.rng, &mut child[rows]);
                    }
                }
                let c = self.cost(order, &child);
                children.push((c.scalar(self.mu), c, child));
            }
        }
        children.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, c, g)) = children.first() {
            run.offer(*c, || Solution { order: order.to_vec(), groups: g.clone() });
        }
        let inserted = ((p.reinsertion_ratio * size as f64).round() as usize).min(children.len());
        let mut ranked: Vec<usize> = (0..size).collect();
        ranked.sort_by(|&a, &b| js[a].total_cmp(&js[b]));
        let mut next_pop = Vec::with_capacity(size);
        let mut next_js = Vec::with_capacity(size);
        for &j in &ranked[..size - inserted] {
            next_pop.push(std::mem::take(&mut pop[j]));
            next_js.push(js[j]);
        }
        for (j, _, g) in children.into_iter().take(inserted) {
            next_pop.push(g);
            next_js.push(j);
        }
        *pop = next_pop;
        *js = next_js;
        run.tick()
    }

    /// One of the paper's four order moves, drawn uniformly.
    fn perturb(&mut self, order: &mut Vec<usize>) {
        let m = order.len();
        match self.rng.random_range(0..4) {
            0 => {
                let (a, b) = self.two_distinct(m);
                order.swap(a, b);
            }
            1 => {
                let half = m / 2;
                let a = self.rng.random_range(0..m - half);
                order[a..=a + half].reverse();
            }
            2 => {
                let (a, b) = self.two_distinct(m);
                let x = order.remove(a);
                order.insert(b, x);
            }
            _ => {
                let a = self.rng.random_range(0..m);
                let b = self.rng.random_range(a + 1..=m);
                let slice: Vec<usize> = order.drain(a..b).collect();
                let at = self.rng.random_range(0..=order.len());
                order.splice(at..at, slice);
            }
        }
    }

    fn two_distinct(&mut self, m: usize) -> (usize, usize) {
        let a = self.rng.random_range(0..m);
        let b = (a + self.rng.random_range(1..m)) % m;
        (a, b)
    }

    /// One SA phase; returns the best order it saw with its population scores, or `None` if
    /// the run was stopped.
    fn anneal(&mut self, order: Vec<usize>, pop: &[Vec<u32>], js: Vec<f64>, run: &mut Run) -> (Vec<usize>, Vec<f64>, bool) {
        let p = self.params;
        let mut temperature = p.start_temperature;
        let mut current_score = self.elite_mean(&js);
        let mut current = order;
        let mut best = (current_score, current.clone(), js);
        for _ in 0..p.sa_iterations {
            let mut candidate = current.clone();
            self.perturb(&mut candidate);
            let cand_js = self.score_population(&candidate, pop, run);
            let score = self.elite_mean(&cand_js);
            let delta = score - current_score;
            if delta <= 0.0 || self.rng.random::<f64>() < (-delta / temperature).exp() {
                current = candidate;
                current_score = score;
                if score < best.0 {
                    best = (score, current.clone(), cand_js);
                }
            }
            temperature *= p.cooling;
            if !run.tick() {
                return (best.1, best.2, false);
            }
        }
        (best.1, best.2, true)
    }
}

pub fn solve(
    problem: &Problem,
    params: &SagaParams,
    mu: f64,
    seed: u64,
    limits: Limits,
    observer: Option<&mut Observer<'_>>,
) -> SolveOutput {
    let mut saga = Saga {
        problem,
        params,
        mu,
        rng: seeded(seed),
        sampler: GroupSampler::new(problem.num_drones()),
        ev: Evaluator::new(problem),
    };
    let mut run = Run::new(mu, limits, Some(params.planned_iterations()), observer);
    let mut order = random_order(problem.num_missions(), &mut saga.rng);
    let mut pop: Vec<Vec<u32>> =
        (0..params.population).map(|_| saga.sampler.assignment(problem, &mut saga.rng)).collect();
    let mut js = saga.score_population(&order, &pop, &mut run);
    'alternations: for _ in 0..params.alternations {
        for _ in 0..params.ga_iterations {
            if !saga.generation(&order, &mut pop, &mut js, &mut run) {
                break 'alternations;
            }
        }
        if problem.num_missions() < 2 {
            continue;
        }
        let (next, next_js, go_on) = saga.anneal(order, &pop, js, &mut run);
        order = next;
        js = next_js;
        if !go_on {
            break;
        }
    }
    run.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solution::check;

    fn line_problem(m: usize) -> Problem {
        let n = 4;
        Problem::new(
            (0..n).map(|k| [k as f64, 0.0]).collect(),
            (0..m).map(|i| [(i % 4) as f64, 1.0 + i as f64 * 0.1]).collect(),
            (0..m).map(|i| [((i + 1) % 4) as f64, 2.0]).collect(),
            (0..m).map(|i| (1 + i % 3) as f64).collect(),
            1.0,
            0.5,
            0.0,
            0.0,
        )
        .unwrap()
    }

    #[test]
    fn is_seeded_and_valid_and_beats_random() {
        let p = line_problem(20);
        let params = SagaParams { ga_iterations: 30, sa_iterations: 60, ..Default::default() };
        let a = solve(&p, &params, 0.2, 7, Limits::default(), None);
        let b = solve(&p, &params, 0.2, 7, Limits::default(), None);
        assert_eq!(a.solution, b.solution);
        check(&p, &a.solution).unwrap();
        assert_eq!(a.iterations, params.planned_iterations());
        let ra = super::super::random::solve(&p, &Default::default(), 0.2, 7, Limits::default(), None);
        assert!(a.cost.scalar(0.2) < ra.cost.scalar(0.2));
        // The reported cost is the cost of the returned solution.
        let again = Evaluator::new(&p).cost(&p, &a.solution.order, &a.solution.groups);
        assert_eq!(again, a.cost);
    }

    #[test]
    fn honours_an_iteration_limit_and_the_observer() {
        let p = line_problem(10);
        let limits = Limits { max_iterations: Some(17), time_limit: None };
        let out = solve(&p, &SagaParams::default(), 0.2, 1, limits, None);
        assert_eq!(out.iterations, 17);
        assert!(out.stopped_early);
        let mut calls = 0;
        let mut stop_now = |_: &super::super::Progress| {
            calls += 1;
            false
        };
        let out = solve(&p, &SagaParams::default(), 0.2, 1, Limits::default(), Some(&mut stop_now));
        check(&p, &out.solution).unwrap();
        assert!(calls >= 1);
    }

    #[test]
    fn order_moves_keep_a_permutation() {
        let p = line_problem(9);
        let params = SagaParams::default();
        let mut saga = Saga {
            problem: &p,
            params: &params,
            mu: 0.2,
            rng: seeded(3),
            sampler: GroupSampler::new(4),
            ev: Evaluator::new(&p),
        };
        let mut order: Vec<usize> = (0..9).collect();
        for _ in 0..1000 {
            saga.perturb(&mut order);
            let mut sorted = order.clone();
            sorted.sort();
            assert_eq!(sorted, (0..9).collect::<Vec<_>>());
        }
    }
}
