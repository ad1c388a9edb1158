//! Lower bounds on `J_dist`, `J_time` and `J` that hold for every plan of an instance, so any
//! plan's gap to the optimum is bounded by its gap to them.
//!
//! - `J_dist` = the loaded legs (the same in every plan) + the empty legs. Every drone's route
//!   is depot -> slot -> ... -> slot -> depot, so the empty legs form an assignment of "leg
//!   starts" (depots, and every slot's delivery) to "leg ends" (every slot's pickup, and the
//!   depots), with a slot never feeding its own mission and a depot only closing on itself;
//!   [`crate::assignment`] bounds the cheapest such assignment from below within a budget.
//! - `J_time` is the largest of
//!   - one mission alone: its group's earliest possible start (the `c_i`-th nearest depot),
//!     the service and carry, and the flight home (the `c_i`-th nearest depot again);
//!   - the fleet's work: all flying (at least the `J_dist` bound) and service, over `n`;
//!   - missions that cannot overlap: two missions whose groups together need more than `n`
//!     drones share a drone, so the missions with `c_i > n / 2` run one after another, each
//!     preceded by at least the cheapest empty leg into it;
//!   - a packing bound: at any instant the missions in the air need at most `n` drones, so a
//!     mission with `c_i > n / 2` uses a whole "time slot" and one with `c_i = n / 2` half of
//!     one.
//! - `J >= mu * bound(J_dist) + (1 - mu) * bound(J_time)`.

use crate::assignment::{empty_legs_bound, Budget};
use crate::nearest::Sites;
use crate::problem::Problem;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub distance: f64,
    pub time: f64,
}

impl Bounds {
    pub fn scalar(&self, mu: f64) -> f64 {
        mu * self.distance + (1.0 - mu) * self.time
    }
}

/// The bounds, computed with the default (deterministic) work budget.
pub fn lower_bounds(p: &Problem) -> Bounds {
    lower_bounds_within(p, None)
}

/// The bounds, improved until `deadline` at the latest (or the default work budget): valid
/// whenever they stop, and the same for the same budget.
pub fn lower_bounds_within(p: &Problem, deadline: Option<Instant>) -> Bounds {
    lower_bounds_with(p, &mut Budget::new(deadline))
}

/// The bounds within any [`Budget`] (a deadline, an amount of work, a stop request).
pub fn lower_bounds_with(p: &Problem, budget: &mut Budget) -> Bounds {
    let (n, m) = (p.num_drones(), p.num_missions());
    if m == 0 {
        return Bounds { distance: 0.0, time: 0.0 };
    }
    // The parts linear in the instance come first: with a deadline, the assignment, which
    // could use any amount of time, gets what they leave.
    let v = p.speed();
    let service = p.service_time();
    let x = p.pickups();
    let y = p.deliveries();
    let depots = p.depots();
    // A group of c_i distinct drones starts no earlier than the c_i-th nearest depot's flight
    // to the pickup, and is home no earlier than the c_i-th nearest depot's flight back.
    // (On a tree of the depots: sorting all of them for every mission took two minutes at
    // n = 10,000, m = 200,000.)
    let depot_sites = Sites::new(depots);
    let kth_nearest = |from: [f64; 2], c: usize| depot_sites.kth_distance(from, c) / v;
    let earliest = each_in_time(m, budget, |i| kth_nearest(x[i], p.required(i)));
    let home = each_in_time(m, budget, |i| kth_nearest(y[i], p.required(i)));
    let busy = |i: usize| service + p.carry_time(i);
    let single = (0..m).map(|i| earliest[i] + busy(i) + home[i]).fold(0.0, f64::max);

    let heavy: Vec<usize> = (0..m).filter(|&i| 2 * p.required(i) > n).collect();
    let halves: Vec<usize> = (0..m).filter(|&i| 2 * p.required(i) == n).collect();
    let mut chain = 0.0;
    if !heavy.is_empty() {
        // The nearest other heavy delivery to each heavy pickup (all pairs took O(heavy^2)).
        let (heavy_x, heavy_y): (Vec<_>, Vec<_>) = heavy.iter().map(|&i| (x[i], y[i])).unzip();
        let mut legs_in = vec![0.0; heavy.len()];
        if heavy.len() <= IN_TIME_BLOCK || budget.in_time() {
            let heavy_sites = Sites::new(&heavy_y);
            let mut found = Vec::new();
            legs_in = each_in_time(heavy.len(), budget, |at| {
                heavy_sites.nearest_into(heavy_x[at], at, 1, &mut found);
                let from_heavy = found.first().map_or(f64::INFINITY, |&(d, _)| d / v);
                earliest[heavy[at]].min(from_heavy)
            });
        }
        chain = heavy.iter().zip(&legs_in).map(|(&i, leg)| busy(i) + leg).sum::<f64>();
        chain += heavy.iter().map(|&i| home[i]).fold(f64::INFINITY, f64::min);
    }
    let mut packing = 0.0;
    if !heavy.is_empty() || !halves.is_empty() {
        let first = (0..m).map(|i| earliest[i]).fold(f64::INFINITY, f64::min);
        let last = home.iter().copied().fold(f64::INFINITY, f64::min);
        let half: f64 = halves.iter().map(|&i| busy(i) / 2.0).sum();
        packing = first + heavy.iter().map(|&i| busy(i)).sum::<f64>() + half + last;
    }
    let (empty, _) = empty_legs_bound(p, budget);
    let distance_lb = p.total_loaded() + empty;
    let work = (distance_lb / v + service * p.group_slots() as f64) / n as f64;
    Bounds { distance: distance_lb, time: single.max(work).max(chain).max(packing) }
}

/// Items the linear parts compute between two looks at the budget, and always compute first
/// (microseconds: a small instance gets its whole bound even with no time or a stop request).
const IN_TIME_BLOCK: usize = 4096;

/// `f(i)` for every `i < count`, and 0 (below any flight's time) from wherever the deadline or
/// a stop request cut it short after the first block: a bound found in time is kept, the rest
/// stays valid.
fn each_in_time(count: usize, budget: &mut Budget, mut f: impl FnMut(usize) -> f64) -> Vec<f64> {
    let mut out = vec![0.0; count];
    for (block, slots) in out.chunks_mut(IN_TIME_BLOCK).enumerate() {
        if block > 0 && !budget.in_time() {
            break;
        }
        for (k, slot) in slots.iter_mut().enumerate() {
            *slot = f(block * IN_TIME_BLOCK + k);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One drone, one mission 1 m from its depot and 2 m long, back 3 m... all on a line.
    #[test]
    fn one_drone_bounds_are_tight() {
        let p = Problem::new(vec![[0.0, 0.0]], vec![[1.0, 0.0]], vec![[3.0, 0.0]], vec![1.0], 1.0, 0.5, 1.0, 0.0).unwrap();
        let b = lower_bounds(&p);
        assert_eq!(b.distance, 1.0 + 2.0 + 3.0);
        assert_eq!(b.time, 6.0 / 0.5 + 1.0);
    }

    /// Two drones at the origin, four one-drone missions 100 m away, 1 m long, at 1 m/s: at
    /// most two fly at once, so two seconds of carrying lie between the first arrival (100 s)
    /// and the earliest flight home (sqrt(100^2 + 1) s), with no mission needing more than
    /// half the fleet. (The optimum, each drone flying two, is 1 s more: its empty 1 m leg.)
    #[test]
    fn packing_counts_missions_of_half_the_fleet_without_heavier_ones() {
        let p = Problem::new(vec![[0.0, 0.0]; 2], vec![[100.0, 0.0]; 4], vec![[100.0, 1.0]; 4], vec![1.0; 4], 1.0, 1.0, 0.0, 0.0).unwrap();
        let b = lower_bounds(&p);
        let home = (100.0f64 * 100.0 + 1.0).sqrt();
        assert!((b.time - (100.0 + 2.0 + home)).abs() < 1e-9, "{}", b.time);
    }

    /// A deadline already past, or a stop at the first question, cuts every part short
    /// (the nearest depots, the heavy chain, the assignment) and still gives bounds no higher
    /// than the full ones; the one-drone instance makes every mission heavy.
    #[test]
    fn bounds_cut_short_stay_below_the_full_ones() {
        for (n, m, seed) in [(1, 300, 1), (1, 2 * IN_TIME_BLOCK, 4), (3, 200, 2), (20, 500, 3)] {
            let p = crate::solvers::sampling::instance(n, m, seed);
            // (At the large size, the assignment's work is spent at once: debug builds are slow.)
            let full = if m <= IN_TIME_BLOCK { lower_bounds(&p) } else { lower_bounds_with(&p, &mut Budget::with_work(1)) };
            let past = lower_bounds_within(&p, Some(Instant::now()));
            let mut no = || false;
            let stopped = lower_bounds_with(&p, &mut Budget::with_work(u64::MAX).asking(&mut no));
            for cut in [past, stopped] {
                assert!(cut.distance >= p.total_loaded() && cut.distance <= full.distance, "{n} {m}: {cut:?} {full:?}");
                assert!(cut.time > 0.0 && cut.time <= full.time, "{n} {m}: {cut:?} {full:?}");
            }
            if m <= IN_TIME_BLOCK {
                // A small instance's linear parts run in full even so: only the assignment,
                // as when its work is spent at once, is cut.
                let no_assignment = lower_bounds_with(&p, &mut Budget::with_work(1));
                assert_eq!(past, no_assignment);
                assert_eq!(stopped, no_assignment);
            } else if n == 1 {
                // The heavy chain was not followed to its end: it is what sets J_time here.
                assert!(stopped.time < full.time, "{stopped:?} {full:?}");
            }
        }
    }
}
