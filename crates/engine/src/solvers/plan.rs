//! A plan under local search: order and groups plus walk snapshots every `block` positions, so
//! a move that changes the plan from position `p` on is re-evaluated from the snapshot before
//! `p` instead of from the start, and abandoned as soon as it cannot beat a threshold.
//!
//! A move usually changes a short run of positions only. Past that run the plan is the
//! committed one, and there its cost is a max-plus linear function of where each drone stands
//! and when it is free: a drone free at `f` that next flies mission `j` cannot be home before
//! `f + approach + tail(j)`, where `tail(j)` is the longest chain of flights and waits from
//! `j`'s start to the end of the plan, and the latest of these over the drones is `J_time`
//! exactly. So [`Incremental::estimate`] walks only up to the first snapshot past the change
//! and closes with the committed plan's tails (kept at every snapshot, see [`Tails`]): a move
//! costs O(its span + block) instead of O(m). Its value differs from the walk's only in the
//! rounding of the sums (a different order of additions), so accepted moves are walked in full
//! once more: every committed cost stays bit-identical to the evaluation's.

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
    tails: Tails,
}

/// What the rest of the committed plan costs from each snapshot on, for [`Incremental::estimate`].
#[derive(Debug, Clone, Default)]
struct Tails {
    /// Length of the committed order these were computed for.
    len: usize,
    /// Per mission: the longest time from its start to the last drone home.
    tail: Vec<f64>,
    /// Per snapshot `b` and drone `k` (`b * n + k`): the first mission `k` flies at or after
    /// position `b * block`, or [`NO_MISSION`].
    next: Vec<u32>,
    /// Per snapshot `b`: the empty metres of every leg that leaves a mission at or after
    /// position `b * block` (to its drone's next mission, or home).
    rest: Vec<f64>,
}

const NO_MISSION: u32 = u32::MAX;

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
    /// Per drone, the next mission during the backward pass of [`Incremental::commit`].
    next: Vec<u32>,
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
            next: vec![NO_MISSION; p.num_drones()],
        }
    }

    pub fn plan(&mut self, p: &Problem, s: Solution) -> Plan {
        let mut plan = Plan {
            order: s.order,
            groups: s.groups,
            cost: Cost::default(),
            j: 0.0,
            marks: vec![Walk::new(p); p.num_missions() / self.block + 1],
            tails: Tails::default(),
        };
        self.rebuild(p, &mut plan);
        plan
    }

    /// Re-walks the whole plan (its order may have changed length), refreshing cost and snapshots.
    pub fn rebuild(&mut self, p: &Problem, plan: &mut Plan) {
        // A walk gives up only once its cost reaches the limit; every cost is finite (the
        // problem's accepted ranges), so with an infinite limit it always finishes.
        let cost = self.walk(p, plan, 0, f64::INFINITY, Regroup::NONE).expect("no threshold");
        self.commit(p, plan, cost);
    }

    /// Cost of `plan` as it stands, walking from the snapshot before position `from` (nothing
    /// before `from` may have changed since the last commit). Positions in `regroup` get the
    /// earliest-arriving drones, written into `plan.groups`. `None` once `J` surely reaches
    /// `limit`.
    pub fn walk(&mut self, p: &Problem, plan: &mut Plan, from: usize, limit: f64, regroup: Regroup) -> Option<Cost> {
        let len = plan.order.len();
        let b = from.min(len) / self.block;
        if !self.advance(p, plan, b, len, true, limit, regroup) {
            return None;
        }
        // A snapshot at the very end too: the next insertion may start exactly there.
        if len % self.block == 0 {
            self.pending[len / self.block].restore(&self.walk);
        }
        self.pending_from = b + 1;
        Some(self.walk.finish(p, &mut Nothing))
    }

    /// [`Incremental::walk`]'s cost up to rounding, for a plan that differs from the committed
    /// one only before position `to`: from `to` on, its entries are the committed ones from
    /// `to - shift` on, where `shift` is how many missions longer the plan now is (0 for a
    /// move, 1 for an insertion). Walks to the first snapshot past the change and closes with
    /// the committed tails there.
    pub fn estimate(&mut self, p: &Problem, plan: &mut Plan, from: usize, to: usize, limit: f64, regroup: Regroup) -> Option<Cost> {
        let len = plan.order.len();
        let old_len = plan.tails.len;
        debug_assert!(len >= old_len && to >= len - old_len, "a plan at most as long as the committed one, changed before `to`");
        let shift = len - old_len;
        // The committed plan's first snapshot at or past the change.
        let b_close = (to - shift).div_ceil(self.block);
        let close_at = b_close * self.block + shift;
        if close_at >= len {
            return self.walk(p, plan, from, limit, regroup);
        }
        if !self.advance(p, plan, from.min(len) / self.block, close_at, false, limit, regroup) {
            return None;
        }
        Some(self.close(p, &plan.tails, b_close))
    }

    /// Walks positions from the snapshot `b` up to (not including) `end`, storing snapshots
    /// into `pending` if `marks`; `false` once `J` surely reaches `limit`.
    #[allow(clippy::too_many_arguments)]
    fn advance(&mut self, p: &Problem, plan: &mut Plan, b: usize, end: usize, marks: bool, limit: f64, regroup: Regroup) -> bool {
        let first = b * self.block;
        self.walk.restore(&plan.marks[b]);
        let offsets = p.offsets();
        // Counting down to the next snapshot instead of `at % block`: a division per step
        // would cost more than the step.
        let mut next_mark = if marks { first + self.block } else { usize::MAX };
        for at in first..end {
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
                return false;
            }
        }
        true
    }

    /// The cost of the walk so far followed by the committed plan from snapshot `b` on.
    fn close(&self, p: &Problem, tails: &Tails, b: usize) -> Cost {
        let n = p.num_drones();
        let next = &tails.next[b * n..(b + 1) * n];
        let mut empty = self.walk.empty_legs + tails.rest[b];
        let mut time = 0.0f64;
        for (k, (d, &j)) in self.walk.drones.iter().zip(next).enumerate() {
            if j != NO_MISSION {
                let [leg, leg_time] = p.approach(d.node, j as usize);
                empty += leg;
                time = time.max(d.free + leg_time + tails.tail[j as usize]);
            } else if d.node != p.depot_node(k) {
                let back = p.home(d.node, k);
                empty += back;
                time = time.max(d.free + back / p.speed());
            }
        }
        Cost { distance: p.total_loaded() + empty, time }
    }

    /// Makes the last complete walk's snapshots and cost the plan's own, and recomputes the
    /// tails by one backward pass.
    pub fn commit(&mut self, p: &Problem, plan: &mut Plan, cost: Cost) {
        let last = plan.order.len() / self.block;
        for b in self.pending_from..=last {
            plan.marks[b].restore(&self.pending[b]);
        }
        plan.cost = cost;
        plan.j = cost.scalar(self.mu);
        self.tails(p, plan);
    }

    fn tails(&mut self, p: &Problem, plan: &mut Plan) {
        let (n, len, offsets) = (p.num_drones(), plan.order.len(), p.offsets());
        let t = &mut plan.tails;
        t.len = len;
        t.tail.resize(p.num_missions(), 0.0);
        t.next.resize(plan.marks.len() * n, NO_MISSION);
        t.rest.resize(plan.marks.len(), 0.0);
        self.next.fill(NO_MISSION);
        let service = p.pickup_time() + p.dropoff_time();
        let mut rest = 0.0;
        for at in (0..len).rev() {
            let i = plan.order[at];
            let at_y = p.delivery_node(i);
            let mut longest = 0.0f64;
            for &k in &plan.groups[offsets[i]..offsets[i + 1]] {
                let j = self.next[k as usize];
                let (leg, time) = if j != NO_MISSION {
                    let [leg, leg_time] = p.approach(at_y, j as usize);
                    (leg, leg_time + t.tail[j as usize])
                } else {
                    let back = p.home(at_y, k as usize);
                    (back, back / p.speed())
                };
                rest += leg;
                longest = longest.max(time);
                self.next[k as usize] = i as u32;
            }
            t.tail[i] = service + p.carry_time(i) + longest;
            if at % self.block == 0 {
                let b = at / self.block;
                t.next[b * n..(b + 1) * n].copy_from_slice(&self.next);
                t.rest[b] = rest;
            }
        }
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

    /// The estimate closed with the committed tails is the full walk's cost up to rounding,
    /// after relocations, drone changes and insertions anywhere in random plans (closing at
    /// every snapshot, and walking to the end near it), with and without service times.
    #[test]
    fn estimates_are_the_walks_cost() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for round in 0..30 {
            let (n, m) = (rng.random_range(1..8), rng.random_range(2..70));
            let mut pt = || [rng.random_range(0.0..4.0), rng.random_range(0.0..4.0)];
            let depots = (0..n).map(|_| pt()).collect();
            let pickups: Vec<_> = (0..m).map(|_| pt()).collect();
            let deliveries = (0..m).map(|_| pt()).collect();
            let weights = (0..m).map(|i| (1 + i % n.min(3)) as f64).collect();
            let service = if round % 2 == 0 { 0.0 } else { 0.7 };
            let p = Problem::new(depots, pickups, deliveries, weights, 1.0, 0.5, service, 0.3).unwrap();
            let order = crate::solvers::sampling::random_order(m, &mut rng);
            let groups = crate::solvers::sampling::GroupSampler::new(n).assignment(&p, &mut rng);
            let s = Solution { order, groups };
            let mut inc = Incremental::new(&p, 0.2);
            let mut plan = inc.plan(&p, s);
            let close = |a: Cost, b: Cost| (a.distance - b.distance).abs() < 1e-9 && (a.time - b.time).abs() < 1e-9;
            for _ in 0..60 {
                let kind = rng.random_range(0..3);
                let len = plan.order.len();
                let (from, to) = match kind {
                    0 => {
                        let (a, b) = (rng.random_range(0..len), rng.random_range(0..len));
                        let i = plan.order.remove(a);
                        plan.order.insert(b, i);
                        (a.min(b), a.max(b) + 1)
                    }
                    1 => {
                        let at = rng.random_range(0..len);
                        let i = plan.order[at];
                        let o = p.offsets();
                        let k = rng.random_range(0..n as u32);
                        if !plan.groups[o[i]..o[i + 1]].contains(&k) {
                            plan.groups[o[i]] = k;
                        }
                        (at, at + 1)
                    }
                    _ => {
                        // Out and committed, then back in at a random place.
                        let i = plan.order.remove(rng.random_range(0..len));
                        inc.rebuild(&p, &mut plan);
                        let at = rng.random_range(0..len);
                        plan.order.insert(at, i);
                        (at, at + 1)
                    }
                };
                let estimate = inc.estimate(&p, &mut plan, from, to, f64::INFINITY, Regroup::NONE).unwrap();
                let exact = inc.walk(&p, &mut plan, from, f64::INFINITY, Regroup::NONE).unwrap();
                assert!(close(estimate, exact), "round {round} kind {kind}: {estimate:?} against {exact:?}");
                assert_eq!(exact, crate::evaluate::Evaluator::new(&p).cost(&p, &plan.order, &plan.groups));
                inc.commit(&p, &mut plan, exact);
            }
        }
    }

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
