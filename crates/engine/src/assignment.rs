//! An anytime lower bound on the empty metres of every plan: the assignment of leg starts to
//! leg ends (see [`crate::bounds`]), bounded from below by its LP dual.
//!
//! Rows are leg starts (each depot once, each mission's delivery `c_i` times), columns leg ends
//! (each mission's pickup `c_i` times, each depot once). Any potentials `u` (rows) and `v`
//! (columns) with `u_r + v_c <= cost(r, c)` for every allowed pair bound every assignment, hence
//! every plan, from below by `sum u + sum v` (weak duality). So the bound is valid at every
//! moment of its computation, and the computation can stop whenever its budget runs out:
//!
//! 1. reductions (O((n + m)^2) on the distinct points, not the slots): row minima then column
//!    minima of what is left, and the other way round; the better pair of potentials is kept.
//!    Either alone is at least the old "cheapest leg into / out of every slot" bound.
//! 2. the Hungarian method (shortest augmenting paths over slots) from those potentials, after
//!    matching greedily on pairs of zero reduced cost. Each augmentation raises the dual value
//!    by its path length and keeps the potentials feasible, so the bound grows smoothly with the
//!    budget instead of falling off a cliff at some size; run to the end it is the assignment
//!    optimum.
//!
//! The budget is a deadline and a count of cost-matrix entries read, so the bound without a
//! deadline is deterministic.

use crate::problem::{distance, Problem};
use std::time::Instant;


/// Cost-matrix entries read when no other budget is given (about 2 s at most on this machine).
pub const DEFAULT_WORK: u64 = 400_000_000;

/// Slot counts up to this keep the slot-level cost matrix in memory (at most 128 MB).
const MAX_TABLE_SIDE: usize = 4096;

/// When to give up improving the bound: whichever comes first of the deadline, the work, and
/// `proceed()` saying no (asked about every 0.1 s: a user's Ctrl-C).
pub struct Budget<'a> {
    pub deadline: Option<Instant>,
    pub work: u64,
    pub proceed: Option<&'a mut dyn FnMut() -> bool>,
    last_asked: Option<Instant>,
    stopped: bool,
}

impl<'a> Budget<'a> {
    pub fn new(deadline: Option<Instant>) -> Self {
        Budget { deadline, work: DEFAULT_WORK, proceed: None, last_asked: None, stopped: false }
    }

    pub fn with_work(work: u64) -> Self {
        Budget { work, ..Budget::new(None) }
    }

    pub fn asking(mut self, proceed: &'a mut dyn FnMut() -> bool) -> Self {
        self.proceed = Some(proceed);
        self
    }

    /// Pays for `entries` reads; false once the budget is spent.
    fn spend(&mut self, entries: u64) -> bool {
        self.work = self.work.saturating_sub(entries);
        self.work > 0 && self.in_time()
    }

    /// Whether the deadline is still ahead and no stop was asked for. The work count is the
    /// assignment's alone: the bounds' other parts, linear in the instance, run in full without
    /// a deadline or a stop, so the bound stays the same for the same work.
    pub fn in_time(&mut self) -> bool {
        if self.stopped {
            return false;
        }
        let now = Instant::now();
        if self.deadline.is_some_and(|d| now >= d) {
            return false;
        }
        if let Some(proceed) = self.proceed.as_mut() {
            if self.last_asked.is_none_or(|t| now - t >= super::solvers::REPORT_INTERVAL) {
                self.last_asked = Some(now);
                self.stopped = !proceed();
            }
        }
        !self.stopped
    }
}

/// The transportation form over distinct points: row `r < n` is depot `r` (one start), row
/// `n + i` mission `i`'s delivery (`c_i` starts); column `j < m` mission `j`'s pickup (`c_j`
/// ends), column `m + k` depot `k` (one end).
struct Legs<'p> {
    p: &'p Problem,
    n: usize,
    m: usize,
}

impl Legs<'_> {
    fn rows(&self) -> usize {
        self.n + self.m
    }
    fn supply(&self, r: usize) -> f64 {
        if r < self.n {
            1.0
        } else {
            self.p.required(r - self.n) as f64
        }
    }
    fn demand(&self, c: usize) -> f64 {
        if c < self.m {
            self.p.required(c) as f64
        } else {
            1.0
        }
    }
    /// `None` for a pair no route flies: a delivery into its own pickup, a depot into another.
    #[inline]
    fn cost(&self, r: usize, c: usize) -> Option<f64> {
        let (n, m) = (self.n, self.m);
        let from = if r < n { self.p.depots()[r] } else { self.p.deliveries()[r - n] };
        if c < m {
            (r != n + c).then(|| distance(from, self.p.pickups()[c]))
        } else if r < n {
            (r == c - m).then_some(0.0)
        } else {
            Some(distance(from, self.p.depots()[c - m]))
        }
    }
}

/// Dual-feasible potentials over distinct points, and their value.
struct Potentials {
    u: Vec<f64>,
    v: Vec<f64>,
    value: f64,
}

/// Row minima then column minima of the rest (or the transpose). Columns left unreduced when
/// the budget runs out keep 0, which stays feasible.
fn reduce(legs: &Legs, rows_first: bool, budget: &mut Budget) -> Potentials {
    let size = legs.rows();
    let mut first = vec![0.0; size];
    for (a, slot) in first.iter_mut().enumerate() {
        if !budget.spend(size as u64) {
            break;
        }
        let cost = |b: usize| if rows_first { legs.cost(a, b) } else { legs.cost(b, a) };
        *slot = (0..size).filter_map(cost).fold(f64::INFINITY, f64::min);
    }
    // Every row and column has an allowed pair (a depot with itself), so minima are finite.
    let mut second = vec![0.0; size];
    for (b, slot) in second.iter_mut().enumerate() {
        if !budget.spend(size as u64) {
            break;
        }
        let reduced = |a: usize| {
            let c = if rows_first { legs.cost(a, b) } else { legs.cost(b, a) };
            c.map(|c| c - first[a])
        };
        *slot = (0..size).filter_map(reduced).fold(f64::INFINITY, f64::min).max(0.0);
    }
    let (u, v) = if rows_first { (first, second) } else { (second, first) };
    let value = (0..size).map(|r| legs.supply(r) * u[r]).sum::<f64>() + (0..size).map(|c| legs.demand(c) * v[c]).sum::<f64>();
    Potentials { u, v, value }
}

/// The bound on the empty metres of every plan (see the module docs), and whether it is the
/// assignment optimum (the budget sufficed).
pub fn empty_legs_bound(p: &Problem, budget: &mut Budget) -> (f64, bool) {
    let legs = Legs { p, n: p.num_drones(), m: p.num_missions() };
    let a = reduce(&legs, true, budget);
    let b = reduce(&legs, false, budget);
    let start = if b.value > a.value { b } else { a };
    // Slots: row/column `s` of the slot-level matrix is point `of[s]` of the transportation form.
    let rows: Vec<usize> = (0..legs.rows()).flat_map(|r| std::iter::repeat_n(r, legs.supply(r) as usize)).collect();
    let cols: Vec<usize> = (0..legs.rows()).flat_map(|c| std::iter::repeat_n(c, legs.demand(c) as usize)).collect();
    let size = rows.len();
    // Larger than any route, smaller than overflow: a pair that no route flies.
    let forbidden = 1e3 * (1.0 + p.total_loaded() + size as f64 * diameter(p));
    let slot_cost = |r: usize, c: usize| legs.cost(rows[r], cols[c]).unwrap_or(forbidden);
    let u: Vec<f64> = rows.iter().map(|&r| start.u[r]).collect();
    let v: Vec<f64> = cols.iter().map(|&c| start.v[c]).collect();
    let result = if size <= MAX_TABLE_SIDE && budget.spend((size * size) as u64) {
        let table: Vec<f64> = (0..size * size).map(|e| slot_cost(e / size, e % size)).collect();
        hungarian(size, |r, c| table[r * size + c], u, v, budget)
    } else {
        hungarian(size, slot_cost, u, v, budget)
    };
    match result {
        Some((bound, true)) => (bound, true),
        Some((bound, false)) => (bound.max(start.value), false),
        None => (start.value, false),
    }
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

/// Minimum-cost perfect matching of a `size x size` matrix by shortest augmenting paths, from
/// dual-feasible potentials `u`, `v`. Returns the dual value when the budget runs out (valid
/// throughout), or the optimal matching's cost, with whether it finished; `None` if the budget
/// ran out before it improved on its start.
fn hungarian(
    size: usize,
    cost: impl Fn(usize, usize) -> f64,
    u0: Vec<f64>,
    v0: Vec<f64>,
    budget: &mut Budget,
) -> Option<(f64, bool)> {
    let inf = f64::INFINITY;
    // 1-based with a virtual column 0, as in the classic formulation.
    let mut u = Vec::with_capacity(size + 1);
    u.push(0.0);
    u.extend(u0);
    let mut v = Vec::with_capacity(size + 1);
    v.push(0.0);
    v.extend(v0);
    let mut matched_row = vec![0usize; size + 1]; // matched_row[col] = row, 0 if free
    let mut row_done = vec![false; size + 1];
    // Greedy start: a row and a free column of zero reduced cost are matched as they are
    // (complementary slackness holds for them).
    for row in 1..=size {
        if !budget.spend(size as u64) {
            return None;
        }
        if let Some(col) = (1..=size).find(|&c| matched_row[c] == 0 && cost(row - 1, c - 1) - u[row] - v[c] == 0.0) {
            matched_row[col] = row;
            row_done[row] = true;
        }
    }
    let dual = |u: &[f64], v: &[f64]| u[1..].iter().sum::<f64>() + v[1..].iter().sum::<f64>();
    let mut way = vec![0usize; size + 1];
    let mut minv = vec![inf; size + 1];
    let mut used = vec![false; size + 1];
    let open_rows: Vec<usize> = (1..=size).filter(|&r| !row_done[r]).collect();
    for row in open_rows {
        matched_row[0] = row;
        let mut col0 = 0;
        minv.fill(inf);
        used.fill(false);
        loop {
            if !budget.spend(size as u64) {
                // Mid-path the potentials are still feasible: every step keeps them so.
                return Some((dual(&u, &v), false));
            }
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
    Some(((1..=size).map(|col| cost(matched_row[col] - 1, col - 1)).sum(), true))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solvers::sampling::instance;

    fn unlimited() -> Budget<'static> {
        Budget::with_work(u64::MAX)
    }

    /// All permutations of `0..k`.
    fn permutations(k: usize) -> Vec<Vec<usize>> {
        if k == 0 {
            return vec![vec![]];
        }
        let mut out = Vec::new();
        for p in permutations(k - 1) {
            for at in 0..=p.len() {
                let mut q = p.clone();
                q.insert(at, k - 1);
                out.push(q);
            }
        }
        out
    }

    #[test]
    fn hungarian_finds_the_cheapest_matching_from_any_feasible_start() {
        let c = [[4.0, 1.0, 3.0], [2.0, 0.0, 5.0], [3.0, 2.0, 2.0]];
        let best = permutations(3).iter().map(|p| (0..3).map(|r| c[r][p[r]]).sum::<f64>()).fold(f64::INFINITY, f64::min);
        assert_eq!(best, 5.0);
        let zero = hungarian(3, |r, k| c[r][k], vec![0.0; 3], vec![0.0; 3], &mut unlimited());
        assert_eq!(zero, Some((best, true)));
        // Row minima as the start: the greedy phase matches some rows at once.
        let rows = vec![1.0, 0.0, 2.0];
        assert_eq!(hungarian(3, |r, k| c[r][k], rows, vec![0.0; 3], &mut unlimited()), Some((best, true)));
    }

    /// The slot-level assignment by brute force over all column permutations.
    fn brute_force(p: &Problem) -> f64 {
        let legs = Legs { p, n: p.num_drones(), m: p.num_missions() };
        let rows: Vec<usize> = (0..legs.rows()).flat_map(|r| std::iter::repeat_n(r, legs.supply(r) as usize)).collect();
        let cols: Vec<usize> = (0..legs.rows()).flat_map(|c| std::iter::repeat_n(c, legs.demand(c) as usize)).collect();
        permutations(rows.len())
            .iter()
            .filter_map(|perm| (0..rows.len()).map(|r| legs.cost(rows[r], cols[perm[r]])).sum::<Option<f64>>())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn exact_with_a_budget_and_never_above_the_optimum_without() {
        for (n, m, seed) in [(2, 2, 1), (3, 2, 2), (2, 3, 3), (1, 4, 4), (3, 3, 5)] {
            let p = instance(n, m, seed);
            let best = brute_force(&p);
            let (exact, done) = empty_legs_bound(&p, &mut unlimited());
            assert!(done && (exact - best).abs() < 1e-9, "n={n} m={m}: {exact} vs {best}");
            // Any budget, however small, gives a valid bound that grows with the budget.
            let mut last = 0.0;
            for work in [1, 10, 30, 100, 300, 1000, 100_000] {
                let (b, _) = empty_legs_bound(&p, &mut Budget::with_work(work));
                assert!(b <= best + 1e-9, "work {work}: {b} above the optimum {best}");
                assert!(b >= last - 1e-9, "work {work}: {b} fell below {last}");
                last = b;
            }
        }
    }

    #[test]
    fn a_stop_request_ends_the_work_with_a_valid_bound() {
        let p = instance(4, 200, 11);
        let (full, done) = empty_legs_bound(&p, &mut unlimited());
        assert!(done);
        let mut asked = 0;
        let mut no = || {
            asked += 1;
            false
        };
        let (stopped, done) = empty_legs_bound(&p, &mut Budget::with_work(u64::MAX).asking(&mut no));
        assert!(!done && (0.0..=full).contains(&stopped));
        assert_eq!(asked, 1);
    }

    #[test]
    fn reductions_beat_the_cheapest_leg_into_and_out_of_every_slot() {
        let p = instance(5, 60, 9);
        let legs = Legs { p: &p, n: 5, m: 60 };
        let size = legs.rows();
        let out: f64 = (0..size).map(|r| legs.supply(r) * (0..size).filter_map(|c| legs.cost(r, c)).fold(f64::INFINITY, f64::min)).sum();
        let into: f64 = (0..size).map(|c| legs.demand(c) * (0..size).filter_map(|r| legs.cost(r, c)).fold(f64::INFINITY, f64::min)).sum();
        let mut b = unlimited();
        assert!(reduce(&legs, true, &mut b).value >= out - 1e-9);
        assert!(reduce(&legs, false, &mut b).value >= into - 1e-9);
    }
}
