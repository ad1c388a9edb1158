//! A plan under local search: order and groups plus walk snapshots every `block` positions, so
//! a move that changes the plan from position `p` on is re-evaluated from the snapshot before
//! `p` instead of from the start, and abandoned as soon as it cannot beat a threshold.

use crate::evaluate::{Cost, Nothing, Walk};
use crate::problem::Problem;
use crate::solution::Solution;

#[derive(Debug, Clone)]
pub(crate) struct Plan {
    pub order: Vec<usize>,
    pub groups: Vec<u32>,
    pub cost: Cost,
    pub j: f64,
    /// `marks[b]`: the walk before position `b * block`.
    marks: Vec<Walk>,
}

/// Which positions pick their group afresh (the earliest-arriving drones) during a walk.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Regroup {
    pub from: usize,
    pub to: usize,
}

impl Regroup {
    pub const NONE: Regroup = Regroup { from: usize::MAX, to: usize::MAX };
    pub fn at(position: usize) -> Regroup {
        Regroup { from: position, to: position + 1 }
    }
}

/// Per-search scratch: the walk being evaluated and the snapshots it passes.
#[derive(Debug, Clone)]
pub(crate) struct Incremental {
    block: usize,
    mu: f64,
    walk: Walk,
    pending: Vec<Walk>,
    arrivals: Vec<(f64, u32)>,
    /// Leftmost snapshot the last complete walk rewrote.
    pending_from: usize,
}

impl Incremental {
    pub fn new(p: &Problem, mu: f64) -> Self {
        let m = p.num_missions();
        let block = ((m as f64).sqrt().round() as usize).max(4);
        Incremental {
            block,
            mu,
            walk: Walk::new(p),
            pending: vec![Walk::new(p); m / block + 1],
            arrivals: Vec::with_capacity(p.num_drones()),
            pending_from: usize::MAX,
        }
    }

    pub fn plan(&mut self, p: &Problem, s: Solution) -> Plan {
        let mut plan = Plan {
            order: s.order,
            groups: s.groups,
            cost: Cost::default(),
            j: 0.0,
            marks: vec![Walk::new(p); p.num_missions() / self.block + 1],
        };
        self.rebuild(p, &mut plan);
        plan
    }

    /// Re-walks the whole plan (its order may have changed length), refreshing cost and snapshots.
    pub fn rebuild(&mut self, p: &Problem, plan: &mut Plan) {
        let cost = self.walk(p, plan, 0, f64::INFINITY, Regroup::NONE).expect("no threshold");
        self.commit(plan, cost);
    }

    /// Cost of `plan` as it stands, walking from the snapshot before position `from` (nothing
    /// before `from` may have changed since the last commit). Positions in `regroup` get the
    /// earliest-arriving drones, written into `plan.groups`. `None` once `J` surely reaches
    /// `limit`.
    pub fn walk(&mut self, p: &Problem, plan: &mut Plan, from: usize, limit: f64, regroup: Regroup) -> Option<Cost> {
        let len = plan.order.len();
        let b = from.min(len) / self.block;
        let first = b * self.block;
        self.walk.restore(&plan.marks[b]);
        let offsets = p.offsets();
        // Counting down to the next snapshot instead of `at % block`: a division per step
        // would cost more than the step.
        let mut next_mark = first + self.block;
        for at in first..len {
            if at == next_mark {
                self.pending[at / self.block].restore(&self.walk);
                next_mark += self.block;
            }
            let i = plan.order[at];
            let (lo, hi) = (offsets[i], offsets[i + 1]);
            if at >= regroup.from && at < regroup.to {
                earliest_group(&self.walk, p, i, &mut self.arrivals, &mut plan.groups[lo..hi]);
            }
            self.walk.step(p, i, lo, &plan.groups[lo..hi], &mut Nothing);
            // Checked every few steps: reading back what `step` just stored stalls the pipeline.
            if at & 7 == 7 && self.walk.partial_cost(p, self.mu) >= limit {
                return None;
            }
        }
        // A snapshot at the very end too: the next insertion may start exactly there.
        if len == next_mark {
            self.pending[len / self.block].restore(&self.walk);
        }
        self.pending_from = b + 1;
        Some(self.walk.finish(p, &mut Nothing))
    }

    /// Makes the last complete walk's snapshots and cost the plan's own.
    pub fn commit(&mut self, plan: &mut Plan, cost: Cost) {
        let last = plan.order.len() / self.block;
        for b in self.pending_from..=last {
            plan.marks[b].restore(&self.pending[b]);
        }
        plan.cost = cost;
        plan.j = cost.scalar(self.mu);
    }
}

/// Fills `out` with the `out.len()` drones that can reach mission `i`'s pickup first from the
/// state `walk` (ties to the lower index), sorted; returns when the last of them arrives.
pub(crate) fn earliest_group(walk: &Walk, p: &Problem, i: usize, scratch: &mut Vec<(f64, u32)>, out: &mut [u32]) -> f64 {
    scratch.clear();
    for (k, d) in walk.drones.iter().enumerate() {
        scratch.push((d.free + p.approach(d.node, i)[1], k as u32));
    }
    let c = out.len();
    let by_time = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
    if c < scratch.len() {
        scratch.select_nth_unstable_by(c - 1, by_time);
    }
    let chosen = &mut scratch[..c];
    chosen.sort_unstable_by_key(|e| e.1);
    let mut start = 0.0f64;
    for (slot, &(t, k)) in out.iter_mut().zip(chosen.iter()) {
        *slot = k;
        start = start.max(t);
    }
    start
}

/// The construction: list scheduling that repeatedly starts, among the missions left, the one
/// its earliest-arriving group can start first (ties to the longer carry, then the lower index).
/// O(m^2 n); a good plan for makespan that the search then improves.
pub(crate) fn earliest_start_plan(p: &Problem) -> Solution {
    let m = p.num_missions();
    let offsets = p.offsets();
    let mut walk = Walk::new(p);
    let mut scratch = Vec::with_capacity(p.num_drones());
    let mut buf = vec![0u32; p.num_drones()];
    let mut left: Vec<usize> = (0..m).collect();
    let mut order = Vec::with_capacity(m);
    let mut groups = vec![0u32; p.group_slots()];
    while !left.is_empty() {
        let mut best = (f64::INFINITY, f64::NEG_INFINITY, usize::MAX, 0usize);
        for (idx, &i) in left.iter().enumerate() {
            let start = earliest_group(&walk, p, i, &mut scratch, &mut buf[..p.required(i)]);
            let key = (start, p.carry_time(i), i);
            if key.0 < best.0 || (key.0 == best.0 && (key.1 > best.1 || (key.1 == best.1 && key.2 < best.2))) {
                best = (key.0, key.1, key.2, idx);
            }
        }
        let i = left.swap_remove(best.3);
        let (lo, hi) = (offsets[i], offsets[i + 1]);
        earliest_group(&walk, p, i, &mut scratch, &mut groups[lo..hi]);
        walk.step(p, i, lo, &groups[lo..hi], &mut Nothing);
        order.push(i);
    }
    Solution { order, groups }
}
