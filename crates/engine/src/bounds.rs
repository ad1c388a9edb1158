//! Lower bounds on `J_dist`, `J_time` and `J` that hold for every plan of an instance, so any
//! plan's gap to the optimum is bounded by its gap to them.
//!
//! - `J_dist` = the loaded legs (the same in every plan) + the empty legs. Every drone's route
//!   is depot -> slot -> ... -> slot -> depot, so the empty legs form an assignment of "leg
//!   starts" (depots, and every slot's delivery) to "leg ends" (every slot's pickup, and the
//!   depots); the cheapest such assignment (Hungarian algorithm, with a slot never feeding its
//!   own mission and a depot only closing on itself) bounds them from below. Above
//!   [`MAX_ASSIGNMENT`] rows the cheaper bound `max(sum of cheapest legs in, sum of cheapest
//!   legs out)` is used instead.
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

use crate::problem::{distance, Problem};

/// Largest assignment (rows = drones + group slots) solved exactly; O(rows^3).
pub const MAX_ASSIGNMENT: usize = 1500;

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

pub fn lower_bounds(p: &Problem) -> Bounds {
    let (n, m) = (p.num_drones(), p.num_missions());
    if m == 0 {
        return Bounds { distance: 0.0, time: 0.0 };
    }
    let empty = if n + p.group_slots() <= MAX_ASSIGNMENT { assignment_empty_legs(p) } else { cheapest_empty_legs(p) };
    let distance_lb = p.total_loaded() + empty;
    let v = p.speed();
    let service = p.service_time();
    let x = p.pickups();
    let y = p.deliveries();
    let depots = p.depots();
    // A group of c_i distinct drones starts no earlier than the c_i-th nearest depot's flight
    // to the pickup, and is home no earlier than the c_i-th nearest depot's flight back.
    let kth_nearest = |from: [f64; 2], c: usize| {
        let mut d: Vec<f64> = depots.iter().map(|&k| distance(k, from)).collect();
        d.sort_by(f64::total_cmp);
        d[c - 1] / v
    };
    let earliest: Vec<f64> = (0..m).map(|i| kth_nearest(x[i], p.required(i))).collect();
    let home: Vec<f64> = (0..m).map(|i| kth_nearest(y[i], p.required(i))).collect();
    let busy = |i: usize| service + p.carry_time(i);
    let single = (0..m).map(|i| earliest[i] + busy(i) + home[i]).fold(0.0, f64::max);
    let work = (distance_lb / v + service * p.group_slots() as f64) / n as f64;

    let heavy: Vec<usize> = (0..m).filter(|&i| 2 * p.required(i) > n).collect();
    let mut chain = 0.0;
    let mut packing = 0.0;
    if !heavy.is_empty() {
        for &i in &heavy {
            let from_heavy = heavy.iter().filter(|&&j| j != i).map(|&j| distance(y[j], x[i]) / v).fold(f64::INFINITY, f64::min);
            chain += busy(i) + earliest[i].min(from_heavy);
        }
        chain += heavy.iter().map(|&i| home[i]).fold(f64::INFINITY, f64::min);
        let first = (0..m).map(|i| earliest[i]).fold(f64::INFINITY, f64::min);
        let last = home.iter().copied().fold(f64::INFINITY, f64::min);
        let halves: f64 = (0..m).filter(|&i| 2 * p.required(i) == n).map(|i| busy(i) / 2.0).sum();
        packing = first + heavy.iter().map(|&i| busy(i)).sum::<f64>() + halves + last;
    }
    Bounds { distance: distance_lb, time: single.max(work).max(chain).max(packing) }
}

/// Cheapest assignment of leg starts to leg ends (see the module docs).
fn assignment_empty_legs(p: &Problem) -> f64 {
    let (n, m) = (p.num_drones(), p.num_missions());
    let slots: Vec<usize> = (0..m).flat_map(|i| std::iter::repeat_n(i, p.required(i))).collect();
    let size = n + slots.len();
    // Larger than any real route, smaller than overflow: a forbidden pairing.
    let forbidden = 1e3 * (1.0 + p.total_loaded() + size as f64 * diameter(p));
    let (x, y, depots) = (p.pickups(), p.deliveries(), p.depots());
    let cost = |row: usize, col: usize| -> f64 {
        match (row < n, col < slots.len()) {
            (true, true) => distance(depots[row], x[slots[col]]),
            (true, false) => {
                if row == col - slots.len() {
                    0.0
                } else {
                    forbidden
                }
            }
            (false, true) => {
                let (from, to) = (slots[row - n], slots[col]);
                if from == to {
                    forbidden
                } else {
                    distance(y[from], x[to])
                }
            }
            (false, false) => distance(y[slots[row - n]], depots[col - slots.len()]),
        }
    };
    let table: Vec<f64> = (0..size * size).map(|e| cost(e / size, e % size)).collect();
    hungarian(size, |r, c| table[r * size + c])
}

/// Every slot is entered by one empty leg and left by one: both sums bound the empty metres.
fn cheapest_empty_legs(p: &Problem) -> f64 {
    let m = p.num_missions();
    let (x, y, depots) = (p.pickups(), p.deliveries(), p.depots());
    let (mut into, mut out) = (0.0, 0.0);
    for i in 0..m {
        let c = p.required(i) as f64;
        let from_depot = depots.iter().map(|&k| distance(k, x[i])).fold(f64::INFINITY, f64::min);
        let from_mission = (0..m).filter(|&j| j != i).map(|j| distance(y[j], x[i])).fold(f64::INFINITY, f64::min);
        into += c * from_depot.min(from_mission);
        let to_depot = depots.iter().map(|&k| distance(y[i], k)).fold(f64::INFINITY, f64::min);
        let to_mission = (0..m).filter(|&j| j != i).map(|j| distance(y[i], x[j])).fold(f64::INFINITY, f64::min);
        out += c * to_depot.min(to_mission);
    }
    into.max(out)
}

fn diameter(p: &Problem) -> f64 {
    let pts = p.depots().iter().chain(p.pickups()).chain(p.deliveries());
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for q in pts {
        for a in 0..2 {
            lo[a] = lo[a].min(q[a]);
            hi[a] = hi[a].max(q[a]);
        }
    }
    distance(lo, hi)
}

/// Minimum-cost perfect matching of a dense `size x size` matrix (the O(size^3) potentials
/// method, rows added one at a time with Dijkstra-like column scans).
fn hungarian(size: usize, cost: impl Fn(usize, usize) -> f64) -> f64 {
    let inf = f64::INFINITY;
    // 1-based with a virtual column 0, as in the classic formulation.
    let mut u = vec![0.0; size + 1];
    let mut v = vec![0.0; size + 1];
    let mut matched_row = vec![0usize; size + 1]; // matched_row[col] = row
    let mut way = vec![0usize; size + 1];
    let mut minv = vec![inf; size + 1];
    let mut used = vec![false; size + 1];
    for row in 1..=size {
        matched_row[0] = row;
        let mut col0 = 0;
        minv.fill(inf);
        used.fill(false);
        loop {
            used[col0] = true;
            let r = matched_row[col0];
            let (mut delta, mut next) = (inf, 0);
            for col in 1..=size {
                if !used[col] {
                    let reduced = cost(r - 1, col - 1) - u[r] - v[col];
                    if reduced < minv[col] {
                        minv[col] = reduced;
                        way[col] = col0;
                    }
                    if minv[col] < delta {
                        delta = minv[col];
                        next = col;
                    }
                }
            }
            for col in 0..=size {
                if used[col] {
                    u[matched_row[col]] += delta;
                    v[col] -= delta;
                } else {
                    minv[col] -= delta;
                }
            }
            col0 = next;
            if matched_row[col0] == 0 {
                break;
            }
        }
        loop {
            let prev = way[col0];
            matched_row[col0] = matched_row[prev];
            col0 = prev;
            if col0 == 0 {
                break;
            }
        }
    }
    (1..=size).map(|col| cost(matched_row[col] - 1, col - 1)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hungarian_finds_the_cheapest_matching() {
        let c = [[4.0, 1.0, 3.0], [2.0, 0.0, 5.0], [3.0, 2.0, 2.0]];
        // Brute force over the 6 permutations.
        let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
        let best = perms.iter().map(|p| (0..3).map(|r| c[r][p[r]]).sum::<f64>()).fold(f64::INFINITY, f64::min);
        assert_eq!(hungarian(3, |r, k| c[r][k]), best);
        assert_eq!(best, 5.0);
    }

    /// One drone, one mission 1 m from its depot and 2 m long, back 3 m... all on a line.
    #[test]
    fn one_drone_bounds_are_tight() {
        let p = Problem::new(vec![[0.0, 0.0]], vec![[1.0, 0.0]], vec![[3.0, 0.0]], vec![1.0], 1.0, 0.5, 1.0, 0.0).unwrap();
        let b = lower_bounds(&p);
        assert_eq!(b.distance, 1.0 + 2.0 + 3.0);
        assert_eq!(b.time, 6.0 / 0.5 + 1.0);
    }
}
