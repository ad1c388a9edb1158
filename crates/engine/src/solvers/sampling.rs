//! Random draws shared by the solvers.

use crate::problem::Problem;
use rand::Rng;

/// Draws `c`-subsets of `0..n` uniformly, without replacement, in O(c) per draw.
pub(crate) struct GroupSampler {
    perm: Vec<u32>,
}

impl GroupSampler {
    pub fn new(n: usize) -> Self {
        GroupSampler { perm: (0..n as u32).collect() }
    }

    /// Fills `out` with distinct drones. A partial Fisher-Yates shuffle of any permutation
    /// gives a uniform subset, so the scratch permutation never needs resetting.
    pub fn draw<R: Rng>(&mut self, rng: &mut R, out: &mut [u32]) {
        let n = self.perm.len();
        for (j, slot) in out.iter_mut().enumerate() {
            let r = rng.random_range(j..n);
            self.perm.swap(j, r);
            *slot = self.perm[j];
        }
    }

    /// A whole random assignment: every mission gets `c_i` random distinct drones.
    pub fn assignment<R: Rng>(&mut self, problem: &Problem, rng: &mut R) -> Vec<u32> {
        let mut groups = vec![0u32; problem.group_slots()];
        let o = problem.offsets();
        for i in 0..problem.num_missions() {
            self.draw(rng, &mut groups[o[i]..o[i + 1]]);
        }
        groups
    }
}

pub(crate) fn random_order<R: Rng>(m: usize, rng: &mut R) -> Vec<usize> {
    use rand::seq::SliceRandom;
    let mut order: Vec<usize> = (0..m).collect();
    order.shuffle(rng);
    order
}

pub(crate) fn seeded(seed: u64) -> rand_pcg::Pcg64Mcg {
    use rand::SeedableRng;
    rand_pcg::Pcg64Mcg::seed_from_u64(seed)
}

/// A random instance on the paper's workspace with service times (for tests).
#[cfg(test)]
pub(crate) fn instance(n: usize, m: usize, seed: u64) -> Problem {
    let mut rng = seeded(seed);
    let mut pt = || [rng.random_range(0.0..4.0), rng.random_range(0.0..4.0)];
    let depots = (0..n).map(|_| pt()).collect();
    let pickups = (0..m).map(|_| pt()).collect();
    let deliveries = (0..m).map(|_| pt()).collect();
    let mut rng = seeded(seed + 1);
    let weights = (0..m).map(|_| rng.random_range(1..=3.min(n)) as f64).collect();
    Problem::new(depots, pickups, deliveries, weights, 1.0, 0.5, 0.5, 0.25).unwrap()
}
