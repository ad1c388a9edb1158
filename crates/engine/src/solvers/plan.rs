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
//!
//! Cheaper still, [`Plan::take_out`] and [`Plan::put_in`] sum what a move does to `J_dist` from
//! the committed routes, leg by leg, and [`Plan::bound_after`] turns that into a lower bound on
//! `J` when the move leaves one longest chain (traced along the tails) whole: that chain is
//! still in the new plan, with the same flights, so `J_time` cannot fall. The routes and the
//! chain are computed when first asked for after a commit ([`Incremental::routes`]).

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
    first_after: Vec<u32>,
    /// Per snapshot `b`: the empty metres of every leg that leaves a mission at or after
    /// position `b * block` (to its drone's next mission, or home).
    rest: Vec<f64>,
    /// Per slot of the flat groups: the mission its drone flies before and after this one
    /// ([`NO_MISSION`]: its depot).
    before: Vec<u32>,
    after: Vec<u32>,
    /// Per drone, the missions it flies in order.
    routes: Vec<Vec<u32>>,
    /// One longest chain of flights and waits (its length is `J_time`): per mission whether it
    /// is on it, per slot whether the chain enters the slot's mission along its drone's route
    /// (from the previous mission or the depot), or leaves it to that drone's depot.
    on_path: Vec<bool>,
    enters: Vec<bool>,
    leaves: Vec<bool>,
    /// The missions on that chain and the slots marked, to clear them cheaply.
    path: Vec<usize>,
    marked: Vec<usize>,
    /// Whether the routes and the chain are older than the last commit.
    routes_stale: bool,
}

pub(crate) const NO_MISSION: u32 = u32::MAX;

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
    /// Per drone, the next mission and its slot during the backward pass of [`Incremental::commit`].
    next: Vec<u32>,
    next_slot: Vec<usize>,
}

impl Incremental {
    /// Missions between two snapshots of a plan's walk: about the square root of `m`.
    fn block_of(m: usize) -> usize {
        ((m as f64).sqrt().round() as usize).max(4)
    }

    /// Bytes one search chain holds for `p`, within about 10% (measured 51 MB against 47 at
    /// n = 10,000, m = 20,000): a walk of every drone per snapshot, in its plan and in its own
    /// evaluator, and the plan's per-mission vectors.
    pub fn chain_bytes(p: &Problem) -> u128 {
        let (n, m) = (p.num_drones() as u128, p.num_missions() as u128);
        let walks = 2 * (m / Self::block_of(p.num_missions()) as u128 + 1) + 2;
        walks * n * std::mem::size_of::<crate::evaluate::DroneState>() as u128 + 64 * m + 8 * p.group_slots() as u128
    }

    pub fn new(p: &Problem, mu: f64) -> Self {
        let m = p.num_missions();
        let block = Self::block_of(m);
        Incremental {
            block,
            mu,
            walk: Walk::new(p),
            pending: vec![Walk::new(p); m / block + 1],
            arrivals: Vec::with_capacity(p.num_drones()),
            pending_from: usize::MAX,
            next: vec![NO_MISSION; p.num_drones()],
            next_slot: vec![usize::MAX; p.num_drones()],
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
        let next = &tails.first_after[b * n..(b + 1) * n];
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
        self.commit_before(p, plan, cost, plan.order.len());
    }

    /// [`Incremental::commit`] for a plan that changed only before position `to` (as for
    /// [`Incremental::estimate`]): the tails from there on are the committed ones, so the
    /// backward pass starts at the first snapshot past `to`.
    pub fn commit_before(&mut self, p: &Problem, plan: &mut Plan, cost: Cost, to: usize) {
        let last = plan.order.len() / self.block;
        for b in self.pending_from..=last {
            plan.marks[b].restore(&self.pending[b]);
        }
        plan.cost = cost;
        plan.j = cost.scalar(self.mu);
        self.tails(p, plan, to);
    }

    /// The backward pass: each mission's tail, and what follows each snapshot, for positions
    /// before the first snapshot at or past `to`; past it the committed tails are kept (moved
    /// one position along where the plan grew by one mission before `to`).
    fn tails(&mut self, p: &Problem, plan: &mut Plan, to: usize) {
        let (n, len, offsets) = (p.num_drones(), plan.order.len(), p.offsets());
        let t = &mut plan.tails;
        let shift = len.wrapping_sub(t.len);
        // Kept only for a plan as long as the committed one or one longer, changed before `to`.
        let keep = t.tail.len() == p.num_missions() && shift <= 1 && to >= shift && to < len;
        t.len = len;
        t.routes_stale = true;
        t.tail.resize(p.num_missions(), 0.0);
        t.first_after.resize(plan.marks.len() * n, NO_MISSION);
        t.rest.resize(plan.marks.len(), 0.0);
        self.next.fill(NO_MISSION);
        let service = p.pickup_time() + p.dropoff_time();
        let mut rest = 0.0;
        let mut top = len;
        if keep {
            let b0 = to.div_ceil(self.block);
            if shift == 1 {
                // Snapshot `b` now stands one mission earlier in the committed order: add it.
                for b in b0..=(len - 1) / self.block {
                    let (fa, old_len) = (&mut t.first_after[b * n..(b + 1) * n], len - 1);
                    if b * self.block == old_len {
                        fa.fill(NO_MISSION);
                        t.rest[b] = 0.0;
                    }
                    let i = plan.order[b * self.block];
                    let at_y = p.delivery_node(i);
                    for &k in &plan.groups[offsets[i]..offsets[i + 1]] {
                        let j = fa[k as usize];
                        t.rest[b] += if j != NO_MISSION { p.approach(at_y, j as usize)[0] } else { p.home(at_y, k as usize) };
                        fa[k as usize] = i as u32;
                    }
                }
            }
            if b0 * self.block < len {
                top = b0 * self.block;
                self.next.copy_from_slice(&t.first_after[b0 * n..(b0 + 1) * n]);
                rest = t.rest[b0];
            }
        }
        for at in (0..top).rev() {
            let i = plan.order[at];
            let at_y = p.delivery_node(i);
            let mut longest = 0.0f64;
            for &k in &plan.groups[offsets[i]..offsets[i + 1]] {
                let k = k as usize;
                let j = self.next[k];
                let (leg, time) = if j != NO_MISSION {
                    let [leg, leg_time] = p.approach(at_y, j as usize);
                    (leg, leg_time + t.tail[j as usize])
                } else {
                    let back = p.home(at_y, k);
                    (back, back / p.speed())
                };
                rest += leg;
                longest = longest.max(time);
                self.next[k] = i as u32;
            }
            t.tail[i] = service + p.carry_time(i) + longest;
            if at % self.block == 0 {
                let b = at / self.block;
                t.first_after[b * n..(b + 1) * n].copy_from_slice(&self.next);
                t.rest[b] = rest;
            }
        }
    }

    /// The committed plan's routes and one longest chain, for [`Plan::take_out`] and
    /// [`Plan::put_in`]: computed when first asked for after a commit (the recreate commits
    /// many plans that no move looks at this way).
    pub fn routes(&mut self, p: &Problem, plan: &mut Plan) {
        if !plan.tails.routes_stale {
            return;
        }
        let (n, offsets) = (p.num_drones(), p.offsets());
        let t = &mut plan.tails;
        t.routes_stale = false;
        t.before.resize(p.group_slots(), NO_MISSION);
        t.after.resize(p.group_slots(), NO_MISSION);
        t.routes.resize(n, Vec::new());
        t.routes.iter_mut().for_each(Vec::clear);
        self.next.fill(NO_MISSION);
        self.next_slot.fill(usize::MAX);
        for &i in plan.order.iter().rev() {
            for (slot, &k) in (offsets[i]..).zip(&plan.groups[offsets[i]..offsets[i + 1]]) {
                let k = k as usize;
                let j = self.next[k];
                if j != NO_MISSION {
                    t.before[self.next_slot[k]] = i as u32;
                }
                t.after[slot] = j;
                t.routes[k].push(i as u32);
                self.next[k] = i as u32;
                self.next_slot[k] = slot;
            }
        }
        for k in 0..n {
            if self.next_slot[k] != usize::MAX {
                t.before[self.next_slot[k]] = NO_MISSION;
            }
            t.routes[k].reverse();
        }
        self.trace(p, plan);
    }

    /// Marks one longest chain: from the depot leg that leads to the latest end, each time
    /// along the leg whose tail is longest.
    fn trace(&self, p: &Problem, plan: &mut Plan) {
        let t = &mut plan.tails;
        t.on_path.resize(p.num_missions(), false);
        t.enters.resize(p.group_slots(), false);
        t.leaves.resize(p.group_slots(), false);
        for &i in &t.path {
            t.on_path[i] = false;
        }
        for &s in &t.marked {
            t.enters[s] = false;
            t.leaves[s] = false;
        }
        t.path.clear();
        t.marked.clear();
        let offsets = p.offsets();
        let slot_of = |groups: &[u32], i: usize, k: usize| offsets[i] + groups[offsets[i]..offsets[i + 1]].iter().position(|&d| d as usize == k).expect("the drone flies it");
        let mut best: Option<(f64, usize, usize)> = None;
        for k in 0..p.num_drones() {
            let j = self.next[k];
            if j != NO_MISSION {
                let time = p.approach(p.depot_node(k), j as usize)[1] + t.tail[j as usize];
                if best.is_none_or(|b| time > b.0) {
                    best = Some((time, k, j as usize));
                }
            }
        }
        let Some((_, k, mut i)) = best else { return };
        let s = slot_of(&plan.groups, i, k);
        t.enters[s] = true;
        t.marked.push(s);
        loop {
            t.on_path[i] = true;
            t.path.push(i);
            let at_y = p.delivery_node(i);
            let mut best = (f64::NEG_INFINITY, usize::MAX);
            for s in offsets[i]..offsets[i + 1] {
                let j = t.after[s];
                let time = if j != NO_MISSION {
                    p.approach(at_y, j as usize)[1] + t.tail[j as usize]
                } else {
                    p.home(at_y, plan.groups[s] as usize) / p.speed()
                };
                if time > best.0 {
                    best = (time, s);
                }
            }
            let s = best.1;
            let j = t.after[s];
            if j == NO_MISSION {
                t.leaves[s] = true;
                t.marked.push(s);
                return;
            }
            let k = plan.groups[s] as usize;
            let next = slot_of(&plan.groups, j as usize, k);
            t.enters[next] = true;
            t.marked.push(next);
            i = j as usize;
        }
    }
}

/// What a move does to `J_dist`, and whether it breaks the committed plan's longest chain,
/// summed leg by leg from the committed routes (see [`Plan::take_out`], [`Plan::put_in`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Delta {
    pub distance: f64,
    pub breaks_path: bool,
}

impl Plan {
    fn slot(&self, p: &Problem, i: usize, k: u32) -> usize {
        let o = p.offsets();
        o[i] + self.groups[o[i]..o[i + 1]].iter().position(|&d| d == k).expect("the drone flies it")
    }

    /// Metres from mission `u`'s delivery (or drone `k`'s depot) to mission `w`'s pickup (or
    /// back to the depot).
    fn leg(p: &Problem, u: u32, w: u32, k: u32) -> f64 {
        let node = if u == NO_MISSION { p.depot_node(k as usize) } else { p.delivery_node(u as usize) };
        if w == NO_MISSION {
            p.home(node, k as usize)
        } else {
            p.approach(node, w as usize)[0]
        }
    }

    /// Mission `i` leaves drone `k`'s route (as committed; [`Incremental::routes`] first).
    pub fn take_out(&self, p: &Problem, i: usize, k: u32, d: &mut Delta) {
        self.take_out_run(p, &[i], k, d);
    }

    /// Missions `run`, consecutive in drone `k`'s committed route, leave it together.
    pub fn take_out_run(&self, p: &Problem, run: &[usize], k: u32, d: &mut Delta) {
        debug_assert!(!self.tails.routes_stale, "routes asked for before they were computed");
        let (first, last) = (run[0], run[run.len() - 1]);
        let (u, w) = (self.tails.before[self.slot(p, first, k)], self.tails.after[self.slot(p, last, k)]);
        d.distance += Self::leg(p, u, w, k) - Self::leg(p, u, first as u32, k) - Self::leg(p, last as u32, w, k);
        d.breaks_path |= run.iter().any(|&x| self.tails.on_path[x]);
    }

    /// The mission drone `k` flies after `i` in the committed routes (`NO_MISSION`: home).
    pub fn next_in_route(&self, p: &Problem, i: usize, k: u32) -> u32 {
        self.tails.after[self.slot(p, i, k)]
    }

    /// Mission `i` joins drone `k`'s route right after the missions `k` flies at committed
    /// positions before `before` (`pos`: committed positions), `i` itself left out of it.
    pub fn put_in(&self, p: &Problem, i: usize, k: u32, before: usize, pos: &[usize], d: &mut Delta) {
        let route = &self.tails.routes[k as usize];
        let at = route.partition_point(|&x| pos[x as usize] < before);
        let me = i as u32;
        let mut earlier = route[..at].iter().rev().copied().filter(|&x| x != me);
        let mut later = route[at..].iter().copied().filter(|&x| x != me);
        let (u, w) = (earlier.next().unwrap_or(NO_MISSION), later.next().unwrap_or(NO_MISSION));
        self.put_run_between(p, (i, i), k, (u, w), d);
    }

    /// Missions flown in a row from `first` to `last` join drone `k`'s route between `u` and `w`
    /// (`NO_MISSION`: the depot), which follow each other in it once the missions the move takes
    /// out are gone; the legs inside the run do not change.
    pub fn put_run_between(&self, p: &Problem, (first, last): (usize, usize), k: u32, (u, w): (u32, u32), d: &mut Delta) {
        d.distance += Self::leg(p, u, first as u32, k) + Self::leg(p, last as u32, w, k) - Self::leg(p, u, w, k);
        // The leg u -> w may be new (missions between them left): then the committed leg into
        // `w` (or out of `u`) ran through one of them, which flagged the chain if it was on it.
        d.breaks_path |= if w != NO_MISSION { self.tails.enters[self.slot(p, w as usize, k)] } else { u != NO_MISSION && self.tails.leaves[self.slot(p, u as usize, k)] };
    }

    /// Drones `a` and `b` exchange the rests of their committed routes (2-opt*): `a` flies its
    /// route to `j`, then `b`'s from `i` to `b_end`; `b` flies its route to `bh`, then `a`'s from
    /// `af` to `a_end` (`NO_MISSION`: none, or `bh` the depot). Each tail keeps its order.
    pub fn exchange_tails(&self, p: &Problem, (a, j, af, a_end): (u32, u32, u32, u32), (b, bh, i, b_end): (u32, u32, u32, u32), d: &mut Delta) {
        debug_assert!(!self.tails.routes_stale, "routes asked for before they were computed");
        let leg = |u, w, k| Self::leg(p, u, w, k);
        d.distance += leg(j, i, a) + leg(bh, af, b) + leg(b_end, NO_MISSION, a) - leg(j, af, a) - leg(bh, i, b) - leg(b_end, NO_MISSION, b);
        let t = &self.tails;
        let mut breaks = t.enters[self.slot(p, i as usize, b)] || t.leaves[self.slot(p, b_end as usize, b)];
        if af == NO_MISSION {
            breaks |= t.leaves[self.slot(p, j as usize, a)];
        } else {
            d.distance += leg(a_end, NO_MISSION, b) - leg(a_end, NO_MISSION, a);
            breaks |= t.enters[self.slot(p, af as usize, a)] || t.leaves[self.slot(p, a_end as usize, a)];
        }
        d.breaks_path |= breaks;
    }

    /// A lower bound on `J` after a move with this delta, if it is known to be one: when the
    /// move keeps the longest chain whole, `J_time` cannot fall (that chain is still there),
    /// and `J_dist` changes by exactly `delta.distance` (up to rounding).
    pub fn bound_after(&self, delta: &Delta, mu: f64) -> Option<f64> {
        if delta.breaks_path && mu < 1.0 {
            None
        } else {
            Some(mu * (self.cost.distance + delta.distance) + (1.0 - mu) * self.cost.time)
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
/// `proceed()` is asked every few hundred key computations; once it says no, the missions left
/// follow in the order of their last known (possibly stale) starts, then those not yet keyed in
/// index order, each flown by the earliest-arriving among the drones free first (a heap of free
/// times: about O(m c log n) however large the fleet; the earliest-arriving group of all, O(n)
/// per mission, took 10 s of a 3 s limit at n = 10,000, m = 200,000), so a stopped or
/// timed-out construction still returns a whole plan, at once.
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
    let mut heap: std::collections::BinaryHeap<StartKey> = std::collections::BinaryHeap::with_capacity(m);
    let mut order = Vec::with_capacity(m);
    let mut groups = vec![0u32; p.group_slots()];
    let mut stopped = false;
    for i in 0..m {
        if i % 256 == 255 && !proceed() {
            stopped = true;
            break;
        }
        heap.push(key(&walk, i));
    }
    let keyed = heap.len();
    let mut scratch = Vec::with_capacity(p.num_drones());
    let mut recomputed = 0u32;
    while !stopped {
        let Some(stale) = heap.pop() else { break };
        recomputed = recomputed.wrapping_add(1);
        if recomputed % 256 == 0 && !proceed() {
            heap.push(stale);
            stopped = true;
            break;
        }
        let fresh = key(&walk, stale.mission);
        if heap.peek().is_some_and(|next| fresh < *next) {
            heap.push(fresh); // `<` is "later" in the reversed order: another may start first
            continue;
        }
        let (lo, hi) = (offsets[fresh.mission], offsets[fresh.mission + 1]);
        earliest_group(&walk, p, fresh.mission, &mut scratch, &mut groups[lo..hi]);
        walk.step(p, fresh.mission, lo, &groups[lo..hi], &mut Nothing);
        order.push(fresh.mission);
    }
    if stopped {
        let rest: Vec<usize> = std::iter::from_fn(|| heap.pop().map(|k| k.mission)).chain(keyed..m).collect();
        fly_by_free_drones(p, &mut walk, &rest, &mut groups, &mut order);
    }
    Solution { order, groups }
}

/// Flies `missions` in turn, each by the earliest-arriving of the `2 c + 16` drones free first
/// (ties to the lower index): near the earliest-arriving group in quality (most drones free
/// late are busy far away), at O(c log n) per mission instead of O(n).
fn fly_by_free_drones(p: &Problem, walk: &mut Walk, missions: &[usize], groups: &mut [u32], order: &mut Vec<usize>) {
    use std::cmp::Reverse;
    // Free times are finite and non-negative, so their bits order them.
    let mut free: std::collections::BinaryHeap<Reverse<(u64, u32)>> =
        walk.drones.iter().enumerate().map(|(k, d)| Reverse((d.free.to_bits(), k as u32))).collect();
    let offsets = p.offsets();
    let mut pool: Vec<(f64, u32, u64)> = Vec::new();
    for &i in missions {
        let (lo, hi) = (offsets[i], offsets[i + 1]);
        let c = hi - lo;
        pool.clear();
        while pool.len() < 2 * c + 16 {
            let Some(Reverse((bits, k))) = free.pop() else { break };
            let d = walk.drones[k as usize];
            pool.push((d.free + p.approach(d.node, i)[1], k, bits));
        }
        pool.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (slot, e) in groups[lo..hi].iter_mut().zip(&pool) {
            *slot = e.1;
        }
        for e in &pool[c..] {
            free.push(Reverse((e.2, e.1)));
        }
        groups[lo..hi].sort_unstable();
        walk.step(p, i, lo, &groups[lo..hi], &mut Nothing);
        for &k in &groups[lo..hi] {
            free.push(Reverse((walk.drones[k as usize].free.to_bits(), k)));
        }
        order.push(i);
    }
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

    /// A random instance (fewer than `max_n` drones, 2 to `max_m - 1` missions needing 1-3 of
    /// them, pickup time `service`) and a random plan for it.
    fn random_plan(rng: &mut rand_pcg::Pcg64Mcg, max_n: usize, max_m: usize, service: f64) -> (Problem, Solution) {
        let (n, m) = (rng.random_range(1..max_n), rng.random_range(2..max_m));
        let mut pt = || [rng.random_range(0.0..4.0), rng.random_range(0.0..4.0)];
        let depots = (0..n).map(|_| pt()).collect();
        let pickups: Vec<_> = (0..m).map(|_| pt()).collect();
        let deliveries = (0..m).map(|_| pt()).collect();
        let weights = (0..m).map(|i| (1 + i % n.min(3)) as f64).collect();
        let p = Problem::new(depots, pickups, deliveries, weights, 1.0, 0.5, service, 0.3).unwrap();
        let order = crate::solvers::sampling::random_order(m, rng);
        let groups = crate::solvers::sampling::GroupSampler::new(n).assignment(&p, rng);
        (p, Solution { order, groups })
    }

    /// The estimate closed with the committed tails is the full walk's cost up to rounding,
    /// after relocations, drone changes and insertions anywhere in random plans (closing at
    /// every snapshot, and walking to the end near it), with and without service times.
    #[test]
    fn estimates_are_the_walks_cost() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for round in 0..30 {
            let (p, s) = random_plan(&mut rng, 8, 70, if round % 2 == 0 { 0.0 } else { 0.7 });
            let n = p.num_drones();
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
                // The tails kept past the change, as the solver commits, must stay those of a
                // full backward pass.
                inc.commit_before(&p, &mut plan, exact, to);
                let kept = plan.tails.clone();
                inc.commit(&p, &mut plan, exact);
                let t = &plan.tails;
                let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
                assert!(kept.tail.iter().zip(&t.tail).all(|(a, b)| near(*a, *b)), "round {round} kind {kind}: tails");
                let blocks = plan.order.len().div_ceil(inc.block);
                assert_eq!(kept.first_after[..blocks * n], t.first_after[..blocks * n], "round {round} kind {kind}");
                assert!(kept.rest[..blocks].iter().zip(&t.rest[..blocks]).all(|(a, b)| near(*a, *b)), "round {round} kind {kind}: rest");
            }
        }
    }

    /// The delta summed from the committed routes is the change in `J_dist`, and a move that
    /// keeps the longest chain whole never lowers `J_time`: relocations with new drones and
    /// drone changes in random plans, checked against full walks.
    #[test]
    fn deltas_are_exact_and_an_intact_longest_chain_keeps_the_makespan() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(8);
        let mut intact = 0;
        for round in 0..40 {
            let (p, s) = random_plan(&mut rng, 7, 40, if round % 2 == 0 { 0.0 } else { 0.4 });
            let (n, m) = (p.num_drones(), p.num_missions());
            let mut sampler = crate::solvers::sampling::GroupSampler::new(n);
            let mut inc = Incremental::new(&p, 0.2);
            let mut plan = inc.plan(&p, s);
            let o = p.offsets().to_vec();
            for _ in 0..40 {
                let mut pos = vec![0; m];
                for (at, &i) in plan.order.iter().enumerate() {
                    pos[i] = at;
                }
                let (a, b) = (rng.random_range(0..m), rng.random_range(0..m));
                let i = plan.order[a];
                let mut delta = Delta::default();
                inc.routes(&p, &mut plan);
                let old: Vec<u32> = plan.groups[o[i]..o[i + 1]].to_vec();
                for &k in &old {
                    plan.take_out(&p, i, k, &mut delta);
                }
                let mut new = old.clone();
                if rng.random_bool(0.5) {
                    sampler.draw(&mut rng, &mut new);
                }
                let before = if a < b { b + 1 } else { b };
                for &k in &new {
                    plan.put_in(&p, i, k, before, &pos, &mut delta);
                }
                let was = plan.cost;
                let i = plan.order.remove(a);
                plan.order.insert(b, i);
                plan.groups[o[i]..o[i + 1]].copy_from_slice(&new);
                let now = inc.walk(&p, &mut plan, 0, f64::INFINITY, Regroup::NONE).unwrap();
                assert!((now.distance - was.distance - delta.distance).abs() < 1e-9, "round {round}: {now:?} {was:?} {delta:?}");
                if !delta.breaks_path {
                    intact += 1;
                    assert!(now.time >= was.time - 1e-9, "round {round}: the chain was whole, yet {now:?} after {was:?}");
                }
                inc.commit(&p, &mut plan, now);
            }
        }
        assert!(intact > 100, "too few moves kept the chain whole to check: {intact}");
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
