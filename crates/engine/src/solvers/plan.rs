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
        // A walk gives up only once its cost reaches the limit; every cost is finite (the
        // problem's accepted ranges), so with an infinite limit it always finishes.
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
    if out.len() <= SMALL_GROUP {
        earliest_small_group(walk, p, i, out)
    } else {
        earliest_selected_group(walk, p, i, scratch, out)
    }
}

/// `earliest_group` for any group size: a partial selection over all drones.
fn earliest_selected_group(walk: &Walk, p: &Problem, i: usize, scratch: &mut Vec<(f64, u32)>, out: &mut [u32]) -> f64 {
    let c = out.len();
    scratch.clear();
    for (k, d) in walk.drones.iter().enumerate() {
        scratch.push((d.free + p.approach(d.node, i)[1], k as u32));
    }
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

/// Groups up to this size are chosen by one pass keeping the best few (most payloads need
/// one to three drones), the same choice as the selection above.
const SMALL_GROUP: usize = 4;

fn earliest_small_group(walk: &Walk, p: &Problem, i: usize, out: &mut [u32]) -> f64 {
    let c = out.len();
    // `best[..kept]`: the earliest arrivals so far, sorted by (time, index).
    let mut best = [(f64::INFINITY, u32::MAX); SMALL_GROUP];
    let mut kept = 0;
    for (k, d) in walk.drones.iter().enumerate() {
        let t = d.free + p.approach(d.node, i)[1];
        // Drones come in index order, so an equal time never displaces a kept drone.
        if kept < c || t < best[c - 1].0 {
            let mut at = kept.min(c - 1);
            while at > 0 && t < best[at - 1].0 {
                best[at] = best[at - 1];
                at -= 1;
            }
            best[at] = (t, k as u32);
            kept = (kept + 1).min(c);
        }
    }
    let start = best[c - 1].0;
    let chosen = &mut best[..c];
    chosen.sort_unstable_by_key(|e| e.1);
    for (slot, &(_, k)) in out.iter_mut().zip(chosen.iter()) {
        *slot = k;
    }
    start
}

/// The order in which the construction starts missions: earliest start first, then the longer
/// carry, then the lower index.
#[derive(Debug, Clone, Copy)]
struct StartKey {
    start: f64,
    carry: f64,
    mission: usize,
}

impl Ord for StartKey {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        // Reversed: `BinaryHeap` pops its largest, and the earliest start must come out first.
        o.start.total_cmp(&self.start).then(self.carry.total_cmp(&o.carry)).then(o.mission.cmp(&self.mission))
    }
}
impl PartialOrd for StartKey {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl PartialEq for StartKey {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o).is_eq()
    }
}
impl Eq for StartKey {}

/// The construction: list scheduling that repeatedly starts, among the missions left, the one
/// its earliest-arriving group can start first (ties to the longer carry, then the lower index).
///
/// A mission's earliest start never decreases as missions are scheduled: a drone that flies
/// mission `i` is free again only after reaching `x_i` and carrying to `y_i`, so by the triangle
/// inequality it reaches any other pickup no earlier than it could before. So every mission
/// keeps one entry in a heap keyed by a start that may be stale (never later than its true
/// one), and the top is re-computed until it stays on top: the same choice as scanning every
/// mission (up to rounding in the last bit of a distance), in about O(m log m + r n) for `r`
/// re-computations instead of O(m^2 n).
///
/// `proceed()` is asked every few hundred re-computations; once it says no, the missions left
/// follow in the order of their last known (possibly stale) starts, each with its
/// earliest-arriving group (O(m n), a moment), so a stopped or timed-out construction still
/// returns a whole, reasonable plan.
pub(crate) fn earliest_start_plan(p: &Problem, proceed: &mut dyn FnMut() -> bool) -> Solution {
    let m = p.num_missions();
    let offsets = p.offsets();
    let mut walk = Walk::new(p);
    let mut scratch = Vec::with_capacity(p.num_drones());
    let mut buf = vec![0u32; p.num_drones()];
    let mut key = |walk: &Walk, i: usize| {
        let start = earliest_group(walk, p, i, &mut scratch, &mut buf[..p.required(i)]);
        StartKey { start, carry: p.carry_time(i), mission: i }
    };
    let mut heap: std::collections::BinaryHeap<StartKey> = (0..m).map(|i| key(&walk, i)).collect();
    let mut order = Vec::with_capacity(m);
    let mut groups = vec![0u32; p.group_slots()];
    let mut scratch = Vec::with_capacity(p.num_drones());
    let mut fly = |walk: &mut Walk, i: usize, order: &mut Vec<usize>| {
        let (lo, hi) = (offsets[i], offsets[i + 1]);
        earliest_group(walk, p, i, &mut scratch, &mut groups[lo..hi]);
        walk.step(p, i, lo, &groups[lo..hi], &mut Nothing);
        order.push(i);
    };
    let mut recomputed = 0u32;
    while let Some(stale) = heap.pop() {
        recomputed = recomputed.wrapping_add(1);
        if recomputed % 256 == 0 && !proceed() {
            // The rest in the order of their last known starts, without re-computing them.
            heap.push(stale);
            while let Some(k) = heap.pop() {
                fly(&mut walk, k.mission, &mut order);
            }
            break;
        }
        let fresh = key(&walk, stale.mission);
        if heap.peek().is_some_and(|next| fresh < *next) {
            heap.push(fresh); // `<` is "later" in the reversed order: another may start first
            continue;
        }
        fly(&mut walk, fresh.mission, &mut order);
    }
    Solution { order, groups }
}

/// The construction as first written, scanning every mission left at every step (for tests).
#[cfg(test)]
pub(crate) fn earliest_start_plan_by_scan(p: &Problem) -> Solution {
    let m = p.num_missions();
    let offsets = p.offsets();
    let mut walk = Walk::new(p);
    let mut scratch = Vec::with_capacity(p.num_drones());
    let mut buf = vec![0u32; p.num_drones()];
    let mut left: Vec<usize> = (0..m).collect();
    let mut order = Vec::with_capacity(m);
    let mut groups = vec![0u32; p.group_slots()];
    while !left.is_empty() {
        let mut best: Option<(StartKey, usize)> = None;
        for (idx, &i) in left.iter().enumerate() {
            let start = earliest_group(&walk, p, i, &mut scratch, &mut buf[..p.required(i)]);
            let k = StartKey { start, carry: p.carry_time(i), mission: i };
            if best.is_none_or(|(b, _)| k > b) {
                best = Some((k, idx));
            }
        }
        let Some((_, idx)) = best else { break };
        let i = left.swap_remove(idx);
        let (lo, hi) = (offsets[i], offsets[i + 1]);
        earliest_group(&walk, p, i, &mut scratch, &mut groups[lo..hi]);
        walk.step(p, i, lo, &groups[lo..hi], &mut Nothing);
        order.push(i);
    }
    Solution { order, groups }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The one-pass choice of small groups is the selection's, including ties, from walks
    /// part-way through random plans.
    #[test]
    fn small_groups_are_chosen_as_by_selection() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        for round in 0..40 {
            let n = rng.random_range(1..12);
            let m = 30;
            // Coarse coordinates make equal arrival times (ties) common.
            let mut pt = || [f64::from(rng.random_range(0..4u8)), f64::from(rng.random_range(0..4u8))];
            let depots = (0..n).map(|_| pt()).collect();
            let pickups: Vec<_> = (0..m).map(|_| pt()).collect();
            let deliveries = (0..m).map(|_| pt()).collect();
            let weights = (0..m).map(|i| (1 + i % n.min(5)) as f64).collect();
            let p = Problem::new(depots, pickups, deliveries, weights, 1.0, 0.5, 0.0, 0.0).unwrap();
            let mut walk = Walk::new(&p);
            let mut scratch = Vec::new();
            let offsets = p.offsets();
            let mut groups = vec![0u32; p.group_slots()];
            for i in 0..m {
                for c in 1..=SMALL_GROUP.min(n) {
                    let (mut a, mut b) = (vec![0; c], vec![0; c]);
                    let ta = earliest_small_group(&walk, &p, i, &mut a);
                    let tb = earliest_selected_group(&walk, &p, i, &mut scratch, &mut b);
                    assert_eq!((ta, &a), (tb, &b), "round {round} mission {i} c {c}");
                }
                let (lo, hi) = (offsets[i], offsets[i + 1]);
                earliest_group(&walk, &p, i, &mut scratch, &mut groups[lo..hi]);
                walk.step(&p, i, lo, &groups[lo..hi], &mut Nothing);
            }
        }
    }
}
