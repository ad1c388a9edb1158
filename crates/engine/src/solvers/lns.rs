//! `lns`, the default solver: the earliest-start construction, then simulated annealing over
//! `(order, groups)` whose neighbourhood mixes small moves with large ruin-and-recreate steps.
//!
//! Moves, drawn with fixed weights (see [`MOVES`]; ruin-and-recreate with `ruin_rate`):
//! - relocate one mission in the order (half the time within a window of nearby positions),
//!   swap two missions;
//! - change one drone of a group, exchange two drones between two missions;
//! - relocate a mission and give it the earliest-arriving group at its new place; regroup a
//!   short window of positions with the earliest-arriving groups;
//! - granular moves (as routing local search restricts moves to near neighbours): a mission
//!   moved right after one of its `predecessors` (the missions whose deliveries are nearest its
//!   pickup) with that mission's drones, alone or with up to `string_length - 1` next one-drone
//!   missions of its drone (or-opt); swapped with the mission its predecessor's drone flies
//!   next; 2-opt* between the routes of the two drones (their tails exchanged, reordering the
//!   one order where needed). With mu = 1, where `J` ignores when missions fly, a tail may
//!   also follow a head that ends later in the order, so two routes can merge into one (the
//!   distance optimum often flies few drones); with a time objective such a move serialises
//!   two routes and is rarely worth its evaluation (measured in `benchmarks/RESULTS.md`);
//! - ruin and recreate: remove 2..=`ruin_size` missions (random ones; a mission and its nearest
//!   neighbours by pickup; strings along drones' routes, as in SISR; or a run of the critical
//!   path, the chain of waits that sets `J_time`), and reinsert each (in random order, or larger
//!   groups first) at the best of: right after each of its nearest predecessors with their
//!   drones or the earliest-arriving ones, right before each of its nearest successors with
//!   their drones, and `ruin_candidates / 2` random positions with the earliest-arriving group
//!   there.
//!
//! Every move is judged against the Metropolis threshold, drawn before the move, in up to three
//! steps (see [`super::plan`]), each exact up to rounding and each cheaper than the next:
//! 1. relocations (not those that also regroup), swaps of missions that share no drone, drone
//!    changes, or-opt strings, and
//!    (with mu = 1) 2-opt* that moves no group mission in the order are first screened
//!    from the committed routes in O(group size): the change in `J_dist` is a sum of a few legs,
//!    and a move that leaves one longest chain of the plan whole cannot lower `J_time`, so when
//!    that bound already reaches the threshold the move is dropped (with mu = 1 the bound is
//!    `J` itself);
//! 2. the others are walked from the snapshot before the change to the first snapshot past it,
//!    and closed with the committed plan's tails (the cost of the unchanged rest as a function
//!    of where each drone stands and when it is free), abandoned as soon as `J` surely exceeds
//!    the threshold;
//! 3. a move that passes is walked to the end, so every committed cost is bit-identical to the
//!    evaluation's.
//!
//! Every 256 iterations the order is sorted by start time, which leaves the schedule as it is
//! but keeps missions near in time near in the order, so most moves span few positions.
//! The temperature falls geometrically from `start_temperature` to `end_temperature` (both in
//! units of `J / m` of the construction times `sqrt(100 / m)`) over the run: at each point the
//! share of the iteration budget that is spent, or without one the share of the time limit.
//! So a run that its iteration budget ends gives the same plan with or without a time limit;
//! one that a time limit ends first ends early, and hotter than planned.
//!
//! `chains` independent chains run side by side on up to `threads` threads. Every
//! `sync_every` iterations per chain they meet: the chain whose current plan is worst restarts
//! from the best plan found so far. Which chain runs on which thread never changes a result, so
//! with an iteration budget the result depends only on the seed and the parameters. (With only
//! a time limit the number of iterations, hence the result, depends on the machine.)
//!
//! One iteration is one move evaluated; iterations are counted over all chains.

use crate::nearest::nearest;
use super::plan::{earliest_start_plan, Delta, Incremental, Plan, Regroup, NO_MISSION};
use super::sampling::seeded;
use super::{within, Limits, Observer, Progress, SolveOutput, REPORT_INTERVAL};
use crate::evaluate::{Cost, Nothing, Recorder, Walk};
use crate::problem::{shown, Problem};
use crate::solution::Solution;
use rand::seq::{IndexedRandom, SliceRandom};
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, PartialEq)]
pub struct LnsParams {
    /// Iteration budget when neither a time nor an iteration limit is given; 0 means
    /// `5000 * m` (at least 500,000).
    pub iterations: u64,
    pub chains: usize,
    /// Threads the chains share; 0 means one per chain up to the machine's cores.
    pub threads: usize,
    pub sync_every: u64,
    pub start_temperature: f64,
    pub end_temperature: f64,
    /// Largest number of missions one ruin-and-recreate move removes.
    pub ruin_size: usize,
    /// Positions tried when reinserting one mission.
    pub ruin_candidates: usize,
    /// Share of iterations that are ruin-and-recreate moves.
    pub ruin_rate: f64,
    /// Longest run of positions one regroup move gives the earliest-arriving drones.
    pub regroup_window: usize,
    /// Most missions one string move (or-opt) carries along a route to a near predecessor.
    pub string_length: usize,
    /// Nearest predecessors (missions whose deliveries are nearest its pickup) after which a
    /// removed mission is tried back, each with their drones and with the earliest-arriving
    /// ones, and as many nearest successors (pickups nearest its delivery) before which it is
    /// tried with their drones, besides half of `ruin_candidates` random positions; 0: only
    /// `ruin_candidates` random positions, in random order (the recreate as first written).
    pub predecessors: usize,
    /// Whether some ruins remove strings along drones' routes (SISR).
    pub strings: bool,
    /// Whether some ruins remove a run of the critical path (the chain of waits that sets `J_time`).
    pub critical: bool,
}

impl Default for LnsParams {
    fn default() -> Self {
        LnsParams {
            iterations: 0,
            chains: 2,
            threads: 0,
            sync_every: 20_000,
            start_temperature: 0.2,
            end_temperature: 0.005,
            ruin_size: 8,
            ruin_candidates: 16,
            ruin_rate: 0.01,
            regroup_window: 8,
            string_length: 16,
            predecessors: 8,
            strings: true,
            critical: true,
        }
    }
}

/// Largest accepted temperature (in units of `J / m`).
const MAX_TEMPERATURE: f64 = 1e6;

impl LnsParams {
    pub fn validate(&self) -> Result<(), String> {
        // Upper ends keep memory (a plan per chain, `ruin_size` neighbours per mission) bounded.
        within("chains", self.chains, 1, 256)?;
        within("threads", self.threads, 0, 256)?;
        within("ruin_size", self.ruin_size, 2, 1000)?;
        within("ruin_candidates", self.ruin_candidates, 1, 100_000)?;
        within("regroup_window", self.regroup_window, 1, 1_000_000)?;
        within("string_length", self.string_length, 2, 1_000_000)?;
        within("predecessors", self.predecessors, 0, 1000)?;
        if self.sync_every == 0 {
            return Err("sync_every: must be at least 1".into());
        }
        // In units of J / m: beyond 1e6 every move is accepted anyway.
        for (name, v) in [("start_temperature", self.start_temperature), ("end_temperature", self.end_temperature)] {
            if !(v > 0.0 && v <= MAX_TEMPERATURE) {
                return Err(format!("{name}: must be a number in (0, 1e6], got {}", shown(v)));
            }
        }
        if self.end_temperature > self.start_temperature {
            return Err(format!(
                "end_temperature: must be at most start_temperature ({}), got {} (the temperature falls)",
                shown(self.start_temperature),
                shown(self.end_temperature)
            ));
        }
        if !(0.0..=1.0).contains(&self.ruin_rate) {
            return Err(format!("ruin_rate: must be in [0, 1], got {}", shown(self.ruin_rate)));
        }
        Ok(())
    }

    /// Refuses more chains than `MAX_CHAINS_BYTES` holds on this problem (256 chains of a
    /// 10,000-drone, 200,000-mission plan would take 40 GB). The default two always fit.
    pub fn check_memory(&self, p: &Problem) -> Result<(), String> {
        let per_chain = Incremental::chain_bytes(p);
        let bytes = per_chain * self.chains as u128;
        if bytes > MAX_CHAINS_BYTES {
            return Err(format!(
                "chains: {} chains of this problem's plans need about {} MB, more than the {} MB allowed; use at most {}",
                self.chains,
                bytes / 1_000_000,
                MAX_CHAINS_BYTES / 1_000_000,
                (MAX_CHAINS_BYTES / per_chain).max(1)
            ));
        }
        Ok(())
    }

    fn budget(&self, m: usize) -> u64 {
        if self.iterations > 0 {
            self.iterations
        } else {
            (5000u64.saturating_mul(m as u64)).max(500_000)
        }
    }
}

/// Memory the search's chains may take together.
pub const MAX_CHAINS_BYTES: u128 = 4_000_000_000;

#[derive(Debug, Clone, Copy)]
enum Move {
    Relocate,
    Swap,
    ChangeDrone,
    ExchangeDrones,
    RelocateRegroup,
    RegroupWindow,
    RelocateNear,
    StringNear,
    SwapNear,
    TailsNear,
    RuinRecreate,
}

/// What the committed routes tell of a move before it is walked (see [`Chain::screen`]).
enum Screen {
    /// It surely cannot beat the threshold.
    Pruned,
    /// It beats the threshold, and its `J` is known exactly.
    Known,
    /// Only a walk can tell.
    Unknown,
}

/// Weights of the small moves; ruin-and-recreate (costly, but it escapes local optima) has
/// its own rate.
const MOVES: [(Move, u32); 10] = [
    (Move::Relocate, 30),
    (Move::Swap, 12),
    (Move::ChangeDrone, 20),
    (Move::ExchangeDrones, 15),
    (Move::RelocateRegroup, 12),
    (Move::RegroupWindow, 6),
    (Move::RelocateNear, 30),
    (Move::SwapNear, 12),
    (Move::StringNear, 12),
    (Move::TailsNear, 12),
];

/// What the chains share while they run.
struct Shared {
    start: Instant,
    time_limit: Option<Duration>,
    planned: Option<u64>,
    chains: u64,
    stop: AtomicBool,
    /// Iterations finished by all chains, updated in batches (for progress only).
    done: AtomicU64,
    best_bits: AtomicU64,
}

impl Shared {
    /// The run must end now (its time is up, or the observer asked): checked inside the one
    /// long move, ruin and recreate, which can take seconds on a large instance with many
    /// candidate positions. Without a time limit or a stop request it never fires, so a run
    /// with an iteration budget stays deterministic.
    fn ending(&self) -> bool {
        self.stop.load(Ordering::Relaxed) || self.time_limit.is_some_and(|t| self.start.elapsed() >= t)
    }

    fn offer_best(&self, j: f64) {
        // Non-negative floats order like their bit patterns.
        self.best_bits.fetch_min(j.max(0.0).to_bits(), Ordering::Relaxed);
    }
}

/// The observer and when it last heard from us; only the calling thread reports.
struct Reporter<'o, 'a> {
    observer: &'o mut Observer<'a>,
    last: Instant,
}

struct Chain<'p> {
    p: &'p Problem,
    rng: Pcg64Mcg,
    inc: Incremental,
    current: Plan,
    best: (Solution, Cost, f64),
    history: Vec<(u64, f64, f64)>,
    /// Position of each mission in `current.order`.
    pos: Vec<usize>,
    slot_mission: Vec<usize>,
    neighbours: &'p [Vec<usize>],
    /// Per mission, the missions whose deliveries are nearest its pickup.
    predecessors: &'p [Vec<usize>],
    /// Per mission, the missions whose pickups are nearest its delivery.
    successors: &'p [Vec<usize>],
    scale: f64,
    params: &'p LnsParams,
    saved: Vec<u32>,
    saved_groups: Vec<u32>,
    saved_order: Vec<usize>,
    starts: Vec<f64>,
    mu: f64,
}

const CHECK_EVERY: u64 = 16;
/// Iterations between two sorts of the order by start time (see [`Chain::sort_by_start`]).
const SORT_EVERY: u64 = 256;

impl<'p> Chain<'p> {
    /// Runs `budget` iterations (fewer if told to stop); `base` is the run's iteration count
    /// when this epoch began. Returns the iterations done.
    fn run(&mut self, budget: u64, base: u64, shared: &Shared, mut reporter: Option<&mut Reporter<'_, '_>>) -> u64 {
        // Finite even for a huge J: an infinite start made the schedule NaN, which refused every move.
        // Positive, too: a tiny temperature times a tiny unit underflowed to 0, and 0 / 0 is NaN.
        let finite = |t: f64| t.clamp(f64::MIN_POSITIVE, f64::MAX / 4.0);
        let (t0, t1) = (finite(self.params.start_temperature * self.scale), finite(self.params.end_temperature * self.scale));
        let mut fraction = 0.0;
        let mut unreported = 0;
        let mut it = 0;
        let mut costly = false;
        while it < budget {
            // The clock is read every few cheap moves, and after every ruin-and-recreate (which can
            // take milliseconds on large instances), so time limits are kept closely.
            if it % CHECK_EVERY == 0 || costly {
                if shared.stop.load(Ordering::Relaxed) {
                    break;
                }
                let now = Instant::now();
                let elapsed = now - shared.start;
                if shared.time_limit.is_some_and(|t| elapsed >= t) {
                    shared.stop.store(true, Ordering::Relaxed);
                    break;
                }
                // An iteration budget sets the pace alone, so a run it ends is the same plan
                // whether or not a time limit was also given.
                let f = match (shared.planned, shared.time_limit) {
                    (Some(p), _) => (base + it * shared.chains) as f64 / p as f64,
                    (None, Some(t)) => elapsed.as_secs_f64() / t.as_secs_f64().max(1e-9),
                    (None, None) => 0.0,
                };
                fraction = f.min(1.0);
                shared.done.fetch_add(unreported, Ordering::Relaxed);
                unreported = 0;
                if let Some(Reporter { observer, last }) = reporter.as_deref_mut() {
                    if now - *last >= REPORT_INTERVAL {
                        *last = now;
                        let progress = Progress {
                            iteration: shared.done.load(Ordering::Relaxed),
                            planned: shared.planned,
                            elapsed: elapsed.as_secs_f64(),
                            best_cost: f64::from_bits(shared.best_bits.load(Ordering::Relaxed)),
                        };
                        if !observer(&progress) {
                            shared.stop.store(true, Ordering::Relaxed);
                            break;
                        }
                    }
                }
            }
            if it % SORT_EVERY == 0 {
                self.sort_by_start();
            }
            let temperature = t0 * (t1 / t0).powf(fraction);
            costly = self.iterate(temperature, shared);
            it += 1;
            unreported += 1;
            if self.current.j < self.best.2 {
                self.best = (
                    Solution { order: self.current.order.clone(), groups: self.current.groups.clone() },
                    self.current.cost,
                    self.current.j,
                );
                let at = base + it * shared.chains;
                self.history.push((at, shared.start.elapsed().as_secs_f64(), self.current.j));
                shared.offer_best(self.current.j);
            }
        }
        shared.done.fetch_add(unreported, Ordering::Relaxed);
        it
    }

    /// One move; returns whether it was a costly one (ruin and recreate).
    fn iterate(&mut self, temperature: f64, shared: &Shared) -> bool {
        let u: f64 = 1.0 - self.rng.random::<f64>(); // in (0, 1]
        let threshold = self.current.j - temperature * u.ln();
        let mut chosen = if self.rng.random_bool(self.params.ruin_rate) { Move::RuinRecreate } else { self.small_move() };
        let m = self.current.order.len();
        if m < 2 {
            chosen = Move::ChangeDrone; // one mission: there is no order to change
        }
        match chosen {
            Move::Relocate => self.relocate(threshold, false),
            Move::Swap => self.swap(threshold),
            Move::ChangeDrone => self.change_drone(threshold),
            Move::ExchangeDrones => self.exchange_drones(threshold),
            Move::RelocateRegroup => self.relocate(threshold, true),
            Move::RegroupWindow => self.regroup_window(threshold),
            Move::RelocateNear => self.relocate_near(threshold),
            Move::StringNear => self.string_near(threshold),
            Move::SwapNear => self.swap_near(threshold),
            Move::TailsNear => self.tails_near(threshold),
            Move::RuinRecreate => self.ruin_recreate(threshold, shared),
        }
        matches!(chosen, Move::RuinRecreate)
    }

    fn small_move(&mut self) -> Move {
        // Without predecessors the granular moves have no neighbours to work with.
        let moves = if self.params.predecessors > 0 { &MOVES[..] } else { &MOVES[..6] };
        let total: u32 = moves.iter().map(|m| m.1).sum();
        let mut r = self.rng.random_range(0..total);
        for &(mv, w) in moves {
            if r < w {
                return mv;
            }
            r -= w;
        }
        unreachable!("r < total")
    }

    /// What the committed routes tell of a move with this delta (see [`Plan::bound_after`]).
    fn screen(&self, delta: &Delta, threshold: f64) -> Screen {
        match self.current.bound_after(delta, self.mu) {
            Some(bound) if bound >= threshold => Screen::Pruned,
            // With mu = 1, J is J_dist and the bound is J itself (up to rounding).
            Some(_) if self.mu == 1.0 => Screen::Known,
            _ => Screen::Unknown,
        }
    }

    /// Evaluates the plan as changed in positions `from..to`; keeps it if it beats `threshold`.
    /// `known`: the screen already knows its `J` beats `threshold`, so only the exact walk is left.
    fn try_commit(&mut self, from: usize, to: usize, threshold: f64, regroup: Regroup, known: bool) -> bool {
        if !known {
            let Some(estimate) = self.inc.estimate(self.p, &mut self.current, from, to, threshold, regroup) else {
                return false;
            };
            if estimate.scalar(self.mu) >= threshold {
                return false;
            }
            if cfg!(debug_assertions) {
                let exact = self.inc.walk(self.p, &mut self.current, from, f64::INFINITY, Regroup::NONE).expect("no threshold");
                let (e, x) = (estimate.scalar(self.mu), exact.scalar(self.mu));
                assert!((e - x).abs() <= 1e-9 * (1.0 + x.abs()), "the estimate {estimate:?} is not the walk's {exact:?}");
            }
        }
        // The estimate's groups for `regroup` are in place: the exact walk keeps them.
        let exact = self.inc.walk(self.p, &mut self.current, from, f64::INFINITY, Regroup::NONE);
        match exact {
            Some(cost) if cost.scalar(self.mu) < threshold => {
                self.inc.commit_before(self.p, &mut self.current, cost, to);
                debug_assert_eq!(
                    cost,
                    crate::evaluate::Evaluator::new(self.p).cost(self.p, &self.current.order, &self.current.groups),
                    "incremental evaluation drifted"
                );
                true
            }
            _ => false,
        }
    }

    fn two_positions(&mut self, local: bool) -> (usize, usize) {
        let m = self.current.order.len();
        let a = self.rng.random_range(0..m);
        let b = if local {
            let w = (m / 10).max(2);
            let lo = a.saturating_sub(w);
            let hi = (a + w).min(m - 1);
            self.rng.random_range(lo..=hi)
        } else {
            self.rng.random_range(0..m)
        };
        if a == b {
            (a, if b + 1 < m { b + 1 } else { b - 1 })
        } else {
            (a, b)
        }
    }

    fn reposition(&mut self, lo: usize, hi: usize) {
        for at in lo..=hi {
            self.pos[self.current.order[at]] = at;
        }
    }

    fn relocate(&mut self, threshold: f64, regroup: bool) {
        let local = self.rng.random_bool(0.5);
        let (a, b) = self.two_positions(local);
        let mut known = false;
        if !regroup {
            // Its drones stay: each leaves its route at `a` and joins it at `b`.
            let i = self.current.order[a];
            let before = if a < b { b + 1 } else { b };
            let mut delta = Delta::default();
            let (lo, hi) = self.group_range(i);
            self.inc.routes(self.p, &mut self.current);
            for &k in &self.current.groups[lo..hi] {
                self.current.take_out(self.p, i, k, &mut delta);
                self.current.put_in(self.p, i, k, before, &self.pos, &mut delta);
            }
            match self.screen(&delta, threshold) {
                Screen::Pruned => return,
                s => known = matches!(s, Screen::Known),
            }
        }
        move_within(&mut self.current.order, a, b);
        let i = self.current.order[b];
        let (lo, hi) = self.group_range(i);
        if regroup {
            self.saved.clear();
            self.saved.extend_from_slice(&self.current.groups[lo..hi]);
        }
        let rg = if regroup { Regroup::at(b) } else { Regroup::NONE };
        if self.try_commit(a.min(b), a.max(b) + 1, threshold, rg, known) {
            self.reposition(a.min(b), a.max(b));
        } else {
            move_within(&mut self.current.order, b, a);
            if regroup {
                self.current.groups[lo..hi].copy_from_slice(&self.saved);
            }
        }
    }

    fn swap(&mut self, threshold: f64) {
        let local = self.rng.random_bool(0.5);
        let (a, b) = self.two_positions(local);
        let (i, j) = (self.current.order[a], self.current.order[b]);
        let ((ilo, ihi), (jlo, jhi)) = (self.group_range(i), self.group_range(j));
        let mut known = false;
        let g = &self.current.groups;
        if !g[ilo..ihi].iter().any(|k| g[jlo..jhi].contains(k)) {
            // No drone flies both: each mission's drones only see it move.
            self.inc.routes(self.p, &mut self.current);
            let g = &self.current.groups;
            let mut delta = Delta::default();
            for (x, at, (lo, hi)) in [(i, b, (ilo, ihi)), (j, a, (jlo, jhi))] {
                for &k in &g[lo..hi] {
                    self.current.take_out(self.p, x, k, &mut delta);
                    self.current.put_in(self.p, x, k, at, &self.pos, &mut delta);
                }
            }
            match self.screen(&delta, threshold) {
                Screen::Pruned => return,
                s => known = matches!(s, Screen::Known),
            }
        }
        self.current.order.swap(a, b);
        if self.try_commit(a.min(b), a.max(b) + 1, threshold, Regroup::NONE, known) {
            self.reposition(a.min(b), a.max(b));
        } else {
            self.current.order.swap(a, b);
        }
    }

    fn group_range(&self, i: usize) -> (usize, usize) {
        let o = self.p.offsets();
        (o[i], o[i + 1])
    }

    fn change_drone(&mut self, threshold: f64) {
        let n = self.p.num_drones();
        let slot = self.rng.random_range(0..self.slot_mission.len());
        let i = self.slot_mission[slot];
        let (lo, hi) = self.group_range(i);
        if hi - lo == n {
            return; // every drone flies this mission: nothing to change
        }
        let k = loop {
            let k = self.rng.random_range(0..n as u32);
            if !self.current.groups[lo..hi].contains(&k) {
                break k;
            }
        };
        let mut delta = Delta::default();
        self.inc.routes(self.p, &mut self.current);
        self.current.take_out(self.p, i, self.current.groups[slot], &mut delta);
        self.current.put_in(self.p, i, k, self.pos[i], &self.pos, &mut delta);
        let screen = self.screen(&delta, threshold);
        if matches!(screen, Screen::Pruned) {
            return;
        }
        let old = std::mem::replace(&mut self.current.groups[slot], k);
        if !self.try_commit(self.pos[i], self.pos[i] + 1, threshold, Regroup::NONE, matches!(screen, Screen::Known)) {
            self.current.groups[slot] = old;
        }
    }

    fn exchange_drones(&mut self, threshold: f64) {
        let g = &self.current.groups;
        for _ in 0..8 {
            let s1 = self.rng.random_range(0..g.len());
            let s2 = self.rng.random_range(0..g.len());
            let (i, j) = (self.slot_mission[s1], self.slot_mission[s2]);
            let (d1, d2) = (g[s1], g[s2]);
            let (gi, gj) = (self.group_range(i), self.group_range(j));
            if i == j || d1 == d2 || g[gj.0..gj.1].contains(&d1) || g[gi.0..gi.1].contains(&d2) {
                continue;
            }
            self.current.groups.swap(s1, s2);
            if !self.try_commit(self.pos[i].min(self.pos[j]), self.pos[i].max(self.pos[j]) + 1, threshold, Regroup::NONE, false) {
                self.current.groups.swap(s1, s2);
            }
            return;
        }
    }

    fn regroup_window(&mut self, threshold: f64) {
        let m = self.current.order.len();
        let a = self.rng.random_range(0..m);
        let b = (a + self.rng.random_range(1..=self.params.regroup_window)).min(m);
        self.saved.clear();
        self.saved.extend_from_slice(&self.current.groups);
        if !self.try_commit(a, b, threshold, Regroup { from: a, to: b }, false) {
            self.current.groups.copy_from_slice(&self.saved);
        }
    }

    /// A random mission and one of its nearest predecessors (`None` when it has none).
    fn near_pair(&mut self) -> Option<(usize, usize)> {
        let m = self.current.order.len();
        let i = self.current.order[self.rng.random_range(0..m)];
        let j = *self.predecessors[i].choose(&mut self.rng)?;
        Some((i, j))
    }

    /// Moves a mission right after one of its nearest predecessors, with that mission's drones
    /// (`inherit`): the granular relocate of routing local search, on the plan's one order.
    fn relocate_near(&mut self, threshold: f64) {
        let Some((i, j)) = self.near_pair() else { return };
        let (a, pj) = (self.pos[i], self.pos[j]);
        let b = if pj < a { pj + 1 } else { pj };
        let (lo, hi) = self.group_range(i);
        self.saved_groups.clear();
        self.saved_groups.extend_from_slice(&self.current.groups[lo..hi]);
        let mut delta = Delta::default();
        self.inc.routes(self.p, &mut self.current);
        for &k in &self.saved_groups {
            self.current.take_out(self.p, i, k, &mut delta);
        }
        let mut groups = std::mem::take(&mut self.current.groups);
        self.inherit(i, j, &mut groups);
        self.current.groups = groups;
        for &k in &self.current.groups[lo..hi] {
            self.current.put_in(self.p, i, k, pj + 1, &self.pos, &mut delta);
        }
        let screen = self.screen(&delta, threshold);
        if matches!(screen, Screen::Pruned) {
            self.current.groups[lo..hi].copy_from_slice(&self.saved_groups);
            return;
        }
        move_within(&mut self.current.order, a, b);
        if self.try_commit(a.min(b), a.max(b) + 1, threshold, Regroup::NONE, matches!(screen, Screen::Known)) {
            self.reposition(a.min(b), a.max(b));
        } else {
            move_within(&mut self.current.order, b, a);
            self.current.groups[lo..hi].copy_from_slice(&self.saved_groups);
        }
    }

    /// Or-opt: a one-drone mission and the next ones its drone flies (one-drone missions too; in
    /// all 2 to `string_length`, drawn uniformly) move together right after a near predecessor
    /// of the first, to one of its drones. Strings up to 16 instead of 3 were 0.2-0.3% better at
    /// (8, 100) with mu = 0.2 and mu = 1 (see `benchmarks/RESULTS.md`).
    fn string_near(&mut self, threshold: f64) {
        let Some((i, j)) = self.near_pair() else { return };
        let (ilo, ihi) = self.group_range(i);
        if ihi - ilo != 1 {
            return;
        }
        let k = self.current.groups[ilo];
        let length = self.rng.random_range(2..=self.params.string_length);
        let offsets = self.p.offsets();
        let mut string = vec![i];
        for &x in &self.current.order[self.pos[i] + 1..] {
            if string.len() == length {
                break;
            }
            let g = &self.current.groups[offsets[x]..offsets[x + 1]];
            if g.contains(&k) {
                if g.len() != 1 || x == j {
                    break;
                }
                string.push(x);
            }
        }
        if string.len() < 2 {
            return;
        }
        let (jlo, jhi) = self.group_range(j);
        let d = self.current.groups[self.rng.random_range(jlo..jhi)];
        // Screened from the routes: the string is a run of k's route, of one-drone missions, so
        // only the legs at its ends and after j change.
        self.inc.routes(self.p, &mut self.current);
        let mut delta = Delta::default();
        let (s0, s1) = (string[0], *string.last().unwrap());
        self.current.take_out_run(self.p, &string, k, &mut delta);
        let after_j = match self.current.next_in_route(self.p, j, d) {
            x if x == s0 as u32 => self.current.next_in_route(self.p, s1, k),
            x => x,
        };
        self.current.put_run_between(self.p, (s0, s1), d, (j as u32, after_j), &mut delta);
        let known = match self.screen(&delta, threshold) {
            Screen::Pruned => return,
            s => matches!(s, Screen::Known),
        };
        let (first, last, pj) = (self.pos[s0], self.pos[s1], self.pos[j]);
        let (lo, hi) = (first.min(pj + 1), last.max(pj));
        self.saved_order.clear();
        self.saved_order.extend_from_slice(&self.current.order[lo..=hi]);
        let mut segment: Vec<usize> = self.saved_order.iter().copied().filter(|x| !string.contains(x)).collect();
        let at = segment.iter().position(|&x| x == j).map_or(0, |p| p + 1);
        segment.splice(at..at, string.iter().copied());
        self.current.order[lo..=hi].copy_from_slice(&segment);
        for &x in &string {
            self.current.groups[offsets[x]] = d;
        }
        if cfg!(debug_assertions) {
            let (was, now) = (self.current.cost, self.inc.walk(self.p, &mut self.current, lo, f64::INFINITY, Regroup::NONE).expect("no threshold"));
            assert!((now.distance - was.distance - delta.distance).abs() <= 1e-9 * (1.0 + now.distance), "{now:?} after {was:?}, {delta:?}");
            assert!(delta.breaks_path || now.time >= was.time - 1e-9 * (1.0 + now.time), "the chain was whole, yet {now:?} after {was:?}");
        }
        if self.try_commit(lo, hi + 1, threshold, Regroup::NONE, known) {
            self.reposition(lo, hi);
        } else {
            self.current.order[lo..=hi].copy_from_slice(&self.saved_order);
            for &x in &string {
                self.current.groups[offsets[x]] = k;
            }
        }
    }

    /// Swaps a mission with the mission its predecessor's drone flies next (positions and, for
    /// equal group sizes, drones): the mission then follows its predecessor on that route.
    fn swap_near(&mut self, threshold: f64) {
        let Some((i, j)) = self.near_pair() else { return };
        let (jlo, jhi) = self.group_range(j);
        let k = self.current.groups[self.rng.random_range(jlo..jhi)];
        let Some(next) = self.current.order[self.pos[j] + 1..].iter().copied().find(|&x| {
            let (lo, hi) = self.group_range(x);
            self.current.groups[lo..hi].contains(&k)
        }) else {
            return;
        };
        if next == i {
            return;
        }
        let ((ilo, ihi), (nlo, nhi)) = (self.group_range(i), self.group_range(next));
        let (a, b) = (self.pos[i], self.pos[next]);
        self.current.order.swap(a, b);
        let same = ihi - ilo == nhi - nlo;
        if same {
            for t in 0..ihi - ilo {
                self.current.groups.swap(ilo + t, nlo + t);
            }
        }
        if self.try_commit(a.min(b), a.max(b) + 1, threshold, Regroup::NONE, false) {
            self.reposition(a.min(b), a.max(b));
        } else {
            self.current.order.swap(a, b);
            if same {
                for t in 0..ihi - ilo {
                    self.current.groups.swap(ilo + t, nlo + t);
                }
            }
        }
    }

    /// 2-opt* between two drones' routes: a mission `i` (drone `b`) and a near predecessor `j`
    /// (drone `a`) before it; `a` flies `j` then `i` and the rest of `b`'s route, `b` takes the
    /// rest of `a`'s. Where `a`'s rest begins before `b`'s head ends, those missions of `a` move
    /// in the order to just after `b`'s head (which keeps both new routes in order). Not when a
    /// mission of a tail already has the other drone.
    fn tails_near(&mut self, threshold: f64) {
        let Some((i, j)) = self.near_pair() else { return };
        let (ilo, ihi) = self.group_range(i);
        let (jlo, jhi) = self.group_range(j);
        let b = self.current.groups[self.rng.random_range(ilo..ihi)];
        let a = self.current.groups[self.rng.random_range(jlo..jhi)];
        let (pi, pj) = (self.pos[i], self.pos[j]);
        if a == b || (pj >= pi && self.mu < 1.0) {
            return;
        }
        let flies = |x: usize, k: u32, g: &[u32], o: &[usize]| g[o[x]..o[x + 1]].contains(&k);
        let offsets = self.p.offsets();
        let order = &self.current.order;
        let groups = &self.current.groups;
        let b_head_last = order[..pi].iter().rposition(|&x| flies(x, b, groups, offsets));
        let a_tail: Vec<usize> = order[pj + 1..].iter().copied().filter(|&x| flies(x, a, groups, offsets)).collect();
        let b_tail: Vec<usize> = order[pi..].iter().copied().filter(|&x| flies(x, b, groups, offsets)).collect();
        if a_tail.iter().any(|&x| flies(x, b, groups, offsets)) || b_tail.iter().any(|&x| flies(x, a, groups, offsets)) {
            return;
        }
        // a flies its head to j, then b's tail from i; b its head, then a's tail. Where a tail
        // starts before the head it now follows, its missions move (in their order) right after
        // that head's last mission: positions lo..=hi are reordered.
        let lo = pi.min(a_tail.first().map_or(usize::MAX, |&x| self.pos[x]));
        let a_after = b_head_last.filter(|&h| a_tail.first().is_some_and(|&x| self.pos[x] < h));
        let b_after = Some(pj).filter(|&h| h > pi);
        let hi = a_after.max(b_after);
        let key = |x: usize| self.exchange_key(x, (a, b), (pi, pj), (a_after, b_after));
        // The screen sees the routes of `a` and `b` only: a group mission moved in the order
        // may also change the order of its other drones' missions. It runs with mu = 1 only,
        // where it is the whole evaluation; with a time objective an exchange mostly breaks
        // the longest chain, and the routes it needs cost more than it saves (5-10% slower).
        let moved_group = || hi.is_some_and(|hi| order[lo..=hi].iter().any(|&x| key(x) % 2 == 1 && self.p.required(x) > 1));
        let mut known = false;
        let mut screened = None;
        if self.mu == 1.0 && !moved_group() {
            self.inc.routes(self.p, &mut self.current);
            let mut delta = Delta::default();
            let last = |tail: &[usize], or: u32| tail.last().map_or(or, |&x| x as u32);
            let af = a_tail.first().map_or(NO_MISSION, |&x| x as u32);
            let bh = b_head_last.map_or(NO_MISSION, |h| self.current.order[h] as u32);
            let ends = ((a, j as u32, af, last(&a_tail, j as u32)), (b, bh, i as u32, last(&b_tail, i as u32)));
            self.current.exchange_tails(self.p, ends.0, ends.1, &mut delta);
            match self.screen(&delta, threshold) {
                Screen::Pruned => return,
                s => known = matches!(s, Screen::Known),
            }
            screened = Some(delta);
        }
        if let Some(hi) = hi {
            self.saved_order.clear();
            self.saved_order.extend_from_slice(&self.current.order[lo..=hi]);
            let mut new = self.saved_order.clone();
            new.sort_by_cached_key(|&x| self.exchange_key(x, (a, b), (pi, pj), (a_after, b_after)));
            self.current.order[lo..=hi].copy_from_slice(&new);
        }
        let swap_drone = |groups: &mut [u32], tail: &[usize], from: u32, to: u32| {
            for &x in tail {
                for d in &mut groups[offsets[x]..offsets[x + 1]] {
                    if *d == from {
                        *d = to;
                    }
                }
            }
        };
        swap_drone(&mut self.current.groups, &a_tail, a, b);
        swap_drone(&mut self.current.groups, &b_tail, b, a);
        if let (true, Some(d)) = (cfg!(debug_assertions), &screened) {
            let (was, now) = (self.current.cost, self.inc.walk(self.p, &mut self.current, lo, f64::INFINITY, Regroup::NONE).expect("no threshold"));
            assert!((now.distance - was.distance - d.distance).abs() <= 1e-9 * (1.0 + now.distance), "{now:?} after {was:?}, {d:?}");
            assert!(d.breaks_path || now.time >= was.time - 1e-9 * (1.0 + now.time), "the chain was whole, yet {now:?} after {was:?}");
        }
        if self.try_commit(lo, self.current.order.len(), threshold, Regroup::NONE, known) {
            if let Some(hi) = hi {
                self.reposition(lo, hi);
            }
        } else {
            swap_drone(&mut self.current.groups, &a_tail, b, a);
            swap_drone(&mut self.current.groups, &b_tail, a, b);
            if let Some(hi) = hi {
                self.current.order[lo..=hi].copy_from_slice(&self.saved_order);
            }
        }
    }

    /// Twice the position a mission takes in the order when drones `a` (flying `j` at `pj`) and
    /// `b` (flying `i` at `pi`) exchange tails, plus one if it moves to right after the head it
    /// now follows (`a_after`, `b_after`: that head's last position, if a tail starts before it).
    fn exchange_key(&self, x: usize, (a, b): (u32, u32), (pi, pj): (usize, usize), (a_after, b_after): (Option<usize>, Option<usize>)) -> usize {
        let o = self.p.offsets();
        let flies = |k: u32| self.current.groups[o[x]..o[x + 1]].contains(&k);
        let at = self.pos[x];
        match (a_after, b_after) {
            (Some(h), _) if at < h && at > pj && flies(a) => 2 * h + 1,
            (_, Some(h)) if at < h && at >= pi && flies(b) => 2 * h + 1,
            _ => 2 * at,
        }
    }

    fn ruin_recreate(&mut self, threshold: f64, shared: &Shared) {
        let m = self.current.order.len();
        let q = self.rng.random_range(2..=self.params.ruin_size.min(m));
        let kinds = 2 + u32::from(self.params.strings) + u32::from(self.params.critical);
        let removed = match self.rng.random_range(0..kinds) {
            0 => self.current.order.choose_multiple(&mut self.rng, q).copied().collect(),
            1 => {
                let seed = self.rng.random_range(0..m);
                std::iter::once(seed).chain(self.neighbours[seed].iter().copied()).take(q).collect()
            }
            2 if self.params.strings => self.strings(q),
            _ => self.critical(q),
        };
        self.recreate(removed, threshold, shared);
    }

    /// Takes `removed` out of the plan and puts each back at the best of its candidate places;
    /// keeps the result if it beats `threshold`.
    fn recreate(&mut self, removed: Vec<usize>, threshold: f64, shared: &Shared) {
        let p = self.p;
        let m = self.current.order.len();
        let mut trial = self.current.clone();
        let mut gone = vec![false; p.num_missions()];
        for &i in &removed {
            gone[i] = true;
        }
        // Nothing before the first removed mission moves, so the walk starts there.
        let first = removed.iter().map(|&i| self.pos[i]).min().unwrap_or(0);
        trial.order.retain(|&i| !gone[i]);
        let cost = self.inc.walk(p, &mut trial, first, f64::INFINITY, Regroup::NONE).expect("no threshold");
        self.inc.commit(p, &mut trial, cost);
        // Where each mission stands in `trial.order` (stale for those not yet back).
        let mut at_of = vec![usize::MAX; p.num_missions()];
        for (at, &i) in trial.order.iter().enumerate() {
            at_of[i] = at;
        }
        let mut todo = removed;
        todo.shuffle(&mut self.rng);
        if self.params.predecessors > 0 && self.rng.random_bool(0.5) {
            // Larger groups first: they are the hardest to fit once the others are back.
            todo.sort_by_key(|&i| std::cmp::Reverse(p.required(i)));
        }
        let mut candidates: Vec<(usize, Option<usize>)> = Vec::new();
        let mut saved: Vec<u32> = Vec::new();
        for &i in &todo {
            let len = trial.order.len();
            let (lo, hi) = self.group_range(i);
            self.candidates(i, len, &gone, &at_of, &mut candidates);
            let mut best = (f64::INFINITY, usize::MAX, None);
            for (tried, &(at, after)) in candidates.iter().enumerate() {
                if tried % 32 == 0 && shared.ending() {
                    return; // the move is abandoned; the current plan stands
                }
                trial.order.insert(at, i);
                let regroup = match after {
                    Some(j) => {
                        self.inherit(i, j, &mut trial.groups);
                        Regroup::NONE
                    }
                    None => Regroup::at(at),
                };
                if let Some(c) = self.inc.estimate(p, &mut trial, at, at + 1, best.0, regroup) {
                    let j = c.scalar(self.mu);
                    if j < best.0 {
                        saved.clear();
                        saved.extend_from_slice(&trial.groups[lo..hi]);
                        best = (j, at, after);
                    }
                }
                trial.order.remove(at);
            }
            let (at, regroup) = if best.1 == usize::MAX {
                (candidates[0].0, Regroup::at(candidates[0].0))
            } else {
                trial.groups[lo..hi].copy_from_slice(&saved);
                (best.1, Regroup::NONE)
            };
            trial.order.insert(at, i);
            // A walk gives up only once its cost reaches the limit; every cost is finite (the
            // problem's accepted ranges), so with an infinite limit it always finishes.
            let cost = self.inc.walk(p, &mut trial, at, f64::INFINITY, regroup).expect("no threshold");
            self.inc.commit_before(p, &mut trial, cost, at + 1);
            gone[i] = false;
            for (k, &j) in trial.order.iter().enumerate().skip(at) {
                at_of[j] = k;
            }
        }
        if trial.j < threshold {
            self.current = trial;
            self.reposition(0, m - 1);
        }
    }

    /// Where to try mission `i` back in a plan of `len` missions: right after each of its
    /// nearest predecessors still in the plan (a mission whose delivery is near `i`'s pickup),
    /// once with that mission's drones and once with the earliest-arriving ones; right before
    /// each of its nearest successors (pickup near `i`'s delivery) with that mission's drones;
    /// and up to half of `ruin_candidates` positions at random, with the earliest-arriving drones.
    fn candidates(&mut self, i: usize, len: usize, gone: &[bool], at_of: &[usize], out: &mut Vec<(usize, Option<usize>)>) {
        out.clear();
        // Without predecessors (the recreate as first written), all `ruin_candidates` are random.
        let random = if self.params.predecessors == 0 { self.params.ruin_candidates } else { (self.params.ruin_candidates / 2).max(1) };
        for &j in &self.predecessors[i] {
            if !gone[j] {
                out.push((at_of[j] + 1, Some(j)));
                out.push((at_of[j] + 1, None));
            }
        }
        for &l in &self.successors[i] {
            if !gone[l] {
                out.push((at_of[l], Some(l)));
            }
        }
        if len < random {
            out.extend((0..=len).map(|at| (at, None)));
        } else {
            out.extend((0..random).map(|_| (self.rng.random_range(0..=len), None)));
        }
        out.sort_unstable();
        out.dedup();
    }

    /// Gives mission `i` drones of mission `j`: a random `c_i` of them, or all of them and then
    /// its own (else the lowest-numbered others) when `i` needs more.
    fn inherit(&mut self, i: usize, j: usize, groups: &mut [u32]) {
        let ((lo, hi), (jlo, jhi)) = (self.group_range(i), self.group_range(j));
        let c = hi - lo;
        self.saved.clear();
        self.saved.extend_from_slice(&groups[jlo..jhi]);
        if self.saved.len() > c {
            self.saved.shuffle(&mut self.rng);
            self.saved.truncate(c);
        }
        // More are needed: its own drones first, then the lowest-numbered others.
        for &d in &groups[lo..hi] {
            if self.saved.len() < c && !self.saved.contains(&d) {
                self.saved.push(d);
            }
        }
        let mut k = 0;
        while self.saved.len() < c {
            if !self.saved.contains(&k) {
                self.saved.push(k);
            }
            k += 1;
        }
        self.saved.sort_unstable();
        groups[lo..hi].copy_from_slice(&self.saved);
    }

    /// Sorts the order by start time (ties kept in order). A drone's next mission never starts
    /// before its previous one, so every drone flies the same missions in the same order: the
    /// plan's schedule is unchanged. What changes is that missions near in time are near in
    /// the order, so a move between them spans few positions and is cheap to evaluate.
    fn sort_by_start(&mut self) {
        let p = self.p;
        let mut starts = Starts(std::mem::take(&mut self.starts));
        starts.0.resize(p.num_missions(), 0.0);
        let mut walk = Walk::new(p);
        let offsets = p.offsets();
        for &i in &self.current.order {
            let (lo, hi) = (offsets[i], offsets[i + 1]);
            walk.step(p, i, lo, &self.current.groups[lo..hi], &mut starts);
        }
        let order = &mut self.current.order;
        if !order.is_sorted_by(|&a, &b| starts.0[a] <= starts.0[b]) {
            order.sort_by(|&a, &b| starts.0[a].total_cmp(&starts.0[b]));
            self.inc.rebuild(p, &mut self.current);
            let m = self.current.order.len();
            self.reposition(0, m - 1);
        }
        self.starts = starts.0;
    }

    /// Up to `q` consecutive missions of the critical path: the chain of missions, each waiting
    /// for the last arrival of its group, that ends at the drone home last (`J_time`).
    fn critical(&mut self, q: usize) -> Vec<usize> {
        let p = self.p;
        let mut last = Latest { slot_drone: vec![u32::MAX; p.num_missions()], best: 0.0 };
        let mut walk = Walk::new(p);
        let offsets = p.offsets();
        // Per drone, the mission it flew before each slot's (usize::MAX: none).
        let mut before = vec![usize::MAX; p.group_slots()];
        let mut previous = vec![usize::MAX; p.num_drones()];
        for &i in &self.current.order {
            let (lo, hi) = (offsets[i], offsets[i + 1]);
            last.best = f64::NEG_INFINITY;
            walk.step(p, i, lo, &self.current.groups[lo..hi], &mut last);
            for (slot, &k) in (lo..hi).zip(&self.current.groups[lo..hi]) {
                before[slot] = previous[k as usize];
                previous[k as usize] = i;
            }
        }
        walk.finish(p, &mut Nothing);
        let home_last = (0..p.num_drones()).max_by(|&a, &b| walk.drones[a].free.total_cmp(&walk.drones[b].free)).unwrap_or(0);
        let mut chain = Vec::new();
        let mut at = previous[home_last];
        while at != usize::MAX && chain.len() < p.num_missions() {
            chain.push(at);
            let k = last.slot_drone[at];
            let slot = (offsets[at]..offsets[at + 1]).find(|&s| self.current.groups[s] == k).expect("the last to arrive flies it");
            at = before[slot];
        }
        if chain.len() <= q {
            return chain;
        }
        let first = self.rng.random_range(0..=chain.len() - q);
        chain[first..first + q].to_vec()
    }

    /// About `q` missions in strings along the drones' routes (as in SISR, Christiaens and
    /// Vanden Berghe 2020): around a random mission and its nearest neighbours by pickup, each
    /// time a run of consecutive missions of one drone flying it.
    fn strings(&mut self, q: usize) -> Vec<usize> {
        let p = self.p;
        let mut routes: Vec<Vec<usize>> = vec![Vec::new(); p.num_drones()];
        for &i in &self.current.order {
            let (lo, hi) = self.group_range(i);
            for &k in &self.current.groups[lo..hi] {
                routes[k as usize].push(i);
            }
        }
        let seed = self.rng.random_range(0..self.current.order.len());
        let mut out: Vec<usize> = Vec::with_capacity(q);
        let longest = q.div_ceil(2).max(1);
        for r in std::iter::once(seed).chain(self.neighbours[seed].iter().copied()) {
            if out.len() >= q {
                break;
            }
            if out.contains(&r) {
                continue;
            }
            let (lo, hi) = self.group_range(r);
            let k = self.current.groups[self.rng.random_range(lo..hi)] as usize;
            let route = &routes[k];
            let at = route.iter().position(|&x| x == r).expect("a mission is on its drones' routes");
            let length = self.rng.random_range(1..=longest.min(route.len()).min(q - out.len()));
            let first = self.rng.random_range(at.saturating_sub(length - 1)..=at.min(route.len() - length));
            for &x in &route[first..first + length] {
                if !out.contains(&x) {
                    out.push(x);
                }
            }
        }
        out
    }
}

/// Records, for each mission, the drone of its group that arrives last (the one it waits for).
struct Latest {
    slot_drone: Vec<u32>,
    best: f64,
}

impl Recorder for Latest {
    fn arrival(&mut self, mission: usize, _slot: usize, drone: usize, _leg: f64, time: f64) {
        if time > self.best {
            self.best = time;
            self.slot_drone[mission] = drone as u32;
        }
    }
}

/// Records each mission's start.
struct Starts(Vec<f64>);

impl Recorder for Starts {
    fn mission(&mut self, mission: usize, start: f64, _end: f64) {
        self.0[mission] = start;
    }
}

/// Moves the entry at `from` to `to`, shifting those between.
fn move_within(order: &mut [usize], from: usize, to: usize) {
    if from < to {
        order[from..=to].rotate_left(1);
    } else {
        order[to..=from].rotate_right(1);
    }
}

/// Each mission's `k` nearest other missions by pickup distance (ties to the lower index), for
/// related removal.
fn pickup_neighbours(p: &Problem, k: usize) -> Vec<Vec<usize>> {
    nearest(p.pickups(), p.pickups(), k)
}

/// The neighbours as first computed, by sorting all others (for tests).
#[cfg(test)]
fn pickup_neighbours_by_sorting(p: &Problem, k: usize) -> Vec<Vec<usize>> {
    let m = p.num_missions();
    let x = p.pickups();
    (0..m)
        .map(|i| {
            let mut others: Vec<usize> = (0..m).filter(|&j| j != i).collect();
            others.sort_by(|&a, &b| crate::problem::distance(x[i], x[a]).total_cmp(&crate::problem::distance(x[i], x[b])).then(a.cmp(&b)));
            others.truncate(k);
            others
        })
        .collect()
}

pub fn solve(
    problem: &Problem,
    params: &LnsParams,
    mu: f64,
    seed: u64,
    limits: Limits,
    observer: Option<&mut Observer<'_>>,
) -> SolveOutput {
    solve_since(Instant::now(), problem, params, mu, seed, limits, observer)
}

/// [`solve`] with its clock started at `start` (a test starts it in the past).
fn solve_since(
    start: Instant,
    problem: &Problem,
    params: &LnsParams,
    mu: f64,
    seed: u64,
    limits: Limits,
    observer: Option<&mut Observer<'_>>,
) -> SolveOutput {
    let m = problem.num_missions();
    let planned = limits.max_iterations.or(if limits.time_limit.is_none() { Some(params.budget(m)) } else { None });
    let mut reporter = observer.map(|observer| Reporter { observer, last: start });
    // The construction reports (with no plan yet: J infinite) and honours the limits too, so
    // a large instance shows progress and stops on time.
    let mut halted = false;
    let initial = earliest_start_plan(problem, &mut || {
        let now = Instant::now();
        if limits.time_limit.is_some_and(|t| now - start >= t) {
            halted = true;
        } else if let Some(Reporter { observer, last }) = reporter.as_mut() {
            if now - *last >= REPORT_INTERVAL {
                *last = now;
                let progress = Progress { iteration: 0, planned, elapsed: (now - start).as_secs_f64(), best_cost: f64::INFINITY };
                halted = !observer(&progress);
            }
        }
        !halted
    });
    let mut inc = Incremental::new(problem, mu);
    let plan = inc.plan(problem, initial.clone());
    let first = (initial, plan.cost, plan.j);
    let mut history = vec![(0, start.elapsed().as_secs_f64(), plan.j)];
    if m == 0 || halted {
        let elapsed = start.elapsed().as_secs_f64();
        return SolveOutput { solution: first.0, cost: first.1, iterations: 0, elapsed, history, stopped_early: halted };
    }
    let neighbours = pickup_neighbours(problem, params.ruin_size);
    let predecessors = nearest(problem.deliveries(), problem.pickups(), params.predecessors);
    let successors = nearest(problem.pickups(), problem.deliveries(), params.predecessors);
    let slot_mission: Vec<usize> = (0..m).flat_map(|i| std::iter::repeat_n(i, problem.required(i))).collect();
    // Larger instances want cooler runs than J / m alone gives (measured at 5 s: start 0.08
    // instead of 0.2 was 0.4% better at m = 300 and 1% worse at m = 60 and 100), hence the
    // factor sqrt(100 / m), 1 at m = 100.
    let scale = (plan.j / m as f64).max(1e-9) * (100.0 / m as f64).sqrt();
    let mut pos = vec![0; m];
    for (at, &i) in plan.order.iter().enumerate() {
        pos[i] = at;
    }
    // Each chain holds a plan with its snapshots (16 MB at n = 10,000, m = 2,000): building
    // many of them takes seconds, so no more are built once the time is up.
    let time_is_up = || limits.time_limit.is_some_and(|t| start.elapsed() >= t);
    let mut chains: Vec<Chain> = (0..params.chains)
        .take_while(|&c| c == 0 || !time_is_up())
        .map(|c| Chain {
            p: problem,
            rng: seeded(seed ^ (c as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)),
            inc: inc.clone(),
            current: plan.clone(),
            best: first.clone(),
            history: Vec::new(),
            pos: pos.clone(),
            slot_mission: slot_mission.clone(),
            neighbours: &neighbours,
            predecessors: &predecessors,
            successors: &successors,
            scale,
            params,
            saved: Vec::new(),
            saved_groups: Vec::new(),
            saved_order: Vec::new(),
            starts: Vec::new(),
            mu,
        })
        .collect();
    let shared = Shared {
        start,
        time_limit: limits.time_limit,
        planned,
        chains: chains.len() as u64,
        stop: AtomicBool::new(false),
        done: AtomicU64::new(0),
        best_bits: AtomicU64::new(plan.j.max(0.0).to_bits()),
    };
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let threads = if params.threads == 0 { chains.len().min(cores) } else { params.threads.min(chains.len()) };
    let mut done = 0u64;
    let per_chain = params.sync_every;
    loop {
        if shared.stop.load(Ordering::Relaxed) || planned.is_some_and(|p| done >= p) {
            break;
        }
        let chains_n = chains.len() as u64;
        // Saturating: a huge `sync_every` means chains that never meet, not an epoch of 0
        // iterations (which wrapped and spun forever, deaf to the clock).
        let epoch = planned.map_or(per_chain.saturating_mul(chains_n), |p| (p - done).min(per_chain.saturating_mul(chains_n)));
        let share = |c: usize| epoch / chains_n + u64::from((c as u64) < epoch % chains_n);
        let base = done;
        let mut buckets: Vec<Vec<(usize, &mut Chain)>> = (0..threads).map(|_| Vec::new()).collect();
        for (c, ch) in chains.iter_mut().enumerate() {
            buckets[c % threads].push((c, ch));
        }
        let mut own = buckets.remove(0);
        let shared_ref = &shared;
        let ran: u64 = std::thread::scope(|s| {
            let handles: Vec<_> = buckets
                .into_iter()
                .map(|bucket| {
                    s.spawn(move || bucket.into_iter().map(|(c, ch)| ch.run(share(c), base, shared_ref, None)).sum::<u64>())
                })
                .collect();
            let mut sum: u64 = own.iter_mut().map(|(c, ch)| ch.run(share(*c), base, shared_ref, reporter.as_mut())).sum();
            for h in handles {
                sum += h.join().expect("an lns chain panicked");
            }
            sum
        });
        done += ran;
        sync(&mut chains, problem);
    }
    let winner = (0..chains.len()).min_by(|&a, &b| chains[a].best.2.total_cmp(&chains[b].best.2).then(a.cmp(&b))).unwrap();
    let mut improvements: Vec<(u64, f64, f64)> = chains.iter().flat_map(|c| c.history.iter().copied()).collect();
    improvements.sort_by(|a, b| a.0.cmp(&b.0).then(a.2.total_cmp(&b.2)));
    for h in improvements {
        if h.2 < history.last().unwrap().2 {
            history.push(h);
        }
    }
    let (solution, cost, _) = chains.swap_remove(winner).best;
    // Early means before the run's own budget (what it does without limits, `budget(m)`),
    // whatever ended it: a time or iteration limit, or the observer. (A time-limited run that
    // gets past that budget is not early.)
    let finished_budget = done >= params.budget(m);
    if let Some(Reporter { observer, .. }) = reporter.as_mut() {
        let j = cost.scalar(mu);
        observer(&Progress { iteration: done, planned, elapsed: start.elapsed().as_secs_f64(), best_cost: j });
    }
    SolveOutput { solution, cost, iterations: done, elapsed: start.elapsed().as_secs_f64(), history, stopped_early: !finished_budget }
}

/// The chain whose current plan is worst restarts from the best plan any chain has found.
fn sync(chains: &mut [Chain], p: &Problem) {
    if chains.len() < 2 {
        return;
    }
    let best = (0..chains.len()).min_by(|&a, &b| chains[a].best.2.total_cmp(&chains[b].best.2).then(a.cmp(&b))).unwrap();
    let worst = (0..chains.len()).max_by(|&a, &b| chains[a].current.j.total_cmp(&chains[b].current.j).then(b.cmp(&a))).unwrap();
    if worst == best && chains[worst].current.j == chains[worst].best.2 {
        return;
    }
    let s = chains[best].best.0.clone();
    let w = &mut chains[worst];
    w.current = w.inc.plan(p, s);
    for (at, &i) in w.current.order.iter().enumerate() {
        w.pos[i] = at;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluate::Evaluator;
    use crate::problem::distance;
    use crate::solution::check;
    use crate::solvers::sampling::instance;

    #[test]
    fn the_default_chains_fit_the_largest_problem_and_too_many_are_refused() {
        let largest = instance(10_000, 200_000, 1);
        LnsParams::default().check_memory(&largest).unwrap();
        let message = LnsParams { chains: 256, ..LnsParams::default() }.check_memory(&largest).unwrap_err();
        assert!(message.starts_with("chains: 256 chains") && message.contains("use at most"), "{message}");
        let most: usize = message.rsplit(' ').next().unwrap().parse().unwrap();
        LnsParams { chains: most, ..LnsParams::default() }.check_memory(&largest).unwrap();
        LnsParams { chains: most + 1, ..LnsParams::default() }.check_memory(&largest).unwrap_err();
        LnsParams { chains: 256, ..LnsParams::default() }.check_memory(&instance(20, 300, 1)).unwrap();
    }

    #[test]
    fn an_iteration_budget_sets_the_pace_even_beside_a_time_limit() {
        // The clock started 5 s ago, half of a 10 s limit: had the spent share of the time
        // limit counted (as it once did), the run would start at half its cooling.
        let p = instance(6, 40, 7);
        let params = LnsParams { threads: 1, ..LnsParams::default() };
        let budget = Limits { max_iterations: Some(30_000), time_limit: None };
        let capped = Limits { time_limit: Some(Duration::from_secs(10)), ..budget };
        let alone = solve(&p, &params, 0.2, 3, budget, None);
        let past = Instant::now().checked_sub(Duration::from_secs(5)).expect("a clock at least 5 s old");
        let both = solve_since(past, &p, &params, 0.2, 3, capped, None);
        assert_eq!(both.iterations, 30_000, "the time limit ended the run");
        assert_eq!((alone.solution, alone.cost), (both.solution, both.cost));
    }

    #[test]
    fn returns_a_valid_plan_whose_cost_is_exact_and_not_worse_than_the_construction() {
        for (n, m, seed) in [(4, 30, 1), (3, 12, 2), (6, 50, 3), (2, 5, 4), (3, 1, 5)] {
            let p = instance(n, m, seed);
            let params = LnsParams { sync_every: 700, ..LnsParams::default() };
            let out = solve(&p, &params, 0.2, seed, Limits { max_iterations: Some(20_000), ..Limits::default() }, None);
            check(&p, &out.solution).unwrap();
            let exact = Evaluator::new(&p).cost(&p, &out.solution.order, &out.solution.groups);
            assert_eq!(exact, out.cost, "n={n} m={m}");
            let start = earliest_start_plan(&p, &mut || true);
            let first = Evaluator::new(&p).cost(&p, &start.order, &start.groups);
            assert!(out.cost.scalar(0.2) <= first.scalar(0.2));
            assert_eq!(out.iterations, 20_000);
        }
    }

    #[test]
    fn the_heap_construction_makes_the_scan_s_plan() {
        use super::super::plan::earliest_start_plan_by_scan;
        for (n, m, seed) in [(4, 30, 1), (3, 12, 2), (6, 80, 3), (1, 5, 4), (10, 120, 5), (2, 0, 6)] {
            let p = instance(n, m, seed);
            assert_eq!(earliest_start_plan(&p, &mut || true), earliest_start_plan_by_scan(&p), "n={n} m={m}");
        }
        // Everything at one point: every start ties, and the tie rules decide alone.
        let p = Problem::new(vec![[1.0, 1.0]; 3], vec![[1.0, 1.0]; 7], vec![[1.0, 1.0]; 7], vec![1.0, 2.0, 3.0, 1.0, 2.0, 1.0, 3.0], 1.0, 0.5, 0.0, 0.0).unwrap();
        assert_eq!(earliest_start_plan(&p, &mut || true), earliest_start_plan_by_scan(&p));
    }

    #[test]
    fn a_construction_stopped_anywhere_still_returns_a_whole_valid_plan() {
        // Stopped while the starts are first computed (7 asks there), or later while missions
        // are scheduled: the rest are flown by the drones free first.
        let p = instance(5, 2000, 8);
        let whole = earliest_start_plan(&p, &mut || true);
        for stop_at in [1, 2, 8, 9, 20] {
            let mut asked = 0;
            let s = earliest_start_plan(&p, &mut || {
                asked += 1;
                asked < stop_at
            });
            assert_eq!(asked, stop_at);
            check(&p, &s).unwrap();
            assert_ne!(s, whole, "stopped at ask {stop_at}");
        }
    }

    #[test]
    fn neighbours_are_the_nearest() {
        for (n, m, seed) in [(2, 1, 1), (2, 2, 2), (3, 40, 3), (3, 300, 4)] {
            let p = instance(n, m, seed);
            for k in [1, 3, 8, 50] {
                assert_eq!(pickup_neighbours(&p, k), pickup_neighbours_by_sorting(&p, k), "m={m} k={k}");
            }
        }
        // All pickups at one point, or on a line, or in two far clusters.
        for pts in [vec![[1.0, 1.0]; 9], (0..20).map(|i| [f64::from(i), 0.0]).collect(), (0..20).map(|i| [f64::from(i % 2) * 1e6, f64::from(i) * 1e-3]).collect::<Vec<_>>()] {
            let m = pts.len();
            let p = Problem::new(vec![[0.0, 0.0]], pts.clone(), pts, vec![1.0; m], 1.0, 0.5, 0.0, 0.0).unwrap();
            for k in [1, 4, 30] {
                assert_eq!(pickup_neighbours(&p, k), pickup_neighbours_by_sorting(&p, k), "k={k}");
            }
        }
    }

    /// Every ingredient on and off, with many ruins: the plan is valid, its cost exact, and the
    /// same seed gives the same plan. (Debug builds also check every committed small move's
    /// incremental cost against a full evaluation.)
    #[test]
    fn every_ingredient_keeps_plans_valid_exact_and_reproducible() {
        let variants = [
            LnsParams::default(),
            LnsParams { predecessors: 0, strings: false, critical: false, ..LnsParams::default() },
            LnsParams { predecessors: 1, strings: true, critical: false, ..LnsParams::default() },
            LnsParams { predecessors: 30, strings: false, critical: true, ruin_candidates: 2, ..LnsParams::default() },
        ];
        for (v, base) in variants.iter().enumerate() {
            for (n, m, seed) in [(6, 30, 11), (2, 3, 13), (8, 20, 14)] {
                let p = instance(n, m, seed);
                let params = LnsParams { ruin_rate: 0.3, sync_every: 500, ..base.clone() };
                let limits = Limits { max_iterations: Some(2_500), ..Limits::default() };
                for mu in [0.2, 1.0] {
                    let out = solve(&p, &params, mu, seed, limits, None);
                    check(&p, &out.solution).unwrap();
                    let exact = Evaluator::new(&p).cost(&p, &out.solution.order, &out.solution.groups);
                    assert_eq!(exact, out.cost, "variant {v} n={n} m={m} mu={mu}");
                    if mu == 0.2 {
                        assert_eq!(solve(&p, &params, mu, seed, limits, None).solution, out.solution, "variant {v} n={n} m={m}");
                    }
                }
            }
        }
    }

    /// The screened change of 2-opt* (in any order with mu = 1) is exact, and a whole longest
    /// chain never lets the makespan fall: checked by the debug assertions in `tails_near` on
    /// every exchange that is not pruned (`cargo test` builds them in), with one-drone and
    /// group missions.
    #[test]
    fn tails_exchanges_in_any_order_are_screened_exactly() {
        let params = LnsParams { ruin_rate: 0.0, ..LnsParams::default() };
        for (n, m, seed) in [(5, 40, 31), (3, 25, 32), (8, 60, 33)] {
            let p = instance(n, m, seed);
            let one = Problem::new(p.depots().to_vec(), p.pickups().to_vec(), p.deliveries().to_vec(), vec![1.0; m], 1.0, 0.5, 0.0, 0.0).unwrap();
            for (q, mu) in [(&p, 0.2), (&p, 1.0), (&one, 1.0), (&one, 0.5)] {
                let out = solve(q, &params, mu, seed, Limits { max_iterations: Some(20_000), ..Limits::default() }, None);
                check(q, &out.solution).unwrap();
            }
        }
    }

    /// Predecessors: for each pickup, the nearest deliveries of other missions, as by sorting.
    #[test]
    fn nearest_deliveries_to_each_pickup_are_those_a_sort_gives() {
        for (n, m, seed) in [(2, 1, 21), (3, 2, 22), (3, 60, 23), (4, 400, 24)] {
            let p = instance(n, m, seed);
            let (x, y) = (p.pickups(), p.deliveries());
            for k in [1, 4, 8, 100] {
                let want: Vec<Vec<usize>> = (0..m)
                    .map(|i| {
                        let mut others: Vec<usize> = (0..m).filter(|&j| j != i).collect();
                        others.sort_by(|&a, &b| distance(x[i], y[a]).total_cmp(&distance(x[i], y[b])).then(a.cmp(&b)));
                        others.truncate(k);
                        others
                    })
                    .collect();
                assert_eq!(nearest(y, x, k), want, "m={m} k={k}");
            }
        }
    }

    #[test]
    fn same_seed_same_plan_whatever_the_threads() {
        let p = instance(5, 40, 9);
        let limits = Limits { max_iterations: Some(30_000), ..Limits::default() };
        let one = LnsParams { threads: 1, sync_every: 1000, ..LnsParams::default() };
        let two = LnsParams { threads: 2, ..one.clone() };
        let a = solve(&p, &one, 0.2, 7, limits, None);
        let b = solve(&p, &two, 0.2, 7, limits, None);
        assert_eq!(a.solution, b.solution);
        assert_eq!(a.history.iter().map(|h| (h.0, h.2)).collect::<Vec<_>>(), b.history.iter().map(|h| (h.0, h.2)).collect::<Vec<_>>());
    }
}
