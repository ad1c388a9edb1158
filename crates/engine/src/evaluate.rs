//! Exact objective evaluation (SPEC section 2): the single source of truth for every value.
//!
//! One event walk serves both the hot path ([`Evaluator::cost`], allocation-free) and the
//! detailed report ([`evaluate`]); a [`Recorder`] decides what is kept, so both give
//! bit-identical objective values.

use crate::problem::Problem;
use crate::solution::Solution;

/// The two objectives of a plan: `J_dist` (m) and `J_time` (s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cost {
    pub distance: f64,
    pub time: f64,
}

impl Cost {
    /// `J = mu * J_dist + (1 - mu) * J_time`.
    #[inline]
    pub fn scalar(&self, mu: f64) -> f64 {
        mu * self.distance + (1.0 - mu) * self.time
    }
}

/// What a walk reports besides the cost; every method defaults to doing nothing.
pub trait Recorder {
    /// Drone `drone` (slot `slot` of the flat groups) flies `leg` metres empty and reaches the
    /// pickup of `mission` at `time`.
    #[inline]
    fn arrival(&mut self, _mission: usize, _slot: usize, _drone: usize, _leg: f64, _time: f64) {}
    /// Drone `drone` flies `leg` metres back to its depot.
    #[inline]
    fn home(&mut self, _drone: usize, _leg: f64) {}
    #[inline]
    fn mission(&mut self, _mission: usize, _start: f64, _end: f64) {}
}

pub(crate) struct Nothing;
impl Recorder for Nothing {}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct DroneState {
    pub node: usize,
    pub free: f64,
}

/// The state of the event walk between missions: where each drone is and when it is free,
/// the empty metres flown so far and the latest time any drone is busy until. Solvers that
/// evaluate incrementally snapshot and restore it; every walk goes through [`Walk::step`] and
/// [`Walk::finish`], so incremental and full evaluations are bit-identical.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Walk {
    pub drones: Vec<DroneState>,
    pub empty_legs: f64,
    pub latest: f64,
}

impl Walk {
    pub fn new(p: &Problem) -> Self {
        let mut w = Walk { drones: vec![DroneState::default(); p.num_drones()], empty_legs: 0.0, latest: 0.0 };
        w.reset(p);
        w
    }

    pub fn reset(&mut self, p: &Problem) {
        for (k, d) in self.drones.iter_mut().enumerate() {
            *d = DroneState { node: p.depot_node(k), free: 0.0 };
        }
        self.empty_legs = 0.0;
        self.latest = 0.0;
    }

    pub fn restore(&mut self, from: &Walk) {
        self.drones.copy_from_slice(&from.drones);
        self.empty_legs = from.empty_legs;
        self.latest = from.latest;
    }

    /// Flies mission `i` with `group` (its slots start at `lo`).
    #[inline(always)]
    pub fn step<R: Recorder>(&mut self, p: &Problem, i: usize, lo: usize, group: &[u32], rec: &mut R) {
        let mut start = 0.0f64;
        for (slot, &k) in (lo..).zip(group) {
            let d = &mut self.drones[k as usize];
            let [leg, leg_time] = p.approach(d.node, i);
            let arrive = d.free + leg_time;
            self.empty_legs += leg;
            rec.arrival(i, slot, k as usize, leg, arrive);
            // Not f64::max: times are never NaN, and this compiles to one instruction.
            if arrive > start {
                start = arrive;
            }
        }
        let end = start + p.pickup_time() + p.carry_time(i) + p.dropoff_time();
        rec.mission(i, start, end);
        let at = p.delivery_node(i);
        for &k in group {
            let d = &mut self.drones[k as usize];
            d.node = at;
            d.free = end;
        }
        if end > self.latest {
            self.latest = end;
        }
    }

    /// A lower bound on the final `J` of any plan that continues from here: loaded and empty
    /// metres only grow, and no drone is free before it is now.
    #[inline]
    pub fn partial_cost(&self, p: &Problem, mu: f64) -> f64 {
        mu * (p.total_loaded() + self.empty_legs) + (1.0 - mu) * self.latest
    }

    /// Flies every drone that left its depot home and returns the plan's cost.
    pub fn finish<R: Recorder>(&mut self, p: &Problem, rec: &mut R) -> Cost {
        let mut cost = Cost::default();
        let mut empty_legs = self.empty_legs;
        for (k, d) in self.drones.iter_mut().enumerate() {
            if d.node != p.depot_node(k) {
                let back = p.home(d.node, k);
                rec.home(k, back);
                empty_legs += back;
                d.free += back / p.speed();
                if d.free > cost.time {
                    cost.time = d.free;
                }
            }
        }
        cost.distance = p.total_loaded() + empty_legs;
        cost
    }
}

/// Reusable scratch space so that evaluating in a loop allocates nothing.
#[derive(Debug, Clone)]
pub struct Evaluator {
    walk: Walk,
}

impl Evaluator {
    pub fn new(problem: &Problem) -> Self {
        Evaluator { walk: Walk::new(problem) }
    }

    /// Cost of `(order, groups)`, which must be valid (see [`crate::solution::check`]).
    #[inline]
    pub fn cost(&mut self, problem: &Problem, order: &[usize], groups: &[u32]) -> Cost {
        self.walk_all(problem, order, groups, &mut Nothing)
    }

    // Every slot flies its mission's loaded leg whatever the plan, so J_dist is that constant
    // plus the empty legs; this keeps per-drone sums out of the hot loop.
    fn walk_all<R: Recorder>(&mut self, p: &Problem, order: &[usize], groups: &[u32], rec: &mut R) -> Cost {
        self.walk.reset(p);
        let offsets = p.offsets();
        for &i in order {
            let (lo, hi) = (offsets[i], offsets[i + 1]);
            self.walk.step(p, i, lo, &groups[lo..hi], rec);
        }
        self.walk.finish(p, rec)
    }
}

/// Everything a user needs to read a plan: totals, per drone, per mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub cost: Cost,
    /// Per drone: distance flown (m), time spent waiting for group members (s),
    /// time back at the depot (s; 0 for an unused drone), missions flown.
    pub drone_distance: Vec<f64>,
    pub drone_waiting: Vec<f64>,
    pub drone_finish: Vec<f64>,
    pub drone_missions: Vec<usize>,
    /// Per mission: when the whole group has arrived (lift-off) and when it has dropped.
    pub mission_start: Vec<f64>,
    pub mission_end: Vec<f64>,
    /// Arrival of each group member at the pickup, aligned with `Solution::groups`.
    pub arrival: Vec<f64>,
}

struct Detail {
    arrival: Vec<f64>,
    start: Vec<f64>,
    end: Vec<f64>,
    dist: Vec<f64>,
    loaded: Vec<f64>,
}

impl Recorder for Detail {
    fn arrival(&mut self, mission: usize, slot: usize, drone: usize, leg: f64, time: f64) {
        self.arrival[slot] = time;
        self.dist[drone] += leg + self.loaded[mission];
    }
    fn home(&mut self, drone: usize, leg: f64) {
        self.dist[drone] += leg;
    }
    fn mission(&mut self, mission: usize, start: f64, end: f64) {
        self.start[mission] = start;
        self.end[mission] = end;
    }
}

/// Detailed evaluation of a valid solution.
pub fn evaluate(problem: &Problem, s: &Solution) -> Evaluation {
    let (n, m) = (problem.num_drones(), problem.num_missions());
    let mut rec = Detail {
        arrival: vec![0.0; s.groups.len()],
        start: vec![0.0; m],
        end: vec![0.0; m],
        dist: vec![0.0; n],
        loaded: (0..m).map(|i| problem.loaded(i)).collect(),
    };
    let mut ev = Evaluator::new(problem);
    let cost = ev.walk_all(problem, &s.order, &s.groups, &mut rec);
    let mut waiting = vec![0.0; n];
    let mut flown = vec![0usize; n];
    let offsets = problem.offsets();
    for i in 0..m {
        for slot in offsets[i]..offsets[i + 1] {
            let k = s.groups[slot] as usize;
            waiting[k] += rec.start[i] - rec.arrival[slot];
            flown[k] += 1;
        }
    }
    let finish = (0..n).map(|k| if flown[k] > 0 { ev.walk.drones[k].free } else { 0.0 }).collect();
    Evaluation {
        cost,
        drone_distance: rec.dist,
        drone_waiting: waiting,
        drone_finish: finish,
        drone_missions: flown,
        mission_start: rec.start,
        mission_end: rec.end,
        arrival: rec.arrival,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    /// Two drones on a line; mission 0 (weight 2) needs both, drone 1 starts 2 m further away.
    #[test]
    fn group_waits_for_its_last_member() {
        let p = Problem::new(
            vec![[0.0, 0.0], [4.0, 0.0]],
            vec![[1.0, 0.0]],
            vec![[1.0, 3.0]],
            vec![2.0],
            1.0,
            0.5,
            0.0,
            0.0,
        )
        .unwrap();
        let s = Solution::from_lists(&p, vec![0], &[vec![0, 1]]).unwrap();
        let e = evaluate(&p, &s);
        // arrivals 2 s and 6 s; start 6; end 6 + 3/0.5 = 12.
        assert_eq!(e.arrival, vec![2.0, 6.0]);
        assert_eq!((e.mission_start[0], e.mission_end[0]), (6.0, 12.0));
        assert_eq!(e.drone_waiting, vec![4.0, 0.0]);
        // returns: drone 0 sqrt(10), drone 1 sqrt(9 + 9).
        let (b0, b1) = (10f64.sqrt(), 18f64.sqrt());
        assert!(close(e.drone_distance[0], 1.0 + 3.0 + b0));
        assert!(close(e.drone_distance[1], 3.0 + 3.0 + b1));
        assert!(close(e.cost.distance, 10.0 + b0 + b1));
        assert!(close(e.cost.time, 12.0 + b1 / 0.5));
        assert!(close(e.cost.scalar(0.2), 0.2 * e.cost.distance + 0.8 * e.cost.time));
    }

    #[test]
    fn unused_drone_costs_nothing_and_service_times_count() {
        let p = Problem::new(
            vec![[0.0, 0.0], [9.0, 9.0]],
            vec![[0.0, 1.0]],
            vec![[0.0, 0.0]],
            vec![1.0],
            1.0,
            1.0,
            2.0,
            3.0,
        )
        .unwrap();
        let s = Solution::from_lists(&p, vec![0], &[vec![0]]).unwrap();
        let e = evaluate(&p, &s);
        // 1 s out, 2 s pickup, 1 s carry, 3 s drop; the delivery is the depot.
        assert_eq!(e.mission_end[0], 7.0);
        assert_eq!(e.cost, Cost { distance: 2.0, time: 7.0 });
        assert_eq!((e.drone_distance[1], e.drone_finish[1], e.drone_missions[1]), (0.0, 0.0, 0));
    }

    #[test]
    fn disjoint_groups_run_in_parallel() {
        let p = Problem::new(
            vec![[0.0, 0.0], [10.0, 0.0]],
            vec![[0.0, 1.0], [10.0, 1.0]],
            vec![[0.0, 2.0], [10.0, 2.0]],
            vec![1.0, 1.0],
            1.0,
            1.0,
            0.0,
            0.0,
        )
        .unwrap();
        let s = Solution::from_lists(&p, vec![0, 1], &[vec![0], vec![1]]).unwrap();
        let e = evaluate(&p, &s);
        assert_eq!(e.mission_start, vec![1.0, 1.0]);
        assert_eq!(e.cost, Cost { distance: 8.0, time: 4.0 });
        let fast = Evaluator::new(&p).cost(&p, &s.order, &s.groups);
        assert_eq!(fast, e.cost);
    }
}
